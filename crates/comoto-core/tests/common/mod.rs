//! Helpers shared by the integration tests.
#![allow(dead_code)]

/// A small seeded generator (SplitMix64), so tests need no extra dependency and are repeatable.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A configuration within the robot's limits.
    pub fn configuration(&mut self, robot: &comoto_core::Robot) -> Vec<f64> {
        robot.joints().iter().map(|j| self.range(j.lower.max(-3.0), j.upper.min(3.0))).collect()
    }
}

/// Central finite difference of `f` at `x` along coordinate `i`.
pub fn central_difference(f: impl Fn(&[f64]) -> f64, x: &[f64], i: usize, h: f64) -> f64 {
    let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
    plus[i] += h;
    minus[i] -= h;
    (f(&plus) - f(&minus)) / (2.0 * h)
}

/// `|a - b| <= rel * max(1, |a|, |b|)`.
pub fn assert_close(a: f64, b: f64, rel: f64, what: &str) {
    let scale = 1f64.max(a.abs()).max(b.abs());
    assert!((a - b).abs() <= rel * scale, "{what}: {a} vs {b} (diff {:e})", (a - b).abs());
}

/// The CoMOTO paper's start and far goal of the iiwa (spec 8.1), and the limits its runs used
/// (the start breaks the description's limits on joints a4 and a6).
pub const Q_START: [f64; 7] = [-0.72404, -0.34790, 2.83039, -2.54033, 1.33296, 2.75962, 0.85058];
pub const Q_FAR: [f64; 7] = [-0.39022, 1.75010, 0.84033, -0.22925, 2.85069, -1.41703, -0.35669];

pub fn paper_limits() -> comoto_core::Limits {
    let tau = std::f64::consts::TAU;
    comoto_core::Limits { lower: vec![-tau; 7], upper: vec![tau; 7], velocity: None, acceleration: None }
}

/// A person reaching across the robot's path, in the robot's base frame: the right palm moves
/// from beside the table to (0.49, 0.26, 0.13) in the first second and stays; the rest of the
/// body follows the CoMOTO skeleton's offsets. Covariances grow with time.
pub fn reaching_person(n_timesteps: usize) -> comoto_core::HumanPrediction {
    let times: Vec<f64> = (0..n_timesteps).map(|t| t as f64 * 0.1).collect();
    reaching_person_at(&times, n_timesteps as f64 * 0.1)
}

/// The scene of the paper's setup for `human` and the `nominal` waypoints: the person looks at
/// the target object beside the robot, and an observer weighs the far goal.
pub fn reaching_scene(human: comoto_core::HumanPrediction, nominal: Vec<f64>) -> comoto_core::Scene {
    use nalgebra::Vector3;
    comoto_core::Scene {
        human: std::sync::Arc::new(human),
        target_object: Vector3::new(0.5, 0.2, 0.08),
        candidate_goals: vec![Vector3::new(0.478, 0.0, 0.070)],
        nominal,
        clearance: None,
    }
}

/// [`reaching_person`] at `times` (s from the start of the reach), its variances growing by
/// their value at the start over `growth_s`.
pub fn reaching_person_at(times: &[f64], growth_s: f64) -> comoto_core::HumanPrediction {
    use nalgebra::{Matrix3, Vector3};
    let n_timesteps = times.len();
    let shoulder = Vector3::new(0.83, 0.90, 0.77);
    let (palm_from, palm_to) = (Vector3::new(0.66, 0.78, 0.18), Vector3::new(0.49, 0.26, 0.13));
    let (mut means, mut covariances) = (Vec::new(), Vec::new());
    for &t in times {
        let s = t.clamp(0.0, 1.0);
        let s = s * s * (3.0 - 2.0 * s);
        let palm = palm_from + (palm_to - palm_from) * s;
        let wrist = palm + (shoulder - palm) * 0.1;
        let elbow = shoulder + (palm - shoulder) * 0.5 + Vector3::new(0.0, 0.0, -0.1);
        let neck = shoulder + Vector3::new(0.2, 0.0, 0.0);
        let left_shoulder = neck + Vector3::new(0.2, 0.0, 0.0);
        let left_elbow = left_shoulder + Vector3::new(0.0, 0.0, -0.3);
        let left_wrist = left_elbow + Vector3::new(0.0, 0.0, -0.3);
        means.extend([
            shoulder, elbow, wrist, palm, neck, neck + Vector3::new(0.0, 0.0, 0.15), neck + Vector3::new(0.0, 0.0, -0.6),
            left_shoulder, left_elbow, left_wrist, left_wrist + Vector3::new(0.0, 0.0, -0.1),
        ]);
        let variance = 1.5e-3 * (1.0 + 2.0 * t / growth_s);
        covariances.extend(std::iter::repeat_n(Matrix3::from_diagonal(&Vector3::new(variance, variance * 1.2, variance * 0.8)), 11));
    }
    let names = comoto_core::human::SKELETON_JOINTS.iter().map(|s| s.to_string()).collect();
    comoto_core::HumanPrediction::new(n_timesteps, names, means, covariances).unwrap()
}
