"""How well a predictor foresees recorded motion: displacement errors, coverage of the predicted
uncertainty, and reach-versus-still classification from the first second."""

import numpy as np
from scipy.stats import chi2

from ._motion import RATE_HZ

#: Squared Mahalanobis radius of the 95 % ellipsoid in 3-D.
CHI2_95 = float(chi2.ppf(0.95, 3))


def evaluate_predictor(predictor, motions, horizon=20, dt=0.1):
    """Figures of ``predictor`` on reaching ``motions`` it did not see, each observed for its first
    ``predictor.n_observed`` frames and compared with the truth over the predicted horizon (the
    truth held at its last frame past its end):

    ``palm_ade``, ``palm_fde``, ``elbow_ade``, ``elbow_fde`` (m): mean and final displacement of the
    predicted mean; ``coverage_95``: fraction of true arm-joint positions inside the predicted 95 %
    ellipsoid; ``classification_accuracy``: each motion classified as a reach and its still version
    (final pose held) as still, for predictors that classify (``None`` otherwise); ``n_test``;
    ``scored_samples``, which samples these count.

    Only samples strictly after the last observed frame count: the first predicted sample is that
    frame, which a predictor knows, and scoring it would flatter every figure.
    """
    motions = list(motions)
    if horizon < 2:
        raise ValueError("horizon: at least 2 samples, the first being the last observed frame")
    if not motions:
        raise ValueError("motions: nothing to evaluate")
    n_obs = predictor.n_observed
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
        if hasattr(predictor, "classify"):
            correct.append(predictor.classify(motion.frames[:n_obs]) == "reach")
            correct.append(predictor.classify(motion.still().frames[:n_obs]) == "still")
    palm, elbow = np.array(palm), np.array(elbow)
    return {
        "palm_ade": float(palm.mean()),
        "palm_fde": float(palm[:, -1].mean()),
        "elbow_ade": float(elbow.mean()),
        "elbow_fde": float(elbow[:, -1].mean()),
        "coverage_95": float(np.mean(inside)),
        "classification_accuracy": float(np.mean(correct)) if correct else None,
        "n_test": len(motions),
        "scored_samples": f"1 to {horizon - 1} of the prediction ({dt:g} to {(horizon - 1) * dt:g} s after the last observed frame)",
    }
