//! The cost terms of the CoMOTO objective and of the baselines, one file each.
//!
//! Every cost states its value on a trajectory and its convex model around it (an exact
//! quadratic, a Gauss-Newton model of squared residuals, a linearization, hinges, or norms as
//! second-order cones), with analytic derivatives. The optimizer sees them only through [`Cost`].
//! Units: metres, radians; waypoint `t` runs over `0..n_timesteps`.

mod clearance;
mod collision;
mod distance;
mod legibility;
mod model;
mod nominal;
mod path_length;
mod smoothness;
mod visibility;

pub use clearance::{Clearance, Limb};
pub use collision::Collision;
pub(crate) use collision::Approaches;
pub use distance::Distance;
pub use legibility::{Legibility, LegibilityMode};
pub use model::{BANDWIDTH, ConvexModel, Hinge, Norm};
pub use nominal::Nominal;
pub use path_length::PathLength;
pub use smoothness::{JointVelocity, Smoothness};
pub use visibility::{Visibility, VisibilityScale, gaze_angle};

use crate::trajectory::TrajectoryState;

/// A term of the objective.
pub trait Cost: Send + Sync {
    /// The term's name, as reported in results (`"distance"`, `"smoothness"`, ...).
    fn name(&self) -> &'static str;

    /// The term's (unweighted) value on the trajectory.
    fn value(&self, state: &TrajectoryState) -> f64;

    /// Adds `weight` times the term's convex model around the trajectory to `model`; the model
    /// equals `weight * value` at a zero step, and its gradient there is the term's.
    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel);
}

/// `(unit vector, norm)` of `v`, with a zero direction for a zero vector.
fn unit_and_norm(v: &nalgebra::Vector3<f64>) -> (nalgebra::Vector3<f64>, f64) {
    let n = v.norm();
    if n > 0.0 { (v / n, n) } else { (nalgebra::Vector3::zeros(), 0.0) }
}
