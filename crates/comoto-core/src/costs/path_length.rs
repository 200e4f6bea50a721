//! End-effector path length: the sum of the lengths of the segments between consecutive waypoints.
//! Each segment's end points are linearized and its length kept exact as a second-order cone.

use super::{ConvexModel, Cost, Norm};
use crate::trajectory::TrajectoryState;

/// `sum_t || e(t+1) - e(t) ||`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PathLength;

impl Cost for PathLength {
    fn name(&self) -> &'static str {
        "path_length"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        state.waypoints.windows(2).map(|w| (w[1].ee - w[0].ee).norm()).sum()
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let dof = state.dof();
        for (t, w) in state.waypoints.windows(2).enumerate() {
            let columns = |sign: f64, jacobian: &nalgebra::Matrix3xX<f64>, t: usize| {
                jacobian.column_iter().enumerate().map(move |(j, c)| (t * dof + j, c * sign)).collect::<Vec<_>>()
            };
            let mut entries = columns(-1.0, &w[0].ee_jacobian, t);
            entries.extend(columns(1.0, &w[1].ee_jacobian, t + 1));
            model.add_norm(Norm { weight, constant: w[1].ee - w[0].ee, entries });
        }
    }
}
