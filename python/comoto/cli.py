"""The ``comoto`` command line."""

import argparse
import sys

import numpy as np

from . import __version__
from .errors import ComotoError
from .robot import Robot


#: Argument names in the library's messages, and the flags that set them here.
_FLAGS = {"pass tip_link": "pass --tip", "pass base_link": "pass --base", "tip_link:": "--tip:", "base_link:": "--base:"}


def _package(text):
    name, sep, folder = text.partition("=")
    if not (sep and name and folder):
        raise argparse.ArgumentTypeError(f"expected NAME=DIR, got {text!r}")
    return name, folder


def _positive(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer of at least 1, got {text}")
    return value


def _demo(args):
    """Load a robot and print its tip pose at a configuration."""
    try:
        robot = Robot.from_urdf(args.urdf, package_paths=dict(args.package), base_link=args.base, tip_link=args.tip) if args.urdf else Robot.iiwa14()
    except ComotoError as error:
        message = str(error)
        for name, flag in _FLAGS.items():
            message = message.replace(name, flag)
        raise type(error)(message) from None
    q = np.zeros(robot.dof) if args.q is None else np.array(args.q, dtype=float)
    pose = robot.fk(q, robot.tip_link)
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


def _evaluate(args):
    """Run the paper's experiment and write its table and pictures."""
    import shutil
    from pathlib import Path

    from . import experiment, metrics, plots, report, stats
    from .scenarios import CLOSED_LOOP_APPROACHES, SCENARIO_DIR, Scenario, ScenarioError, changing_scenarios, paper_scenarios

    def scenario(name):
        if name.endswith(".toml") or Path(name).is_file():
            return Scenario.load(name)
        known = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
        if name not in known:
            raise ScenarioError(f"unknown scenario '{name}' (known: {', '.join(known)}; or give a .toml file)")
        return Scenario.load(SCENARIO_DIR / f"{name}.toml")

    scenarios = [scenario(s) for s in args.scenario] if args.scenario else paper_scenarios() + (changing_scenarios() if args.closed_loop else [])
    if args.limits:
        scenarios = [s.with_limits(args.limits) for s in scenarios]
    people = {n for s in scenarios for h in s.humans for n in h.trajectories}
    source = experiment.MotionSource.choose(args.data, seed=args.seed, test=people | set(experiment.TEST_TRAJECTORIES))
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        if not args.force:
            print(f"comoto: error: output folder '{out}' exists and is not empty (pass --force to overwrite)", file=sys.stderr)
            return 2
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    limits = ", ".join(sorted({s.limits for s in scenarios}))
    print(f"people: {source.kind} ({source.location}); profile: {args.profile}; limits: {limits}; execution: {args.execute}; "
          "fitting the motion predictor...")
    run = experiment.Experiment(source, profile=args.profile, seed=args.seed, execution=args.execute, closed_loop=args.closed_loop)
    results, separations = experiment.run(run, scenarios, out, jobs=args.jobs)
    summary = stats.summarize(results["trials"])
    results["scenarios"] = summary
    results["stats"] = stats.statistics(results["trials"], [s.name for s in scenarios])
    (out / "results.json").write_text(experiment.dumps(results))
    (out / "table.md").write_text(report.markdown(summary, results["stats"]))
    report.write_csv(out / "table.csv", summary)
    for scenario in summary:
        plots.radar(out / f"radar_{scenario}.png", scenario, summary[scenario])
        plots.separation(out / f"separation_{scenario}.png", scenario, separations.get(scenario, []))
        if args.closed_loop:
            plots.separation(out / f"closed_loop_{scenario}.png", scenario, separations.get(scenario, []), floor=metrics.PROTECTIVE_DISTANCE_M,
                             approaches=("comoto",) + CLOSED_LOOP_APPROACHES)
            plots.solve_times(out / f"solve_times_{scenario}.png", scenario, [t for t in results["trials"] if t["scenario"] == scenario], period=0.05)
    print()
    print(report.terminal(summary, results["stats"], bold=sys.stdout.isatty()))
    if results["failures"]:
        print(f"\n{len(results['failures'])} trial(s) failed; see results.json")
    print(f"\nwrote {out}/: results.json, table.md, table.csv, radar_*.png, separation_*.png" + (", closed_loop_*.png, solve_times_*.png" if args.closed_loop else ""))
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="comoto", description="Anticipatory human-robot collaboration (CoMOTO).")
    parser.add_argument("--version", action="version", version=f"comoto {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="load a robot (the built-in iiwa by default) and print its tip pose")
    demo.add_argument("--urdf", help="a URDF file instead of the built-in iiwa")
    demo.add_argument("--package", type=_package, action="append", default=[], metavar="NAME=DIR",
                      help="where package://NAME/... mesh paths point (repeatable)")
    demo.add_argument("--base", help="first link of the chain (default: the root)")
    demo.add_argument("--tip", help="last link of the chain (default: the end of the longest chain of actuated joints)")
    demo.add_argument("--q", type=float, nargs="+", help="joint values (rad); zeros by default")
    demo.set_defaults(run=_demo)
    run = commands.add_parser("evaluate", help="run the paper's experiment: three scenarios, CoMOTO and four baselines, the table")
    run.add_argument("--data", help="folder of recorded motions (default: the local cache if present, else synthetic people)")
    run.add_argument("--scenario", action="append", help="a scenario name or TOML file (repeatable; default: the paper's three)")
    run.add_argument("--profile", choices=["default", "paper"], default="default", help="weight profile (default: default)")
    run.add_argument("--limits", choices=["urdf", "paper"],
                     help="the real arm's limits from an in-limit start, or the paper's +-2 pi without velocity limits from its start "
                          "(default: each scenario's, the real arm's in the shipped ones)")
    run.add_argument("--execute", choices=["mujoco", "kinematic"], default="mujoco",
                     help="run every motion in MuJoCo (default), or keep the ideal trajectories")
    run.add_argument("--closed-loop", action="store_true",
                     help="also run receding-horizon CoMOTO at 20 Hz with the GMM, constant-position and current-frame predictors "
                          "(and, by default, the scenarios where the person changes what they do)")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--jobs", type=_positive, default=1, help="trials run in parallel processes (default: 1)")
    run.add_argument("--out", default="comoto-results", help="output folder (default: comoto-results)")
    run.add_argument("--force", action="store_true", help="overwrite a non-empty output folder")
    run.set_defaults(run=_evaluate)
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
