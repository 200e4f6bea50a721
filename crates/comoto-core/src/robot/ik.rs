//! Inverse kinematics: Levenberg-Marquardt on the analytic Jacobians, within the position limits,
//! with seeded random restarts when a descent stalls.

use nalgebra::{Isometry3, Matrix6, Matrix6xX, Point3, Vector6};

use super::Robot;
use crate::{Error, Result};

/// Settings of [`Robot::ik`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSettings {
    /// Converged when the position error is below this (m)...
    pub position_tolerance: f64,
    /// ...and the orientation error below this (rad).
    pub orientation_tolerance: f64,
    /// Iterations per descent.
    pub max_iter: usize,
    /// Descents from random configurations after the first one, from `q0`, stalls.
    pub restarts: usize,
    /// Seed of the restarts' configurations.
    pub seed: u64,
    /// Weight of the orientation error (rad) against the position error (m) in the least-squares
    /// fit: what a pose out of reach gives up first.
    pub orientation_weight: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self { position_tolerance: 1e-10, orientation_tolerance: 1e-10, max_iter: 200, restarts: 20, seed: 0, orientation_weight: 1.0 }
    }
}

/// The outcome of [`Robot::ik`]: the best configuration found and how far its link is from the
/// target.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// The configuration, within the position limits.
    pub q: Vec<f64>,
    /// Both errors are within the tolerances.
    pub converged: bool,
    /// Distance from the link's origin to the target's (m).
    pub position_error: f64,
    /// Angle between the link's orientation and the target's (rad).
    pub orientation_error: f64,
    /// Iterations over all descents.
    pub iterations: usize,
}

/// SplitMix64: a few lines of a well-known generator, so that restarts repeat for a seed.
struct SplitMix(u64);

impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    }
}

impl Robot {
    /// A configuration within the position limits that puts `link`'s frame at `target`
    /// (`T_base_link`), starting from `q0`. An unreachable target is not an error: the result
    /// says it did not converge and how far the best configuration is.
    pub fn ik(&self, target: &Isometry3<f64>, q0: &[f64], link: usize, settings: &IkSettings) -> Result<IkResult> {
        self.check_configuration("q0", q0)?;
        if link >= self.links.len() {
            return Err(Error::argument("link", format!("index {link} out of range")));
        }
        if !(target.translation.vector.iter().all(|v| v.is_finite()) && target.rotation.coords.iter().all(|v| v.is_finite())) {
            return Err(Error::argument("pose", "must be finite"));
        }
        let tolerances = [
            ("position_tolerance", settings.position_tolerance),
            ("orientation_tolerance", settings.orientation_tolerance),
            ("orientation_weight", settings.orientation_weight),
        ];
        if let Some((name, v)) = tolerances.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(Error::argument(*name, format!("must be finite and positive, got {v}")));
        }
        let clamp = |q: &mut [f64]| q.iter_mut().zip(&self.joints).for_each(|(v, j)| *v = v.clamp(j.lower, j.upper));
        let mut rng = SplitMix(settings.seed);
        let mut start = q0.to_vec();
        clamp(&mut start);
        let mut best: Option<IkResult> = None;
        let mut iterations = 0;
        for _ in 0..=settings.restarts {
            let found = self.descend(target, start, link, settings, &mut iterations, &clamp);
            let misfit = |r: &IkResult| r.position_error.powi(2) + (settings.orientation_weight * r.orientation_error).powi(2);
            let better = best.as_ref().is_none_or(|b| misfit(&found) < misfit(b));
            if better {
                best = Some(found);
            }
            if best.as_ref().is_some_and(|b| b.converged) {
                break;
            }
            start = self.joints.iter().map(|j| {
                // Continuous joints have no finite range: one turn is enough.
                let (lower, upper) = (j.lower.max(-std::f64::consts::PI), j.upper.min(std::f64::consts::PI));
                lower + rng.uniform() * (upper - lower)
            }).collect();
        }
        let mut best = best.expect("one descent at least");
        best.iterations = iterations;
        Ok(best)
    }

    /// One Levenberg-Marquardt descent from `q`: the damping falls after a step that reduces the
    /// error and rises after one that does not, and the descent stops when it can no longer move.
    fn descend(&self, target: &Isometry3<f64>, mut q: Vec<f64>, link: usize, settings: &IkSettings, iterations: &mut usize, clamp: &dyn Fn(&mut [f64])) -> IkResult {
        let mut frames = vec![Isometry3::identity(); self.links.len()];
        let mut jacobian = Matrix6xX::zeros(self.dof());
        let error = |frames: &mut [Isometry3<f64>], q: &[f64]| {
            self.fk_into(q, frames);
            let current = &frames[link];
            let position = target.translation.vector - current.translation.vector;
            let orientation = (target.rotation * current.rotation.inverse()).scaled_axis() * settings.orientation_weight;
            Vector6::new(position.x, position.y, position.z, orientation.x, orientation.y, orientation.z)
        };
        let mut e = error(&mut frames, &q);
        let mut damping = 1e-3;
        let converged = |e: &Vector6<f64>| {
            e.fixed_rows::<3>(0).norm() < settings.position_tolerance && e.fixed_rows::<3>(3).norm() < settings.orientation_tolerance * settings.orientation_weight
        };
        for _ in 0..settings.max_iter {
            if converged(&e) || damping > 1e6 {
                break;
            }
            *iterations += 1;
            self.jacobian_into(&frames, link, &Point3::origin(), &mut jacobian);
            for r in 3..6 {
                jacobian.row_mut(r).scale_mut(settings.orientation_weight);
            }
            // A joint at a limit that the step would push further is held: its column leaves
            // the Jacobian, and the step is solved again for the others.
            let mut next = q.clone();
            let mut solved = false;
            for _ in 0..=self.dof() {
                let jjt: Matrix6<f64> = &jacobian * jacobian.transpose();
                let Some(solve) = (jjt + Matrix6::identity() * damping).cholesky() else { break };
                let step = jacobian.transpose() * solve.solve(&e);
                let mut held = false;
                for (j, joint) in self.joints.iter().enumerate() {
                    let pushed = (q[j] >= joint.upper && step[j] > 0.0) || (q[j] <= joint.lower && step[j] < 0.0);
                    if pushed && jacobian.column(j).norm() > 0.0 {
                        jacobian.column_mut(j).fill(0.0);
                        held = true;
                    }
                }
                if !held {
                    next.iter_mut().zip(step.iter()).for_each(|(a, d)| *a += d);
                    solved = true;
                    break;
                }
            }
            if !solved {
                damping *= 10.0;
                continue;
            }
            clamp(&mut next);
            let mut next_frames = frames.clone();
            let next_e = error(&mut next_frames, &next);
            if next_e.norm() < e.norm() {
                (q, e, frames) = (next, next_e, next_frames);
                damping = (damping * 0.3).max(1e-12);
            } else {
                damping *= 10.0;
            }
        }
        IkResult {
            converged: converged(&e),
            position_error: e.fixed_rows::<3>(0).norm(),
            orientation_error: e.fixed_rows::<3>(3).norm() / settings.orientation_weight,
            q,
            iterations: 0,
        }
    }
}
