//! Separation from the predicted person: the sum over waypoints, body joints `i` and robot points
//! `j` of the inverse Mahalanobis distance `1 / (d' S_i(t)^-1 d + eps)`, `d = mu_i(t) - p_j(t)`.
//!
//! Convexified by Gauss-Newton on the residual `r = (m + eps)^(-1/2)`, whose square is the term:
//! the model is convex and exact to first order.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use super::{ConvexModel, Cost};
use crate::human::HumanPrediction;
use crate::trajectory::TrajectoryState;

/// The distance cost.
#[derive(Debug, Clone)]
pub struct Distance {
    human: Arc<HumanPrediction>,
    epsilon: f64,
}

impl Distance {
    /// The cost against `human` (one timestep per waypoint), with `epsilon` (m^0, added to the
    /// squared Mahalanobis distance) keeping it finite where a robot point meets a joint's mean.
    pub fn new(human: Arc<HumanPrediction>, epsilon: f64) -> Self {
        Self { human, epsilon }
    }

    /// `(m + eps, S^-1 d)` for body joint `i` and robot point `j` at waypoint `t`.
    fn pair(&self, state: &TrajectoryState, t: usize, i: usize, j: usize) -> (f64, Vector3<f64>) {
        let d = self.human.mean(t, i) - state.waypoints[t].points[j];
        let pd = self.human.precision(t, i) * d;
        (d.dot(&pd) + self.epsilon, pd)
    }
}

impl Cost for Distance {
    fn name(&self) -> &'static str {
        "distance"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        let mut total = 0.0;
        for t in 0..state.n_timesteps() {
            for i in 0..self.human.n_joints() {
                for j in 0..state.waypoints[t].points.len() {
                    total += 1.0 / self.pair(state, t, i, j).0;
                }
            }
        }
        total
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        for t in 0..state.n_timesteps() {
            let waypoint = &state.waypoints[t];
            for (j, jacobian) in waypoint.point_jacobians.iter().enumerate() {
                // Summed over body joints in the point's coordinates first: one 3 x 3 model per
                // robot point instead of a rank-one update of the joint-space block per pair.
                let (mut value, mut g, mut h) = (0.0, Vector3::zeros(), Matrix3::zeros());
                for i in 0..self.human.n_joints() {
                    let (m, pd) = self.pair(state, t, i, j);
                    // With r = m^(-1/2): dr/dp = m^(-3/2) S^-1 d, and r^2 = 1/m.
                    let dr = pd * (m.sqrt() * m).recip();
                    value += m.recip();
                    g += dr * (2.0 * m.sqrt().recip());
                    h += dr * dr.transpose() * 2.0;
                }
                model.add_point_quadratic(weight, t, jacobian, value, &g, &h);
            }
        }
    }
}
