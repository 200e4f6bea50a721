//! Forward kinematics and Jacobians of the built-in iiwa: known poses, and every Jacobian against
//! central finite differences of the forward kinematics.

mod common;

use common::{Rng, assert_close, central_difference};
use comoto_core::Robot;
use nalgebra::{Matrix6xX, Point3};

const Q_START: [f64; 7] = [-0.72404, -0.34790, 2.83039, -2.54033, 1.33296, 2.75962, 0.85058];
const Q_FAR: [f64; 7] = [-0.39022, 1.75010, 0.84033, -0.22925, 2.85069, -1.41703, -0.35669];
const Q_NEAR: [f64; 7] = [0.04506, 1.02966, -0.05633, -1.80249, 0.14645, 0.34061, -0.12291];

#[test]
fn iiwa_structure() {
    let robot = Robot::iiwa14();
    assert_eq!(robot.dof(), 7);
    let names: Vec<_> = robot.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6", "joint_a7"]);
    let links: Vec<_> = robot.links().iter().map(|l| l.name.as_str()).collect();
    assert_eq!(links, ["base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "link_7", "tool0"]);
    assert!(robot.links().iter().take(8).all(|l| l.colliders.len() == 1));
}

#[test]
fn iiwa_tool_positions_match_the_published_values() {
    // Base-frame end-effector positions given in the CoMOTO spec (to the millimetre).
    let robot = Robot::iiwa14();
    let tool = robot.link_index("tool0").unwrap();
    for (q, expected) in [(Q_START, [-0.155, 0.141, 0.476]), (Q_FAR, [0.752, -0.164, 0.052]), (Q_NEAR, [0.478, 0.000, 0.070])] {
        let p = robot.fk(&q).unwrap()[tool].translation.vector;
        for k in 0..3 {
            assert!((p[k] - expected[k]).abs() < 1.5e-3, "{q:?}: {p} vs {expected:?}");
        }
    }
    // At zero the arm stands straight up: 0.36 + 0.42 + 0.40 + 0.126.
    let p = robot.fk(&[0.0; 7]).unwrap()[tool].translation.vector;
    assert_close(p.z, 1.306, 1e-12, "height at zero");
    assert_close(p.x, 0.0, 1e-12, "x at zero");
}

#[test]
fn jacobians_match_finite_differences() {
    let robot = Robot::iiwa14();
    let mut rng = Rng::new(7);
    let mut jac = Matrix6xX::zeros(7);
    for _ in 0..50 {
        let q = rng.configuration(&robot);
        let link = 1 + (rng.uniform() * 8.0) as usize;
        let point = Point3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), rng.range(-0.1, 0.2));
        let frames = robot.fk(&q).unwrap();
        robot.jacobian_into(&frames, link, &point, &mut jac);
        let rotation = frames[link].rotation;
        for j in 0..7 {
            for k in 0..3 {
                let position = |x: &[f64]| (robot.fk(x).unwrap()[link] * point)[k];
                assert_close(jac[(k, j)], central_difference(position, &q, j, 1e-6), 1e-6, "linear");
                // Angular velocity: the rotation vector of R(q + h e_j) R(q)^T per unit h.
                let angle = |x: &[f64]| (robot.fk(x).unwrap()[link].rotation * rotation.inverse()).scaled_axis()[k];
                assert_close(jac[(3 + k, j)], central_difference(angle, &q, j, 1e-6), 1e-6, "angular");
            }
        }
    }
}

#[test]
fn checked_calls_refuse_bad_configurations() {
    let robot = Robot::iiwa14();
    assert!(robot.fk(&[0.0; 6]).unwrap_err().to_string().contains("expected 7 joint values, got 6"));
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert!(robot.fk(&q).unwrap_err().to_string().contains("joint 3 ('joint_a4') is NaN"));
    assert!(robot.jacobian(&[0.0; 7], 99, &Point3::origin()).is_err());
    assert!(robot.link_index("hand").unwrap_err().to_string().contains("link_7"));
}

#[test]
fn ik_recovers_reachable_poses_within_the_limits_and_reports_unreachable_ones() {
    let robot = Robot::iiwa14();
    let tool = robot.link_index("tool0").unwrap();
    let settings = comoto_core::IkSettings::default();
    let mut rng = Rng::new(11);
    for _ in 0..30 {
        let target = robot.fk(&rng.configuration(&robot)).unwrap()[tool];
        let q0 = rng.configuration(&robot);
        let result = robot.ik(&target, &q0, tool, &settings).unwrap();
        assert!(result.converged, "{result:?}");
        let reached = robot.fk(&result.q).unwrap()[tool];
        assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9);
        assert!(reached.rotation.angle_to(&target.rotation) < 1e-9);
        assert!(result.q.iter().zip(robot.joints()).all(|(q, j)| *q >= j.lower && *q <= j.upper));
    }
    // 2 m away: beyond the arm's 1.3 m reach.
    let far = nalgebra::Isometry3::translation(2.0, 0.0, 0.5);
    let result = robot.ik(&far, &[0.0; 7], tool, &comoto_core::IkSettings { restarts: 2, ..Default::default() }).unwrap();
    assert!(!result.converged && result.position_error > 0.6);
    let nan = nalgebra::Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert!(robot.ik(&nan, &[0.0; 7], tool, &settings).unwrap_err().to_string().starts_with("pose:"));
}
