"""The online library's palm threshold chosen by nested cross-validation: on each of 5 outer
folds by trajectory, 3 inner folds of its training reaches score each candidate threshold (best
reach-vs-still classification, then lower palm FDE), and the outer test fold scores the chosen one.
Recorded reaches from --data (the synthetic generator's are too alike to tell thresholds apart).

Run: python benches/online_threshold.py --data ../shared/data/luo_berenson_reaching/trajectories
"""

import argparse

import numpy as np
from sklearn.model_selection import KFold

from comoto.human import ReachPredictor, evaluate_predictor, load_recorded

#: Candidates: fewer classes, the authors' threshold (the default), nearly a class per motion.
THRESHOLDS = (-20.0, ReachPredictor().palm_threshold, 0.0)


def fit(reaches, threshold, seed):
    return ReachPredictor(mode="online", palm_threshold=threshold, random_state=seed).fit(reaches + [m.still() for m in reaches])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="folder of recorded motions")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    motions = load_recorded(args.data)[0]
    outer = []
    for k, (train_index, test_index) in enumerate(KFold(5, shuffle=True, random_state=args.seed).split(motions), start=1):
        train, test = [motions[i] for i in train_index], [motions[i] for i in test_index]
        scores = {}
        for threshold in THRESHOLDS:
            inner = [evaluate_predictor(fit([train[i] for i in a], threshold, args.seed), [train[i] for i in b])
                     for a, b in KFold(3, shuffle=True, random_state=args.seed).split(train)]
            scores[threshold] = (np.mean([f["classification_accuracy"] for f in inner]), -np.mean([f["palm_fde"] for f in inner]))
        chosen = max(scores, key=scores.get)
        outer.append(evaluate_predictor(fit(train, chosen, args.seed), test))
        inner_text = ", ".join(f"{t:.1f}: {a:.1%} / {-f * 100:.1f} cm" for t, (a, f) in scores.items())
        print(f"fold {k}: inner (classified / palm FDE) {inner_text}; chosen {chosen:.1f}; held out: "
              f"{outer[-1]['classification_accuracy']:.1%}, {outer[-1]['palm_fde'] * 100:.1f} cm, coverage {outer[-1]['coverage_95']:.1%}")
    accuracy = [f["classification_accuracy"] for f in outer]
    print(f"held out, mean over folds: classified {np.mean(accuracy):.1%} ± {np.std(accuracy, ddof=1):.1%}, "
          f"palm FDE {np.mean([f['palm_fde'] for f in outer]) * 100:.1f} cm, coverage {np.mean([f['coverage_95'] for f in outer]):.1%}")


if __name__ == "__main__":
    main()
