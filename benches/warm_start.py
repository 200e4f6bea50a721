"""Replanning after a small change of the prediction: the person of each suite problem (T = 20)
moves 2 cm, and CoMOTO plans again cold (from the nominal), warm (from the previous plan), and
warm with a smaller initial trust size (0.02 rad instead of TrajOpt's 0.1), as a receding-horizon
loop would. Prints the median time, subproblems and the objective against the cold replan's.

Run: python benches/warm_start.py [--n 50] [--seed 0]
"""

import argparse

import numpy as np
import suite

import comoto


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=50, help="suite problems at T = 20")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    problems, _ = suite.make_suite(args.seed, args.n, 0)
    rng = np.random.default_rng(args.seed)
    cold = suite.planner_for(problems[0])
    small = suite.planner_for(problems[0], trust_box_size=0.02)
    rows = {"cold": [], "warm": [], "warm, trust 0.02": []}
    for p in problems:
        first = suite.plan(cold, p)
        shift = rng.normal(0, 1, 3)
        moved = comoto.HumanPrediction(p.human.times, p.human.means + 0.02 * shift / np.linalg.norm(shift), p.human.covariances)
        nominal = cold.nominal(p.start, p.goal, obstacles=p.obstacles)
        scene = {"nominal": nominal, "target_object": suite.TARGET, "candidate_goals": suite.GOALS, "obstacles": p.obstacles}
        results = {"cold": cold.plan(p.start, p.goal, moved, **scene),
                   "warm": cold.plan(p.start, p.goal, moved, initial=first.trajectory, **scene),
                   "warm, trust 0.02": small.plan(p.start, p.goal, moved, initial=first.trajectory, **scene)}
        for name, r in results.items():
            rows[name].append((r.solve_time, r.qp_solves, r.objective / results["cold"].objective - 1, r.success))
    print(f"{len(problems)} replans after the person moved 2 cm (T = 20, the real limits)")
    for name, values in rows.items():
        t, q, gap, ok = (np.array(v, dtype=float) for v in zip(*values))
        print(f"{name:>17s}: median {np.median(t) * 1e3:5.2f} ms, p95 {np.percentile(t, 95) * 1e3:5.2f} ms, {np.median(q):.0f} subproblems; "
              f"objective vs cold: median {np.median(gap) * 100:+.2f} %, worst {gap.max() * 100:+.2f} %; {ok.mean() * 100:.0f} % converged")


if __name__ == "__main__":
    main()
