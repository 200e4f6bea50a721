"""Receding-horizon CoMOTO: what it plans against a person who stays away, steps in, or is
tracked from another thread, and what it refuses."""

import gc
import threading

import numpy as np
import pytest

import comoto
from comoto import metrics
from comoto.human import ConstantPosition, synthetic
from comoto import RecedingHorizon, realtime
from comoto.realtime import USABLE
from comoto.scenarios import paper_scenarios
from comoto.sim import run_closed_loop
from conftest import Q_FAR

START = paper_scenarios()[1].start


@pytest.fixture(scope="module")
def robot():
    return comoto.Robot.iiwa14()


@pytest.fixture(scope="module")
def predictor():
    return ConstantPosition().fit(synthetic(20, seed=0))


def arm_at(palm, shoulder=(1.2, 0.9, 0.6)):
    """A tracker frame (base frame): the right arm from ``shoulder`` pointing at ``palm``."""
    shoulder, palm = np.asarray(shoulder, dtype=float), np.asarray(palm, dtype=float)
    return np.concatenate([shoulder + (palm - shoulder) * s for s in (0.0, 0.45, 0.85, 1.0)])


def loop_for(robot, predictor, settings={}, **kwargs):
    planner = comoto.Planner(robot, weights=comoto.Weights(visibility=None, legibility=None), **settings)
    return RecedingHorizon(planner, predictor, Q_FAR, **kwargs)


def frames_of(palms, t0=-1.0, hz=100.0, shoulder=(1.2, 0.9, 0.6)):
    """Times and frames of an arm whose palm goes through ``palms`` (one per frame from ``t0``)."""
    return t0 + np.arange(len(palms)) / hz, np.array([arm_at(p, shoulder) for p in palms])


def test_the_loop_steps_with_the_start_up_heap_kept_from_the_garbage_collector(robot, predictor):
    # A full collection of a loaded process's heap takes most of a period.
    times, frames = frames_of([(100.0, 100.0, 0.5)] * 150, shoulder=(100.3, 100.3, 0.8))
    loop, frozen = loop_for(robot, predictor), []
    step = loop.step

    def recorded(*args):
        frozen.append(gc.get_freeze_count())
        return step(*args)

    loop.step = recorded
    before = gc.get_freeze_count()
    run_closed_loop(loop, START, times, frames, duration=0.2, execution="kinematic")
    assert len(frozen) == 4 and min(frozen) > before
    assert gc.get_freeze_count() == before


def test_a_person_far_away_gives_the_one_shot_plan(robot, predictor):
    # So far that the distance term is nothing beside the others.
    far = [(100.0, 100.0, 0.5)] * 700
    times, frames = frames_of(far, shoulder=(100.3, 100.3, 0.8))
    # Converged tightly, so that what differs is the loop, not where each solve stopped.
    loop = loop_for(robot, predictor, settings={"min_approx_improve_frac": 1e-6, "min_approx_improve": 1e-8}, deadline_fraction=1.0)
    run = run_closed_loop(loop, START, times, frames, duration=2.5, execution="kinematic")
    # (A loaded machine may cut a solve short: the loop then executes what it has.)
    assert all(c.status in USABLE + ("Kept", "Arrived") or c.status.startswith("Kept(") for c in run.commands), [c.status for c in run.commands]
    assert not any(c.held for c in run.commands)
    # The same objective planned once: a plan with a start velocity (at rest) counts the
    # accelerations at both ends, as every plan of the loop does.
    one_shot = loop.planner.plan(START, Q_FAR, predictor.predict(frames[:100], 20, 0.1), start_velocity=np.zeros(7))
    assert one_shot.success
    t = np.arange(0.0, 2.0, 0.01)
    executed, planned = run.trajectory()(t), one_shot.trajectory(t)
    # The tool takes the one-shot path to within 2 cm (each step samples the shorter horizon
    # afresh, its weights retimed); the joints differ more only in what the 7-joint arm can change
    # without moving its tool, which smoothness alone decides.
    tool = [[robot.fk(q, "tool0")[:3, 3] for q in qs] for qs in (executed, planned)]
    assert np.linalg.norm(np.subtract(*tool), axis=1).max() < 0.02
    assert np.abs(executed - planned).max() < 0.3
    np.testing.assert_allclose(executed[-1], Q_FAR, atol=1e-6)
    assert run.commands[-1].status == "Arrived"
    assert run.commands[-1].goal_time == pytest.approx(1.9)


def test_the_floor_blames_the_robot_for_its_commanded_motion_not_for_being_pushed(robot):
    # A person 5.5 cm above the tool of an arm commanded to hold still: pushed 1 cm up, towards
    # the person, and back, the executed arm closes in on them, but its command does not.
    q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])
    points = robot.cost_points()
    tool = robot.fk(q0, "tool0")[:3, 3]
    here = metrics.body_points(robot, points, q0[None])[0]

    def person_above(height):
        arm = tool + np.outer([0.6, 0.4, 0.2, 0.0], [0.0, 0.0, 1.0]) + [0.0, 0.0, height]
        return comoto.human.Skeleton().extend_means(arm[None])

    height = 0.3
    for _ in range(3):  # the separation grows one for one with the height
        height += 0.055 - metrics.separation(person_above(height), here)[0]
    person = np.repeat(person_above(height), 50, axis=0)
    commanded = np.repeat(q0[None], 50, axis=0)
    push = np.linalg.pinv(robot.jacobian(q0, "tool0")[:3]) @ np.array([0.0, 0.0, 0.01])
    executed = commanded + np.sin(np.linspace(0, np.pi, 50))[:, None] * push
    separations = metrics.separation(person, metrics.body_points(robot, points, executed)[0])
    assert separations[0] == pytest.approx(0.055, abs=1e-4) and separations.min() < metrics.PROTECTIVE_DISTANCE_M
    robot_time, intrusion = metrics.protective_breaks(robot, points, executed, person, separations, commanded)
    assert robot_time == 0.0 and intrusion == pytest.approx(np.sum(separations[1:] < metrics.PROTECTIVE_DISTANCE_M) / 100)
    # Judged by the executed motion alone, the push towards the person would be the robot's.
    assert metrics.protective_breaks(robot, points, executed, person, separations)[0] > 0.0
    # Commanded to move the same way, it is.
    assert metrics.protective_breaks(robot, points, executed, person, separations, executed)[0] > 0.0


def test_a_person_stepping_into_the_path_makes_the_loop_hold_and_never_break_the_floor(robot, predictor):
    loop = loop_for(robot, predictor)
    nominal = loop.planner.nominal(START, Q_FAR).trajectory
    # The palm starts far and, from 0.3 s on, moves in 0.2 s to where the nominal's tool is at 1.2 s.
    in_path = robot.fk(nominal(1.2), "tool0")[:3, 3]
    far = np.array([1.2, 1.4, 0.5])
    s = np.clip((np.arange(-100, 600) / 100 - 0.3) / 0.2, 0, 1)[:, None]
    palms = far + (in_path - far) * s
    times, frames = frames_of(palms)
    person = np.array([comoto.human.Skeleton().extend_means(f.reshape(1, 4, 3))[0] for f in frames[100:]])
    run = run_closed_loop(loop, START, times, frames, person=person, duration=5.0, execution="kinematic")
    q = run.trajectory()(np.arange(len(person)) / 100)
    separations = metrics.trajectory_metrics(robot, robot.cost_points(), q, person, np.zeros(3))[1]
    robot_time, _ = metrics.protective_breaks(robot, robot.cost_points(), q, person, separations)
    assert robot_time == 0.0
    # The one-shot nominal goes through the person.
    q_nominal = nominal(np.arange(len(person)) / 100)
    nominal_separation = metrics.trajectory_metrics(robot, robot.cost_points(), q_nominal, person, np.zeros(3))[1]
    assert nominal_separation.min() < metrics.PROTECTIVE_DISTANCE_M < separations.min()
    # The loop held the arm or went around the person. Every command keeps the arm's limits; a
    # hold moves the arrival later by the time held.
    for command in run.commands:
        command.trajectory.check_limits(robot.lower_limits - 1e-4, robot.upper_limits + 1e-4, robot.velocity_limits)
    held = sum(c.held for c in run.commands) * loop.period
    assert run.commands[-1].goal_time >= 1.9 + held - 1e-9


def test_a_person_walking_into_the_path_is_kept_off_although_the_predictor_says_they_stay(robot, predictor):
    # The palm walks at 0.6 m/s for 1 s to where the nominal's tool is at 0.8 s, and stays; the
    # predictor holds them where last seen. Guarded by the predicted person alone, the arm's own
    # motion took it under the floor for 0.19 s (to a separation of -3.6 cm).
    loop = loop_for(robot, predictor)
    nominal = loop.planner.nominal(START, Q_FAR).trajectory
    meet = robot.fk(nominal(0.8), "tool0")[:3, 3]
    start = meet + np.array([0.0, 0.6, 0.0])
    s = np.clip(np.arange(-100, 500) / 100 + 0.2, 0, 1)[:, None]
    times, frames = frames_of(start + (meet - start) * s)
    person = np.array([comoto.human.Skeleton().extend_means(f.reshape(1, 4, 3))[0] for f in frames[100:]])
    run = run_closed_loop(loop, START, times, frames, person=person, duration=4.0, execution="kinematic")
    q = run.trajectory()(np.arange(len(person)) / 100)
    separations = metrics.trajectory_metrics(robot, robot.cost_points(), q, person, np.zeros(3))[1]
    assert metrics.protective_breaks(robot, robot.cost_points(), q, person, separations) == (0.0, 0.0)
    assert separations.min() > metrics.PROTECTIVE_DISTANCE_M
    assert any(c.held for c in run.commands)


def test_a_person_who_stays_in_the_path_is_gone_around_after_a_wait(robot, predictor, monkeypatch):
    nominal = comoto.Planner(robot).nominal(START, Q_FAR).trajectory
    in_path = robot.fk(nominal(1.2), "tool0")[:3, 3]
    times, frames = frames_of([in_path] * 700)  # standing still, the palm where the nominal's tool is at 1.2 s
    person = np.array([comoto.human.Skeleton().extend_means(f.reshape(1, 4, 3))[0] for f in frames[100:]])

    def run_loop():
        # A floor of 8 cm, which the plans by the distance cost alone do not keep from this person
        # (measured: held from 0.95 s to the end), and a go-around clearance of 12 cm, which plans
        # can keep (around from 3 s); whole periods to solve, so that a loaded machine changes less.
        loop = loop_for(robot, predictor, protective_distance=0.08, deadline_fraction=1.0)
        run = run_closed_loop(loop, START, times, frames, person=person, duration=5.0, execution="kinematic")
        q = run.trajectory()(np.arange(len(person)) / 100)
        separations = metrics.trajectory_metrics(robot, robot.cost_points(), q, person, np.zeros(3))[1]
        return run, separations, metrics.protective_breaks(robot, robot.cost_points(), q, person, separations)[0]

    run, separations, robot_time = run_loop()
    held = [c.time for c in run.commands if c.held]
    # It waits first, then goes around the person, within the floor, and arrives.
    assert held and held[-1] - held[0] >= realtime.GO_AROUND_AFTER - 1e-9
    assert run.commands[-1].status == "Arrived" and robot_time == 0.0 and separations.min() > 0.08
    # Waiting alone holds the arm for good.
    monkeypatch.setattr(realtime, "GO_AROUND_AFTER", np.inf)
    run, _, robot_time = run_loop()
    assert run.commands[-1].held and run.commands[-1].status != "Arrived" and robot_time == 0.0


def test_a_clearance_keeps_the_arm_further_from_a_person_in_its_path(robot, predictor):
    nominal = comoto.Planner(robot).nominal(START, Q_FAR).trajectory
    in_path = robot.fk(nominal(1.2), "tool0")[:3, 3]
    times, frames = frames_of([in_path] * 700)  # the palm where the nominal's tool is at 1.2 s
    person = np.array([comoto.human.Skeleton().extend_means(f.reshape(1, 4, 3))[0] for f in frames[100:]])
    closest = {}
    for clearance in (None, 0.15):
        loop = loop_for(robot, predictor, clearance=clearance)
        run = run_closed_loop(loop, START, times, frames, person=person, duration=4.0, execution="kinematic")
        q = run.trajectory()(np.arange(len(person)) / 100)
        separations = metrics.trajectory_metrics(robot, robot.cost_points(), q, person, np.zeros(3))[1]
        closest[clearance] = separations.min()
        assert metrics.protective_breaks(robot, robot.cost_points(), q, person, separations)[0] == 0.0
    # Measured: 5.2 cm with the distance cost alone (held, then around at the go-around's clearance),
    # 16 cm with the constraint.
    assert closest[0.15] > closest[None] + 0.03 and closest[0.15] > 0.15 - 0.02, closest


def test_observe_and_step_from_two_threads(robot, predictor):
    loop = loop_for(robot, predictor)
    for k in range(100):
        loop.observe(-1.0 + k / 100, arm_at((2.0, 2.0, 0.5)))
    errors, ticks = [], 1000

    def track():
        try:
            for k in range(ticks):
                loop.observe(k / 100, arm_at((2.0, 2.0 - k / 1000, 0.5)))
        except Exception as error:  # reported below
            errors.append(error)

    tracker = threading.Thread(target=track)
    tracker.start()
    q, qd, commands = START, None, []
    for k in range(ticks):
        command = loop.step(k / 100 - 0.005, q, qd)
        q, qd, _ = command.trajectory.state(k / 100 + 0.005)
        commands.append(command)
    tracker.join()
    assert not errors
    assert len(commands) == ticks and all(np.isfinite(c.min_separation) for c in commands)
    np.testing.assert_allclose(q, Q_FAR, atol=1e-6)


@pytest.mark.parametrize("call, message", [
    (lambda loop: loop.observe(-0.5, arm_at((2, 2, 0.5))), "not after the last observed frame"),
    (lambda loop: loop.observe(0.1, np.full(12, np.nan)), "NaN"),
    (lambda loop: loop.observe(0.1, np.zeros(9)), r"shape \(12,\)"),
    (lambda loop: loop.observe(float("nan"), arm_at((2, 2, 0.5))), "finite number of seconds"),
    (lambda loop: loop.step(0.0, START), "before the last step"),
    (lambda loop: loop.step(0.2, START + np.array([0, 0, 0, -1.0, 0, 0, 0])), "outside its limits"),
    (lambda loop: loop.step(0.2, START, np.full(7, 10.0)), "beyond its velocity limit"),
    (lambda loop: loop.step(0.2, START[:6]), r"shape \(7,\)"),
])
def test_bad_input_raises_and_leaves_the_loop_as_it_was(robot, predictor, call, message):
    loop = loop_for(robot, predictor)
    for k in range(100):
        loop.observe(-1.0 + k / 100, arm_at((2.0, 2.0, 0.5)))
    loop.step(0.05, START)
    before = loop.step(0.1, START)
    with pytest.raises(comoto.InputError, match=message):
        call(loop)
    # Nothing changed: the next step goes on from the last good one.
    after = loop.step(0.15, *before.trajectory.state(0.15)[:2])
    assert after.goal_time == pytest.approx(before.goal_time)


def test_step_before_any_frame_asks_for_one(robot, predictor):
    with pytest.raises(comoto.InputError, match="observe the person"):
        loop_for(robot, predictor).step(0.0, START)


def test_constant_position_covariance_grows_with_the_horizon_and_matches_its_residuals():
    # A motion at constant velocity v: holding its frame is wrong by v * h after h seconds.
    v = np.array([0.3, 0.0, 0.0])
    frames = np.tile(np.arange(300)[:, None] / 100 * v, 4)
    fitted = ConstantPosition(max_horizon_s=1.0, window_step=1).fit([comoto.human.Motion("line", frames)])
    predicted = fitted.predict(frames[:50], horizon=6, dt=0.2)
    palm_x = predicted.covariances[:, 3, 0, 0]
    np.testing.assert_allclose(palm_x, (v[0] * np.arange(6) * 0.2) ** 2 + 1e-6, rtol=1e-9)
    np.testing.assert_allclose(predicted.means[:, 3], np.repeat(frames[49, 9:][None], 6, axis=0))
    now = ConstantPosition("current", max_horizon_s=1.0, window_step=1).fit([comoto.human.Motion("line", frames)])
    np.testing.assert_allclose(now.predict(frames[:50], 6, 0.2).covariances[:, 3, 0, 0], (v[0] * 0.1) ** 2 + 1e-6, rtol=1e-9)
    with pytest.raises(comoto.InputError, match="covariance"):
        ConstantPosition("maybe").fit([comoto.human.Motion("line", frames)])


def test_warm_starts_need_fewer_subproblems_than_cold_ones_on_shifted_suite_problems():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
    import suite

    period, warm, cold = 0.05, [], []
    for problem in suite.make_suite(seed=5, n20=6, n100=0)[0]:
        planner = suite.planner_for(problem)
        first = suite.plan(planner, problem).trajectory
        # 50 ms on: the robot along its plan, the same goal time, the person's prediction moved on.
        remaining = first.duration - period
        times = period + np.linspace(0.0, remaining, 20)
        later = planner.with_settings(dt=remaining / 19)
        index = np.clip(np.round(times / problem.dt).astype(int), 0, problem.timesteps - 1)
        human = comoto.HumanPrediction(times - period, problem.human.means[index], problem.human.covariances[index])
        q, qd, _ = first.state(period)
        nominal = planner.nominal(problem.start, problem.goal, obstacles=problem.obstacles).trajectory(times)
        scene = {"nominal": nominal, "target_object": suite.TARGET, "candidate_goals": suite.GOALS, "obstacles": problem.obstacles,
                 "start_velocity": qd}
        results = [later.plan(q, problem.goal, human, initial=initial, **scene) for initial in (first(times), None)]
        assert all(r.success for r in results), [r.status for r in results]
        warm.append(results[0].qp_solves)
        cold.append(results[1].qp_solves)
    assert all(w <= c for w, c in zip(warm, cold)) and sum(warm) < sum(cold), (warm, cold)
