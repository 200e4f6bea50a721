"""The CoMOTO solve on the paper's setup (iiwa, spec 8.1 start and far goal, a person reaching
across the path, 11 body joints, all five costs), comoto against a SciPy reference that minimizes
the same objective (the numpy formulas of tests/numpy_reference.py, analytic gradients, SLSQP, the
goal as an equality constraint), side by side. The reference computes its kinematics in vectorized
numpy too (tests/numpy_kinematics.py: every waypoint at once, from the URDF), so that the ratio
measures the methods rather than calls into the bindings. Both run on one core; times are medians.

Targets: comoto's T = 20 solve under 5 ms; at least 50x faster than the reference and never worse
in objective by more than 1 %.

Run: python benches/comoto_vs_scipy.py [--runs 30]
"""

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from _timing import median_time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import comoto  # noqa: E402
import numpy_reference as ref  # noqa: E402
from conftest import PAPER_LIMITS, Q_FAR, Q_START, reaching_person  # noqa: E402
from numpy_kinematics import Chain  # noqa: E402

URDF = Path(comoto.__file__).parent / "data" / "iiwa14.urdf"

TARGET = np.array([0.5, 0.2, 0.08])
GOALS = np.array([[0.478, 0.0, 0.070]])


class ScipyComoto:
    """The CoMOTO objective over waypoints 1..T-1 for scipy.optimize.minimize, on the robot's
    cost points (``robot.cost_points()``) with the end effector at the tip."""

    def __init__(self, robot, human, nominal, weights):
        self.chain = Chain.from_urdf(URDF, robot.tip_link)
        self.body = robot.cost_points() + [(robot.tip_link, np.zeros(3))]
        self.human, self.weights = human, weights
        self.head = human.joint("head")
        self.start, self.goal = nominal[0], nominal[-1]
        self.ee_nominal = self.kinematics(nominal)[1]
        self.goal_ee = self.ee_nominal[-1]

    def kinematics(self, q, jacobians=False):
        """Body points (T, P, 3), end effector (T, 3) and, if asked, their Jacobians."""
        points = self.chain.points(q, self.body)
        if not jacobians:
            return points[:, :-1], points[:, -1], None, None
        j = self.chain.jacobians(q, self.body)
        return points[:, :-1], points[:, -1], j[:, :-1], j[:, -1]

    def trajectory(self, x):
        return np.vstack([self.start, x.reshape(-1, 7)])

    def value_and_grad(self, x):
        q = self.trajectory(x)
        points, ee, jp, je = self.kinematics(q, jacobians=True)
        w, h = self.weights, self.human
        value = (w.distance * ref.distance(points, h.means, h.covariances)
                 + w.visibility * ref.visibility(ee, h.means[:, self.head], h.covariances[:, self.head], TARGET)
                 + w.legibility * ref.legibility_dragan(ee, self.goal_ee, GOALS)
                 + w.nominal * ref.nominal(ee, self.ee_nominal)
                 + w.smoothness * ref.smoothness(q))
        grad_points = w.distance * ref.distance_grad(points, h.means, h.covariances)
        grad_ee = (w.visibility * ref.visibility_grad(ee, h.means[:, self.head], h.covariances[:, self.head], TARGET)
                   + w.legibility * ref.legibility_dragan_grad(ee, self.goal_ee, GOALS)
                   + w.nominal * ref.nominal_grad(ee, self.ee_nominal))
        grad = (np.einsum("tpa,tpaj->tj", grad_points, jp) + np.einsum("ta,taj->tj", grad_ee, je)
                + w.smoothness * ref.smoothness_grad(q))
        return value, grad[1:].ravel()

    def solve(self, initial):
        n = len(initial) - 1
        goal_rows = np.zeros((7, n * 7))
        goal_rows[:, -7:] = np.eye(7)
        lower, upper = PAPER_LIMITS
        result = minimize(
            self.value_and_grad, initial[1:].ravel(), jac=True, method="SLSQP",
            bounds=list(zip(np.tile(lower, n), np.tile(upper, n))),
            constraints=[{"type": "eq", "fun": lambda x: x[-7:] - self.goal, "jac": lambda x: goal_rows}],
            options={"maxiter": 500, "ftol": 1e-9},
        )
        return self.trajectory(result.x), result


def objective(planner, trajectory, human, nominal, weights):
    costs = planner.evaluate(trajectory, human, nominal=nominal, target_object=TARGET, candidate_goals=GOALS, weights=weights)
    return sum(getattr(weights, name) * value for name, value in costs.items())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="comoto runs per size (the reference runs a tenth as often)")
    args = parser.parse_args()
    robot = comoto.Robot.iiwa14()
    weights = comoto.Weights()
    print(f"{'':22s}{'median':>12s}{'status':>14s}{'objective':>14s}")
    for n in (20, 50, 100):
        planner = comoto.Planner(robot, timesteps=n, joint_limits=PAPER_LIMITS, velocity_limits=None)
        human = reaching_person(n)
        nominal = planner.nominal(Q_START, Q_FAR).trajectory.positions
        plan = lambda: planner.plan(Q_START, Q_FAR, human, nominal=nominal, target_object=TARGET, candidate_goals=GOALS, weights=weights)
        t_comoto, result = median_time(plan, args.runs)
        f_comoto = objective(planner, result.trajectory.positions, human, nominal, weights)
        print(f"comoto      T = {n:<5d}{t_comoto * 1e3:10.2f} ms{result.status:>14s}{f_comoto:14.4f}   ({result.iterations} iterations, {result.qp_solves} QPs, solver {result.solve_time * 1e3:.2f} ms)")
        if n != 20:
            continue
        reference = ScipyComoto(robot, human, nominal, weights)
        t_scipy, (trajectory, raw) = median_time(lambda: reference.solve(nominal), max(1, args.runs // 10))
        f_scipy = objective(planner, trajectory, human, nominal, weights)
        print(f"SciPy SLSQP T = {n:<5d}{t_scipy * 1e3:10.2f} ms{'ok' if raw.success else 'failed':>14s}{f_scipy:14.4f}   ({raw.nit} iterations)")
        print(f"  comoto is {t_scipy / t_comoto:.1f}x faster; objective ratio comoto / SciPy = {f_comoto / f_scipy:.4f}"
              f" (target: >= 50x, <= 1.01); goal error SciPy {np.abs(trajectory[-1] - Q_FAR).max():.1e}")


if __name__ == "__main__":
    main()
