//! Collision with world obstacles: a hinge `max(0, d_safe - sd)` on the signed distance between
//! each robot link with collision geometry and each obstacle, at every waypoint and at `substeps`
//! evenly spaced configurations between consecutive waypoints (joint-space interpolation), so that
//! a step cannot tunnel through a thin obstacle. The signed distance is linearized through the
//! witness point's Jacobian; between waypoints the linearization is split between the two
//! neighbours by the interpolation fraction. Pairs more than [`ACTIVATION_M`] beyond the margin
//! (by their bounding spheres, then exactly) are left out of the model (as TrajOpt ignores contacts beyond
//! its buffer), which keeps the convex subproblem small.

use std::sync::Arc;

use nalgebra::Isometry3;

use super::{ConvexModel, Cost, Hinge};
use crate::geometry::Obstacle;
use crate::trajectory::TrajectoryState;
use crate::Robot;

/// How far beyond `d_safe` a pair must be for it to be left out of the convex model (m). The
/// model is rebuilt at every iteration, and a rejected step shrinks the trust box, so a pair that
/// a step brings closer joins the model in time.
pub const ACTIVATION_M: f64 = 0.05;

/// The collision term.
#[derive(Debug, Clone)]
pub struct Collision {
    robot: Arc<Robot>,
    obstacles: Vec<Obstacle>,
    links: Vec<usize>,
    d_safe: f64,
    substeps: usize,
}

/// One place along the trajectory where distances are measured: between waypoints `t` and `t + 1`
/// at fraction `alpha`.
#[derive(Clone, Copy)]
struct Sample {
    t: usize,
    alpha: f64,
}

impl Collision {
    /// The term for `obstacles` with safety margin `d_safe` (m) and `substeps` checks between
    /// consecutive waypoints.
    pub fn new(robot: Arc<Robot>, obstacles: Vec<Obstacle>, d_safe: f64, substeps: usize) -> Self {
        let links = (0..robot.links().len()).filter(|&l| !robot.links()[l].colliders.is_empty()).collect();
        Self { robot, obstacles, links, d_safe, substeps }
    }

    fn samples(&self, n_timesteps: usize) -> impl Iterator<Item = Sample> + '_ {
        (0..n_timesteps).flat_map(move |t| {
            let between = if t + 1 < n_timesteps { self.substeps } else { 0 };
            (0..=between).map(move |s| Sample { t, alpha: s as f64 / (self.substeps + 1) as f64 })
        })
    }

    /// Calls `f(sample, link, frames, obstacle)` for every measurement.
    fn for_each(&self, state: &TrajectoryState, mut f: impl FnMut(Sample, usize, &[Isometry3<f64>], &Obstacle)) {
        let dof = state.dof();
        let mut frames = vec![Isometry3::identity(); self.robot.links().len()];
        let mut q = vec![0.0; dof];
        for sample in self.samples(state.n_timesteps()) {
            let frames: &[Isometry3<f64>] = if sample.alpha == 0.0 {
                &state.waypoints[sample.t].frames
            } else {
                let (a, b) = (state.q(sample.t), state.q(sample.t + 1));
                for j in 0..dof {
                    q[j] = (1.0 - sample.alpha) * a[j] + sample.alpha * b[j];
                }
                self.robot.fk_into(&q, &mut frames);
                &frames
            };
            for &link in &self.links {
                for obstacle in &self.obstacles {
                    f(sample, link, frames, obstacle);
                }
            }
        }
    }

    fn distance(&self, frames: &[Isometry3<f64>], link: usize, obstacle: &Obstacle) -> Option<crate::SignedDistance> {
        // A failed query (an unsupported shape pair) would already have failed at construction
        // time for these convex shapes; treat it as no contact rather than abort the solve.
        self.robot.signed_distance_into(frames, link, obstacle).ok().flatten()
    }
}

impl Cost for Collision {
    fn name(&self) -> &'static str {
        "collision"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        let mut total = 0.0;
        self.for_each(state, |_, link, frames, obstacle| {
            if self.robot.distance_lower_bound(frames, link, obstacle).is_some_and(|lb| lb >= self.d_safe) {
                return;
            }
            if let Some(sd) = self.distance(frames, link, obstacle) {
                total += (self.d_safe - sd.distance).max(0.0);
            }
        });
        total
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let dof = state.dof();
        let n = state.n_timesteps();
        let mut gradient = vec![0.0; dof];
        self.for_each(state, |sample, link, frames, obstacle| {
            if self.robot.distance_lower_bound(frames, link, obstacle).is_none_or(|bound| bound > self.d_safe + ACTIVATION_M) {
                return;
            }
            let Some(sd) = self.distance(frames, link, obstacle).filter(|sd| sd.distance <= self.d_safe + ACTIVATION_M) else { return };
            let constant = self.d_safe - sd.distance;
            self.robot.distance_gradient_into(frames, link, &sd, &mut gradient);
            let mut entries = Vec::with_capacity(2 * dof);
            for (t, share) in [(sample.t, 1.0 - sample.alpha), ((sample.t + 1).min(n - 1), sample.alpha)] {
                if share > 0.0 {
                    entries.extend(gradient.iter().enumerate().map(|(j, g)| (t * dof + j, -share * g)));
                }
            }
            model.add_hinge(Hinge { weight, constant, entries });
        });
    }
}
