"""The CoMOTO planner: each cost against a numpy implementation of its formula, the paper's setup
end to end, bad input, and planning from two threads at once."""

import re

import numpy as np
import pytest

import comoto
import numpy_reference as ref
from conftest import PAPER_LIMITS, Q_FAR, Q_NEAR, Q_START, in_threads, reaching_person

TARGET = np.array([0.5, 0.2, 0.08])
GOALS = np.array([[0.478, 0.0, 0.070], [0.752, 0.09, -0.089]])


def positions(robot, trajectory):
    """Robot points (T, 7, 3) and end effector (T, 3) of the spec, from comoto's kinematics."""
    points, ee = [], []
    for q in trajectory:
        frames = robot.fk(q)
        points.append([frames[link][:3, :3] @ offset + frames[link][:3, 3] for link, offset in robot.cost_points()])
        ee.append(frames["tool0"][:3, 3])
    return np.array(points), np.array(ee)


def random_person(rng, n=20):
    means = rng.uniform([0.2, -0.5, 0.0], [1.0, 0.5, 1.0], size=(n, 11, 3))
    a = rng.normal(scale=0.05, size=(n, 11, 3, 3))
    covariances = a @ np.swapaxes(a, -1, -2) + 1e-3 * np.eye(3)
    return comoto.HumanPrediction(np.arange(n) * 0.1, means, covariances)


ALL_TERMS = comoto.Weights(path_length=1.0, joint_velocity=1.0)


@pytest.mark.parametrize("legibility", ["dragan", "comoto_code"])
@pytest.mark.parametrize("scale", ["diag_norm", "none"])
def test_costs_match_numpy(rng, legibility, scale):
    robot = comoto.Robot.iiwa14()
    planner = comoto.Planner(robot, joint_limits=PAPER_LIMITS, legibility=legibility, visibility_scale=scale)
    for _ in range(5):
        human = random_person(rng)
        trajectory = rng.uniform(-2.5, 2.5, size=(20, 7))
        nominal = rng.uniform(-2.5, 2.5, size=(20, 7))
        costs = planner.evaluate(trajectory, human, nominal=nominal, target_object=TARGET, candidate_goals=GOALS, weights=ALL_TERMS)
        points, ee = positions(robot, trajectory)
        _, ee_nominal = positions(robot, nominal)
        goal = ee[-1]
        head = human.joint("head")
        expected = {
            "distance": ref.distance(points, human.means, human.covariances),
            "visibility": ref.visibility(ee, human.means[:, head], human.covariances[:, head], TARGET, scale),
            "legibility": ref.legibility_dragan(ee, goal, GOALS) if legibility == "dragan" else ref.legibility_comoto_code(ee, goal),
            "nominal": ref.nominal(ee, ee_nominal),
            "smoothness": ref.smoothness(trajectory),
            "joint_velocity": ref.joint_velocity(trajectory),
            "path_length": ref.path_length(ee),
        }
        assert costs.keys() == expected.keys()
        for name, value in expected.items():
            assert costs[name] == pytest.approx(value, rel=1e-9), name


def clearance(robot, trajectory, obstacle, between=10):
    """Smallest signed distance of any link to ``obstacle``, at and between the waypoints."""
    links = [name for name in robot.link_names if name != "tool0"]
    smallest = np.inf
    for a, b in zip(trajectory[:-1], trajectory[1:]):
        for s in np.linspace(0, 1, between, endpoint=False):
            q = (1 - s) * a + s * b
            smallest = min(smallest, min(robot.signed_distance(q, link, obstacle).distance for link in links))
    return smallest


def test_paper_setup(paper_planner, person):
    nominal = paper_planner.nominal(Q_START, Q_FAR)
    assert nominal.success
    np.testing.assert_allclose(nominal.trajectory.positions, np.linspace(Q_START, Q_FAR, 20), atol=1e-6)  # unconstrained: the line
    result = paper_planner.plan(Q_START, Q_FAR, person, nominal=nominal, target_object=TARGET, candidate_goals=GOALS)
    assert result.success, result.status
    q = result.trajectory.positions
    assert q.shape == (20, 7) and result.trajectory.joint_names == tuple(paper_planner.robot.joint_names)
    np.testing.assert_allclose(q[-1], Q_FAR, atol=1e-6)
    np.testing.assert_array_equal(q[0], Q_START)
    np.testing.assert_allclose(result.trajectory.times, np.arange(20) * 0.1)
    lower, upper = PAPER_LIMITS
    result.trajectory.check_limits(lower, upper)
    before = paper_planner.evaluate(nominal.trajectory, person, nominal=nominal, target_object=TARGET, candidate_goals=GOALS)
    assert result.costs["distance"] < 0.9 * before["distance"]
    assert result.solve_time > 0 and result.iterations > 1


def test_nominal_around_a_box(paper_planner):
    robot = paper_planner.robot
    straight = paper_planner.nominal(Q_START, Q_FAR).trajectory.positions
    box = comoto.Box([0.1, 0.1, 0.1], robot.fk(straight[10], "tool0")[:3, 3])
    assert clearance(robot, straight, box) < 0
    result = paper_planner.nominal(Q_START, Q_FAR, obstacles=[box])
    assert result.success, result.status
    np.testing.assert_allclose(result.trajectory.positions[-1], Q_FAR, atol=1e-9)
    assert clearance(robot, result.trajectory.positions, box) >= 0.025 - 2e-3
    assert result.costs["collision"] < 1e-4


def test_velocity_limits_hold_along_the_motion(person):
    robot = comoto.Robot.iiwa14()
    planner = comoto.Planner(robot, joint_limits=PAPER_LIMITS, velocity_limits=np.full(7, 2.5), timesteps=20)
    result = planner.plan(Q_START, Q_FAR, person, target_object=TARGET, candidate_goals=GOALS)
    assert result.success, result.status
    # Sampled at 1 kHz, independently of the exact extremes the planner and Trajectory use.
    t, _, qd, _ = result.trajectory.sample(1000)
    assert np.abs(qd).max() <= 2.5 * (1 + 1e-6)
    assert np.abs(qd).max() > 2.0  # the limit matters here
    # Joint a3 must travel 1.99 rad in 1.9 s: at 1 rad/s the goal cannot be reached, and that is a status.
    slow = comoto.Planner(robot, joint_limits=PAPER_LIMITS, velocity_limits=np.full(7, 1.0))
    result = slow.nominal(Q_START, Q_FAR)
    assert not result.success and result.status.startswith("LimitsInfeasible")
    shortest = float(result.status.rsplit("takes ", 1)[1].split(" s")[0])
    assert "in 1.900 s" in result.status and shortest > 1.99  # a3's 1.99 rad at 1 rad/s, and more from rest to rest
    assert comoto.Planner(robot, joint_limits=PAPER_LIMITS, velocity_limits=np.full(7, 1.0), dt=0.1 * shortest / 1.89).nominal(Q_START, Q_FAR).success


def test_two_threads_plan_at_once(paper_planner, person):
    def plan():
        return paper_planner.plan(Q_START, Q_FAR, person, target_object=TARGET, candidate_goals=GOALS).trajectory.positions

    expected = plan()
    for r in in_threads(plan):
        np.testing.assert_array_equal(r, expected)


def covariances_with(value, index=(3, 2)):
    person = reaching_person()
    covariances = person.covariances.copy()
    covariances[index] = value
    return person.means, covariances


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda: comoto.HumanPrediction(np.arange(20) * 0.1, np.zeros((20, 11)), np.zeros((20, 11, 3, 3))), comoto.InputError, r"means: expected 3 dimension"),
        (lambda: comoto.HumanPrediction(np.arange(20) * 0.1, np.zeros((20, 11, 3)), np.zeros((20, 11, 3))), comoto.InputError, r"covariances: expected 4 dimension"),
        (lambda: comoto.HumanPrediction(np.arange(19) * 0.1, *covariances_with(np.eye(3))), comoto.InputError, "times: expected 20 values"),
        (lambda: comoto.HumanPrediction(np.arange(20) * 0.1, *covariances_with(np.diag([1.0, np.nan, 1.0]))), comoto.InputError, "covariances: contains NaN"),
        (lambda: comoto.HumanPrediction(np.arange(20) * 0.1, *covariances_with(np.diag([1.0, -1.0, 1.0]))), comoto.InputError, "not positive definite at timestep 3, joint 'wrist'|not positive definite at timestep 3, joint 'right_wrist'"),
        (lambda: comoto.HumanPrediction(np.arange(20) * 0.1, *covariances_with(np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]]))), comoto.InputError, "not symmetric"),
        (lambda: comoto.Weights(distance=0.0), comoto.InputError, "weights.distance: must be a finite positive number"),
        (lambda: comoto.Weights(nominal=-1.0), comoto.InputError, "weights.nominal"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), dt=0.0), comoto.InputError, "dt: must be finite and positive"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), dt=-0.1), comoto.InputError, "dt: must be finite and positive"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), timesteps=2), comoto.InputError, "timesteps: must be between 3 and 100000"),
        # Too many to allocate, negative, or past what the extension converts: errors, not an abort.
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), timesteps=10**9), comoto.InputError, "timesteps: must be between 3 and 100000"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), timesteps=-5), comoto.InputError, "timesteps: expected a non-negative integer"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), timesteps=2**64), comoto.InputError, "timesteps: expected a non-negative integer"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14()).nominal(np.zeros(7), np.zeros(7), obstacles=[comoto.Sphere(0.1, pose=[5.0, 0, 0])] * 257), comoto.InputError, "obstacles: 257 given, at most 256"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14(), legibility="fast"), comoto.InputError, "legibility: expected 'dragan' or 'comoto_code'"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14()).nominal(Q_START, Q_FAR), comoto.InputError, r"start: joint 3 \('joint_a4'\) = -2.54033 is outside the limits"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14()).nominal(np.zeros(7), np.full(7, 2.5)), comoto.InputError, "goal: joint 1"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14()).nominal(np.zeros(6), np.zeros(7)), comoto.InputError, r"start: expected shape \(7,\)"),
        (lambda: comoto.Planner(comoto.Robot.iiwa14()).nominal([0, 0, np.nan, 0, 0, 0, 0], np.zeros(7)), comoto.InputError, "start: contains NaN"),
    ],
)
def test_bad_input(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_bad_plan_arguments(paper_planner, person):
    with pytest.raises(comoto.InputError, match="human: has 10 timesteps, the planner 20"):
        paper_planner.plan(Q_START, Q_FAR, reaching_person(10), target_object=TARGET)
    with pytest.raises(comoto.InputError, match="time step 0.2 s differs"):
        paper_planner.plan(Q_START, Q_FAR, reaching_person(20, dt=0.2), target_object=TARGET)
    with pytest.raises(comoto.InputError, match="target_object: the visibility term needs"):
        paper_planner.plan(Q_START, Q_FAR, person)
    with pytest.raises(comoto.InputError, match=r"nominal: expected shape \(20, 7\)"):
        paper_planner.plan(Q_START, Q_FAR, person, nominal=np.zeros((19, 7)), target_object=TARGET)
    with pytest.raises(comoto.InputError, match="obstacles.0.: expected a comoto obstacle"):
        paper_planner.nominal(Q_START, Q_FAR, obstacles=["box"])
    # Without the visibility term no target is needed.
    assert paper_planner.plan(Q_START, Q_NEAR, person, weights=comoto.Weights(visibility=None)).success


def test_planning_works_for_another_arm(reference_dir, person):
    """The ABB IRB 2400 (6 joints): its cost points are its joints' child links."""
    robot = comoto.Robot.from_urdf(reference_dir / "tesseract/support/urdf/abb_irb2400.urdf",
                                   package_paths={"tesseract": reference_dir / "tesseract"}, tip_link="tool0")
    assert [link for link, _ in robot.cost_points()] == [f"link_{i}" for i in range(1, 7)]
    planner = comoto.Planner(robot)
    start, goal = np.zeros(6), np.array([0.5, 0.3, -0.2, 0.1, 0.4, 0.2])
    result = planner.plan(start, goal, person, target_object=TARGET)
    assert result.success and result.trajectory.positions.shape == (20, 6)
    np.testing.assert_allclose(result.trajectory.positions[-1], goal, atol=1e-9)
    assert all(np.isfinite(v) for v in result.costs.values())


def test_evaluate_measures_legibility_towards_the_goal_given(paper_planner, person):
    nominal = paper_planner.nominal(Q_START, Q_FAR)
    halfway = nominal.trajectory(np.linspace(0, 0.95, 20))  # the first half, stretched
    args = {"nominal": nominal, "target_object": TARGET, "candidate_goals": GOALS}
    own = paper_planner.evaluate(halfway, person, **args)
    towards_far = paper_planner.evaluate(halfway, person, goal=Q_FAR, **args)
    assert towards_far["legibility"] != pytest.approx(own["legibility"], abs=1e-3)
    for term in own.keys() - {"legibility"}:
        assert towards_far[term] == own[term], term
    assert paper_planner.evaluate(nominal.trajectory, person, goal=Q_FAR, **args) == paper_planner.evaluate(nominal.trajectory, person, **args)


def test_a_comoto_plan_on_the_real_arm_keeps_its_limits_sampled_at_1_khz(person):
    from comoto.scenarios import paper_scenarios

    robot = comoto.Robot.iiwa14()
    scenario = paper_scenarios()[1]
    planner = comoto.Planner(robot)
    result = planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, candidate_goals=GOALS)
    assert result.success, result.status
    t, q, qd, _ = result.trajectory.sample(1000)
    assert len(t) == 1901
    assert np.all(q >= robot.lower_limits - 1e-9) and np.all(q <= robot.upper_limits + 1e-9)
    assert np.abs(qd / robot.velocity_limits).max() <= 1 + 1e-6
    assert np.abs(qd / robot.velocity_limits).max() > 0.99  # the limit is what shapes this plan
    np.testing.assert_array_equal(result.trajectory.positions[-1], scenario.goal)
    np.testing.assert_allclose(q[-1], scenario.goal, atol=1e-12)


def test_a_warm_start_from_the_plan_itself_stops_at_once_and_a_time_limit_is_a_status(person):
    robot = comoto.Robot.iiwa14()
    from comoto.scenarios import paper_scenarios

    scenario = paper_scenarios()[1]
    planner = comoto.Planner(robot)
    first = planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, candidate_goals=GOALS)
    again = planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, candidate_goals=GOALS, initial=first.trajectory)
    assert again.success and again.iterations < first.iterations
    assert again.objective <= first.objective * (1 + 1e-9)
    hurried = comoto.Planner(robot, time_limit=1e-9).plan(scenario.start, scenario.goal, person, target_object=TARGET, candidate_goals=GOALS)
    assert hurried.status == "DeadlineReached" and not hurried.success
    hurried.trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
    with pytest.raises(comoto.InputError, match="initial"):
        planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, initial=np.zeros((3, 7)))


def test_a_plan_can_start_while_the_robot_moves(person):
    from comoto.scenarios import paper_scenarios

    robot = comoto.Robot.iiwa14()
    scenario = paper_scenarios()[1]
    planner = comoto.Planner(robot)
    # Away from the limits a3, a4 and a6 start at.
    moving = 0.5 * robot.velocity_limits * np.array([1, -1, -1, 1, 1, -1, 1])
    result = planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, candidate_goals=GOALS, start_velocity=moving)
    assert result.success, result.status
    np.testing.assert_allclose(result.trajectory(0.0, 1), moving, atol=1e-12)
    np.testing.assert_allclose(result.trajectory(1.9, 1), 0.0, atol=1e-12)
    result.trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
    # Inner knot velocities are the central differences, as for a plan from rest.
    q = result.trajectory.positions
    np.testing.assert_allclose(result.trajectory.velocities[1:-1], (q[2:] - q[:-2]) / 0.2, atol=1e-9)
    with pytest.raises(comoto.InputError, match="start_velocity: joint 0"):
        planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, start_velocity=2 * robot.velocity_limits)
    # Towards a3's limit, which it starts at: no waypoints can help, and the status says why.
    towards = planner.plan(scenario.start, scenario.goal, person, target_object=TARGET, start_velocity=-moving)
    assert towards.status.startswith("LimitsInfeasible") and "the start velocity takes joint" in towards.status


def test_comoto_plan_on_the_shipped_example_writes_a_plan_within_limits_that_reaches_the_goal(tmp_path, capsys):
    import json
    import tomllib

    from comoto.cli import main
    from comoto.plan_file import EXAMPLE

    out = tmp_path / "plan.json"
    assert main(["plan", str(EXAMPLE), "--out", str(out)]) == 0
    plan = json.loads(out.read_text())
    assert plan["status"] == "Converged" and {"distance", "collision", "smoothness"} <= set(plan["costs"])
    (tmp_path / "p.json").write_text(json.dumps(plan["trajectory"]))
    trajectory = comoto.Trajectory.from_json(tmp_path / "p.json")
    robot = comoto.Robot.iiwa14()
    trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
    problem = tomllib.loads(EXAMPLE.read_text())
    np.testing.assert_array_equal(trajectory.positions[-1], problem["plan"]["goal"])
    np.testing.assert_array_equal(trajectory.positions[0], problem["plan"]["start"])
    bad = tmp_path / "bad.toml"
    bad.write_text(EXAMPLE.read_text().replace('shape = "box"', 'shape = "cone"'))
    assert main(["plan", str(bad), "--out", str(out)]) == 2
    assert "obstacles[0].shape' must be box, sphere, cylinder or capsule" in capsys.readouterr().err


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("timesteps = 20", 'timesteps = "20"', "field 'plan.timesteps' must be an integer, got '20'"),
        ("dt = 0.1", "dt = true", "field 'plan.dt' must be a number, got True"),
        ("seed = 0", "seed = 0.5", "field 'person.seed' must be an integer"),
        ("radius = 0.05", 'radius = "big"', "field 'obstacles[1].radius' must be a number"),
        ("candidate_goals = [[0.478, 0.0, 0.07]]", "candidate_goals = [[0.478, 0.0]]", "field 'target.candidate_goals' must be a list of [x, y, z] points"),
        ('urdf = "builtin"', 'urdf = "robot.urdf"\npackages = ["a"]', "[packages] must be a table"),
    ],
)
def test_a_plan_file_with_a_field_of_the_wrong_type_names_it(tmp_path, old, new, message):
    from comoto.plan_file import EXAMPLE, PlanFileError, load_and_plan

    text = EXAMPLE.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(PlanFileError, match=re.escape(message)):
        load_and_plan(bad)


def test_a_clearance_is_kept_from_the_predicted_person_at_every_interior_waypoint():
    from comoto import metrics

    robot = comoto.Robot.iiwa14()
    planner = comoto.Planner(robot, weights=comoto.Weights(visibility=None))
    start, goal = np.zeros(7), np.array([0.8, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])
    person = reaching_person(20)

    def separations(result):
        body, _ = metrics.body_points(robot, robot.cost_points(), result.trajectory.positions)
        return metrics.separation(person.means, body)[1:-1]

    free = planner.plan(start, goal, person)
    kept = planner.plan(start, goal, person, clearance=0.15)
    # The distance cost alone passes within 13 cm; the constraint keeps 15 cm, to within a few
    # millimetres, in the capsule model, which the metric's spheres along the same segments can
    # only exceed.
    assert separations(free).min() < 0.14
    assert separations(kept).min() >= 0.15 - 0.01 and kept.costs["clearance"] < 0.01
    with pytest.raises(comoto.InputError, match="clearance: expected a non-negative distance"):
        planner.plan(start, goal, person, clearance=-0.1)


def test_the_python_defaults_are_the_cores_and_the_specs():
    """One source: the Python defaults read the core's, which are the spec's (ALGORITHMS.md)."""
    assert comoto.Weights() == comoto.Weights(distance=2000.0, visibility=1.5, legibility=2000.0, nominal=750.0, smoothness=300.0)
    assert comoto.Weights().as_dict() == comoto._core.DEFAULT_WEIGHTS
    planner = comoto.Planner(comoto.Robot.iiwa14())
    assert (planner.timesteps, planner.dt) == (20, 0.1)
    assert comoto.SKELETON_JOINTS[5] == "head" and len(comoto.SKELETON_JOINTS) == 11
