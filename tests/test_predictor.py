"""The reach predictor: Gaussian mixture regression against a brute-force conditional, the
scikit-learn conventions, predictions and bad input."""

import numpy as np
import pytest
from scipy.stats import multivariate_normal
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.mixture import GaussianMixture

import comoto
from comoto.human import Motion, ReachPredictor, gmr, synthetic


def brute_force_conditional(gmm, inputs):
    """p(x | inputs) of a fitted mixture whose first dimensions are the inputs, from each
    component's precision matrix and the marginal densities of the inputs: the exact mean and
    covariance of the conditional mixture."""
    inputs = np.atleast_1d(inputs)
    d = len(inputs)
    responsibilities, means, covariances = [], [], []
    for w, mu, sigma in zip(gmm.weights_, gmm.means_, gmm.covariances_):
        precision = np.linalg.inv(sigma)
        cov = np.linalg.inv(precision[d:, d:])
        means.append(mu[d:] - cov @ precision[d:, :d] @ (inputs - mu[:d]))
        covariances.append(cov)
        responsibilities.append(w * multivariate_normal(mu[:d], sigma[:d, :d]).pdf(inputs))
    beta = np.array(responsibilities) / np.sum(responsibilities)
    mean = np.einsum("k,ka->a", beta, means)
    second = sum(b * (c + np.outer(m, m)) for b, c, m in zip(beta, covariances, means))
    return beta, np.array(means), np.array(covariances), mean, second - np.outer(mean, mean)


def test_gmr_matches_the_brute_force_conditional(rng):
    data = np.hstack([rng.uniform(0, 200, (600, 1)), rng.normal(size=(600, 4))])
    data[:, 1:] += np.sin(data[:, :1] / 30)
    gmm = GaussianMixture(3, random_state=0).fit(data)
    tau = np.array([5.0, 80.0, 150.0])
    mean, cov_mixture = gmr(gmm.weights_, gmm.means_, gmm.covariances_, tau, cov_mode="mixture")
    _, cov_calinon = gmr(gmm.weights_, gmm.means_, gmm.covariances_, tau, cov_mode="calinon")
    for i, t in enumerate(tau):
        beta, _, component_covariances, expected_mean, expected_cov = brute_force_conditional(gmm, t)
        np.testing.assert_allclose(mean[i], expected_mean, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(cov_mixture[i], expected_cov, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(cov_calinon[i], np.einsum("k,kab->ab", beta**2, component_covariances), rtol=1e-9, atol=1e-12)


def test_gmr_on_several_inputs_matches_the_brute_force_conditional(rng):
    data = rng.normal(size=(800, 5))
    data[:, 2:] += np.sin(data[:, :1]) + 0.5 * data[:, 1:2] ** 2
    gmm = GaussianMixture(4, random_state=0).fit(data)
    inputs = np.array([[0.0, 0.0], [1.0, -0.5], [-2.0, 1.5]])
    mean, covariance = gmr(gmm.weights_, gmm.means_, gmm.covariances_, inputs, cov_mode="mixture")
    for i, x in enumerate(inputs):
        *_, expected_mean, expected_cov = brute_force_conditional(gmm, x)
        np.testing.assert_allclose(mean[i], expected_mean, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(covariance[i], expected_cov, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def training():
    reaches = synthetic(30, seed=3)
    return reaches + [m.still() for m in reaches]


@pytest.fixture(scope="module")
def fitted(training):
    return ReachPredictor(random_state=0).fit(training)


def test_estimator_conventions(fitted):
    predictor = ReachPredictor(n_arm_components=2, random_state=1)
    assert predictor.get_params()["n_arm_components"] == 2
    assert clone(predictor).get_params() == predictor.get_params()
    assert not hasattr(clone(fitted), "classes_")
    with pytest.raises(NotFittedError, match="call fit"):
        predictor.predict(np.zeros((100, 12)))


def test_prediction_shapes_classes_and_accuracy(fitted):
    test = synthetic(6, seed=99)
    for motion in test:
        assert fitted.classify(motion.frames[:100]) == "reach"
        assert fitted.classify(motion.still().frames[:100]) == "still"
        prediction = fitted.predict(motion.frames[:100], horizon=20, dt=0.1)
        assert isinstance(prediction, comoto.HumanPrediction)
        assert prediction.means.shape == (20, 11, 3) and prediction.covariances.shape == (20, 11, 3, 3)
        np.testing.assert_allclose(prediction.times, np.arange(20) * 0.1)
        # It starts at the last observation, and every covariance is positive definite.
        np.testing.assert_allclose(prediction.means[0, :4], motion.joints[99], atol=1e-12)
        assert np.all(np.linalg.eigvalsh(prediction.covariances) > 0)
        truth = motion.joints[np.minimum(99 + np.arange(20) * 10, motion.n_frames - 1), 3]
        assert np.linalg.norm(prediction.means[-1, 3] - truth[-1]) < 0.15


def test_seeded_fits_agree_and_save_load_round_trips(training, fitted, tmp_path):
    again = ReachPredictor(random_state=0).fit(training)
    observed = training[0].frames[:100]
    np.testing.assert_array_equal(again.predict(observed).means, fitted.predict(observed).means)
    fitted.save(tmp_path / "predictor.pkl")
    loaded = ReachPredictor.load(tmp_path / "predictor.pkl")
    np.testing.assert_array_equal(loaded.predict(observed).covariances, fitted.predict(observed).covariances)


def test_online_mode_grows_a_library(training):
    predictor = ReachPredictor(mode="online", random_state=0).fit(training[:8] + training[30:38])
    assert len(predictor.classes_) >= 1
    assert sum(len(c["kinds"]) for c in predictor.classes_) == 16
    prediction = predictor.predict(training[0].frames[:100])
    assert prediction.means.shape == (20, 11, 3)


def test_bad_input(fitted):
    with pytest.raises(comoto.InputError, match="training set is empty"):
        ReachPredictor().fit([])
    with pytest.raises(comoto.InputError, match="fewer than n_observed"):
        ReachPredictor().fit([Motion("short", np.zeros((50, 12)))])
    with pytest.raises(comoto.InputError, match=r"motions\[0\]: expected a comoto.human.Motion"):
        ReachPredictor().fit([np.zeros((150, 12))])
    with pytest.raises(comoto.InputError, match="observed: 60 frames, fewer than n_observed = 100"):
        fitted.predict(np.zeros((60, 12)))
    with pytest.raises(comoto.InputError, match=r"observed: expected shape \(n_frames, 12\)"):
        fitted.predict(np.zeros((100, 9)))
    nan = np.ones((100, 12))
    nan[3, 3] = np.nan
    with pytest.raises(comoto.InputError, match="observed: contains NaN"):
        fitted.predict(nan)
    with pytest.raises(comoto.InputError, match="dt: must be a positive multiple of 0.01 s"):
        fitted.predict(np.ones((100, 12)), dt=0.015)
    with pytest.raises(comoto.InputError, match="mode"):
        ReachPredictor(mode="magic").fit(synthetic(1))


def test_evaluation_scores_only_what_follows_the_observation():
    """A predictor exact at the last observed frame and 10 cm off after it: 10 cm of error and no
    coverage; scoring its first sample too would give 9.5 cm and 5 %."""
    from comoto.human import evaluate_predictor, synthetic

    class Offset:
        n_observed = 100

        def predict(self, observed, horizon=20, dt=0.1):
            motion = by_first_frame[np.asarray(observed)[0].tobytes()]
            index = np.minimum(99 + np.arange(horizon) * 10, motion.n_frames - 1)
            means = np.zeros((horizon, 11, 3))
            means[:, :4] = motion.joints[index] + [0.1, 0.0, 0.0]
            means[0, :4] = motion.joints[99]
            return comoto.HumanPrediction(np.arange(horizon) * dt, means, np.tile(np.eye(3) * 1e-6, (horizon, 11, 1, 1)))

        def classify(self, observed):
            return "still" if np.ptp(observed, axis=0).max() < 0.05 else "reach"

    motions = synthetic(3, seed=4)
    by_first_frame = {m.frames[0].tobytes(): m for m in motions}
    figures = evaluate_predictor(Offset(), motions)
    assert figures["palm_ade"] == pytest.approx(0.1) and figures["palm_fde"] == pytest.approx(0.1)
    assert figures["coverage_95"] == 0.0 and figures["classification_accuracy"] == 1.0
    assert figures["scored_samples"].startswith("1 to 19")


def test_a_reach_ends_when_its_palm_slows_below_5_cm_per_s_for_good():
    from comoto.human import ConstantPosition, Motion, evaluate_predictor, reach_end

    def moving_until(stop, n_frames=300):
        # The palm moves 2 mm a frame (0.2 m/s) until frame ``stop``, then holds.
        frames = np.tile([0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.5, 0.0, 0.0, 0.6, 0.0, 0.0], (n_frames, 1))
        frames[:, 9] += 0.002 * np.minimum(np.arange(n_frames), stop)
        return Motion(f"until {stop}", frames)

    # The last 0.1 s faster than 5 cm/s (over 5 mm) starts at frame stop - 3 and ends at stop + 7.
    assert reach_end(moving_until(80)) == 88
    assert reach_end(moving_until(0)) == 0
    motions = [moving_until(80), moving_until(200)]
    predictor = ConstantPosition().fit(motions)
    assert evaluate_predictor(predictor, motions, window_end=150)["n_test"] == 2
    assert evaluate_predictor(predictor, motions, window_end=150, reaching=True)["n_test"] == 1
    with pytest.raises(ValueError, match="and reaches beyond them"):
        evaluate_predictor(predictor, motions, window_end=250, reaching=True)


def test_predict_eval_cross_validates_beside_the_constant_position_reference(recorded_dir, tmp_path, capsys):
    import json

    from comoto.cli import main

    out = tmp_path / "figures.json"
    plot = tmp_path / "moments.png"
    assert main(["predict-eval", "--train", str(recorded_dir), "--test", str(recorded_dir), "--folds", "2", "--n-train", "30",
                 "--json", str(out), "--from-any-moment", "--max-window-end", "1.25", "--plot", str(plot)]) == 0
    printed = capsys.readouterr().out
    assert "fold 2/2" in printed and "constant position" in printed and "window GMR" in printed and "from any moment" in printed
    assert plot.stat().st_size > 10_000
    figures = json.loads(out.read_text())
    assert figures["folds"] == 2 and len(figures["per_fold"]["gmm"]) == 2
    # Each reach is a test reach once: the folds' test sets make up the folder.
    assert sum(f["n_test"] for f in figures["per_fold"]["gmm"]) == sum(f["n_test"] for f in figures["per_fold"]["constant-position"])
    assert figures["per_fold"]["constant-position"][0]["classification_accuracy"] is None
    for name in ("gmm", "window", "constant-position", "constant-velocity"):
        assert 0 < figures["summary"][name]["palm_fde"]["mean"] < 1.0
        assert set(figures["from_any_moment"][name]) == {"1.0", "1.25"}
    # From a later window, fewer reaches last long enough to be observed that far, and fewer of
    # them are still under way.
    assert figures["from_any_moment"]["window"]["1.25"]["n_test"]["mean"] <= figures["from_any_moment"]["window"]["1.0"]["n_test"]["mean"]
    for end in figures["from_any_moment_reaching"]["window"]:
        assert figures["from_any_moment_reaching"]["window"][end]["n_test"]["mean"] <= figures["from_any_moment"]["window"][end]["n_test"]["mean"]
    assert "only the reaches that go on past the window" in printed
    assert main(["predict-eval", "--train", str(recorded_dir), "--test", str(recorded_dir), "--folds", "1"]) == 2
    assert "--folds: cross-validation over one folder needs at least 2 folds" in capsys.readouterr().err


def test_the_mixture_density_matches_scipy_and_scikit_learn(rng):
    from scipy.stats import multivariate_normal
    from sklearn.mixture import GaussianMixture

    from comoto.human._predictor import log_density

    data = np.vstack([rng.normal(0, 1, (200, 4)), rng.normal(3, 0.5, (200, 4))])
    gmm = GaussianMixture(3, covariance_type="full", random_state=0).fit(data)
    rows = rng.normal(1, 2, (50, 4))
    mixture = sum(w * multivariate_normal(m, c).pdf(rows) for w, m, c in zip(gmm.weights_, gmm.means_, gmm.covariances_))
    np.testing.assert_allclose(log_density(gmm, rows), np.log(mixture), rtol=1e-10)
    np.testing.assert_allclose(log_density(gmm, rows), gmm.score_samples(rows), rtol=1e-12)
