"""The CoMOTO body: the four recorded right-arm joints extended to 11 joints by fixed offsets from
the right shoulder (ALGORITHMS.md 3.1), the extra joints sharing the right shoulder's covariance."""

from dataclasses import dataclass, field

import numpy as np

from ..prediction import SKELETON_JOINTS

#: Offset of each extrapolated joint from its parent (m, world frame, z up), in skeleton order.
DEFAULT_OFFSETS = {
    "neck": ("right_shoulder", (0.2, 0.0, 0.0)),
    "head": ("neck", (0.0, 0.0, 0.15)),
    "torso": ("neck", (0.0, 0.0, -0.6)),
    "left_shoulder": ("neck", (0.2, 0.0, 0.0)),
    "left_elbow": ("left_shoulder", (0.0, 0.0, -0.3)),
    "left_wrist": ("left_elbow", (0.0, 0.0, -0.3)),
    "left_palm": ("left_wrist", (0.0, 0.0, -0.1)),
}


@dataclass(frozen=True)
class Skeleton:
    """Extends right-arm positions to the 11 joints of :data:`comoto.SKELETON_JOINTS`.

    ``offsets`` maps each extrapolated joint to ``(parent, offset)``; ``world_offset`` is added to
    every position (the per-trajectory shift from the motion-capture frame to the world, 8.1).
    """

    offsets: dict = field(default_factory=lambda: dict(DEFAULT_OFFSETS))
    world_offset: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        missing = [name for name in SKELETON_JOINTS[4:] if name not in self.offsets]
        if missing:
            raise ValueError(f"offsets: missing {', '.join(missing)}")

    def extend_means(self, arm):
        """``arm`` (T, 4, 3) -> (T, 11, 3)."""
        arm = np.asarray(arm, dtype=float)
        if arm.ndim != 3 or arm.shape[1:] != (4, 3):
            raise ValueError(f"arm: expected shape (T, 4, 3), got {arm.shape}")
        joints = {name: arm[:, i] for i, name in enumerate(SKELETON_JOINTS[:4])}
        for name in SKELETON_JOINTS[4:]:
            parent, offset = self.offsets[name]
            joints[name] = joints[parent] + np.asarray(offset, dtype=float)
        return np.stack([joints[name] for name in SKELETON_JOINTS], axis=1) + np.asarray(self.world_offset, dtype=float)

    def extend_covariances(self, arm_covariances):
        """``arm_covariances`` (T, 4, 3, 3) -> (T, 11, 3, 3); extra joints copy the right shoulder's."""
        c = np.asarray(arm_covariances, dtype=float)
        if c.ndim != 4 or c.shape[1:] != (4, 3, 3):
            raise ValueError(f"arm_covariances: expected shape (T, 4, 3, 3), got {c.shape}")
        return np.concatenate([c, np.repeat(c[:, :1], len(SKELETON_JOINTS) - 4, axis=1)], axis=1)
