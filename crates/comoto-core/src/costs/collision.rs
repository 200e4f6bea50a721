//! Collision with world obstacles: a hinge `max(0, d_safe - sd)` on the signed distance between
//! each robot link with collision geometry and each obstacle at its closest approach along each
//! segment of the trajectory. A segment is a waypoint and `substeps` evenly spaced configurations
//! after it (joint-space interpolation towards the next waypoint), so that a step cannot tunnel
//! through a thin obstacle; one hinge per pair and segment, as TrajOpt's swept-volume check, keeps
//! the convex subproblem small. The signed distance is linearized through the witness point's
//! Jacobian, split between the segment's two waypoints by the interpolation fraction. Pairs more
//! than [`ACTIVATION_M`] beyond the margin (by their bounding spheres, then exactly) are left out of
//! the model, as TrajOpt ignores contacts beyond its buffer.
//!
//! The closest approaches found to evaluate a trajectory are kept with its kinematics
//! ([`TrajectoryState`]), gradients and all, so that the model built at it once the optimizer
//! accepts it needs no distance query of its own.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::Isometry3;

use super::{ConvexModel, Cost, Hinge};
use crate::geometry::Obstacle;
use crate::trajectory::TrajectoryState;
use crate::Robot;

/// How far beyond `d_safe` a pair must be for it to be left out of the convex model (m). The
/// model is rebuilt at every iteration, and a rejected step shrinks the trust region, so a pair that
/// a step brings closer joins the model in time.
pub const ACTIVATION_M: f64 = 0.05;

/// How many times the spacing is halved around a segment's closest sample.
const REFINEMENTS: i32 = 3;

/// The collision term.
#[derive(Debug, Clone)]
pub struct Collision {
    /// Tells this term's approaches kept in a state from another's (a clone's are the same).
    id: u64,
    robot: Arc<Robot>,
    obstacles: Vec<Obstacle>,
    links: Vec<usize>,
    d_safe: f64,
    substeps: usize,
}

/// The closest approaches of one trajectory to the obstacles of one term: each segment with the
/// link-obstacle pairs that come within reach on it.
#[derive(Debug, Clone)]
pub(crate) struct Approaches {
    term: u64,
    closest: Vec<(usize, Closest)>,
}

/// The closest approach of one link-obstacle pair on one segment: at fraction `alpha` of the way
/// from waypoint `t` to the next.
#[derive(Debug, Clone)]
struct Closest {
    alpha: f64,
    distance: f64,
    gradient: Vec<f64>,
}

impl Collision {
    /// The term for `obstacles` with safety margin `d_safe` (m) and `substeps` checks between
    /// consecutive waypoints.
    pub fn new(robot: Arc<Robot>, obstacles: Vec<Obstacle>, d_safe: f64, substeps: usize) -> Self {
        static TERMS: AtomicU64 = AtomicU64::new(0);
        let links = (0..robot.links().len()).filter(|&l| !robot.links()[l].colliders.is_empty()).collect();
        Self { id: TERMS.fetch_add(1, Ordering::Relaxed), robot, obstacles, links, d_safe, substeps }
    }

    /// Calls `f` with the closest approaches of `state`, found once per state: pairs within
    /// [`ACTIVATION_M`] of the margin, with their distances' gradients.
    fn with_approaches<R>(&self, state: &TrajectoryState, f: impl FnOnce(&[(usize, Closest)]) -> R) -> R {
        let find = || {
            let mut closest = Vec::new();
            self.for_each_closest(state, ACTIVATION_M, |t, c| closest.push((t, c)));
            Approaches { term: self.id, closest }
        };
        match state.approaches.get_or_init(find) {
            kept if kept.term == self.id => f(&kept.closest),
            _ => f(&find().closest),
        }
    }

    /// Calls `f(t, closest)` for every segment `t` and every link-obstacle pair that comes within
    /// `reach` of the margin on it.
    fn for_each_closest(&self, state: &TrajectoryState, reach: f64, mut f: impl FnMut(usize, Closest)) {
        let n = state.n_timesteps();
        let mut frames = vec![Isometry3::identity(); self.robot.links().len()];
        let mut q = vec![0.0; state.dof()];
        let pairs: Vec<(usize, &Obstacle)> = self.links.iter().flat_map(|&l| self.obstacles.iter().map(move |o| (l, o))).collect();
        let mut closest: Vec<Option<Closest>> = pairs.iter().map(|_| None).collect();
        let spacing = 1.0 / (self.substeps + 1) as f64;
        for t in 0..n {
            closest.iter_mut().for_each(|c| *c = None);
            let substeps = if t + 1 < n { self.substeps } else { 0 };
            for s in 0..=substeps {
                let frames = self.frames_at(state, t, s as f64 * spacing, &mut q, &mut frames);
                for (k, &(link, obstacle)) in pairs.iter().enumerate() {
                    self.improve(frames, link, obstacle, self.d_safe + reach, s as f64 * spacing, &mut closest[k]);
                }
            }
            // The closest approach usually falls between samples: halve the spacing around it a
            // few times, so that the margin holds along the motion, not only at the samples.
            if substeps > 0 {
                for (k, &(link, obstacle)) in pairs.iter().enumerate() {
                    for level in 1..=REFINEMENTS {
                        let Some(centre) = closest[k].as_ref().map(|c| c.alpha) else { break };
                        let step = spacing / f64::from(1 << level);
                        for alpha in [centre - step, centre + step].into_iter().filter(|a| (0.0..1.0).contains(a)) {
                            let frames = self.frames_at(state, t, alpha, &mut q, &mut frames);
                            self.improve(frames, link, obstacle, f64::INFINITY, alpha, &mut closest[k]);
                        }
                    }
                }
            }
            for c in closest.iter_mut().filter_map(Option::take) {
                f(t, c);
            }
        }
    }

    /// The link frames at fraction `alpha` of the way from waypoint `t` to the next.
    fn frames_at<'a>(&self, state: &'a TrajectoryState, t: usize, alpha: f64, q: &mut [f64], buffer: &'a mut [Isometry3<f64>]) -> &'a [Isometry3<f64>] {
        if alpha == 0.0 {
            return &state.waypoints[t].frames;
        }
        for (j, (a, b)) in state.q(t).iter().zip(state.q(t + 1)).enumerate() {
            q[j] = (1.0 - alpha) * a + alpha * b;
        }
        self.robot.fk_into(q, buffer);
        buffer
    }

    /// Replaces `closest` by the pair's distance in `frames` and its gradient if it is closer, or,
    /// with no closest approach yet, within `ceiling`.
    fn improve(&self, frames: &[Isometry3<f64>], link: usize, obstacle: &Obstacle, ceiling: f64, alpha: f64, closest: &mut Option<Closest>) {
        let bound = closest.as_ref().map_or(ceiling, |c| c.distance);
        if self.robot.distance_lower_bound(frames, link, obstacle).is_none_or(|lb| lb > bound) {
            return;
        }
        // A failed query (an unsupported shape pair) would already have failed at construction
        // time for these convex shapes; treat it as no contact.
        let Some(sd) = self.robot.signed_distance_into(frames, link, obstacle).ok().flatten().filter(|sd| sd.distance <= bound) else {
            return;
        };
        let dof = self.robot.dof();
        let c = closest.get_or_insert_with(|| Closest { alpha, distance: sd.distance, gradient: vec![0.0; dof] });
        (c.alpha, c.distance) = (alpha, sd.distance);
        self.robot.distance_gradient_into(frames, link, &sd, &mut c.gradient);
    }
}

impl Cost for Collision {
    fn name(&self) -> &'static str {
        "collision"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        // Pairs just beyond the margin at every sample may still cross it between samples.
        self.with_approaches(state, |approaches| approaches.iter().map(|(_, c)| (self.d_safe - c.distance).max(0.0)).sum())
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        let (dof, n) = (state.dof(), state.n_timesteps());
        self.with_approaches(state, |approaches| {
            for &(t, ref c) in approaches {
                let mut entries = Vec::with_capacity(2 * dof);
                for (t, share) in [(t, 1.0 - c.alpha), ((t + 1).min(n - 1), c.alpha)] {
                    if share > 0.0 {
                        entries.extend(c.gradient.iter().enumerate().map(|(j, g)| (t * dof + j, -share * g)));
                    }
                }
                model.add_hinge(Hinge { weight, constant: self.d_safe - c.distance, entries });
            }
        });
    }
}
