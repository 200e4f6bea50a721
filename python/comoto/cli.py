"""The ``comoto`` command line."""

import argparse
import sys

import numpy as np

from . import __version__
from .errors import ComotoError
from .robot import Robot


def _demo(args):
    """Load a robot and print its tip pose at a configuration."""
    robot = Robot.from_urdf(args.urdf, tip_link=args.tip) if args.urdf else Robot.iiwa14()
    q = np.zeros(robot.dof) if args.q is None else np.array(args.q, dtype=float)
    pose = robot.fk(q, robot.link_names[-1] if args.tip is None else args.tip)
    print(robot)
    print("joints:", ", ".join(robot.joint_names))
    print("q:", np.array2string(q, precision=4))
    with np.printoptions(precision=4, suppress=True):
        print(f"T_base_tip at q:\n{pose}")
    return 0


def _training_and_test(train_dir, test_dir, n_train):
    """Up to ``n_train`` reaches to train on and the reaches to test on. From one folder, every
    fourth motion (by trajectory number) is held out for testing."""
    from pathlib import Path

    from .human import load_recorded

    train, problems = load_recorded(train_dir)
    for p in problems:
        print(f"skipped {p.path.name}: {p.reason}", file=sys.stderr)
    if Path(train_dir).resolve() == Path(test_dir).resolve():
        test = train[3::4]
        train = [m for i, m in enumerate(train) if i % 4 != 3]
    else:
        test, problems = load_recorded(test_dir)
        for p in problems:
            print(f"skipped {p.path.name}: {p.reason}", file=sys.stderr)
    return train[:n_train], test


def _predict_eval(args):
    """Train the reach predictor by the paper's recipe and report its figures on unseen reaches."""
    import json
    import time

    from .human import ReachPredictor, evaluate_predictor

    train, test = _training_and_test(args.train, args.test, args.n_train)
    motions = train + [m.still() for m in train]
    print(f"training on {len(train)} reaching and {len(train)} still motions ({args.mode}), testing on {len(test)} reaches")
    started = time.perf_counter()
    predictor = ReachPredictor(mode=args.mode, random_state=args.seed).fit(motions)
    print(f"fitted in {time.perf_counter() - started:.1f} s: {len(predictor.classes_)} classes")
    figures = evaluate_predictor(predictor, test)
    for name, value in figures.items():
        unit = " m" if name.endswith(("ade", "fde")) else ""
        print(f"{name:>24s}: {value:.4f}{unit}" if isinstance(value, float) else f"{name:>24s}: {value}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"mode": args.mode, "seed": args.seed, "n_train": len(train), **figures}, out, indent=2)
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="comoto", description="Anticipatory human-robot collaboration (CoMOTO).")
    parser.add_argument("--version", action="version", version=f"comoto {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="load a robot (the built-in iiwa by default) and print its tip pose")
    demo.add_argument("--urdf", help="a URDF file instead of the built-in iiwa")
    demo.add_argument("--tip", help="tip link of the chain")
    demo.add_argument("--q", type=float, nargs="+", help="joint values (rad); zeros by default")
    demo.set_defaults(run=_demo)
    evaluate = commands.add_parser("predict-eval", help="train the motion predictor on recorded reaches and evaluate it on unseen ones")
    evaluate.add_argument("--train", required=True, help="folder of recorded motions to train on")
    evaluate.add_argument("--test", required=True, help="folder of recorded motions to test on (the same folder holds out every fourth)")
    evaluate.add_argument("--json", help="also write the figures to this JSON file")
    evaluate.add_argument("--mode", choices=["labelled", "online"], default="labelled", help="how the library is grown (default: labelled)")
    evaluate.add_argument("--n-train", type=int, default=100, help="reaching motions to train on (each also gives a still one)")
    evaluate.add_argument("--seed", type=int, default=0)
    evaluate.set_defaults(run=_predict_eval)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ComotoError, OSError) as error:
        print(f"comoto: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
