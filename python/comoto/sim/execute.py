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
        start; held at the last. Their limbs are capsules (the separation metric's radii) that
        MuJoCo checks for contact with the robot without pushing it.
    duration : float, optional
        Seconds to simulate; the trajectory's duration by default.
    speed : callable, optional
        A speed law ``d -> fraction of full speed`` of the separation ``d`` (m, the metric's sphere
        model) between the executed arm and the person, evaluated at ``person_hz``: the command
        advances along ``trajectory`` at that fraction of its own pace (Speed-Adjusted).
    """
    import mujoco

    if not isinstance(trajectory, Trajectory):
        raise InputError(f"trajectory: expected comoto.Trajectory, got {type(trajectory).__name__}")
    if list(trajectory.joint_names) != robot.joint_names:
        raise InputError(f"trajectory: joints {list(trajectory.joint_names)} are not the robot's {robot.joint_names}")
    trajectory.check_limits(robot.lower_limits, robot.upper_limits, robot.velocity_limits)
    if person is not None:
        person = np.asarray(person, dtype=float)
        if person.ndim != 3 or person.shape[1:] != (11, 3) or not np.all(np.isfinite(person)):
            raise InputError(f"person: expected finite skeletons (K, 11, 3), got shape {person.shape}")
    if speed is not None and person is None:
        raise InputError("speed: a speed law needs the person")
    duration = trajectory.duration if duration is None else float(duration)
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration: expected a positive number of seconds, got {duration!r}")

    model, names = build(robot, None if person is None else limb_lengths(person))
    data = mujoco.MjData(model)
    joints = [names["joints"][n] for n in robot.joint_names]
    qadr, dadr = model.jnt_qposadr[joints], model.jnt_dofadr[joints]
    actuators = [model.actuator(n).id for n in robot.joint_names]
    mocap = [model.body(n).mocapid[0] for n in names["person"]]
    person_geoms = {model.body(n).id: n.removeprefix("person_") for n in names["person"]}
    tip = names["tip"]

    n_steps = int(round(duration / TIMESTEP))
    t0, end = trajectory.times[0], trajectory.times[-1]
    times = t0 + np.arange(n_steps + 1) * TIMESTEP
    if speed is None:
        reference = trajectory(times), trajectory(times, 1), trajectory(times, 2)
    per_frame = int(round(1.0 / (person_hz * TIMESTEP)))
    points = robot.cost_points()

    data.qpos[qadr] = trajectory(t0)
    mass = np.zeros((model.nv, model.nv))
    robot_dofs = np.ix_(dadr, dadr)
    positions, velocities, commanded = (np.zeros((n_steps + 1, robot.dof)) for _ in range(3))
    tool = np.zeros((n_steps + 1, 3))
    tool_body = model.body(tip).id
    contacts = []
    progress, fraction = t0, 1.0
    for k in range(n_steps + 1):
        if person is not None and k % per_frame == 0:
            skeleton = person[min(k // per_frame, len(person) - 1)]
            data.mocap_pos[mocap], data.mocap_quat[mocap] = _limb_poses(skeleton)
            if speed is not None:
                body, _ = metrics.body_points(robot, points, data.qpos[qadr][None])
                fraction = float(speed(float(metrics.separation(skeleton[None], body)[0])))
        if speed is None:
            q_ref, qd_ref, qdd_ref = (r[k] for r in reference)
        else:
            q_ref, qd_ref, qdd_ref = trajectory.state(progress)
            rate = fraction if progress < end else 0.0
            qd_ref, qdd_ref = qd_ref * rate, qdd_ref * rate**2
            progress = min(progress + rate * TIMESTEP, end)
        q, qd = data.qpos[qadr], data.qvel[dadr]
        positions[k], velocities[k], commanded[k] = q, qd, q_ref
        mujoco.mj_step1(model, data)
        tool[k] = data.xpos[tool_body]  # MuJoCo's own kinematics of q, which agree with comoto's
        if data.ncon:  # robot geoms touch only the person's
            deepest = int(np.argmin(data.contact.dist))
            a, b = model.geom_bodyid[data.contact.geom[deepest]]
            link, limb = (a, b) if b in person_geoms else (b, a)
            contacts.append(Contact(float(times[k]), model.body(int(link)).name, person_geoms[limb], float(-data.contact.dist[deepest])))
        mujoco.mj_fullM(model, data, mass)
        m = mass[robot_dofs]
        data.ctrl[actuators] = m @ (qdd_ref + KP * (q_ref - q) + KD * (qd_ref - qd)) + data.qfrc_bias[dadr]
        mujoco.mj_step2(model, data)

    tool_ref = np.array([robot.fk(q, tip)[:3, 3] for q in commanded])
    goal_time = metrics.settling_time(times, positions, trajectory.positions[-1])
    return Execution(times, positions, velocities, commanded, np.linalg.norm(tool - tool_ref, axis=1), tuple(contacts),
                     tuple(robot.joint_names), goal_time)
