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

    /// The prediction at fractional timesteps `at` (each clamped to `0..=n_timesteps - 1`): means
    /// and covariances interpolated linearly between the timesteps on either side, which keeps
    /// the covariances positive definite.
    pub fn interpolated(&self, at: &[f64]) -> Result<Self> {
        let last = self.n_timesteps - 1;
        let (mut means, mut covariances) = (Vec::new(), Vec::new());
        for &u in at {
            let u = u.clamp(0.0, last as f64);
            let k = (u.floor() as usize).min(last.saturating_sub(1));
            let (s, next) = (u - k as f64, (k + 1).min(last));
            for i in 0..self.n_joints() {
                means.push(self.mean(k, i) * (1.0 - s) + self.mean(next, i) * s);
                covariances.push(self.covariance(k, i) * (1.0 - s) + self.covariance(next, i) * s);
            }
        }
        Self::new(at.len(), self.joint_names.clone(), means, covariances)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Means and covariances linear in time are interpolated exactly, and clamped at the ends.
    #[test]
    fn interpolation_between_timesteps_is_linear() {
        let names = vec!["a".to_string(), "b".to_string()];
        let mean = |t: f64, i: usize| Vector3::new(t, 2.0 * t - i as f64, 0.5);
        let covariance = |t: f64, i: usize| Matrix3::from_diagonal(&Vector3::new(1.0 + t, 2.0 + i as f64, 1.0 + 0.5 * t)) + Matrix3::repeat(0.1 * t);
        let grid: Vec<(f64, usize)> = (0..4).flat_map(|t| (0..2).map(move |i| (t as f64, i))).collect();
        let means = grid.iter().map(|&(t, i)| mean(t, i)).collect();
        let covariances = grid.iter().map(|&(t, i)| covariance(t, i)).collect();
        let prediction = HumanPrediction::new(4, names, means, covariances).unwrap();
        let at = [0.0, 0.25, 1.5, 2.9, 3.0, 7.0];
        let resampled = prediction.interpolated(&at).unwrap();
        assert_eq!(resampled.n_timesteps(), at.len());
        for (k, &u) in at.iter().enumerate() {
            let u = u.min(3.0);
            for i in 0..2 {
                assert!((resampled.mean(k, i) - mean(u, i)).norm() < 1e-12);
                assert!((resampled.covariance(k, i) - covariance(u, i)).norm() < 1e-12);
            }
        }
    }
}
