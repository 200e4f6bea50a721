"""The paper's experiment: for every scenario and person, observe one second, predict, plan with
CoMOTO and the four baselines, and measure each on the ground-truth motion (ALGORITHMS.md 8)."""

import dataclasses
import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import _parallel, baselines, metrics, sim
from .human import ConstantPosition, ReachPredictor, Skeleton, load_recorded, synthetic
from .human._recorded import get_data_home
from .errors import InputError
from .planner import Planner, Weights
from .prediction import HumanPrediction
from .realtime import RecedingHorizon
from .robot import Robot
from .trajectory import Trajectory
from .scenarios import CLOSED_LOOP_APPROACHES, HumanSpec, Placement

#: Joint limits of the paper's runs: its start breaks the iiwa description's limits on a4 and a6.
PAPER_LIMITS = (np.full(7, -2 * np.pi), np.full(7, 2 * np.pi))
#: Every run lasts this long after the observation (s): each approach is measured until it is at
#: its goal, then holding there, to the end.
RUN_S = 5.0
#: How motions run: in MuJoCo, or ideal (the trajectory itself).
EXECUTIONS = ("mujoco", "kinematic")
N_OBSERVED = 100
TEST_TRAJECTORIES = (120, 124, 144, 204, 240)

#: What ``comoto sweep`` varies: the weight term of each planning approach that a trial's
#: ``factor`` scales, and Speed-Adjusted's stop and slow distances (None: no weight).
SWEPT = {"comoto": "distance", "dist-vis": "distance", "legible": "path_length", "speed-adjusted": None}

#: Weight profiles (ALGORITHMS.md 12): the authors' weights with the authors' legibility form, and
#: comoto's default (Dragan's normalized legibility).
PROFILES = {
    "default": (Weights(), "dragan"),
    "paper": (Weights(), "comoto_code"),
}


@dataclasses.dataclass
class MotionSource:
    """Where people come from: recorded motions by trajectory number, or generated ones."""

    kind: str  # "recorded" or "synthetic"
    motions: dict  # trajectory number -> Motion
    training: list = dataclasses.field(default_factory=list)
    location: str = ""
    skipped: list = dataclasses.field(default_factory=list)
    """The recorded files that could not be used (:class:`comoto.human.Problem`: path and why)."""

    @classmethod
    def choose(cls, data=None, seed=0, n_train=100, test=TEST_TRAJECTORIES):
        """Recorded motions from ``data``, else from the local cache if it holds them, else the
        synthetic generator. The predictor trains on none of the ``test`` trajectories (those the
        scenarios' people are made of); generated people get one motion each."""
        test = tuple(sorted(set(test)))
        folder = Path(data) if data else get_data_home() / "luo_berenson_reaching"
        if data or (folder.is_dir() and any(folder.glob("*.csv"))):
            motions, skipped = load_recorded(folder)
            by_number = {int(m.name.split("_")[-1]): m for m in motions if m.name.split("_")[-1].isdigit()}
            training = [m for n, m in sorted(by_number.items()) if n not in test][:n_train]
            return cls("recorded", by_number, training, str(folder), skipped)
        generated = synthetic(n_train + len(test), seed=seed)
        # The training motions are numbered too (from 1, past the test numbers), for folds.
        numbers = list(itertools.islice((n for n in itertools.count(1) if n not in test), n_train))
        by_number = dict(zip(numbers + list(test), generated))
        return cls("synthetic", by_number, generated[:n_train], f"synthetic generator, seed {seed}")

    def motion(self, number):
        if number not in self.motions:
            raise KeyError(f"trajectory {number} is not in the {self.kind} data ({self.location})")
        return self.motions[number]

    def folds(self, k, seed=0):
        """Every motion in one of ``k`` folds by trajectory, shuffled by ``seed``: a list of
        ``(trajectory numbers of the fold, the other folds' motions to train on)``."""
        numbers = sorted(self.motions)
        if not 2 <= k <= len(numbers):
            raise InputError(f"folds: expected 2 to {len(numbers)} (the {self.kind} motions), got {k}")
        groups = np.array_split(np.random.default_rng(seed).permutation(numbers), k)
        return [(sorted(int(n) for n in group), [self.motions[n] for n in numbers if n not in set(group)]) for group in groups]


@dataclasses.dataclass(frozen=True)
class Plans:
    """What a trial plans from: the prediction, the ground truth it is measured on (100 Hz, base
    frame), the scene, and every approach's :class:`~comoto.PlanResult` (Speed-Adjusted's is the
    nominal it follows)."""

    human: HumanPrediction
    ground_truth: np.ndarray
    target: np.ndarray
    candidate_goals: np.ndarray
    goal: np.ndarray
    nominal: object
    results: dict
    frames: np.ndarray
    """The tracked arm (base frame, 100 Hz) from the motion's start to the end of the run."""
    tracker_origin: np.ndarray
    """Where the motion-capture frame has its origin in the robot's base frame."""


class Experiment:
    """Everything shared by the trials of one run. With ``folds`` K, the motions are also split
    into K folds by trajectory and predictors fitted on all but each, for scenarios of every
    person (:meth:`everyone`)."""

    def __init__(self, source, profile="default", seed=0, execution="mujoco", closed_loop=False, clearance=None, folds=None):
        if profile not in PROFILES:
            raise ValueError(f"profile: expected one of {', '.join(PROFILES)}, got {profile!r}")
        if execution not in EXECUTIONS:
            raise ValueError(f"execution: expected one of {', '.join(EXECUTIONS)}, got {execution!r}")
        self.source, self.profile, self.seed, self.execution, self.closed_loop = source, profile, seed, execution, closed_loop
        self.clearance = clearance
        self.weights, legibility = PROFILES[profile]
        self.robot = Robot.iiwa14()
        self.points = self.robot.cost_points()
        self._legibility_mode = legibility
        self._planners = {}
        self.folds = source.folds(folds, seed) if folds else []
        # Keyed by fold; None: the predictors of the listed people, trained on the rest.
        self.predictors = {k: self._predictors(training) for k, (_, training) in enumerate(self.folds)}
        self.predictors[None] = self._predictors(source.training)

    def _predictors(self, training):
        """The one-shot predictor fitted on ``training`` (each reach also held still) and, with the
        closed loop, each loop's: ``{"one-shot" or a closed-loop approach: predictor}``."""
        one_shot = ReachPredictor(random_state=self.seed, verbose=1).fit(training + [m.still() for m in training]).set_params(verbose=0)
        predictors = {"one-shot": one_shot}
        if self.closed_loop:
            predictors.update(zip(CLOSED_LOOP_APPROACHES, (one_shot, ConstantPosition("residual").fit(training),
                                                           ConstantPosition("current").fit(training))))
        return predictors

    @property
    def predictor(self):
        """The one-shot predictor of the listed people."""
        return self.predictors[None]["one-shot"]

    def everyone(self, scenario):
        """``scenario`` with every person of the data instead of its listed ones, in trajectory
        order: each placed by the scenario's :class:`~comoto.scenarios.Placement` (by default the
        one that fits its listed people) and predicted by the predictors of the fold that did not
        train on them."""
        if not self.folds:
            raise InputError("every person needs folds: Experiment(folds=K)")
        if scenario.humans != "all" and any(h.then is not None for h in scenario.humans):
            raise InputError(f"scenario '{scenario.name}': its people are made of two motions each; it cannot take every person")
        placement = scenario.placement or Placement.fitted(scenario.humans, [self.source.motion(h.trajectory) for h in scenario.humans])
        people = sorted((n, k) for k, (numbers, _) in enumerate(self.folds) for n in numbers)
        humans = tuple(HumanSpec(n, placement.world_offset(self.source.motion(n)), fold=k) for n, k in people)
        return dataclasses.replace(scenario, humans=humans, placement=placement)

    def __getstate__(self):
        # What Dask sends its workers: the robot and its planners are rebuilt there.
        return {k: v for k, v in vars(self).items() if k not in ("robot", "_planners")}

    def __setstate__(self, state):
        vars(self).update(state, robot=Robot.iiwa14(), _planners={})

    def approaches(self, scenario):
        """The approaches run on ``scenario``: its own, and the closed loops if asked for."""
        extra = CLOSED_LOOP_APPROACHES if self.closed_loop else ()
        return scenario.approaches + tuple(a for a in extra if a not in scenario.approaches)

    def planners(self, limits):
        """The planners of a scenario's limits (``"urdf"`` or ``"paper"``): CoMOTO's (which also
        plans the nominal and Legible), Dist+Vis's, and one per legibility form for the metric."""
        if limits not in self._planners:
            kwargs = {"joint_limits": PAPER_LIMITS, "velocity_limits": None} if limits == "paper" else {}
            self._planners[limits] = {
                "comoto": Planner(self.robot, legibility=self._legibility_mode, weights=self.weights, **kwargs),
                # Mainprice's visibility cost is the plain gaze angle.
                "dist-vis": Planner(self.robot, visibility_scale="none", weights=baselines.DIST_VIS_WEIGHTS, **kwargs),
                **{mode: Planner(self.robot, legibility=mode, **kwargs) for mode in ("dragan", "comoto_code")},
            }
        return self._planners[limits]

    def approach_weights(self):
        """The weights each planning approach plans with at factor 1."""
        return {"comoto": self.weights, "legible": baselines.LEGIBLE_WEIGHTS, "dist-vis": baselines.DIST_VIS_WEIGHTS}

    def swept_settings(self):
        """What a sweep's factor scales, per approach (:data:`SWEPT`), with the value at factor 1."""
        weights = self.approach_weights()
        settings = {a: f"{term.replace('_', '-')} weight {getattr(weights[a], term):g}" for a, term in SWEPT.items() if term}
        return {**settings, "speed-adjusted": f"stop and slow distances {baselines.D_STOP:g}, {baselines.D_SLOW:g} m"}

    @property
    def planner(self):
        return self.planners("urdf")["comoto"]

    def config(self):
        return {"profile": self.profile, "seed": self.seed, "weights": self.weights.as_dict(), "data_source": self.source.location,
                "timesteps": self.planner.timesteps, "dt": self.planner.dt, "n_observed": N_OBSERVED,
                "closed_loop": self.closed_loop, "clearance": self.clearance, "folds": len(self.folds) or None}

    def execution_of(self, scenario):
        """How a scenario's motions run: in MuJoCo, unless the experiment keeps them ideal or the
        scenario plans with the paper's limits, which the real arm cannot follow."""
        return "kinematic" if scenario.limits == "paper" else self.execution

    def run_motion(self, approach, trajectory, truth, execution, factor=1.0):
        """Run one approach's motion for :data:`RUN_S` against the person ``truth`` (100 Hz):
        ``(motion, joint values at 100 Hz, the commanded ones, metrics of the run)``.
        Speed-Adjusted follows its trajectory at the pace its speed law sets from the separation, in
        the loop, its distances ``factor`` times Lasota's."""
        speed = (lambda d: baselines.speed_fraction(d, factor)) if approach == "speed-adjusted" else None
        times = np.arange(len(truth)) / metrics.HUMAN_HZ
        limits = self.robot.velocity_limits
        if execution == "mujoco":
            run = sim.execute(self.robot, trajectory, person=truth, duration=RUN_S, speed=speed)
            step = int(round(1.0 / (metrics.HUMAN_HZ * sim.TIMESTEP)))
            motion, q, commanded = run.trajectory(), run.positions[::step], run.commanded[::step]
            measured = {"peak_speed_ratio": float((np.abs(run.velocities) / limits).max()), "tracking_error_mm": 1e3 * float(run.tool_error.max()),
                        "contact_time": run.contact_time, "peak_penetration_mm": 1e3 * run.peak_penetration, "saturation_time": run.saturation_time}
        else:
            motion = baselines.speed_adjusted(self.robot, self.points, trajectory, truth, cap_s=RUN_S, scale=factor)[0] if speed else trajectory
            q = commanded = motion(times)
            measured = {"peak_speed_ratio": float(motion.peak_ratio(limits).max()), "tracking_error_mm": 0.0,
                        "contact_time": float("nan"), "peak_penetration_mm": float("nan"), "saturation_time": float("nan")}
        measured["goal_time"] = metrics.settling_time(times, q, trajectory.positions[-1])
        return motion, q, commanded, measured

    def plan(self, scenario, spec, factor=1.0, approaches=None):
        """Observe the person ``spec`` of ``scenario`` for one second, predict the rest and plan
        the ``approaches`` (by default the scenario's), each with the setting :meth:`swept_settings` names
        ``factor`` times its own: a :class:`Plans`."""
        motion = spec.motion(*(self.source.motion(n) for n in spec.trajectories))
        if scenario.human_kind == "still":
            motion = motion.still()
        skeleton = Skeleton(world_offset=tuple(spec.world_offset))
        truth = scenario.to_base(skeleton.extend_means(motion.joints))
        predicted = self.predictors[spec.fold]["one-shot"].set_params(skeleton=skeleton).predict(motion.frames[:N_OBSERVED], self.planner.timesteps, self.planner.dt)
        human = HumanPrediction(predicted.times, scenario.to_base(predicted.means), predicted.covariances)
        target = scenario.to_base(scenario.target_object)
        ee_goals = np.array([self.robot.fk(q, "tool0")[:3, 3] for q in scenario.goals.values()])
        start, goal = scenario.start, scenario.goal
        planners = self.planners(scenario.limits)

        nominal = planners["comoto"].nominal(start, goal)
        # Speed-Adjusted plans nothing beyond the nominal: its speed law runs while it moves.
        results = {"nominal": nominal, "speed-adjusted": nominal}

        approaches = scenario.approaches if approaches is None else approaches
        # Legible plans with CoMOTO's planner; Dist+Vis against the person frozen where last seen.
        planned = {"comoto": (planners["comoto"], human), "legible": (planners["comoto"], human), "dist-vis": (planners["dist-vis"], baselines.frozen(human))}
        for name, w in self.approach_weights().items():
            if name in approaches:
                planner, h = planned[name]
                w = dataclasses.replace(w, **{SWEPT[name]: getattr(w, SWEPT[name]) * factor})
                results[name] = planner.plan(start, goal, h, nominal=nominal, target_object=target, candidate_goals=ee_goals, weights=w)
        n_run = int(round(RUN_S * metrics.HUMAN_HZ)) + 1
        ground_truth = metrics.pad_human(truth[N_OBSERVED - 1:], n=n_run)
        tracker_origin = scenario.to_base(np.asarray(spec.world_offset, dtype=float))
        frames = metrics.pad_human(motion.frames + np.tile(tracker_origin, 4), n=N_OBSERVED - 1 + n_run)
        return Plans(human, ground_truth, target, ee_goals, goal, nominal, {a: results[a] for a in approaches if a in results}, frames,
                     tracker_origin)

    def run_closed_loop(self, approach, scenario, spec, plans, execution):
        """Run receding-horizon CoMOTO with the approach's predictor for :data:`RUN_S` against the
        person of ``plans``, who plays back from the motion's start: the loop observes the first
        second before its first step, as the one-shot plans do. Returns ``(motion, joint values at
        100 Hz, the commanded ones, metrics of the run, median step time, status)``."""
        loop = RecedingHorizon(self.planners(scenario.limits)["comoto"], self.predictors[spec.fold][approach], plans.goal, target_object=plans.target,
                               candidate_goals=plans.candidate_goals, tracker_origin=plans.tracker_origin,
                               protective_distance=metrics.PROTECTIVE_DISTANCE_M, clearance=self.clearance)
        frame_times = (np.arange(len(plans.frames)) - (N_OBSERVED - 1)) / metrics.HUMAN_HZ
        run = sim.run_closed_loop(loop, scenario.start, frame_times, plans.frames, person=plans.ground_truth, duration=RUN_S, execution=execution)
        times = np.arange(len(plans.ground_truth)) / metrics.HUMAN_HZ
        motion = run.trajectory()
        q = motion(times)
        solves = np.array([c.solve_time for c in run.commands if c.replanned] or [np.nan])
        measured = {"peak_speed_ratio": float((np.abs(run.velocities) / self.robot.velocity_limits).max()),
                    "tracking_error_mm": 0.0 if run.execution is None else 1e3 * float(run.execution.tool_error.max()),
                    "contact_time": float("nan") if run.execution is None else run.execution.contact_time,
                    "peak_penetration_mm": float("nan") if run.execution is None else 1e3 * run.execution.peak_penetration,
                    "saturation_time": float("nan") if run.execution is None else run.execution.saturation_time,
                    "solve_time_p50": float(np.median(solves)), "solve_time_p99": float(np.percentile(solves, 99)),
                    "deadline_misses": float(run.deadline_misses), "replans": float(sum(c.replanned for c in run.commands)),
                    "goal_time": metrics.settling_time(times, q, plans.goal),
                    "steps": {"time": [c.time for c in run.commands], "solve_time": [c.solve_time for c in run.commands],
                              "step_time": [c.step_time for c in run.commands], "status": [c.status for c in run.commands]}}
        status = "Converged" if run.deadline_misses == 0 else f"DeadlineMissed({run.deadline_misses} steps)"
        return motion, q, run.commanded[:len(q)], measured, float(np.median([c.step_time for c in run.commands])), status

    def trial(self, scenario, spec, factor=1.0, approaches=None):
        """Metrics of the ``approaches`` (by default every one of ``scenario``) against the person
        ``spec``, each with the setting :meth:`swept_settings` names ``factor`` times its own, measured on what was
        executed, the separation over time of each, and what a replay shows:
        ``({approach: {metric: value}}, {approach: array}, recording)``; the recording holds each
        approach's executed motion at 100 Hz and the scene (:meth:`recording`)."""
        approaches = self.approaches(scenario) if approaches is None else approaches
        plans = self.plan(scenario, spec, factor, approaches)
        planners = self.planners(scenario.limits)
        execution = self.execution_of(scenario)
        human, truth = plans.human, plans.ground_truth
        args = {"nominal": plans.nominal, "target_object": plans.target, "candidate_goals": plans.candidate_goals}

        waypoint_times = self.planner.times
        _, ee_nominal = metrics.body_points(self.robot, self.points, plans.nominal.trajectory.positions)
        evaluate = {"nominal": Weights(distance=None, visibility=None, legibility=None, smoothness=None),
                    "legibility": Weights(distance=None, visibility=None, nominal=None, smoothness=None)}
        out, separations, executed = {}, {}, {}
        for name in approaches:
            if name in CLOSED_LOOP_APPROACHES:
                motion, q, commanded, measured, plan_time, status = self.run_closed_loop(name, scenario, spec, plans, execution)
            else:
                result = plans.results[name]
                plan_time, status = result.solve_time, result.status
                motion, q, commanded, measured = self.run_motion(name, result.trajectory, truth, execution, factor)
            m, separations[name] = metrics.trajectory_metrics(self.robot, self.points, q, truth, plans.target)
            times = np.arange(len(q)) / metrics.HUMAN_HZ
            executed[name] = Trajectory(times, q, self.robot.joint_names, velocities=motion(times, 1))
            m["protective_breaks"], m["person_intrusion_time"] = metrics.protective_breaks(self.robot, self.points, q, truth, separations[name], commanded)
            m["time_to_goal"] = float("nan") if measured["goal_time"] is None else measured["goal_time"]
            # Legibility over the whole motion to the real goal, at the planner's number of waypoints;
            # closeness to the nominal at the nominal's times.
            end = measured["goal_time"] or RUN_S
            to_goal = motion(np.linspace(0.0, max(end, waypoint_times[-1]), len(waypoint_times)))
            for mode, key in (("dragan", "leg"), ("comoto_code", "leg_cc")):
                terms = planners[mode].evaluate(to_goal, human, weights=evaluate["legibility"], goal=plans.goal, **args)
                m[key] = 100.0 * (1.0 - terms["legibility"])
            aligned = motion(waypoint_times)
            if name == "nominal":
                m["nom"] = m["nom_sq"] = float("nan")
            else:
                m["nom"] = metrics.nominal_deviation(metrics.body_points(self.robot, self.points, aligned)[1], ee_nominal)
                m["nom_sq"] = planners["dragan"].evaluate(aligned, human, weights=evaluate["nominal"], **args)["nominal"]
            m["goal_reached"] = float(measured["goal_time"] is not None)
            m["plan_time"] = plan_time
            m.update((k, v) for k, v in measured.items() if k != "goal_time")
            m["status"] = status
            out[name] = {k: v for k, v in m.items() if k in scenario.metrics or k in ("status", "steps")}
        return out, separations, {"motions": executed, "scene": self.recording(scenario, plans)}

    @staticmethod
    def recording(scenario, plans):
        """What a replay of a trial shows besides the robot: the person (100 Hz, base frame), the
        predicted palm, the goal, the target and the floor, as plain lists."""
        palm = plans.human.joint("right_palm")
        return {"person": plans.ground_truth.tolist(), "prediction_means": plans.human.means[:, palm].tolist(),
                "prediction_covariances": plans.human.covariances[:, palm].tolist(), "goal": plans.goal.tolist(),
                "target": plans.target.tolist(), "floor_z": float(-scenario.robot_base[2])}


def dumps(results):
    """``results`` as standard JSON: an undefined figure (NaN, or an infinity) is ``null``."""

    def clean(value):
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        if isinstance(value, (float, np.floating)):
            return float(value) if np.isfinite(value) else None
        return value.item() if isinstance(value, np.generic) else value

    return json.dumps(clean(results), indent=1, allow_nan=False)


def run(experiment, scenarios, out_dir, jobs=1, scheduler=None, progress=tqdm.write):
    """Run every trial (on ``jobs`` Dask workers of this machine, or on the Dask cluster at
    ``scheduler``), writing ``results.json`` as each finishes, and return the results, the same
    wherever the trials ran. A trial that fails, or whose planner does not succeed, is recorded
    with its reason and the run goes on."""
    out_dir = Path(out_dir)
    config = {**experiment.config(), "limits": {s.name: s.limits for s in scenarios},
              "execution": {s.name: experiment.execution_of(s) for s in scenarios}, "run_s": RUN_S}
    results = {"config": config, "data": experiment.source.kind, "trials": [], "failures": []}
    separated = {}
    tasks = [(scenario, spec) for scenario in scenarios for spec in scenario.humans]
    started = time.perf_counter()
    # A progress bar on a terminal (none in logs, where the line of each trial says as much).
    bar = tqdm(total=len(tasks), unit="trial", file=sys.stderr, disable=None, leave=False)

    def record(done, scenario, spec, outcome):
        label = f"[{done}/{len(tasks)}] {scenario.name}, person {spec.trajectory}"
        try:
            trial, separation, recording = outcome()
        except Exception as error:  # a failed trial is data, not the end of the run
            results["failures"].append({"scenario": scenario.name, "human": spec.trajectory, "reason": f"{type(error).__name__}: {error}"})
            progress(f"{label}: FAILED ({error})")
        else:
            results["trials"].append({"scenario": scenario.name, "human": spec.trajectory, "world_offset": list(spec.world_offset),
                                      "fold": spec.fold, "approaches": trial})
            folder = out_dir / "trajectories" / scenario.name / str(spec.trajectory)
            folder.mkdir(parents=True, exist_ok=True)
            for approach, motion in recording["motions"].items():
                motion.to_json(folder / f"{approach}.json")
            (folder / "scene.json").write_text(json.dumps(recording["scene"]))
            separated[scenario.name, spec.trajectory] = separation
            for approach, values in trial.items():
                if values["status"] != "Converged":
                    results["failures"].append({"scenario": scenario.name, "human": spec.trajectory, "approach": approach,
                                                "reason": f"planner status {values['status']} (metrics kept)"})
            progress(f"{label}: done ({time.perf_counter() - started:.0f} s)")
        (out_dir / "results.json").write_text(dumps(results))

    for done, ((scenario, spec), outcome) in enumerate(_parallel.run_tasks(Experiment.trial, experiment, tasks, jobs, scheduler), start=1):
        record(done, scenario, spec, outcome)
        bar.update()
    bar.close()
    # In the tasks' order, however they finished.
    order = {(s.name, h.trajectory): i for i, (s, h) in enumerate(tasks)}
    for key in ("trials", "failures"):
        results[key].sort(key=lambda t: order[(t["scenario"], t["human"])])
    separations = {}
    for (name, trajectory), separation in sorted(separated.items(), key=lambda item: order[item[0]]):
        separations.setdefault(name, []).append(separation)
    return results, separations
