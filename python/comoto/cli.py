"""The ``comoto`` command line."""

import argparse
import sys

import numpy as np

from . import __version__
from .errors import ComotoError, InputError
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


def _folds(train_dir, test_dir, n_train, k, seed):
    """``[(training reaches, test reaches)]``: one pair from two folders, or ``k`` folds by
    trajectory over one (each reach a test reach once), each training set cut to ``n_train``."""
    from pathlib import Path

    from sklearn.model_selection import KFold

    from .human import load_recorded

    def load(folder):
        motions, problems = load_recorded(folder)
        for p in problems:
            print(f"skipped {p.path.name}: {p.reason}", file=sys.stderr)
        return motions

    train = load(train_dir)
    if Path(train_dir).resolve() != Path(test_dir).resolve():
        return [(train[:n_train], load(test_dir))]
    if k < 2:
        raise InputError(f"--folds: cross-validation over one folder needs at least 2 folds, got {k}")
    splits = KFold(n_splits=k, shuffle=True, random_state=seed).split(train)
    return [([train[i] for i in fit][:n_train], [train[i] for i in held]) for fit, held in splits]


#: The predictors ``predict-eval`` compares, in its columns' order.
PREDICTOR_NAMES = {"gmm": "GMM library", "window": "window GMR", "constant-position": "constant position", "constant-velocity": "constant velocity"}


def _summary(runs):
    """Mean and SD over folds of each figure that is a number."""
    return {metric: {"mean": float(np.mean([r[metric] for r in runs])), "sd": float(np.std([r[metric] for r in runs], ddof=1)) if len(runs) > 1 else 0.0}
            for metric in runs[0] if isinstance(runs[0][metric], (int, float)) and not isinstance(runs[0][metric], bool)}


def _predict_eval(args):
    """Train the reach predictors and report their figures on unseen reaches, beside the
    constant-position and constant-velocity references, over folds; from the first second, and with
    ``--from-any-moment`` from later window ends too."""
    import json
    import time

    from .human import REACH_SPEED, RATE_HZ, ConstantPosition, ConstantVelocity, ReachPredictor, WindowPredictor, evaluate_predictor, reach_end

    folds = _folds(args.train, args.test, args.n_train, args.folds, args.seed)
    ends_s = np.arange(1.0, args.max_window_end + 1e-9, 0.25) if args.from_any_moment else []
    figures = {name: [] for name in PREDICTOR_NAMES}
    by_end = {name: {float(e): [] for e in ends_s} for name in PREDICTOR_NAMES}
    reaching = {name: {float(e): [] for e in ends_s} for name in PREDICTOR_NAMES}  # only the reaches that go on
    for k, (train, test) in enumerate(folds, start=1):
        fit_s = {}
        for name, make in (("gmm", lambda: ReachPredictor(mode=args.mode, random_state=args.seed, verbose=1).fit(train + [m.still() for m in train])),
                           ("window", lambda: WindowPredictor(random_state=args.seed).fit(train)),
                           ("constant-position", lambda: ConstantPosition().fit(train)),
                           ("constant-velocity", lambda: ConstantVelocity().fit(train))):
            started = time.perf_counter()
            model = make()
            fit_s[name] = time.perf_counter() - started
            figures[name].append({**evaluate_predictor(model, test), "fit_s": fit_s[name]})
            for e in ends_s:
                frames = int(round(e * RATE_HZ))
                by_end[name][float(e)].append(evaluate_predictor(model, test, window_end=frames))
                if any(m.n_frames >= frames and reach_end(m) > frames for m in test):
                    reaching[name][float(e)].append(evaluate_predictor(model, test, window_end=frames, reaching=True))
        print(f"fold {k}/{len(folds)}: trained on {len(train)} reaches (GMM library: {args.mode}, with their still versions, "
              f"{fit_s['gmm']:.1f} s; window GMR {fit_s['window']:.1f} s), tested on {len(test)}")
    summary = {name: _summary(runs) for name, runs in figures.items()}
    print(f"\n{'':>24s}" + "".join(f"  {title:>17s}" for title in PREDICTOR_NAMES.values())
          + f"   (mean ± SD over {len(folds)} fold(s); {figures['gmm'][0]['scored_samples']})")
    for metric in summary["gmm"]:
        cells = ["n/a" if metric not in summary[n] else "{mean:.4f} ± {sd:.4f}".format(**summary[n][metric]) for n in PREDICTOR_NAMES]
        print(f"{metric:>24s}" + "".join(f"  {c:>17s}" for c in cells))
    moments = {name: {e: _summary(runs) for e, runs in ends.items()} for name, ends in by_end.items()}
    moving = {name: {e: _summary(runs) for e, runs in ends.items() if runs} for name, ends in reaching.items()}
    if args.from_any_moment:
        for title, table, runs in (("every reach recorded that long", moments, by_end),
                                   (f"only the reaches that go on past the window (the palm faster than {100 * REACH_SPEED:g} cm/s later)", moving, reaching)):
            print(f"\nfrom any moment, {title}: palm FDE (cm) and 95 % coverage (%) by the observed window's end, mean over folds")
            print(f"{'end (s)':>8s} {'reaches':>8s}" + "".join(f"  {name:>24s}" for name in PREDICTOR_NAMES.values()))
            for e in table["gmm"]:
                n = sum(r["n_test"] for r in runs["gmm"][e])
                cells = ["{:6.2f} cm {:5.1f} %".format(100 * table[p][e]["palm_fde"]["mean"], 100 * table[p][e]["coverage_95"]["mean"]) for p in PREDICTOR_NAMES]
                print(f"{e:8.2f} {n:8d}" + "".join(f"  {c:>24s}" for c in cells))
        if args.plot:
            from .plots import prediction_by_window_end

            prediction_by_window_end(args.plot, moments, moving, PREDICTOR_NAMES)
            print(f"wrote {args.plot}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"mode": args.mode, "seed": args.seed, "folds": len(folds), "summary": summary, "per_fold": figures,
                       "from_any_moment": {p: {str(e): s for e, s in ends.items()} for p, ends in moments.items()},
                       "from_any_moment_reaching": {p: {str(e): s for e, s in ends.items()} for p, ends in moving.items()}}, out, indent=2)
    return 0


def _scenario(name):
    """A scenario by name (a shipped one) or TOML file."""
    from pathlib import Path

    from .scenarios import SCENARIO_DIR, Scenario, ScenarioError

    if name.endswith(".toml") or Path(name).is_file():
        return Scenario.load(name)
    known = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    if name not in known:
        raise ScenarioError(f"unknown scenario '{name}' (known: {', '.join(known)}; or give a .toml file)")
    return Scenario.load(SCENARIO_DIR / f"{name}.toml")


def _experiment(args, scenarios, keep=False, closed_loop=False, clearance=None):
    """The people for ``scenarios``, the output folder ``--out`` (one that is not empty is an
    error, unless ``--force`` empties it or ``keep``), and the experiment that runs the trials,
    announced; nothing is written before the arguments and the data are checked."""
    import shutil
    from pathlib import Path

    from . import experiment

    out = Path(args.out)
    if out.exists() and any(out.iterdir()) and not (keep or args.force):
        raise InputError(f"output folder '{out}' exists and is not empty (pass --force to overwrite)")
    everyone = args.humans == "all" or any(s.humans == "all" for s in scenarios)
    people = {n for s in scenarios if s.humans != "all" for h in s.humans for n in h.trajectories}
    source = experiment.MotionSource.choose(args.data, seed=args.seed, test=people | set(experiment.TEST_TRAJECTORIES))
    for problem in source.skipped:
        print(f"skipped {problem.path.name}: {problem.reason}", file=sys.stderr)
    if out.exists() and not keep:
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    limits = ", ".join(sorted({s.limits for s in scenarios}))
    skipped = f", {len(source.skipped)} unusable file(s) skipped" if source.skipped else ""
    folds = f"; every person, {args.folds}-fold" if everyone else ""
    print(f"people: {source.kind} ({source.location}{skipped}{folds}); profile: {args.profile}; limits: {limits}; execution: {args.execute}; "
          "fitting the motion predictor...")
    run = experiment.Experiment(source, profile=args.profile, seed=args.seed, execution=args.execute, closed_loop=closed_loop, clearance=clearance,
                                folds=args.folds if everyone else None)
    if everyone:
        scenarios = [run.everyone(s) if (args.humans == "all" or s.humans == "all") else s for s in scenarios]
    return out, run, scenarios


def _scenarios(args, closed_loop=False):
    """The scenarios of ``--scenario`` (by default the paper's, and with the closed loop the
    changing ones), with ``--limits`` if given."""
    from .scenarios import changing_scenarios, paper_scenarios

    scenarios = [_scenario(s) for s in args.scenario] if args.scenario else paper_scenarios() + (changing_scenarios() if closed_loop else [])
    return [s.with_limits(args.limits) for s in scenarios] if args.limits else scenarios


def _evaluate(args):
    """Run the paper's experiment and write its table and pictures."""
    from . import experiment, metrics, plots, report, stats
    from .scenarios import CLOSED_LOOP_APPROACHES

    if args.clearance is not None and not (args.closed_loop and np.isfinite(args.clearance) and args.clearance >= 0):
        raise InputError(f"--clearance: a non-negative distance in metres, with --closed-loop; got {args.clearance}"
                         + ("" if args.closed_loop else " without --closed-loop"))
    out, run, scenarios = _experiment(args, _scenarios(args, args.closed_loop), closed_loop=args.closed_loop, clearance=args.clearance)
    results, separations = experiment.run(run, scenarios, out, jobs=args.jobs, scheduler=args.scheduler)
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
    print(f"\nwrote {out}/: results.json, table.md, table.csv, trajectories/, radar_*.png, separation_*.png" + (", closed_loop_*.png, solve_times_*.png" if args.closed_loop else ""))
    return 0


def _sweep(args):
    """Vary each approach's main setting and draw the Pareto fronts."""
    from . import plots, sweep

    out, run, scenarios = _experiment(args, _scenarios(args), keep=args.resume)
    grid = sweep.factors(args.points)
    print(f"sweeping {len(scenarios)} scenario(s) x {sum(len(s.humans) for s in scenarios) // len(scenarios)} people on average "
          f"x factors {', '.join(f'{f:.3g}' for f in grid)}" + (f" on {args.scheduler}" if args.scheduler else f" on {args.jobs} worker(s)"))
    document = sweep.run(run, scenarios, out, n_points=args.points, jobs=args.jobs, scheduler=args.scheduler, resume=args.resume)
    fronts = sweep.fronts(document)
    settings = document["config"]["swept"]
    for scenario, approaches in fronts.items():
        plots.pareto(out / f"pareto_{scenario}.png", scenario, approaches, settings)
    table = sweep.markdown(document)
    (out / "fronts.md").write_text(table)
    print()
    print(table)
    if document["failures"]:
        print(f"{len(document['failures'])} trial(s) failed; see sweep.json (run again with --resume to retry them)")
    print(f"wrote {out}/: sweep.json, fronts.md, pareto_*.png")
    return 0


def _trial_arguments(parser, out):
    """The arguments ``evaluate`` and ``sweep`` share: where people come from, the scenarios, how
    trials run and where results go."""
    parser.add_argument("--data", help="folder of recorded motions (default: the local cache if present, else synthetic people)")
    parser.add_argument("--scenario", action="append", help="a scenario name or TOML file (repeatable; default: the paper's three)")
    parser.add_argument("--profile", choices=["default", "paper"], default="default", help="weight profile (default: default)")
    parser.add_argument("--limits", choices=["urdf", "paper"],
                        help="the real arm's limits from an in-limit start, or the paper's +-2 pi without velocity limits from its start "
                             "(default: each scenario's, the real arm's in the shipped ones)")
    parser.add_argument("--execute", choices=["mujoco", "kinematic"], default="mujoco",
                        help="run every motion in MuJoCo (default), or keep the ideal trajectories")
    parser.add_argument("--humans", choices=["listed", "all"], default="listed",
                        help="the scenarios' listed people (default), or every person of the data, each predicted by a predictor of "
                             "--folds that did not train on them")
    parser.add_argument("--folds", type=_positive, default=5, help="folds by trajectory for every person (default: 5)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=_positive, default=1,
                        help="trials run in parallel on this many Dask workers of this machine (default: 1, in this process)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the trials on an existing Dask cluster instead")
    parser.add_argument("--out", default=out, help=f"output folder (default: {out})")
    parser.add_argument("--force", action="store_true", help="overwrite a non-empty output folder")


def _plan(args):
    """Plan one problem from a TOML file and write the plan."""
    import json
    from pathlib import Path

    from .plan_file import load_and_plan

    planner, result = load_and_plan(args.problem)
    out = Path(args.out)
    document = {"status": result.status, "success": result.success, "objective": result.objective, "costs": result.costs,
                "iterations": result.iterations, "solve_time": result.solve_time, "trajectory": result.trajectory.to_joint_trajectory()}
    out.write_text(json.dumps(document, indent=1))
    print(f"{result.status} in {result.solve_time * 1e3:.1f} ms ({result.iterations} iterations); costs: "
          + ", ".join(f"{k} {v:.4g}" for k, v in result.costs.items()))
    print(f"wrote {out}")
    return 0 if result.success else 1


def _replay(args):
    """Render a trial of an ``evaluate`` run: a video, or one frame."""
    import json
    from pathlib import Path

    from .robot import Robot
    from .sim.replay import Scene, render_trial, write_video
    from .trajectory import Trajectory

    folder = Path(args.results) / "trajectories" / args.scenario / str(args.person)
    if not folder.is_dir():
        known = sorted(f"{p.parent.name}/{p.name}" for p in (Path(args.results) / "trajectories").glob("*/*"))
        raise InputError(f"no trial {args.scenario}/{args.person} in folder '{args.results}' (it has: {', '.join(known) or 'none'})")
    available = sorted(p.stem for p in folder.glob("*.json") if p.stem != "scene")
    approaches = args.approach or ["comoto"]
    missing = [a for a in approaches if a not in available]
    if missing:
        raise InputError(f"--approach: {', '.join(missing)} not in this trial (it has: {', '.join(available)})")
    scene = json.loads((folder / "scene.json").read_text())
    shown = Scene(**{k: (np.asarray(v) if isinstance(v, list) else v) for k, v in scene.items()})
    motions = {a: Trajectory.from_json(folder / f"{a}.json") for a in approaches}
    width, height = args.size
    if args.frame is not None:
        frames = render_trial(Robot.iiwa14(), motions, shown, [args.frame], width, height)
        out = Path(args.out or f"{args.scenario}_{args.person}_{args.frame:g}s.png")
        from PIL import Image

        Image.fromarray(frames[0]).save(out)
    else:
        duration = min(m.times[-1] for m in motions.values())
        times = np.arange(int(np.floor(duration * args.fps)) + 1) / args.fps
        print(f"rendering {len(times)} frames of {', '.join(approaches)} ({width * len(approaches)} x {height})...")
        frames = render_trial(Robot.iiwa14(), motions, shown, times, width, height)
        out = write_video(args.out or f"{args.scenario}_{args.person}.mp4", frames, args.fps)
    print(f"wrote {out}")
    return 0


def _size(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if width < 16 or height < 16:
        raise argparse.ArgumentTypeError(f"expected at least 16x16 pixels, got {text!r}")
    return width, height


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
    _trial_arguments(run, "comoto-results")
    run.add_argument("--closed-loop", action="store_true",
                     help="also run receding-horizon CoMOTO at 20 Hz with the GMM, constant-position and current-frame predictors "
                          "(and, by default, the scenarios where the person changes what they do)")
    run.add_argument("--clearance", type=float, metavar="METRES",
                     help="with --closed-loop, every plan of the loops keeps the predicted person this far as a constraint (default: none)")
    run.set_defaults(run=_evaluate)
    sweep = commands.add_parser("sweep", help="vary each approach's main weight over a grid and draw its Pareto front of separation "
                                               "against deviation from the nominal")
    _trial_arguments(sweep, "comoto-sweep")
    sweep.add_argument("--points", type=_positive, default=5, help="factors per approach, from 1/4 to 4 times its own setting (default: 5)")
    sweep.add_argument("--resume", action="store_true", help="keep the trials an interrupted sweep in --out finished and run the rest")
    sweep.set_defaults(run=_sweep)
    evaluate = commands.add_parser("predict-eval", help="train the motion predictor on recorded reaches and evaluate it on unseen ones")
    evaluate.add_argument("--train", required=True, help="folder of recorded motions to train on")
    evaluate.add_argument("--test", required=True, help="folder of recorded motions to test on (the same folder: cross-validation by trajectory)")
    evaluate.add_argument("--folds", type=_positive, default=5, help="folds when --train and --test are one folder (default: 5)")
    evaluate.add_argument("--json", help="also write the figures to this JSON file")
    evaluate.add_argument("--mode", choices=["labelled", "online"], default="labelled", help="how the library is grown (default: labelled)")
    evaluate.add_argument("--n-train", type=int, default=100, help="reaching motions to train on (each also gives a still one)")
    evaluate.add_argument("--seed", type=int, default=0)
    evaluate.add_argument("--from-any-moment", action="store_true", help="also predict from windows ending 1.0, 1.25, ... s into each motion")
    evaluate.add_argument("--max-window-end", type=float, default=2.5, help="latest window end with --from-any-moment (s; default: 2.5)")
    evaluate.add_argument("--plot", help="with --from-any-moment, draw FDE and coverage by window end to this PNG")
    evaluate.set_defaults(run=_predict_eval)
    plan = commands.add_parser("plan", help="plan one problem from a TOML file (comoto/data/example-plan.toml shows the format)")
    plan.add_argument("problem", help="the problem's TOML file")
    plan.add_argument("--out", default="plan.json", help="where to write the plan (default: plan.json)")
    plan.set_defaults(run=_plan)
    replay = commands.add_parser("replay", help="render a trial of an evaluate run: the robot, the person and the prediction (MP4, or GIF)")
    replay.add_argument("results", help="an output folder of comoto evaluate")
    replay.add_argument("--scenario", required=True)
    replay.add_argument("--person", required=True, type=int, help="the person's trajectory number")
    replay.add_argument("--approach", action="append", help="approaches side by side (repeatable; default: comoto)")
    replay.add_argument("--frame", type=float, help="write the frame at this time (s after the observation) as PNG instead")
    replay.add_argument("--fps", type=_positive, default=20, help="frames per second (default: 20)")
    replay.add_argument("--size", type=_size, default=(480, 360), help="pixels per approach, WIDTHxHEIGHT (default: 480x360)")
    replay.add_argument("--out", help="the file to write (default: <scenario>_<person>.mp4, .gif without an MP4 encoder)")
    replay.set_defaults(run=_replay)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ComotoError, OSError) as error:
        print(f"comoto: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
