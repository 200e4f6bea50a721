"""The four baselines of the paper on the CoMOTO problem (ALGORITHMS.md section 6)."""

import numpy as np
from scipy.interpolate import CubicSpline

from .metrics import HUMAN_HZ, WAYPOINT_S, body_points, separation
from .planner import Weights
from .prediction import HumanPrediction

#: Speed-Adjusted (Lasota et al.): stop below d_stop, full speed above d_slow (m).
D_STOP, D_SLOW, GAMMA = 0.06, 0.15, 0.5
BETA = 1.0 / np.sqrt(D_SLOW - D_STOP)
#: Legible: legibility plus lambda times the end-effector path length plus joint velocity.
LEGIBLE_WEIGHTS = Weights(distance=None, visibility=None, legibility=1.0, nominal=None, smoothness=None, path_length=0.2, joint_velocity=1.0)


def speed_fraction(d):
    """Speed-Adjusted's fraction of full speed at separation ``d``."""
    return float(np.clip(BETA * max(d - D_STOP, 0.0) ** GAMMA, 0.0, 1.0)) if d < D_SLOW else 1.0


def speed_adjusted(robot, points, nominal, human, min_frames=200):
    """Follow the nominal path, slowing with the measured separation from the ground-truth person
    ``human`` (K, 11, 3) at 100 Hz; the robot may never finish. Returns the waypoints the metrics
    see (one per 0.1 s) and whether the goal was reached."""
    nominal = np.asarray(nominal, dtype=float)
    last = len(nominal) - 1
    path = CubicSpline(np.arange(len(nominal)), nominal, axis=0)
    per_frame = 1.0 / (HUMAN_HZ * WAYPOINT_S)
    s, record = 0.0, []
    for k in range(100 * len(human)):
        q = path(min(s, last))
        record.append(q)
        if s >= last:
            break
        frame = human[min(k, len(human) - 1)][None]
        v = speed_fraction(float(separation(frame, body_points(robot, points, q[None])[0])[0]))
        if k >= len(human) - 1 and v == 0.0:
            break  # the person has stopped in the way for good
        s += per_frame * v
    record = np.array(record)
    if len(record) < min_frames:
        record = np.concatenate([record, np.repeat(record[-1:], min_frames - len(record), axis=0)])
    step = int(round(HUMAN_HZ * WAYPOINT_S))
    return record[: len(nominal) * step : step], bool(s >= last)


def frozen(prediction):
    """The person held at the first predicted sample (the last observation) for every timestep:
    what Dist+Vis plans against."""
    n = prediction.n_timesteps
    return HumanPrediction(prediction.times, np.repeat(prediction.means[:1], n, axis=0),
                           np.repeat(prediction.covariances[:1], n, axis=0), prediction.joint_names)


#: Dist+Vis (Mainprice et al.) with the CoMOTO authors' weights: distance 20, visibility 1.5 (the
#: plain gaze angle: plan with ``visibility_scale="none"``), smoothing (accelerations) 10 and an
#: end-effector path-length regularizer 1, on CoMOTO's own distance and visibility terms over
#: every joint of the frozen skeleton (ALGORITHMS.md 6.4).
DIST_VIS_WEIGHTS = Weights(distance=20.0, visibility=1.5, legibility=None, nominal=None, smoothness=10.0, path_length=1.0, joint_velocity=None)
