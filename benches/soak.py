"""Soak: many plans in a loop keep the process's resident memory flat, and two threads planning at
once give exactly the serial results. Plans the suite's T = 20 problems round and round (CoMOTO
with the real limits), and prints the resident memory after warm-up and at the end, and whether
the threaded plans match.

Run: python benches/soak.py [--plans 10000] [--threads 1000]
"""

import argparse
import resource
import threading

import numpy as np
import suite


def resident_mb():
    """The process's resident memory now (MB), from /proc (Linux)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * resource.getpagesize() / 2**20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=10000, help="plans in the soak loop")
    parser.add_argument("--threads", type=int, default=1000, help="plans per thread in the thread check")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    problems, _ = suite.make_suite(args.seed, 20, 0)
    planner = suite.planner_for(problems[0])
    warm_up = max(args.plans // 10, 1)
    for k in range(args.plans):
        suite.plan(planner, problems[k % len(problems)])
        if k + 1 == warm_up:
            after_warm_up = resident_mb()
    final = resident_mb()
    print(f"{args.plans} plans: resident memory {after_warm_up:.1f} MB after {warm_up}, {final:.1f} MB at the end "
          f"({100 * (final / after_warm_up - 1):+.2f} %)")

    serial = [suite.plan(planner, problems[k % len(problems)]).trajectory.positions for k in range(args.threads)]
    threaded = [[None] * args.threads for _ in range(2)]

    def run(i):
        for k in range(args.threads):
            threaded[i][k] = suite.plan(planner, problems[k % len(problems)]).trajectory.positions

    workers = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    same = all(np.array_equal(a, b) for results in threaded for a, b in zip(results, serial))
    print(f"2 threads x {args.threads} plans: {'identical to' if same else 'DIFFERENT from'} the serial results")


if __name__ == "__main__":
    main()
