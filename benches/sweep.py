"""A sweep of the paper's 3 scenarios x 5 people x 5 approaches x 5 factors (executed in MuJoCo),
in this process and on a Dask LocalCluster of 2 workers: the wall-clock time of each, the speed-up, and whether
the two sweeps' results are identical (target: under 10 minutes on 2 workers).

Run: python benches/sweep.py [--data DIR] [--points 5] [--workers 1 2]
"""

import argparse
import tempfile
import time

from comoto import experiment, sweep
from comoto.scenarios import paper_scenarios


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="recorded motions (default: the local cache if present, else synthetic people)")
    parser.add_argument("--points", type=int, default=5)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--execute", choices=experiment.EXECUTIONS, default="mujoco")
    args = parser.parse_args()
    scenarios = paper_scenarios()
    people = {h.trajectory for s in scenarios for h in s.humans}
    run = experiment.Experiment(experiment.MotionSource.choose(args.data, test=people), execution=args.execute)
    n_trials = len(sweep.tasks(scenarios, sweep.factors(args.points)))
    documents, times = {}, {}
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as out:
            started = time.perf_counter()
            # One worker is this process (no Dask); more are a LocalCluster's.
            documents[workers] = sweep.run(run, scenarios, out, n_points=args.points, jobs=workers, progress=lambda _: None)
            times[workers] = time.perf_counter() - started
        print(f"{workers} worker(s): {n_trials} trials in {times[workers]:.0f} s ({times[workers] / n_trials:.2f} s per trial), "
              f"{len(documents[workers]['failures'])} failed")
    first = args.workers[0]
    for workers in args.workers[1:]:
        same = documents[workers] == documents[first]
        print(f"{workers} workers against {first}: {times[first] / times[workers]:.2f}x faster, results identical: {same}")


if __name__ == "__main__":
    main()
