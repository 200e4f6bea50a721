//! Clearance from the predicted person: at every waypoint between the fixed start and goal, a
//! hinge `max(0, d + r_h + r_r - s)` on the distance `s` between each segment of the robot's body
//! points (a capsule of radius `r_r`) and each limb of the predicted skeleton's means (a capsule of
//! radius `r_h`). This is the separation metric's sphere model made continuous, so that the
//! protective distance `d` of a receding horizon is a constraint of its plans rather than a check
//! after them. The distance is linearized through the Jacobian of the robot segment's closest
//! point (its end points' Jacobians, weighted by where it lies). Pairs more than
//! [`ACTIVATION_M`](super::collision::ACTIVATION_M) beyond the margin are left out, as collisions.

use std::sync::Arc;

use nalgebra::Vector3;
use parry3d_f64::query::details::closest_points_segment_segment_with_locations_nD;

use super::collision::ACTIVATION_M;
use super::{ConvexModel, Cost, Hinge};
use crate::geometry::glam::to_glam_vector;
use crate::human::HumanPrediction;
use crate::trajectory::TrajectoryState;

/// A limb of the person's sphere model: two skeleton joints and its radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limb {
    /// Index of the first joint in the prediction.
    pub from: usize,
    /// Index of the second joint.
    pub to: usize,
    /// Radius (m).
    pub radius: f64,
}

/// The clearance constraint.
#[derive(Debug, Clone)]
pub struct Clearance {
    human: Arc<HumanPrediction>,
    limbs: Vec<Limb>,
    robot_radius: f64,
    distance: f64,
}

/// Where a robot segment and a limb come closest at one waypoint.
struct Closest {
    /// The robot segment's first body point, and the fraction of the way to the next.
    segment: usize,
    along: f64,
    /// The gap to close (positive when the pair is too close).
    violation: f64,
    /// Unit vector from the limb to the robot.
    normal: Vector3<f64>,
}

impl Clearance {
    /// The constraint keeping the capsules of radius `robot_radius` around the robot's body-point
    /// chain `distance` (m) from the limbs of `human`.
    pub fn new(human: Arc<HumanPrediction>, limbs: Vec<Limb>, robot_radius: f64, distance: f64) -> Self {
        Self { human, limbs, robot_radius, distance }
    }

    /// Calls `f(t, closest)` for each interior waypoint and each pair within reach of the margin.
    fn for_each_closest(&self, state: &TrajectoryState, mut f: impl FnMut(usize, &Closest)) {
        let n = state.n_timesteps();
        for t in 1..n.saturating_sub(1) {
            let points = &state.waypoints[t].points;
            for limb in &self.limbs {
                let (a, b) = (self.human.mean(t, limb.from), self.human.mean(t, limb.to));
                let margin = self.distance + limb.radius + self.robot_radius;
                for segment in 0..points.len().saturating_sub(1) {
                    let (p, q) = (&points[segment], &points[segment + 1]);
                    let (on_robot, on_limb) = closest_points_segment_segment_with_locations_nD(
                        (&to_glam_vector(p), &to_glam_vector(q)),
                        (&to_glam_vector(a), &to_glam_vector(b)),
                    );
                    let along = on_robot.barycentric_coordinates()[1];
                    let [wa, wb] = on_limb.barycentric_coordinates();
                    let gap = p + (q - p) * along - (a * wa + b * wb);
                    let s = gap.norm();
                    if s < margin + ACTIVATION_M {
                        let normal = if s > 0.0 { gap / s } else { Vector3::zeros() };
                        f(t, &Closest { segment, along, violation: margin - s, normal });
                    }
                }
            }
        }
    }
}

impl Cost for Clearance {
    fn name(&self) -> &'static str {
        "clearance"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        let mut total = 0.0;
        self.for_each_closest(state, |_, c| total += c.violation.max(0.0));
        total
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let dof = state.dof();
        self.for_each_closest(state, |t, c| {
            let jacobians = &state.waypoints[t].point_jacobians;
            // d s / d q = normal' ((1 - along) J_segment + along J_next); the hinge's argument
            // falls as s grows.
            let gradient = (jacobians[c.segment].transpose() * c.normal) * (1.0 - c.along) + (jacobians[c.segment + 1].transpose() * c.normal) * c.along;
            let entries = gradient.iter().enumerate().map(|(j, g)| (t * dof + j, -g)).collect();
            model.add_hinge(Hinge { weight, constant: c.violation, entries });
        });
    }
}
