"""Scenarios of the experiment as data: one TOML file each (the three of the paper ship in
``comoto/data/scenarios``), so that users can write their own."""

import dataclasses
import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import metrics
from .errors import InputError
from .human import RATE_HZ
from .robot import Robot

SCENARIO_DIR = Path(__file__).parent / "data" / "scenarios"
#: The scenarios of the paper, in its table's order.
PAPER_SCENARIOS = ("stationary", "reaching-far", "reaching-near")
#: Scenarios where a plan made once, from the first second, is wrong: what the closed loop is for.
CHANGING_SCENARIOS = ("change-of-mind", "second-reach")
APPROACHES = ("comoto", "nominal", "speed-adjusted", "legible", "dist-vis")
#: Receding-horizon CoMOTO (``comoto evaluate --closed-loop``) with each predictor: the GMM, the
#: person held where last seen (with the residual covariance of that guess), and the current frame
#: alone.
CLOSED_LOOP_APPROACHES = ("comoto-closed-loop", "comoto-closed-loop-constpos", "comoto-closed-loop-now")
#: Limits a scenario plans with: the real arm's (the description's position and velocity limits,
#: from an in-limit start), or the paper's (+-2 pi, no velocity limit, from the paper's start).
LIMITS = ("urdf", "paper")
#: Weight of the orientation error (rad) against the position error (m) when the in-limit start
#: is fitted to the paper start's tool pose, which the real arm cannot reach: the tool's place
#: matters more to the person than its roll.
START_ORIENTATION_WEIGHT = 0.1
METRICS = tuple(m.name for m in metrics.METRICS)


class ScenarioError(InputError):
    """A scenario file with a missing or wrong field; the message names the file and the field."""


@dataclass(frozen=True)
class HumanSpec:
    """A person: a recorded (or generated) trajectory placed in the world, optionally followed by
    a second one (:meth:`comoto.human.Motion.followed_by`): from ``at_s`` into the first (its end
    by default) the person holds ``hold_s``, then goes on as the second from ``resume_s`` into it,
    the two blended over ``blend_s``."""

    trajectory: int
    world_offset: np.ndarray
    then: int | None = None
    at_s: float | None = None
    resume_s: float = 0.0
    hold_s: float = 0.0
    blend_s: float = 0.3
    fold: int | None = None
    """With every person (:meth:`comoto.experiment.Experiment.everyone`), the fold whose
    predictors did not train on this one."""

    @property
    def trajectories(self):
        """Every trajectory this person is made of."""
        return (self.trajectory,) if self.then is None else (self.trajectory, self.then)

    def motion(self, first, second=None):
        """The person's motion from the motions of :attr:`trajectories`."""
        if self.then is None:
            return first
        def frames(seconds):
            return int(round(seconds * RATE_HZ))

        at = first.n_frames if self.at_s is None else frames(self.at_s)
        return first.followed_by(second, at, frames(self.resume_s), max(frames(self.blend_s), 1), frames(self.hold_s))


@dataclass(frozen=True)
class Placement:
    """Where a scenario of every person puts each one in the world: the right shoulder's first
    frame at ``shoulder_xy`` (world x, y; m), the recorded height raised by ``lift`` (m). One rule
    for everyone, since the listed people's offsets were chosen one by one."""

    shoulder_xy: tuple
    lift: float

    def world_offset(self, motion):
        """The shift from the motion-capture frame to the world for ``motion``."""
        shoulder = motion.frames[0, :3]
        return np.array([self.shoulder_xy[0] - shoulder[0], self.shoulder_xy[1] - shoulder[1], self.lift])

    @classmethod
    def fitted(cls, humans, motions):
        """The placement of the mean listed person: the mean of their shoulders' first (x, y) in
        the world and of their offsets' heights."""
        placed = np.array([m.frames[0, :3] + h.world_offset for h, m in zip(humans, motions)])
        return cls(tuple(float(v) for v in placed[:, :2].mean(axis=0)), float(np.mean([h.world_offset[2] for h in humans])))


@dataclass(frozen=True)
class Scenario:
    """One scenario: the robot's task, where things are (world frame), and the people."""

    name: str
    description: str
    human_kind: str
    paper_start: np.ndarray
    goal_name: str
    goals: dict
    robot_base: np.ndarray
    target_object: np.ndarray
    humans: tuple | str
    """The people (:class:`HumanSpec`), or ``"all"``: every person of the data, placed by
    :attr:`placement` (:meth:`comoto.experiment.Experiment.everyone`)."""
    approaches: tuple = APPROACHES
    metrics: tuple = METRICS
    limits: str = "urdf"
    placement: Placement | None = None

    @property
    def goal(self):
        return self.goals[self.goal_name]

    @property
    def start(self):
        """Where the robot starts: the paper's start with the paper's limits, else the in-limit
        configuration nearest to its tool pose (:func:`in_limit_start`)."""
        return self.paper_start if self.limits == "paper" else in_limit_start(tuple(self.paper_start)).q

    def with_limits(self, limits):
        """The same scenario with other limits (``"urdf"`` or ``"paper"``)."""
        if limits not in LIMITS:
            raise InputError(f"limits: expected one of {', '.join(LIMITS)}, got {limits!r}")
        return dataclasses.replace(self, limits=limits)

    def to_base(self, world_points):
        """World positions in the robot's base frame (the base is only translated)."""
        return np.asarray(world_points, dtype=float) - self.robot_base

    @classmethod
    def load(cls, path):
        """Read and check a scenario file."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise ScenarioError(f"scenario '{path}': {error}") from None

        def field(name, kind=None, length=None, source=data, where=""):
            if name not in source:
                raise ScenarioError(f"scenario '{path}': missing field '{where}{name}'")
            value = source[name]
            if kind == "vector":
                try:
                    value = np.asarray(value, dtype=float)
                except (TypeError, ValueError):
                    raise ScenarioError(f"scenario '{path}': field '{where}{name}' must be a list of numbers") from None
                if value.shape != (length,) or not np.all(np.isfinite(value)):
                    raise ScenarioError(f"scenario '{path}': field '{where}{name}' must hold {length} finite numbers")
            elif kind is not None and not isinstance(value, kind):
                kinds = kind if isinstance(kind, tuple) else (kind,)
                kind_name = "number" if kinds == (int, float) else " or ".join(k.__name__ for k in kinds)
                raise ScenarioError(f"scenario '{path}': field '{where}{name}' must be a {kind_name}")
            return value

        goals = field("goals", dict)
        goals = {name: field(name, "vector", 7, goals, "goals.") for name in goals}
        goal = field("goal", str)
        if goal not in goals:
            raise ScenarioError(f"scenario '{path}': goal '{goal}' is not one of the goals ({', '.join(goals)})")
        kind = field("human_kind", str)
        if kind not in ("reach", "still"):
            raise ScenarioError(f"scenario '{path}': field 'human_kind' must be 'reach' or 'still', got '{kind}'")
        humans = field("humans", (list, str))
        if not humans:
            raise ScenarioError(f"scenario '{path}': 'humans' is empty")
        if isinstance(humans, str) and humans != "all":
            raise ScenarioError(f"scenario '{path}': field 'humans' must be a list of people or \"all\", got '{humans}'")
        def human(i, h):
            where = f"humans[{i}]."
            spec = {"trajectory": int(field("trajectory", int, source=h, where=where)), "world_offset": field("world_offset", "vector", 3, h, where)}
            if "then" in h:
                spec["then"] = int(field("then", int, source=h, where=where))
                for name in ("at_s", "resume_s", "hold_s", "blend_s"):
                    if name in h:
                        value = field(name, (int, float), source=h, where=where)
                        if isinstance(value, bool) or not (np.isfinite(value) and value >= 0):
                            raise ScenarioError(f"scenario '{path}': field '{where}{name}' must be a non-negative number of seconds")
                        spec[name] = float(value)
            return HumanSpec(**spec)

        placement = None
        if humans == "all":
            table = field("placement", dict)
            lift = field("lift", (int, float), source=table, where="placement.")
            if isinstance(lift, bool) or not np.isfinite(lift):
                raise ScenarioError(f"scenario '{path}': field 'placement.lift' must be a finite number of metres")
            placement = Placement(tuple(float(v) for v in field("shoulder_xy", "vector", 2, table, "placement.")), float(lift))
        else:
            humans = tuple(human(i, h) for i, h in enumerate(humans))
        limits = data.get("limits", "urdf")
        if limits not in LIMITS:
            raise ScenarioError(f"scenario '{path}': field 'limits' must be one of {', '.join(LIMITS)}, got {limits!r}")
        selections = {}
        for name, default, known in (("approaches", APPROACHES, APPROACHES + CLOSED_LOOP_APPROACHES), ("metrics", METRICS, METRICS)):
            chosen = tuple(data.get(name, default))
            unknown = [c for c in chosen if c not in known]
            if unknown:
                raise ScenarioError(f"scenario '{path}': unknown {name[:-1]} '{unknown[0]}' (known: {', '.join(known)})")
            selections[name] = chosen
        return cls(
            name=field("name", str), description=str(data.get("description", "")), human_kind=kind,
            paper_start=field("start", "vector", 7), goal_name=goal, goals=goals, limits=limits,
            robot_base=field("robot_base", "vector", 3), target_object=field("target_object", "vector", 3),
            humans=humans, placement=placement, **selections,
        )


@functools.cache
def in_limit_start(paper_start):
    """The iiwa configuration within its position limits whose tool pose is nearest to that of
    ``paper_start`` (a tuple of joint values) in the arm's posture: one descent of
    :meth:`Robot.ik` from ``paper_start`` clipped to the limits, without restarts (which find
    fits as close in other postures), the orientation weighted by :data:`START_ORIENTATION_WEIGHT`."""
    robot = Robot.iiwa14()
    paper_start = np.asarray(paper_start)
    q0 = np.clip(paper_start, robot.lower_limits, robot.upper_limits)
    return robot.ik(robot.fk(paper_start, "tool0"), q0, restarts=0, orientation_weight=START_ORIENTATION_WEIGHT)


def paper_scenarios():
    """The three scenarios of the paper."""
    return [Scenario.load(SCENARIO_DIR / f"{name}.toml") for name in PAPER_SCENARIOS]


def changing_scenarios():
    """The scenarios where the person changes what they do after the first second."""
    return [Scenario.load(SCENARIO_DIR / f"{name}.toml") for name in CHANGING_SCENARIOS]
