//! Legibility (Dragan and Srinivasa): how early an observer can tell the robot's goal from its
//! end effector's motion. The cost is `1 - L`, `L` the time-weighted probability of the true goal,
//! weights `f(t) = T - t`. Linearized.

use nalgebra::Vector3;

use super::{ConvexModel, Cost, unit_and_norm};
use crate::trajectory::TrajectoryState;

/// Which form of legibility.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegibilityMode {
    /// Dragan's normalized form over the candidate goals, with path-length cost (so the path so far
    /// cancels): `P(G_R | e_t) = exp(|S - G_R| - |e_t - G_R|) / sum_G exp(|S - G| - |e_t - G|)`,
    /// `L = sum_{t=1}^{T-1} f(t) P(G_R | e_t) / sum f(t)`.
    Dragan,
    /// The CoMOTO authors' code: one goal, no normalization, the path so far kept:
    /// `P_i = exp(-sum_{k<i} |e_{k+1} - e_k| - |G - e_{i+1}| + |G - e_0|)`,
    /// `L = 1 - sum_{i=0}^{T-2} f_i P_i / sum f_i`. As written it can leave [0, 1].
    ComotoCode,
}

/// The legibility cost.
#[derive(Debug, Clone)]
pub struct Legibility {
    mode: LegibilityMode,
    goal: Vector3<f64>,
    others: Vec<Vector3<f64>>,
}

impl Legibility {
    /// The cost for the end effector's true goal `goal`, among `candidates` (base frame; a
    /// candidate within 1 micrometre of `goal` is the goal itself). `ComotoCode` uses no candidates.
    pub fn new(mode: LegibilityMode, goal: Vector3<f64>, candidates: &[Vector3<f64>]) -> Self {
        let others = candidates.iter().filter(|c| (*c - goal).norm() > 1e-6).copied().collect();
        Self { mode, goal, others }
    }

    /// `f(t) / sum f` for the waypoints the mode sums over.
    fn time_weights(&self, n: usize) -> Vec<(usize, f64)> {
        let range: Vec<usize> = match self.mode {
            LegibilityMode::Dragan => (1..n).collect(),
            LegibilityMode::ComotoCode => (0..n - 1).collect(),
        };
        let total: f64 = range.iter().map(|&t| (n - t) as f64).sum();
        range.into_iter().map(|t| (t, (n - t) as f64 / total)).collect()
    }

    /// Dragan: `P(G_R | e)` and its gradients with respect to `e` and to the start `S`.
    fn probability(&self, start: &Vector3<f64>, e: &Vector3<f64>) -> (f64, Vector3<f64>, Vector3<f64>) {
        // The score a_G = |S - G| - |e - G| of each goal, with its gradients in e and S.
        let score = |g: &Vector3<f64>| {
            let (u, d) = unit_and_norm(&(e - g));
            let (w, s) = unit_and_norm(&(start - g));
            (s - d, -u, w)
        };
        let (a_goal, de_goal, ds_goal) = score(&self.goal);
        let scores: Vec<_> = self.others.iter().map(score).collect();
        let top = scores.iter().map(|s| s.0).fold(a_goal, f64::max);
        let z_goal = (a_goal - top).exp();
        let z: f64 = z_goal + scores.iter().map(|s| (s.0 - top).exp()).sum::<f64>();
        let p = z_goal / z;
        // dP = P (d a_R - sum_G P_G d a_G)
        let (mut mean_de, mut mean_ds) = (de_goal * p, ds_goal * p);
        for (a, de, ds) in &scores {
            let pg = (a - top).exp() / z;
            mean_de += de * pg;
            mean_ds += ds * pg;
        }
        (p, (de_goal - mean_de) * p, (ds_goal - mean_ds) * p)
    }

    /// The value and its gradient with respect to every waypoint's end-effector position.
    fn value_and_gradient(&self, ee: &[Vector3<f64>]) -> (f64, Vec<Vector3<f64>>) {
        let n = ee.len();
        let mut gradient = vec![Vector3::zeros(); n];
        let weights = self.time_weights(n);
        match self.mode {
            LegibilityMode::Dragan => {
                let mut legibility = 0.0;
                for (t, f) in weights {
                    let (p, de, ds) = self.probability(&ee[0], &ee[t]);
                    legibility += f * p;
                    gradient[t] -= de * f;
                    gradient[0] -= ds * f;
                }
                (1.0 - legibility, gradient)
            }
            LegibilityMode::ComotoCode => {
                let segments: Vec<_> = ee.windows(2).map(|w| unit_and_norm(&(w[1] - w[0]))).collect();
                let (start_dir, start_to_goal) = unit_and_norm(&(self.goal - ee[0]));
                let (mut value, mut path) = (0.0, 0.0);
                let mut w_after = vec![0.0; n];
                for (i, f) in weights {
                    let (to_goal, remaining) = unit_and_norm(&(self.goal - ee[i + 1]));
                    let w = f * (-path - remaining + start_to_goal).exp();
                    value += w;
                    gradient[i + 1] += to_goal * w;
                    w_after[i] = w;
                    path += segments[i].1;
                }
                // Every P_i holds +|G - e_0|, and segment k is in the path of every i > k.
                gradient[0] -= start_dir * value;
                let mut after = 0.0;
                for k in (0..n - 1).rev() {
                    after += w_after.get(k + 1).copied().unwrap_or(0.0);
                    let u = segments[k].0;
                    gradient[k + 1] -= u * after;
                    gradient[k] += u * after;
                }
                (value, gradient)
            }
        }
    }
}

impl Cost for Legibility {
    fn name(&self) -> &'static str {
        "legibility"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        let ee: Vec<_> = state.waypoints.iter().map(|w| w.ee).collect();
        self.value_and_gradient(&ee).0
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let ee: Vec<_> = state.waypoints.iter().map(|w| w.ee).collect();
        let (value, gradient) = self.value_and_gradient(&ee);
        model.constant += weight * value;
        for (t, (w, g)) in state.waypoints.iter().zip(&gradient).enumerate() {
            model.add_linear(weight, t, (w.ee_jacobian.transpose() * g).iter().copied());
        }
    }
}
