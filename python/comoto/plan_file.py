"""One planning problem as a TOML file (``comoto plan``): the robot, start and goal, the person, the
target, the weights and the obstacles; ``comoto/data/example-plan.toml`` shows every field."""

import dataclasses
import tomllib
from pathlib import Path

import numpy as np

from .errors import InputError
from .geometry import Box, Capsule, Cylinder, Sphere
from .human import ConstantPosition, ReachPredictor, Skeleton, load_recorded, synthetic
from .planner import Planner, Weights
from .robot import Robot

EXAMPLE = Path(__file__).parent / "data" / "example-plan.toml"
#: Frames of the person observed before planning (one second at 100 Hz).
OBSERVED = 100


class PlanFileError(InputError):
    """A planning problem file with a missing or wrong field; the message names the file and the
    field."""


def _section(data, name, path, required=True):
    value = data.get(name, {} if not required else None)
    if not isinstance(value, dict):
        raise PlanFileError(f"'{path}': missing section [{name}]" if value is None else f"'{path}': [{name}] must be a table")
    return value


def _vector(section, key, where, path, length=None):
    if key not in section:
        raise PlanFileError(f"'{path}': missing field '{where}.{key}'")
    try:
        value = np.asarray(section[key], dtype=float)
    except (TypeError, ValueError):
        raise PlanFileError(f"'{path}': field '{where}.{key}' must be a list of numbers") from None
    if value.ndim != 1 or (length is not None and len(value) != length) or not np.all(np.isfinite(value)):
        raise PlanFileError(f"'{path}': field '{where}.{key}' must hold {length or 'some'} finite numbers")
    return value


def _number(section, key, where, path, default, kind=float):
    value = section.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int if kind is int else (int, float)):
        raise PlanFileError(f"'{path}': field '{where}.{key}' must be {'an integer' if kind is int else 'a number'}, got {value!r}")
    return kind(value)


def _obstacle(spec, k, path):
    where = f"obstacles[{k}]"
    if not isinstance(spec, dict):
        raise PlanFileError(f"'{path}': {where} must be a table ([[obstacles]])")
    shape = spec.get("shape")
    position = _vector(spec, "position", where, path, 3)
    if shape == "box":
        return Box(_vector(spec, "size", where, path, 3), pose=position)
    if shape == "sphere":
        return Sphere(_number(spec, "radius", where, path, 0.0), pose=position)
    if shape in ("cylinder", "capsule"):
        size = (_number(spec, key, where, path, 0.0) for key in ("radius", "length"))
        return (Cylinder if shape == "cylinder" else Capsule)(*size, pose=position)
    raise PlanFileError(f"'{path}': field '{where}.shape' must be box, sphere, cylinder or capsule, got {shape!r}")


def load_and_plan(path):
    """Read the problem at ``path``, predict its person and plan: ``(planner, PlanResult)``."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise PlanFileError(f"'{path}': {error}") from None
    robot_spec, plan_spec, person_spec = (_section(data, name, path) for name in ("robot", "plan", "person"))
    urdf = robot_spec.get("urdf", "builtin")
    if urdf == "builtin":
        robot = Robot.iiwa14()
    else:
        packages = _section(robot_spec, "packages", path, required=False)
        packages = {name: (path.parent / str(folder)) for name, folder in packages.items()}
        robot = Robot.from_urdf(path.parent / urdf, package_paths=packages, tip_link=robot_spec.get("tip_link"))
    start, goal = (_vector(plan_spec, key, "plan", path, robot.dof) for key in ("start", "goal"))
    limits = plan_spec.get("velocity_limits", "urdf")
    if limits not in ("urdf", "none"):
        raise PlanFileError(f"'{path}': field 'plan.velocity_limits' must be 'urdf' or 'none', got {limits!r}")
    weights_spec = _section(data, "weights", path, required=False)
    unknown = set(weights_spec) - {f.name for f in dataclasses.fields(Weights)}
    if unknown:
        raise PlanFileError(f"'{path}': unknown weights {', '.join(sorted(unknown))}")
    weights = dataclasses.replace(Weights(), **{k: _number(weights_spec, k, "weights", path, None) for k in weights_spec})
    timesteps, dt = _number(plan_spec, "timesteps", "plan", path, 20, int), _number(plan_spec, "dt", "plan", path, 0.1)
    planner = Planner(robot, timesteps=timesteps, dt=dt, weights=weights, velocity_limits=None if limits == "none" else "urdf")

    kind, seed = person_spec.get("kind", "synthetic"), _number(person_spec, "seed", "person", path, 0, int)
    if kind == "synthetic":
        motion = synthetic(_number(person_spec, "index", "person", path, 0, int) + 1, seed=seed)[-1]
    elif kind == "recorded":
        motions, _ = load_recorded(path.parent / person_spec.get("data", ""))
        wanted = f"traj_{person_spec.get('trajectory')}"
        matches = [m for m in motions if m.name == wanted]
        if not matches:
            raise PlanFileError(f"'{path}': field 'person.trajectory': no usable {wanted} in {person_spec.get('data')}")
        motion = matches[0]
    else:
        raise PlanFileError(f"'{path}': field 'person.kind' must be 'synthetic' or 'recorded', got {kind!r}")
    training = synthetic(100, seed=seed + 1)
    origin = tuple(_vector(person_spec, "origin", "person", path, 3))
    predictor = {"gmm": lambda: ReachPredictor(random_state=0).fit(training + [m.still() for m in training]),
                 "constant-position": lambda: ConstantPosition().fit(training)}.get(person_spec.get("predictor", "gmm"))
    if predictor is None:
        raise PlanFileError(f"'{path}': field 'person.predictor' must be 'gmm' or 'constant-position'")
    human = predictor().set_params(skeleton=Skeleton(world_offset=origin)).predict(motion.frames[:OBSERVED], planner.timesteps, planner.dt)

    target_spec = _section(data, "target", path, required=False)
    target = _vector(target_spec, "object", "target", path, 3) if "object" in target_spec else None
    try:
        goals = np.asarray(target_spec.get("candidate_goals", []), dtype=float).reshape(-1, 3)
    except (TypeError, ValueError):
        raise PlanFileError(f"'{path}': field 'target.candidate_goals' must be a list of [x, y, z] points") from None
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise PlanFileError(f"'{path}': obstacles must be an array of tables ([[obstacles]])")
    obstacles = [_obstacle(o, k, path) for k, o in enumerate(obstacles)]
    if target is None and weights.visibility is not None:
        weights = dataclasses.replace(weights, visibility=None)
    result = planner.plan(start, goal, human, target_object=target, candidate_goals=goals, obstacles=obstacles, weights=weights)
    return planner, result
