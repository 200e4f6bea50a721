"""Recorded or generated right-arm motions: shoulder, elbow, wrist and palm positions (m) at
100 Hz, one row per frame, columns x, y, z of each joint in that order."""

import zlib
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: The recorded joints, in column order.
ARM_JOINTS = ("right_shoulder", "right_elbow", "right_wrist", "right_palm")
#: Frames per second of recorded motion.
RATE_HZ = 100.0
#: Frames of motion held to make a "still, arm out" motion (as the CoMOTO authors did).
STILL_FRAMES = 250
#: A still person's drift: per arm joint (shoulder, elbow, wrist, palm), the SD (m/s) of each axis
#: of its velocity as the hold begins, and the time constant (s) over which that settles. Measured
#: on the shared recordings' last 0.3 s (the median speed there, 12, 9, 5 and 4.5 mm/s, is 1.54
#: SDs of a 3-D Gaussian); their frame-to-frame jitter (below 0.1 mm) is far under the drift.
STILL_DRIFT_SD = (8.0e-3, 5.9e-3, 3.3e-3, 2.9e-3)
STILL_SETTLE_S = 0.5
#: Covariance floor (m^2) of every predicted arm joint: a guess is never certain to better than a
#: millimetre.
MIN_VARIANCE = 1e-6


@dataclass(frozen=True)
class Motion:
    """One motion: ``frames`` is ``(n_frames, 12)``; ``kind`` is ``"reach"`` or ``"still"``."""

    name: str
    frames: np.ndarray
    kind: str = "reach"

    @property
    def n_frames(self):
        return len(self.frames)

    @property
    def joints(self):
        """``(n_frames, 4, 3)``: shoulder, elbow, wrist, palm."""
        return self.frames.reshape(len(self.frames), 4, 3)

    @property
    def duration(self):
        """Seconds."""
        return self.n_frames / RATE_HZ

    def segment_lengths(self):
        """Median shoulder-elbow, elbow-wrist and wrist-palm lengths (m)."""
        j = self.joints
        return np.median(np.linalg.norm(np.diff(j, axis=1), axis=2), axis=0)

    def palm_speed(self):
        """Palm speed between consecutive frames (m/s)."""
        return np.linalg.norm(np.diff(self.joints[:, 3], axis=0), axis=1) * RATE_HZ

    def still(self, n_frames=STILL_FRAMES, drift=True, seed=None):
        """The final pose of this motion held for ``n_frames``: a "still, arm out" motion. With
        ``drift``, as a person holds it: each joint goes on at a random velocity (SDs
        :data:`STILL_DRIFT_SD`) that settles over :data:`STILL_SETTLE_S`, so by a few millimetres
        to a few centimetres; ``drift=False`` holds the frame exactly (the CoMOTO authors' still
        motions). ``seed`` (by default derived from the motion's name) makes it repeatable."""
        frames = np.repeat(self.frames[-1:], n_frames, axis=0)
        if drift:
            rng = np.random.default_rng(zlib.crc32(self.name.encode()) if seed is None else seed)
            velocity = rng.normal(size=(4, 3)) * np.array(STILL_DRIFT_SD)[:, None]
            t = np.arange(n_frames)[:, None] / RATE_HZ
            frames = frames + STILL_SETTLE_S * (1.0 - np.exp(-t / STILL_SETTLE_S)) * velocity.ravel()
        return Motion(f"{self.name}-still", frames, "still")

    def offset(self, translation):
        """This motion translated by ``translation`` (3,), e.g. into a scenario's world frame."""
        return Motion(self.name, self.frames + np.tile(np.asarray(translation, dtype=float), 4), self.kind)

    def followed_by(self, other, at, resume, blend, hold=0):
        """A person who changes what they do: this motion's first ``at`` frames, its last of those
        held ``hold`` frames, then ``other`` from its frame ``resume`` on, joined smoothly: the
        offset between the two where they meet fades out over ``blend`` frames (a smoothstep).
        ``at = resume`` within a reach is a change of mind; ``at`` at the end of a reach and
        ``resume = 0`` is a second reach from where the first ended."""
        for name, value, top in (("at", at, self.n_frames), ("resume", resume, other.n_frames - 1)):
            if not (isinstance(value, (int, np.integer)) and 1 <= value + (name == "resume") <= top):
                raise ValueError(f"{name}: expected a frame index within the motion, got {value!r}")
        if not (isinstance(blend, (int, np.integer)) and blend >= 1 and isinstance(hold, (int, np.integer)) and hold >= 0):
            raise ValueError(f"blend, hold: expected frame counts (blend >= 1, hold >= 0), got {blend!r}, {hold!r}")
        head = self.frames[:at]
        tail = other.frames[resume:]
        s = np.clip(np.arange(len(tail)) / blend, 0.0, 1.0)[:, None]
        tail = tail + (head[-1] - tail[0]) * (1.0 - s * s * (3.0 - 2.0 * s))
        frames = np.vstack([head, np.repeat(head[-1:], hold, axis=0), tail])
        return Motion(f"{self.name}+{other.name}", frames, self.kind)


def observed_frames(observed, min_frames, needed, used=None):
    """The frames of ``observed`` (an ``(n, 12)`` array or a :class:`Motion`), checked: numbers,
    12 columns, at least ``min_frames`` rows (``needed`` says why, for the message), and finite
    where they are used (the latest ``used`` rows; all by default)."""
    frames = observed.frames if isinstance(observed, Motion) else observed
    try:
        frames = np.asarray(frames, dtype=float)
    except (TypeError, ValueError):
        raise InputError("observed: expected an array of numbers") from None
    if frames.ndim != 2 or frames.shape[1] != 12:
        raise InputError(f"observed: expected shape (n_frames, 12), got {frames.shape}")
    if len(frames) < min_frames:
        raise InputError(f"observed: {len(frames)} frames, fewer than {needed}")
    if not np.all(np.isfinite(frames[-(used or len(frames)):])):
        raise InputError(f"observed: {'the latest frames contain' if used else 'contains'} NaN or infinite values")
    return frames
