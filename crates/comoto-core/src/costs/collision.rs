//! Collision with world obstacles: a hinge `max(0, d_safe - sd)` on the signed distance between
//! each robot link with collision geometry and each obstacle at its closest approach along each
//! segment of the trajectory. A segment is a waypoint and `substeps` evenly spaced configurations
//! after it (joint-space interpolation towards the next waypoint), so that a step cannot tunnel
//! through a thin obstacle; one hinge per pair and segment, as TrajOpt's swept-volume check, keeps
//! the convex subproblem small. The signed distance is linearized through the witness point's
//! Jacobian, split between the segment's two waypoints by the interpolation fraction. Pairs more
//! than [`ACTIVATION_M`] beyond the margin (by their bounding spheres, then exactly) are left out of
//! the model, as TrajOpt ignores contacts beyond its buffer.

use std::sync::Arc;

use nalgebra::Isometry3;

use super::{ConvexModel, Cost, Hinge};
use crate::geometry::Obstacle;
use crate::trajectory::TrajectoryState;
use crate::Robot;

/// How far beyond `d_safe` a pair must be for it to be left out of the convex model (m). The
/// model is rebuilt at every iteration, and a rejected step shrinks the trust region, so a pair that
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

/// The closest approach of one link-obstacle pair on one segment: at fraction `alpha` of the way
/// from waypoint `t` to the next.
struct Closest {
    alpha: f64,
    distance: f64,
    gradient: Vec<f64>,
}

impl Collision {
    /// The term for `obstacles` with safety margin `d_safe` (m) and `substeps` checks between
    /// consecutive waypoints.
    pub fn new(robot: Arc<Robot>, obstacles: Vec<Obstacle>, d_safe: f64, substeps: usize) -> Self {
        let links = (0..robot.links().len()).filter(|&l| !robot.links()[l].colliders.is_empty()).collect();
        Self { robot, obstacles, links, d_safe, substeps }
    }

    /// Calls `f(t, closest)` for every segment `t` and every link-obstacle pair that comes within
    /// `reach` of the margin on it; with `gradient`, the distance's joint gradient is filled in.
    fn for_each_closest(&self, state: &TrajectoryState, reach: f64, gradient: bool, mut f: impl FnMut(usize, &Closest)) {
        let (dof, n) = (state.dof(), state.n_timesteps());
        let mut frames = vec![Isometry3::identity(); self.robot.links().len()];
        let mut q = vec![0.0; dof];
        let mut closest: Vec<Option<Closest>> = (0..self.links.len() * self.obstacles.len()).map(|_| None).collect();
        for t in 0..n {
            closest.iter_mut().for_each(|c| *c = None);
            let substeps = if t + 1 < n { self.substeps } else { 0 };
            for s in 0..=substeps {
                let alpha = s as f64 / (self.substeps + 1) as f64;
                let frames: &[Isometry3<f64>] = if s == 0 {
                    &state.waypoints[t].frames
                } else {
                    let (a, b) = (state.q(t), state.q(t + 1));
                    for j in 0..dof {
                        q[j] = (1.0 - alpha) * a[j] + alpha * b[j];
                    }
                    self.robot.fk_into(&q, &mut frames);
                    &frames
                };
                for (k, (&link, obstacle)) in self.links.iter().flat_map(|l| self.obstacles.iter().map(move |o| (l, o))).enumerate() {
                    let bound = closest[k].as_ref().map_or(self.d_safe + reach, |c| c.distance);
                    if self.robot.distance_lower_bound(frames, link, obstacle).is_none_or(|lb| lb > bound) {
                        continue;
                    }
                    // A failed query (an unsupported shape pair) would already have failed at
                    // construction time for these convex shapes; treat it as no contact.
                    let Some(sd) = self.robot.signed_distance_into(frames, link, obstacle).ok().flatten().filter(|sd| sd.distance <= bound) else {
                        continue;
                    };
                    let c = closest[k].get_or_insert_with(|| Closest { alpha, distance: sd.distance, gradient: vec![0.0; if gradient { dof } else { 0 }] });
                    (c.alpha, c.distance) = (alpha, sd.distance);
                    if gradient {
                        self.robot.distance_gradient_into(frames, link, &sd, &mut c.gradient);
                    }
                }
            }
            for c in closest.iter().flatten() {
                f(t, c);
            }
        }
    }
}

impl Cost for Collision {
    fn name(&self) -> &'static str {
        "collision"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        let mut total = 0.0;
        self.for_each_closest(state, 0.0, false, |_, c| total += (self.d_safe - c.distance).max(0.0));
        total
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let (dof, n) = (state.dof(), state.n_timesteps());
        self.for_each_closest(state, ACTIVATION_M, true, |t, c| {
            let mut entries = Vec::with_capacity(2 * dof);
            for (t, share) in [(t, 1.0 - c.alpha), ((t + 1).min(n - 1), c.alpha)] {
                if share > 0.0 {
                    entries.extend(c.gradient.iter().enumerate().map(|(j, g)| (t * dof + j, -share * g)));
                }
            }
            model.add_hinge(Hinge { weight, constant: self.d_safe - c.distance, entries });
        });
    }
}
