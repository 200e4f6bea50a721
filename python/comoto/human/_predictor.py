"""The reach predictor of Luo, Hayne and Berenson (2018) as CoMOTO used it: a two-layer library
of Gaussian mixtures over time-indexed frames (palm classes, then full-arm models inside each),
grown online without labels, and Gaussian mixture regression from the first second of a motion."""

import pickle
import warnings
from pathlib import Path

import numpy as np
from scipy.linalg import solve_banded
from sklearn.base import BaseEstimator
from sklearn.exceptions import ConvergenceWarning, NotFittedError
from sklearn.mixture import GaussianMixture
from sklearn.utils import check_random_state
from tqdm import tqdm

from ..errors import InputError
from ..prediction import HumanPrediction
from ._gmr import gmr
from ._motion import RATE_HZ, Motion, observed_frames
from ._skeleton import Skeleton

_PALM = slice(9, 12)
_LOG_DBL_MIN = np.log(np.finfo(float).tiny)


def _rows(frames, columns, step=1):
    """``[tau, x]`` rows of every ``step``-th frame of a motion: the absolute frame index (from 1),
    then the columns."""
    tau = np.arange(1, len(frames) + 1, dtype=float)[:, None]
    return np.hstack([tau, frames[:, columns]])[::step]


def log_density(gmm, rows):
    """``gmm.score_samples(rows)`` of a fitted full-covariance mixture, from its precision Cholesky
    factors directly: the same numbers without scikit-learn's per-call validation, which took
    most of a prediction's time (and summed by numpy's ufunc reduction, as in ``gmr``)."""
    chol = gmm.precisions_cholesky_  # (K, D, D): precision_k = chol_k chol_k'
    y = np.einsum("nd,kde->kne", rows, chol) - np.einsum("kd,kde->ke", gmm.means_, chol)[:, None]
    log_det = np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
    log_prob = -0.5 * (rows.shape[1] * np.log(2 * np.pi) + np.sum(y * y, axis=2)) + (log_det + np.log(gmm.weights_))[:, None]
    return np.logaddexp.reduce(log_prob, axis=0)


def _score(gmm, rows):
    """Mean log density of the rows, each density floored at DBL_MIN."""
    return float(np.mean(np.maximum(log_density(gmm, rows), _LOG_DBL_MIN)))


class _Model:
    """One mixture of the library with the rows it was fitted on and its motions' lengths."""

    def __init__(self, rows, lengths, make_gmm):
        self.rows, self.lengths = [rows], list(lengths)
        self.gmm = make_gmm().fit(rows)

    def add(self, rows, length, max_iter):
        """Adds a motion and updates the mixture by EM from its current parameters."""
        self.rows.append(rows)
        self.lengths.append(length)
        self.gmm.set_params(warm_start=True, max_iter=max_iter)
        with warnings.catch_warnings():
            # A few EM steps from the current fit are the update, not a failed fit.
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.gmm.fit(np.vstack(self.rows))

    @property
    def mean_length(self):
        return float(np.mean(self.lengths))


class ReachPredictor(BaseEstimator):
    """Predicts the rest of a right-arm motion, and the body's 11 joints, from its first second.

    Parameters
    ----------
    mode : {"labelled", "online"}
        ``"labelled"`` makes one class per label (the motions' ``kind`` unless :meth:`fit` is given
        labels); ``"online"`` grows the two-layer library without labels, in random order: a
        new palm class, or a new arm model inside a class, when no existing one scores a motion
        above ``palm_threshold`` / ``arm_threshold``. With the authors' thresholds the online rule
        merges each still motion into its reach's class on the recorded data, so classification
        needs the labelled mode there.
    n_palm_components, n_arm_components : int
        Components of each palm-class mixture (over [tau, palm]) and arm mixture ([tau, 12 joints]).
    palm_threshold, arm_threshold : float
        Mean log densities below which a motion founds a new class / arm model.
    n_palm_copies, n_arm_copies : int
        Smooth noisy copies that a new class / arm model is trained on besides the motion.
    palm_deviation, arm_deviation : float
        Largest summed frame-by-frame deviation of a noisy copy from its motion (m), a bound on
        their dynamic-time-warping distance.
    reg_covar, tol, max_iter : passed to scikit-learn's ``GaussianMixture``.
    update_iter : int
        EM iterations of the incremental update when a motion joins a model (from its current
        parameters).
    frame_step : int
        Mixtures are fitted on every ``frame_step``-th frame (motion at 100 Hz is smooth enough
        that 2 loses nothing and halves the work); scores use every frame.
    cov_mode : {"calinon", "mixture"}
        Covariance of the regression; see :func:`comoto.human.gmr`.
    n_observed : int
        Frames observed before predicting (100: one second).
    skeleton : Skeleton, optional
        How the arm extends to the body; ``Skeleton()`` by default.
    random_state : int, RandomState or None
    verbose : int
        1 or more shows a progress bar while fitting (over the classes, or the motions online).
    """

    def __init__(self, mode="labelled", n_palm_components=2, n_arm_components=3, palm_threshold=_LOG_DBL_MIN + 700,
                 arm_threshold=_LOG_DBL_MIN + 600, n_palm_copies=5, n_arm_copies=10, palm_deviation=10.0, arm_deviation=45.0,
                 reg_covar=1e-5, tol=1e-6, max_iter=500, update_iter=10, frame_step=2, cov_mode="calinon", n_observed=100, skeleton=None, random_state=None, verbose=0):
        self.mode = mode
        self.n_palm_components = n_palm_components
        self.n_arm_components = n_arm_components
        self.palm_threshold = palm_threshold
        self.arm_threshold = arm_threshold
        self.n_palm_copies = n_palm_copies
        self.n_arm_copies = n_arm_copies
        self.palm_deviation = palm_deviation
        self.arm_deviation = arm_deviation
        self.reg_covar = reg_covar
        self.tol = tol
        self.max_iter = max_iter
        self.update_iter = update_iter
        self.frame_step = frame_step
        self.cov_mode = cov_mode
        self.n_observed = n_observed
        self.skeleton = skeleton
        self.random_state = random_state
        self.verbose = verbose

    # -- fitting ---------------------------------------------------------------------------

    def _gmm(self, n_components):
        return lambda: GaussianMixture(n_components=n_components, covariance_type="full", reg_covar=self.reg_covar,
                                       init_params="kmeans", tol=self.tol, max_iter=self.max_iter, random_state=self._seed)

    def _copies(self, frames, columns, n, deviation, rng):
        """``frames`` and ``n`` copies with smooth noise (covariance (A'A)^-1, A the acceleration
        matrix), each shrunk until its summed frame deviation is at most ``deviation``."""
        length = len(frames)
        banded = np.vstack([np.ones(length), -2 * np.ones(length), np.ones(length)])
        out = [frames]
        for _ in range(n):
            noise = solve_banded((1, 1), banded, rng.normal(size=(length, 12)))
            noise -= noise[:1]  # the copy starts where the motion does
            for _ in range(80):
                if np.linalg.norm(noise[:, columns], axis=1).sum() <= deviation:
                    break
                noise *= 0.5
            out.append(frames + noise)
        return out

    def _new_model(self, motion, columns, n_components, n_copies, deviation, rng):
        copies = self._copies(motion.frames, columns, n_copies, deviation, rng)
        return _Model(np.vstack([_rows(c, columns, self.frame_step) for c in copies]), [motion.n_frames], self._gmm(n_components))

    def _validate_motions(self, motions):
        motions = list(motions)
        if not motions:
            raise InputError("motions: the training set is empty")
        for i, m in enumerate(motions):
            if not isinstance(m, Motion):
                raise InputError(f"motions[{i}]: expected a comoto.human.Motion, got {type(m).__name__}")
            if m.frames.ndim != 2 or m.frames.shape[1] != 12 or not np.all(np.isfinite(m.frames)):
                raise InputError(f"motions[{i}] ('{m.name}'): frames must be finite with 12 columns")
            if m.n_frames < self.n_observed:
                raise InputError(f"motions[{i}] ('{m.name}'): {m.n_frames} frames, fewer than n_observed = {self.n_observed}")
        return motions

    def fit(self, motions, y=None):
        """Learn the library from ``motions`` (:class:`~comoto.human.Motion`). ``y``: labels for
        ``mode="labelled"`` (the motions' ``kind`` by default); ignored online."""
        motions = self._validate_motions(motions)
        if self.mode not in ("online", "labelled"):
            raise InputError(f"mode: expected 'online' or 'labelled', got {self.mode!r}")
        if self.cov_mode not in ("calinon", "mixture"):
            raise InputError(f"cov_mode: expected 'calinon' or 'mixture', got {self.cov_mode!r}")
        rng = check_random_state(self.random_state)
        self._seed = int(rng.randint(2**31 - 1))
        all_columns = slice(0, 12)
        self.classes_ = []  # each: {"palm": _Model, "arms": [_Model], "kinds": [str]}
        if self.mode == "labelled":
            labels = [m.kind for m in motions] if y is None else list(y)
            if len(labels) != len(motions):
                raise InputError(f"y: expected {len(motions)} labels, got {len(labels)}")
            for label in tqdm(sorted(set(labels)), desc="fitting classes", disable=None if self.verbose else True, leave=False):
                members = [m for m, lab in zip(motions, labels) if lab == label]
                step = self.frame_step
                palm = _Model(np.vstack([_rows(m.frames, _PALM, step) for m in members]), [m.n_frames for m in members], self._gmm(self.n_palm_components))
                arm = _Model(np.vstack([_rows(m.frames, all_columns, step) for m in members]), [m.n_frames for m in members], self._gmm(self.n_arm_components))
                self.classes_.append({"palm": palm, "arms": [arm], "kinds": [m.kind for m in members], "label": label})
        else:
            for index in tqdm(rng.permutation(len(motions)), desc="growing the library", disable=None if self.verbose else True, leave=False):
                self._learn(motions[index], rng)
        self.n_features_in_ = 12
        return self

    def _prior(self, n_members, n_total):
        return np.arctan(10 * n_members / n_total) / np.arctan(10)

    def _class_scores(self, frames):
        counts = np.array([len(c["kinds"]) for c in self.classes_], dtype=float)
        priors = self._prior(counts, counts.sum())
        priors /= priors.sum()
        rows = _rows(frames, _PALM)
        return np.array([_score(c["palm"].gmm, rows) for c in self.classes_]) + np.log(priors)

    def _learn(self, motion, rng):
        """One step of the online rule: join the best class (and arm model) or found a new one."""
        all_columns = slice(0, 12)
        scores = self._class_scores(motion.frames) if self.classes_ else np.array([])
        if scores.size and scores.max() > self.palm_threshold:
            c = self.classes_[int(np.argmax(scores))]
            c["palm"].add(_rows(motion.frames, _PALM, self.frame_step), motion.n_frames, self.update_iter)
            c["kinds"].append(motion.kind)
            arm_scores = [_score(a.gmm, _rows(motion.frames, all_columns)) for a in c["arms"]]
            if max(arm_scores) > self.arm_threshold:
                c["arms"][int(np.argmax(arm_scores))].add(_rows(motion.frames, all_columns, self.frame_step), motion.n_frames, self.update_iter)
            else:
                c["arms"].append(self._new_model(motion, all_columns, self.n_arm_components, self.n_arm_copies, self.arm_deviation, rng))
            return
        self.classes_.append({
            "palm": self._new_model(motion, _PALM, self.n_palm_components, self.n_palm_copies, self.palm_deviation, rng),
            "arms": [self._new_model(motion, all_columns, self.n_arm_components, self.n_arm_copies, self.arm_deviation, rng)],
            "kinds": [motion.kind],
            "label": None,
        })

    # -- prediction ------------------------------------------------------------------------

    def _check_fitted(self):
        if not hasattr(self, "classes_"):
            raise NotFittedError("This ReachPredictor is not fitted yet: call fit(motions) first.")

    def _observed(self, observed):
        return observed_frames(observed, self.n_observed, f"n_observed = {self.n_observed}")

    def classify(self, observed):
        """The kind (``"reach"`` or ``"still"``, the majority of its members) of the palm class that
        best explains the observed frames."""
        self._check_fitted()
        c = self.classes_[int(np.argmax(self._class_scores(self._observed(observed))))]
        kinds, counts = np.unique(c["kinds"], return_counts=True)
        return str(kinds[np.argmax(counts)])

    def predict_arm(self, observed):
        """Mean ``(n, 4, 3)`` and covariance ``(n, 4, 3, 3)`` of the arm at 100 Hz from the last
        observed frame to the predicted end of the motion, starting at the last observation."""
        return self._arm(observed)

    def _arm(self, observed, samples=None):
        """:meth:`predict_arm` at ``samples`` (100 Hz samples from the last observation, the
        first 0; those past the predicted end are the end), or at every sample to the end."""
        self._check_fitted()
        frames = self._observed(observed)
        c = self.classes_[int(np.argmax(self._class_scores(frames)))]
        rows = _rows(frames, slice(0, 12))
        arm = c["arms"][int(np.argmax([_score(a.gmm, rows) for a in c["arms"]]))]
        start = len(frames)
        end = int(np.floor(c["palm"].mean_length))
        end = end if end > start else start + 100
        tau = start + (np.arange(end - start + 1) if samples is None else np.minimum(samples, end - start)).astype(float)
        gmm = arm.gmm
        mean, covariance = gmr(gmm.weights_, gmm.means_, gmm.covariances_, tau, self.cov_mode)
        mean += frames[-1] - mean[0]
        blocks = np.stack([covariance[:, 3 * i:3 * i + 3, 3 * i:3 * i + 3] for i in range(4)], axis=1)
        values, vectors = np.linalg.eigh(0.5 * (blocks + np.swapaxes(blocks, -1, -2)))
        blocks = np.einsum("...ab,...b,...cb->...ac", vectors, np.maximum(values, 1e-6), vectors)
        return mean.reshape(-1, 4, 3), blocks

    def predict(self, observed, horizon=20, dt=0.1):
        """The body's motion over ``horizon`` samples ``dt`` seconds apart from the last observed
        frame, as a :class:`comoto.HumanPrediction` (11 joints; the person stays still after the
        predicted end of the motion)."""
        step = dt * RATE_HZ
        if not (np.isfinite(step) and step >= 1 and abs(step - round(step)) < 1e-9):
            raise InputError(f"dt: must be a positive multiple of {1 / RATE_HZ:g} s, got {dt!r}")
        if not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise InputError(f"horizon: expected a positive integer, got {horizon!r}")
        # Only the samples asked for: the regression and the covariance floor are per sample.
        mean, covariance = self._arm(observed, np.arange(horizon) * int(round(step)))
        skeleton = self.skeleton or Skeleton()
        return HumanPrediction(np.arange(horizon) * dt, skeleton.extend_means(mean), skeleton.extend_covariances(covariance))

    # -- persistence -----------------------------------------------------------------------

    def save(self, path):
        """Write the fitted predictor to ``path``."""
        self._check_fitted()
        Path(path).write_bytes(pickle.dumps(self))

    @classmethod
    def load(cls, path):
        """Read a predictor written by :meth:`save`."""
        predictor = pickle.loads(Path(path).read_bytes())
        if not isinstance(predictor, cls):
            raise InputError(f"'{path}' does not hold a ReachPredictor")
        return predictor
