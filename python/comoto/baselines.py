"""The four baselines of the paper on the CoMOTO problem (ALGORITHMS.md section 6)."""

import numpy as np

from .metrics import HUMAN_HZ, body_points, separation
from .planner import Weights
from .prediction import HumanPrediction
from .trajectory import Trajectory

#: Speed-Adjusted (Lasota et al.): stop below d_stop, full speed above d_slow (m).
D_STOP, D_SLOW, GAMMA = 0.06, 0.15, 0.5
#: Legible: legibility plus lambda times the end-effector path length plus joint velocity.
LEGIBLE_WEIGHTS = Weights(distance=None, visibility=None, legibility=1.0, nominal=None, smoothness=None, path_length=0.2, joint_velocity=1.0)


def speed_fraction(d, scale=1.0):
    """Speed-Adjusted's fraction of full speed at separation ``d``: 0 below the stop distance,
    ``((d - d_stop) / (d_slow - d_stop)) ** GAMMA`` up to the slow distance, 1 beyond; both
    distances ``scale`` times Lasota's (what ``comoto sweep`` varies)."""
    stop, slow = scale * D_STOP, scale * D_SLOW
    return float(np.clip(max(d - stop, 0.0) / (slow - stop), 0.0, 1.0) ** GAMMA)


def speed_adjusted(robot, points, nominal, human, cap_s=10.0, scale=1.0):
    """Follow the nominal :class:`~comoto.Trajectory`, slowing with the measured separation from
    the ground-truth person ``human`` (K, 11, 3) at 100 Hz (held at its last frame), for at most
    ``cap_s`` seconds, by :func:`speed_fraction` with the distances scaled by ``scale``; the robot
    may never finish. Returns the motion, sampled at 100 Hz, and whether it reached the goal."""
    end = nominal.times[-1]
    progress, times, positions, velocities = nominal.times[0], [], [], []
    for k in range(int(round(cap_s * HUMAN_HZ)) + 1):
        q = nominal(progress)
        frame = human[min(k, len(human) - 1)][None]
        v = speed_fraction(float(separation(frame, body_points(robot, points, q[None])[0])[0]), scale) if progress < end else 0.0
        times.append(k / HUMAN_HZ)
        positions.append(q)
        velocities.append(nominal(progress, 1) * v)
        if progress >= end:
            break
        progress = min(progress + v / HUMAN_HZ, end)
    motion = Trajectory(np.array(times), np.array(positions), nominal.joint_names, velocities=np.array(velocities))
    return motion, bool(progress >= end)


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
