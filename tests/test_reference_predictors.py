"""The constant-velocity reference against closed forms: exact on a motion at constant velocity,
and wrong by a known amount, which its covariance measures, on one at constant acceleration."""

import numpy as np
import pytest

import comoto
from comoto.human import ConstantVelocity, Motion


def line(acceleration, velocity=(0.3, 0.0, 0.0), n=300):
    """Every joint moving along x at ``velocity`` (m/s) with ``acceleration`` (m/s^2)."""
    t = np.arange(n)[:, None] / 100.0
    return np.tile(t * np.asarray(velocity) + 0.5 * t**2 * np.array([acceleration, 0.0, 0.0]), 4)


def test_constant_velocity_is_exact_at_constant_velocity():
    frames = line(0.0)
    fitted = ConstantVelocity(max_horizon_s=1.0, window_step=1).fit([Motion("line", frames)])
    predicted = fitted.predict(frames[:50], horizon=6, dt=0.2)
    truth = frames[49 + np.arange(6) * 20].reshape(6, 4, 3)
    np.testing.assert_allclose(predicted.means[:, :4], truth, atol=1e-12)
    np.testing.assert_allclose(predicted.covariances[:, 3], np.tile(np.eye(3) * 1e-6, (6, 1, 1)), atol=1e-12)


def test_its_error_at_constant_acceleration_is_the_closed_form_and_its_covariance_measures_it():
    a, lag = 0.5, 10  # m/s^2; frames
    frames = line(a)
    fitted = ConstantVelocity(lag_s=0.1, max_horizon_s=1.0, window_step=1).fit([Motion("accelerating", frames)])
    predicted = fitted.predict(frames[:100], horizon=6, dt=0.2)
    h = np.arange(6) * 20  # frames ahead
    # The backward difference lags the velocity by half its window: h frames ahead it is short by
    # a h (h + lag) / 2, in metres with a per frame squared.
    error = a / 100.0**2 * h * (h + lag) / 2
    truth = frames[99 + h].reshape(6, 4, 3)
    np.testing.assert_allclose(truth[:, 3, 0] - predicted.means[:, 3, 0], error, atol=1e-12)
    np.testing.assert_allclose(predicted.covariances[:, 3, 0, 0], error**2 + 1e-6, rtol=1e-9)


def test_bad_lag_and_short_windows_are_refused():
    frames = line(0.0)
    with pytest.raises(comoto.InputError, match="lag_s: expected at least one frame"):
        ConstantVelocity(lag_s=0.001).fit([Motion("line", frames)])
    fitted = ConstantVelocity().fit([Motion("line", frames)])
    with pytest.raises(comoto.InputError, match=r"n_frames >= 11"):
        fitted.predict(frames[:5])
