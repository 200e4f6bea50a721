"""A bounded fuzzing campaign of the Python API (hypothesis, seeded): arrays of any shape, dtype
and value, and arguments of the wrong type, are answered or refused with a comoto error, never
with another exception or a crash. ``COMOTO_FUZZ_EXAMPLES`` sets the inputs per target (50 in CI);
a longer campaign: ``COMOTO_FUZZ_EXAMPLES=5000 pytest tests/test_fuzz.py``."""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import comoto
from comoto.human import ConstantPosition, synthetic
from comoto.prediction import SKELETON_JOINTS

EXAMPLES = int(os.environ.get("COMOTO_FUZZ_EXAMPLES", "50"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))

#: Values that break careless code: NaN, infinities, huge and tiny numbers, zero.
NASTY = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.sampled_from([0.0, 1e308, -1e308, 5e-324, 1e30]))
#: Values within an arm's reach and its joints' ranges, so that calls get past the checks.
PLAUSIBLE = st.floats(-1.0, 1.0)
DTYPES = st.sampled_from([np.float64, np.float32, np.int64, np.complex128, np.bool_])


@st.composite
def arrays(draw, max_dims=4, max_side=8):
    dtype = draw(DTYPES)
    shape = draw(hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=max_side))
    elements = {np.float64: NASTY, np.float32: st.floats(width=32, allow_nan=True, allow_infinity=True)}.get(dtype)
    return draw(hnp.arrays(dtype, shape, elements=elements))


ANYTHING = st.one_of(arrays(), st.text(max_size=5), st.none(), st.lists(st.integers(), max_size=4), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def answered_or_refused(call, *args):
    try:
        call(*args)
    except comoto.ComotoError:
        pass


@pytest.fixture(scope="module")
def robot():
    return comoto.Robot.iiwa14()


@FUZZ
@given(q=ANYTHING, link=st.one_of(st.none(), st.text(max_size=8), st.integers()))
def test_kinematics(robot, q, link):
    answered_or_refused(robot.fk, q, link)
    answered_or_refused(robot.jacobian, q, "link_7" if link is None else link)


@FUZZ
@given(times=ANYTHING, positions=ANYTHING, names=st.one_of(st.none(), st.lists(st.one_of(st.text(max_size=3), st.integers()), max_size=8)))
def test_trajectory(times, positions, names):
    answered_or_refused(comoto.Trajectory, times, positions, names)


@FUZZ
@given(times=ANYTHING, means=ANYTHING, covariances=ANYTHING)
def test_human_prediction(times, means, covariances):
    answered_or_refused(comoto.HumanPrediction, times, means, covariances)


@FUZZ
@given(start=ANYTHING, goal=ANYTHING, dt=st.one_of(NASTY, st.text(max_size=3), st.integers(-5, 5)), timesteps=st.one_of(st.integers(-5, 200), st.floats(), st.text(max_size=2)))
def test_planner(robot, start, goal, dt, timesteps):
    try:
        planner = comoto.Planner(robot, timesteps=timesteps, dt=dt, max_iter=2)
    except comoto.ComotoError:
        return
    answered_or_refused(planner.nominal, start, goal)


@pytest.fixture(scope="module")
def loop(robot):
    return comoto.RecedingHorizon(comoto.Planner(robot), ConstantPosition().fit(synthetic(5, seed=0)), np.zeros(7))


@FUZZ
@given(t=st.one_of(NASTY, st.text(max_size=3), st.none()), frame=ANYTHING)
def test_receding_horizon_observe(loop, t, frame):
    answered_or_refused(loop.observe, t, frame)


# The extension's own entry points, given arguments of the types they declare, in the shapes they
# expect and beside them, with any values: the Python layer validates first, but no input may reach
# a panic inside the core either.
@st.composite
def floats(draw, *shapes):
    """float64 arrays, mostly of the first of `shapes` (the expected one), else of the others or of
    any shape of their dimension; all their values plausible, or some of them nasty."""
    any_shape = hnp.array_shapes(min_dims=len(shapes[0]), max_dims=len(shapes[0]), min_side=0, max_side=9)
    shape = draw(st.one_of(st.just(shapes[0]), st.just(shapes[0]), st.sampled_from(shapes), any_shape))
    elements = draw(st.sampled_from([PLAUSIBLE, PLAUSIBLE, st.one_of(NASTY, PLAUSIBLE)]))
    return draw(hnp.arrays(np.float64, shape, elements=elements))


Q, POSE = floats((7,), (6,), (8,)), floats((4, 4), (3, 4))
TRAJECTORY, POINTS = floats((5, 7), (4, 7), (5, 6)), floats((3, 3), (1, 3), (0, 3), (4, 2))
TRIPLES = st.tuples(NASTY, NASTY, NASTY)


@FUZZ
@given(q=Q, pose=POSE, points=POINTS, point=TRIPLES, shape=st.sampled_from(["cuboid", "sphere", "capsule", "hull"]), size=TRIPLES)
def test_core_robot(robot, q, pose, points, point, shape, size):
    core = robot._core
    answered_or_refused(core.fk, q)
    answered_or_refused(core.jacobian, q, "link_7", point)
    answered_or_refused(core.ik, pose, q, "link_7", 1e-4, 1e-3, 20, 1, 0, 0.1)
    make = {
        "cuboid": lambda: comoto._core.Obstacle.cuboid(size, pose),
        "sphere": lambda: comoto._core.Obstacle.sphere(size[0], pose),
        "capsule": lambda: comoto._core.Obstacle.capsule(size[0], size[1], pose),
        "hull": lambda: comoto._core.Obstacle.convex_hull(points, np.eye(4)),
    }[shape]
    try:
        obstacle = make()
    except comoto.ComotoError:
        return
    answered_or_refused(core.signed_distance, q, "link_7", obstacle)


@pytest.fixture(scope="module")
def core_planner(robot):
    return comoto.Planner(robot, timesteps=5, max_iter=2)._core


@FUZZ
@given(means=floats((5, 11, 3), (5, 1, 3), (4, 11, 3)), covariances=st.one_of(floats((5, 11, 3, 3)), NASTY, PLAUSIBLE), start=Q, goal=Q,
       nominal=TRAJECTORY, goals=POINTS, target=TRIPLES, initial=TRAJECTORY)
def test_core_planner(core_planner, means, covariances, start, goal, nominal, goals, target, initial):
    answered_or_refused(core_planner.nominal, start, goal, [])
    if np.ndim(covariances) == 0:  # a scale of the identity, so that most are positive definite
        covariances = np.broadcast_to(np.diag([abs(covariances)] * 3), (*means.shape[:2], 3, 3)).copy()
    try:
        human = comoto._core.HumanPrediction(means, covariances, list(SKELETON_JOINTS[: means.shape[1]]))
    except comoto.ComotoError:
        human = comoto._core.HumanPrediction(np.ones((5, 11, 3)), np.tile(np.eye(3), (5, 11, 1, 1)), list(SKELETON_JOINTS))
    weights = {"distance": 1.0, "visibility": 1.0, "legibility": 1.0, "nominal": 1.0, "smoothness": 1.0}
    answered_or_refused(core_planner.plan, start, goal, human, nominal, target, goals, weights, [], initial, start)
    answered_or_refused(core_planner.evaluate, initial, human, nominal, target, goals, weights, [], goal)
