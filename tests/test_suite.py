"""The planner on a few problems of the benchmark suite (``benches/suite.py``): limits held along
the motion, the goal exact, the objective near a tight-tolerance solve, and the same answer every
time and from two threads at once."""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

import comoto

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import suite  # noqa: E402
from conftest import in_threads  # noqa: E402


@pytest.fixture(scope="module")
def problems():
    return suite.make_suite(seed=3, n20=6, n100=1)[0]


def test_suite_problems_keep_the_limits_and_reach_the_goal_near_the_reference(problems):
    # solve() checks every trajectory against the limits along the motion (Trajectory.check_limits).
    records, reference = suite.solve(problems), suite.solve(problems, from_nominal=True, **suite.TIGHT)
    for r, ref in zip(records, reference):
        assert r["status"] == "Converged", r
        assert r["objective"] <= ref["objective"] * 1.02 + 1e-9
    assert any(r["active"] for r in records)  # limits matter on some of them
    planner = suite.planner_for(problems[0])
    result = suite.plan(planner, problems[0])
    np.testing.assert_array_equal(result.trajectory.positions[-1], problems[0].goal)


# A problem at T = 20, and the one at T = 100, planned through a coarser plan first.
@pytest.mark.parametrize("index", [1, -1])
def test_the_same_problem_gives_the_same_answer_twice_and_from_two_threads(problems, index):
    planner = suite.planner_for(problems[index])

    def plan():
        return suite.plan(planner, problems[index]).trajectory.positions

    expected = plan()
    np.testing.assert_array_equal(plan(), expected)
    for r in in_threads(plan):
        np.testing.assert_array_equal(r, expected)


def test_every_obstacle_of_the_suite_leaves_the_start_and_goal_their_clearance():
    # With seed 0 the 80th problem once put a sphere 9 mm from the arm at its start: no motion
    # could keep the clearance, and its plan ended with the constraint violated.
    problems, _ = suite.make_suite(seed=0, n20=80, n100=0)
    d_safe = suite.planner_for(problems[0]).d_safe
    with_obstacles = [p for p in problems if p.obstacles]
    assert len(with_obstacles) == 20
    for p in with_obstacles:
        for q in (p.start, p.goal):
            assert suite.clearance(q, p.obstacles[0]) > d_safe


def test_an_obstacle_plan_is_the_same_in_any_unit_of_cost():
    # The penalty on the constraints starts from a share of the objective, not from a number in
    # some unit of cost: scaling every weight scales the whole merit, and the solve takes the same
    # steps. (With TrajOpt's fixed initial coefficient the first penalty rounds ignored the
    # obstacle at the authors' weights and respected it at ten times them.)
    problems, _ = suite.make_suite(seed=0, n20=20, n100=0)
    p = next(p for k, p in enumerate(problems) if p.obstacles and k > 10)
    weights = comoto.Weights()
    tenfold = dataclasses.replace(weights, **{f.name: 10 * getattr(weights, f.name) for f in dataclasses.fields(weights) if getattr(weights, f.name)})
    results = [suite.plan(suite.planner_for(p, weights=w), p) for w in (weights, tenfold)]
    assert [r.status for r in results] == ["Converged", "Converged"]
    assert results[0].qp_solves == results[1].qp_solves
    np.testing.assert_allclose(results[1].trajectory.positions, results[0].trajectory.positions, atol=1e-4)
    assert results[1].objective == pytest.approx(10 * results[0].objective, rel=1e-5)
