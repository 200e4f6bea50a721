"""The window predictor's lags and calibration bins chosen by nested cross-validation: for each
outer fold (5-fold by trajectory, as ``comoto predict-eval``), every candidate is scored by 3-fold
cross-validation inside the training fold alone, on the palm FDE 1.9 s ahead over the constant-
position reference's, averaged over window ends 1.0, 1.25, ... 2.5 s; the best is fitted on the
whole training fold and scored on the held-out one. Prints each fold's choice and the held-out
figures from every window end, beside the reference.

Run: python benches/window_selection.py --data ../shared/data/luo_berenson_reaching/trajectories
"""

import argparse
import itertools

import numpy as np

from comoto.cli import _folds
from comoto.human import RATE_HZ, ConstantPosition, WindowPredictor, evaluate_predictor

CANDIDATES = [{"lags": lags, "speed_bins": bins} for lags, bins in itertools.product([(10, 30), (10, 30, 99)], [1, 5, 12])]
ENDS_S = np.arange(1.0, 2.51, 0.25)


def fde_by_end(model, motions):
    """Palm FDE from each window end with a test motion that long."""
    out = {}
    for end in ENDS_S:
        frames = int(round(end * RATE_HZ))
        if any(m.n_frames >= frames for m in motions):
            out[end] = evaluate_predictor(model, motions, window_end=frames)["palm_fde"]
    return out


def score(params, train, seed):
    """Mean over inner folds and window ends of the window predictor's palm FDE over the
    reference's (lower is better)."""
    ratios = []
    order = np.random.default_rng(seed).permutation(len(train))
    for inner in np.array_split(order, 3):
        fit = [train[i] for i in order if i not in set(inner)]
        held = [train[i] for i in inner]
        window, reference = fde_by_end(WindowPredictor(random_state=seed, **params).fit(fit), held), fde_by_end(ConstantPosition().fit(fit), held)
        ratios += [window[e] / reference[e] for e in window]
    return float(np.mean(ratios))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    held_out = {"window": {e: [] for e in ENDS_S}, "reference": {e: [] for e in ENDS_S}}
    first = []
    for k, (train, test) in enumerate(_folds(args.data, args.data, 100, 5, args.seed), start=1):
        scores = [score(p, train, args.seed) for p in CANDIDATES]
        best = CANDIDATES[int(np.argmin(scores))]
        print(f"fold {k}: " + ", ".join(f"lags {p['lags']} bins {p['speed_bins']}: {s:.3f}" for p, s in zip(CANDIDATES, scores)) + f" -> {best}")
        model = WindowPredictor(random_state=args.seed, **best).fit(train)
        for name, fitted in (("window", model), ("reference", ConstantPosition().fit(train))):
            for e, v in fde_by_end(fitted, test).items():
                held_out[name][e].append(v)
        figures = evaluate_predictor(model, test)
        first.append((figures["palm_fde"], figures["palm_coverage_95"], figures["elbow_coverage_95"]))
    fde, palm, elbow = np.mean(first, axis=0)
    print(f"\nheld out, first second: palm FDE {100 * fde:.2f} cm, 95 % coverage palm {100 * palm:.1f} %, elbow {100 * elbow:.1f} %")
    print("palm FDE by window end (cm, mean over folds): window GMR against holding the last frame")
    for e in ENDS_S:
        w, r = np.mean(held_out["window"][e]), np.mean(held_out["reference"][e])
        print(f"  {e:.2f} s: {100 * w:.2f} against {100 * r:.2f} ({w / r:.2f})")


if __name__ == "__main__":
    main()
