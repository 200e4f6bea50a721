"""The reference predictors a learned one must beat: the person held where last seen, or moving
on at their latest velocity, each with the uncertainty of that guess measured on training motions."""

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from ..errors import InputError
from ..prediction import HumanPrediction
from ._motion import MIN_VARIANCE, RATE_HZ, Motion
from ._skeleton import Skeleton


class _Extrapolation(BaseEstimator):
    """A prediction that extrapolates the latest frames by a fixed rule, and the covariance of its
    error at each horizon step on the training motions."""

    def _displacements(self, frames, n_steps):
        """The arm's predicted displacement ``(n_steps, 4, 3)`` from the last of ``frames``, one
        step per frame."""
        raise NotImplementedError

    @property
    def _history(self):
        """Frames before the last that the rule reads."""
        return 0

    def _check_rule(self):
        """Raise :class:`InputError` if the rule's own parameters are invalid."""

    def extrapolate(self, frames, steps):
        """The arm ``(len(steps), 4, 3)`` the rule puts ``steps`` frames after the last of
        ``frames`` (100 Hz, as many as :meth:`predict` needs): its means, which need no fit."""
        return frames[-1].reshape(1, 4, 3) + self._displacements(frames, int(np.max(steps)) + 1)[steps]

    def fit(self, motions, y=None):
        """Measure the rule's error for every arm joint over each horizon on ``motions``."""
        if self.covariance not in ("residual", "current"):
            raise InputError(f"covariance: expected 'residual' or 'current', got {self.covariance!r}")
        self._check_rule()
        motions = list(motions)
        if not motions or not all(isinstance(m, Motion) for m in motions):
            raise InputError("motions: expected a non-empty sequence of comoto.human.Motion")
        n = int(round(self.max_horizon_s * RATE_HZ)) + 1
        moments, counts = np.zeros((n, 4, 3, 3)), np.zeros(n)
        for motion in motions:
            joints = motion.joints
            for end in range(self._history, len(joints) - 1, self.window_step):
                future = joints[end:end + n] - joints[end]
                error = future - self._displacements(motion.frames[:end + 1], len(future))
                moments[:len(future)] += np.einsum("hja,hjb->hjab", error, error)
                counts[:len(future)] += 1
        reached = counts > 0
        moments = moments[reached] / counts[reached, None, None, None]
        self.covariances_ = moments + MIN_VARIANCE * np.eye(3)
        self.n_features_in_ = 12
        return self

    def predict(self, observed, horizon=20, dt=0.1):
        """The rule applied to ``observed`` (frames ``(n, 12)`` or a Motion) for ``horizon``
        samples ``dt`` seconds apart, as a :class:`comoto.HumanPrediction` of the 11 joints."""
        if not hasattr(self, "covariances_"):
            raise NotFittedError(f"This {type(self).__name__} is not fitted yet: call fit(motions) first.")
        frames = np.asarray(observed.frames if isinstance(observed, Motion) else observed, dtype=float)
        if frames.ndim != 2 or frames.shape[1] != 12 or len(frames) <= self._history or not np.all(np.isfinite(frames)):
            raise InputError(f"observed: expected finite frames (n_frames >= {self._history + 1}, 12), got shape {frames.shape}")
        if not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise InputError(f"horizon: expected a positive integer, got {horizon!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise InputError(f"dt: expected a positive number of seconds, got {dt!r}")
        steps = np.round(np.arange(horizon) * dt * RATE_HZ).astype(int)
        covariance_steps = np.full(horizon, int(round(0.1 * RATE_HZ))) if self.covariance == "current" else steps
        index = np.minimum(covariance_steps, len(self.covariances_) - 1)
        arm = self.extrapolate(frames, steps)
        skeleton = self.skeleton or Skeleton()
        return HumanPrediction(np.arange(horizon) * dt, skeleton.extend_means(arm), skeleton.extend_covariances(self.covariances_[index]))


class ConstantPosition(_Extrapolation):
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

    def _displacements(self, frames, n_steps):
        return np.zeros((n_steps, 4, 3))


class ConstantVelocity(_Extrapolation):
    """Predicts that the arm goes on at the velocity of its last ``lag_s`` seconds.

    Parameters
    ----------
    lag_s : float
        Seconds over which the velocity is measured (0.1 s: ten frames).
    covariance, max_horizon_s, window_step, skeleton, n_observed
        As :class:`ConstantPosition`; ``"residual"`` measures the error of this rule.
    """

    def __init__(self, lag_s=0.1, covariance="residual", max_horizon_s=3.0, window_step=10, skeleton=None, n_observed=100):
        self.lag_s = lag_s
        self.covariance = covariance
        self.max_horizon_s = max_horizon_s
        self.window_step = window_step
        self.skeleton = skeleton
        self.n_observed = n_observed

    @property
    def _history(self):
        return int(round(self.lag_s * RATE_HZ))

    def _check_rule(self):
        if not (isinstance(self.lag_s, (int, float)) and np.isfinite(self.lag_s) and self._history >= 1):
            raise InputError(f"lag_s: expected at least one frame ({1 / RATE_HZ:g} s), got {self.lag_s!r}")

    def _displacements(self, frames, n_steps):
        velocity = (frames[-1] - frames[-1 - self._history]).reshape(4, 3) / self._history  # per frame
        return np.arange(n_steps)[:, None, None] * velocity
