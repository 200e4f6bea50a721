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

EXAMPLES = int(os.environ.get("COMOTO_FUZZ_EXAMPLES", "50"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))

#: Values that break careless code: NaN, infinities, huge and tiny numbers, zero.
NASTY = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.sampled_from([0.0, 1e308, -1e308, 5e-324, 1e30]))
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
