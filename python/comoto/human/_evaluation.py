"""How well a predictor foresees recorded motion: displacement errors, coverage of the predicted
uncertainty, and reach-versus-still classification, from the first second or any later moment."""

import numpy as np
from scipy.stats import chi2

from ._motion import RATE_HZ

#: Squared Mahalanobis radius of the 95 % ellipsoid in 3-D.
CHI2_95 = float(chi2.ppf(0.95, 3))
#: A reach goes on while its palm moves faster than this (m/s, over 0.1 s); what comes after is
#: a hold.
REACH_SPEED = 0.05


def reach_end(motion):
    """Frames until ``motion``'s reach ends: the last moment its palm moves faster than
    :data:`REACH_SPEED` (0 if it never does)."""
    lag = int(round(0.1 * RATE_HZ))
    palm = motion.frames[:, 9:12]
    fast = np.flatnonzero(np.linalg.norm(palm[lag:] - palm[:-lag], axis=1) * RATE_HZ / lag > REACH_SPEED)
    return int(fast[-1]) + lag + 1 if len(fast) else 0


def evaluate_predictor(predictor, motions, horizon=20, dt=0.1, window_end=None, reaching=False):
    """Figures of ``predictor`` on reaching ``motions`` it did not see, each observed for its first
    ``window_end`` frames (``predictor.n_observed`` by default; motions shorter than that are left
    out) and compared with the truth over the predicted horizon (the truth held at its last frame
    past its end: the person has stopped):

    ``palm_ade``, ``palm_fde``, ``elbow_ade``, ``elbow_fde`` (m): mean and final displacement of the
    predicted mean; ``coverage_95``: fraction of true arm-joint positions inside the predicted 95 %
    ellipsoid (``palm_coverage_95``, ``elbow_coverage_95``: of those joints alone);
    ``classification_accuracy``: each motion classified as a reach and its still version (its
    final pose held, drifting as people do) as still, for predictors that classify, from the
    default window (``None`` otherwise); ``n_test``;
    ``scored_samples``, which samples these count.

    Only samples strictly after the last observed frame count: the first predicted sample is that
    frame, which a predictor knows, and scoring it would flatter every figure. With ``reaching``,
    only the motions whose reach goes on past the window (:func:`reach_end`) count.
    """
    n_obs = predictor.n_observed if window_end is None else window_end
    motions = [m for m in motions if m.n_frames >= n_obs and (not reaching or reach_end(m) > n_obs)]
    if horizon < 2:
        raise ValueError("horizon: at least 2 samples, the first being the last observed frame")
    if not motions:
        raise ValueError(f"motions: none has the {n_obs} frames to observe" + (" and reaches beyond them" if reaching else ""))
    step = int(round(dt * RATE_HZ))
    palm, elbow, inside, correct = [], [], [], []
    for motion in motions:
        prediction = predictor.predict(motion.frames[:n_obs], horizon=horizon, dt=dt)
        index = np.minimum(n_obs - 1 + np.arange(horizon) * step, motion.n_frames - 1)
        truth = motion.joints[index]  # (horizon, 4, 3)
        error = np.linalg.norm(prediction.means[1:, :4] - truth[1:], axis=2)
        palm.append(error[:, 3])
        elbow.append(error[:, 1])
        d = truth[1:] - prediction.means[1:, :4]
        m2 = np.einsum("tja,tjab,tjb->tj", d, np.linalg.inv(prediction.covariances[1:, :4]), d)
        inside.append(m2 <= CHI2_95)
        if hasattr(predictor, "classify") and window_end is None:
            correct.append(predictor.classify(motion.frames[:n_obs]) == "reach")
            correct.append(predictor.classify(motion.still().frames[:n_obs]) == "still")
    palm, elbow, inside = np.array(palm), np.array(elbow), np.array(inside)  # inside: (motions, samples, joints)
    return {
        "palm_ade": float(palm.mean()),
        "palm_fde": float(palm[:, -1].mean()),
        "elbow_ade": float(elbow.mean()),
        "elbow_fde": float(elbow[:, -1].mean()),
        "coverage_95": float(np.mean(inside)),
        "palm_coverage_95": float(np.mean(inside[..., 3])),
        "elbow_coverage_95": float(np.mean(inside[..., 1])),
        "classification_accuracy": float(np.mean(correct)) if correct else None,
        "n_test": len(motions),
        "scored_samples": f"1 to {horizon - 1} of the prediction ({dt:g} to {(horizon - 1) * dt:g} s after the last observed frame)",
    }
