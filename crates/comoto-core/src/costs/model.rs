//! The convex model of the objective around a trajectory `x`, as a function of the step `delta`:
//! `constant + g' delta + 1/2 delta' H delta + sum_k w_k max(0, c_k + a_k' delta)
//!  + sum_k w_k || c_k + J_k delta ||`.
//!
//! `H` is block-banded in time: a dense block per waypoint, and between waypoints `t` and `t + k`
//! (`0 < k <= BANDWIDTH`) a diagonal block, joint to joint, as finite-difference stencils couple
//! them. Keeping the coupling diagonal keeps the QP's factorization sparse. Steps are indexed like
//! `x`: `t * dof + j`.

use nalgebra::{DMatrix, Matrix3, Matrix3xX, Vector3};

/// How many waypoints apart two variables of a quadratic term may be.
pub const BANDWIDTH: usize = 2;

/// `w * max(0, constant + sum a_i delta_i)`.
#[derive(Debug, Clone)]
pub struct Hinge {
    /// Weight.
    pub weight: f64,
    /// Value of the hinge's argument at `delta = 0`.
    pub constant: f64,
    /// `(variable index, coefficient)`; the pattern of indices must not change between iterations.
    pub entries: Vec<(usize, f64)>,
}

impl Hinge {
    /// The hinge's argument, `constant + a . delta`, at step `delta`.
    pub fn argument(&self, delta: &[f64]) -> f64 {
        self.constant + self.entries.iter().map(|&(i, a)| a * delta[i]).sum::<f64>()
    }
}

/// `w * || constant + sum J_i delta_i ||` with 3-vectors `J_i`: a second-order cone.
#[derive(Debug, Clone)]
pub struct Norm {
    /// Weight.
    pub weight: f64,
    /// The vector at `delta = 0`.
    pub constant: Vector3<f64>,
    /// `(variable index, column)`; the pattern of indices must not change between iterations.
    pub entries: Vec<(usize, Vector3<f64>)>,
}

impl Norm {
    /// The norm's argument, `constant + sum J_i delta_i`, at step `delta`.
    pub fn argument(&self, delta: &[f64]) -> Vector3<f64> {
        self.entries.iter().fold(self.constant, |acc, (i, c)| acc + c * delta[*i])
    }
}

/// The convex model being assembled; see the module documentation.
#[derive(Debug, Clone)]
pub struct ConvexModel {
    dof: usize,
    n_timesteps: usize,
    /// The model's value at `delta = 0` apart from hinges and norms.
    pub constant: f64,
    /// `g`.
    pub gradient: Vec<f64>,
    /// The block of each waypoint.
    hessian: Vec<DMatrix<f64>>,
    /// Whether a term has written off the diagonal of each waypoint's block: the QP leaves the
    /// others' off-diagonal entries out of its sparsity pattern.
    dense: Vec<bool>,
    /// The diagonal of block `(t, t + k)` at `t * BANDWIDTH + k - 1`.
    coupling: Vec<Vec<f64>>,
    /// The hinge terms.
    pub hinges: Vec<Hinge>,
    /// The norm terms.
    pub norms: Vec<Norm>,
}

impl ConvexModel {
    /// An empty model for `n_timesteps` waypoints of `dof` joints.
    pub fn new(dof: usize, n_timesteps: usize) -> Self {
        Self {
            dof,
            n_timesteps,
            constant: 0.0,
            gradient: vec![0.0; dof * n_timesteps],
            hessian: vec![DMatrix::zeros(dof, dof); n_timesteps],
            dense: vec![false; n_timesteps],
            coupling: vec![vec![0.0; dof]; n_timesteps * BANDWIDTH],
            hinges: Vec::new(),
            norms: Vec::new(),
        }
    }

    /// Empties the model, keeping its buffers.
    pub fn clear(&mut self) {
        self.constant = 0.0;
        self.gradient.fill(0.0);
        self.hessian.iter_mut().for_each(|h| h.fill(0.0));
        self.dense.fill(false);
        self.coupling.iter_mut().for_each(|c| c.fill(0.0));
        self.hinges.clear();
        self.norms.clear();
    }

    /// Number of joints per waypoint.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of waypoints.
    pub fn n_timesteps(&self) -> usize {
        self.n_timesteps
    }

    /// The diagonal block `(t, t)` of `H`.
    pub fn hessian_block(&self, t: usize) -> &DMatrix<f64> {
        &self.hessian[t]
    }

    /// Whether block `(t, t)` may have entries off its diagonal.
    pub fn is_block_dense(&self, t: usize) -> bool {
        self.dense[t]
    }

    /// The diagonal of block `(t, t + k)` of `H`, `0 < k <= BANDWIDTH`.
    pub fn coupling(&self, t: usize, k: usize) -> &[f64] {
        &self.coupling[t * BANDWIDTH + k - 1]
    }

    /// Adds `weight * g' delta_t`.
    pub fn add_linear(&mut self, weight: f64, t: usize, g: impl IntoIterator<Item = f64>) {
        for (j, v) in g.into_iter().enumerate() {
            self.gradient[t * self.dof + j] += weight * v;
        }
    }

    /// Adds `weight * (value + g' J delta_t + 1/2 delta_t' J' H J delta_t)` for a function of a
    /// point of waypoint `t` with Jacobian `J` (3 x dof), given its value, gradient `g` and
    /// (positive semidefinite) Hessian `H` in the point's coordinates.
    pub fn add_point_quadratic(&mut self, weight: f64, t: usize, jacobian: &Matrix3xX<f64>, value: f64, g: &Vector3<f64>, h: &Matrix3<f64>) {
        self.constant += weight * value;
        self.add_linear(weight, t, jacobian.column_iter().map(|c| c.dot(g)));
        self.dense[t] = true;
        let block = &mut self.hessian[t];
        for (b, column_b) in jacobian.column_iter().enumerate() {
            let hb = h * column_b;
            for (a, column_a) in jacobian.column_iter().enumerate().take(b + 1) {
                let v = weight * column_a.dot(&hb);
                block[(a, b)] += v;
                if a != b {
                    block[(b, a)] += v;
                }
            }
        }
    }

    /// Adds `weight * || r0 + J delta_t ||^2` for a 3-vector residual (Gauss-Newton, exact in `r`).
    pub fn add_residual3(&mut self, weight: f64, t: usize, r0: &Vector3<f64>, jacobian: &Matrix3xX<f64>) {
        self.add_point_quadratic(weight, t, jacobian, r0.norm_squared(), &(2.0 * r0), &(2.0 * Matrix3::identity()));
    }

    /// Adds `weight * || sum_k c_k q_{t_k} ||^2` over every joint for the linear combination of
    /// waypoints `(t_k, c_k)` (exact: smoothness and velocity terms), given its value `r0` at `x`.
    pub fn add_waypoint_combination(&mut self, weight: f64, combination: &[(usize, f64)], r0: &[f64]) {
        self.constant += weight * r0.iter().map(|v| v * v).sum::<f64>();
        for &(ta, ca) in combination {
            self.add_linear(2.0 * weight * ca, ta, r0.iter().copied());
            for &(tb, cb) in combination.iter().filter(|(tb, _)| *tb >= ta) {
                assert!(tb - ta <= BANDWIDTH, "waypoints {ta} and {tb} are further apart than the band");
                for j in 0..self.dof {
                    if tb == ta {
                        self.hessian[ta][(j, j)] += 2.0 * weight * ca * cb;
                    } else {
                        self.coupling[ta * BANDWIDTH + tb - ta - 1][j] += 2.0 * weight * ca * cb;
                    }
                }
            }
        }
    }

    /// Whether every value of the model is finite (a term undefined at the linearization point
    /// would give the subproblem NaN).
    pub fn is_finite(&self) -> bool {
        self.constant.is_finite()
            && self.gradient.iter().all(|v| v.is_finite())
            && self.hessian.iter().all(|b| b.iter().all(|v| v.is_finite()))
            && self.coupling.iter().all(|c| c.iter().all(|v| v.is_finite()))
    }

    /// Adds a hinge `weight * max(0, constant + a' delta)`.
    pub fn add_hinge(&mut self, hinge: Hinge) {
        self.hinges.push(hinge);
    }

    /// Adds a norm `weight * || constant + J delta ||`.
    pub fn add_norm(&mut self, norm: Norm) {
        self.norms.push(norm);
    }

    /// The model's value at step `delta`.
    pub fn value_at(&self, delta: &[f64]) -> f64 {
        let mut value = self.constant + self.gradient.iter().zip(delta).map(|(g, d)| g * d).sum::<f64>();
        let dof = self.dof;
        for t in 0..self.n_timesteps {
            let da = &delta[t * dof..(t + 1) * dof];
            let block = &self.hessian[t];
            value += 0.5 * (0..dof).map(|a| (0..dof).map(|b| da[a] * block[(a, b)] * da[b]).sum::<f64>()).sum::<f64>();
            // Each coupling block stands for both (t, t+k) and its transpose.
            for k in 1..=BANDWIDTH.min(self.n_timesteps - 1 - t) {
                let db = &delta[(t + k) * dof..(t + k + 1) * dof];
                value += self.coupling(t, k).iter().enumerate().map(|(j, c)| da[j] * c * db[j]).sum::<f64>();
            }
        }
        for h in &self.hinges {
            value += h.weight * h.argument(delta).max(0.0);
        }
        for n in &self.norms {
            value += n.weight * n.argument(delta).norm();
        }
        value
    }

    /// The model's gradient at `delta = 0` (a subgradient where a hinge or norm is not smooth):
    /// the gradient of the costs it models.
    pub fn gradient_at_zero(&self) -> Vec<f64> {
        let mut gradient = self.gradient.clone();
        for h in self.hinges.iter().filter(|h| h.constant > 0.0) {
            for &(i, a) in &h.entries {
                gradient[i] += h.weight * a;
            }
        }
        for n in self.norms.iter().filter(|n| n.constant.norm() > 0.0) {
            let unit = n.constant.normalize();
            for (i, c) in &n.entries {
                gradient[*i] += n.weight * unit.dot(c);
            }
        }
        gradient
    }
}
