//! The convex subproblem of one SCO step, assembled sparse for Clarabel. While the sparsity
//! pattern stays the same the solver is kept and only its values change between steps.
//!
//! The trust region is proximal: the objective gains `sum_i lambda_i delta_i^2 / 2` with
//! `lambda_i = max(|g_i|, 1e-2 max_k |g_k|) / s`, so that against a linear model each variable
//! moves by at most the trust size `s`, as in TrajOpt's box `|delta|_inf <= s`. This departs from
//! TrajOpt (and the spec) on purpose: a box puts two rows per variable in the subproblem and
//! every step on its boundary, and Clarabel then needs about ten interior-point iterations; with
//! no rows near their bounds it needs one or two. Joint limits are rows only for the variables
//! within reach of one ([`GUARD`] trust sizes), or that a step has pushed past one; once guarded,
//! a variable stays so for the rest of the solve, which keeps the pattern.
//!
//! Variables: the steps of the free waypoints (1..T-1; the start and goal are fixed), then one
//! slack per hinge and one per norm. Rows, in cone order: the joint limits of guarded variables,
//! joint velocity limits, hinges (`a' delta - s <= -c`, `-s <= 0`), then a second-order cone
//! `(s, c + J delta)` per norm.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::costs::{BANDWIDTH, ConvexModel};
use crate::problem::Problem;

/// A variable's joint limits become rows of the subproblem once it is within this many trust
/// sizes of one.
const GUARD: f64 = 2.0;

/// A sparsity pattern in CSC form and where each assembled entry goes in it (duplicates add up).
struct Pattern {
    matrix: CscMatrix<f64>,
    slot: Vec<usize>,
    rows: Vec<usize>,
    cols: Vec<usize>,
}

impl Pattern {
    fn new(m: usize, n: usize, rows: &[usize], cols: &[usize]) -> Self {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&k| (cols[k], rows[k]));
        let mut colptr = vec![0; n + 1];
        let (mut rowval, mut slot) = (Vec::new(), vec![0; rows.len()]);
        let mut last = None;
        for &k in &order {
            if last != Some((cols[k], rows[k])) {
                rowval.push(rows[k]);
                colptr[cols[k] + 1] += 1;
                last = Some((cols[k], rows[k]));
            }
            slot[k] = rowval.len() - 1;
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        let nnz = rowval.len();
        Self { matrix: CscMatrix::new(m, n, colptr, rowval, vec![0.0; nnz]), slot, rows: rows.to_vec(), cols: cols.to_vec() }
    }

    /// Whether triplets at these positions fit this pattern.
    fn matches(&self, m: usize, rows: &[usize], cols: &[usize]) -> bool {
        self.matrix.m == m && self.rows == rows && self.cols == cols
    }

    fn scatter(&mut self, values: &[f64]) {
        self.matrix.nzval.fill(0.0);
        for (k, v) in values.iter().enumerate() {
            self.matrix.nzval[self.slot[k]] += v;
        }
    }
}

/// Triplets of a matrix being assembled.
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
}

impl Triplets {
    fn clear(&mut self) {
        self.rows.clear();
        self.cols.clear();
        self.values.clear();
    }

    fn push(&mut self, row: usize, col: usize, value: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.values.push(value);
    }
}

/// The outcome of one QP solve.
pub(crate) enum QpOutcome {
    /// The step for every waypoint (zero at the fixed ones), indexed like the trajectory.
    Step(Vec<f64>),
    /// Clarabel did not solve the subproblem.
    Failed(SolverStatus),
}

/// The reusable subproblem of a [`Problem`].
pub(crate) struct Qp {
    dof: usize,
    n_timesteps: usize,
    n_free: usize,
    p: Triplets,
    a: Triplets,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    patterns: Option<(Pattern, Pattern)>,
    solver: Option<DefaultSolver<f64>>,
    settings: DefaultSettings<f64>,
    /// Free variables whose joint limits are rows.
    guarded: Vec<bool>,
}

impl Qp {
    pub fn new(problem: &Problem, max_iter: u32) -> Self {
        let dof = problem.robot().dof();
        let n_timesteps = problem.n_timesteps();
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(max_iter)
            .tol_gap_abs(1e-7)
            .tol_gap_rel(1e-7)
            .tol_feas(1e-7)
            // Refinement, on by default, about doubles the cost of an interior-point iteration
            // here and changes no step beyond the tolerances.
            .iterative_refinement_enable(false)
            .build()
            .expect("valid Clarabel settings");
        Self {
            dof,
            n_timesteps,
            n_free: (n_timesteps - 2) * dof,
            p: Triplets::default(),
            a: Triplets::default(),
            q: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            patterns: None,
            solver: None,
            settings,
            guarded: vec![false; (n_timesteps - 2) * dof],
        }
    }

    /// Column of trajectory index `i`, or `None` at the fixed waypoints.
    fn column(&self, i: usize) -> Option<usize> {
        let t = i / self.dof;
        (t > 0 && t + 1 < self.n_timesteps).then(|| i - self.dof)
    }

    /// Minimizes `model` plus the proximal term of trust size `trust` over steps from `x` that
    /// respect the problem's limits.
    pub fn solve(&mut self, problem: &Problem, model: &ConvexModel, x: &[f64], trust: f64) -> QpOutcome {
        let (dof, n_free) = (self.dof, self.n_free);
        let limits = problem.limits();
        for i in 0..n_free {
            let (j, xi) = (i % dof, x[dof + i]);
            self.guarded[i] |= limits.upper[j] - xi < GUARD * trust || xi - limits.lower[j] < GUARD * trust;
        }
        loop {
            let step = match self.solve_guarded(problem, model, x, trust) {
                Ok(step) => step,
                Err(status) => return QpOutcome::Failed(status),
            };
            // An unguarded variable pushed past a limit is guarded and the step solved again.
            let mut overshoot = false;
            for (i, guarded) in self.guarded.iter_mut().enumerate().filter(|(_, g)| !**g) {
                let (j, next) = (i % dof, x[dof + i] + step[dof + i]);
                if next > limits.upper[j] || next < limits.lower[j] {
                    *guarded = true;
                    overshoot = true;
                }
            }
            if !overshoot {
                return QpOutcome::Step(step);
            }
        }
    }

    fn solve_guarded(&mut self, problem: &Problem, model: &ConvexModel, x: &[f64], trust: f64) -> Result<Vec<f64>, SolverStatus> {
        self.assemble(problem, model, x, trust);
        let n_vars = self.q.len();
        let m = self.b.len();
        // Terms may come and go between iterations (collision pairs near enough to matter): the
        // solver is rebuilt only when the pattern changes.
        let structure_changed = match &self.patterns {
            Some((p, a)) => !p.matches(n_vars, &self.p.rows, &self.p.cols) || !a.matches(m, &self.a.rows, &self.a.cols),
            None => true,
        };
        if structure_changed {
            let p = Pattern::new(n_vars, n_vars, &self.p.rows, &self.p.cols);
            let a = Pattern::new(m, n_vars, &self.a.rows, &self.a.cols);
            self.patterns = Some((p, a));
            self.solver = None;
        }
        let (p, a) = self.patterns.as_mut().expect("patterns are built");
        p.scatter(&self.p.values);
        a.scatter(&self.a.values);
        let updated = self.solver.as_mut().is_some_and(|s| {
            s.update_P(&p.matrix.nzval).is_ok() && s.update_q(&self.q).is_ok() && s.update_A(&a.matrix.nzval).is_ok() && s.update_b(&self.b).is_ok()
        });
        if !updated {
            let solver = DefaultSolver::new(&p.matrix, &self.q, &a.matrix, &self.b, &self.cones, self.settings.clone());
            self.solver = Some(solver.map_err(|_| SolverStatus::NumericalError)?);
        }
        let solver = self.solver.as_mut().expect("solver is built");
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let mut step = vec![0.0; self.n_timesteps * self.dof];
                step[self.dof..self.dof + self.n_free].copy_from_slice(&solver.solution.x[..self.n_free]);
                Ok(step)
            }
            status => Err(status),
        }
    }

    fn assemble(&mut self, problem: &Problem, model: &ConvexModel, x: &[f64], trust: f64) {
        let (dof, n) = (self.dof, self.n_timesteps);
        let n_free = self.n_free;
        let n_hinges = model.hinges.len();
        self.p.clear();
        self.a.clear();
        self.q.clear();
        self.b.clear();
        self.cones.clear();

        // Objective: the banded Hessian's upper triangle over free waypoints, every entry the
        // terms can write kept (zero or not), so that the pattern stays the same between steps.
        for t in 1..n - 1 {
            let block = model.hessian_block(t);
            let dense = model.is_block_dense(t);
            for c in 0..dof {
                for r in (0..=c).filter(|&r| dense || r == c) {
                    self.p.push((t - 1) * dof + r, (t - 1) * dof + c, block[(r, c)]);
                }
            }
            for k in 1..=BANDWIDTH.min(n - 2 - t) {
                for (j, value) in model.coupling(t, k).iter().enumerate() {
                    self.p.push((t - 1) * dof + j, (t + k - 1) * dof + j, *value);
                }
            }
        }
        // The proximal trust term, scaled by the model's (sub)gradient.
        let gradient = model.gradient_at_zero();
        let free = &gradient[dof..dof + n_free];
        let largest = free.iter().fold(0.0_f64, |a, g| a.max(g.abs()));
        let floor = if largest > 0.0 { 1e-2 * largest } else { 1.0 };
        for (i, g) in free.iter().enumerate() {
            self.p.push(i, i, g.abs().max(floor) / trust);
        }
        self.q.extend_from_slice(&model.gradient[dof..dof + n_free]);
        self.q.extend(model.hinges.iter().map(|h| h.weight));
        self.q.extend(model.norms.iter().map(|s| s.weight));

        let limits = problem.limits();
        let mut row = 0;
        for i in (0..n_free).filter(|&i| self.guarded[i]) {
            let (j, xi) = (i % dof, x[dof + i]);
            self.a.push(row, i, 1.0);
            self.b.push((limits.upper[j] - xi).max(0.0));
            self.a.push(row + 1, i, -1.0);
            self.b.push((xi - limits.lower[j]).max(0.0));
            row += 2;
        }
        // |x_{t+1} + d_{t+1} - x_t - d_t| <= v dt.
        if let Some(v) = &limits.velocity {
            for t in 0..n - 1 {
                for (j, v_max) in v.iter().enumerate() {
                    let (a, b) = (t * dof + j, (t + 1) * dof + j);
                    let reach = v_max * problem.dt_s();
                    let gap = x[b] - x[a];
                    for (sign, bound) in [(1.0, reach - gap), (-1.0, reach + gap)] {
                        if let Some(c) = self.column(b) {
                            self.a.push(row, c, sign);
                        }
                        if let Some(c) = self.column(a) {
                            self.a.push(row, c, -sign);
                        }
                        self.b.push(bound);
                        row += 1;
                    }
                }
            }
        }
        for (k, h) in model.hinges.iter().enumerate() {
            let slack = n_free + k;
            for &(i, coefficient) in &h.entries {
                if let Some(c) = self.column(i) {
                    self.a.push(row, c, coefficient);
                }
            }
            self.a.push(row, slack, -1.0);
            self.b.push(-h.constant);
            self.a.push(row + 1, slack, -1.0);
            self.b.push(0.0);
            row += 2;
        }
        self.cones.push(SupportedConeT::NonnegativeConeT(row));
        for (k, s) in model.norms.iter().enumerate() {
            self.a.push(row, n_free + n_hinges + k, -1.0);
            self.b.push(0.0);
            for &(i, column) in &s.entries {
                if let Some(c) = self.column(i) {
                    for r in 0..3 {
                        self.a.push(row + 1 + r, c, -column[r]);
                    }
                }
            }
            self.b.extend(s.constant.iter().copied());
            self.cones.push(SupportedConeT::SecondOrderConeT(4));
            row += 4;
        }
    }
}
