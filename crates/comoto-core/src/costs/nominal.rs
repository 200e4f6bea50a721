//! Closeness to the nominal trajectory: the sum over waypoints of the squared distance between the
//! end effector and the nominal's. Gauss-Newton on the 3-vector residual (exact to first order).

use nalgebra::Vector3;

use super::{ConvexModel, Cost};
use crate::trajectory::TrajectoryState;

/// The nominal cost.
#[derive(Debug, Clone)]
pub struct Nominal {
    ee_nominal: Vec<Vector3<f64>>,
}

impl Nominal {
    /// The cost against the nominal end-effector positions, one per waypoint (base frame).
    pub fn new(ee_nominal: Vec<Vector3<f64>>) -> Self {
        Self { ee_nominal }
    }
}

impl Cost for Nominal {
    fn name(&self) -> &'static str {
        "nominal"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        state.waypoints.iter().zip(&self.ee_nominal).map(|(w, e)| (w.ee - e).norm_squared()).sum()
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        for (t, (w, e)) in state.waypoints.iter().zip(&self.ee_nominal).enumerate() {
            model.add_residual3(weight, t, &(w.ee - e), &w.ee_jacobian);
        }
    }
}
