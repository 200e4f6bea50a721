//! The CoMOTO solve over a seeded problem suite with the iiwa's real limits in force (the URDF's
//! position and velocity limits): 100 problems at T = 20 (dt = 0.1 s) and 20 at T = 100
//! (dt = 0.02 s). Each draws a start and a goal within the position limits that the velocity
//! limits allow within the horizon (no joint needs more than 60 % of it at its speed limit), and a
//! person reaching across the robot's path, shifted by up to 15 cm. Prints the median, p95 and max
//! solve time (for each problem, the median of its times in 3 passes over the suite), iterations,
//! subproblems, the shares of time in the subproblems and in Clarabel (the rest of a subproblem is
//! its guesses of the active rows), and of problems converged. Targets at T = 20: median <= 2 ms,
//! p95 <= 5 ms, max <= 15 ms; at T = 100: median <= 20 ms. Then five receding-horizon ticks in a
//! row after each T = 20 plan ([`replans`]). The Python runner `benches/suite.py` adds predicted
//! people, obstacles and a tight-tolerance quality reference.
//! Run: `cargo bench --bench suite [-- --seed N]` (seed 7 by default).

#[path = "../crates/comoto-core/tests/common/mod.rs"]
mod common;

use std::sync::Arc;

use common::{Rng, reaching_person_at, reaching_scene};
use comoto_core::{HumanPrediction, Limits, Planner, PlannerSettings, Robot, Scene, ScoResult, Weights};
use nalgebra::Vector3;

struct Problem {
    start: Vec<f64>,
    goal: Vec<f64>,
    scene: Scene,
    offset: Vector3<f64>,
}

/// `reaching_person` at `times` over a horizon of `horizon_s`, moved by `offset`.
fn shifted_person(times: &[f64], horizon_s: f64, offset: Vector3<f64>) -> HumanPrediction {
    let n = times.len();
    let person = reaching_person_at(times, horizon_s);
    let joints = person.n_joints();
    let means = (0..n * joints).map(|k| person.mean(k / joints, k % joints) + offset).collect();
    let covariances = (0..n * joints).map(|k| *person.covariance(k / joints, k % joints)).collect();
    HumanPrediction::new(n, person.joint_names().to_vec(), means, covariances).unwrap()
}

fn suite(planner: &Planner, count: usize, seed: u64) -> Vec<Problem> {
    let robot = planner.robot();
    let limits = Limits::of(robot);
    let velocity = limits.velocity.clone().unwrap();
    let n = planner.settings().n_timesteps;
    let horizon = (n - 1) as f64 * planner.settings().dt_s;
    let mut rng = Rng::new(seed);
    let mut problems = Vec::new();
    while problems.len() < count {
        let draw = |rng: &mut Rng| -> Vec<f64> {
            (0..robot.dof()).map(|j| {
                let margin = 0.05 * (limits.upper[j] - limits.lower[j]);
                rng.range(limits.lower[j] + margin, limits.upper[j] - margin)
            }).collect()
        };
        let (start, goal) = (draw(&mut rng), draw(&mut rng));
        if (0..robot.dof()).any(|j| (goal[j] - start[j]).abs() > 0.6 * horizon * velocity[j]) {
            continue;
        }
        let offset = Vector3::new(rng.range(-0.15, 0.15), rng.range(-0.15, 0.15), rng.range(-0.15, 0.15));
        let nominal = planner.nominal(start.clone(), goal.clone(), &[]).unwrap();
        let times: Vec<f64> = (0..n).map(|k| k as f64 * 0.1).collect();
        let scene = reaching_scene(shifted_person(&times, n as f64 * 0.1, offset), nominal.trajectory);
        problems.push(Problem { start, goal, scene, offset });
    }
    problems
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((p / 100.0) * (sorted.len() - 1) as f64).round() as usize]
}

/// Ticks of a receding-horizon loop at 20 Hz after each problem's plan, [`TICKS`] in a row:
/// at each the robot is 50 ms further along the last plan and moving, the horizon 50 ms shorter
/// (waypoints about as far apart, the goal at the same time) and the person re-predicted 1 cm
/// further on; solved warm (from the last plan moved on by 50 ms, as `comoto.RecedingHorizon`
/// does) and, at the first tick, cold (from the nominal). The first tick follows a plan made from
/// rest; the later ones follow a tick, as a running loop's do. Target: warm median <= 1 ms.
/// rt-comoto, the CoMOTO authors' real-time follow-up, takes 318 ms per solve.
fn replans(robot: &Arc<Robot>, planner: &Planner, problems: &[Problem]) {
    const PERIOD: f64 = 0.05;
    const TICKS: usize = 5;
    let (n, dt, dof) = (planner.settings().n_timesteps, planner.settings().dt_s, robot.dof());
    let grids: Vec<(Planner, Vec<f64>)> = (1..=TICKS)
        .map(|k| {
            let remaining = (n - 1) as f64 * dt - k as f64 * PERIOD;
            let m = ((remaining / dt - 1e-9).ceil() as usize + 1).min(n);
            let step = remaining / (m - 1) as f64;
            let next = Planner::new(robot.clone(), PlannerSettings { n_timesteps: m, dt_s: step, ..Default::default() }).unwrap();
            (next, (0..m).map(|i| k as f64 * PERIOD + i as f64 * step).collect())
        })
        .collect();
    let rest = vec![0.0; dof];
    let (mut first, mut later, mut cold) = (Samples::default(), Samples::default(), Samples::default());
    for p in problems {
        let plan = planner.plan(p.start.clone(), p.goal.clone(), &p.scene, &Weights::default(), &[]).unwrap();
        // The last plan: waypoints, their spacing, its start time and start velocity.
        let (mut last, mut last_dt, mut last_start, mut last_velocity) = (plan.trajectory, dt, 0.0, rest.clone());
        for (k, (next, times)) in grids.iter().enumerate() {
            let since_last: Vec<f64> = times.iter().map(|t| t - last_start).collect();
            let (initial, velocities) = comoto_core::spline::sample(&last, dof, last_dt, &last_velocity, &since_last);
            let (state, velocity) = (initial[..dof].to_vec(), velocities[..dof].to_vec());
            let (nominal, _) = comoto_core::spline::sample(&p.scene.nominal, dof, dt, &rest, times);
            let scene = Scene {
                human: Arc::new(shifted_person(times, n as f64 * 0.1, p.offset + Vector3::new(0.01 * (k + 1) as f64, 0.0, 0.0))),
                target_object: p.scene.target_object,
                candidate_goals: p.scene.candidate_goals.clone(),
                nominal,
                clearance: None,
            };
            let solve = |from: &[f64]| {
                let runs: Vec<_> = (0..3)
                    .map(|_| next.plan_from(state.clone(), Some(velocity.clone()), p.goal.clone(), &scene, &Weights::default(), &[], Some(from)).unwrap())
                    .collect();
                let mut run_times: Vec<f64> = runs.iter().map(|r| r.timings.total_s * 1e3).collect();
                run_times.sort_by(f64::total_cmp);
                (run_times[1], runs.into_iter().next().unwrap())
            };
            if k == 0 {
                let (time, result) = solve(&scene.nominal);
                cold.push(time, &result);
            }
            let (time, result) = solve(&initial);
            if k == 0 { &mut first } else { &mut later }.push(time, &result);
            (last, last_dt, last_start, last_velocity) = (result.trajectory, next.settings().dt_s, times[0], velocity);
        }
    }
    let m = grids[0].1.len();
    println!(
        "replan 50 ms on (T = {m}), {} problems: warm median {}; cold median {:.2} ms, {:.0} subproblems; rt-comoto's 318 ms is {:.0}x the warm median",
        problems.len(), first.summary(), cold.median(), cold.median_subproblems(), 318.0 / first.median()
    );
    println!("  each of the next {} ticks, after a tick: warm median {}; rt-comoto's 318 ms is {:.0}x", TICKS - 1, later.summary(), 318.0 / later.median());
}

/// Solve times (ms) and subproblems of replans.
#[derive(Default)]
struct Samples {
    times: Vec<f64>,
    subproblems: Vec<f64>,
    converged: usize,
}

impl Samples {
    fn push(&mut self, time: f64, result: &ScoResult) {
        self.times.push(time);
        self.subproblems.push(result.qp_solves as f64);
        self.converged += result.status.is_success() as usize;
    }

    fn sorted(v: &[f64]) -> Vec<f64> {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v
    }

    fn median(&self) -> f64 {
        percentile(&Self::sorted(&self.times), 50.0)
    }

    fn median_subproblems(&self) -> f64 {
        percentile(&Self::sorted(&self.subproblems), 50.0)
    }

    fn summary(&self) -> String {
        let times = Self::sorted(&self.times);
        format!(
            "{:.2} ms, p95 {:.2} ms, max {:.2} ms, {:.0} subproblems, {:.0} % converged",
            percentile(&times, 50.0), percentile(&times, 95.0), times[times.len() - 1], self.median_subproblems(),
            100.0 * self.converged as f64 / times.len() as f64
        )
    }
}

/// The suite's seed: `--seed N` after `--`, 7 by default.
fn seed_argument() -> u64 {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == "--seed") {
        Some(k) => args.get(k + 1).and_then(|v| v.parse().ok()).unwrap_or_else(|| {
            eprintln!("--seed: expected a non-negative integer");
            std::process::exit(2)
        }),
        None => 7,
    }
}

fn main() {
    let seed = seed_argument();
    let robot = Arc::new(Robot::iiwa14());
    for (n, dt, count) in [(20, 0.1, 100), (100, 0.02, 20)] {
        let planner = Planner::new(robot.clone(), PlannerSettings { n_timesteps: n, dt_s: dt, ..Default::default() }).unwrap();
        let problems = suite(&planner, count, seed);
        let (mut times, mut iterations, mut qps, mut converged) = (Vec::new(), Vec::new(), Vec::new(), 0);
        let (mut qp_s, mut clarabel_s, mut total_s) = (0.0, 0.0, 0.0);
        // Three passes over the suite, each problem's time the median of its three: problems
        // follow one another, as plans do, and no solve starts from the solvers of its own last run.
        let passes: Vec<Vec<ScoResult>> = (0..3)
            .map(|_| problems.iter().map(|p| planner.plan(p.start.clone(), p.goal.clone(), &p.scene, &Weights::default(), &[]).unwrap()).collect())
            .collect();
        for k in 0..problems.len() {
            let mut run_times: Vec<f64> = passes.iter().map(|pass| pass[k].timings.total_s).collect();
            run_times.sort_by(f64::total_cmp);
            let r = &passes[0][k];
            times.push(run_times[1] * 1e3);
            iterations.push(r.iterations as f64);
            qps.push(r.qp_solves as f64);
            qp_s += r.timings.qp_s;
            clarabel_s += r.timings.clarabel_s;
            total_s += r.timings.total_s;
            converged += r.status.is_success() as usize;
        }
        for v in [&mut times, &mut iterations, &mut qps] {
            v.sort_by(f64::total_cmp);
        }
        println!(
            "T = {n:>3}, {count} problems: solve median {:.2} ms, p95 {:.2} ms, max {:.2} ms; iterations {:.0}, subproblems {:.0} (medians); \
             subproblems {:.0} % of the time, Clarabel {:.0} %; {:.0} % converged",
            percentile(&times, 50.0), percentile(&times, 95.0), times[times.len() - 1], percentile(&iterations, 50.0), percentile(&qps, 50.0),
            100.0 * qp_s / total_s, 100.0 * clarabel_s / total_s, 100.0 * converged as f64 / count as f64
        );
        if n == 20 {
            replans(&robot, &planner, &problems);
        }
    }
}
