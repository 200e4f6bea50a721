//! Every cost's convex model: its value at a zero step is the cost's value, and its gradient there
//! matches central finite differences of the cost.

mod common;

use std::sync::Arc;

use common::{Rng, assert_close};
use comoto_core::costs::{Clearance, Collision, ConvexModel, Cost, Distance, JointVelocity, Legibility, LegibilityMode, Limb, Nominal, PathLength, Smoothness, Visibility, VisibilityScale};
use comoto_core::human::SKELETON_JOINTS;
use comoto_core::{HumanPrediction, Limits, Obstacle, Problem, Robot, Shape};
use nalgebra::{Isometry3, Matrix3, Vector3};

const T: usize = 8;

fn random_human(rng: &mut Rng) -> HumanPrediction {
    let n = T * SKELETON_JOINTS.len();
    let means = (0..n).map(|_| Vector3::new(rng.range(0.3, 0.9), rng.range(-0.4, 0.4), rng.range(0.0, 0.8))).collect();
    let covariances = (0..n)
        .map(|_| {
            let a = Matrix3::from_fn(|_, _| rng.range(-0.05, 0.05));
            a * a.transpose() + Matrix3::identity() * 1e-3
        })
        .collect();
    HumanPrediction::new(T, SKELETON_JOINTS.iter().map(|s| s.to_string()).collect(), means, covariances).unwrap()
}

fn random_trajectory(robot: &Robot, rng: &mut Rng) -> Vec<f64> {
    (0..T).flat_map(|_| rng.configuration(robot)).collect()
}

fn check(cost: &dyn Cost, problem: &Problem, x: &[f64]) {
    let state = problem.state(x).unwrap();
    let mut model = ConvexModel::new(problem.robot().dof(), T);
    cost.convexify(&state, 1.0, &mut model);
    let value = cost.value(&state);
    assert_close(model.value_at(&vec![0.0; x.len()]), value, 1e-12, &format!("{} model value", cost.name()));
    let gradient = model.gradient_at_zero();
    let h = 1e-6;
    for i in 0..x.len() {
        let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
        plus[i] += h;
        minus[i] -= h;
        let fd = (cost.value(&problem.state(&plus).unwrap()) - cost.value(&problem.state(&minus).unwrap())) / (2.0 * h);
        let scale = value.abs().max(1.0);
        assert!((gradient[i] - fd).abs() <= 1e-6 * scale, "{} gradient[{i}]: {} vs {fd}", cost.name(), gradient[i]);
    }
}

#[test]
fn every_cost_model_matches_its_value_and_finite_differences() {
    let robot = Arc::new(Robot::iiwa14());
    let mut rng = Rng::new(21);
    let start = rng.configuration(&robot);
    let goal = rng.configuration(&robot);
    let problem = Problem::new(robot.clone(), T, 0.1, start, goal, Limits::of(&robot)).unwrap();
    for _ in 0..3 {
        let human = random_human(&mut rng);
        let x = random_trajectory(&robot, &mut rng);
        let target = Vector3::new(0.2, 0.5, 0.1);
        let nominal: Vec<_> = (0..T).map(|_| Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(0.0, 1.0))).collect();
        let goal = Vector3::new(0.6, -0.2, 0.1);
        let candidates = [Vector3::new(0.6, 0.1, -0.1), goal];
        let box_ = Obstacle::new(Shape::Box { half_extents: Vector3::new(0.3, 0.3, 0.3) }, Isometry3::translation(0.5, 0.0, 0.5)).unwrap();
        let costs: Vec<Box<dyn Cost>> = vec![
            Box::new(Distance::new(Arc::new(human.clone()), 1e-4)),
            Box::new(Visibility::new(&human, target, VisibilityScale::DiagonalNorm).unwrap()),
            Box::new(Visibility::new(&human, target, VisibilityScale::None).unwrap()),
            Box::new(Legibility::new(LegibilityMode::Dragan, goal, &candidates)),
            Box::new(Legibility::new(LegibilityMode::ComotoCode, goal, &[])),
            Box::new(Nominal::new(nominal)),
            Box::new(Smoothness::default()),
            Box::new(Smoothness::with_start_velocity(&[0.3, -0.2, 0.1, 0.0, 0.5, -0.4, 0.2], 0.1)),
            Box::new(JointVelocity),
            Box::new(PathLength),
            Box::new(Collision::new(robot.clone(), vec![box_], 0.05, 2)),
            // Wide enough that most pairs are inside the margin, so that the hinges are active.
            Box::new(Clearance::new(Arc::new(human.clone()), vec![Limb { from: 0, to: 1, radius: 0.1 }, Limb { from: 4, to: 5, radius: 0.2 }], 0.15, 0.3)),
        ];
        for cost in &costs {
            check(cost.as_ref(), &problem, &x);
        }
        let clearance = costs.last().unwrap();
        assert!(clearance.value(&problem.state(&x).unwrap()) > 0.0, "the clearance hinges are active");
    }
}

#[test]
fn collision_terms_sharing_a_state_each_see_their_own_obstacles() {
    // A collision term keeps the approaches it finds in the state; another term's obstacles, and
    // the same state moved to other joint values, must not take them.
    let robot = Arc::new(Robot::iiwa14());
    let mut rng = Rng::new(5);
    let problem = Problem::new(robot.clone(), T, 0.1, rng.configuration(&robot), rng.configuration(&robot), Limits::of(&robot)).unwrap();
    let box_ = Obstacle::new(Shape::Box { half_extents: Vector3::new(0.3, 0.3, 0.3) }, Isometry3::translation(0.5, 0.0, 0.5)).unwrap();
    let ball = Obstacle::new(Shape::Sphere { radius: 0.4 }, Isometry3::translation(0.0, 0.3, 0.9)).unwrap();
    let terms = [Collision::new(robot.clone(), vec![box_], 0.05, 2), Collision::new(robot.clone(), vec![ball], 0.05, 2)];
    let (x, y) = (random_trajectory(&robot, &mut rng), random_trajectory(&robot, &mut rng));
    let mut shared = problem.state(&x).unwrap();
    for at in [&x, &y] {
        shared.update(&robot, problem.points(), at);
        let values: Vec<f64> = terms.iter().map(|term| term.value(&shared)).collect();
        for (term, value) in terms.iter().zip(&values) {
            let alone = problem.state(at).unwrap();
            assert_eq!(*value, term.value(&alone), "a term's value on a shared state");
            let (mut kept, mut fresh) = (ConvexModel::new(robot.dof(), T), ConvexModel::new(robot.dof(), T));
            term.convexify(&shared, 1.0, &mut kept);
            term.convexify(&alone, 1.0, &mut fresh);
            assert_eq!(kept.gradient_at_zero(), fresh.gradient_at_zero(), "a term's model on a shared state");
        }
        assert!(values.iter().all(|&v| v > 0.0) && values[0] != values[1], "both terms active, and apart: {values:?}");
    }
}
