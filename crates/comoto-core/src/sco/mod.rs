//! TrajOpt's sequential convex optimization (Schulman et al. 2014) with the settings of its
//! `OptimizeProblem`: an exact l1 merit with a growing penalty on constraint terms, a trust region
//! that shrinks on a poor step and grows on a good one, each convex step solved by Clarabel. The
//! trust region is proximal rather than TrajOpt's box (see the `qp` module): a few times faster,
//! with the same acceptance, shrink and expand rules.

mod band;
mod qp;

use std::time::{Duration, Instant};

use clarabel::solver::SolverStatus;

use crate::costs::ConvexModel;
use crate::problem::Problem;
use crate::spline;
use crate::trajectory::TrajectoryState;
use crate::{Error, Result};
use qp::{Qp, QpOutcome};

/// The penalty coefficient starts at no less than this share of the objective at the start.
/// TrajOpt's 20 is in its costs' units; CoMOTO's objective is about 1e4 at the authors' weights, so
/// its first penalty rounds left the constraints out of account: the steps went into an obstacle
/// that the nominal cleared and were brought out again at 100 and 1000 times the coefficient. On
/// the suite (`benches/suite.py`, the obstacle problems) the T = 20 p95 went from 27-34 to 22 ms
/// and the max from 49-55 to 36 ms, the T = 100 problem that ended with its constraint violated
/// converged, and the objectives stayed as near the tight-tolerance solves (97 % within 0.5 %,
/// against 96 %). The T = 100 obstacle problems took 70 subproblems against 62, that one's 19
/// among them. A share of 0.1 took the T = 20 quality to 91 %; 0.003 and 0.03 did no better.
const MIN_PENALTY_SHARE: f64 = 0.01;

/// Settings of the optimizer; the defaults are TrajOpt's.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoSettings {
    /// SQP iterations per penalty iteration.
    pub max_iter: usize,
    /// Penalty iterations (each multiplies the merit coefficient).
    pub max_merit_coeff_increases: usize,
    /// Initial trust size (rad): how far one step may move a joint, whatever the model's curvature
    /// along it (the `qp` module's proximal damping).
    pub trust_box_size: f64,
    /// Trust size factor after a rejected step.
    pub trust_shrink_ratio: f64,
    /// Trust size factor after an accepted step.
    pub trust_expand_ratio: f64,
    /// Converged when the trust size is smaller than this.
    pub min_trust_box_size: f64,
    /// Converged when the model promises less improvement than this, or an accepted step
    /// achieves less...
    pub min_approx_improve: f64,
    /// ...or less than this fraction of the merit.
    pub min_approx_improve_frac: f64,
    /// An accepted step that holds every constraint ends the solve when it improved the merit by
    /// less than this fraction of it; `min_approx_improve_frac` when `None`. Looser for a solve
    /// that starts near its optimum, where the next step would gain less still.
    pub accepted_improve_frac: Option<f64>,
    /// A step is accepted when the true improvement is at least this fraction of the model's.
    pub improve_ratio_threshold: f64,
    /// Initial penalty coefficient of constraint terms (at least a hundredth of the objective at
    /// the start).
    pub initial_merit_error_coeff: f64,
    /// Factor of the penalty coefficient between penalty iterations.
    pub merit_coeff_increase_ratio: f64,
    /// Constraint terms below this count as satisfied.
    pub constraint_tolerance: f64,
    /// Interior-point iterations allowed to Clarabel per subproblem.
    pub qp_max_iter: u32,
    /// Wall-clock seconds the solve may take: when they are up, it returns the last accepted
    /// iterate (which keeps the limits) as [`ScoStatus::DeadlineReached`]; a subproblem under way
    /// stops at Clarabel's next iteration. None by default.
    pub time_limit_s: Option<f64>,
}

impl Default for ScoSettings {
    fn default() -> Self {
        Self {
            max_iter: 40,
            max_merit_coeff_increases: 5,
            trust_box_size: 0.1,
            trust_shrink_ratio: 0.1,
            trust_expand_ratio: 1.5,
            min_trust_box_size: 1e-4,
            min_approx_improve: 1e-4,
            min_approx_improve_frac: 1e-3,
            accepted_improve_frac: None,
            improve_ratio_threshold: 0.2,
            initial_merit_error_coeff: 20.0,
            merit_coeff_increase_ratio: 10.0,
            constraint_tolerance: 1e-4,
            qp_max_iter: 100,
            time_limit_s: None,
        }
    }
}

impl ScoSettings {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if let Some(t) = self.time_limit_s.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(Error::argument("time_limit", format!("must be finite and positive, got {t}")));
        }
        let positive = [
            ("trust_box_size", self.trust_box_size),
            ("min_trust_box_size", self.min_trust_box_size),
            ("initial_merit_error_coeff", self.initial_merit_error_coeff),
            ("constraint_tolerance", self.constraint_tolerance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::argument(name, format!("must be finite and positive, got {v}")));
            }
        }
        let checks = [
            ("trust_shrink_ratio", self.trust_shrink_ratio > 0.0 && self.trust_shrink_ratio < 1.0),
            ("trust_expand_ratio", self.trust_expand_ratio >= 1.0),
            ("merit_coeff_increase_ratio", self.merit_coeff_increase_ratio > 1.0),
            ("improve_ratio_threshold", self.improve_ratio_threshold > 0.0 && self.improve_ratio_threshold < 1.0),
            ("min_approx_improve", self.min_approx_improve >= 0.0),
            ("min_approx_improve_frac", self.min_approx_improve_frac >= 0.0),
            ("accepted_improve_frac", self.accepted_improve_frac.is_none_or(|f| f >= 0.0)),
            ("max_iter", self.max_iter > 0),
            ("qp_max_iter", self.qp_max_iter > 0),
        ];
        match checks.iter().find(|(_, ok)| !ok) {
            Some((name, _)) => Err(Error::argument(*name, "out of range")),
            None => Ok(()),
        }
    }
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ScoStatus {
    /// The model promises no further improvement and every constraint holds.
    Converged,
    /// `max_iter` SQP iterations without convergence.
    IterationLimit,
    /// Converged, but a constraint term is still above tolerance after every penalty increase.
    ConstraintsViolated,
    /// Clarabel could not solve a subproblem; the best trajectory so far is returned.
    QpFailed(String),
    /// No motion from the start to the goal in the time given keeps the limits (and how long the
    /// shortest that does takes); the initial trajectory is returned.
    LimitsInfeasible(String),
    /// The result breaks a limit in force (which, where and by how much).
    LimitsViolated(String),
    /// The time limit came first; the last accepted iterate is returned.
    DeadlineReached,
    /// A term's value or model is not finite (which, and where): undefined for the data given. The
    /// last accepted iterate is returned.
    NonFinite(String),
}

impl ScoStatus {
    /// Converged with every constraint satisfied.
    pub fn is_success(&self) -> bool {
        *self == ScoStatus::Converged
    }
}

/// Wall-clock times of a solve (s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The whole solve.
    pub total_s: f64,
    /// Building the convex models.
    pub convexify_s: f64,
    /// The convex subproblems: guesses of their active rows, and Clarabel.
    pub qp_s: f64,
    /// Clarabel's part of them: building, updating and solving its problems.
    pub clarabel_s: f64,
    /// Evaluating candidate trajectories.
    pub evaluate_s: f64,
}

/// The outcome of a solve.
#[derive(Debug, Clone)]
pub struct ScoResult {
    /// The trajectory, `n_timesteps x dof` row-major.
    pub trajectory: Vec<f64>,
    /// The velocity at every waypoint of the spline through it (`spline::knot_velocities`).
    pub velocities: Vec<f64>,
    /// How the solve ended.
    pub status: ScoStatus,
    /// Accepted steps plus the final, converged one.
    pub iterations: usize,
    /// Convex subproblems solved.
    pub qp_solves: usize,
    /// Unweighted value of every cost and constraint term at the result.
    pub costs: Vec<(&'static str, f64)>,
    /// Weighted objective (without constraint terms) at the result.
    pub objective: f64,
    /// Sum of the constraint terms at the result.
    pub constraint_violation: f64,
    /// The penalty coefficient of the constraint terms the solve ended with.
    pub merit_coeff: f64,
    /// Times.
    pub timings: Timings,
}

/// `(weighted costs, constraint violation)` of a trajectory.
fn merit_parts(problem: &Problem, state: &TrajectoryState) -> (f64, f64) {
    let costs = problem.costs().iter().map(|c| c.weight * c.cost.value(state)).sum();
    let violation = problem.constraints().iter().map(|c| c.value(state)).sum();
    (costs, violation)
}

/// The first term whose value at `state` is not finite.
fn non_finite_term(problem: &Problem, state: &TrajectoryState) -> Option<&'static str> {
    problem.term_values(state).into_iter().find(|(_, v)| !v.is_finite()).map(|(name, _)| name)
}

/// Whether some motion of `problem`'s waypoints `dt_s` apart keeps its limits.
fn limits_feasible(problem: &Problem, dt_s: f64, qp_max_iter: u32) -> bool {
    let (robot, n) = (problem.robot().clone(), problem.n_timesteps());
    let Ok(mut timed) = Problem::new(robot, n, dt_s, problem.start().to_vec(), problem.goal().to_vec(), problem.limits().clone()) else {
        return false;
    };
    if timed.set_start_velocity(problem.start_velocity().to_vec()).is_err() {
        return false;
    }
    let mut qp = Qp::new(&timed, qp_max_iter);
    qp.guard_all();
    let model = ConvexModel::new(timed.robot().dof(), n);
    matches!(qp.solve(&model, &timed.straight_line(), 1.0), QpOutcome::Step(_))
}

/// The shortest duration (s) of a motion of `problem`'s waypoints that keeps its limits, to 0.1 %,
/// by bisection on the time between waypoints, and whether it is the shortest: when `out_of_time`
/// stops the search, a feasible duration found so far. `None` if no duration up to 1000 times the
/// problem's will do (position limits that cannot hold, say), or none was found in time.
fn shortest_duration(problem: &Problem, qp_max_iter: u32, out_of_time: impl Fn() -> bool) -> Option<(f64, bool)> {
    let mut lower = problem.dt_s();
    let mut upper = (0..10).map(|k| lower * 2f64.powi(k + 1)).take_while(|_| !out_of_time()).find(|&dt| limits_feasible(problem, dt, qp_max_iter))?;
    lower = lower.max(upper / 2.0);
    while upper - lower > 1e-3 * upper {
        if out_of_time() {
            return Some((upper * (problem.n_timesteps() - 1) as f64, false));
        }
        let middle = 0.5 * (lower + upper);
        if limits_feasible(problem, middle, qp_max_iter) {
            upper = middle;
        } else {
            lower = middle;
        }
    }
    Some((upper * (problem.n_timesteps() - 1) as f64, true))
}

/// Why no motion of `problem` keeps its limits, and how long the shortest that does takes.
fn limits_infeasible(problem: &Problem, qp_max_iter: u32, out_of_time: impl Fn() -> bool) -> ScoStatus {
    let duration = (problem.n_timesteps() - 1) as f64 * problem.dt_s();
    let reached = format!("no motion within the limits reaches the goal in {duration:.3} s");
    ScoStatus::LimitsInfeasible(match shortest_duration(problem, qp_max_iter, &out_of_time) {
        Some((shortest, true)) => format!("{reached}; the shortest takes {shortest:.3} s"),
        Some((feasible, false)) => format!("{reached}; one takes {feasible:.3} s (the time limit stopped the search for the shortest)"),
        None if out_of_time() => format!("{reached}; the time limit stopped the search for a duration that does"),
        None => "no motion within the limits reaches the goal, however long it takes".to_string(),
    })
}

/// The result of a solve that never started.
fn unsolved(problem: &Problem, x: Vec<f64>, status: ScoStatus, state: &mut TrajectoryState, merit_coeff: f64, started: Instant) -> ScoResult {
    state.update(problem.robot(), problem.points(), &x);
    let (objective, constraint_violation) = merit_parts(problem, state);
    let timings = Timings { total_s: started.elapsed().as_secs_f64(), ..Timings::default() };
    let velocities = spline::knot_velocities(&x, problem.robot().dof(), problem.dt_s(), problem.start_velocity());
    ScoResult { costs: problem.term_values(state), trajectory: x, velocities, status, iterations: 0, qp_solves: 1, objective, constraint_violation, merit_coeff, timings }
}

/// Optimizes `problem` from `initial` (by default the joint-space straight line from start to goal).
pub fn solve(problem: &Problem, initial: Option<&[f64]>, settings: &ScoSettings) -> Result<ScoResult> {
    settings.validate()?;
    let started = Instant::now();
    qp::drop_spare_solver();
    // Beyond what an `Instant` holds, a limit is no limit.
    let deadline = settings.time_limit_s.and_then(|limit| started.checked_add(Duration::try_from_secs_f64(limit).ok()?));
    let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
    let mut timings = Timings::default();
    let mut x = initial.map(<[f64]>::to_vec).unwrap_or_else(|| problem.straight_line());
    let dof = problem.robot().dof();
    let n = problem.n_timesteps();
    let mut state = problem.state(&x).map_err(|e| match e {
        Error::InvalidArgument { message, .. } => Error::argument("initial", message),
        e => e,
    })?;
    // The start and goal are fixed; the initial trajectory must agree with them.
    x[..dof].copy_from_slice(problem.start());
    x[(n - 1) * dof..].copy_from_slice(problem.goal());
    let mut model = ConvexModel::new(dof, n);
    // The steps keep the limits, and are measured from an initial trajectory that keeps them too:
    // one that does not is first moved to the nearest that does.
    if spline::limit_violation(&x, dof, problem.dt_s(), problem.start_velocity(), problem.limits()).is_some() {
        let mut projection = Qp::new(problem, settings.qp_max_iter);
        projection.guard_all();
        match projection.solve(&model, &x, 1.0) {
            QpOutcome::Step(step) => x.iter_mut().zip(&step).for_each(|(a, d)| *a += d),
            QpOutcome::Failed(_) => {
                let status = limits_infeasible(problem, settings.qp_max_iter, out_of_time);
                return Ok(unsolved(problem, x, status, &mut state, settings.initial_merit_error_coeff, started));
            }
        }
        // What the waypoints cannot change: the start moving a joint past its limit.
        if let Some(v) = spline::limit_violation(&x, dof, problem.dt_s(), problem.start_velocity(), problem.limits()) {
            let reason = format!("the start velocity takes {}", v.describe(problem.robot()));
            return Ok(unsolved(problem, x, ScoStatus::LimitsInfeasible(reason), &mut state, settings.initial_merit_error_coeff, started));
        }
    }
    state.update(problem.robot(), problem.points(), &x);
    let mut candidate = state.clone();
    let mut qp = Qp::new(problem, settings.qp_max_iter);
    qp.deadline = deadline;

    let mut trust = settings.trust_box_size;
    let (mut iterations, mut qp_solves) = (0, 0);
    let mut status = ScoStatus::ConstraintsViolated;
    let (mut costs, mut violation) = merit_parts(problem, &state);
    let mut mu = settings.initial_merit_error_coeff.max(MIN_PENALTY_SHARE * costs.abs());
    if let Some(term) = non_finite_term(problem, &state) {
        return Ok(unsolved(problem, x, ScoStatus::NonFinite(format!("the {term} term is not finite at the initial trajectory")), &mut state, mu, started));
    }

    'penalty: for _ in 0..settings.max_merit_coeff_increases {
        let mut converged = false;
        for _ in 0..settings.max_iter {
            if out_of_time() {
                status = ScoStatus::DeadlineReached;
                break 'penalty;
            }
            let merit = costs + mu * violation;
            let clock = Instant::now();
            model.clear();
            let mut undefined = None;
            for c in problem.costs() {
                c.cost.convexify(&state, c.weight, &mut model);
                undefined = undefined.or_else(|| (!model.is_finite()).then(|| c.cost.name()));
            }
            let (constraint_hinges, constraint_norms) = (model.hinges.len(), model.norms.len());
            for c in problem.constraints() {
                c.convexify(&state, mu, &mut model);
                undefined = undefined.or_else(|| (!model.is_finite()).then(|| c.name()));
            }
            timings.convexify_s += clock.elapsed().as_secs_f64();
            if let Some(term) = undefined {
                status = ScoStatus::NonFinite(format!("the {term} term's model is not finite at iteration {}", iterations + 1));
                break 'penalty;
            }
            iterations += 1;
            loop {
                if out_of_time() {
                    status = ScoStatus::DeadlineReached;
                    break 'penalty;
                }
                let clock = Instant::now();
                let outcome = qp.solve(&model, &x, trust);
                timings.qp_s += clock.elapsed().as_secs_f64();
                qp_solves += 1;
                let step = match outcome {
                    QpOutcome::Step(step) => step,
                    QpOutcome::Failed(_) if out_of_time() => {
                        status = ScoStatus::DeadlineReached;
                        break 'penalty;
                    }
                    // Only the limit rows can leave a subproblem without a solution, once `x` is
                    // within the limits but not within their margins: a warm start at a speed
                    // limit, resampled to other waypoints, say.
                    QpOutcome::Failed(SolverStatus::PrimalInfeasible) => {
                        status = limits_infeasible(problem, settings.qp_max_iter, out_of_time);
                        break 'penalty;
                    }
                    QpOutcome::Failed(s) => {
                        status = ScoStatus::QpFailed(format!("{s:?}"));
                        break 'penalty;
                    }
                };
                let model_improve = merit - model.value_at(&step);
                // The tests below weigh the model's improvement against the merit. Where the
                // objective dwarfs the penalty's share (CoMOTO's is about 1e4), they would end a
                // round whose step the model says takes most of the violation away, and the
                // penalty would rise tenfold before that step is tried.
                let fixes = violation >= settings.constraint_tolerance && {
                    let hinges = model.hinges[constraint_hinges..].iter().map(|h| h.argument(&step).max(0.0)).sum::<f64>();
                    let norms = model.norms[constraint_norms..].iter().map(|s| s.argument(&step).norm()).sum::<f64>();
                    hinges + norms < 0.5 * violation
                };
                if !fixes && (model_improve < settings.min_approx_improve || model_improve / merit.abs().max(1e-300) < settings.min_approx_improve_frac) {
                    converged = true;
                    break;
                }
                let clock = Instant::now();
                let next: Vec<f64> = x.iter().zip(&step).map(|(a, d)| a + d).collect();
                candidate.update(problem.robot(), problem.points(), &next);
                let (next_costs, next_violation) = merit_parts(problem, &candidate);
                timings.evaluate_s += clock.elapsed().as_secs_f64();
                let exact_improve = merit - (next_costs + mu * next_violation);
                // Written so that a NaN merit (a cost undefined at the candidate) rejects the step.
                let good = exact_improve >= 0.0 && exact_improve / model_improve >= settings.improve_ratio_threshold;
                if !good {
                    trust *= settings.trust_shrink_ratio;
                    if trust < settings.min_trust_box_size {
                        converged = true;
                        break;
                    }
                } else {
                    x = next;
                    std::mem::swap(&mut state, &mut candidate);
                    (costs, violation) = (next_costs, next_violation);
                    trust *= settings.trust_expand_ratio;
                    // A step that improved the merit by less than the model must promise to
                    // converge ends the solve, as a function tolerance does: the next
                    // subproblem would only confirm it.
                    let frac = match settings.accepted_improve_frac {
                        Some(frac) if violation < settings.constraint_tolerance => frac,
                        _ => settings.min_approx_improve_frac,
                    };
                    converged = exact_improve < settings.min_approx_improve || exact_improve / merit.abs().max(1e-300) < frac;
                    break;
                }
            }
            if converged {
                break;
            }
        }
        if !converged {
            status = ScoStatus::IterationLimit;
            break;
        }
        if violation < settings.constraint_tolerance {
            status = ScoStatus::Converged;
            break;
        }
        mu *= settings.merit_coeff_increase_ratio;
        trust = trust.max(settings.min_trust_box_size / settings.trust_shrink_ratio * 1.5);
    }
    if let (true, Some(v)) = (status.is_success(), spline::limit_violation(&x, dof, problem.dt_s(), problem.start_velocity(), problem.limits())) {
        status = ScoStatus::LimitsViolated(v.describe(problem.robot()));
    }
    timings.clarabel_s = qp.clarabel_s;
    timings.total_s = started.elapsed().as_secs_f64();
    Ok(ScoResult {
        costs: problem.term_values(&state),
        velocities: spline::knot_velocities(&x, dof, problem.dt_s(), problem.start_velocity()),
        trajectory: x,
        status,
        iterations,
        qp_solves,
        objective: costs,
        constraint_violation: violation,
        merit_coeff: mu,
        timings,
    })
}
