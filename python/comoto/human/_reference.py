"""The reference predictor a learned one must beat: the person held where last seen, with the
uncertainty of that guess measured on training motions."""

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from ..errors import InputError
from ..prediction import HumanPrediction
from ._motion import RATE_HZ, Motion
from ._skeleton import Skeleton

#: Covariances floor (m^2): a held frame is never certain to better than a millimetre.
_MIN_VARIANCE = 1e-6


class ConstantPosition(BaseEstimator):
    """Predicts that the arm stays at its last observed frame.

    Parameters
    ----------
    covariance : {"residual", "current"}
        ``"residual"``: at each horizon step, the second moment of the training motions'
        displacement from a frame to the one that many samples later (how wrong holding the last
        frame is, that far ahead). ``"current"``: that of the first step (0.1 s) at every step:
        the person now, with no prediction beyond the current frame.
    max_horizon_s : float
        Horizon (s) measured in :meth:`fit`; later steps use the last measured.
    window_step : int
        Frames between the window ends sampled from each training motion.
    skeleton : Skeleton, optional
        Extends the arm to the 11 body joints (and places it in the world).
    n_observed : int
        Frames it is evaluated from, as the GMM predictor (only the last one matters).
    """

    def __init__(self, covariance="residual", max_horizon_s=3.0, window_step=10, skeleton=None, n_observed=100):
        self.covariance = covariance
        self.max_horizon_s = max_horizon_s
        self.window_step = window_step
        self.skeleton = skeleton
        self.n_observed = n_observed

    def fit(self, motions, y=None):
        """Measure the displacement of every arm joint over each horizon on ``motions``."""
        if self.covariance not in ("residual", "current"):
            raise InputError(f"covariance: expected 'residual' or 'current', got {self.covariance!r}")
        motions = list(motions)
        if not motions or not all(isinstance(m, Motion) for m in motions):
            raise InputError("motions: expected a non-empty sequence of comoto.human.Motion")
        n = int(round(self.max_horizon_s * RATE_HZ)) + 1
        moments, counts = np.zeros((n, 4, 3, 3)), np.zeros(n)
        for motion in motions:
            joints = motion.joints
            for end in range(0, len(joints) - 1, self.window_step):
                future = joints[end:end + n] - joints[end]
                moments[:len(future)] += np.einsum("hja,hjb->hjab", future, future)
                counts[:len(future)] += 1
        reached = counts > 0
        moments = moments[reached] / counts[reached, None, None, None]
        self.covariances_ = moments + _MIN_VARIANCE * np.eye(3)
        self.n_features_in_ = 12
        return self

    def predict(self, observed, horizon=20, dt=0.1):
        """The last frame of ``observed`` (frames ``(n, 12)`` or a Motion) held for ``horizon``
        samples ``dt`` seconds apart, as a :class:`comoto.HumanPrediction` of the 11 joints."""
        if not hasattr(self, "covariances_"):
            raise NotFittedError("This ConstantPosition is not fitted yet: call fit(motions) first.")
        frames = np.asarray(observed.frames if isinstance(observed, Motion) else observed, dtype=float)
        if frames.ndim != 2 or frames.shape[1] != 12 or len(frames) == 0 or not np.all(np.isfinite(frames)):
            raise InputError(f"observed: expected finite frames (n_frames >= 1, 12), got shape {frames.shape}")
        if not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise InputError(f"horizon: expected a positive integer, got {horizon!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise InputError(f"dt: expected a positive number of seconds, got {dt!r}")
        steps = np.arange(horizon) * dt * RATE_HZ
        if self.covariance == "current":
            steps = np.full(horizon, 0.1 * RATE_HZ)
        index = np.minimum(np.round(steps).astype(int), len(self.covariances_) - 1)
        skeleton = self.skeleton or Skeleton()
        means = skeleton.extend_means(np.repeat(frames[-1].reshape(1, 4, 3), horizon, axis=0))
        covariances = skeleton.extend_covariances(self.covariances_[index])
        return HumanPrediction(np.arange(horizon) * dt, means, covariances)
