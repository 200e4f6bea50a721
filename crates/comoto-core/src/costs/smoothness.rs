//! Joint-space regularity, exact convex quadratics: squared accelerations (smoothness) and squared
//! velocities (the nominal planner's cost), unscaled by the time step.
//!
//! A plan that starts while the robot moves (a receding horizon's) also pays for the
//! accelerations at its ends: the stencil there uses the waypoints beyond them that the spline's
//! end velocities imply, `q_{-1} = q_1 - 2 dt v_0` before the start and `q_T = q_{T-2}` after
//! the goal (where it is at rest). So a first step unlike the robot's motion, or arriving at full
//! speed, is not free.

use super::{ConvexModel, Cost};
use crate::trajectory::TrajectoryState;

/// An end term: the waypoints it combines, each with its coefficient, and its residuals.
type EndTerm = ([(usize, f64); 2], Vec<f64>);

/// `sum_{t=1}^{T-2} || q_{t+1} - 2 q_t + q_{t-1} ||^2`; with a start velocity `v_0`, plus
/// `|| 2 (q_1 - q_0 - dt v_0) ||^2 + || 2 (q_{T-2} - q_{T-1}) ||^2`.
#[derive(Debug, Clone, Default)]
pub struct Smoothness {
    /// `dt v_0`, the step the start velocity makes in one time step.
    start_step: Option<Vec<f64>>,
}

impl Smoothness {
    /// Smoothness of a plan whose robot moves at `velocity` as it starts, waypoints `dt` apart,
    /// counting the accelerations at both ends.
    pub fn with_start_velocity(velocity: &[f64], dt: f64) -> Self {
        Self { start_step: Some(velocity.iter().map(|v| v * dt).collect()) }
    }

    /// The end terms at `state`: each a combination of waypoints and its residuals.
    fn ends(&self, state: &TrajectoryState) -> Vec<EndTerm> {
        let (Some(step), n) = (self.start_step.as_ref(), state.n_timesteps()) else {
            return Vec::new();
        };
        if n < 2 {
            return Vec::new();
        }
        let dof = state.dof();
        let start = (0..dof).map(|j| 2.0 * (state.q(1)[j] - state.q(0)[j] - step[j])).collect();
        let end = (0..dof).map(|j| 2.0 * (state.q(n - 2)[j] - state.q(n - 1)[j])).collect();
        vec![([(0, -2.0), (1, 2.0)], start), ([(n - 2, 2.0), (n - 1, -2.0)], end)]
    }
}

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
        let ends: f64 = self.ends(state).iter().map(|(_, r)| r.iter().map(|v| v * v).sum::<f64>()).sum();
        stencil_value(state, &ACCELERATION) + ends
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        stencil_convexify(state, &ACCELERATION, weight, model);
        for (combination, residual) in self.ends(state) {
            model.add_waypoint_combination(weight, &combination, &residual);
        }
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
