"""A predictor from any moment of a motion: Gaussian mixture regression of the arm's next two
seconds on its present state (pose and recent velocity), learnt from windows ending at every
moment of the training motions, with its uncertainty calibrated on motions it did not see."""

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.decomposition import PCA
from sklearn.exceptions import NotFittedError
from sklearn.mixture import GaussianMixture
from sklearn.model_selection import KFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import check_random_state

from ..errors import InputError
from ..prediction import HumanPrediction
from ._evaluation import CHI2_95
from ._gmr import gmr
from ._motion import MIN_VARIANCE, RATE_HZ, Motion, observed_frames
from ._skeleton import Skeleton

#: Frames between the future samples it learns (0.1 s); other times are interpolated.
GRID_FRAMES = 10
#: The palm's displacement over this many frames (0.3 s) sorts windows into the calibration's bins.
SPEED_LAG = 30


def _speed(frames):
    """The palm's displacement (m) over the last :data:`SPEED_LAG` frames of ``frames``."""
    return float(np.linalg.norm(frames[-1, 9:12] - frames[-1 - SPEED_LAG, 9:12]))


def _state(frames, lags):
    """The state at the last of ``frames`` (more than ``max(lags)``, 12): elbow, wrist and palm
    from the shoulder, and every joint's displacement over each lag."""
    x = frames[-1]
    pose = (x.reshape(4, 3)[1:] - x[:3]).ravel()
    return np.concatenate([pose, *(x - frames[-1 - lag] for lag in lags)])


def _stacked(windows, indices):
    """The states, palm speeds and futures of the motions at ``indices``, one after another."""
    return tuple(np.concatenate(parts) for parts in zip(*(windows[i] for i in indices)))


def _future(frames, end, n_steps):
    """Displacements of the 12 columns from frame ``end - 1`` at the next ``n_steps`` grid times,
    the motion held at its last frame past its end."""
    index = np.minimum(end - 1 + GRID_FRAMES * np.arange(1, n_steps + 1), len(frames) - 1)
    return (frames[index] - frames[end - 1]).ravel()


class WindowPredictor(BaseEstimator):
    """Predicts a right arm's motion, and the body's 11 joints, from the latest frames of an
    ongoing motion: at rest, reaching, holding or starting again, with no time index from the
    motion's start.

    The state (pose relative to the shoulder and displacements over the ``lags``, standardized
    and reduced by PCA) and the next ``max_horizon_s`` of displacements (on a
    0.1 s grid, reduced by PCA) are modelled jointly by a Gaussian mixture, fitted on windows
    ending every ``window_step`` frames of the training motions; a prediction is the mixture's
    conditional given the present state (exact mixture covariance), plus the PCA's residual
    covariance. With ``calibrate``, the motions are split into ``calibration_folds`` and each
    fold is predicted by a model fitted on the others; in each of ``speed_bins`` bins of the
    palm's displacement over the last 0.3 s (quantiles of the held-out windows') and at each
    horizon step, the predicted displacements are shrunk by their least-squares factor in [0, 1]
    (towards holding the last frame: the mixture's blend moves a holding arm more than it moves),
    then the covariances scaled so that 95 % ellipsoids hold 95 % of those held-out positions
    (pooled over the arm joints); both apply to the model fitted on every motion.

    Parameters
    ----------
    lags : tuple of int
        Frames over which displacements describe the state: 0.1 s and 0.3 s (the velocity), and
        0.99 s, which tells an arm holding after a reach (it came from elsewhere) from one at rest
        before it. Training windows start and a prediction needs one frame more than the longest.
    speed_bins : int
        Bins of the calibration.
    n_components : int
        Components of the mixture.
    n_state_components, n_future_components : int
        PCA dimensions of the state and of the future.
    max_horizon_s : float
        The horizon learnt (s); later samples hold its last.
    window_step : int
        Frames between the window ends taken from each training motion.
    calibrate : bool
    calibration_folds : int
        Folds of the training motions that calibrate, each predicted by a model fitted on the
        others: every motion is held out once, which steadies the factors of the rare states
        (a single held-out quarter, on the recorded reaches, left 76 % coverage in one test fold).
    reg_covar : float
        Passed to scikit-learn's ``GaussianMixture``.
    skeleton : Skeleton, optional
        Extends the arm to the 11 body joints (and places it in the world).
    n_observed : int
        Frames it is evaluated from by :func:`evaluate_predictor` (it needs :attr:`min_frames`).
    random_state : int, RandomState or None
    """

    def __init__(self, lags=(10, 30, 99), speed_bins=12, n_components=12, n_state_components=8, n_future_components=6, max_horizon_s=2.0,
                 window_step=5, calibrate=True, calibration_folds=4, reg_covar=1e-6, skeleton=None, n_observed=100, random_state=None):
        self.lags = lags
        self.speed_bins = speed_bins
        self.n_components = n_components
        self.n_state_components = n_state_components
        self.n_future_components = n_future_components
        self.max_horizon_s = max_horizon_s
        self.window_step = window_step
        self.calibrate = calibrate
        self.calibration_folds = calibration_folds
        self.reg_covar = reg_covar
        self.skeleton = skeleton
        self.n_observed = n_observed
        self.random_state = random_state

    @property
    def min_frames(self):
        """Frames a prediction needs: the longest lag's and the present one."""
        return max(*self.lags, SPEED_LAG) + 1

    @property
    def _n_steps(self):
        return int(round(self.max_horizon_s * RATE_HZ / GRID_FRAMES))

    # -- fitting ---------------------------------------------------------------------------

    def fit(self, motions, y=None):
        """Learn from windows of ``motions`` (:class:`~comoto.human.Motion`, at least
        ``calibration_folds`` when calibrating); ``y`` is ignored."""
        motions = list(motions)
        if not motions or not all(isinstance(m, Motion) for m in motions):
            raise InputError("motions: expected a non-empty sequence of comoto.human.Motion")
        short = [m.name for m in motions if m.n_frames <= self.min_frames]
        if short:
            raise InputError(f"motions: {', '.join(short)} have at most {self.min_frames} frames, too few for a window")
        if self._n_steps < 1:
            raise InputError(f"max_horizon_s: expected at least {GRID_FRAMES / RATE_HZ:g} s, got {self.max_horizon_s!r}")
        rng = check_random_state(self.random_state)
        self._seed = int(rng.randint(2**31 - 1))
        self.speed_edges_, self.shrinkage_, self.scales_ = np.array([]), np.ones((1, self._n_steps + 1)), np.ones((1, self._n_steps + 1))
        if self.calibrate and not (isinstance(self.calibration_folds, (int, np.integer)) and 2 <= self.calibration_folds <= len(motions)):
            raise InputError(f"calibration_folds: expected 2 to {len(motions)} (one motion or more per fold), got {self.calibration_folds!r}")
        # Each motion's windows, taken once for every model fitted on it.
        windows = [self._windows([m]) for m in motions]
        if self.calibrate:
            folds = KFold(self.calibration_folds, shuffle=True, random_state=self._seed).split(motions)
            self._calibrate(*map(np.concatenate, zip(*(self._held_out(windows, fit, held) for fit, held in folds))))
        states, _, futures = _stacked(windows, range(len(motions)))
        self._fit_model(states, futures)
        self.n_features_in_ = 12
        return self

    def _windows(self, motions):
        """The states, palm speeds and futures of windows ending every ``window_step`` frames."""
        ends = [(m, e) for m in motions for e in range(self.min_frames, m.n_frames + 1, self.window_step)]
        states = np.array([_state(m.frames[:e], self.lags) for m, e in ends])
        speeds = np.array([_speed(m.frames[:e]) for m, e in ends])
        futures = np.array([_future(m.frames, e, self._n_steps) for m, e in ends])
        return states, speeds, futures

    def _fit_model(self, states, futures):
        """Fit the PCAs and the mixture on windows' states and futures."""
        self.state_pca_ = make_pipeline(StandardScaler(), PCA(self.n_state_components, random_state=self._seed)).fit(states)
        self.future_pca_ = PCA(self.n_future_components, random_state=self._seed).fit(futures)
        z_state = self.state_pca_.transform(states)
        self.state_range_ = (z_state.min(axis=0), z_state.max(axis=0))
        z = np.hstack([z_state, self.future_pca_.transform(futures)])
        self.mixture_ = GaussianMixture(self.n_components, covariance_type="full", reg_covar=self.reg_covar, max_iter=500,
                                        random_state=self._seed).fit(z)
        residual = (futures - self.future_pca_.inverse_transform(self.future_pca_.transform(futures))).reshape(len(futures), -1, 4, 3)
        self.residual_covariances_ = np.einsum("ntja,ntjb->tjab", residual, residual) / len(futures)

    def _held_out(self, windows, fit, held):
        """The palm speeds, predictions (neither shrunk nor scaled) and true futures of the
        windows of the ``held`` motions, by a model fitted on the ``fit`` ones (indices into
        ``windows``, each motion's :meth:`_windows`)."""
        states, _, futures = _stacked(windows, fit)
        self._fit_model(states, futures)
        states, speeds, futures = _stacked(windows, held)
        mean, covariance = self._predict_grid(states, speeds)
        return speeds, mean, covariance, futures.reshape(len(futures), -1, 4, 3)

    def _calibrate(self, speeds, mean, covariance, truth):
        """Calibrate on held-out windows (:meth:`_held_out`), per bin of the palm's speed and
        horizon step: the least-squares factor in [0, 1] on the predicted displacements (towards
        holding the last frame, where the mixture's blend moves more than the arm does), then the
        factor on the covariances that brings the 95 % coverage of the arm joints to 95 % (the
        squared Mahalanobis distances' 95th percentile over chi2's)."""
        edges = np.quantile(speeds, np.linspace(0, 1, self.speed_bins + 1)[1:-1])
        bins = np.digitize(speeds, edges)
        shrinkage, scales = np.ones((2, self.speed_bins, self._n_steps + 1))
        for b in range(self.speed_bins):
            predicted, true = mean[bins == b, 1:], truth[bins == b]
            shrinkage[b, 1:] = np.clip(np.einsum("ntja,ntja->t", predicted, true) / np.einsum("ntja,ntja->t", predicted, predicted), 0.0, 1.0)
        d = truth - (mean * shrinkage[bins][:, :, None, None])[:, 1:]
        m2 = np.einsum("ntja,ntjab,ntjb->ntj", d, np.linalg.inv(covariance[:, 1:]), d)
        for b in range(self.speed_bins):
            pooled = m2[bins == b].transpose(1, 0, 2).reshape(self._n_steps, -1)  # (steps, windows x joints)
            scales[b, 1:] = np.quantile(pooled, 0.95, axis=1) / CHI2_95
        self.speed_edges_, self.shrinkage_, self.scales_ = edges, shrinkage, scales

    # -- prediction ------------------------------------------------------------------------

    def _predict_grid(self, states, speeds):
        """Mean displacements ``(n, steps + 1, 4, 3)`` and covariances ``(n, steps + 1, 4, 3, 3)``
        on the grid (step 0: now) for each state and palm speed, as calibrated."""
        m = self.mixture_
        # A state beyond all those learnt is taken at the nearest edge of their range: a
        # regression's linear term, extrapolated, would send the arm metres away.
        z_state = np.clip(self.state_pca_.transform(states), *self.state_range_)
        z_mean, z_cov = gmr(m.weights_, m.means_, m.covariances_, z_state, cov_mode="mixture")
        basis = self.future_pca_.components_.reshape(-1, self._n_steps, 4, 3)  # (components, steps, joint, axis)
        mean = self.future_pca_.inverse_transform(z_mean).reshape(len(states), self._n_steps, 4, 3)
        covariance = np.einsum("ptja,npq,qtjb->ntjab", basis, z_cov, basis) + self.residual_covariances_
        n = len(states)
        bins = np.digitize(speeds, self.speed_edges_)
        mean = np.concatenate([np.zeros((n, 1, 4, 3)), mean], axis=1)
        mean = mean * self.shrinkage_[bins][:, :, None, None]
        covariance = np.concatenate([np.zeros((n, 1, 4, 3, 3)), covariance], axis=1) * self.scales_[bins][:, :, None, None, None]
        return mean, covariance + MIN_VARIANCE * np.eye(3)

    def predict(self, observed, horizon=20, dt=0.1):
        """The body's motion over ``horizon`` samples ``dt`` seconds apart from the last of the
        ``observed`` frames (``(n, 12)`` with ``n >=`` :attr:`min_frames`, 100 by default, or a
        Motion), as a
        :class:`comoto.HumanPrediction` of the 11 joints."""
        if not hasattr(self, "mixture_"):
            raise NotFittedError("This WindowPredictor is not fitted yet: call fit(motions) first.")
        frames = observed_frames(observed, self.min_frames, f"the {self.min_frames} ({self.min_frames / RATE_HZ:g} s) a window needs", used=self.min_frames)
        if not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise InputError(f"horizon: expected a positive integer, got {horizon!r}")
        if not (isinstance(dt, (int, float, np.integer, np.floating)) and np.isfinite(dt) and dt > 0):
            raise InputError(f"dt: expected a positive number of seconds, got {dt!r}")
        mean, covariance = self._predict_grid(_state(frames, self.lags)[None], np.array([_speed(frames)]))
        # Linear in time between grid samples, the last held past the horizon learnt.
        position = np.minimum(np.arange(horizon) * dt * RATE_HZ / GRID_FRAMES, self._n_steps)
        below = np.minimum(np.floor(position).astype(int), self._n_steps - 1)
        w = (position - below)[:, None, None]
        mean = (1 - w) * mean[0, below] + w * mean[0, below + 1]
        covariance = (1 - w[..., None]) * covariance[0, below] + w[..., None] * covariance[0, below + 1]
        skeleton = self.skeleton or Skeleton()
        arm = mean + frames[-1].reshape(1, 4, 3)
        return HumanPrediction(np.arange(horizon) * dt, skeleton.extend_means(arm), skeleton.extend_covariances(covariance))
