//! The optimizer on convex problems whose optimum is known.

mod common;

use std::sync::Arc;

use common::Rng;
use comoto_core::costs::{ConvexModel, Cost, Hinge, JointVelocity, Smoothness};
use comoto_core::{Limits, Problem, Robot, ScoSettings, ScoStatus, TrajectoryState, solve};

/// `sum_t || q_t - target ||^2`: pulls every waypoint towards one configuration.
struct Pull(Vec<f64>);

impl Cost for Pull {
    fn name(&self) -> &'static str {
        "pull"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        (0..state.n_timesteps()).map(|t| state.q(t).iter().zip(&self.0).map(|(q, p)| (q - p).powi(2)).sum::<f64>()).sum()
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        for t in 0..state.n_timesteps() {
            let r0: Vec<f64> = state.q(t).iter().zip(&self.0).map(|(q, p)| q - p).collect();
            model.add_waypoint_combination(weight, &[(t, 1.0)], &r0);
        }
    }
}

/// Settings that stop only when a step would improve the merit by less than 1e-12: the proximal
/// trust region reaches an optimum in a few steps, not in one, and the default stopping rules
/// (1e-4, or 0.1 % of the merit) are meant for the planners' objectives, not for exact answers.
fn precise() -> ScoSettings {
    ScoSettings { min_approx_improve: 1e-12, min_approx_improve_frac: 0.0, ..Default::default() }
}

fn iiwa() -> Arc<Robot> {
    Arc::new(Robot::iiwa14())
}

#[test]
fn smoothness_alone_gives_the_straight_line() {
    let robot = iiwa();
    let mut rng = Rng::new(1);
    let (start, goal) = (rng.configuration(&robot), rng.configuration(&robot));
    let mut problem = Problem::new(robot.clone(), 20, 0.1, start, goal, Limits::positions_of(&robot)).unwrap();
    problem.add_cost(1.0, Box::new(Smoothness::default())).unwrap();
    let line = problem.straight_line();
    // Start from a wiggly trajectory inside the limits.
    let initial: Vec<f64> = line.iter().enumerate().map(|(i, v)| v + 0.2 * ((i as f64) * 0.7).sin()).collect();
    let result = solve(&problem, Some(&initial), &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    assert!(result.objective < 1e-8, "{}", result.objective);
    // Squared accelerations curve weakly along the line's slowest modes: the subproblems' 1e-6
    // tolerance leaves the waypoints up to about 1e-5 rad off it.
    for (a, b) in result.trajectory.iter().zip(&line) {
        assert!((a - b).abs() < 5e-5, "{a} vs {b}");
    }
}

/// Projected Gauss-Seidel on `sum_t |q_{t+1} - q_t|^2 + w sum_t |q_t - p|^2` within bounds at the
/// waypoints, one joint at a time (the problem separates by joint): an independent bounded
/// least-squares solve.
fn bounded_least_squares(start: f64, goal: f64, target: f64, w: f64, lower: f64, upper: f64, n: usize) -> Vec<f64> {
    let mut q: Vec<f64> = (0..n).map(|t| start + (goal - start) * t as f64 / (n - 1) as f64).collect();
    for _ in 0..20_000 {
        for t in 1..n - 1 {
            // d/dq_t = 2(q_t - q_{t-1}) - 2(q_{t+1} - q_t) + 2w(q_t - p) = 0
            q[t] = ((q[t - 1] + q[t + 1] + w * target) / (2.0 + w)).clamp(lower, upper);
        }
    }
    q
}

/// `sum_t |q_{t+1} - q_t|^2 + w sum_t |q_t - p|^2` of one joint's waypoints.
fn pulled_velocity_cost(q: &[f64], target: f64, w: f64) -> f64 {
    q.windows(2).map(|p| (p[1] - p[0]).powi(2)).sum::<f64>() + w * q.iter().map(|v| (v - target).powi(2)).sum::<f64>()
}

#[test]
fn an_active_joint_limit_holds_along_the_motion_at_little_cost() {
    let robot = iiwa();
    let n = 12;
    let start = vec![0.0; 7];
    let goal = vec![0.5; 7];
    let target: Vec<f64> = (0..7).map(|j| if j % 2 == 0 { 3.5 } else { -0.3 }).collect();
    let limits = Limits::positions_of(&robot);
    let mut problem = Problem::new(robot.clone(), n, 0.1, start.clone(), goal.clone(), limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    problem.add_cost(0.5, Box::new(Pull(target.clone()))).unwrap();
    let result = solve(&problem, None, &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    assert_eq!(comoto_core::spline::limit_violation(&result.trajectory, 7, 0.1, &[0.0; 7], &limits), None);
    let mut active = 0;
    for j in 0..7 {
        // Keeping the limit between waypoints too costs a little more than keeping it at them.
        let at_waypoints = bounded_least_squares(start[j], goal[j], target[j], 0.5, limits.lower[j], limits.upper[j], n);
        let q: Vec<f64> = (0..n).map(|t| result.trajectory[t * 7 + j]).collect();
        let (bound, cost) = (pulled_velocity_cost(&at_waypoints, target[j], 0.5), pulled_velocity_cost(&q, target[j], 0.5));
        assert!(cost >= bound - 1e-9 && cost <= 1.02 * bound, "joint {j}: {cost} against the waypoint-only {bound}");
        // The motion comes within 1 mrad of the limit (the control points that bound it touch it).
        let mut tighter = limits.clone();
        tighter.upper[j] -= 1e-3;
        active += comoto_core::spline::limit_violation(&result.trajectory, 7, 0.1, &[0.0; 7], &tighter).is_some_and(|v| v.joint == j) as usize;
    }
    assert!(active >= 3, "the limits must be active ({active} joints)");
}

#[test]
fn the_goal_is_exact_and_a_bad_initial_trajectory_is_refused() {
    let robot = iiwa();
    let mut problem = Problem::new(robot.clone(), 5, 0.1, vec![0.0; 7], vec![0.3; 7], Limits::of(&robot)).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    let result = solve(&problem, None, &ScoSettings::default()).unwrap();
    assert_eq!(&result.trajectory[28..], &[0.3; 7]);
    assert_eq!(&result.trajectory[..7], &[0.0; 7]);
    assert!(solve(&problem, Some(&[0.0; 34]), &ScoSettings::default()).unwrap_err().to_string().starts_with("initial:"));
    let bad = ScoSettings { trust_shrink_ratio: 2.0, ..Default::default() };
    assert!(solve(&problem, None, &bad).unwrap_err().to_string().contains("trust_shrink_ratio"));
}

#[test]
fn bad_problems_are_refused_naming_the_argument() {
    let robot = iiwa();
    let limits = Limits::of(&robot);
    let make = |n, dt, start: Vec<f64>| Problem::new(robot.clone(), n, dt, start, vec![0.0; 7], limits.clone()).err().unwrap().to_string();
    assert!(make(2, 0.1, vec![0.0; 7]).starts_with("timesteps:"));
    assert!(make(20, 0.0, vec![0.0; 7]).starts_with("dt:"));
    assert!(make(20, 0.1, vec![0.0; 6]).starts_with("start:"));
    assert!(make(20, 0.1, vec![0.0, 0.0, 0.0, -2.5, 0.0, 0.0, 0.0]).contains("outside the limits"));
    let mut problem = Problem::new(robot.clone(), 20, 0.1, vec![0.0; 7], vec![0.0; 7], limits.clone()).unwrap();
    assert!(problem.add_cost(0.0, Box::new(Smoothness::default())).unwrap_err().to_string().starts_with("weights.smoothness:"));
    assert!(problem.add_cost(-1.0, Box::new(Smoothness::default())).is_err());
}

/// The largest speed along the spline through `x`, relative to the limits, from its samples 1 ms
/// apart (the knot velocities are checked against the spline's own continuity elsewhere).
fn sampled_peak_ratio(x: &[f64], dof: usize, dt: f64, limits: &[f64]) -> f64 {
    let v = comoto_core::spline::knot_velocities(x, dof, dt, &vec![0.0; dof]);
    let samples = (dt / 1e-3).round() as usize;
    let mut peak: f64 = 0.0;
    for k in 0..x.len() / dof - 1 {
        for (j, limit) in limits.iter().enumerate() {
            let (a, b) = (k * dof + j, (k + 1) * dof + j);
            for s in 0..=samples {
                let tau = s as f64 / samples as f64;
                // The derivative of the cubic Hermite segment.
                let h00 = 6.0 * tau * tau - 6.0 * tau;
                let h10 = 3.0 * tau * tau - 4.0 * tau + 1.0;
                let h11 = 3.0 * tau * tau - 2.0 * tau;
                let speed = (h00 * x[a] - h00 * x[b]) / dt + h10 * v[a] + h11 * v[b];
                peak = peak.max(speed.abs() / limit);
            }
        }
    }
    peak
}

#[test]
fn velocity_and_acceleration_limits_hold_along_the_motion() {
    let robot = iiwa();
    let (start, goal) = (vec![-2.5, -0.5, 1.0, -1.2, 0.8, 1.5, -2.0], vec![2.5, 1.0, -1.0, 1.2, -1.0, -1.5, 2.0]);
    let mut limits = Limits::of(&robot);
    limits.acceleration = Some(vec![5.0; 7]);
    let mut problem = Problem::new(robot.clone(), 40, 0.1, start, goal, limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    // The straight line takes a1 5 rad in 3.9 s: beyond its limit with the spline at rest at both
    // ends, and at 73 rad/s^2 at the start.
    let line = problem.straight_line();
    let speed = limits.velocity.as_ref().unwrap();
    assert!(sampled_peak_ratio(&line, 7, 0.1, speed) > 1.05);
    let result = solve(&problem, None, &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    let peak = sampled_peak_ratio(&result.trajectory, 7, 0.1, speed);
    assert!(peak <= 1.0 + 1e-6 && peak > 0.9, "peak speed ratio {peak}");
    assert_eq!(comoto_core::spline::limit_violation(&result.trajectory, 7, 0.1, &[0.0; 7], &limits), None);
    assert_eq!(&result.trajectory[39 * 7..], problem.goal());

    // Too far for the time given.
    let short = Problem::new(robot.clone(), 5, 0.1, problem.start().to_vec(), problem.goal().to_vec(), limits.clone()).unwrap();
    let mut short = short;
    short.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    let status = solve(&short, None, &ScoSettings::default()).unwrap().status;
    let ScoStatus::LimitsInfeasible(reason) = status else { panic!("{status:?}") };
    // a1 covers 5 rad at 1.4834 rad/s: 3.37 s at the very least, more from rest to rest.
    let shortest: f64 = reason.rsplit("takes ").next().unwrap().trim_end_matches(" s").parse().unwrap();
    assert!(reason.contains("in 0.400 s") && shortest > 5.0 / 1.4834, "{reason}");
    let enough = Problem::new(robot.clone(), 5, 1.001 * shortest / 4.0, problem.start().to_vec(), problem.goal().to_vec(), limits.clone()).unwrap();
    let too_little = Problem::new(robot.clone(), 5, 0.995 * shortest / 4.0, problem.start().to_vec(), problem.goal().to_vec(), limits).unwrap();
    for (p, ok) in [(enough, true), (too_little, false)] {
        let mut p = p;
        p.add_cost(1.0, Box::new(JointVelocity)).unwrap();
        assert_eq!(solve(&p, None, &ScoSettings::default()).unwrap().status.is_success(), ok);
    }
}

#[test]
fn a_start_within_the_limits_but_not_their_margins_with_no_motion_left_is_limits_infeasible() {
    // Joint a1 covers in two segments just under what its speed limit allows from rest to rest on
    // three waypoints: the straight line keeps the limit, but no motion keeps the margin the
    // subproblems keep inside it (the two middle velocity controls sum to twice its speed), as a
    // warm start at a speed limit resampled to other waypoints may not.
    let robot = iiwa();
    let limits = Limits::of(&robot);
    let (dt, speed) = (0.1, limits.velocity.as_ref().unwrap()[0]);
    let start = vec![0.0; 7];
    let mut goal = start.clone();
    goal[0] = speed * (1.0 - 1e-6) * dt;
    let mut problem = Problem::new(robot, 3, dt, start, goal, limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    assert_eq!(comoto_core::spline::limit_violation(&problem.straight_line(), 7, dt, &[0.0; 7], &limits), None);
    let status = solve(&problem, None, &ScoSettings::default()).unwrap().status;
    let ScoStatus::LimitsInfeasible(reason) = status else { panic!("{status:?}") };
    let shortest: f64 = reason.rsplit("takes ").next().unwrap().trim_end_matches(" s").parse().unwrap();
    assert!(reason.contains("in 0.200 s") && (0.2..0.201).contains(&shortest), "{reason}");
}

/// A constraint `q_t[0]^2 <= bound^2` at every waypoint, as hinges: linearized, a step to the
/// bound overshoots it by the step's square.
struct Within(f64);

impl Cost for Within {
    fn name(&self) -> &'static str {
        "within"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        (0..state.n_timesteps()).map(|t| (state.q(t)[0].powi(2) - self.0.powi(2)).max(0.0)).sum()
    }

    fn convexify(&self, state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        for t in 0..state.n_timesteps() {
            let q = state.q(t)[0];
            model.add_hinge(Hinge { weight, constant: q * q - self.0.powi(2), entries: vec![(t * state.dof(), 2.0 * q)] });
        }
    }
}

#[test]
fn a_round_goes_on_while_its_step_would_take_the_violation_away() {
    // The objective (4e4 at the start) dwarfs the penalty's share of the merit. Its multiplier
    // at the optimum (a1 at 0.5, pulled to 2) is 3000 per waypoint; the penalty starts at 1 % of
    // the objective, 400, and 4000 holds the constraint exactly. There the linearized steps
    // overshoot the bound a little, and the convergence tests, relative to the merit, would end
    // the round before the step that brings a1 back, raising the penalty to 40000.
    let robot = iiwa();
    let (start, goal) = (vec![0.0; 7], vec![0.0; 7]);
    let limits = Limits::positions_of(&robot);
    let mut problem = Problem::new(robot, 10, 0.1, start, goal, limits).unwrap();
    problem.add_cost(1e3, Box::new(Pull(vec![2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))).unwrap();
    problem.add_constraint(Box::new(Within(0.5)));
    let result = solve(&problem, None, &ScoSettings::default()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    assert!(result.constraint_violation < ScoSettings::default().constraint_tolerance);
    assert!((3000.0..30000.0).contains(&result.merit_coeff), "penalty {}", result.merit_coeff);
    for t in 1..9 {
        assert!((result.trajectory[t * 7] - 0.5).abs() < 1e-3, "waypoint {t}: a1 at {}", result.trajectory[t * 7]);
    }
}

#[test]
fn an_accepted_step_that_gains_little_ends_the_solve_once_the_constraints_hold() {
    // Every accepted step gains less than the whole merit: a fraction of 1 ends a solve at its
    // first accepted step, where the default rules go on.
    let robot = iiwa();
    let pull = || Box::new(Pull(vec![2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let mut free = Problem::new(robot.clone(), 10, 0.1, vec![0.0; 7], vec![0.0; 7], Limits::positions_of(&robot)).unwrap();
    free.add_cost(1e3, pull()).unwrap();
    let loose = ScoSettings { accepted_improve_frac: Some(1.0), ..Default::default() };
    let (first, patient) = (solve(&free, None, &loose).unwrap(), solve(&free, None, &ScoSettings::default()).unwrap());
    assert_eq!((first.status, first.iterations), (ScoStatus::Converged, 1));
    assert!(patient.iterations > 1 && patient.objective < first.objective, "{} iterations to {}", patient.iterations, patient.objective);
    // From a1 at 0.8, past the constraint's 0.5, a step that leaves it broken is judged by the
    // default rules: the round goes on to hold it, and the penalty rises no more than by them.
    let mut held = Problem::new(robot.clone(), 10, 0.1, vec![0.0; 7], vec![0.0; 7], Limits::positions_of(&robot)).unwrap();
    held.add_cost(1e3, pull()).unwrap();
    held.add_constraint(Box::new(Within(0.5)));
    let past: Vec<f64> = (0..70).map(|i| if i % 7 == 0 && (1..9).contains(&(i / 7)) { 0.8 } else { 0.0 }).collect();
    let (result, by_default) = (solve(&held, Some(&past), &loose).unwrap(), solve(&held, Some(&past), &ScoSettings::default()).unwrap());
    assert_eq!(result.status, ScoStatus::Converged);
    assert!(result.iterations > 1 && result.merit_coeff <= by_default.merit_coeff, "{} iterations, penalty {} against {}", result.iterations, result.merit_coeff, by_default.merit_coeff);
    assert!(ScoSettings { accepted_improve_frac: Some(-1.0), ..Default::default() }.validate().unwrap_err().to_string().starts_with("accepted_improve_frac"));
}

/// The squared velocity cost, undefined (NaN) wherever joint 0 goes above `ceiling`.
struct UndefinedAbove(f64);

impl Cost for UndefinedAbove {
    fn name(&self) -> &'static str {
        "undefined_above"
    }

    fn value(&self, state: &TrajectoryState) -> f64 {
        if (0..state.n_timesteps()).any(|t| state.q(t)[0] > self.0) { f64::NAN } else { 0.0 }
    }

    fn convexify(&self, _state: &TrajectoryState, _weight: f64, _model: &mut ConvexModel) {}
}

#[test]
fn a_step_to_an_undefined_merit_is_rejected() {
    let robot = iiwa();
    let limits = Limits::positions_of(&robot);
    let mut problem = Problem::new(robot.clone(), 10, 0.1, vec![0.0; 7], vec![0.0; 7], limits).unwrap();
    // The pull wants joint 0 at 1.0; the merit is undefined above 0.3, so no accepted step goes there.
    problem.add_cost(1.0, Box::new(Pull(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))).unwrap();
    problem.add_cost(1.0, Box::new(UndefinedAbove(0.3))).unwrap();
    let result = solve(&problem, None, &ScoSettings::default()).unwrap();
    assert!(result.objective.is_finite(), "{result:?}");
    assert!((0..10).all(|t| result.trajectory[t * 7] <= 0.3));
    assert!(result.trajectory[5 * 7] > 0.05, "it still moved towards the pull");
}

#[test]
fn a_time_limit_returns_the_last_accepted_iterate_within_the_limits() {
    let robot = iiwa();
    let limits = Limits::of(&robot);
    let mut problem = Problem::new(robot.clone(), 20, 0.1, vec![0.0; 7], vec![0.5; 7], limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    problem.add_cost(1.0, Box::new(Pull(vec![1.5; 7]))).unwrap();
    let unlimited = solve(&problem, None, &precise()).unwrap();
    assert_eq!(unlimited.status, ScoStatus::Converged);
    // A limit too short for a single step: the initial trajectory comes back, within the limits.
    let hurried = solve(&problem, None, &ScoSettings { time_limit_s: Some(1e-9), ..precise() }).unwrap();
    assert_eq!(hurried.status, ScoStatus::DeadlineReached);
    assert_eq!(hurried.trajectory, problem.straight_line());
    assert_eq!(comoto_core::spline::limit_violation(&hurried.trajectory, 7, 0.1, &[0.0; 7], &limits), None);
    assert!(hurried.objective > unlimited.objective);
    // A limit longer than any clock can hold is none.
    let patient = solve(&problem, None, &ScoSettings { time_limit_s: Some(1e300), ..precise() }).unwrap();
    assert_eq!(patient.status, ScoStatus::Converged);
    assert!((patient.objective - unlimited.objective).abs() <= 1e-6 * unlimited.objective.abs(), "{} against {}", patient.objective, unlimited.objective);
    assert!(ScoSettings { time_limit_s: Some(-1.0), ..Default::default() }.validate().unwrap_err().to_string().starts_with("time_limit:"));
}

#[test]
fn a_motion_can_start_at_the_robot_s_velocity() {
    let robot = iiwa();
    let limits = Limits::of(&robot);
    let mut problem = Problem::new(robot.clone(), 20, 0.1, vec![0.0; 7], vec![0.5; 7], limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(Smoothness::default())).unwrap();
    let moving = vec![-0.6, 0.4, -0.3, 0.2, 0.5, -0.5, 0.1];
    problem.set_start_velocity(moving.clone()).unwrap();
    let result = solve(&problem, None, &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    assert_eq!(&result.velocities[..7], &moving[..]);
    assert_eq!(comoto_core::spline::limit_violation(&result.trajectory, 7, 0.1, &moving, &limits), None);
    assert!(problem.set_start_velocity(vec![10.0; 7]).unwrap_err().to_string().starts_with("start_velocity: joint 0"));
}

/// A cost defined everywhere but whose model is not (a gradient of NaN).
struct UndefinedSlope;

impl Cost for UndefinedSlope {
    fn name(&self) -> &'static str {
        "undefined_slope"
    }

    fn value(&self, _state: &TrajectoryState) -> f64 {
        0.0
    }

    fn convexify(&self, _state: &TrajectoryState, weight: f64, model: &mut ConvexModel) {
        model.add_linear(weight * f64::NAN, 1, std::iter::repeat_n(1.0, 7));
    }
}

#[test]
fn a_term_that_is_not_finite_ends_the_solve_with_a_status_naming_it() {
    let robot = iiwa();
    let limits = Limits::positions_of(&robot);
    let mut problem = Problem::new(robot.clone(), 10, 0.1, vec![0.5; 7], vec![0.0; 7], limits.clone()).unwrap();
    problem.add_cost(1.0, Box::new(UndefinedAbove(0.3))).unwrap();
    let result = solve(&problem, None, &ScoSettings::default()).unwrap();
    assert_eq!(result.status, ScoStatus::NonFinite("the undefined_above term is not finite at the initial trajectory".into()));
    assert_eq!(result.trajectory, problem.straight_line());
    let mut problem = Problem::new(robot.clone(), 10, 0.1, vec![0.0; 7], vec![0.2; 7], limits).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    problem.add_cost(1.0, Box::new(UndefinedSlope)).unwrap();
    let result = solve(&problem, None, &ScoSettings::default()).unwrap();
    assert_eq!(result.status, ScoStatus::NonFinite("the undefined_slope term's model is not finite at iteration 1".into()));
    assert!(!result.status.is_success());
}
