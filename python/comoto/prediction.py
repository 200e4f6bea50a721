"""A predicted person: per timestep and body joint, a mean position (m) and a 3x3 covariance (m^2),
in the robot's base frame."""

import numpy as np

from . import _core
from ._validation import as_float_array
from .errors import InputError

#: The 11 body joints of the CoMOTO skeleton, in order (the core's).
SKELETON_JOINTS = tuple(_core.SKELETON_JOINTS)


class HumanPrediction:
    """Means ``(T, J, 3)`` and covariances ``(T, J, 3, 3)`` of ``J`` body joints at ``times`` (s).

    Covariances must be symmetric positive definite. ``joint_names`` defaults to the CoMOTO
    skeleton when ``J`` is 11; the visibility cost looks for a joint named ``"head"``.
    """

    def __init__(self, times, means, covariances, joint_names=None):
        times = as_float_array(times, "times", ndim=1)
        means = as_float_array(means, "means", ndim=3)
        n, j = means.shape[:2]
        if means.shape[2] != 3:
            raise InputError(f"means: expected shape (T, J, 3), got {means.shape}")
        covariances = as_float_array(covariances, "covariances", shape=(n, j, 3, 3))
        if len(times) != n:
            raise InputError(f"times: expected {n} values (one per timestep of means), got {len(times)}")
        if n > 1 and np.any(times[1:] <= times[:-1]):
            raise InputError("times: must be strictly increasing")
        if joint_names is None:
            joint_names = SKELETON_JOINTS if j == len(SKELETON_JOINTS) else tuple(f"joint_{i}" for i in range(j))
        joint_names = tuple(str(name) for name in joint_names)
        if len(joint_names) != j:
            raise InputError(f"joint_names: expected {j} names, got {len(joint_names)}")
        self.times = times
        self.means = means
        self.covariances = covariances
        self.joint_names = joint_names
        self._core = _core.HumanPrediction(means, covariances, list(joint_names))

    @property
    def n_timesteps(self):
        return len(self.times)

    @property
    def n_joints(self):
        return len(self.joint_names)

    @property
    def dt(self):
        """The time step, or ``None`` for a single timestep."""
        return float(self.times[1] - self.times[0]) if len(self.times) > 1 else None

    def joint(self, name):
        """Index of the joint called ``name``."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise InputError(f"joint '{name}' is not one of {', '.join(self.joint_names)}") from None

    def __repr__(self):
        return f"HumanPrediction({self.n_timesteps} timesteps, {self.n_joints} joints, t = {self.times[0]:g} .. {self.times[-1]:g} s)"
