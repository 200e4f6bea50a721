"""The experiment: scenario files, metrics on hand-computed cases, the baselines on cases whose
answer is known, and `comoto evaluate` end to end."""

import json

import numpy as np
import pytest

import comoto
from comoto import baselines, experiment, metrics
from comoto.cli import main
from comoto.scenarios import SCENARIO_DIR, Scenario, ScenarioError, in_limit_start, paper_scenarios
from conftest import PAPER_LIMITS, Q_FAR, Q_START, reaching_person

SCENARIO = (SCENARIO_DIR / "reaching-far.toml").read_text()


def one_person_scenario(folder, person=""):
    """Reaching-far as scenario "one" with person 120 alone (and the fields ``person`` adds)."""
    path = folder / "one.toml"
    head, _, _ = SCENARIO.replace('name = "reaching-far"', 'name = "one"').partition("[[humans]]")
    path.write_text(head + "[[humans]]\ntrajectory = 120\nworld_offset = [-1.5, -0.4, 0.1]\n" + person)
    return path


def test_paper_scenarios_load():
    names = [s.name for s in paper_scenarios()]
    assert names == ["stationary", "reaching-far", "reaching-near"]
    near = Scenario.load(SCENARIO_DIR / "reaching-near.toml")
    np.testing.assert_allclose(near.goal, near.goals["near"])
    assert [h.trajectory for h in near.humans] == [120, 124, 144, 204, 240]
    np.testing.assert_allclose(near.to_base([0.0, 0.2, 0.83]), [0.5, 0.2, 0.08])


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda s: s.replace('goal = "far"\n', ""), "missing field 'goal'"),
        (lambda s: s.replace("robot_base = [-0.5, 0.0, 0.75]\n", ""), "missing field 'robot_base'"),
        (lambda s: s.replace("world_offset = [-1.5, -0.4, 0.1]\n", "", 1), r"missing field 'humans\[0\].world_offset'"),
        (lambda s: 'approaches = ["comoto", "teleport"]\n' + s, "unknown approache? 'teleport'"),
        (lambda s: 'metrics = ["dst", "fun"]\n' + s, "unknown metric 'fun'"),
        (lambda s: s.replace('goal = "far"', 'goal = "moon"'), "goal 'moon' is not one of the goals"),
        (lambda s: s.replace("start = [", "start = [1.0, "), "'start' must hold 7 finite numbers"),
    ],
)
def test_bad_scenario_files_name_the_field(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(edit(SCENARIO))
    with pytest.raises(ScenarioError, match=message):
        Scenario.load(path)


def test_separation_of_known_sphere_models():
    # Every human joint at the origin: the largest sphere is the neck-head one (0.20 m).
    human = np.zeros((1, 11, 3))
    robot = np.stack([np.array([1.0, 0.0, z]) for z in np.linspace(0, 0.6, 7)])[None]
    assert metrics.separation(human, robot)[0] == pytest.approx(1.0 - 0.20 - 0.15)
    # Moving the person's head 0.5 m towards the robot brings the neck-head spheres closer.
    human[0, 5] = [0.5, 0.0, 0.0]
    # The neck-head segment's spheres sit at 0, 0.05, ..., 0.45 m: the nearest is 0.55 m away.
    assert metrics.separation(human, robot)[0] == pytest.approx(0.55 - 0.20 - 0.15)


def brute_force_separation(human, robot):
    """The sphere models' separation by every pair of spheres, one sample at a time."""
    segments = tuple((i, i + 1) for i in range(robot.shape[1] - 1))
    out = []
    for h, r in zip(human, robot):
        hs = [(h[a] + k / n * (h[b] - h[a]), radius) for (a, b), n, radius in zip(metrics.HUMAN_SEGMENTS, metrics.HUMAN_SPHERES, metrics.HUMAN_RADII)
              for k in range(n)]
        rs = [r[a] + k / metrics.ROBOT_SPHERES * (r[b] - r[a]) for a, b in segments for k in range(metrics.ROBOT_SPHERES)]
        out.append(min(np.linalg.norm(c - rc) - radius for c, radius in hs for rc in rs) - metrics.ROBOT_RADIUS)
    return np.array(out)


def test_separation_matches_every_pair_of_spheres(rng):
    # Far apart, interleaved, and degenerate: coincident robot points, a zero-length human
    # segment, parallel segments.
    human = rng.normal(size=(24, 11, 3)) * 0.3
    robot = rng.normal(size=(24, 7, 3)) * 0.3 + np.repeat([[0.0, 0.0, 0.0], [1.5, 0.5, 0.0]], 12, axis=0)[:, None]
    robot[:4, 3] = robot[:4, 2]
    human[4:8, 1] = human[4:8, 0]
    robot[8:12, 1:4] = robot[8:12, :1] + np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    human[8:12, 2] = human[8:12, 1] + [1.0, 0.0, 0.0]
    np.testing.assert_allclose(metrics.separation(human, robot), brute_force_separation(human, robot), rtol=0, atol=1e-12)


def test_visibility_angle_and_dst_percentages():
    head = np.array([[0.0, 0.0, 1.0]])
    target = np.array([1.0, 0.0, 1.0])
    for degrees in (10, 45, 79, 81, 120):
        a = np.deg2rad(degrees)
        ee = head + [[np.cos(a), np.sin(a), 0.0]]
        assert metrics.angles(target, head, ee)[0] == pytest.approx(a)
    d = np.array([0.1, 0.3, 0.25, 0.19])
    assert 100.0 * np.mean(d > metrics.DST_THRESHOLD_M) == 50.0


def test_robot_timeline_follows_the_waypoints_and_holds_the_last():
    trajectory = np.linspace(0, 1, 20)[:, None] * np.ones(7)
    q = metrics.robot_timeline(comoto.Trajectory.from_array(trajectory, 0.1), 250)
    np.testing.assert_allclose(q[::10][:20], trajectory, atol=1e-12)
    np.testing.assert_allclose(q[190:], np.ones((60, 7)))


@pytest.fixture(scope="module")
def iiwa_points():
    robot = comoto.Robot.iiwa14()
    return robot, robot.cost_points()


def test_speed_adjusted_runs_at_full_speed_when_far_and_stops_in_the_way(iiwa_points):
    robot, points = iiwa_points
    nominal = comoto.Trajectory.from_array(np.linspace(Q_START, Q_FAR, 20), 0.1)
    far = np.full((200, 11, 3), 100.0)
    trajectory, reached = baselines.speed_adjusted(robot, points, nominal, far)
    assert reached and trajectory.duration == pytest.approx(nominal.duration)
    t = np.linspace(0, 1.9, 77)
    np.testing.assert_allclose(trajectory(t), nominal(t), atol=1e-9)
    # A person standing on the robot's body at the start: it never moves.
    frames = robot.fk(Q_START)
    in_the_way = np.repeat(frames["link_4"][:3, 3][None, None], 11, axis=1).repeat(200, axis=0)
    trajectory, reached = baselines.speed_adjusted(robot, points, nominal, in_the_way, cap_s=3.0)
    assert not reached and trajectory.duration == pytest.approx(3.0)
    np.testing.assert_allclose(trajectory(t), np.repeat(Q_START[None], len(t), axis=0), atol=1e-9)
    assert baselines.speed_fraction(0.05) == 0.0 and baselines.speed_fraction(0.2) == 1.0
    assert 0 < baselines.speed_fraction(0.1) < 1


def test_legible_ignores_the_person_and_dist_vis_ignores_motion_after_the_observation():
    planner = comoto.Planner(comoto.Robot.iiwa14(), joint_limits=PAPER_LIMITS)
    target, goals = [0.5, 0.2, 0.08], [[0.478, 0.0, 0.07]]
    a, b = reaching_person(), reaching_person()
    b = comoto.HumanPrediction(b.times, b.means + 0.3, b.covariances * 2)
    legible = [planner.plan(Q_START, Q_FAR, h, target_object=target, candidate_goals=goals, weights=baselines.LEGIBLE_WEIGHTS).trajectory.positions for h in (a, b)]
    # Equal but for rounding: a thread's next solve of the same structure reuses its last Clarabel
    # solver, whose equilibration comes from the data it was built on.
    np.testing.assert_allclose(*legible, rtol=0, atol=1e-9)
    # Same first sample, different future: the frozen person is the same.
    later = a.means.copy()
    later[1:] += 0.4
    c = comoto.HumanPrediction(a.times, later, a.covariances)
    weights = baselines.DIST_VIS_WEIGHTS
    dist_vis = [planner.plan(Q_START, Q_FAR, baselines.frozen(h), target_object=target, candidate_goals=goals, weights=weights).trajectory.positions for h in (a, c)]
    np.testing.assert_allclose(*dist_vis, rtol=0, atol=1e-9)


def test_evaluate_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("COMOTO_DATA", str(tmp_path / "empty-cache"))
    scenario = tmp_path / "two.toml"
    text = SCENARIO.replace('name = "reaching-far"', 'name = "two"')
    head, _, _ = text.partition("[[humans]]")
    # Two people, and one who turns to another motion after its end (a failed trial).
    scenario.write_text(head + "[[humans]]\ntrajectory = 120\nworld_offset = [-1.5, -0.4, 0.1]\n"
                        "[[humans]]\ntrajectory = 124\nworld_offset = [-1.5, -0.5, 0.1]\n"
                        "[[humans]]\ntrajectory = 7\nworld_offset = [-1.5, -0.5, 0.0]\nthen = 8\nat_s = 100.0\n")
    out = tmp_path / "results"
    assert main(["evaluate", "--scenario", str(scenario), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "people: synthetic" in printed and "CoMOTO" in printed
    def no_nan(constant):
        raise ValueError(f"results.json holds {constant}, which standard JSON does not allow")

    results = json.loads((out / "results.json").read_text(), parse_constant=no_nan)
    assert results["data"] == "synthetic"
    assert results["scenarios"]["two"]["nominal"]["nom"]["mean"] is None  # undefined for the Nominal itself
    assert set(results["scenarios"]["two"]) == {"comoto", "nominal", "speed-adjusted", "legible", "dist-vis"}
    comoto_dst = results["scenarios"]["two"]["comoto"]["dst"]
    assert len(comoto_dst["values"]) == 2 and comoto_dst["sd"] == pytest.approx(np.std(comoto_dst["values"], ddof=1))
    assert results["scenarios"]["two"]["nominal"]["goal_reached"]["mean"] == 1.0
    assert [f["human"] for f in results["failures"]] == [7] and "at: expected a frame index" in results["failures"][0]["reason"]
    assert set(results["stats"]["two"]) == {"dst", "vis", "leg", "leg_cc", "nom"}
    assert results["config"]["execution"] == {"two": "mujoco"} and results["config"]["limits"] == {"two": "urdf"}
    for approach in results["scenarios"]["two"].values():
        assert {"peak_speed_ratio", "tracking_error_mm", "contact_time", "peak_penetration_mm"} <= set(approach)
        assert max(approach["tracking_error_mm"]["values"]) < 10.0
    for name in ("table.md", "table.csv", "radar_two.png", "separation_two.png"):
        assert (out / name).stat().st_size > 0
    # An existing output folder is kept unless --force.
    assert main(["evaluate", "--scenario", str(scenario), "--out", str(out)]) == 2
    assert "pass --force" in capsys.readouterr().err
    # Parallel trials give the same results.
    assert main(["evaluate", "--scenario", str(scenario), "--out", str(tmp_path / "parallel"), "--jobs", "2"]) == 0
    parallel = json.loads((tmp_path / "parallel" / "results.json").read_text())
    for approach, values in results["scenarios"]["two"].items():
        for metric in ("dst", "vis", "leg", "nom", "min_sep"):
            np.testing.assert_allclose(np.array(parallel["scenarios"]["two"][approach][metric]["values"], dtype=float),
                                       np.array(values[metric]["values"], dtype=float))


def test_table_bolds_the_best_and_no_one_when_all_tie():
    from comoto import report

    def stat(v):
        return {"mean": v, "sd": 0.0, "values": [v]}

    summary = {"s": {"comoto": {"dst": stat(90.0), "vis": stat(100.0)}, "nominal": {"dst": stat(80.0), "vis": stat(100.0)}}}
    table = report.markdown(summary, {})
    assert "| s | CoMOTO | **90.0 ± 0.0** | 100.0 ± 0.0 |" in table
    assert "| s | Nominal | 80.0 ± 0.0 | 100.0 ± 0.0 |" in table
    # A count is its total: one miss in five trials is not a mean of 0.
    misses = {"mean": 0.2, "sd": 0.45, "values": [0.0, 0.0, 1.0, 0.0, 0.0]}
    assert report.cell(misses, "deadline_misses") == "1 in all"


def test_evaluate_refuses_bad_arguments_before_writing(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["evaluate", "--scenario", "moon", "--out", str(out)]) == 2
    assert "unknown scenario 'moon' (known: change-of-mind, reaching-far, reaching-near, second-reach, stationary" in capsys.readouterr().err
    assert main(["evaluate", "--data", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.exists()


def test_the_real_arm_starts_within_its_limits_near_the_paper_start_tool_pose():
    robot = comoto.Robot.iiwa14()
    scenario = paper_scenarios()[1]
    assert scenario.limits == "urdf"
    start = scenario.start
    assert np.all(start >= robot.lower_limits) and np.all(start <= robot.upper_limits)
    fit = in_limit_start(tuple(scenario.paper_start))
    # The paper's tool pose is out of the real arm's reach: the elbow cannot fold far enough.
    assert not fit.success
    reached, wanted = robot.fk(start, "tool0"), robot.fk(scenario.paper_start, "tool0")
    assert np.linalg.norm(reached[:3, 3] - wanted[:3, 3]) == pytest.approx(fit.position_error, abs=1e-9)
    assert fit.position_error < 0.1
    assert np.linalg.norm(start - scenario.paper_start) < 1.5
    paper = scenario.with_limits("paper")
    np.testing.assert_array_equal(paper.start, scenario.paper_start)
    with pytest.raises(comoto.InputError, match="limits"):
        scenario.with_limits("loose")


@pytest.mark.parametrize("people", ["synthetic", "recorded"])
def test_every_approach_plans_within_the_real_limits(people, request, monkeypatch, tmp_path):
    """Speed-Adjusted's motion is its nominal, slowed: it keeps the limits if the nominal does."""
    monkeypatch.setenv("COMOTO_DATA", str(tmp_path / "empty-cache"))
    data = request.getfixturevalue("recorded_dir") if people == "recorded" else None
    source = experiment.MotionSource.choose(data, n_train=30)
    run = experiment.Experiment(source)
    robot = run.robot
    for scenario in paper_scenarios():
        plans = run.plan(scenario, scenario.humans[0])
        for approach, result in plans.results.items():
            assert result.success, (scenario.name, approach, result.status)
            result.trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
            np.testing.assert_array_equal(result.trajectory.positions[-1], scenario.goal)


def test_the_paper_limits_and_the_ideal_motions_stay_available(tmp_path, monkeypatch):
    monkeypatch.setenv("COMOTO_DATA", str(tmp_path / "empty-cache"))
    scenario = one_person_scenario(tmp_path)
    out = tmp_path / "paper"
    assert main(["evaluate", "--scenario", str(scenario), "--out", str(out), "--limits", "paper"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["limits"] == {"one": "paper"} and results["config"]["execution"] == {"one": "kinematic"}
    # Without velocity limits the paper's plans outrun the real arm.
    assert results["scenarios"]["one"]["comoto"]["peak_speed_ratio"]["mean"] > 1.5


def test_the_changing_scenarios_are_spliced_from_two_reaches():
    from comoto.scenarios import changing_scenarios

    scenarios = changing_scenarios()
    people = {n for scenario in scenarios for h in scenario.humans for n in h.trajectories}
    source = experiment.MotionSource.choose(None, n_train=5, test=people)
    for scenario in scenarios:
        assert all(h.then is not None for h in scenario.humans)
        spec = scenario.humans[0]
        first, second = (source.motion(n) for n in spec.trajectories)
        motion = spec.motion(first, second)
        at = first.n_frames if spec.at_s is None else int(round(spec.at_s * 100))
        np.testing.assert_array_equal(motion.frames[:at], first.frames[:at])
        np.testing.assert_array_equal(motion.frames[-1], second.frames[-1])


def test_evaluate_closed_loop_end_to_end(tmp_path, monkeypatch):
    monkeypatch.setenv("COMOTO_DATA", str(tmp_path / "empty-cache"))
    scenario = one_person_scenario(tmp_path, "then = 124\nat_s = 1.0\nresume_s = 1.0\n")
    out = tmp_path / "loop"
    assert main(["evaluate", "--scenario", str(scenario), "--out", str(out), "--closed-loop", "--execute", "kinematic"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["closed_loop"] and results["config"]["clearance"] is None
    approaches = results["trials"][0]["approaches"]
    assert set(approaches) == set(comoto.scenarios.APPROACHES) | set(comoto.scenarios.CLOSED_LOOP_APPROACHES)
    loop = approaches["comoto-closed-loop"]
    assert loop["replans"] >= 10 and loop["deadline_misses"] == 0 and loop["protective_breaks"] == 0.0
    assert loop["peak_speed_ratio"] <= 1.0 + 1e-6 and loop["goal_reached"] == 1.0
    assert 0 < loop["solve_time_p50"] <= loop["solve_time_p99"]
    assert len(loop["steps"]["time"]) == len(loop["steps"]["solve_time"]) >= loop["replans"]
    for name in ("closed_loop_one.png", "solve_times_one.png", "separation_one.png"):
        assert (out / name).stat().st_size > 0
    # Every approach's executed motion is kept, and a replay renders it.
    saved = comoto.Trajectory.from_json(out / "trajectories" / "one" / "120" / "comoto-closed-loop.json")
    assert saved.times[-1] == pytest.approx(experiment.RUN_S) and saved.joint_names == tuple(comoto.Robot.iiwa14().joint_names)
    video = tmp_path / "replay.gif"
    assert main(["replay", str(out), "--scenario", "one", "--person", "120", "--approach", "comoto", "--approach", "comoto-closed-loop",
                 "--fps", "2", "--size", "64x48", "--out", str(video)]) == 0
    from PIL import Image

    with Image.open(video) as gif:
        # 11 frames of 0.5 s (GIF merges identical ones into one shown longer).
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
        assert sum(durations) == 500 * (2 * experiment.RUN_S + 1) and gif.size == (128, 48)
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"), dtype=float)
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"), dtype=float)
    assert np.abs(first - last)[12:].mean() > 1.0  # below the caption, the robot and the person have moved
    assert main(["replay", str(out), "--scenario", "one", "--person", "120", "--frame", "1.0", "--size", "64x48", "--out", str(tmp_path / "f.png")]) == 0
    with Image.open(tmp_path / "f.png") as frame:
        assert frame.size == (64, 48)
    assert main(["replay", str(out), "--scenario", "one", "--person", "120", "--approach", "teleport"]) == 2


def test_demo_loads_another_arm_with_its_packages_and_names_the_flags(reference_dir, capsys):
    urdf = str(reference_dir / "tesseract/support/urdf/abb_irb2400.urdf")
    assert main(["demo", "--urdf", urdf, "--package", f"tesseract={reference_dir / 'tesseract'}"]) == 0
    assert "Robot('abb_irb2400', dof=6, 'base_link' -> 'tool0')" in capsys.readouterr().out
    assert main(["demo", "--urdf", urdf, "--tip", "hand"]) == 2
    assert "--tip: unknown link 'hand'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["evaluate", "--jobs", "0"])
    assert "--jobs: expected an integer of at least 1, got 0" in capsys.readouterr().err


def test_a_clearance_needs_the_closed_loop(tmp_path, capsys):
    assert main(["evaluate", "--clearance", "0.07", "--out", str(tmp_path / "out")]) == 2
    assert "--clearance: a non-negative distance in metres, with --closed-loop; got 0.07 without --closed-loop" in capsys.readouterr().err
    assert main(["evaluate", "--closed-loop", "--clearance", "-1", "--out", str(tmp_path / "out")]) == 2
