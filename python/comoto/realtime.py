"""Receding-horizon CoMOTO: the online planner a robot stack calls while the person moves.

Every period the loop predicts the person from the frames seen so far, replans from the robot's
state to the goal, warm-started from its last command, and returns the new command. The goal is
reached exactly, at a time that is a result: the loop holds the arm when its own motion would
bring it within the protective distance of the person, and the arrival moves later by the time
held.
"""

import copy
import dataclasses
import re
import threading
import time
from dataclasses import dataclass

import numpy as np

from . import metrics
from ._validation import as_float_array
from .errors import InputError
from .human import RATE_HZ, ConstantVelocity, Skeleton
from .planner import Planner
from .prediction import HumanPrediction
from .trajectory import Trajectory

#: Statuses whose trajectory is within the limits and reaches the goal: a command.
USABLE = ("Converged", "IterationLimit", "DeadlineReached")
#: Seconds between the samples of the protective check.
CHECK_STEP = 0.01
#: Deceleration (rad/s^2) of a hold when the planner keeps no acceleration limits.
HOLD_DECELERATION = 10.0
#: How long a stop can take at that deceleration from the iiwa's top speed (s), which the
#: prediction covers beyond the next two periods.
STOP_HORIZON = 0.5
#: The protective check also keeps the arm's own motion from the person moving on at the
#: velocity of their last this many seconds, through the arm's reaction and stopping time: the
#: approach that speed and separation monitoring (ISO/TS 15066) allows for, at the measured speed.
APPROACH_LAG = 0.1
#: How much longer than the shortest motion within the limits a held arm takes to the goal.
ARRIVAL_SLACK = 1.25
#: After a hold of this many seconds, plans keep :data:`GO_AROUND` protective distances from the
#: predicted person, as a constraint.
GO_AROUND_AFTER = 1.0
GO_AROUND = 1.5
#: How far (rad) a measured configuration may be past a position limit and count as at it.
POSITION_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Command:
    """What the robot executes from :attr:`time` until the next command, with its diagnostics."""

    time: float
    trajectory: Trajectory
    """From :attr:`time` to the goal (or to rest, when held), in absolute time."""
    status: str
    """The planner's status; ``"Held"`` (the protective floor), ``"Kept"`` (the last command goes
    on: too near the goal to replan, or the plan failed), ``"Arrived"``."""
    held: bool
    replanned: bool
    deadline_hit: bool
    solve_time: float
    """Wall-clock seconds of the optimization."""
    step_time: float
    """Wall-clock seconds of the whole step: prediction, optimization and checks."""
    min_separation: float
    """Predicted minimum separation (m, the separation metric's sphere model) along the command
    until the loop can next stop the arm, and while it brakes, from the predicted person or the
    person moving on at their latest velocity, whichever is nearer."""
    goal_time: float
    """When the goal will be reached (s, absolute); it moves later while the arm is held."""
    fallback: Trajectory
    """The command followed until the loop can next stop the arm (two periods: to the next step,
    and its latency), braking from there: checked against the protective distance, and what the
    next step holds to if its own plan fails that check."""


class RecedingHorizon:
    """Real-time receding-horizon CoMOTO.

    Parameters
    ----------
    planner : Planner
        Its weights, limits and settings are used; its ``timesteps`` and ``dt`` are the first
        plan's horizon. Later plans keep the waypoints about ``dt`` apart up to ``horizon``.
    predictor : fitted predictor
        ``predict(frames, horizon, dt)`` on 100 Hz frames since the first observation:
        :class:`~comoto.human.ReachPredictor` or :class:`~comoto.human.ConstantPosition`.
    goal : (dof,) array
    target_object : (3,) array, optional
        What the person looks at (base frame); needed with the visibility term.
    candidate_goals : (k, 3) array
        Goals an observer considers besides the true one (legibility).
    obstacles : sequence of obstacles
    period : float
        Seconds between steps.
    deadline_fraction : float
        The share of the period a step's optimization may take (from the step's start): the
        rest is for the prediction, the protective checks and the slack that keeps the whole
        step within the period.
    horizon : int, optional
        Most waypoints per plan; the planner's ``timesteps`` by default.
    protective_distance : float
        Separation (m, the separation metric's sphere model) that the arm's own motion never
        brings the person under, predicted or moving on at their latest velocity
        (:data:`APPROACH_LAG`). A command that would, if followed until the loop can next stop
        the arm and braked from there, is replaced by braking now.
    tracker_origin : (3,) array
        Where the predictor's frame (the frame its training motions were recorded in) has its
        origin, in the robot's base frame. Frames given to :meth:`observe` are in the base frame.
    skeleton : Skeleton, optional
        Extends the tracked arm to the 11 body joints; its ``world_offset`` is replaced by
        ``tracker_origin``.
    min_horizon : float
        Below this many seconds to the goal the loop stops replanning and finishes its command.
    clearance : float, optional
        A distance (m, in the sphere model) every plan keeps from the predicted person at its
        waypoints, as a constraint (:meth:`Planner.plan`'s ``clearance``); by default the
        distance cost alone keeps the arm away, and the protective check stops it.
    """

    def __init__(self, planner, predictor, goal, target_object=None, candidate_goals=(), obstacles=(), period=0.05, horizon=None,
                 protective_distance=0.05, deadline_fraction=0.5, tracker_origin=(0.0, 0.0, 0.0),
                 skeleton=None, min_horizon=0.15, clearance=None):
        if not isinstance(planner, Planner):
            raise InputError(f"planner: expected comoto.Planner, got {type(planner).__name__}")
        for name, value in (("period", period), ("min_horizon", min_horizon)):
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise InputError(f"{name}: expected a positive number of seconds, got {value!r}")
        if not (isinstance(protective_distance, (int, float)) and np.isfinite(protective_distance) and protective_distance >= 0):
            raise InputError(f"protective_distance: expected a non-negative number of metres, got {protective_distance!r}")
        if not 0 < deadline_fraction <= 1:
            raise InputError(f"deadline_fraction: expected a fraction in (0, 1], got {deadline_fraction!r}")
        horizon = planner.timesteps if horizon is None else horizon
        if not isinstance(horizon, (int, np.integer)) or horizon < 3:
            raise InputError(f"horizon: expected an integer of at least 3 waypoints, got {horizon!r}")
        self.planner, self.predictor = planner, predictor
        self.robot = planner.robot
        self.goal = as_float_array(goal, "goal", shape=(self.robot.dof,))
        self.target_object, self.candidate_goals, self.obstacles = target_object, candidate_goals, tuple(obstacles)
        self.period, self.horizon = float(period), int(horizon)
        self.protective_distance = float(protective_distance)
        self.deadline = deadline_fraction * self.period
        self.min_horizon = float(min_horizon)
        self.clearance = clearance
        self.tracker_origin = as_float_array(tracker_origin, "tracker_origin", shape=(3,))
        self.skeleton = Skeleton(offsets=(skeleton or Skeleton()).offsets, world_offset=tuple(self.tracker_origin))
        # A copy that predicts in the base frame, so that the caller's predictor is left as it was.
        self._predictor = copy.copy(predictor).set_params(skeleton=self.skeleton)
        self._approach = ConstantVelocity(lag_s=APPROACH_LAG)
        self._points = self.robot.cost_points()
        self._observe_lock, self._step_lock = threading.Lock(), threading.Lock()
        self._frame_times, self._frames = [], []
        self._state = None

    # -- the person ---------------------------------------------------------------------------

    def observe(self, t, frame):
        """Take the person's tracked arm at time ``t`` (s): ``frame`` is the 12 tracker columns
        (shoulder, elbow, wrist, palm; x, y, z each) in the robot's base frame."""
        t = _seconds(t, "t")
        frame = as_float_array(frame, "frame", shape=(12,))
        with self._observe_lock:
            if self._frame_times and t <= self._frame_times[-1]:
                raise InputError(f"t: {t:g} s is not after the last observed frame's {self._frame_times[-1]:g} s")
            self._frame_times.append(t)
            self._frames.append(frame)

    def _observed(self, t):
        """The frames observed up to ``t``, resampled at 100 Hz and moved to the predictor's frame."""
        with self._observe_lock:
            times, frames = np.array(self._frame_times), np.array(self._frames)
        seen = times <= t + 1e-9
        if not seen.any():
            raise InputError("step: observe the person before planning")
        times, frames = times[seen], frames[seen]
        grid = times[-1] - np.arange(int(np.floor((times[-1] - times[0]) * RATE_HZ + 1e-9)) + 1)[::-1] / RATE_HZ
        resampled = np.stack([np.interp(grid, times, frames[:, c]) for c in range(12)], axis=1)
        return resampled - np.tile(self.tracker_origin, 4), grid[-1]

    def _forecast(self, t, seconds):
        """The person for ``seconds`` from the frames seen up to ``t`` (base frame), predicted and
        moving on at their latest velocity: a :class:`_Forecast`."""
        frames, last = self._observed(t)
        steps = np.arange(int(np.ceil((t + seconds - last) * RATE_HZ)) + 1)
        predicted = self._predictor.predict(frames, horizon=len(steps), dt=1.0 / RATE_HZ)
        seen_lag = len(frames) > round(APPROACH_LAG * RATE_HZ)
        moving_on = self.skeleton.extend_means(self._approach.extrapolate(frames, steps)) if seen_lag else None
        return _Forecast(last, predicted, moving_on)

    # -- the robot ----------------------------------------------------------------------------

    def step(self, t, q, qd=None):
        """The command to execute from time ``t`` for a robot at ``q`` moving at ``qd`` (at rest
        by default): a :class:`Command`."""
        started = time.perf_counter()
        t = _seconds(t, "t")
        q = as_float_array(q, "q", shape=(self.robot.dof,))
        qd = np.zeros(self.robot.dof) if qd is None else as_float_array(qd, "qd", shape=(self.robot.dof,))
        limits = self.planner.limits
        outside = (q < limits["lower"] - POSITION_TOLERANCE) | (q > limits["upper"] + POSITION_TOLERANCE)
        if outside.any():
            j = int(np.argmax(outside))
            raise InputError(f"q: joint '{self.robot.joint_names[j]}' at {q[j]:.6g} is outside its limits "
                             f"[{limits['lower'][j]:.6g}, {limits['upper'][j]:.6g}]")
        if limits["velocity"] is not None and np.any(np.abs(qd) > limits["velocity"] * (1 + 1e-6)):
            j = int(np.argmax(np.abs(qd) / limits["velocity"]))
            raise InputError(f"qd: joint '{self.robot.joint_names[j]}' at {qd[j]:.6g} rad/s is beyond its velocity limit")
        q = np.clip(q, limits["lower"], limits["upper"])
        with self._step_lock:
            if self._state is not None and t < self._state.command.time:
                raise InputError(f"t: {t:g} s is before the last step's {self._state.command.time:g} s")
            # The loop's state changes only once the step has succeeded.
            self._state = self._step(self._state, t, q, qd, started)
            return self._state.command

    def _step(self, state, t, q, qd, started):
        if state is None:
            nominal = self.planner.nominal(q, self.goal)
            if not nominal.success:
                raise InputError(f"step: no nominal motion from q to the goal ({nominal.status})")
            nominal = _shifted(nominal.trajectory, t)
            state = _State(None, nominal, nominal.times[-1])
        elif state.command.held:
            # While held, the time left to the goal stays as it was: the arrival moves later.
            state = dataclasses.replace(state, goal_time=state.goal_time + t - state.command.time)
        remaining = state.goal_time - t
        forecast = self._forecast(t, max(remaining, 2 * self.period + STOP_HORIZON))
        # Near the goal the last command finishes, unless the arm was held and must set off again.
        resume = state.command is None or state.command.held
        result, replanned, goal_time = None, resume or remaining >= self.min_horizon, state.goal_time
        if remaining <= 1e-9 and np.abs(q - self.goal).max() <= metrics.GOAL_TOLERANCE:
            trajectory, status, replanned = self._settle(t, q, qd, self.goal), "Arrived", False
        elif replanned:
            duration = max(remaining, self.min_horizon)
            result, trajectory = self._plan(state, forecast, t, q, qd, duration, started)
            shortest = re.search(r"takes ([0-9.]+) s", result.status) if result.status.startswith("LimitsInfeasible") else None
            if shortest and resume:
                # The arm cannot make it in time from rest (it was held): it arrives later, with
                # time to spare for slowing down. A moving arm keeps its last command instead.
                duration = ARRIVAL_SLACK * float(shortest.group(1))
                result, trajectory = self._plan(state, forecast, t, q, qd, duration, started)
            status = result.status
            if status in USABLE:
                goal_time = t + duration
            else:
                trajectory, status, replanned = self._kept(state, t, q, qd), f"Kept({status})", False
        else:
            trajectory, status = self._kept(state, t, q, qd), "Kept"
        fallback = self._contingency(trajectory, t + 2 * self.period)
        separation, own_fault = self._protective_check(forecast, t, fallback)
        if own_fault:
            # The last step's fallback was checked safe then; braking now may be safer by now.
            stops = [self._settle(t, q, qd)] + ([state.command.fallback] if state.command is not None else [])
            checked = [(self._protective_check(forecast, t, stop)[0], k, stop) for k, stop in enumerate(stops)]
            separation, _, fallback = max(checked)
            trajectory, status, replanned, goal_time = fallback, "Held", False, state.goal_time
        # Keeping a hold is holding: the time left to the goal stays as it was.
        held = own_fault or (status == "Kept" and resume and state.command is not None)
        command = Command(t, trajectory, status, held, replanned, result is not None and result.status == "DeadlineReached",
                          0.0 if result is None else result.solve_time, time.perf_counter() - started, separation, goal_time, fallback)
        held_since = (t if state.held_since is None else state.held_since) if held else None
        return _State(command, state.nominal, goal_time, held_since)

    def _contingency(self, trajectory, commit):
        """``trajectory`` until ``commit``, braking from there: what the robot does if the loop
        stops it at the first moment it can."""
        if commit >= trajectory.times[-1]:
            return trajectory
        q, qd, _ = trajectory.state(commit)
        brake = self._settle(commit, q, qd)
        before = trajectory.times < commit - 1e-9
        # Cubic Hermite pieces: the trajectory's own knots up to the commit reproduce it exactly.
        times = np.concatenate([trajectory.times[before], brake.times])
        positions = np.vstack([trajectory.positions[before], brake.positions])
        velocities = np.vstack([trajectory.velocities[before], brake.velocities])
        return Trajectory(times, positions, trajectory.joint_names, velocities=velocities)

    def _plan(self, state, forecast, t, q, qd, duration, started):
        """Plan from ``(q, qd)`` at ``t`` to the goal in ``duration`` seconds, warm-started from
        the last command, against the nominal delayed by the time the arrival has moved."""
        n = int(np.clip(np.ceil(duration / self.planner.dt - 1e-9) + 1, 3, self.horizon))
        times = t + np.linspace(0.0, duration, n)
        left = max(self.deadline - (time.perf_counter() - started), 1e-4)
        dt = duration / (n - 1)
        planner = self.planner.with_settings(timesteps=n, dt=dt, time_limit=left)
        delay = t + duration - state.nominal.times[-1]
        nominal = state.nominal(times - delay)
        initial = (state.command.trajectory if state.command is not None else state.nominal)(times)
        initial[0], initial[-1] = q, self.goal
        result = planner.plan(q, self.goal, forecast(times), nominal=nominal, target_object=self.target_object, candidate_goals=self.candidate_goals,
                              obstacles=self.obstacles, initial=initial, start_velocity=qd, weights=self.planner.weights.retimed(dt / self.planner.dt),
                              clearance=self._clearance(state, t))
        trajectory = _shifted(result.trajectory, t)
        if result.status in USABLE and result.status != "Converged":
            try:  # the core's final limit check covers converged plans only
                trajectory.check_limits(**planner.limits)
            except InputError as error:
                result = dataclasses.replace(result, status=f"LimitsViolated({error})", success=False)
        return result, trajectory

    def _clearance(self, state, t):
        """The clearance a plan keeps as a constraint: the loop's own, and once the arm has been
        held :data:`GO_AROUND_AFTER` seconds, at least :data:`GO_AROUND` times the protective
        distance, so that the arm goes around a person who stays in its way instead of waiting
        for good. A person passing by has that long to pass first."""
        if state.held_since is None or t - state.held_since < GO_AROUND_AFTER - 1e-9:
            return self.clearance
        return max(self.clearance or 0.0, GO_AROUND * self.protective_distance)

    def _kept(self, state, t, q, qd):
        """The last command (a stop where the robot is when there is none)."""
        return self._settle(t, q, qd) if state.command is None else state.command.trajectory

    def _settle(self, t, q, qd, target=None):
        """Stop from ``(q, qd)`` at constant deceleration, then stay; or, given ``target`` (a few
        milliradians away, such as the goal after tracking), settle there."""
        limits = self.planner.limits
        acceleration = np.full(self.robot.dof, HOLD_DECELERATION) if limits["acceleration"] is None else limits["acceleration"]
        speed = np.abs(qd)
        stop = float(np.max(speed / acceleration))
        if target is None:
            # Braking covers speed * stop / 2; brake harder where a position limit is nearer.
            room = np.where(qd > 0, limits["upper"] - q, q - limits["lower"])
            moving = speed > 1e-12
            if moving.any():
                stop = min(stop, float(np.min(2 * room[moving] / speed[moving])))
            if stop < 1e-3:  # at rest, or pressed against a limit
                qd = np.zeros_like(qd)
            # A cubic Hermite segment from (q, qd) to (q + qd stop / 2, 0) is the constant deceleration.
            target = q + qd * stop / 2
        stop = stop if stop >= 1e-3 else self.period
        return Trajectory([t, t + stop], [q, target], self.robot.joint_names, velocities=[qd, np.zeros_like(q)])

    def _protective_check(self, forecast, t, fallback):
        """The predicted minimum separation along ``fallback`` (a motion that comes to rest) from
        ``t``, and whether the arm's own motion brings the person, predicted or moving on, under
        the protective distance: whether somewhere it is under it, and under what the arm held
        where it is would keep."""
        times = np.arange(t, max(fallback.times[-1], t) + CHECK_STEP, CHECK_STEP)
        path = fallback(times)
        points = metrics.body_points(self.robot, self._points, path)[0]
        here, least, own_fault = None, np.inf, False
        for person in forecast.guarded(times):
            moving = metrics.separation(person, points)
            least = min(least, float(moving.min()))
            below = moving < self.protective_distance
            if below.any() and not own_fault:
                if here is None:
                    here = np.repeat(points[:1], len(times), axis=0)
                own_fault = bool(np.any(below & (moving < metrics.separation(person, here) - 1e-6)))
        return least, own_fault


@dataclass(frozen=True)
class _Forecast:
    """The person at 100 Hz from the last frame seen (``last``, s): predicted, and moving on at
    their latest velocity (its means; ``None`` until :data:`APPROACH_LAG` has been seen)."""

    last: float
    predicted: HumanPrediction
    moving_on: np.ndarray | None

    def _index(self, times):
        return np.clip(np.round((times - self.last) * RATE_HZ).astype(int), 0, len(self.predicted.means) - 1)

    def __call__(self, times):
        """The prediction at absolute ``times``: a :class:`HumanPrediction`."""
        index = self._index(times)
        return HumanPrediction(times - times[0], self.predicted.means[index], self.predicted.covariances[index])

    def guarded(self, times):
        """Where the protective check keeps the arm's own motion from at ``times``: the predicted
        skeletons, and the person moving on."""
        index = self._index(times)
        return [self.predicted.means[index]] + ([] if self.moving_on is None else [self.moving_on[index]])


@dataclass(frozen=True)
class _State:
    """What the loop carries from step to step."""

    command: Command | None
    nominal: Trajectory
    """The nominal motion planned at the first step, in absolute time."""
    goal_time: float
    held_since: float | None = None
    """When the arm's present hold began (s, absolute); ``None`` while it moves."""


def _seconds(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not np.isfinite(value):
        raise InputError(f"{name}: expected a finite number of seconds, got {value!r}")
    return float(value)


def _shifted(trajectory, t):
    """``trajectory`` starting at absolute time ``t``."""
    return Trajectory(trajectory.times - trajectory.times[0] + t, trajectory.positions, trajectory.joint_names, velocities=trajectory.velocities)
