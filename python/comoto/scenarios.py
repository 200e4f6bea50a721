"""Scenarios of the experiment as data: one TOML file each (the three of the paper ship in
``comoto/data/scenarios``), so that users can write their own."""

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError

SCENARIO_DIR = Path(__file__).parent / "data" / "scenarios"
#: The scenarios of the paper, in its table's order.
PAPER_SCENARIOS = ("stationary", "reaching-far", "reaching-near")
APPROACHES = ("comoto", "nominal", "speed-adjusted", "legible", "dist-vis")
METRICS = ("dst", "vis", "leg", "leg_cc", "nom", "nom_sq", "min_sep", "goal_reached", "plan_time")


class ScenarioError(InputError):
    """A scenario file with a missing or wrong field; the message names the file and the field."""


@dataclass(frozen=True)
class HumanSpec:
    trajectory: int
    world_offset: np.ndarray


@dataclass(frozen=True)
class Scenario:
    """One scenario: the robot's task, where things are (world frame), and the people."""

    name: str
    description: str
    human_kind: str
    start: np.ndarray
    goal_name: str
    goals: dict
    robot_base: np.ndarray
    target_object: np.ndarray
    humans: tuple
    approaches: tuple = APPROACHES
    metrics: tuple = METRICS

    @property
    def goal(self):
        return self.goals[self.goal_name]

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
                raise ScenarioError(f"scenario '{path}': field '{where}{name}' must be a {kind.__name__}")
            return value

        goals = field("goals", dict)
        goals = {name: field(name, "vector", 7, goals, "goals.") for name in goals}
        goal = field("goal", str)
        if goal not in goals:
            raise ScenarioError(f"scenario '{path}': goal '{goal}' is not one of the goals ({', '.join(goals)})")
        kind = field("human_kind", str)
        if kind not in ("reach", "still"):
            raise ScenarioError(f"scenario '{path}': field 'human_kind' must be 'reach' or 'still', got '{kind}'")
        humans = field("humans", list)
        if not humans:
            raise ScenarioError(f"scenario '{path}': 'humans' is empty")
        humans = tuple(HumanSpec(int(field("trajectory", int, source=h, where=f"humans[{i}].")),
                                 field("world_offset", "vector", 3, h, f"humans[{i}].")) for i, h in enumerate(humans))
        selections = {}
        for name, known in (("approaches", APPROACHES), ("metrics", METRICS)):
            chosen = tuple(data.get(name, known))
            unknown = [c for c in chosen if c not in known]
            if unknown:
                raise ScenarioError(f"scenario '{path}': unknown {name[:-1]} '{unknown[0]}' (known: {', '.join(known)})")
            selections[name] = chosen
        return cls(
            name=field("name", str), description=str(data.get("description", "")), human_kind=kind,
            start=field("start", "vector", 7), goal_name=goal, goals=goals,
            robot_base=field("robot_base", "vector", 3), target_object=field("target_object", "vector", 3),
            humans=humans, **selections,
        )


def paper_scenarios():
    """The three scenarios of the paper."""
    return [Scenario.load(SCENARIO_DIR / f"{name}.toml") for name in PAPER_SCENARIOS]
