//! Visibility of the end effector: the sum over waypoints of the angle between the person's gaze
//! (head to the object they attend to) and the direction from the head to the end effector,
//! divided by the head's positional uncertainty. Linearized (it is neither convex nor a residual).

use nalgebra::Vector3;

use super::{ConvexModel, Cost, unit_and_norm};
use crate::human::HumanPrediction;
use crate::trajectory::TrajectoryState;
use crate::{Error, Result};

/// What the angle is divided by at each waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VisibilityScale {
    /// The norm of the diagonal of the head's covariance (the CoMOTO authors' code).
    DiagonalNorm,
    /// Nothing: the plain angle.
    None,
}

/// The visibility cost.
#[derive(Debug, Clone)]
pub struct Visibility {
    head: Vec<Vector3<f64>>,
    scale: Vec<f64>,
    target: Vector3<f64>,
}

impl Visibility {
    /// The cost for a person whose joint `"head"` looks at `target` (base frame).
    pub fn new(human: &HumanPrediction, target: Vector3<f64>, scale: VisibilityScale) -> Result<Self> {
        let head = human.joint_index("head").ok_or_else(|| Error::argument("human", "visibility needs a joint named 'head'"))?;
        let n = human.n_timesteps();
        Ok(Self {
            head: (0..n).map(|t| *human.mean(t, head)).collect(),
            scale: (0..n)
                .map(|t| match scale {
                    VisibilityScale::DiagonalNorm => human.covariance(t, head).diagonal().norm(),
                    VisibilityScale::None => 1.0,
                })
                .collect(),
            target,
        })
    }

    /// The angle at waypoint `t` and its gradient with respect to the end effector's position.
    fn angle(&self, t: usize, ee: &Vector3<f64>) -> (f64, Vector3<f64>) {
        gaze_angle(&self.target, &self.head[t], ee)
    }
}

/// The angle (rad) between the gaze from `head` to `target` and the direction from `head` to
/// `ee`, and its gradient with respect to `ee`; the cost's and the Vis metric's one definition.
pub fn gaze_angle(target: &Vector3<f64>, head: &Vector3<f64>, ee: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let (u, _) = unit_and_norm(&(target - head));
    let (v, length) = unit_and_norm(&(ee - head));
    let cos = u.dot(&v).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let sin = angle.sin();
    if sin < 1e-12 || length == 0.0 {
        return (angle, Vector3::zeros());
    }
    (angle, -(u - v * cos) / (length * sin))
}

impl Cost for Visibility {
    fn name(&self) -> &'static str {
        "visibility"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        state.waypoints.iter().enumerate().map(|(t, w)| self.angle(t, &w.ee).0 / self.scale[t]).sum()
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        for (t, w) in state.waypoints.iter().enumerate() {
            let (angle, gradient) = self.angle(t, &w.ee);
            model.constant += weight * angle / self.scale[t];
            model.add_linear(weight / self.scale[t], t, (w.ee_jacobian.transpose() * gradient).iter().copied());
        }
    }
}
