//! Joint-space regularity, exact convex quadratics: squared accelerations (smoothness) and squared
//! velocities (the nominal planner's cost), unscaled by the time step.

use super::{ConvexModel, Cost};
use crate::trajectory::TrajectoryState;

/// `sum_{t=1}^{T-2} || q_{t+1} - 2 q_t + q_{t-1} ||^2`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Smoothness;

/// `sum_{t=0}^{T-2} || q_{t+1} - q_t ||^2`.
#[derive(Debug, Clone, Copy, Default)]
pub struct JointVelocity;

/// The finite-difference stencil of each term: waypoint offsets and coefficients.
const ACCELERATION: [(usize, f64); 3] = [(0, 1.0), (1, -2.0), (2, 1.0)];
const VELOCITY: [(usize, f64); 2] = [(0, -1.0), (1, 1.0)];

/// The sum of the stencil's squared residuals over the trajectory.
fn stencil_value(state: &TrajectoryState, stencil: &[(usize, f64)]) -> f64 {
    let span = stencil.len() - 1;
    (0..state.n_timesteps().saturating_sub(span))
        .map(|t| (0..state.dof()).map(|j| stencil.iter().map(|&(o, c)| c * state.q(t + o)[j]).sum::<f64>().powi(2)).sum::<f64>())
        .sum()
}

fn stencil_convexify(state: &TrajectoryState, stencil: &[(usize, f64)], weight: f64, model: &mut ConvexModel) {
    let span = stencil.len() - 1;
    let mut residual = vec![0.0; state.dof()];
    for t in 0..state.n_timesteps().saturating_sub(span) {
        for (j, r) in residual.iter_mut().enumerate() {
            *r = stencil.iter().map(|&(o, c)| c * state.q(t + o)[j]).sum();
        }
        let combination: Vec<_> = stencil.iter().map(|&(o, c)| (t + o, c)).collect();
        model.add_waypoint_combination(weight, &combination, &residual);
    }
}

impl Cost for Smoothness {
    fn name(&self) -> &'static str {
        "smoothness"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        stencil_value(state, &ACCELERATION)
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        stencil_convexify(state, &ACCELERATION, weight, model);
    }
}

impl Cost for JointVelocity {
    fn name(&self) -> &'static str {
        "joint_velocity"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        stencil_value(state, &VELOCITY)
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        stencil_convexify(state, &VELOCITY, weight, model);
    }
}
