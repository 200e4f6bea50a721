"""Planning: the nominal trajectory and the CoMOTO adaptation around a predicted person."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import _core, metrics
from ._validation import as_float_array, as_rate_limits
from .errors import InputError, InputTypeError
from .prediction import HumanPrediction
from .geometry import Obstacle
from .trajectory import Trajectory


#: The core's defaults, which the Python ones are.
_WEIGHTS, _SETTINGS = _core.DEFAULT_WEIGHTS, _core.DEFAULT_SETTINGS


@dataclass(frozen=True)
class Weights:
    __doc__ = f"""Weights of the CoMOTO objective; ``None`` leaves a term out.

    The defaults are the CoMOTO authors' (distance {_WEIGHTS["distance"]:g}, visibility {_WEIGHTS["visibility"]:g},
    legibility {_WEIGHTS["legibility"]:g}, smoothness {_WEIGHTS["smoothness"]:g}), except ``nominal``: comoto's nominal
    term is the squared end-effector deviation, and {_WEIGHTS["nominal"]:g} gives it the pull of the authors'
    100 x L1 at a 10 cm deviation.
    """

    distance: float | None = _WEIGHTS["distance"]
    visibility: float | None = _WEIGHTS["visibility"]
    legibility: float | None = _WEIGHTS["legibility"]
    nominal: float | None = _WEIGHTS["nominal"]
    smoothness: float | None = _WEIGHTS["smoothness"]
    path_length: float | None = _WEIGHTS["path_length"]
    joint_velocity: float | None = _WEIGHTS["joint_velocity"]

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"weights.{field.name}: must be a finite positive number or None, got {value!r}")

    def as_dict(self):
        return dataclasses.asdict(self)

    #: How each term scales with the time step: the power of ``dt`` in its continuous-time
    #: counterpart per sum over waypoints (the costs are sums unscaled by the time step:
    #: per-waypoint terms approximate an integral over dt, squared differences a squared rate).
    DT_POWERS = {"distance": 1, "visibility": 1, "nominal": 1, "smoothness": -3, "joint_velocity": -1, "legibility": 0, "path_length": 0}

    def retimed(self, factor):
        """The weights that keep the continuous-time objective these weights give when the time
        step becomes ``factor`` times as long (a receding horizon shrinking toward the goal)."""
        return Weights(**{name: None if w is None else w * factor ** self.DT_POWERS[name] for name, w in self.as_dict().items()})


@dataclass(frozen=True)
class PlanResult:
    """The outcome of a plan."""

    trajectory: Trajectory
    """The motion: its first waypoint is the start, its last the goal."""
    status: str
    """``"Converged"``, ``"IterationLimit"``, ``"ConstraintsViolated"``, ``"QpFailed(...)"``,
    ``"LimitsInfeasible(...)"`` (no motion in the time given keeps the limits; it says how long the
    shortest takes) or
    ``"LimitsViolated(...)"`` (the result breaks a limit in force: where and by how much) or
    ``"DeadlineReached"`` (the planner's ``time_limit`` came first) or
    ``"NonFinite(...)"`` (a term is undefined for the data given: which, and where)."""
    success: bool
    iterations: int
    qp_solves: int
    costs: dict
    """Unweighted value of every cost term (and ``"collision"`` when there are obstacles)."""
    objective: float
    """Weighted objective."""
    constraint_violation: float
    solve_time: float
    """Wall-clock seconds of the optimization."""
    timings: dict


class Planner:
    __doc__ = f"""Plans joint trajectories of ``timesteps`` waypoints ``dt`` seconds apart for ``robot``.

    Parameters
    ----------
    robot : Robot
    timesteps : int
        Waypoints, start and goal included (3 to 100000).
    dt : float
        Seconds between waypoints; a prediction given to :meth:`plan` must use the same step.
    weights : Weights, optional
        Default weights of :meth:`plan`.
    joint_limits : (lower, upper), optional
        Position limits in force; the robot description's by default.
    velocity_limits : "urdf", array or None
        Joint velocity limits in force: the description's (default), these, or none at all (an
        arm cannot follow such a plan; for comparison with planners that ignore them).
    acceleration_limits : array, optional
        Joint acceleration limits in force (rad/s^2); none by default.
    d_safe : float
        Clearance kept from obstacles (m).
    collision_substeps : int
        Collision checks between consecutive waypoints.
    legibility : {{"dragan", "comoto_code"}}
        Dragan's normalized legibility over the candidate goals, or the CoMOTO authors' form.
    visibility_scale : {{"diag_norm", "none"}}
        Divide the gaze angle by the norm of the head's variances (as the authors), or not.
    max_iter : int, optional
        SQP iterations per penalty iteration (TrajOpt's {_SETTINGS["max_iter"]} by default).
    trust_box_size : float, optional
        Initial trust size (rad): how far one step may move a joint, whatever the model's curvature
        (TrajOpt's {_SETTINGS["trust_box_size"]:g} by default).
    min_approx_improve, min_approx_improve_frac : float, optional
        Stop when a step's model promises less improvement than this, or than this fraction of
        the objective (TrajOpt's {_SETTINGS["min_approx_improve"]:g} and {_SETTINGS["min_approx_improve_frac"]:g} by default).
    time_limit : float, optional
        Wall-clock seconds a plan may take: when they are up, it returns the last accepted iterate
        (within the limits) with status ``"DeadlineReached"``; a subproblem under way stops at
        Clarabel's next iteration. None by default.

    Notes
    -----
    Every limit in force holds for the whole motion between waypoints (the cubic Hermite spline
    of :class:`Trajectory`), not only at the waypoints; a plan that breaks one is not a success.
    """

    def __init__(self, robot, timesteps=_SETTINGS["timesteps"], dt=_SETTINGS["dt"], weights=None, joint_limits=None, velocity_limits="urdf",
                 acceleration_limits=None, d_safe=_SETTINGS["d_safe"], collision_substeps=_SETTINGS["collision_substeps"],
                 legibility=_SETTINGS["legibility"], visibility_scale=_SETTINGS["visibility_scale"], max_iter=None, trust_box_size=None, min_approx_improve=None, min_approx_improve_frac=None, time_limit=None):
        self._params = {k: v for k, v in locals().items() if k not in ("self", "robot")}
        for name, value in (("timesteps", timesteps), ("collision_substeps", collision_substeps)):
            # The core checks the range; this keeps a negative or huge value from the conversion's OverflowError.
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or not 0 <= value < 2**32:
                raise InputError(f"{name}: expected a non-negative integer below 2**32, got {value!r}")
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
            raise InputTypeError(f"dt: expected a number of seconds, got {type(dt).__name__}")
        if joint_limits is None:
            lower, upper = robot.lower_limits, robot.upper_limits
        else:
            lower, upper = (as_float_array(v, name, shape=(robot.dof,)) for v, name in zip(joint_limits, ("lower_limits", "upper_limits")))
        if velocity_limits is None:
            velocity = None
        elif isinstance(velocity_limits, str):
            if velocity_limits != "urdf":
                raise InputError(f"velocity_limits: expected None, 'urdf' or an array, got {velocity_limits!r}")
            velocity = robot.velocity_limits.tolist()
        else:
            velocity = as_rate_limits(velocity_limits, "velocity_limits", robot.dof).tolist()
        acceleration = None
        if acceleration_limits is not None:
            acceleration = as_rate_limits(acceleration_limits, "acceleration_limits", robot.dof).tolist()
        if weights is not None and not isinstance(weights, Weights):
            raise InputError(f"weights: expected comoto.Weights, got {type(weights).__name__}")
        sco = {k: float(v) for k, v in (("max_iter", max_iter), ("trust_box_size", trust_box_size), ("min_approx_improve", min_approx_improve),
                                        ("min_approx_improve_frac", min_approx_improve_frac), ("time_limit", time_limit)) if v is not None}
        self.robot = robot
        self.timesteps = int(timesteps)
        self.dt = float(dt)
        self.weights = weights or Weights()
        self.limits = {"lower": np.array(lower, dtype=float), "upper": np.array(upper, dtype=float),
                       "velocity": None if velocity is None else np.array(velocity), "acceleration": None if acceleration is None else np.array(acceleration)}
        """The limits in force, as keyword arguments of :meth:`Trajectory.check_limits`."""
        self.d_safe = float(d_safe)
        """Clearance kept from obstacles (m)."""
        self._core = _core.Planner(robot._core, self.timesteps, self.dt, list(map(float, lower)), list(map(float, upper)), velocity,
                                   acceleration, self.d_safe, int(collision_substeps), legibility, visibility_scale, sco)

    def with_settings(self, **changes):
        """A planner for the same robot with the settings of this one, except ``changes`` (any
        argument of the constructor), such as another horizon or time limit."""
        unknown = set(changes) - set(self._params)
        if unknown:
            raise InputError(f"with_settings: unknown settings {', '.join(sorted(unknown))}")
        return Planner(self.robot, **{**self._params, **changes})

    @property
    def times(self):
        """Time of each waypoint from the start (s)."""
        return np.arange(self.timesteps) * self.dt

    def _q(self, q, name):
        return as_float_array(q, name, shape=(self.robot.dof,))

    @staticmethod
    def _obstacles(obstacles):
        obstacles = list(obstacles)
        for i, o in enumerate(obstacles):
            if not isinstance(o, Obstacle):
                raise InputError(f"obstacles[{i}]: expected a comoto obstacle, got {type(o).__name__}")
        return [o._core for o in obstacles]

    def _result(self, raw):
        trajectory = Trajectory(self.times, raw.pop("trajectory"), self.robot.joint_names, velocities=raw.pop("velocities"))
        return PlanResult(trajectory=trajectory, solve_time=raw["timings"]["total"], **raw)

    def nominal(self, start, goal, obstacles=()):
        """The nominal trajectory: least joint motion (squared joint velocities) from ``start`` to
        exactly ``goal`` within the limits, keeping ``d_safe`` from ``obstacles``."""
        return self._result(self._core.nominal(self._q(start, "start"), self._q(goal, "goal"), self._obstacles(obstacles)))

    def _scene(self, human, nominal, target_object, candidate_goals, weights, start, goal, obstacles):
        if not isinstance(human, HumanPrediction):
            raise InputError(f"human: expected comoto.HumanPrediction, got {type(human).__name__}")
        if human.n_timesteps != self.timesteps:
            raise InputError(f"human: has {human.n_timesteps} timesteps, the planner {self.timesteps}")
        if human.dt is not None and abs(human.dt - self.dt) > 1e-9:
            raise InputError(f"human: its time step {human.dt:g} s differs from the planner's {self.dt:g} s")
        weights = self.weights if weights is None else weights
        if not isinstance(weights, Weights):
            raise InputError(f"weights: expected comoto.Weights, got {type(weights).__name__}")
        if target_object is None:
            if weights.visibility is not None:
                raise InputError("target_object: the visibility term needs the object the person looks at (or weights.visibility=None)")
            target_object = np.zeros(3)
        target_object = as_float_array(target_object, "target_object", shape=(3,))
        candidate_goals = as_float_array(np.reshape(candidate_goals, (-1, 3)) if np.size(candidate_goals) else np.zeros((0, 3)), "candidate_goals", shape=(None, 3))
        if nominal is None:
            nominal = self.nominal(start, goal, obstacles).trajectory
        return human._core, self._waypoints(nominal, "nominal"), tuple(target_object), candidate_goals, weights.as_dict(), self._obstacles(obstacles)

    def _waypoints(self, value, name):
        """A (timesteps, dof) array from an array, a Trajectory or a PlanResult."""
        value = getattr(value, "trajectory", value)
        return as_float_array(getattr(value, "positions", value), name, shape=(self.timesteps, self.robot.dof))

    def plan(self, start, goal, human, nominal=None, target_object=None, candidate_goals=(), obstacles=(), weights=None, initial=None,
             start_velocity=None, clearance=None):
        """Adapt the nominal trajectory around a predicted person (CoMOTO).

        Parameters
        ----------
        start, goal : (dof,) arrays
            The goal is reached exactly at the last waypoint.
        human : HumanPrediction
            One timestep per waypoint, synchronized with them.
        nominal : (timesteps, dof) array, Trajectory or PlanResult, optional
            The nominal trajectory; :meth:`nominal` by default. The optimization starts from it.
        target_object : (3,) array
            What the person looks at (base frame); needed by the visibility term.
        candidate_goals : (k, 3) array
            End-effector goals an observer considers besides the true one (legibility).
        obstacles : sequence of obstacles, kept ``d_safe`` away.
        weights : Weights, optional; the planner's by default.
        initial : (timesteps, dof) array, Trajectory or PlanResult, optional
            Where the optimization starts (a warm start, such as the previous plan moved on by the
            time elapsed). By default the nominal, or on a horizon of more than 40 waypoints a
            plan on 20 over the same horizon, made from the nominal first: the optimum moves little
            with the waypoints, and its subproblems are a fraction of the size.
        start_velocity : (dof,) array, optional
            The robot's joint velocities as the plan begins (within the velocity limits); at rest
            by default. The plan's motion starts with them.
        clearance : float, optional
            A distance (m) the plan must keep from the predicted person at every waypoint between
            start and goal, in the separation metric's sphere model (its limbs and the robot's
            body-point chain as capsules of its radii): a constraint, as obstacles are.
        """
        start, goal = self._q(start, "start"), self._q(goal, "goal")
        args = self._scene(human, nominal, target_object, candidate_goals, weights, start, goal, obstacles)
        if initial is not None:
            initial = self._waypoints(initial, "initial")
        if start_velocity is not None:
            start_velocity = as_float_array(start_velocity, "start_velocity", shape=(self.robot.dof,))
        if clearance is not None:
            if isinstance(clearance, bool) or not isinstance(clearance, (int, float, np.integer, np.floating)) or not (np.isfinite(clearance) and clearance >= 0):
                raise InputError(f"clearance: expected a non-negative distance in metres, got {clearance!r}")
            limbs = [(a, b, r) for (a, b), r in zip(metrics.HUMAN_SEGMENTS, metrics.HUMAN_RADII)]
            clearance = (float(clearance), limbs, metrics.ROBOT_RADIUS)
        return self._result(self._core.plan(start, goal, *args, initial, start_velocity, clearance))

    def evaluate(self, trajectory, human, nominal=None, target_object=None, candidate_goals=(), obstacles=(), weights=None, goal=None):
        """The unweighted value of every term of ``weights`` on ``trajectory`` (its first waypoint
        is taken as the start; ``goal``, by default its last, as the goal that legibility is
        measured towards): the same implementation the optimizer minimizes."""
        trajectory = as_float_array(getattr(trajectory, "positions", trajectory), "trajectory", shape=(self.timesteps, self.robot.dof))
        goal = trajectory[-1] if goal is None else self._q(goal, "goal")
        args = self._scene(human, nominal, target_object, candidate_goals, weights, trajectory[0], goal, obstacles)
        return dict(self._core.evaluate(trajectory, *args, goal))
