//! The optimizer on convex problems whose optimum is known.

mod common;

use std::sync::Arc;

use common::Rng;
use comoto_core::costs::{ConvexModel, Cost, JointVelocity, Smoothness};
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
    let mut problem = Problem::new(robot.clone(), 20, 0.1, start, goal, Limits::of(&robot)).unwrap();
    problem.add_cost(1.0, Box::new(Smoothness)).unwrap();
    let line = problem.straight_line();
    // Start from a wiggly trajectory inside the limits.
    let initial: Vec<f64> = line.iter().enumerate().map(|(i, v)| v + 0.2 * ((i as f64) * 0.7).sin()).collect();
    let result = solve(&problem, Some(&initial), &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    for (a, b) in result.trajectory.iter().zip(&line) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}

/// Projected Gauss-Seidel on `sum_t |q_{t+1} - q_t|^2 + w sum_t |q_t - p|^2` within bounds, one
/// joint at a time (the problem separates by joint): an independent bounded least-squares solve.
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

#[test]
fn an_active_joint_limit_gives_the_bounded_least_squares_answer() {
    let robot = iiwa();
    let n = 12;
    let start = vec![0.0; 7];
    let goal = vec![0.5; 7];
    let target: Vec<f64> = (0..7).map(|j| if j % 2 == 0 { 3.5 } else { -0.3 }).collect();
    let mut problem = Problem::new(robot.clone(), n, 0.1, start.clone(), goal.clone(), Limits::of(&robot)).unwrap();
    problem.add_cost(1.0, Box::new(JointVelocity)).unwrap();
    problem.add_cost(0.5, Box::new(Pull(target.clone()))).unwrap();
    let result = solve(&problem, None, &precise()).unwrap();
    assert_eq!(result.status, ScoStatus::Converged);
    let limits = Limits::of(&robot);
    let mut active = 0;
    for j in 0..7 {
        let expected = bounded_least_squares(start[j], goal[j], target[j], 0.5, limits.lower[j], limits.upper[j], n);
        for (t, e) in expected.iter().enumerate() {
            let q = result.trajectory[t * 7 + j];
            assert!((q - e).abs() < 1e-5, "joint {j}, waypoint {t}: {q} vs {e}");
            active += ((q - limits.upper[j]).abs() < 1e-7) as usize;
        }
    }
    assert!(active > 10, "the limits must be active ({active})");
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
    assert!(problem.add_cost(0.0, Box::new(Smoothness)).unwrap_err().to_string().starts_with("weights.smoothness:"));
    assert!(problem.add_cost(-1.0, Box::new(Smoothness)).is_err());
}
