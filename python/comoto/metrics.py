"""The paper's metrics on ground-truth human motion (ALGORITHMS.md section 7), in the robot's base
frame. The human moves at 100 Hz; the robot follows its :class:`~comoto.Trajectory`, held at the
end."""

from typing import NamedTuple

import numpy as np

from . import _core


class Metric(NamedTuple):
    """What the experiment records of a trial, and how tables show it."""

    name: str
    label: str | None
    """The table's column; None for a figure kept in ``results.json`` only."""
    higher_is_better: bool
    ranked: bool = True
    """Tables mark the best approach; False for figures that describe a run."""
    digits: int = 1
    unit: str = ""
    """``"ms"``: seconds shown in milliseconds; ``"%"``: a fraction shown in percent, without SD;
    ``"total"``: a count shown as its sum over the trials (a mean would round one in five to 0)."""
    tested: bool = False
    """The experiment's statistics compare the approaches on it."""


#: Every figure of a trial, in the tables' order: the paper's, then the execution's, then the
#: closed loop's.
METRICS = (
    Metric("dst", "Dst %", True, tested=True),
    Metric("vis", "Vis %", True, tested=True),
    Metric("leg", "Leg", True, tested=True),
    Metric("leg_cc", "Leg (code)", True, tested=True),
    Metric("nom", "Nom (m)", False, tested=True),
    Metric("nom_sq", None, False),
    Metric("min_sep", "min sep (m)", True, digits=3),
    Metric("goal_reached", "goal", True, ranked=False, unit="%"),
    Metric("peak_speed_ratio", "v/limit", False, ranked=False, digits=2),
    Metric("tracking_error_mm", "track (mm)", False, ranked=False),
    Metric("saturation_time", "sat (s)", False, ranked=False, digits=3),
    Metric("contact_time", "contact (s)", False, digits=2),
    Metric("peak_penetration_mm", "pen (mm)", False),
    Metric("protective_breaks", "floor (s)", False, digits=2),
    Metric("person_intrusion_time", "intrusion (s)", False, digits=2),
    Metric("time_to_goal", "t goal (s)", False, ranked=False, digits=2),
    Metric("plan_time", "plan (ms)", False, ranked=False, unit="ms"),
    Metric("solve_time_p50", "solve p50 (ms)", False, ranked=False, unit="ms"),
    Metric("solve_time_p99", "solve p99 (ms)", False, ranked=False, unit="ms"),
    Metric("deadline_misses", "misses", False, ranked=False, digits=0, unit="total"),
    Metric("replans", "replans", True, ranked=False, digits=0),
)
BY_NAME = {m.name: m for m in METRICS}

#: Human segments (skeleton joint pairs), spheres per segment, and radius (m) of the sphere model.
HUMAN_SEGMENTS = ((0, 1), (1, 2), (2, 3), (0, 4), (4, 5), (4, 6), (4, 7), (7, 8), (8, 9), (9, 10))
HUMAN_SPHERES = (20, 20, 10, 20, 10, 20, 20, 20, 20, 10)
HUMAN_RADII = tuple(0.20 if pair == (4, 5) else 0.10 for pair in HUMAN_SEGMENTS)
ROBOT_SPHERES, ROBOT_RADIUS = 20, 0.15
DST_THRESHOLD_M = 0.20
VIS_THRESHOLD_RAD = np.deg2rad(80.0)
MIN_SAMPLES = 200
#: The arm counts as at its goal within this of it on every joint (rad).
GOAL_TOLERANCE = 1e-3
HUMAN_HZ = 100.0


def _segment_distances(p, u, q, v):
    """Distances between the segments from ``p`` along ``u`` (..., P, 3) and from ``q`` along
    ``v`` (..., Q, 3), every pair: (..., P, Q) (the closest points clamped to both segments, as in
    Ericson's Real-Time Collision Detection, 5.1.9)."""
    d1, d2 = u[..., :, None, :], v[..., None, :, :]
    r = p[..., :, None, :] - q[..., None, :, :]
    a, e = (d1 * d1).sum(-1), (d2 * d2).sum(-1)
    b, c, f = (d1 * d2).sum(-1), (d1 * r).sum(-1), (d2 * r).sum(-1)
    tiny = 1e-18
    with np.errstate(divide="ignore", invalid="ignore"):
        denominator = a * e - b * b
        s = np.where(denominator > tiny, np.clip((b * f - c * e) / denominator, 0.0, 1.0), 0.0)
        t = np.where(e > tiny, (b * s + f) / e, 0.0)
        # Past an end of the second segment: clamp there and find the first's closest point again.
        s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
        s = np.where(a > tiny, s, 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(r + s[..., None] * d1 - t[..., None] * d2, axis=-1)


#: Where the sphere centres of each human segment sit along it, padded with the last to the most
#: spheres of a segment; and those of every robot segment.
_HUMAN_FRACTIONS = np.array([np.minimum(np.arange(max(HUMAN_SPHERES)), n - 1) / n for n in HUMAN_SPHERES])
_ROBOT_FRACTIONS = np.arange(ROBOT_SPHERES) / ROBOT_SPHERES


def separation(human, robot_points):
    """Separation distance of the sphere models per sample: human skeletons (K, 11, 3) and robot
    body points (K, 7, 3) -> (K,); negative when spheres overlap.

    Every sphere centre lies on its segment, within a spacing of any point of it: two segments'
    spheres are no closer than the segments, and the closest are within both spacings of that.
    Only the segment pairs that these bounds cannot rule out are measured sphere by sphere (the
    closed loop checks a few dozen samples 20 times a second).
    """
    human, robot_points = np.asarray(human, dtype=float), np.asarray(robot_points, dtype=float)
    robot_pairs = tuple((i, i + 1) for i in range(robot_points.shape[1] - 1))
    radii = np.asarray(HUMAN_RADII)
    (ha, hb), (ra, rb) = (np.array(pairs).T for pairs in (HUMAN_SEGMENTS, robot_pairs))
    h0, hd = human[:, ha], human[:, hb] - human[:, ha]
    r0, rd = robot_points[:, ra], robot_points[:, rb] - robot_points[:, ra]
    lower = _segment_distances(h0, hd, r0, rd) - radii[:, None]
    spacing = (np.linalg.norm(hd, axis=-1) / np.asarray(HUMAN_SPHERES))[:, :, None] + (np.linalg.norm(rd, axis=-1) / ROBOT_SPHERES)[:, None, :]
    upper = (lower + spacing).min(axis=(1, 2))
    k, i, j = np.nonzero(lower <= upper[:, None, None])
    # Centres from the human segment's start, so that the squared distances by products (a
    # matrix product per pair, six times faster than the differences of every pair) lose nothing.
    hc = _HUMAN_FRACTIONS[i, :, None] * hd[k, i, None]
    rc = r0[k, j, None] - h0[k, i, None] + _ROBOT_FRACTIONS[:, None] * rd[k, j, None]
    squared = (hc * hc).sum(-1)[:, :, None] + (rc * rc).sum(-1)[:, None, :] - 2 * np.matmul(hc, rc.transpose(0, 2, 1))
    best = np.full(len(human), np.inf)
    np.minimum.at(best, k, np.sqrt(np.maximum(squared.min(axis=(1, 2)), 0.0)) - radii[i])
    return best - ROBOT_RADIUS


def pad_human(frames, n=MIN_SAMPLES):
    """Ground-truth skeletons after the observation, padded with the last to at least ``n``."""
    frames = np.asarray(frames, dtype=float)
    if len(frames) >= n:
        return frames
    return np.concatenate([frames, np.repeat(frames[-1:], n - len(frames), axis=0)])


def robot_timeline(trajectory, n_samples):
    """Joint values of a :class:`~comoto.Trajectory` at every human sample from its start."""
    return trajectory(trajectory.times[0] + np.arange(n_samples) / HUMAN_HZ)


def body_points(robot, points, q):
    """Robot body points (len(q), P, 3) and end effector (len(q), 3) for configurations q."""
    located = robot.points(q, list(points) + [(robot.tip_link, np.zeros(3))])
    return located[:, :-1], located[:, -1]


def angles(target, head, ee):
    """Angle between the gaze (head to target) and the direction from the head to the end effector,
    per row of ``head`` and ``ee`` (K, 3): the visibility cost's own (the core's)."""
    return _core.gaze_angles(tuple(np.asarray(target, dtype=float)), np.asarray(head, dtype=float), np.asarray(ee, dtype=float))


def settling_time(times, positions, goal, tolerance=GOAL_TOLERANCE):
    """From when on ``positions`` (at ``times``) stay within ``tolerance`` of ``goal`` on every
    joint, or ``None`` if they are not there at the end."""
    away = np.flatnonzero(np.abs(np.asarray(positions) - goal).max(axis=1) > tolerance)
    if len(away) == 0:
        return float(times[0])
    return float(times[away[-1] + 1]) if away[-1] + 1 < len(times) else None


def trajectory_metrics(robot, points, q, human, target, head_index=5):
    """Dst (%), Vis (%), the minimum separation (m) and the separation over time of the robot at
    joint values ``q`` (K, dof) against ground-truth skeletons ``human`` (K, 11, 3), both at 100 Hz."""
    body, ee = body_points(robot, points, q)
    d = separation(human, body)
    visible = angles(target, human[:, head_index], ee) < VIS_THRESHOLD_RAD
    return {"dst": 100.0 * np.mean(d > DST_THRESHOLD_M), "vis": 100.0 * np.mean(visible), "min_sep": float(d.min())}, d


def nominal_deviation(ee, ee_nominal):
    """Sum over waypoints of the end-effector distance to the nominal (m); its squared form is
    the core's nominal cost."""
    return float(np.linalg.norm(np.asarray(ee) - np.asarray(ee_nominal), axis=1).sum())


#: The protective separation (m) a closed loop keeps (:class:`comoto.RecedingHorizon`), measured
#: for every approach.
PROTECTIVE_DISTANCE_M = 0.05


def protective_breaks(robot, points, q, human, separations, commanded=None, floor=PROTECTIVE_DISTANCE_M):
    """Seconds under the protective ``floor`` caused by the robot's own motion, and seconds under
    it with the robot not to blame (the person came closer to an arm that did not close in), for
    executed joint values ``q`` and skeletons ``human`` at 100 Hz with their ``separations``. A
    sample under the floor is the robot's doing when its command moved the arm toward the person:
    the arm held where it was commanded a sample before would have been further from the person.
    ``commanded`` (joint values at 100 Hz, ``q`` by default) is what the arm was told to do: an
    executed arm also moves by its tracking error and where the person pushes it, and a held arm
    pushed back to its place is not moving on its own."""
    commanded = q if commanded is None else np.asarray(commanded)
    below = np.flatnonzero(np.asarray(separations)[1:] < floor) + 1
    if len(below) == 0:
        return 0.0, 0.0
    now = separation(human[below], body_points(robot, points, commanded[below])[0])
    held = separation(human[below], body_points(robot, points, commanded[below - 1])[0])
    robot_fault = now < held - 1e-9
    return float(robot_fault.sum()) / HUMAN_HZ, float((~robot_fault).sum()) / HUMAN_HZ
