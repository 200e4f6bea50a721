//! The CoMOTO solve on the paper's setup (iiwa, spec 8.1 start and far goal, a person reaching
//! across the robot's path; 11 body joints, all five costs) at T = 20, 50 and 100, and the nominal
//! planner around a box. Target: the T = 20 solve under 5 ms on one core.
//! Run: `cargo bench --bench sco`.

#[path = "../crates/comoto-core/tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::sync::Arc;

use common::{Q_FAR, Q_START, paper_limits, reaching_person, reaching_scene};
use comoto_core::{Obstacle, Planner, PlannerSettings, Robot, Shape, Weights};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, Vector3};

fn planner(n_timesteps: usize) -> Planner {
    let settings = PlannerSettings { n_timesteps, limits: Some(paper_limits()), ..Default::default() };
    Planner::new(Arc::new(Robot::iiwa14()), settings).unwrap()
}

fn comoto(c: &mut Criterion) {
    let mut group = c.benchmark_group("comoto solve");
    group.sample_size(20);
    for n in [20, 50, 100] {
        let planner = planner(n);
        let nominal = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), &[]).unwrap();
        let scene = reaching_scene(reaching_person(n), nominal.trajectory);
        let result = planner.plan(Q_START.to_vec(), Q_FAR.to_vec(), &scene, &Weights::default(), &[]).unwrap();
        println!(
            "T = {n}: {:?}, {} iterations, {} QPs; of {:.2} ms: convexify {:.2}, QP {:.2}, evaluate {:.2}",
            result.status, result.iterations, result.qp_solves, result.timings.total_s * 1e3,
            result.timings.convexify_s * 1e3, result.timings.qp_s * 1e3, result.timings.evaluate_s * 1e3
        );
        group.bench_function(format!("T = {n}"), |b| {
            b.iter(|| planner.plan(Q_START.to_vec(), Q_FAR.to_vec(), black_box(&scene), &Weights::default(), &[]).unwrap())
        });
    }
    group.finish();
}

fn nominal_around_a_box(c: &mut Criterion) {
    let mut group = c.benchmark_group("nominal around a box");
    group.sample_size(20);
    for n in [20, 40] {
        let planner = planner(n);
        // A 10 cm box on the straight line's end-effector path, halfway.
        let straight = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), &[]).unwrap().trajectory;
        let robot = planner.robot();
        let middle = robot.fk(&straight[n / 2 * 7..(n / 2 + 1) * 7]).unwrap()[robot.tip_link()].translation.vector;
        let obstacle = Obstacle::new(Shape::Box { half_extents: Vector3::new(0.05, 0.05, 0.05) }, Isometry3::translation(middle.x, middle.y, middle.z)).unwrap();
        let result = planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), std::slice::from_ref(&obstacle)).unwrap();
        println!("T = {n}: {:?}, {} iterations, {} QPs, {:.2} ms", result.status, result.iterations, result.qp_solves, result.timings.total_s * 1e3);
        group.bench_function(format!("T = {n}"), |b| {
            b.iter(|| planner.nominal(Q_START.to_vec(), Q_FAR.to_vec(), black_box(std::slice::from_ref(&obstacle))).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, comoto, nominal_around_a_box);
criterion_main!(benches);
