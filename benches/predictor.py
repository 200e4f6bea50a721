"""The predictors' speed: fitting on 200 motions and one prediction, for the labelled and the
online library (100 reaches and their 100 still versions, the paper's recipe, predicting from the
first second) and for the window predictor (200 reaches, predicting from a window ending 1.2 s in).
Recorded reaches from --data when given, else the synthetic generator.
Targets: fit under 30 s; one prediction under 2 ms, as the closed loop predicts 20 times a second.

Run: python benches/predictor.py [--data ../shared/data/luo_berenson_reaching/trajectories]
"""

import argparse
import statistics
import time

from comoto.human import ReachPredictor, WindowPredictor, load_recorded, synthetic


def timed(fit, predict, observed):
    """Fit time and the median of one prediction per observed window (s)."""
    started = time.perf_counter()
    predictor = fit()
    fit_s = time.perf_counter() - started
    times = []
    for frames in observed:
        started = time.perf_counter()
        predict(predictor, frames)
        times.append(time.perf_counter() - started)
    return predictor, fit_s, statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="folder of recorded motions (default: synthetic)")
    parser.add_argument("--runs", type=int, default=50, help="predictions to time")
    args = parser.parse_args()
    reaches = load_recorded(args.data)[0] if args.data else synthetic(200, seed=0)
    library = reaches[:100] + [m.still() for m in reaches[:100]]
    source = "recorded" if args.data else "synthetic"
    for mode in ("labelled", "online"):
        predictor, fit, predict = timed(lambda: ReachPredictor(mode=mode, random_state=0).fit(library), lambda p, f: p.predict(f),
                                        [m.frames[:100] for m in reaches[: args.runs]])
        print(f"{mode:>9s} library on {len(library)} {source} motions: fit {fit:6.1f} s (target < 30 s), {len(predictor.classes_)} classes;"
              f" prediction median {predict * 1e3:.2f} ms (target < 2 ms)")
    window = reaches[:200]
    _, fit, predict = timed(lambda: WindowPredictor(random_state=0).fit(window), lambda p, f: p.predict(f),
                            [m.frames[:120] for m in reaches[: args.runs]])
    print(f"   window predictor on {len(window)} {source} reaches: fit {fit:6.1f} s (target < 30 s);"
          f" prediction median {predict * 1e3:.2f} ms (target < 2 ms)")


if __name__ == "__main__":
    main()
