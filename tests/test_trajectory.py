"""comoto.Trajectory against independent references: finite differences of its own samples, a
brute-force search of its extremes, and the spline conditions it is defined by."""

import numpy as np
import pytest

import comoto

RNG = np.random.default_rng(7)


@pytest.fixture
def wiggle():
    positions = np.cumsum(RNG.normal(0, 0.2, size=(12, 3)), axis=0)
    return comoto.Trajectory.from_array(positions, 0.1, ["a", "b", "c"])


def test_it_passes_the_waypoints_with_central_difference_velocities_at_rest_at_both_ends(wiggle):
    np.testing.assert_allclose(wiggle(wiggle.times), wiggle.positions, atol=1e-12)
    np.testing.assert_allclose(wiggle.velocities[[0, -1]], 0.0, atol=1e-12)
    q, h = wiggle.positions, 0.1
    np.testing.assert_allclose(wiggle.velocities[1:-1], (q[2:] - q[:-2]) / (2 * h), atol=1e-9)
    eps = 1e-9
    inner = wiggle.times[1:-1]
    np.testing.assert_allclose(wiggle(inner - eps, 1), wiggle(inner + eps, 1), atol=1e-6)
    # Velocities and accelerations are the derivatives of the positions.
    t = np.linspace(0.01, 1.09, 50) + 0.003  # off the waypoints, where acceleration may jump
    h = 1e-6
    np.testing.assert_allclose(wiggle(t, 1), (wiggle(t + h) - wiggle(t - h)) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(wiggle(t, 2), (wiggle(t + h, 1) - wiggle(t - h, 1)) / (2 * h), atol=1e-5)


def test_it_holds_the_ends_outside_its_times(wiggle):
    np.testing.assert_array_equal(wiggle([-1.0, 5.0]), wiggle.positions[[0, -1]])
    np.testing.assert_array_equal(wiggle([-1.0, 5.0], 1), 0.0)


def test_extremes_and_peak_ratios_match_a_dense_search(wiggle):
    # Acceleration may jump at a waypoint: its extremes there are the limits from either side.
    t = np.union1d(np.linspace(wiggle.times[0], wiggle.times[-1], 200_001), np.r_[wiggle.times, wiggle.times[1:] - 1e-12])
    for derivative in (0, 1, 2):
        lo, t_lo, hi, t_hi = wiggle.extremes(derivative)
        dense = wiggle(t, derivative)
        np.testing.assert_allclose(lo, dense.min(axis=0), atol=1e-6)
        np.testing.assert_allclose(hi, dense.max(axis=0), atol=1e-6)
        np.testing.assert_allclose(wiggle(t_hi, derivative)[np.arange(3), np.arange(3)], hi, atol=1e-9)
    limits = np.array([1.0, 2.0, 4.0])
    np.testing.assert_allclose(wiggle.peak_ratio(limits), np.abs(wiggle(t, 1)).max(axis=0) / limits, rtol=1e-6)


def test_sampling_and_arrays(wiggle):
    t, q, qd, qdd = wiggle.sample(1000)
    assert len(t) == 1101 and t[-1] == pytest.approx(1.1)
    np.testing.assert_allclose(q, wiggle(t))
    back = comoto.Trajectory.from_array(wiggle.to_array(), 0.1, wiggle.joint_names)
    np.testing.assert_allclose(back(t, 2), qdd)


def test_check_limits_names_the_joint_and_the_time(wiggle):
    lo, _, hi, t_hi = wiggle.extremes(0)
    wiggle.check_limits(lower=lo - 1e-3, upper=hi + 1e-3)
    upper = hi + 1e-3
    upper[1] = hi[1] - 1e-3
    with pytest.raises(comoto.InputError, match=rf"joint 'b' position .* at t = {t_hi[1]:.3f} s"):
        wiggle.check_limits(upper=upper)
    peak = wiggle.peak_ratio(np.ones(3))
    with pytest.raises(comoto.InputError, match="joint 'c' velocity"):
        wiggle.check_limits(velocity=np.r_[peak[:2] * 1.1, peak[2] * 0.9])


def test_bad_input_is_refused():
    with pytest.raises(comoto.InputError, match="times"):
        comoto.Trajectory([0.0, 0.0], np.zeros((2, 1)))
    with pytest.raises(comoto.InputError, match="positions"):
        comoto.Trajectory([0.0, 1.0], np.zeros((3, 1)))
    with pytest.raises(comoto.InputError, match="joint_names"):
        comoto.Trajectory([0.0, 1.0], np.zeros((2, 2)), ["a"])


def test_state_is_the_spline_at_one_time(wiggle):
    for t in (-1.0, 0.0, 0.05, 0.1, 0.37, 1.1, 3.0):
        for derivative, value in enumerate(wiggle.state(t)):
            np.testing.assert_allclose(value, wiggle(t, derivative), atol=1e-9)


def test_export_round_trips_and_uses_the_ros_layout(tmp_path):
    times = np.array([0.5, 0.6, 0.75, 1.0])
    positions = np.array([[0.0, 1.0], [0.1, 0.9], [0.3, 0.5], [0.35, 0.4]])
    trajectory = comoto.Trajectory(times, positions, ["a", "b"])
    message = trajectory.to_joint_trajectory()
    assert message["joint_names"] == ["a", "b"] and len(message["points"]) == 4
    assert message["points"][2]["time_from_start"] == {"sec": 0, "nanosec": 250_000_000}
    np.testing.assert_allclose(message["points"][1]["velocities"], trajectory(0.6, 1))
    trajectory.to_json(tmp_path / "plan.json")
    again = comoto.Trajectory.from_json(tmp_path / "plan.json")
    np.testing.assert_allclose(again.times, times, atol=1e-9)
    t = np.linspace(0.4, 1.1, 50)
    np.testing.assert_allclose(again(t), trajectory(t), atol=1e-12)
    assert again.joint_names == ("a", "b")
    trajectory.to_csv(tmp_path / "plan.csv")
    rows = np.loadtxt(tmp_path / "plan.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(rows[:, 0], times)
    np.testing.assert_array_equal(rows[:, 1:3], positions)
    np.testing.assert_allclose(rows[:, 3:5], trajectory.velocities)
    assert (tmp_path / "plan.csv").read_text().splitlines()[0] == "time,a,b,a_velocity,b_velocity,a_acceleration,b_acceleration"
    (tmp_path / "bad.json").write_text('{"points": 3}')
    with pytest.raises(comoto.InputError, match="not a joint trajectory"):
        comoto.Trajectory.from_json(tmp_path / "bad.json")
