//! A predicted person: for each waypoint and body joint, a mean position (m) and a 3x3 covariance
//! (m^2), in the robot's base frame.

use nalgebra::{Matrix3, Vector3};

use crate::{Error, Result};

/// The 11 body joints of the CoMOTO skeleton, in order.
pub const SKELETON_JOINTS: [&str; 11] = [
    "right_shoulder", "right_elbow", "right_wrist", "right_palm", "neck", "head", "torso",
    "left_shoulder", "left_elbow", "left_wrist", "left_palm",
];

/// A validated human motion prediction: means, covariances and their inverses, indexed
/// `[t * n_joints + i]`.
#[derive(Debug, Clone)]
pub struct HumanPrediction {
    n_timesteps: usize,
    joint_names: Vec<String>,
    means: Vec<Vector3<f64>>,
    covariances: Vec<Matrix3<f64>>,
    precisions: Vec<Matrix3<f64>>,
}

impl HumanPrediction {
    /// Checks shapes, finiteness, symmetry and positive definiteness. `means` and `covariances`
    /// hold `n_timesteps * joint_names.len()` entries, time-major.
    pub fn new(n_timesteps: usize, joint_names: Vec<String>, means: Vec<Vector3<f64>>, covariances: Vec<Matrix3<f64>>) -> Result<Self> {
        let n = n_timesteps * joint_names.len();
        if n == 0 {
            return Err(Error::argument("human", "needs at least one timestep and one joint"));
        }
        if means.len() != n || covariances.len() != n {
            return Err(Error::argument("human", format!("expected {n} means and covariances, got {} and {}", means.len(), covariances.len())));
        }
        let at = |k: usize| format!("timestep {}, joint '{}'", k / joint_names.len(), joint_names[k % joint_names.len()]);
        if let Some(k) = means.iter().position(|m| !m.iter().all(|v| v.is_finite())) {
            return Err(Error::argument("means", format!("not finite at {}", at(k))));
        }
        let mut precisions = Vec::with_capacity(n);
        for (k, c) in covariances.iter().enumerate() {
            if !c.iter().all(|v| v.is_finite()) {
                return Err(Error::argument("covariances", format!("not finite at {}", at(k))));
            }
            if (c - c.transpose()).abs().max() > 1e-9 * c.abs().max().max(1e-12) {
                return Err(Error::argument("covariances", format!("not symmetric at {}", at(k))));
            }
            let inverse = c.cholesky().map(|l| l.inverse()).ok_or_else(|| Error::argument("covariances", format!("not positive definite at {}", at(k))))?;
            precisions.push(inverse);
        }
        Ok(Self { n_timesteps, joint_names, means, covariances, precisions })
    }

    /// Number of timesteps.
    pub fn n_timesteps(&self) -> usize {
        self.n_timesteps
    }

    /// Number of body joints.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// The body joints' names.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// Mean position of joint `i` at timestep `t`.
    pub fn mean(&self, t: usize, i: usize) -> &Vector3<f64> {
        &self.means[t * self.n_joints() + i]
    }

    /// Covariance of joint `i` at timestep `t`.
    pub fn covariance(&self, t: usize, i: usize) -> &Matrix3<f64> {
        &self.covariances[t * self.n_joints() + i]
    }

    /// Inverse covariance of joint `i` at timestep `t`.
    pub fn precision(&self, t: usize, i: usize) -> &Matrix3<f64> {
        &self.precisions[t * self.n_joints() + i]
    }
}
