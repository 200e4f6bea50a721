"""The window predictor: scikit-learn conventions, predictions from any moment (at rest, reaching,
holding, reaching again), calibrated coverage on motions it did not see, and bad input."""

import numpy as np
import pytest
from scipy.stats import chi2
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

import comoto
from comoto.human import REACH_SPEED, ConstantPosition, Motion, WindowPredictor, synthetic

CHI2_95 = chi2.ppf(0.95, 3)


@pytest.fixture(scope="module")
def training():
    return synthetic(60, seed=3)


@pytest.fixture(scope="module")
def fitted(training):
    return WindowPredictor(random_state=0).fit(training)


def palm_fde(predictor, motion, end):
    """Palm error 1.9 s after a window ending at frame ``end`` (the truth held past its end)."""
    prediction = predictor.predict(motion.frames[:end], horizon=20, dt=0.1)
    return np.linalg.norm(prediction.means[-1, 3] - motion.joints[min(end - 1 + 190, motion.n_frames - 1), 3])


def test_estimator_conventions(fitted):
    predictor = WindowPredictor(n_components=4, random_state=1)
    assert clone(predictor).get_params() == predictor.get_params()
    assert not hasattr(clone(fitted), "mixture_")
    with pytest.raises(NotFittedError, match="call fit"):
        predictor.predict(np.zeros((100, 12)))
    again = WindowPredictor(random_state=0).fit(synthetic(60, seed=3))
    observed = synthetic(1, seed=50)[0].frames[:110]
    np.testing.assert_array_equal(again.predict(observed).covariances, fitted.predict(observed).covariances)


def test_predictions_start_at_the_last_frame_and_are_positive_definite(fitted):
    motion = synthetic(1, seed=77)[0]
    for end in (100, 115, motion.n_frames):
        prediction = fitted.predict(motion.frames[:end], horizon=20, dt=0.1)
        assert prediction.means.shape == (20, 11, 3)
        np.testing.assert_allclose(prediction.means[0, :4], motion.joints[end - 1], atol=1e-12)
        assert np.all(np.linalg.eigvalsh(prediction.covariances) > 0)


def test_other_time_steps_interpolate_the_learnt_grid(fitted):
    frames = synthetic(1, seed=78)[0].frames[:105]
    coarse, fine = fitted.predict(frames, horizon=20, dt=0.1), fitted.predict(frames, horizon=39, dt=0.05)
    np.testing.assert_allclose(fine.means[::2], coarse.means, atol=1e-12)
    np.testing.assert_allclose(fine.means[1], 0.5 * (coarse.means[0] + coarse.means[1]), atol=1e-12)
    # Past the horizon learnt (2 s), the last sample is held.
    long = fitted.predict(frames, horizon=30, dt=0.1)
    np.testing.assert_allclose(long.means[-1], long.means[21], atol=1e-12)


def test_from_any_moment_it_beats_holding_the_last_frame_while_the_arm_moves(training, fitted):
    reference = ConstantPosition().fit(training)
    test = synthetic(20, seed=99)
    for end in (100, 110, 120):
        window = np.mean([palm_fde(fitted, m, end) for m in test])
        held = np.mean([palm_fde(reference, m, end) for m in test])
        assert window < 0.8 * held, (end, window, held)


def test_a_person_at_rest_holding_or_reaching_again_gets_a_sensible_prediction(training, fitted):
    first, second = synthetic(2, seed=101)
    # Holding after the reach: the prediction stays within a few centimetres.
    prediction = fitted.predict(first.still().frames, horizon=20, dt=0.1)
    assert np.linalg.norm(prediction.means[:, :4] - first.joints[-1], axis=2).max() < 0.05
    # At rest in the pose every training reach starts from: a reach may begin, and the prediction
    # goes no farther than the training reaches went.
    rest = Motion("rest", np.repeat(first.frames[:1], 120, axis=0))
    prediction = fitted.predict(rest.frames, horizon=20, dt=0.1)
    travel = max(np.linalg.norm(m.joints[-1, 3] - m.joints[0, 3]) for m in training)
    assert np.linalg.norm(prediction.means[:, 3] - rest.joints[-1, 3], axis=1).max() < travel
    # Reaching again after a hold: the prediction moves on, in the direction the palm is moving.
    again = first.followed_by(second, at=first.n_frames, resume=0, blend=30, hold=100)
    end = first.n_frames + 100 + 60
    prediction = fitted.predict(again.frames[:end], horizon=20, dt=0.1)
    heading = again.joints[end - 1, 3] - again.joints[end - 11, 3]
    assert np.dot(prediction.means[-1, 3] - prediction.means[0, 3], heading) > 0


def test_calibrated_ellipsoids_cover_95_percent_of_unseen_motion(training):
    def coverage(predictor):
        # Windows ending while the palm moves (faster than REACH_SPEED over the last 0.1 s): in
        # the synthetic holds the errors are below the 1 mm covariance floor, which covers them
        # all whatever the calibration.
        inside = []
        for motion in synthetic(30, seed=123):
            for end in range(100, motion.n_frames, 10):
                if np.linalg.norm(motion.frames[end - 1, 9:12] - motion.frames[end - 11, 9:12]) < 0.1 * REACH_SPEED:
                    continue
                prediction = predictor.predict(motion.frames[:end], horizon=20, dt=0.1)
                truth = motion.joints[np.minimum(end - 1 + 10 * np.arange(1, 20), motion.n_frames - 1)]
                d = truth - prediction.means[1:, :4]
                inside.append(np.einsum("tja,tjab,tjb->tj", d, np.linalg.inv(prediction.covariances[1:, :4]), d) <= CHI2_95)
        return np.mean(inside)

    calibrated = WindowPredictor(random_state=0).fit(training)
    assert 0.90 <= coverage(calibrated) <= 0.99
    # Per speed bin and horizon step; the present (step 0) is known exactly.
    assert np.all(calibrated.scales_[:, 0] == 1.0) and np.all(calibrated.scales_ > 0)
    assert np.all((calibrated.shrinkage_ >= 0) & (calibrated.shrinkage_ <= 1)) and np.all(calibrated.shrinkage_[:, 0] == 1.0)

    # The shrinkage is the least-squares factor on the windows it was calibrated on: no other
    # factor fits them better.
    predictor = WindowPredictor(random_state=0, calibrate=False).fit(training[:45])
    predictor._calibrate(*predictor._held_out([predictor._windows([m]) for m in training], range(45), range(45, len(training))))
    states, speeds, futures = predictor._windows(training[45:])
    mean, _ = predictor._predict_grid(states, speeds)
    truth = futures.reshape(len(futures), -1, 4, 3)
    bins = np.digitize(speeds, predictor.speed_edges_)
    step = 10
    for b in range(len(predictor.speed_edges_) + 1):
        shrunk, true = mean[bins == b, step], truth[bins == b, step - 1]
        for factor in (0.9, 1.1):
            if 0 < predictor.shrinkage_[b, step] * factor <= 1:
                assert np.sum((true - shrunk) ** 2) <= np.sum((true - factor * shrunk) ** 2)


def test_bad_input(fitted):
    with pytest.raises(comoto.InputError, match="expected a non-empty sequence"):
        WindowPredictor().fit([])
    with pytest.raises(comoto.InputError, match="too few for a window"):
        WindowPredictor().fit([Motion("short", np.zeros((20, 12)))])
    with pytest.raises(comoto.InputError, match=r"calibration_folds: expected 2 to 2 \(one motion or more per fold\), got 4"):
        WindowPredictor().fit(synthetic(2, seed=0))
    with pytest.raises(comoto.InputError, match=r"observed: 90 frames, fewer than the 100 \(1 s\) a window needs"):
        fitted.predict(np.zeros((90, 12)))
    with pytest.raises(comoto.InputError, match=r"observed: expected shape \(n_frames, 12\)"):
        fitted.predict(np.zeros((100, 9)))
    frames = np.ones((100, 12))
    frames[-2, 3] = np.nan
    with pytest.raises(comoto.InputError, match="latest frames contain NaN"):
        fitted.predict(frames)
    with pytest.raises(comoto.InputError, match="dt: expected a positive number"):
        fitted.predict(np.ones((100, 12)), dt=0.0)
    with pytest.raises(comoto.InputError, match="horizon: expected a positive integer"):
        fitted.predict(np.ones((100, 12)), horizon=0)
