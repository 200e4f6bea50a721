"""The planner over a problem suite with the real arm's limits in force: CoMOTO problems on the
built-in iiwa, generated from a seed (100 at T = 20 and dt = 0.1 s, 20 at T = 100 and dt = 0.02 s,
the same 1.9 s horizon), against a tight-tolerance solve of the same suite as the quality reference.

Each problem draws a start and a goal within the position limits that the velocity limits allow
within the horizon (no joint needs more than 60 % of the horizon at its speed limit), a person
(a synthetic reach, or a recorded one with --data, predicted from its first second by the reach
predictor, placed in front of the robot with a random shift) and, for one problem in four, a box
or a sphere on the nominal's path, clear of the arm at the start and the goal. Each problem's time
is the median of its own over three passes over the suite (``--passes``). Targets at T = 20:
median <= 2 ms, p95 <= 5 ms, max <= 15 ms; at T = 100: median <= 20 ms; the objective within
0.5 % of the reference on 95 % of the problems and never 2 % above it.

Run: python benches/suite.py [--data ../shared/data/luo_berenson_reaching/trajectories] [--seed 0] [--passes 3]
"""

import argparse
from dataclasses import dataclass

import numpy as np

import comoto
from comoto.human import ReachPredictor, Skeleton, load_recorded, synthetic
from comoto.scenarios import paper_scenarios

#: The quality reference: tight stopping rules, and iterations enough for them (with TrajOpt's
#: 40 per penalty iteration, 9 of the 20 reference solves at T = 100 stopped at the limit).
TIGHT = {"min_approx_improve": 1e-9, "min_approx_improve_frac": 1e-9, "max_iter": 200}

#: What the person attends to and the goals an observer considers: those of the paper's scenes.
_SCENE = paper_scenarios()[1]
_ROBOT = comoto.Robot.iiwa14()
TARGET = _SCENE.to_base(_SCENE.target_object)
GOALS = np.array([_ROBOT.fk(q, "tool0")[:3, 3] for q in _SCENE.goals.values()])


@dataclass
class Problem:
    timesteps: int
    dt: float
    start: np.ndarray
    goal: np.ndarray
    human: comoto.HumanPrediction
    obstacles: list


def draw_pair(robot, rng, horizon, margin=0.05, share=0.6):
    """A start and a goal within the position limits, no joint further apart than ``share`` of
    what its velocity limit covers in ``horizon``."""
    lower, upper = robot.lower_limits, robot.upper_limits
    span = upper - lower
    while True:
        start = rng.uniform(lower + margin * span, upper - margin * span)
        goal = rng.uniform(lower + margin * span, upper - margin * span)
        if np.all(np.abs(goal - start) <= share * horizon * robot.velocity_limits):
            return start, goal


def clearance(q, obstacle):
    """The distance from the arm at ``q`` to ``obstacle`` (every link has a collision shape but
    the tool frame)."""
    return min(_ROBOT.signed_distance(q, link, obstacle).distance for link in _ROBOT.link_names if link != _ROBOT.tip_link)


def make_suite(seed=0, n20=100, n100=20, data=None):
    """The suite's problems, and the kinds of people they hold."""
    rng = np.random.default_rng(seed)
    robot = _ROBOT
    training = synthetic(100, seed=seed)
    predictor = ReachPredictor(random_state=seed).fit(training + [m.still() for m in training])
    people = load_recorded(data)[0] if data else synthetic(n20 + n100, seed=seed + 1)
    scenario = _SCENE
    planners = {}
    problems = []
    for k, (timesteps, dt) in enumerate([(20, 0.1)] * n20 + [(100, 0.02)] * n100):
        motion = people[k % len(people)]
        if k % 3 == 2:
            motion = motion.still()
        shift = scenario.humans[0].world_offset + rng.uniform(-0.15, 0.15, size=3)
        predictor.set_params(skeleton=Skeleton(world_offset=tuple(shift)))
        predicted = predictor.predict(motion.frames[:100], horizon=timesteps, dt=dt)
        human = comoto.HumanPrediction(predicted.times, scenario.to_base(predicted.means), predicted.covariances)
        start, goal = draw_pair(robot, rng, (timesteps - 1) * dt)
        obstacles = []
        if k % 4 == 3 and timesteps not in planners:
            planners[timesteps] = planner_for(Problem(timesteps, dt, start, goal, human, []))
        while k % 4 == 3:
            planner = planners[timesteps]
            middle = robot.fk(planner.nominal(start, goal).trajectory(0.5 * (timesteps - 1) * dt), "tool0")[:3, 3]
            obstacles = [comoto.Box([0.1, 0.1, 0.1], middle) if k % 8 == 3 else comoto.Sphere(0.05, middle)]
            # The start and goal are fixed: an obstacle within the clearance of either leaves no
            # motion that keeps it.
            if min(clearance(q, obstacles[0]) for q in (start, goal)) > planner.d_safe:
                break
            start, goal = draw_pair(robot, rng, (timesteps - 1) * dt)
        problems.append(Problem(timesteps, dt, start, goal, human, obstacles))
    return problems, ("recorded" if data else "synthetic")


def planner_for(problem, **settings):
    return comoto.Planner(_ROBOT, timesteps=problem.timesteps, dt=problem.dt, **settings)


def plan(planner, problem, from_nominal=False):
    """CoMOTO as the planner makes it (on a long horizon, through a coarser plan first), or from
    the problem's nominal only."""
    nominal = planner.nominal(problem.start, problem.goal, obstacles=problem.obstacles)
    return planner.plan(problem.start, problem.goal, problem.human, nominal=nominal, target_object=TARGET, candidate_goals=GOALS,
                        obstacles=problem.obstacles, initial=nominal if from_nominal else None)


def solve(problems, from_nominal=False, **settings):
    """Solve every problem; one record per problem."""
    planners = {}
    records = []
    for p in problems:
        planner = planners.setdefault(p.timesteps, planner_for(p, **settings))
        result = plan(planner, p, from_nominal)
        traj = result.trajectory
        lo, _, hi, _ = traj.extremes(0)
        active = (traj.peak_ratio(_ROBOT.velocity_limits).max() > 0.999
                  or np.any(hi > _ROBOT.upper_limits - 1e-3) or np.any(lo < _ROBOT.lower_limits + 1e-3))
        traj.check_limits(_ROBOT.lower_limits, _ROBOT.upper_limits, _ROBOT.velocity_limits)
        records.append({"T": p.timesteps, "obstacle": bool(p.obstacles), "time": result.solve_time, "qp": result.timings["qp"], "clarabel": result.timings["clarabel"],
                        "iterations": result.iterations,
                        "qps": result.qp_solves, "status": result.status, "objective": result.objective, "active": active})
    return records


def solve_timed(problems, passes=3):
    """:func:`solve` in ``passes`` passes over the suite, each problem's times the median of its
    own, as the core's suite takes them (``cargo bench --bench suite``): a stall of the machine in
    one pass moves no figure."""
    runs = [solve(problems) for _ in range(passes)]
    for k, record in enumerate(runs[0]):
        for key in ("time", "qp", "clarabel"):
            record[key] = float(np.median([run[k][key] for run in runs]))
    return runs[0]


def summary(records, reference, timesteps):
    rows = [(r, ref) for r, ref in zip(records, reference) if r["T"] == timesteps]
    if not rows:
        return None
    times = np.array([r["time"] for r, _ in rows]) * 1e3
    # Against a reference that converged: one that did not is no bound on the objective.
    gap = np.array([(r["objective"] - ref["objective"]) / abs(ref["objective"]) for r, ref in rows if ref["status"] == "Converged"]) * 100
    return {
        "problems": len(rows), "median ms": np.median(times), "p95 ms": np.percentile(times, 95), "max ms": times.max(),
        "iterations": np.median([r["iterations"] for r, _ in rows]), "QPs": np.median([r["qps"] for r, _ in rows]),
        "subproblems %": 100 * sum(r["qp"] for r, _ in rows) / sum(r["time"] for r, _ in rows),
        "Clarabel %": 100 * sum(r["clarabel"] for r, _ in rows) / sum(r["time"] for r, _ in rows),
        "converged %": 100 * np.mean([r["status"] == "Converged" for r, _ in rows]),
        "limits active %": 100 * np.mean([r["active"] for r, _ in rows]),
        "references converged": len(gap), "gap <= 0.5 %": 100 * np.mean(gap <= 0.5), "mean gap %": gap.mean(), "max gap %": gap.max(),
        "reference ms": np.median([ref["time"] for _, ref in rows]) * 1e3,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="folder of recorded motions for the people (default: synthetic)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n20", type=int, default=100, help="problems at T = 20")
    parser.add_argument("--n100", type=int, default=20, help="problems at T = 100")
    parser.add_argument("--passes", type=int, default=3, help="passes over the suite; each problem's time the median of its own")
    args = parser.parse_args()
    problems, people = make_suite(args.seed, args.n20, args.n100, args.data)
    solve(problems[:3])  # warm up
    # The reference solves from the nominal alone: no shortcut of the planner's is in it.
    records, reference = solve_timed(problems, args.passes), solve(problems, from_nominal=True, **TIGHT)
    print(f"{len(problems)} problems, {people} people, seed {args.seed}; limits: the URDF's position and velocity limits")
    for timesteps in (20, 100):
        s = summary(records, reference, timesteps)
        if s:
            print(f"T = {timesteps}: " + ", ".join(f"{k} {v:.3g}" for k, v in s.items()))
            for obstacle in (True, False):
                times = np.array([r["time"] for r in records if r["T"] == timesteps and r["obstacle"] == obstacle]) * 1e3
                if len(times):
                    print(f"  {len(times)} problems {'with' if obstacle else 'without'} an obstacle: median ms {np.median(times):.3g}, "
                          f"p95 ms {np.percentile(times, 95):.3g}, max ms {times.max():.3g}")
    failed = [r["status"] for r in records if r["status"] != "Converged"]
    if failed:
        print("not converged:", ", ".join(sorted(set(failed))))


if __name__ == "__main__":
    main()
