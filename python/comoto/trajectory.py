"""The one representation of a joint motion: positions, velocities and accelerations over time from
one time parameterization, the cubic Hermite spline through the waypoints."""

import csv
import json
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ._validation import as_float_array, as_rate_limits
from .errors import InputError


class Trajectory:
    """A joint motion through waypoints.

    The motion is the cubic Hermite spline through the waypoints' positions and velocities: the
    interpolation a ROS joint trajectory controller performs between points that give both. By
    default the velocities are the central differences of the positions, at rest at the first and
    the last waypoint (a Catmull-Rom spline): the motion whose position, velocity and acceleration
    limits the planner keeps between waypoints too. Velocity is continuous; acceleration may jump
    at a waypoint. Before the first time the motion holds the first waypoint, after the last it
    holds the last, at rest.

    Parameters
    ----------
    times : (n,) array
        Strictly increasing times of the waypoints (s).
    positions : (n, dof) array
        Joint values at those times.
    joint_names : sequence of str, optional
    velocities : (n, dof) array, optional
        Joint velocities at the waypoints; central differences, zero at both ends, by default.
    """

    def __init__(self, times, positions, joint_names=None, velocities=None):
        self.times = as_float_array(times, "times", shape=(None,))
        if len(self.times) < 2 or np.any(self.times[1:] <= self.times[:-1]):
            raise InputError("times: expected at least two strictly increasing values")
        self.positions = as_float_array(positions, "positions", shape=(len(self.times), None))
        dof = self.positions.shape[1]
        if joint_names is None:
            joint_names = [f"joint_{j}" for j in range(dof)]
        if isinstance(joint_names, str) or len(joint_names) != dof or not all(isinstance(n, str) for n in joint_names):
            raise InputError(f"joint_names: expected {dof} strings, got {joint_names!r}")
        self.joint_names = tuple(joint_names)
        if velocities is None:
            velocities = np.zeros_like(self.positions)
            velocities[1:-1] = (self.positions[2:] - self.positions[:-2]) / (self.times[2:] - self.times[:-2])[:, None]
        velocities = as_float_array(velocities, "velocities", shape=self.positions.shape)
        self._spline = CubicHermiteSpline(self.times, self.positions, velocities, axis=0)
        self.velocities = self._spline(self.times, 1)
        self.accelerations = self._spline(self.times, 2)

    @classmethod
    def from_array(cls, positions, dt, joint_names=None, start_time=0.0):
        """The spline through waypoints ``dt`` seconds apart from ``start_time``."""
        positions = as_float_array(positions, "positions", shape=(None, None))
        return cls(start_time + dt * np.arange(len(positions)), positions, joint_names)

    def to_array(self):
        """The waypoints, ``(n, dof)``."""
        return self.positions.copy()

    # -- export ------------------------------------------------------------------------------

    def to_joint_trajectory(self):
        """The motion as a dict in the layout of ROS ``trajectory_msgs/JointTrajectory``:
        ``joint_names`` and ``points``, each with ``positions``, ``velocities``, ``accelerations``
        and ``time_from_start`` (``{"sec", "nanosec"}`` from the first waypoint). A joint
        trajectory controller interpolates these points with the same cubic Hermite spline (the
        accelerations, which may jump at a point, are each point's from the segment after it)."""
        points = []
        for t, q, v, a in zip(self.times - self.times[0], self.positions, self.velocities, self.accelerations):
            nanoseconds = int(round(t * 1e9))
            points.append({"positions": q.tolist(), "velocities": v.tolist(), "accelerations": a.tolist(),
                           "time_from_start": {"sec": nanoseconds // 10**9, "nanosec": nanoseconds % 10**9}})
        return {"joint_names": list(self.joint_names), "points": points}

    def to_json(self, path):
        """Write :meth:`to_joint_trajectory` to ``path``, with the start time."""
        Path(path).write_text(json.dumps({"start_time": float(self.times[0]), **self.to_joint_trajectory()}))

    @classmethod
    def from_json(cls, path):
        """Read a trajectory written by :meth:`to_json` (or any JointTrajectory-layout JSON with
        positions and velocities)."""
        try:
            data = json.loads(Path(path).read_text())
            points = data["points"]
            times = [p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points]
            positions, velocities = [p["positions"] for p in points], [p["velocities"] for p in points]
            names = data["joint_names"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise InputError(f"'{path}': not a joint trajectory JSON ({type(error).__name__}: {error})") from None
        return cls(data.get("start_time", 0.0) + np.asarray(times), positions, names, velocities=velocities)

    def to_csv(self, path):
        """Write one row per waypoint: ``time``, then every joint's position, velocity and
        acceleration (``<joint>``, ``<joint>_velocity``, ``<joint>_acceleration``)."""
        with open(path, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["time", *self.joint_names, *(f"{n}_velocity" for n in self.joint_names), *(f"{n}_acceleration" for n in self.joint_names)])
            for row in np.column_stack([self.times, self.positions, self.velocities, self.accelerations]):
                writer.writerow([repr(float(v)) for v in row])

    @property
    def dof(self):
        return self.positions.shape[1]

    @property
    def duration(self):
        return float(self.times[-1] - self.times[0])

    def __len__(self):
        return len(self.times)

    def __repr__(self):
        return f"Trajectory({len(self)} waypoints, {self.dof} joints, {self.times[0]:g} to {self.times[-1]:g} s)"

    def __call__(self, t, derivative=0):
        """Positions (``derivative=0``), velocities (1) or accelerations (2) at times ``t``,
        ``(len(t), dof)`` (or ``(dof,)`` for a scalar ``t``)."""
        t = np.asarray(t, dtype=float)
        values = self._spline(np.clip(t, self.times[0], self.times[-1]), derivative)
        if derivative == 0:
            return np.where((t < self.times[0])[..., None], self.positions[0], np.where((t > self.times[-1])[..., None], self.positions[-1], values))
        inside = (t >= self.times[0]) & (t <= self.times[-1])
        return np.where(inside[..., None], values, 0.0)

    def state(self, t):
        """Positions, velocities and accelerations at one time ``t``: a fast path for control
        loops (at rest outside the motion's times)."""
        if t < self.times[0] or t > self.times[-1]:
            q = self.positions[0 if t < self.times[0] else -1]
            return q, np.zeros_like(q), np.zeros_like(q)
        i = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.times) - 2)
        c3, c2, c1, c0 = self._spline.c[:, i]
        s = t - self.times[i]
        return ((c3 * s + c2) * s + c1) * s + c0, (3 * c3 * s + 2 * c2) * s + c1, 6 * c3 * s + 2 * c2

    def sample(self, rate):
        """Times, positions, velocities and accelerations at ``rate`` Hz over the motion."""
        if not (np.isfinite(rate) and rate > 0):
            raise InputError(f"rate: expected a positive number of Hz, got {rate!r}")
        t = self.times[0] + np.arange(int(np.floor(self.duration * rate + 1e-9)) + 1) / rate
        return t, self(t), self(t, 1), self(t, 2)

    def extremes(self, derivative=0):
        """The exact minimum and maximum of each joint's position, velocity or acceleration over
        the motion, with the times they occur: ``(min, t_min, max, t_max)``, each ``(dof,)``."""
        poly = self._spline.derivative(derivative) if derivative else self._spline
        c = poly.c  # (order, segments, dof), polynomial in the time since each segment's start
        h = np.diff(self.times)[:, None]
        candidates = [np.zeros_like(c[0]), np.broadcast_to(h, c[0].shape)]
        if c.shape[0] >= 3:
            # Stationary points: roots of the derivative, a quadratic or a line.
            dc = c[:-1] * np.arange(c.shape[0] - 1, 0, -1)[:, None, None]
            a, b, k = (dc[-3] if len(dc) >= 3 else np.zeros_like(dc[-1])), dc[-2], dc[-1]
            with np.errstate(divide="ignore", invalid="ignore"):
                disc = np.sqrt(np.maximum(b * b - 4 * a * k, 0.0))
                roots = [(-b + disc) / (2 * a), (-b - disc) / (2 * a), -k / b]
            for r, ok in zip(roots, (a != 0, a != 0, (a == 0) & (b != 0))):
                candidates.append(np.where(ok & np.isfinite(r), np.clip(r, 0.0, h), 0.0))
        s = np.stack(candidates)  # (candidates, segments, dof)
        values = sum(c[i] * s ** (c.shape[0] - 1 - i) for i in range(c.shape[0]))
        times = self.times[:-1][None, :, None] + s
        flat_values, flat_times = values.reshape(-1, self.dof), times.reshape(-1, self.dof)
        lo, hi = flat_values.argmin(axis=0), flat_values.argmax(axis=0)
        joints = np.arange(self.dof)
        return flat_values[lo, joints], flat_times[lo, joints], flat_values[hi, joints], flat_times[hi, joints]

    def peak_ratio(self, limits, derivative=1):
        """Per joint, the peak of ``|velocity|`` (or ``|acceleration|`` with ``derivative=2``)
        over the motion divided by ``limits`` (dof,)."""
        limits = as_rate_limits(limits, "limits", self.dof)
        lo, _, hi, _ = self.extremes(derivative)
        return np.maximum(np.abs(lo), np.abs(hi)) / limits

    def check_limits(self, lower=None, upper=None, velocity=None, acceleration=None, rtol=1e-6, atol=1e-9):
        """Raise :class:`InputError` naming the joint and the time where the motion leaves the
        position limits (by more than ``atol``) or exceeds a rate limit (by more than ``rtol``)."""
        lo, t_lo, hi, t_hi = self.extremes(0)
        checks = []
        if lower is not None:
            checks.append(("position", lo < as_float_array(lower, "lower", shape=(self.dof,)) - atol, lo, t_lo, lower))
        if upper is not None:
            checks.append(("position", hi > as_float_array(upper, "upper", shape=(self.dof,)) + atol, hi, t_hi, upper))
        for name, limit, derivative in (("velocity", velocity, 1), ("acceleration", acceleration, 2)):
            if limit is not None:
                limit = as_rate_limits(limit, f"{name}_limits", self.dof)
                vlo, tvlo, vhi, tvhi = self.extremes(derivative)
                peak_at_max = np.abs(vhi) >= np.abs(vlo)
                peak, when = np.where(peak_at_max, vhi, vlo), np.where(peak_at_max, tvhi, tvlo)
                checks.append((name, np.abs(peak) > limit * (1 + rtol), peak, when, limit))
        for quantity, broken, value, when, limit in checks:
            if np.any(broken):
                j = int(np.argmax(broken))
                raise InputError(f"trajectory: joint '{self.joint_names[j]}' {quantity} {value[j]:.6g} breaks its limit "
                                 f"{np.asarray(limit)[j]:.6g} at t = {when[j]:.3f} s")
