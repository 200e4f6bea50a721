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
