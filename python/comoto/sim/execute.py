"""Execution of a joint trajectory in MuJoCo: computed-torque tracking at 1 kHz, the person's
capsules driven by their recorded motion, contacts with the person."""

from dataclasses import dataclass

import numpy as np

from .. import metrics
from ..errors import InputError
from ..trajectory import Trajectory
from .model import TIMESTEP, build, limb_lengths

#: Tracking gains: the error dynamics e'' + KD e' + KP e = 0 of computed-torque control, critically
#: damped at 30 rad/s (1/s^2, 1/s).
KP, KD = 900.0, 60.0


@dataclass(frozen=True)
class Contact:
    """A robot link overlapping a limb of the person at one physics step."""

    time: float
    robot_link: str
    person_limb: str
    depth: float
    """Penetration (m)."""


@dataclass(frozen=True)
class Execution:
    """What MuJoCo executed, every physics step from the trajectory's start time."""

    times: np.ndarray
    positions: np.ndarray
    """Executed joint values, ``(len(times), dof)``."""
    velocities: np.ndarray
    commanded: np.ndarray
    """Commanded joint values."""
    tool_error: np.ndarray
    """Distance between the executed and the commanded tool position (m)."""
    torque_ratio: np.ndarray
    """The torque the controller asked of each joint over the URDF's effort limit (its largest
    over the joints; ``(len(times),)``). Above 1 the motor gives only its limit, and the arm falls
    behind its command: a command the arm cannot follow."""
    contacts: tuple
    """The deepest :class:`Contact` of every physics step in contact with the person."""
    joint_names: tuple
    goal_time: float | None
    """From when on the arm stays at its goal (:func:`comoto.metrics.settling_time`; ``None``:
    it is not there at the end)."""

    @property
    def reached(self):
        return self.goal_time is not None

    @property
    def tracking_error(self):
        """Largest joint tracking error (rad)."""
        return float(np.abs(self.positions - self.commanded).max())

    @property
    def saturation_time(self):
        """Time the controller asked a joint for more torque than its effort limit (s)."""
        return float(np.count_nonzero(self.torque_ratio > 1.0)) * TIMESTEP

    @property
    def contact_time(self):
        """Time in contact with the person (s)."""
        return len(self.contacts) * TIMESTEP

    @property
    def peak_penetration(self):
        """Deepest overlap with the person (m); 0 without contact."""
        return max((c.depth for c in self.contacts), default=0.0)

    def trajectory(self):
        """The executed motion as a :class:`~comoto.Trajectory` (through every state)."""
        return Trajectory(self.times, self.positions, self.joint_names, velocities=self.velocities)


def _limb_poses(skeleton):
    """Centre and orientation (w, x, y, z: the capsule's z along the limb) of every limb."""
    a = skeleton[[p for p, _ in metrics.HUMAN_SEGMENTS]]
    b = skeleton[[q for _, q in metrics.HUMAN_SEGMENTS]]
    u = b - a
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    # The shortest rotation from z to u; straight down needs any half turn about a horizontal axis.
    quat = np.stack([1 + u[:, 2], -u[:, 1], u[:, 0], np.zeros(len(u))], axis=1)
    down = quat[:, 0] < 1e-9
    quat[down] = [0.0, 1.0, 0.0, 0.0]
    return (a + b) / 2, quat / np.linalg.norm(quat, axis=1, keepdims=True)


class Simulation:
    """The robot and the person in MuJoCo, advanced command by command: what a closed loop
    drives. :func:`execute` runs one trajectory through it.

    Parameters
    ----------
    robot : Robot
    q0 : (dof,) array
        The robot's configuration at ``t0``, at rest.
    person : (K, 11, 3) array, optional
        The person's skeletons in the robot's base frame at ``person_hz`` from ``t0``, held at the
        last. Their limbs are capsules (the separation metric's radii) that MuJoCo checks for
        contact with the robot without pushing it.
    t0 : float
        The simulation's start time (s).
    """

    def __init__(self, robot, q0, person=None, person_hz=100.0, t0=0.0):
        import mujoco

        if person is not None:
            person = np.asarray(person, dtype=float)
            if person.ndim != 3 or person.shape[1:] != (11, 3) or not np.all(np.isfinite(person)):
                raise InputError(f"person: expected finite skeletons (K, 11, 3), got shape {person.shape}")
        self._mujoco, self.robot, self.person, self.t0 = mujoco, robot, person, float(t0)
        self.model, names = build(robot, None if person is None else limb_lengths(person))
        self.data = mujoco.MjData(self.model)
        joints = [names["joints"][n] for n in robot.joint_names]
        self._qadr, self._dadr = self.model.jnt_qposadr[joints], self.model.jnt_dofadr[joints]
        self._actuators = [self.model.actuator(n).id for n in robot.joint_names]
        # MuJoCo clamps a joint's actuator force to the URDF's effort (inf where there is none).
        self._effort = np.where(self.model.jnt_actfrclimited[joints], self.model.jnt_actfrcrange[joints, 1], np.inf)
        self._mocap = [self.model.body(n).mocapid[0] for n in names["person"]]
        self._person_geoms = {self.model.body(n).id: n.removeprefix("person_") for n in names["person"]}
        self._tip = names["tip"]
        self._tool_body = self.model.body(self._tip).id
        self._per_frame = int(round(1.0 / (person_hz * TIMESTEP)))
        self._points = robot.cost_points()
        self._mass = np.zeros((self.model.nv, self.model.nv))
        self.data.qpos[self._qadr] = q0
        self._k = 0  # physics steps taken
        self._fraction = 1.0
        self._records = {"positions": [], "velocities": [], "commanded": [], "tool": [], "torque": []}
        self.contacts = []

    @property
    def time(self):
        return self.t0 + self._k * TIMESTEP

    @property
    def state(self):
        """Joint positions and velocities now."""
        return self.data.qpos[self._qadr].copy(), self.data.qvel[self._dadr].copy()

    def run(self, trajectory, until, speed=None, progress=None):
        """Track ``trajectory`` (absolute times) up to time ``until``. With a speed law ``d ->
        fraction of full speed`` of the separation ``d`` (m, the metric's sphere model) between the
        executed arm and the person, evaluated with every person frame, the command advances along
        ``trajectory`` at that fraction of its own pace from ``progress`` (its time where it is
        now); the progress reached is returned."""
        mujoco, model, data = self._mujoco, self.model, self.data
        if speed is not None and self.person is None:
            raise InputError("speed: a speed law needs the person")
        n_steps = max(int(round((until - self.time) / TIMESTEP)), 0)
        times = self.time + np.arange(n_steps) * TIMESTEP
        end = trajectory.times[-1]
        if speed is None:
            reference = trajectory(times), trajectory(times, 1), trajectory(times, 2)
        progress = self.time if progress is None else progress
        robot_dofs = np.ix_(self._dadr, self._dadr)
        for i in range(n_steps):
            if self.person is not None and self._k % self._per_frame == 0:
                skeleton = self.person[min(self._k // self._per_frame, len(self.person) - 1)]
                data.mocap_pos[self._mocap], data.mocap_quat[self._mocap] = _limb_poses(skeleton)
                if speed is not None:
                    body, _ = metrics.body_points(self.robot, self._points, data.qpos[self._qadr][None])
                    self._fraction = float(speed(float(metrics.separation(skeleton[None], body)[0])))
            if speed is None:
                q_ref, qd_ref, qdd_ref = (r[i] for r in reference)
            else:
                q_ref, qd_ref, qdd_ref = trajectory.state(progress)
                rate = self._fraction if progress < end else 0.0
                qd_ref, qdd_ref = qd_ref * rate, qdd_ref * rate**2
                progress = min(progress + rate * TIMESTEP, end)
            q, qd = data.qpos[self._qadr], data.qvel[self._dadr]
            mujoco.mj_step1(model, data)
            self._record(q, qd, q_ref)
            mujoco.mj_fullM(model, data, self._mass)
            torque = self._mass[robot_dofs] @ (qdd_ref + KP * (q_ref - q) + KD * (qd_ref - qd)) + data.qfrc_bias[self._dadr]
            data.ctrl[self._actuators] = torque
            self._records["torque"].append(torque)
            mujoco.mj_step2(model, data)
            self._k += 1
        return progress

    def _record(self, q, qd, q_ref):
        data, model = self.data, self.model
        for key, value in (("positions", q), ("velocities", qd), ("commanded", q_ref), ("tool", data.xpos[self._tool_body])):
            self._records[key].append(np.array(value))  # MuJoCo's own kinematics of q, which agree with comoto's
        if data.ncon:  # robot geoms touch only the person's
            deepest = int(np.argmin(data.contact.dist))
            a, b = model.geom_bodyid[data.contact.geom[deepest]]
            link, limb = (a, b) if b in self._person_geoms else (b, a)
            self.contacts.append(Contact(self.time, model.body(int(link)).name, self._person_geoms[limb], float(-data.contact.dist[deepest])))

    def execution(self, goal):
        """What was executed so far, with its settling time at ``goal``: an :class:`Execution`."""
        records = {k: np.array(v) for k, v in self._records.items()}
        times = self.t0 + np.arange(len(records["positions"])) * TIMESTEP
        tool_ref = np.array([self.robot.fk(q, self._tip)[:3, 3] for q in records["commanded"]])
        return Execution(times, records["positions"], records["velocities"], records["commanded"], np.linalg.norm(records["tool"] - tool_ref, axis=1),
                         np.max(np.abs(records["torque"]) / self._effort, axis=1), tuple(self.contacts), tuple(self.robot.joint_names), metrics.settling_time(times, records["positions"], goal))


def execute(robot, trajectory, person=None, person_hz=100.0, duration=None, speed=None):
    """Execute ``trajectory`` on ``robot`` in MuJoCo and return the :class:`Execution`.

    The robot is read by MuJoCo from the same URDF as the planner, with a torque motor per joint
    (within the URDF's effort limits) driven by computed-torque control (:data:`KP`, :data:`KD`,
    MuJoCo's own mass matrix and bias forces, the trajectory's acceleration fed forward) at 1 kHz.

    Parameters
    ----------
    robot : Robot
    trajectory : Trajectory
        Must keep the robot's position and velocity limits (else :class:`InputError` naming the
        joint and the time).
    person : (K, 11, 3) array, optional
        The person's skeletons in the robot's base frame at ``person_hz``, from the trajectory's
        start (see :class:`Simulation`).
    duration : float, optional
        Seconds to simulate; the trajectory's duration by default.
    speed : callable, optional
        A speed law ``d -> fraction of full speed`` of the separation (:meth:`Simulation.run`):
        Speed-Adjusted.
    """
    if not isinstance(trajectory, Trajectory):
        raise InputError(f"trajectory: expected comoto.Trajectory, got {type(trajectory).__name__}")
    if list(trajectory.joint_names) != robot.joint_names:
        raise InputError(f"trajectory: joints {list(trajectory.joint_names)} are not the robot's {robot.joint_names}")
    trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
    if speed is not None and person is None:
        raise InputError("speed: a speed law needs the person")
    duration = trajectory.duration if duration is None else float(duration)
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration: expected a positive number of seconds, got {duration!r}")
    t0 = trajectory.times[0]
    simulation = Simulation(robot, trajectory(t0), person, person_hz, t0)
    simulation.run(trajectory, t0 + duration + TIMESTEP, speed)  # a record at t0 + duration too
    return simulation.execution(trajectory.positions[-1])
