//! The motion a plan stands for between its waypoints: the cubic Hermite spline through them with
//! central-difference knot velocities, starting at the robot's velocity (at rest by default) and
//! at rest at the goal (a Catmull-Rom spline; what a ROS joint trajectory controller executes from
//! positions and velocities).
//!
//! A segment from waypoint `k` to `k + 1` is a cubic Bezier curve in time; its position, velocity
//! and acceleration each stay within the convex hull of their control points. The optimizer bounds
//! those control points, which are linear in the waypoints, so that limits hold for the whole
//! continuous motion, not only at the waypoints. Velocity bounds of this kind are exact for a
//! segment of constant speed and conservative otherwise. Velocities are continuous; accelerations
//! may jump at a waypoint. The knot velocities are local (each from its two neighbours), which
//! keeps the optimizer's subproblems as sparse as the waypoints' own couplings: a twice
//! differentiable spline ties every knot velocity to every waypoint, and its subproblems took
//! twice as long to solve.

use crate::problem::Limits;

/// A quantity of one segment as a linear form in `(q_k, q_{k+1}, v_k, v_{k+1})`.
pub type SegmentForm = [f64; 4];

/// The inner position control points of a segment `dt` long.
pub fn position_controls(dt: f64) -> [SegmentForm; 2] {
    [[1.0, 0.0, dt / 3.0, 0.0], [0.0, 1.0, 0.0, -dt / 3.0]]
}

/// The middle velocity control point of a segment (the outer two are the knot velocities).
pub fn velocity_control(dt: f64) -> SegmentForm {
    [-3.0 / dt, 3.0 / dt, -1.0, -1.0]
}

/// The acceleration at both ends of a segment (it is linear in between).
pub fn acceleration_ends(dt: f64) -> [SegmentForm; 2] {
    let (a, b) = (6.0 / (dt * dt), 2.0 / dt);
    [[-a, a, -2.0 * b, -b], [a, -a, b, 2.0 * b]]
}

/// The velocity of knot `t` of joint `j` as a form in the waypoints (trajectory indices of an
/// `n x dof` trajectory) plus a constant: the central difference at inner knots,
/// `start_velocity[j]` at the first (the robot's velocity as the motion begins), at rest at the
/// last.
pub fn knot_velocity(dof: usize, n: usize, dt: f64, start_velocity: &[f64], t: usize, j: usize) -> (impl Iterator<Item = (usize, f64)>, f64) {
    let inner = (t > 0 && t + 1 < n).then(|| [((t + 1) * dof + j, 0.5 / dt), ((t - 1) * dof + j, -0.5 / dt)]);
    (inner.into_iter().flatten(), if t == 0 { start_velocity[j] } else { 0.0 })
}

/// The knot velocities of the spline through `x` (`n x dof`, row-major).
pub fn knot_velocities(x: &[f64], dof: usize, dt: f64, start_velocity: &[f64]) -> Vec<f64> {
    let n = x.len() / dof;
    (0..x.len())
        .map(|i| {
            let (form, constant) = knot_velocity(dof, n, dt, start_velocity, i / dof, i % dof);
            constant + form.map(|(k, c)| c * x[k]).sum::<f64>()
        })
        .collect()
}

/// Which limit a motion breaks first, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    /// Joint index.
    pub joint: usize,
    /// Time from the start (s).
    pub time_s: f64,
    /// `"position"`, `"velocity"` or `"acceleration"`.
    pub quantity: &'static str,
    /// The value reached.
    pub value: f64,
    /// The limit it breaks.
    pub limit: f64,
}

impl LimitViolation {
    /// What was broken, where and when, naming the joint of `robot`.
    pub fn describe(&self, robot: &crate::Robot) -> String {
        let joint = &robot.joints()[self.joint].name;
        format!("joint '{joint}' {} {:.9} beyond {} at {:.4} s", self.quantity, self.value, self.limit, self.time_s)
    }
}

/// The cubic of joint `j` on segment `k`: `q = c0 + c1 s + c2 s^2 + c3 s^3` for `s` in `[0, 1]`
/// across the segment, from the waypoints `x` and knot velocities `v`.
fn segment(x: &[f64], v: &[f64], dof: usize, dt: f64, k: usize, j: usize) -> [f64; 4] {
    let (a, b) = (k * dof + j, (k + 1) * dof + j);
    let delta = x[b] - x[a];
    [x[a], dt * v[a], 3.0 * delta - 2.0 * dt * v[a] - dt * v[b], -2.0 * delta + dt * v[a] + dt * v[b]]
}

/// Positions and velocities of the spline through `x` at `times` (s from the first waypoint; held
/// at rest at the goal after the last), each `len(times) x dof` row-major: a plan moved on by the
/// time elapsed, to warm-start the next.
pub fn sample(x: &[f64], dof: usize, dt: f64, start_velocity: &[f64], times: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let v = knot_velocities(x, dof, dt, start_velocity);
    let n = x.len() / dof;
    let (mut positions, mut velocities) = (Vec::with_capacity(times.len() * dof), Vec::with_capacity(times.len() * dof));
    for &t in times {
        if t >= (n - 1) as f64 * dt {
            positions.extend_from_slice(&x[(n - 1) * dof..]);
            velocities.extend(std::iter::repeat_n(0.0, dof));
            continue;
        }
        let u = t.max(0.0) / dt;
        let k = (u.floor() as usize).min(n - 2);
        let s = u - k as f64;
        for j in 0..dof {
            let [c0, c1, c2, c3] = segment(x, &v, dof, dt, k, j);
            positions.push(c0 + s * (c1 + s * (c2 + s * c3)));
            velocities.push((c1 + s * (2.0 * c2 + s * 3.0 * c3)) / dt);
        }
    }
    (positions, velocities)
}

/// Position limits hold to this (rad or m).
pub const POSITION_TOLERANCE: f64 = 1e-9;
/// Velocity and acceleration limits hold to this fraction.
pub const RATE_TOLERANCE: f64 = 1e-6;

/// The first limit of `limits` that the spline through `x` (starting at `start_velocity`) breaks
/// anywhere along its segments, found at the exact extrema of each cubic.
pub fn limit_violation(x: &[f64], dof: usize, dt: f64, start_velocity: &[f64], limits: &Limits) -> Option<LimitViolation> {
    let v = knot_velocities(x, dof, dt, start_velocity);
    let n = x.len() / dof;
    for k in 0..n - 1 {
        for j in 0..dof {
            let [c0, c1, c2, c3] = segment(x, &v, dof, dt, k, j);
            let position = |s: f64| c0 + s * (c1 + s * (c2 + s * c3));
            let velocity = |s: f64| (c1 + s * (2.0 * c2 + s * 3.0 * c3)) / dt;
            let acceleration = |s: f64| (2.0 * c2 + 6.0 * c3 * s) / (dt * dt);
            let at = |s: f64, quantity, value, limit| Some(LimitViolation { joint: j, time_s: (k as f64 + s) * dt, quantity, value, limit });
            let inner = |s: f64| s > 0.0 && s < 1.0;
            let mut stationary = quadratic_roots(3.0 * c3, 2.0 * c2, c1);
            stationary.retain(|s| inner(*s));
            for s in stationary.into_iter().chain([0.0, 1.0]) {
                let q = position(s);
                if q > limits.upper[j] + POSITION_TOLERANCE {
                    return at(s, "position", q, limits.upper[j]);
                }
                if q < limits.lower[j] - POSITION_TOLERANCE {
                    return at(s, "position", q, limits.lower[j]);
                }
            }
            if let Some(vmax) = &limits.velocity {
                let vertex = if c3 != 0.0 { -c2 / (3.0 * c3) } else { 0.0 };
                for s in [0.0, 1.0, vertex].into_iter().filter(|s| (0.0..=1.0).contains(s)) {
                    if velocity(s).abs() > vmax[j] * (1.0 + RATE_TOLERANCE) {
                        return at(s, "velocity", velocity(s), vmax[j]);
                    }
                }
            }
            if let Some(amax) = &limits.acceleration {
                for s in [0.0, 1.0] {
                    if acceleration(s).abs() > amax[j] * (1.0 + RATE_TOLERANCE) {
                        return at(s, "acceleration", acceleration(s), amax[j]);
                    }
                }
            }
        }
    }
    None
}

/// The real roots of `a s^2 + b s + c`.
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a.abs() < 1e-300 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let discriminant = b * b - 4.0 * a * c;
    if discriminant < 0.0 {
        return Vec::new();
    }
    // The form without cancellation.
    let q = -0.5 * (b + b.signum() * discriminant.sqrt());
    if q == 0.0 { vec![0.0] } else { vec![q / a, c / q] }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sampling goes through the waypoints with the knot velocities, its velocity is the
    /// derivative of its position, and it holds the goal after the end.
    #[test]
    fn samples_follow_the_spline() {
        let (dof, dt, start_velocity) = (2, 0.1, [0.4, -0.2]);
        let x: Vec<f64> = (0..12).map(|k| ((k * 7 % 5) as f64 * 0.3).sin()).collect();
        let knots: Vec<f64> = (0..6).map(|k| k as f64 * dt).collect();
        let (q, v) = sample(&x, dof, dt, &start_velocity, &knots);
        assert!(q.iter().zip(&x).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!(v.iter().zip(knot_velocities(&x, dof, dt, &start_velocity)).all(|(a, b)| (a - b).abs() < 1e-12));
        let h = 1e-6;
        for t in [0.013, 0.17, 0.33, 0.4999] {
            let (q0, _) = sample(&x, dof, dt, &start_velocity, &[t - h]);
            let (q1, _) = sample(&x, dof, dt, &start_velocity, &[t + h]);
            let (_, v) = sample(&x, dof, dt, &start_velocity, &[t]);
            for j in 0..dof {
                assert!((v[j] - (q1[j] - q0[j]) / (2.0 * h)).abs() < 1e-6, "t = {t}, joint {j}");
            }
        }
        let (q, v) = sample(&x, dof, dt, &start_velocity, &[0.9]);
        assert_eq!((q.as_slice(), v.as_slice()), (&x[10..], [0.0, 0.0].as_slice()));
    }

    /// The control points bound the segment they belong to, sampled densely, and the end
    /// accelerations are its second derivative there.
    #[test]
    fn control_points_bound_the_motion() {
        let (dof, dt) = (2, 0.1);
        let x: Vec<f64> = (0..12).map(|k| ((k * 7 % 5) as f64 * 0.3).sin()).collect();
        let v = knot_velocities(&x, dof, dt, &[0.0; 2]);
        let dot = |f: SegmentForm, s: [f64; 4]| f.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
        for k in 0..x.len() / dof - 1 {
            for j in 0..dof {
                let seg = [x[k * dof + j], x[(k + 1) * dof + j], v[k * dof + j], v[(k + 1) * dof + j]];
                // Hermite basis on tau in [0, 1].
                let q = |s: f64| {
                    let (h00, h10, h01, h11) = (2.0 * s.powi(3) - 3.0 * s * s + 1.0, s.powi(3) - 2.0 * s * s + s, -2.0 * s.powi(3) + 3.0 * s * s, s.powi(3) - s * s);
                    h00 * seg[0] + h10 * dt * seg[2] + h01 * seg[1] + h11 * dt * seg[3]
                };
                let [p1, p2] = position_controls(dt).map(|f| dot(f, seg));
                let mid = dot(velocity_control(dt), seg);
                let (lo, hi) = (seg[0].min(seg[1]).min(p1).min(p2), seg[0].max(seg[1]).max(p1).max(p2));
                let (vlo, vhi) = (seg[2].min(seg[3]).min(mid), seg[2].max(seg[3]).max(mid));
                let e = 1e-6;
                for i in 0..=100 {
                    let s = i as f64 / 100.0;
                    assert!(q(s) >= lo - 1e-12 && q(s) <= hi + 1e-12);
                    let speed = (q((s + e).min(1.0)) - q((s - e).max(0.0))) / (((s + e).min(1.0) - (s - e).max(0.0)) * dt);
                    assert!(speed >= vlo - 1e-4 && speed <= vhi + 1e-4, "{speed} outside [{vlo}, {vhi}]");
                }
                let [a0, a1] = acceleration_ends(dt).map(|f| dot(f, seg));
                let second = |s: f64| (q(s + e) - 2.0 * q(s) + q(s - e)) / (e * e * dt * dt);
                assert!((second(e) - a0).abs() < 1e-2 * (1.0 + a0.abs()) && (second(1.0 - e) - a1).abs() < 1e-2 * (1.0 + a1.abs()));
            }
        }
        // Central differences inside, at rest at both ends.
        assert_eq!(v[0], 0.0);
        assert!((v[dof] - (x[2 * dof] - x[0]) / (2.0 * dt)).abs() < 1e-12);
    }

    proptest::proptest! {
        /// What lets the optimizer bound the control points alone: every knot is the midpoint of
        /// the position controls on either side, and no inner knot is faster than the fastest
        /// middle velocity control or the start velocity.
        #[test]
        fn control_points_bound_the_knots(wiggle in proptest::collection::vec(-1.0..1.0_f64, 8..40), drift in -1.0..1.0_f64, rough in 0.0..1.0_f64,
                                          v0 in -1.0..1.0_f64, dt in 0.01..0.2_f64) {
            // Segments at a common speed plus a wiggle, from smooth to rough.
            let x: Vec<f64> = std::iter::once(0.0).chain(wiggle.iter().scan(0.0, |q, w| { *q += (drift + rough * w) * dt; Some(*q) })).collect();
            let (dof, n) = (1, x.len());
            let v = knot_velocities(&x, dof, dt, &[v0]);
            let seg = |k: usize| [x[k], x[k + 1], v[k], v[k + 1]];
            let dot = |f: SegmentForm, s: [f64; 4]| f.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
            let [after, before] = position_controls(dt);
            let middle: Vec<f64> = (0..n - 1).map(|k| dot(velocity_control(dt), seg(k))).collect();
            let fastest = middle.iter().fold(v0.abs(), |a, m| a.max(m.abs()));
            for k in 1..n - 1 {
                proptest::prop_assert!((x[k] - 0.5 * (dot(before, seg(k - 1)) + dot(after, seg(k)))).abs() < 1e-9);
                // The mean of its neighbours and the middle controls on either side, hence no faster
                // than the fastest of those (a maximum principle, with the ends fixed).
                let mean = 0.25 * (v[k - 1] + v[k + 1] + middle[k - 1] + middle[k]);
                proptest::prop_assert!((v[k] - mean).abs() < 1e-9 * (1.0 + fastest), "knot {} at {} against {}", k, v[k], mean);
                proptest::prop_assert!(v[k].abs() <= fastest * (1.0 + 1e-12) + 1e-12, "knot {} at {} against {}", k, v[k], fastest);
            }
        }
    }

    #[test]
    fn quadratic_roots_are_roots() {
        for (a, b, c) in [(1.0, -3.0, 2.0), (2.0, 1e8, 1.0), (0.0, 2.0, -1.0)] {
            for s in quadratic_roots(a, b, c) {
                assert!((a * s * s + b * s + c).abs() < 1e-9 * (1.0 + b.abs() * s.abs()), "{a} {b} {c}: {s}");
            }
        }
        assert!(quadratic_roots(1.0, 0.0, 1.0).is_empty());
    }
}
