//! Robot-model benchmarks: forward kinematics of every iiwa link with one point Jacobian, and a
//! link-obstacle signed distance with its joint gradient.
//! Targets: each under 1 microsecond. Run: `cargo bench --bench robot`.

use std::hint::black_box;

use comoto_core::{Obstacle, Robot, Shape};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Matrix6xX, Point3, Vector3};

/// Seeded configurations, made outside the timed loops.
fn configurations(robot: &Robot, n: usize) -> Vec<Vec<f64>> {
    let mut state = 42u64;
    let mut uniform = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| robot.joints().iter().map(|j| j.lower + (j.upper - j.lower) * uniform()).collect()).collect()
}

fn kinematics(c: &mut Criterion) {
    let robot = Robot::iiwa14();
    let qs = configurations(&robot, 64);
    let tool = robot.link_index("tool0").unwrap();
    let mut frames = vec![Isometry3::identity(); robot.links().len()];
    let mut jacobian = Matrix6xX::zeros(robot.dof());
    let point = Point3::new(0.0, 0.0, 0.05);
    let mut i = 0;
    c.bench_function("iiwa fk (all 9 links) + point jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            robot.fk_into(black_box(&qs[i]), &mut frames);
            robot.jacobian_into(&frames, tool, black_box(&point), &mut jacobian);
            black_box(&jacobian);
        })
    });
    c.bench_function("iiwa fk (all 9 links)", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            robot.fk_into(black_box(&qs[i]), &mut frames);
            black_box(&frames);
        })
    });
}

fn distance(c: &mut Criterion) {
    let robot = Robot::iiwa14();
    let qs = configurations(&robot, 64);
    let link = robot.link_index("link_5").unwrap();
    let obstacle = Obstacle::new(Shape::Box { half_extents: Vector3::new(0.2, 0.3, 0.1) }, Isometry3::new(Vector3::new(0.5, 0.0, 0.4), Vector3::new(0.0, 0.0, 0.3))).unwrap();
    let frames: Vec<_> = qs.iter().map(|q| robot.fk(q).unwrap()).collect();
    let mut gradient = vec![0.0; robot.dof()];
    let mut i = 0;
    c.bench_function("capsule-box signed distance + gradient", |b| {
        b.iter(|| {
            i = (i + 1) % frames.len();
            let sd = robot.signed_distance_into(black_box(&frames[i]), link, &obstacle).unwrap().unwrap();
            robot.distance_gradient_into(&frames[i], link, &sd, &mut gradient);
            black_box(&gradient);
        })
    });
}

criterion_group!(benches, kinematics, distance);
criterion_main!(benches);
