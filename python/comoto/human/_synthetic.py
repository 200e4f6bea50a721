"""A seeded generator of human right-arm motions with the statistics of the recorded reaches
(segment lengths 0.36 / 0.25 / 0.054 m, reaches of about 0.55 m that take about a second with a
minimum-jerk speed profile peaking near 1 m/s, between a short pause and the hand resting on the
table, 1.2 to 5.6 s in all with a median of 2.2 s, and a little tremor): the built-in default when
no recorded data is at hand. Coordinates follow the recorded data's motion-capture frame."""

import numpy as np

from ._motion import RATE_HZ, Motion

SEGMENTS_M = (0.364, 0.247, 0.054)
_SHOULDER = np.array([1.811, 1.308, 1.43])
_SHOULDER_SD = np.array([0.03, 0.07, 0.07])
_LEAN = np.array([-0.057, -0.29, -0.11])  # shoulder travel during a reach
_REACH_DIRECTION = np.array([-0.08, -0.54, -0.81])  # shoulder to palm at the end
_ELBOW_HINT = np.array([0.3, 0.3, -1.0])  # elbows point outwards and down


def _minimum_jerk(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _arm(shoulder, palm, lengths):
    """Elbow and wrist for shoulder and palm paths (n, 3): the wrist a hand's length from the
    palm towards the shoulder, the elbow by two-link inverse kinematics, bent outwards and down."""
    upper, fore, hand = lengths
    wrist = palm + hand * _unit(shoulder - palm)
    to_wrist = wrist - shoulder
    d = np.clip(np.linalg.norm(to_wrist, axis=1), 1e-6, upper + fore - 1e-4)
    axis = to_wrist / np.linalg.norm(to_wrist, axis=1, keepdims=True)
    wrist = shoulder + axis * d[:, None]
    cos = np.clip((upper**2 + d**2 - fore**2) / (2 * upper * d), -1, 1)
    bend = _ELBOW_HINT - (axis @ _ELBOW_HINT)[:, None] * axis
    bend = _unit(bend + 1e-9)
    elbow = shoulder + upper * (cos[:, None] * axis + np.sqrt(1 - cos**2)[:, None] * bend)
    return elbow, wrist


def _reach(rng, index):
    lengths = np.array(SEGMENTS_M) * rng.normal(1.0, 0.04, 3)
    shoulder0 = _SHOULDER + rng.normal(0, _SHOULDER_SD)
    shoulder1 = shoulder0 + _LEAN + rng.normal(0, [0.08, 0.05, 0.04])
    palm0 = shoulder0 + np.array([-0.13, -0.11, -0.59]) * (lengths.sum() / sum(SEGMENTS_M)) + rng.normal(0, 0.02, 3)
    direction = _unit(_REACH_DIRECTION + rng.normal(0, [0.3, 0.08, 0.06]))
    palm1 = shoulder1 + direction * lengths.sum() * rng.uniform(0.88, 0.97)
    total = float(np.clip(rng.lognormal(np.log(2.2), 0.33), 1.2, 5.6))
    move = float(np.clip(rng.lognormal(np.log(1.0), 0.2), 0.7, total - 0.3))
    idle = float(rng.uniform(0.0, min(0.4, total - move - 0.2)))
    n = int(round(total * RATE_HZ))
    t = np.arange(n) / RATE_HZ
    s = _minimum_jerk(np.clip((t - idle) / move, 0, 1))[:, None]
    lift = (0.06 * np.sin(np.pi * s))  # the hand rises a little on its way
    palm = palm0 + (palm1 - palm0) * s + lift * np.array([0.0, 0.0, 1.0])
    shoulder = shoulder0 + (shoulder1 - shoulder0) * s
    elbow, wrist = _arm(shoulder, palm, lengths)
    joints = np.stack([shoulder, elbow, wrist, palm], axis=1)
    # Tremor: a fraction of a millimetre of smoothed noise.
    noise = rng.normal(0, 3e-4, joints.shape)
    kernel = np.ones(7) / 7
    noise = np.apply_along_axis(lambda v: np.convolve(v, kernel, mode="same"), 0, noise)
    return Motion(f"synthetic-{index}", (joints + noise).reshape(n, 12), "reach")


def synthetic(n, kind="reach", seed=0):
    """``n`` generated motions: reaches, or ``kind="still"``: the final pose of a reach held for
    250 frames, drifting as a person holding it does (:meth:`Motion.still`). The same ``seed``
    gives the same motions."""
    if kind not in ("reach", "still"):
        raise ValueError(f"kind: expected 'reach' or 'still', got {kind!r}")
    if not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n: expected a non-negative integer, got {n!r}")
    rng = np.random.default_rng(seed)
    reaches = [_reach(rng, i) for i in range(n)]
    return reaches if kind == "reach" else [m.still() for m in reaches]
