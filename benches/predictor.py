"""The reach predictor's speed: fitting on 200 motions (100 reaches and their 100 still versions,
the paper's recipe) and one prediction from the first second, for the labelled and the online
library. Recorded reaches from --data when given, else the synthetic generator.
Targets: fit under 30 s, one prediction under 20 ms.

Run: python benches/predictor.py [--data ../shared/data/luo_berenson_reaching/trajectories]
"""

import argparse
import statistics
import time

from comoto.human import ReachPredictor, load_recorded, synthetic


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="folder of recorded motions (default: synthetic)")
    parser.add_argument("--runs", type=int, default=50, help="predictions to time")
    args = parser.parse_args()
    reaches = load_recorded(args.data)[0][:100] if args.data else synthetic(100, seed=0)
    motions = reaches + [m.still() for m in reaches]
    print(f"{len(motions)} motions ({'recorded' if args.data else 'synthetic'})")
    for mode in ("labelled", "online"):
        started = time.perf_counter()
        predictor = ReachPredictor(mode=mode, random_state=0).fit(motions)
        fit = time.perf_counter() - started
        times = []
        for motion in reaches[: args.runs]:
            started = time.perf_counter()
            predictor.predict(motion.frames[:100])
            times.append(time.perf_counter() - started)
        print(f"{mode:>9s}: fit {fit:6.1f} s (target < 30 s), {len(predictor.classes_)} classes;"
              f" prediction median {statistics.median(times) * 1e3:.1f} ms (target < 20 ms)")


if __name__ == "__main__":
    main()
