//! The CoMOTO planner on the paper's setup.

mod common;

use std::sync::Arc;

use common::{Q_FAR, Q_START, paper_limits, reaching_person, reaching_person_at, reaching_scene};
use comoto_core::{Obstacle, Planner, PlannerSettings, Robot, ScoSettings, Shape, Weights};
use nalgebra::{Isometry3, Vector3};

fn planner() -> Planner {
    let settings = PlannerSettings { limits: Some(paper_limits()), ..Default::default() };
    Planner::new(Arc::new(Robot::iiwa14()), settings).unwrap()
}

#[test]
fn comoto_reaches_the_goal_within_limits_and_keeps_away_from_the_person() {
    let planner = planner();
    let nominal = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), &[]).unwrap();
    assert!(nominal.status.is_success(), "{:?}", nominal.status);
    let scene = reaching_scene(reaching_person(20), nominal.trajectory.clone());
    let result = planner.plan(Q_START.to_vec(), Q_FAR.to_vec(), &scene, &Weights::default(), &[]).unwrap();
    assert!(result.status.is_success(), "{:?}", result.status);
    let last = &result.trajectory[19 * 7..];
    assert!(last.iter().zip(&Q_FAR).all(|(a, b)| (a - b).abs() < 1e-6));
    let limits = paper_limits();
    assert!(result.trajectory.iter().enumerate().all(|(i, q)| *q >= limits.lower[i % 7] && *q <= limits.upper[i % 7]));
    // The distance cost of both trajectories, on the CoMOTO problem.
    let problem = planner.comoto_problem(Q_START.to_vec(), Q_FAR.to_vec(), &scene, &Weights::default(), &[]).unwrap();
    let distance = |x: &[f64]| problem.term_values(&problem.state(x).unwrap()).into_iter().find(|(n, _)| *n == "distance").unwrap().1;
    assert!(distance(&result.trajectory) < 0.9 * distance(&nominal.trajectory), "{} vs {}", distance(&result.trajectory), distance(&nominal.trajectory));
}

#[test]
fn the_nominal_goes_around_a_box_with_the_margin() {
    let planner = planner();
    let straight = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), &[]).unwrap();
    // A box on the straight line's end-effector path, halfway.
    let robot = planner.robot();
    let frames = robot.fk(&straight.trajectory[10 * 7..11 * 7]).unwrap();
    let middle = frames[robot.tip_link()].translation.vector;
    let obstacle = Obstacle::new(Shape::Box { half_extents: Vector3::new(0.05, 0.05, 0.05) }, Isometry3::translation(middle.x, middle.y, middle.z)).unwrap();
    let result = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), std::slice::from_ref(&obstacle)).unwrap();
    assert!(result.status.is_success(), "{:?}", result.status);
    // Clearance at the waypoints and at 10 configurations between each pair.
    let mut clearance = f64::INFINITY;
    for t in 0..19 {
        for s in 0..10 {
            let alpha = s as f64 / 10.0;
            let q: Vec<f64> = (0..7).map(|j| (1.0 - alpha) * result.trajectory[t * 7 + j] + alpha * result.trajectory[(t + 1) * 7 + j]).collect();
            let frames = robot.fk(&q).unwrap();
            for link in 0..robot.links().len() {
                if let Some(sd) = robot.signed_distance_into(&frames, link, &obstacle).unwrap() {
                    clearance = clearance.min(sd.distance);
                }
            }
        }
    }
    // Within the optimizer's constraint tolerance (0.1 mm) of the margin.
    assert!(clearance >= 0.025 - 1e-4, "clearance {clearance}");
}

/// A plan on more than 40 waypoints starts from a coarser plan over the same horizon; it must end
/// where a tight solve from the nominal does, within the real limits and exactly at the goal.
#[test]
fn a_long_plan_through_a_coarse_one_ends_at_the_optimum_within_the_limits() {
    let robot = Arc::new(Robot::iiwa14());
    let (n, dt) = (60, 2.0 / 59.0);
    let planner = Planner::new(robot.clone(), PlannerSettings { n_timesteps: n, dt_s: dt, ..Default::default() }).unwrap();
    let (start, goal) = (vec![0.0, 0.3, 0.0, -1.2, 0.0, 1.0, 0.0], vec![0.8, 0.6, 0.3, -0.8, 0.4, 1.2, 0.5]);
    let nominal = planner.nominal(start.clone(), goal.clone(), &[]).unwrap();
    let times: Vec<f64> = (0..n).map(|t| t as f64 * dt).collect();
    let scene = reaching_scene(reaching_person_at(&times, 2.0), nominal.trajectory.clone());
    let result = planner.plan(start.clone(), goal.clone(), &scene, &Weights::default(), &[]).unwrap();
    assert!(result.status.is_success(), "{:?}", result.status);
    assert_eq!(&result.trajectory[(n - 1) * 7..], &goal[..]);
    let limits = comoto_core::Limits::of(&robot);
    assert!(comoto_core::spline::limit_violation(&result.trajectory, 7, dt, &[0.0; 7], &limits).is_none());
    let tight = ScoSettings { min_approx_improve: 1e-9, min_approx_improve_frac: 1e-9, max_iter: 200, ..Default::default() };
    let reference = Planner::new(robot, PlannerSettings { n_timesteps: n, dt_s: dt, sco: tight, ..Default::default() }).unwrap();
    let reference = reference.plan_from(start, None, goal, &scene, &Weights::default(), &[], Some(&nominal.trajectory)).unwrap();
    assert!(reference.status.is_success(), "{:?}", reference.status);
    let gap = (result.objective - reference.objective) / reference.objective.abs();
    assert!(gap < 5e-3, "{} against the reference's {}", result.objective, reference.objective);
}
