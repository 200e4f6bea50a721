"""A receding-horizon loop run against a recorded person: the person plays back, the loop steps
every period, and each command takes effect when its step is done (the solve's latency, measured),
executed in MuJoCo or kinematically."""

import contextlib
import gc
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..trajectory import Trajectory
from .execute import TIMESTEP, Simulation

EXECUTIONS = ("mujoco", "kinematic")


@dataclass(frozen=True)
class ClosedLoopRun:
    """What a closed loop executed, and every command it sent."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    commands: tuple
    """Every :class:`~comoto.realtime.Command`, in order."""
    switch_times: np.ndarray
    """When each command took effect (its step's time plus its latency)."""
    deadline_misses: int
    """Steps whose latency exceeded the period."""
    execution: object
    """The MuJoCo :class:`~comoto.sim.Execution`, or ``None`` when kinematic."""
    joint_names: tuple
    commanded: np.ndarray
    """The commanded joint values at ``person_hz`` from ``t0``: what the arm was told to do, which
    MuJoCo's arm follows up to its tracking error and the person's pushes."""

    def trajectory(self):
        """The executed motion as a :class:`~comoto.Trajectory`."""
        return Trajectory(self.times, self.positions, self.joint_names, velocities=self.velocities)


def run_closed_loop(loop, q0, frame_times, frames, person=None, person_hz=100.0, t0=0.0, duration=5.0, execution="mujoco"):
    """Run ``loop`` (a fresh :class:`~comoto.RecedingHorizon`) for ``duration`` seconds from ``t0``.

    Parameters
    ----------
    loop : RecedingHorizon
    q0 : (dof,) array
        The robot at rest at ``t0``.
    frame_times, frames : (K,) and (K, 12) arrays
        The tracked arm (base frame) and when each frame is seen; those up to ``t0`` are what the
        first step predicts from.
    person : (K', 11, 3) array, optional
        The person's skeletons (base frame) at ``person_hz`` from ``t0``: MuJoCo's contacts.
    execution : {"mujoco", "kinematic"}
        How commands run: computed-torque tracking in MuJoCo, or exactly as commanded (sampled
        at ``person_hz``).

    The loop steps at ``t0``, ``t0 + period``, ... and is given the commanded state (the active
    command's position and velocity at the step's time), as on a robot whose tracking controller
    follows the commands. A command takes effect its step's ``step_time`` later; a step longer
    than the period is a deadline miss, and the next step waits for it. While the loop runs, what
    the process built before it is frozen out of the garbage collector (``gc.freeze``).
    """
    if execution not in EXECUTIONS:
        raise InputError(f"execution: expected one of {', '.join(EXECUTIONS)}, got {execution!r}")
    frame_times, frames = np.asarray(frame_times, dtype=float), np.asarray(frames, dtype=float)
    robot, period, end = loop.robot, loop.period, t0 + duration
    q0 = np.asarray(q0, dtype=float)
    active = Trajectory([t0, t0 + period], [q0, q0], robot.joint_names)
    simulation = Simulation(robot, q0, person, person_hz, t0) if execution == "mujoco" else None
    segments, commands, misses = [], [], 0  # segments: (until when, the command active until then)
    seen, t = 0, t0
    with _frozen_heap():
        while t < end - 1e-9:
            while seen < len(frames) and frame_times[seen] <= t + 1e-9:
                loop.observe(frame_times[seen], frames[seen])
                seen += 1
            q, qd, _ = active.state(t)
            command = loop.step(t, q, qd)
            misses += command.step_time > period
            switch = min(t + command.step_time, end)
            if simulation is not None:
                simulation.run(active, switch)
            segments.append((switch, active))
            commands.append(command)
            active = command.trajectory
            t += period * max(1, int(np.ceil(command.step_time / period - 1e-9)))
    segments.append((end, active))
    sampled = t0 + np.arange(int(round(duration * person_hz)) + 1) / person_hz
    commanded = _commanded(segments, sampled, t0, end)
    if simulation is not None:
        simulation.run(active, end + TIMESTEP)
        run = simulation.execution(loop.goal)
        times, positions, velocities = run.times, run.positions, run.velocities
    else:
        run, times, positions, velocities = None, sampled, commanded, _commanded(segments, sampled, t0, end, derivative=1)
    return ClosedLoopRun(times, positions, velocities, tuple(commands), np.array([until for until, _ in segments[:-1]]), int(misses), run, tuple(robot.joint_names), commanded)


@contextlib.contextmanager
def _frozen_heap():
    """Python's cyclic garbage collector kept off what the process built before the loop. A full
    collection scans every object it tracks: 37 ms with an evaluation's models and data loaded,
    most of a step's period. A robot process freezes its start-up heap the same way."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _commanded(segments, times, t0, end, derivative=0):
    """The commanded joint values (or their ``derivative``) at ``times``: each segment's command
    ``(until when, trajectory)`` from the end of the one before."""
    out = np.zeros((len(times), segments[0][1].positions.shape[1]))
    begin = t0
    for until, trajectory in segments:
        inside = (times >= begin) & (times < until) if until < end else times >= begin
        out[inside] = trajectory(times[inside], derivative)
        begin = until
    return out
