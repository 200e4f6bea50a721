//! The convex subproblem of one SCO step, assembled sparse for Clarabel. While the sparsity
//! pattern stays the same the solver is kept and only its values change between steps.
//!
//! The trust region is proximal: the objective gains `sum_i lambda_i delta_i^2 / 2` with
//! `lambda_i = max(|g_i| / s - h_ii, 1e-2 max_k |g_k| / s)`, `h_ii` the model's own curvature
//! along variable `i`, so that each variable alone moves by at most the trust size `s`, as in
//! TrajOpt's box `|delta|_inf <= s`, and by its Newton step where that is shorter. This departs
//! from TrajOpt (and the spec) on purpose: a box puts two rows per variable in the subproblem and
//! every step on its boundary, and Clarabel then needs about ten interior-point iterations; with
//! no rows near their bounds it needs one or two. Damping by the gradient alone (no `- h_ii`)
//! shortened the Newton steps too: on the suite (`benches/suite.py`) it took 15 % more
//! subproblems, and 7 % of the problems ended more than 0.5 % above a tight-tolerance solve
//! against 4 %.
//!
//! Limits hold for the spline through the waypoints (the `spline` module): they bound the control
//! points of every segment, linear in the waypoints: each side of each is a [`LimitRow`], built
//! once per problem. Position limits are rows only at the knots within [`GUARD`] of one, or that a
//! step has pushed past one, and only on that side; once guarded, a knot's side stays so for the
//! rest of the solve, which keeps the pattern.
//!
//! Most subproblems never reach Clarabel: their solution is found from a guess of the limit rows
//! active at it (those of the last subproblem's solution, then those the guess's step breaks) and
//! of the hinges held at their kinks, checked by the KKT conditions, with one factorization of the
//! objective's `P` (in band storage, the `band` module) and a few triangular solves
//! ([`Qp::solve`]'s first step). On the suite (`cargo bench --bench suite`, two runs beside the
//! build before) the T = 20 median went from 4.1 to 1.2-1.6 ms and the p95 from 8.4-8.9 to 5.7-6.3
//! ms; the ticks after a tick from 0.96 to 0.48-0.51 ms; T = 100 the same (30-41 against 38-39 ms).
//! Guessing the hinges too took the obstacle problems of `benches/suite.py` from a median of
//! 7.3-7.6 to 5.8-5.9 ms, and taking those their weights cannot hold at their kinks on their slopes
//! (a low penalty's constraint terms) its T = 20 p95 from 16.3-19.1 to 12.7-14.0 ms: of the
//! obstacle problems' 390 subproblems, 108 reach Clarabel against 175. A guess fails where many
//! rows change at once: a plan at its velocity limits over much of its path, with some 55 rows
//! active, can cycle.
//!
//! A model with no norms whose guesses fail goes to a primal active-set method
//! ([`Qp::active_set_step`]) on the same factorization, and on the rows the guesses built, before
//! Clarabel; once a guess has failed, the rest of the solve tries the method first
//! (`benches/suite.py`'s obstacle problems, where most guesses fail: 5 to 8 % faster, the same
//! steps): one row joins or leaves at a time, each step keeps every limit, and it cannot cycle
//! as the guesses can. On the suite (`cargo bench --bench suite`, two runs beside two without it)
//! the T = 20 p95 went from 6.0-6.2 to 3.7-3.9 ms and the max from 12.2-12.5 to 6.0-6.1 ms,
//! Clarabel's share of the time from 30 to 6 %, the median and T = 100 the same;
//! `benches/suite.py`'s problems without an obstacle from a p95 of 8.6 to 5.6 ms. Taking the
//! hinges too (flat, at their kinks, or on their slopes, as the guesses do) took the whole
//! T = 20 suite's p95 from 10.9-11.6 to 8.9-9.1 ms and its max from 30-31 to 25 ms (two runs
//! each, interleaved), the objectives as near the tight reference as before. Clarabel solves the
//! rest: a model with norms, a method that fails, and the long horizons'.
//!
//! While they iterate, the guesses and the active-set method look at the guarded limits alone,
//! as Clarabel does, and check the others (at least [`GUARD`] away at `x`) once they hold; a limit
//! found broken then is guarded for the rest of the solve, and the active-set method starts over.
//! (The guesses of subproblems too large for the method, at T = 100, watch every limit.)
//! `cargo bench --bench suite`, four runs beside the build before: T = 20 p95 2.3-2.8 -> 1.5-1.6
//! ms, max 3.2-3.6 -> 2.8-3.0 ms, Clarabel's share 7 -> 2 %, T = 100 within its noise;
//! `benches/suite.py`'s per-problem best of five, summed, 168-170 -> 152-157 ms (its obstacle
//! problems 74-76 -> 68-71 ms), the same subproblems, objectives equal to 4e-5 relative.
//!
//! Building a solver (equilibration, ordering, symbolic factorization) costs about half a
//! subproblem at T = 20 (330 us against some 600 us for its interior-point iterations). Each thread
//! keeps the last solver it built ([`SPARE`]) for the next subproblem of the same structure in
//! the same solve. A solver is not kept from one solve to the next ([`drop_spare_solver`]):
//! updated, it keeps the equilibration of the data it was built for, and its solutions differ
//! from a new one's at its tolerance, so that a solve's answer would depend on what the thread
//! solved before.
//!
//! Variables: the steps of the free waypoints (1..T-1; the start and goal are fixed), then one
//! slack per hinge and one per norm. Rows, in cone order: the guarded position limits, the
//! velocity and acceleration limits, hinges (`a' delta - s <= -c`, `-s <= 0`), then a
//! second-order cone `(s, c + J delta)` per norm.

use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use nalgebra::{DMatrix, DVector};
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::band::BandCholesky;
use crate::costs::{BANDWIDTH, ConvexModel};
use crate::problem::Problem;
use crate::spline;

/// A knot's position limits become rows of the subproblem once it is within this distance (rad or
/// m) of one. Guarding late and re-solving when a step overshoots is cheaper than carrying every
/// row, but a reach that grew with the trust size (half of it, at most 0.1) guarded new sides as
/// the trust grew, and each new side made Clarabel build a new solver. A fixed reach changes which
/// rows Clarabel sees, not the steps. `cargo bench --bench suite`, three runs beside four of the
/// grown reach: T = 20 the same (median 1.69-1.74 against 1.73-1.83 ms, p95 6.1-6.6 against
/// 6.1-6.4 ms); T = 100 p95 39-58 -> 31-32 ms and max 48-61 -> 40-41 ms, its median 22.5-24.0
/// (one run 29.7) -> 23.4-24.0 ms. 0.15 and 0.5 did no better. `benches/suite.py`: the same
/// steps, and times within the noise (four interleaved runs each).
const GUARD: f64 = 0.3;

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

/// Guesses of the active limits tried before a subproblem goes to Clarabel: on the suite's T = 20
/// problems, with no seed, 7 % of the right guesses were the seventh or eighth. With 8, 122 of the
/// core suite's 491 failed guesses at T = 20 ran out of them (the rest hit [`MAX_GUESSED`]); 12
/// (`cargo bench --bench suite`, four runs beside 8: T = 20 p95 5.8-6.8 against 6.0-11.5 ms, the
/// ticks' max 3.7-5.5 against 4.7-8.1 ms; `benches/suite.py`, two runs: T = 20 median 3.4 -> 2.9
/// ms, p95 20.4-21.1 -> 18.5-18.6 ms, max 36-38 -> 34 ms, T = 100 p95 168 -> 143 ms, the objectives
/// within the same band). 16 did no better.
const GUESSES: usize = 12;

/// ...each of at most this many rows: beyond, a guess costs more than it is likely to save. On
/// the suite (`cargo bench --bench suite`), 24 rows took the T = 20 median to 2.4 ms, 48 and 96 to
/// 1.1 ms, 200 to 1.2 ms with the p95 from 4.6-5.0 to 6.8 ms and T = 100 from 32 to 36 ms.
const MAX_GUESSED: usize = 64;

/// A guessed row counts as held this near past its bound (rad, or rad/s): rounding, far inside
/// the limit rows' margins.
const HELD: f64 = 1e-9;

/// A limit row this near its bound (rad, or rad/s) at Clarabel's solution counts as active there,
/// and is guessed active in the next subproblem. An interior point stops with its active rows'
/// slacks at its duality gap over their multipliers, which at the gap tolerance above is up to
/// about 1e-4. At 1e-6 the next guess missed such rows, and its steps broke more of the others:
/// 702 of the core suite's 5954 guesses failed on [`MAX_GUESSED`] against 640 of 5930
/// (`cargo bench --bench suite`, six runs beside four of 1e-6: T = 20 p95 5.5-5.8 -> 5.2-5.4 ms,
/// max 9.2-9.3 -> 7.7-8.1 ms; 1e-3 did no better than 1e-6; `benches/suite.py` the same times,
/// the T = 100 objectives at most 0.18 % above the reference against 0.40 %).
const ACTIVE: f64 = 1e-4;

/// A hinge whose argument is at least this much (m, a distance) below zero at the linearization
/// point is first guessed at its kink, not flat: one the last step put at its kink comes back
/// relinearized a little off it. `benches/suite.py`, two runs beside two of 0: T = 20 p95
/// 15.0-15.6 -> 11.6-11.9 ms, max 34.5-35.0 -> 33.4-35.0 ms, T = 100 the same, the objectives
/// within the same band of the reference. 1 and 3 mm did as well at T = 20 but took more
/// subproblems at T = 100 (174 and 179 against 169), where neighbouring waypoints bring many
/// hinges that near.
const KINK_NEAR: f64 = 5e-4;

/// Subproblems with more free variables than this go to Clarabel rather than the active-set
/// method ([`Qp::active_set_step`]): it changes its working set a row at a time, and the suite's
/// T = 100 subproblems (686 free variables, some 500 rows active) never finished in 100 changes.
const ACTIVE_SET_FREE: usize = 300;
/// Changes of the working set the active-set method may make in one subproblem (on the core
/// suite's T = 20 problems, those that finished took at most 57; a subproblem of `benches/suite.py`'s
/// problem 83 needs between 100 and 200, and at 100 went on to a failed guess and Clarabel: its
/// best of five 9.9-12.0 -> 8.2-9.0 ms, every other problem the same)...
const CHANGES: usize = 200;
/// ...and rows it may hold.
const WORKING: usize = 128;
/// A row whose pivot in the working set's Cholesky factor is below this share of its diagonal
/// depends on the set's rows. At 1e-9, 13 of the core suite's subproblems stopped at a row that
/// merely came near; 6 at 1e-12.
const DEPENDENT: f64 = 1e-12;

/// The working set of the active-set method: its rows and the Cholesky factor `L` of their
/// `A P^-1 A'`, row by row (`l[i]` holds row `i` up to its diagonal).
#[derive(Default)]
struct Working {
    rows: Vec<Rc<Guessed>>,
    l: Vec<Vec<f64>>,
}

impl Working {
    /// Adds `row` unless it depends on the set's rows (its pivot below [`DEPENDENT`] of its
    /// diagonal).
    fn add(&mut self, row: Rc<Guessed>) -> bool {
        let diagonal = row.dot(&row.solved);
        let mut new: Vec<f64> = self.rows.iter().map(|other| row.dot(&other.solved)).collect();
        for j in 0..new.len() {
            new[j] = (new[j] - (0..j).map(|m| self.l[j][m] * new[m]).sum::<f64>()) / self.l[j][j];
        }
        let pivot = diagonal - new.iter().map(|v| v * v).sum::<f64>();
        // Written so that a NaN pivot counts as dependent.
        if pivot.is_nan() || pivot <= DEPENDENT * diagonal {
            return false;
        }
        new.push(pivot.sqrt());
        self.l.push(new);
        self.rows.push(row);
        true
    }

    /// Removes row `i`: Givens rotations of the columns from `i` on bring the factor with its row
    /// taken out back to lower-triangular form.
    fn remove(&mut self, i: usize) {
        self.rows.remove(i);
        self.l.remove(i);
        for c in i..self.l.len() {
            let (a, b) = (self.l[c][c], self.l[c][c + 1]);
            let r = a.hypot(b);
            let (cos, sin) = (a / r, b / r);
            for row in &mut self.l[c..] {
                let (u, v) = (row[c], row[c + 1]);
                row[c] = cos * u + sin * v;
                row[c + 1] = -sin * u + cos * v;
            }
            self.l[c].pop();
        }
    }

    /// The multipliers that put the rows at their bounds from `unconstrained`:
    /// `A P^-1 A' lambda = A unconstrained - b`.
    fn multipliers(&self, unconstrained: &[f64]) -> DVector<f64> {
        let k = self.rows.len();
        let mut y = DVector::from_fn(k, |i, _| self.rows[i].dot(unconstrained) - self.rows[i].bound);
        for j in 0..k {
            y[j] = (y[j] - (0..j).map(|m| self.l[j][m] * y[m]).sum::<f64>()) / self.l[j][j];
        }
        for j in (0..k).rev() {
            y[j] = (y[j] - (j + 1..k).map(|m| self.l[m][j] * y[m]).sum::<f64>()) / self.l[j][j];
        }
        y
    }
}

/// How a guess takes a hinge: flat, at its kink, or on its slope.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Shape {
    Flat,
    Kink,
    Sloped,
}

/// A row to build: its id, its form over the free steps and its bound.
type RowSpec = (usize, Vec<(usize, f64)>, f64);

/// A row of a guess, `a . delta <= b` (a limit row, or a hinge's argument at most zero): `a` over
/// the free steps, sparse, and `P^-1 a`.
struct Guessed {
    row: usize,
    form: Vec<(usize, f64)>,
    bound: f64,
    solved: Vec<f64>,
}

impl Guessed {
    /// The rows `(row, form, bound)` of `form . delta <= bound`, each `form` over the free steps,
    /// their `P^-1 a` solved together.
    fn build(rows: Vec<RowSpec>, newton: &mut BandCholesky) -> Vec<Self> {
        let mut solved: Vec<Vec<f64>> = rows
            .iter()
            .map(|(_, form, _)| {
                let mut a = vec![0.0; newton.dim()];
                form.iter().for_each(|&(col, c)| a[col] += c);
                a
            })
            .collect();
        newton.solve_many(&mut solved);
        rows.into_iter().zip(solved).map(|((row, form, bound), solved)| Self { row, form, bound, solved }).collect()
    }

    /// `a . v`.
    fn dot(&self, v: &[f64]) -> f64 {
        self.form.iter().map(|&(col, c)| c * v[col]).sum()
    }
}

/// The rows of a subproblem as its guesses and its active-set method take them: each built once,
/// its `P^-1 a` a triangular solve, and shared.
struct Rows<'a> {
    /// By id: each limit's row, then each hinge's at its kink.
    built: &'a mut Vec<Option<Rc<Guessed>>>,
    newton: &'a mut BandCholesky,
    limits: &'a [LimitRow],
    model: &'a ConvexModel,
    x: &'a [f64],
    dof: usize,
}

impl Rows<'_> {
    /// Builds the rows `ids` that are not built yet, together: a limit's (`a . delta <= ` its
    /// slack at `x`), or past the limits a hinge's kink (`a . delta <= -c`).
    fn prepare(&mut self, ids: impl IntoIterator<Item = usize>) {
        let n = self.x.len() / self.dof;
        let (limits, model, x, dof) = (self.limits, self.model, self.x, self.dof);
        let mut missing: Vec<usize> = ids.into_iter().filter(|&id| self.built[id].is_none()).collect();
        missing.sort_unstable();
        missing.dedup();
        let rows = missing
            .into_iter()
            .map(|id| match id.checked_sub(limits.len()) {
                None => (id, limits[id].free().to_vec(), limits[id].slack(x)),
                Some(h) => (id, free_form(dof, n, model.hinges[h].entries.iter().copied()).collect(), -model.hinges[h].constant),
            })
            .collect();
        for row in Guessed::build(rows, self.newton) {
            let id = row.row;
            self.built[id] = Some(Rc::new(row));
        }
    }

    /// The row `id` ([`Rows::prepare`]).
    fn get(&mut self, id: usize) -> Rc<Guessed> {
        if self.built[id].is_none() {
            self.prepare([id]);
        }
        self.built[id].clone().expect("prepared")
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

/// A built solver with the patterns and cones it was built for.
struct Built {
    patterns: (Pattern, Pattern),
    cones: Vec<SupportedConeT<f64>>,
    max_iter: u32,
    solver: DefaultSolver<f64>,
    /// The sides of the position limits that were rows.
    guarded: Vec<bool>,
}

thread_local! {
    /// The solver of this thread's last subproblem, for the next with the same structure.
    static SPARE: RefCell<Option<Built>> = const { RefCell::new(None) };
}

/// Drops this thread's spare solver: a solve starts with none.
pub(crate) fn drop_spare_solver() {
    SPARE.with(|spare| spare.borrow_mut().take());
}

/// The outcome of one QP solve.
pub(crate) enum QpOutcome {
    /// The step for every waypoint (zero at the fixed ones), indexed like the trajectory.
    Step(Vec<f64>),
    /// Clarabel did not solve the subproblem.
    Failed(SolverStatus),
}

/// Limit rows keep this far inside position limits (rad or m) and this fraction inside rate
/// limits, so that Clarabel's tolerance cannot take a solution past them.
const POSITION_MARGIN: f64 = 1e-5;
const RATE_MARGIN: f64 = 1e-5;

/// The group of the rate limits, always rows. Guarding them like positions took more
/// subproblems, re-solves and solver rebuilds than the rows saved (suite median 8.0 -> 8.8 ms,
/// T = 100 80 -> 171 ms, guarded at a tenth of the limit): Clarabel needs 8 to 9 interior-point
/// iterations even with a handful of rows.
const RATES: usize = usize::MAX;

/// One side of a limit, `offset + form . x <= bound`, for a form in the waypoints (trajectory
/// indices, fixed waypoints included).
struct LimitRow {
    /// The form, then the form over the free steps alone, in one allocation: every solve builds
    /// its some 800 rows anew (at T = 20, 133 us as two vectors each built through temporaries,
    /// 44 us so, in a scratch timing not kept).
    terms: Vec<(usize, f64)>,
    split: usize,
    offset: f64,
    bound: f64,
    /// The rows guarded together: one side of the position limits of one knot's joint (twice its
    /// free index, plus one for the lower side), or [`RATES`]. Guarding both sides at once carried
    /// rows that are never near (`cargo bench --bench suite`: T = 20 p95 4.0-4.2 ms against
    /// 3.5-3.6 by sides).
    group: usize,
}

impl LimitRow {
    /// The row of `offset + form . x <= bound`, `form` over trajectory indices.
    fn new(form: impl ExactSizeIterator<Item = (usize, f64)> + Clone, offset: f64, bound: f64, group: usize, dof: usize, n_timesteps: usize) -> Self {
        let split = form.len();
        let mut terms = Vec::with_capacity(2 * split);
        terms.extend(form.clone());
        terms.extend(free_form(dof, n_timesteps, form));
        Self { terms, split, offset, bound, group }
    }

    fn form(&self) -> &[(usize, f64)] {
        &self.terms[..self.split]
    }

    /// The form over the free steps alone.
    fn free(&self) -> &[(usize, f64)] {
        &self.terms[self.split..]
    }

    /// Whether the row is in the subproblem, given the sides guarded: every rate limit, a
    /// position limit once its side is guarded.
    fn is_guarded(&self, guarded: &[bool]) -> bool {
        self.group == RATES || guarded[self.group]
    }

    /// How far `x` is inside the bound (negative past it).
    fn slack(&self, x: &[f64]) -> f64 {
        self.bound - self.offset - self.form().iter().map(|&(i, c)| c * x[i]).sum::<f64>()
    }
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
    /// The factorization of `P` alone, for subproblems solved from a guess of their active rows.
    newton: BandCholesky,
    /// The subproblem's Newton step with that factorization, once computed...
    unconstrained: Option<Vec<f64>>,
    /// ...and the rows built with it ([`Rows`]).
    rows: Vec<Option<Rc<Guessed>>>,
    /// The limit rows active at the last subproblem's solution: the first guess for the next
    /// (without it, the T = 20 suite's median was 2.1-2.4 ms rather than 1.1-1.3).
    seed: Vec<usize>,
    /// Every limit of the problem, each side its own row.
    limits: Vec<LimitRow>,
    /// The sides of the free knots' position limits that are rows of the subproblem.
    guarded: Vec<bool>,
    /// Whether the last guess of a subproblem's active rows failed.
    guess_failed: bool,
    /// When Clarabel stops, between two of its iterations, whatever the subproblem's progress.
    pub deadline: Option<Instant>,
    /// Seconds spent in Clarabel so far.
    pub clarabel_s: f64,
}

impl Drop for Qp {
    fn drop(&mut self) {
        if let (Some(patterns), Some(solver)) = (self.patterns.take(), self.solver.take()) {
            let built = Built { patterns, cones: std::mem::take(&mut self.cones), max_iter: self.settings.max_iter, solver, guarded: std::mem::take(&mut self.guarded) };
            SPARE.with(|spare| *spare.borrow_mut() = Some(built));
        }
    }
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
            // The SCO asks a step for a model improvement of 1e-3 of the merit at least, so a
            // relative gap of 1e-4 is ten times finer than anything it decides on. Against 1e-6
            // it saves an interior-point iteration or two on every subproblem (`cargo bench
            // --bench suite`: T = 20 median 4.1-4.9 -> 3.2-3.3 ms, the tick 1.75-2.1 -> 1.5 ms)
            // at the same objectives (`benches/suite.py`); 1e-3 took a T = 100 problem 1 % above
            // the tight reference. Feasibility stays at 1e-6: the limit margins above are ten
            // times that.
            .tol_gap_abs(1e-6)
            .tol_gap_rel(1e-4)
            .tol_feas(1e-6)
            // Refinement, on by default, about doubles the cost of an interior-point iteration
            // here and changes no step beyond the tolerances.
            .iterative_refinement_enable(false)
            // Two rounds of Ruiz scaling rather than ten: a solver is built for one subproblem and
            // kept for the next ones, whose proximal terms differ. `cargo bench --bench suite`, two
            // runs each beside the default: T = 20 median 3.44-3.50 -> 3.20-3.29 ms, p95 7.5-7.7 ->
            // 6.5-6.9 ms, T = 100 34.3-34.7 -> 32.1-33.8 ms, the ticks 5 % faster;
            // `benches/suite.py`'s objectives the same. No scaling at all was faster still there,
            // but took 10 % of the Python suite's T = 100 problems more than 0.5 % above the tight
            // reference.
            .equilibrate_max_iter(2)
            .build()
            .expect("valid Clarabel settings");
        let n_free = (n_timesteps - 2) * dof;
        let limits = limit_rows(problem);
        Self {
            guarded: vec![false; 2 * n_free],
            limits,
            dof,
            n_timesteps,
            n_free,
            p: Triplets::default(),
            a: Triplets::default(),
            q: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            patterns: None,
            solver: None,
            settings,
            newton: BandCholesky::default(),
            unconstrained: None,
            rows: Vec::new(),
            seed: Vec::new(),
            deadline: None,
            guess_failed: false,
            clarabel_s: 0.0,
        }
    }

    /// Guards every knot: the subproblem then keeps every position limit.
    pub fn guard_all(&mut self) {
        self.guarded.fill(true);
    }

    /// Minimizes `model` plus the proximal term of trust size `trust` over steps from `x` that
    /// respect the problem's limits.
    pub fn solve(&mut self, model: &ConvexModel, x: &[f64], trust: f64) -> QpOutcome {
        for row in &self.limits {
            if row.group != RATES && row.slack(x) < GUARD {
                self.guarded[row.group] = true;
            }
        }
        self.assemble_objective(model, trust);
        // Once a guess has failed, the active-set method goes first: a solve whose steps change
        // many rows at once (an obstacle's hinges) keeps doing so, and its guesses keep failing.
        let step = if self.guess_failed {
            self.active_set_step(model, x).or_else(|| self.guess(model, x))
        } else {
            self.guess(model, x).or_else(|| self.active_set_step(model, x))
        };
        if let Some(step) = step {
            return QpOutcome::Step(step);
        }
        let clock = Instant::now();
        let outcome = self.clarabel_step(model, x);
        self.clarabel_s += clock.elapsed().as_secs_f64();
        outcome
    }

    /// The subproblem solved by Clarabel, with the limits it breaks guarded until it breaks none.
    fn clarabel_step(&mut self, model: &ConvexModel, x: &[f64]) -> QpOutcome {
        loop {
            let step = match self.solve_guarded(model, x) {
                Ok(step) => step,
                Err(status) => return QpOutcome::Failed(status),
            };
            // An unguarded limit that the step breaks is guarded and the step solved again.
            let next: Vec<f64> = x.iter().zip(&step).map(|(a, d)| a + d).collect();
            let mut overshoot = false;
            for row in &self.limits {
                if !row.is_guarded(&self.guarded) && row.slack(&next) < 0.0 {
                    self.guarded[row.group] = true;
                    overshoot = true;
                }
            }
            if !overshoot {
                self.seed = (0..self.limits.len()).filter(|&r| self.limits[r].slack(&next) < ACTIVE).collect();
                return QpOutcome::Step(step);
            }
        }
    }

    /// [`Qp::guessed_step`], noting whether it failed.
    fn guess(&mut self, model: &ConvexModel, x: &[f64]) -> Option<Vec<f64>> {
        let step = self.guessed_step(model, x);
        self.guess_failed = step.is_none();
        step
    }

    /// The subproblem's solution from a guess of the limits active at it and of the hinges at
    /// their kinks, if the guess is right. At first the last subproblem's active rows are guessed,
    /// and the hinges that `x` breaks or nearly breaks ([`KINK_NEAR`]) at their kinks, the others
    /// flat. Then, at most [`GUESSES`] times: the rows the last guess's step broke are added and
    /// those it held with a negative multiplier released; a flat hinge the step breaks is put at its kink, and one held there
    /// with a negative multiplier is flat again; one held with a multiplier above its weight is
    /// taken on its slope (its weight times its row in the gradient), and put back at its kink if
    /// the step takes it below. A guess is right when its step, the minimizer of the objective
    /// with the sloped hinges' gradients and the guessed rows at their bounds, keeps every other
    /// limit, flat hinge and sloped one and holds each guessed row by a multiplier within its
    /// bounds: the subproblem's KKT conditions, which make that step its solution, since the
    /// subproblem is convex. Each guess is a few triangular solves with one factorization of `P`,
    /// in place of Clarabel's interior-point iterations. A model with norms is left to Clarabel: a
    /// norm's subgradients at its kink are no row.
    fn guessed_step(&mut self, model: &ConvexModel, x: &[f64]) -> Option<Vec<f64>> {
        if !model.norms.is_empty() || self.seed.len() > MAX_GUESSED {
            return None;
        }
        let (dof, n, n_free) = (self.dof, self.n_timesteps, self.n_free);
        let newton_step = self.newton_step()?;
        let n_limits = self.limits.len();
        let mut source = Rows { built: &mut self.rows, newton: &mut self.newton, limits: &self.limits, model, x, dof };
        let mut is_active = vec![false; n_limits];
        let mut active: Vec<Rc<Guessed>> = Vec::new();
        source.prepare(self.seed.iter().copied());
        for &r in &self.seed {
            is_active[r] = true;
            active.push(source.get(r));
        }
        // A hinge is guessed flat, at its kink (`a . delta = -c`, a row whose multiplier is
        // between 0 and the hinge's weight, its subgradients), or sloped (its weight times `a` in
        // the gradient, its argument positive).
        let mut shape: Vec<Shape> = model.hinges.iter().map(|h| if h.constant >= -KINK_NEAR { Shape::Kink } else { Shape::Flat }).collect();
        let mut hinge_rows: Vec<Option<Rc<Guessed>>> = model.hinges.iter().map(|_| None).collect();
        let mut step = vec![0.0; n * dof];
        // Long horizons, where no active-set method follows, watch every limit as before: their
        // guesses' rounds are costly, and the gain of watching fewer was measured at T = 20.
        let watch_all = n_free > ACTIVE_SET_FREE;
        for _ in 0..GUESSES {
            source.prepare((0..shape.len()).filter(|&h| shape[h] != Shape::Flat).map(|h| n_limits + h));
            for (h, _) in shape.iter().enumerate().filter(|(_, s)| **s != Shape::Flat) {
                hinge_rows[h].get_or_insert_with(|| source.get(n_limits + h));
            }
            let mut unconstrained = newton_step.clone();
            for (h, _) in shape.iter().enumerate().filter(|(_, s)| **s == Shape::Sloped) {
                subtract_scaled(&mut unconstrained, model.hinges[h].weight, &hinge_rows[h].as_ref().expect("built above").solved);
            }
            let kinked: Vec<usize> = (0..shape.len()).filter(|&h| shape[h] == Shape::Kink).collect();
            let rows: Vec<&Guessed> = active.iter().chain(kinked.iter().filter_map(|&h| hinge_rows[h].as_ref())).map(|g| &**g).collect();
            let k = rows.len();
            // `solve_semidefinite` reads the lower triangle alone.
            let schur = DMatrix::from_fn(k, k, |i, j| if j <= i { rows[i].dot(&rows[j].solved) } else { 0.0 });
            let residual = DVector::from_fn(k, |i, _| rows[i].dot(&unconstrained) - rows[i].bound);
            let multipliers = solve_semidefinite(schur, residual);
            let free = &mut step[dof..dof + n_free];
            free.copy_from_slice(&at_bounds(&unconstrained, &multipliers, rows.iter().copied()));
            // A dependent row left out holds only if it is consistent with the others.
            let consistent = rows.iter().all(|g| g.dot(free) - g.bound <= HELD);
            let next: Vec<f64> = x.iter().zip(&step).map(|(a, d)| a + d).collect();
            // The rows the step breaks among the watched ones; the others are checked once the
            // guess holds.
            let guarded = &self.guarded;
            let mut broken = worst_broken(&self.limits, &next, guarded.len(), |r, row| !is_active[r] && (watch_all || row.is_guarded(guarded)));
            let (limit_multipliers, hinge_multipliers) = multipliers.as_slice().split_at(active.len());
            let mut moved = false;
            // A flat hinge the step breaks, or a sloped one it takes below its kink, is put there.
            for (h, hinge) in model.hinges.iter().enumerate() {
                let argument = hinge.argument(&step);
                if (shape[h] == Shape::Flat && argument > 0.0) || (shape[h] == Shape::Sloped && argument < 0.0) {
                    shape[h] = Shape::Kink;
                    moved = true;
                }
            }
            // One its kink cannot hold within its subgradients is sloped, or flat.
            for (&h, &mu) in kinked.iter().zip(hinge_multipliers) {
                if mu > model.hinges[h].weight || mu < 0.0 {
                    shape[h] = if mu > 0.0 { Shape::Sloped } else { Shape::Flat };
                    moved = true;
                }
            }
            let released = limit_multipliers.iter().any(|&lambda| lambda < 0.0);
            if broken.is_empty() && !released && !moved {
                if !watch_all {
                    broken = worst_broken(&self.limits, &next, self.guarded.len(), |_, row| !row.is_guarded(&self.guarded));
                }
                if broken.is_empty() {
                    if !consistent {
                        return None;
                    }
                    self.seed = active.iter().zip(limit_multipliers).filter(|(_, l)| **l > 0.0).map(|(g, _)| g.row).collect();
                    return Some(step);
                }
                // Guarded from now on, as Clarabel's steps guard the limits they overshoot.
                broken.iter().for_each(|&(r, _)| self.guarded[self.limits[r].group] = true);
            }
            let mut kept = limit_multipliers.iter().map(|&lambda| lambda >= 0.0);
            active.retain(|g| {
                let keep = kept.next().unwrap_or(true);
                is_active[g.row] = keep;
                keep
            });
            if active.len() + broken.len() > MAX_GUESSED {
                return None;
            }
            source.prepare(broken.iter().map(|&(r, _)| r));
            for (r, _) in broken {
                is_active[r] = true;
                active.push(source.get(r));
            }
        }
        None
    }

    /// The minimizer of the subproblem's objective over the free steps alone, `-P^-1 q`, with `P`
    /// factored (once per subproblem); `None` if `P` is not positive definite.
    fn newton_step(&mut self) -> Option<Vec<f64>> {
        if let Some(step) = &self.unconstrained {
            return Some(step.clone());
        }
        let (dof, n_free) = (self.dof, self.n_free);
        // Waypoint by waypoint, or joint by joint where no block couples two joints.
        let waypoints = self.p.rows.iter().zip(&self.p.cols).any(|(r, c)| r % dof != c % dof);
        let position = (0..n_free).map(|i| if waypoints { i } else { (i % dof) * (n_free / dof) + i / dof }).collect();
        self.newton.factor(position, &self.p.rows, &self.p.cols, &self.p.values)?;
        let mut step = vec![self.q[..n_free].iter().map(|g| -g).collect()];
        self.newton.solve_many(&mut step);
        let step = step.pop().expect("one solved");
        self.unconstrained = Some(step.clone());
        Some(step)
    }

    /// The subproblem's solution by a primal active-set method (Nocedal and Wright's Algorithm
    /// 16.3, the hinges as pieces of the objective), for a model with no norms and at most
    /// [`ACTIVE_SET_FREE`] free variables. It starts from the step zero, which keeps every limit,
    /// with a working set of the last solution's active rows that are at their bounds at `x`, each
    /// hinge flat or on its slope as its argument there is. Each iteration moves towards the
    /// minimizer with the working rows at their bounds: a limit that blocks the way joins the set,
    /// as does a hinge that reaches its kink. At the minimizer, the worst of the multipliers out of
    /// their bounds (a limit's below zero, a kink's outside zero to its weight) leaves the set: the
    /// hinge flat or on its slope as its multiplier says; none out of them is the KKT conditions.
    /// The working rows' `A P^-1 A'` is kept as a Cholesky factor, updated by each change. `None`,
    /// for Clarabel, after [`CHANGES`] changes, with more than [`WORKING`] rows, or at a row that
    /// depends on the set's.
    fn active_set_step(&mut self, model: &ConvexModel, x: &[f64]) -> Option<Vec<f64>> {
        let (dof, n, n_free) = (self.dof, self.n_timesteps, self.n_free);
        if !model.norms.is_empty() || n_free > ACTIVE_SET_FREE || self.seed.len() > WORKING {
            return None;
        }
        let mut unconstrained = self.newton_step()?;
        let mut rows = Rows { built: &mut self.rows, newton: &mut self.newton, limits: &self.limits, model, x, dof };
        let bounds: Vec<f64> = self.limits.iter().map(|row| row.slack(x)).collect();
        if bounds.iter().any(|&b| b < -HELD) {
            return None;
        }
        let n_limits = self.limits.len();
        // The limits' rows (`a . delta <= bound`), then the hinges' arguments (`a . delta + c`),
        // over the free steps.
        let hinge_forms: Vec<Vec<(usize, f64)>> = model.hinges.iter().map(|h| free_form(dof, n, h.entries.iter().copied()).collect()).collect();
        let forms: Vec<&[(usize, f64)]> = self.limits.iter().map(LimitRow::free).chain(hinge_forms.iter().map(|f| &f[..])).collect();
        let dot = |form: &[(usize, f64)], v: &[f64]| form.iter().map(|&(col, c)| c * v[col]).sum::<f64>();
        // The ratio test looks at the guarded rows alone, as Clarabel does: an unguarded
        // position limit is at least `GUARD` away, which a step seldom covers; the solution is
        // checked against them at the end.
        let guarded = |r: usize| self.limits.get(r).is_none_or(|row| row.is_guarded(&self.guarded));
        let watched: Vec<usize> = (0..forms.len()).filter(|&r| guarded(r)).collect();
        let mut shape: Vec<Shape> = model.hinges.iter().map(|h| if h.constant > 0.0 { Shape::Sloped } else { Shape::Flat }).collect();
        // A sloped hinge's weight times its row is in the gradient.
        rows.prepare((0..shape.len()).filter(|&h| shape[h] == Shape::Sloped).map(|h| n_limits + h).chain(self.seed.iter().copied().filter(|&r| bounds[r] <= HELD)));
        for h in (0..shape.len()).filter(|&h| shape[h] == Shape::Sloped) {
            subtract_scaled(&mut unconstrained, model.hinges[h].weight, &rows.get(n_limits + h).solved);
        }
        let heaviest = model.hinges.iter().map(|h| h.weight).fold(0.0, f64::max);
        let mut working = Working::default();
        let mut in_working = vec![false; forms.len()];
        // Rows away from their bounds at the step zero would let a row dependent on them block.
        for &r in self.seed.iter().filter(|&&r| bounds[r] <= HELD) {
            in_working[r] = working.add(rows.get(r));
        }
        let mut delta = vec![0.0; n_free];
        // `a . delta` and `a . direction` of every row out of the working set.
        let (mut values, mut rates) = (vec![0.0; forms.len()], vec![0.0; forms.len()]);
        for _ in 0..CHANGES {
            let multipliers = working.multipliers(&unconstrained);
            let mut direction = at_bounds(&unconstrained, &multipliers, working.rows.iter().map(|g| &**g));
            direction.iter_mut().zip(&delta).for_each(|(p, d)| *p -= d);
            let (mut alpha, mut blocking) = (1.0, None);
            for &r in watched.iter().filter(|&&r| !in_working[r]) {
                let (rate, value) = (dot(forms[r], &direction), values[r]);
                rates[r] = rate;
                // How far each row may go: a limit to its bound, a flat hinge up to its kink, a
                // sloped one down to it.
                let reach = match r.checked_sub(n_limits).map(|h| (shape[h], model.hinges[h].constant)) {
                    None if rate > 0.0 => (bounds[r] - value).max(0.0) / rate,
                    Some((Shape::Flat, c)) if rate > 0.0 => (-c - value).max(0.0) / rate,
                    Some((Shape::Sloped, c)) if rate < 0.0 => (value + c).max(0.0) / -rate,
                    _ => continue,
                };
                if reach < alpha {
                    (alpha, blocking) = (reach, Some(r));
                }
            }
            delta.iter_mut().zip(&direction).for_each(|(d, p)| *d += alpha * p);
            for &r in watched.iter().filter(|&&r| !in_working[r]) {
                values[r] += alpha * rates[r];
            }
            if let Some(r) = blocking {
                let row = rows.get(r);
                if let Some(h) = r.checked_sub(n_limits) {
                    if shape[h] == Shape::Sloped {
                        subtract_scaled(&mut unconstrained, -model.hinges[h].weight, &row.solved);
                    }
                    shape[h] = Shape::Kink;
                }
                if working.rows.len() == WORKING || !working.add(row) {
                    return None;
                }
                in_working[r] = true;
                continue;
            }
            // The multiplier furthest out of its bounds, by how far.
            let excess = |(k, row): (usize, &Rc<Guessed>)| -> (usize, f64) {
                let lambda = multipliers[k];
                let above = row.row.checked_sub(n_limits).map_or(f64::INFINITY, |h| model.hinges[h].weight);
                (k, (-lambda).max(lambda - above))
            };
            let (worst, most) = working.rows.iter().enumerate().map(excess).fold((0, 0.0), |best, e| if e.1 > best.1 { e } else { best });
            let scale = multipliers.amax().max(heaviest);
            if most <= 1e-12 * scale {
                // An unguarded limit the solution breaks is guarded, and the method starts over.
                let broken: Vec<usize> = (0..n_limits).filter(|&r| !guarded(r) && dot(forms[r], &delta) > bounds[r] + HELD).map(|r| self.limits[r].group).collect();
                if !broken.is_empty() {
                    broken.into_iter().for_each(|g| self.guarded[g] = true);
                    return self.active_set_step(model, x);
                }
                self.seed = working.rows.iter().zip(multipliers.iter()).filter(|(g, l)| g.row < n_limits && **l > 0.0).map(|(g, _)| g.row).collect();
                let mut step = vec![0.0; n * dof];
                step[dof..dof + n_free].copy_from_slice(&delta);
                return Some(step);
            }
            let row = working.rows[worst].row;
            if let Some(h) = row.checked_sub(n_limits) {
                shape[h] = if multipliers[worst] > 0.0 { Shape::Sloped } else { Shape::Flat };
                if shape[h] == Shape::Sloped {
                    subtract_scaled(&mut unconstrained, model.hinges[h].weight, &working.rows[worst].solved);
                }
            }
            in_working[row] = false;
            values[row] = dot(forms[row], &delta);
            working.remove(worst);
        }
        None
    }

    fn solve_guarded(&mut self, model: &ConvexModel, x: &[f64]) -> Result<Vec<f64>, SolverStatus> {
        self.assemble_rows(model, x);
        let n_vars = self.q.len();
        let m = self.b.len();
        // Terms may come and go between iterations (collision pairs near enough to matter): the
        // solver is rebuilt only when the pattern changes.
        let structure_changed = match &self.patterns {
            Some((p, a)) => !p.matches(n_vars, &self.p.rows, &self.p.cols) || !a.matches(m, &self.a.rows, &self.a.cols),
            None => true,
        };
        if structure_changed {
            self.solver = None;
            let max_iter = self.settings.max_iter;
            let spare = SPARE.with(|spare| spare.borrow_mut().take())
                .filter(|b| b.max_iter == max_iter && b.patterns.0.matches(n_vars, &self.p.rows, &self.p.cols));
            // A spare built with more sides guarded fits once they are guarded here too: a few
            // rows more cost less than building a solver (`cargo bench --bench suite`, two runs
            // beside the build before: T = 20 p95 5.7-5.8 -> 5.6 ms, max 11.4 -> 9.3 ms;
            // `benches/suite.py`'s problems with no obstacle, p95 8.4-10.9 -> 7.8 ms).
            let wider = |b: &&Built| {
                b.guarded.len() == self.guarded.len() && b.guarded != self.guarded && self.guarded.iter().zip(&b.guarded).all(|(&here, &there)| there || !here)
            };
            if let Some(b) = spare.as_ref().filter(wider) {
                let before = std::mem::replace(&mut self.guarded, b.guarded.clone());
                self.assemble_rows(model, x);
                if !self.rows_fit(b) {
                    self.guarded = before;
                    self.assemble_rows(model, x);
                }
            }
            let spare = spare.filter(|b| self.rows_fit(b));
            if let Some(built) = spare {
                self.patterns = Some(built.patterns);
                self.solver = Some(built.solver);
            } else {
                let p = Pattern::new(n_vars, n_vars, &self.p.rows, &self.p.cols);
                let a = Pattern::new(self.b.len(), n_vars, &self.a.rows, &self.a.cols);
                self.patterns = Some((p, a));
            }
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
        // A kept solver carries the callback of the solve it was built for.
        match self.deadline {
            Some(deadline) => solver.set_termination_callback(move |_| Instant::now() >= deadline),
            None => solver.unset_termination_callback(),
        }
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

    /// Whether the rows assembled are those `built` was built for.
    fn rows_fit(&self, built: &Built) -> bool {
        built.cones == self.cones && built.patterns.1.matches(self.b.len(), &self.a.rows, &self.a.cols)
    }

    /// The objective over the steps and slacks: `P` (upper triangle) and `q`.
    fn assemble_objective(&mut self, model: &ConvexModel, trust: f64) {
        let (dof, n) = (self.dof, self.n_timesteps);
        let n_free = self.n_free;
        self.p.clear();
        self.q.clear();
        self.unconstrained = None;
        self.rows.clear();
        self.rows.resize(self.limits.len() + model.hinges.len(), None);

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
        // The proximal trust term, scaled by the model's (sub)gradient, less its curvature.
        let gradient = model.gradient_at_zero();
        let free = &gradient[dof..dof + n_free];
        let largest = free.iter().fold(0.0_f64, |a, g| a.max(g.abs()));
        let floor = if largest > 0.0 { 1e-2 * largest } else { 1.0 };
        for (i, g) in free.iter().enumerate() {
            let curvature = model.hessian_block(i / dof + 1)[(i % dof, i % dof)];
            self.p.push(i, i, (g.abs() / trust - curvature).max(floor / trust));
        }
        self.q.extend_from_slice(&model.gradient[dof..dof + n_free]);
        self.q.extend(model.hinges.iter().map(|h| h.weight));
        self.q.extend(model.norms.iter().map(|s| s.weight));
    }

    /// The rows and cones: the limits in force at `x`, then the hinges and norms.
    fn assemble_rows(&mut self, model: &ConvexModel, x: &[f64]) {
        let (dof, n) = (self.dof, self.n_timesteps);
        let n_free = self.n_free;
        let n_hinges = model.hinges.len();
        self.a.clear();
        self.b.clear();
        self.cones.clear();
        let mut row = 0;
        for limit in self.limits.iter().filter(|row| row.is_guarded(&self.guarded)) {
            for &(c, coefficient) in limit.free() {
                self.a.push(row, c, coefficient);
            }
            self.b.push(limit.slack(x));
            row += 1;
        }
        for (k, h) in model.hinges.iter().enumerate() {
            let slack = n_free + k;
            for &(i, coefficient) in &h.entries {
                if let Some(c) = column(dof, n, i) {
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
            for &(i, jacobian) in &s.entries {
                if let Some(c) = column(dof, n, i) {
                    for r in 0..3 {
                        self.a.push(row + 1 + r, c, -jacobian[r]);
                    }
                }
            }
            self.b.extend(s.constant.iter().copied());
            self.cones.push(SupportedConeT::SecondOrderConeT(4));
            row += 4;
        }
    }
}

/// Solves `S l = r` for `S` positive semidefinite, given by its lower triangle, by a Cholesky
/// factorization that leaves out each row whose pivot is below 1e-9 of its diagonal (a row that
/// depends on earlier ones), with its unknown at zero.
fn solve_semidefinite(mut s: DMatrix<f64>, mut r: DVector<f64>) -> DVector<f64> {
    let k = r.len();
    let mut kept = vec![true; k];
    for j in 0..k {
        let pivot = s[(j, j)] - (0..j).map(|m| s[(j, m)].powi(2)).sum::<f64>();
        if pivot <= 1e-9 * s[(j, j)] {
            kept[j] = false;
            (j..k).for_each(|i| s[(i, j)] = 0.0);
            continue;
        }
        let root = pivot.sqrt();
        s[(j, j)] = root;
        for i in j + 1..k {
            s[(i, j)] = (s[(i, j)] - (0..j).map(|m| s[(i, m)] * s[(j, m)]).sum::<f64>()) / root;
        }
    }
    for j in 0..k {
        r[j] = if kept[j] { (r[j] - (0..j).map(|m| s[(j, m)] * r[m]).sum::<f64>()) / s[(j, j)] } else { 0.0 };
    }
    for j in (0..k).rev() {
        r[j] = if kept[j] { (r[j] - (j + 1..k).map(|m| s[(m, j)] * r[m]).sum::<f64>()) / s[(j, j)] } else { 0.0 };
    }
    r
}

/// `v -= factor * s`.
fn subtract_scaled(v: &mut [f64], factor: f64, s: &[f64]) {
    v.iter_mut().zip(s).for_each(|(v, s)| *v -= factor * s);
}

/// The minimizer of a subproblem's objective with `rows` at their bounds, from its minimizer
/// `unconstrained` without them and their `multipliers`: `unconstrained - P^-1 A' lambda`.
fn at_bounds<'a>(unconstrained: &[f64], multipliers: &DVector<f64>, rows: impl IntoIterator<Item = &'a Guessed>) -> Vec<f64> {
    let mut point = unconstrained.to_vec();
    for (lambda, row) in multipliers.iter().zip(rows) {
        subtract_scaled(&mut point, *lambda, &row.solved);
    }
    point
}

/// The rows among `limits` that `include` takes (by index and row) and that `next` breaks, the
/// worst alone of each group of position limits: a knot's control points on either side share
/// the knot's velocity, and rows for both at once can be dependent.
fn worst_broken(limits: &[LimitRow], next: &[f64], n_groups: usize, include: impl Fn(usize, &LimitRow) -> bool) -> Vec<(usize, f64)> {
    let mut broken: Vec<(usize, f64)> = Vec::new();
    let mut of_group = vec![usize::MAX; n_groups];
    for (r, row) in limits.iter().enumerate().filter(|&(r, row)| include(r, row)) {
        let slack = row.slack(next);
        if slack >= 0.0 {
            continue;
        }
        match of_group.get_mut(row.group) {
            Some(&mut b) if b != usize::MAX => {
                if broken[b].1 > slack {
                    broken[b] = (r, slack);
                }
            }
            Some(b) => {
                *b = broken.len();
                broken.push((r, slack));
            }
            None => broken.push((r, slack)),
        }
    }
    broken
}

/// `form` (over trajectory indices) over the free steps alone.
fn free_form(dof: usize, n_timesteps: usize, form: impl IntoIterator<Item = (usize, f64)>) -> impl Iterator<Item = (usize, f64)> {
    form.into_iter().filter_map(move |(i, c)| Some((column(dof, n_timesteps, i)?, c)))
}

/// Column of the step of trajectory index `i`, or `None` at the fixed waypoints.
fn column(dof: usize, n_timesteps: usize, i: usize) -> Option<usize> {
    let t = i / dof;
    (t > 0 && t + 1 < n_timesteps).then(|| i - dof)
}

/// A segment form of joint `j` between waypoints `k` and `k + 1` as a form in the waypoints plus
/// a constant, the knot velocities expanded.
fn waypoint_form(problem: &Problem, form: spline::SegmentForm, k: usize, j: usize) -> (Vec<(usize, f64)>, f64) {
    let (dof, n) = (problem.robot().dof(), problem.n_timesteps());
    let mut out = Vec::with_capacity(6);
    out.extend([(k * dof + j, form[0]), ((k + 1) * dof + j, form[1])]);
    let mut offset = 0.0;
    for (knot, coefficient) in [(k, form[2]), (k + 1, form[3])] {
        let (terms, constant) = spline::knot_velocity(dof, n, problem.dt_s(), problem.start_velocity(), knot, j);
        out.extend(terms.map(|(i, c)| (i, coefficient * c)));
        offset += coefficient * constant;
    }
    (out, offset)
}

/// Every limit of `problem` on the spline through its waypoints, each side a row: at every free
/// knot the control points on either side; the middle velocity control point of every segment;
/// the accelerations at both ends of every segment. Limit rows keep inside by the margins.
///
/// The knots themselves need no rows. A knot's position is the midpoint of the control points on
/// either side (`q_k -+ dt v_k / 3`). A knot's velocity is `v_k = (v_{k-1} + v_{k+1} + m_{k-1} +
/// m_k) / 4`, with `m` the middle controls (central differences make `v_k` the mean of the
/// segments' mean velocities, each the mean of its three controls). So the largest `|v_k|` at an
/// inner knot is at most the largest `|m|`, or it is at an end: the start velocity, which the
/// problem holds within the limits, or rest at the goal. Rows for them were half the velocity rows
/// (252 of 518 at T = 20), and leaving them out changed no table of `comoto evaluate` and no
/// objective gap of the suite (`benches/suite.py`).
fn limit_rows(problem: &Problem) -> Vec<LimitRow> {
    let (dof, n, dt) = (problem.robot().dof(), problem.n_timesteps(), problem.dt_s());
    let limits = problem.limits();
    // Two sides of two controls per free knot, of one control and of two accelerations per segment.
    let mut rows = Vec::with_capacity(2 * dof * (2 * (n - 2) + 3 * (n - 1)));
    // A position limit's rows are guarded by the side of its knot's joint (`Some` free index).
    let mut add = |(form, offset): (Vec<(usize, f64)>, f64), lower: f64, upper: f64, knot: Option<usize>| {
        for (side, (sign, bound)) in [(1.0, upper), (-1.0, -lower)].into_iter().enumerate() {
            if bound.is_finite() {
                let group = knot.map_or(RATES, |k| 2 * k + side);
                rows.push(LimitRow::new(form.iter().map(|&(i, c)| (i, sign * c)), sign * offset, bound, group, dof, n));
            }
        }
    };
    let [after, before] = spline::position_controls(dt);
    for t in 1..n - 1 {
        for j in 0..dof {
            let (lower, upper) = (limits.lower[j] + POSITION_MARGIN, limits.upper[j] - POSITION_MARGIN);
            for form in [waypoint_form(problem, before, t - 1, j), waypoint_form(problem, after, t, j)] {
                add(form, lower, upper, Some((t - 1) * dof + j));
            }
        }
    }
    if let Some(v) = &limits.velocity {
        for k in 0..n - 1 {
            for (j, v_max) in v.iter().enumerate() {
                let bound = v_max * (1.0 - RATE_MARGIN);
                add(waypoint_form(problem, spline::velocity_control(dt), k, j), -bound, bound, None);
            }
        }
    }
    if let Some(a) = &limits.acceleration {
        for k in 0..n - 1 {
            for (j, a_max) in a.iter().enumerate() {
                let bound = a_max * (1.0 - RATE_MARGIN);
                for form in spline::acceleration_ends(dt) {
                    add(waypoint_form(problem, form, k, j), -bound, bound, None);
                }
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use nalgebra::Vector3;

    use super::*;
    use crate::costs::{Hinge, Norm};
    use crate::{Limits, Robot};

    /// With no limit near and a model separable in the variables, the subproblem's step is
    /// `-g / (h + lambda)` variable by variable: the Newton step, damped only by the floor, where
    /// it is within the trust size, and the trust size where it is not.
    #[test]
    fn each_variable_takes_its_newton_step_or_the_trust_size() {
        let robot = Arc::new(Robot::iiwa14());
        let (n, dof, trust) = (5, robot.dof(), 0.1);
        let far = Limits { lower: vec![-1e3; dof], upper: vec![1e3; dof], velocity: None, acceleration: None };
        let problem = Problem::new(robot, n, 0.1, vec![0.0; dof], vec![0.0; dof], far).unwrap();
        let mut model = ConvexModel::new(dof, n);
        for t in 1..n - 1 {
            // Curvature 20 t and gradient about t on every joint: Newton steps of about 0.05.
            let r0: Vec<f64> = (0..dof).map(|j| 0.05 * (1.0 + 0.1 * j as f64) * if j % 2 == 0 { 1.0 } else { -1.0 }).collect();
            model.add_waypoint_combination(10.0 * t as f64, &[(t, 1.0)], &r0);
        }
        // A gradient far beyond its curvature (Newton step 1.25): it moves by the trust size.
        let big = 2 * dof;
        model.add_linear(50.0, 2, std::iter::once(1.0));
        let QpOutcome::Step(step) = Qp::new(&problem, 100).solve(&model, &vec![0.0; n * dof], trust) else {
            panic!("the subproblem is solved")
        };
        let g = model.gradient_at_zero();
        let floor = 1e-2 * g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for i in dof..(n - 1) * dof {
            let h = model.hessian_block(i / dof)[(i % dof, i % dof)];
            let expected = -g[i] / (h + (g[i].abs() / trust - h).max(floor / trust));
            assert!((step[i] - expected).abs() < 1e-6, "step[{i}] = {}, expected {expected}", step[i]);
            if i != big {
                // Damped by their gradient alone, as before, these moved two thirds of it.
                assert!(step[i].abs() > 0.75 * (g[i] / h).abs(), "step[{i}] = {} is far short of its Newton step", step[i]);
            }
        }
        assert!((step[big] + trust).abs() < 1e-6, "the large gradient's step is {}", step[big]);
    }

    /// The iiwa's limits over 20 waypoints from 0 to 0.5 rad, a model that keeps every free
    /// waypoint where it is with unit weight, and a trust size.
    fn subproblem() -> (Problem, ConvexModel, f64) {
        let robot = Arc::new(Robot::iiwa14());
        let (n, dof) = (20, robot.dof());
        let problem = Problem::new(robot.clone(), n, 0.1, vec![0.0; dof], vec![0.5; dof], Limits::of(&robot)).unwrap();
        let mut model = ConvexModel::new(dof, n);
        for t in 1..n - 1 {
            model.add_waypoint_combination(1.0, &[(t, 1.0)], &vec![0.0; dof]);
        }
        (problem, model, 0.3)
    }

    /// A T = 20 problem of the iiwa holding joint 0 `gap` below its upper limit, the others at
    /// zero, far from theirs; and a model of unit curvature in every free step.
    fn held_below_the_upper_limit(gap: f64) -> (Problem, ConvexModel) {
        let robot = Arc::new(Robot::iiwa14());
        let (n, dof) = (20, robot.dof());
        let limits = Limits::of(&robot);
        let mut start = vec![0.0; dof];
        start[0] = limits.upper[0] - gap;
        let problem = Problem::new(robot.clone(), n, 0.1, start.clone(), start, limits).unwrap();
        let mut model = ConvexModel::new(dof, n);
        for t in 1..n - 1 {
            model.add_waypoint_combination(1.0, &[(t, 1.0)], &vec![0.0; dof]);
        }
        (problem, model)
    }

    /// The sides of the position limits within [`GUARD`] of the knots are rows from the first
    /// subproblem on, however small its trust size, and no others.
    #[test]
    fn the_sides_within_reach_of_a_limit_are_guarded_whatever_the_trust_size() {
        let (problem, model) = held_below_the_upper_limit(0.2);
        let dof = problem.robot().dof();
        let mut qp = Qp::new(&problem, 100);
        assert!(matches!(qp.solve(&model, &problem.straight_line(), 1e-3), QpOutcome::Step(_)));
        for (group, &guarded) in qp.guarded.iter().enumerate() {
            let (free, upper) = (group / 2, group % 2 == 0);
            assert_eq!(guarded, upper && free % dof == 0, "side {group} (joint {}, upper {upper}) guarded: {guarded}", free % dof);
        }
    }

    /// A subproblem whose step runs into velocity limits, solved from a guess of its active rows,
    /// has the solution Clarabel finds with every row in it.
    #[test]
    fn a_guessed_step_is_clarabels_solution() {
        let (problem, mut model, trust) = subproblem();
        let dof = problem.robot().dof();
        // Pulls waypoints 3 and 12 by more than the velocity limits allow.
        model.add_linear(1.0, 3, std::iter::repeat_n(1.0, dof));
        model.add_linear(1.0, 12, (0..dof).map(|j| if j % 2 == 0 { -1.0 } else { 1.0 }));
        let x = problem.straight_line();
        let mut qp = Qp::new(&problem, 100);
        qp.guard_all();
        (qp.settings.tol_gap_abs, qp.settings.tol_gap_rel, qp.settings.tol_feas) = (1e-10, 1e-10, 1e-10);
        qp.assemble_objective(&model, trust);
        let guessed = qp.guessed_step(&model, &x).expect("the active rows are found");
        let solved = qp.solve_guarded(&model, &x).expect("Clarabel solves the subproblem");
        let next: Vec<f64> = x.iter().zip(&guessed).map(|(a, d)| a + d).collect();
        let active = qp.limits.iter().filter(|row| row.slack(&next) < ACTIVE).count();
        assert!(active >= 4, "{active} rows are active");
        let gap = guessed.iter().zip(&solved).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(gap < 1e-6, "the steps differ by {gap}");
        assert!((model.value_at(&guessed) - model.value_at(&solved)).abs() < 1e-6 * model.value_at(&solved).abs().max(1.0));
    }

    /// A subproblem whose step runs into velocity limits over many waypoints, solved by the
    /// active-set method from no working set and again from the next point with the last
    /// solution's active rows, has the solutions Clarabel finds with every row in it.
    #[test]
    fn an_active_set_step_is_clarabels_solution() {
        let (problem, mut model, trust) = subproblem();
        let dof = problem.robot().dof();
        for t in [4, 9, 14] {
            model.add_linear(1.0, t, (0..dof).map(|j| if (t + j) % 2 == 0 { -1.0 } else { 1.0 }));
        }
        let mut qp = Qp::new(&problem, 100);
        qp.guard_all();
        (qp.settings.tol_gap_abs, qp.settings.tol_gap_rel, qp.settings.tol_feas) = (1e-10, 1e-10, 1e-10);
        let mut x = problem.straight_line();
        for from_seed in [false, true] {
            qp.assemble_objective(&model, trust);
            let stepped = qp.active_set_step(&model, &x).expect("the active-set method solves the subproblem");
            let active = qp.seed.len();
            assert!(active >= 10, "{active} rows are active");
            let solved = qp.solve_guarded(&model, &x).expect("Clarabel solves the subproblem");
            let gap = stepped.iter().zip(&solved).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(gap < 1e-6, "from the seed: {from_seed}; the steps differ by {gap}");
            x.iter_mut().zip(&stepped).for_each(|(a, d)| *a += d);
            assert!(qp.limits.iter().all(|row| row.slack(&x) >= -HELD), "the step breaks a limit");
            qp.seed = (0..qp.limits.len()).filter(|&r| qp.limits[r].slack(&x) <= HELD).collect();
        }
    }

    /// A step pulled past a position limit that no row guards at first (more than [`GUARD`]
    /// away) stops at it, by the guesses and by the active-set method alike: both find the limit
    /// broken once the rows they watch hold, guard it and go on, to the solution Clarabel finds
    /// with every row in it.
    #[test]
    fn a_limit_beyond_the_guard_stops_the_step() {
        let (problem, mut model) = held_below_the_upper_limit(1.5 * GUARD);
        let (n, dof) = (problem.n_timesteps(), problem.robot().dof());
        for t in 1..n - 1 {
            // Its minimizer moves joint 0 by up to 0.6 rad, 0.15 rad past the limit, at about
            // 1 rad/s at most: within the velocity limit.
            let pull = 1.2 * (std::f64::consts::PI * t as f64 / (n - 1) as f64).sin();
            model.add_linear(1.0, t, (0..dof).map(|j| if j == 0 { -pull } else { 0.0 }));
        }
        let (x, trust) = (problem.straight_line(), 1.0);
        let mut reference = Qp::new(&problem, 100);
        reference.guard_all();
        (reference.settings.tol_gap_abs, reference.settings.tol_gap_rel, reference.settings.tol_feas) = (1e-10, 1e-10, 1e-10);
        reference.assemble_objective(&model, trust);
        let solved = reference.solve_guarded(&model, &x).expect("Clarabel solves the subproblem");
        for active_set in [false, true] {
            let mut qp = Qp::new(&problem, 100);
            qp.assemble_objective(&model, trust);
            assert!(!qp.guarded.iter().any(|&g| g), "no side is guarded at first");
            let step = if active_set { qp.active_set_step(&model, &x) } else { qp.guessed_step(&model, &x) }.unwrap_or_else(|| panic!("active set: {active_set}; no solution"));
            let next: Vec<f64> = x.iter().zip(&step).map(|(a, d)| a + d).collect();
            assert!(qp.limits.iter().all(|row| row.slack(&next) >= -HELD), "active set: {active_set}; the step breaks a limit");
            assert!(qp.guarded.iter().step_by(2).skip(dof).any(|&g| g), "active set: {active_set}; no upper side of joint 0 is guarded");
            let gap = step.iter().zip(&solved).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(gap < 1e-6, "active set: {active_set}; the steps differ by {gap}");
        }
    }

    /// The working set's Cholesky factor, after rows join and leave, is that of its rows'
    /// `A P^-1 A'` computed from them directly; a row that depends on the set's does not join.
    #[test]
    fn the_working_set_keeps_the_factor_of_its_rows() {
        let (problem, model, trust) = subproblem();
        let mut qp = Qp::new(&problem, 100);
        qp.assemble_objective(&model, trust);
        qp.newton_step().expect("P is positive definite");
        let newton = &mut qp.newton;
        let mut working = Working::default();
        // Rows of joints 0 and 1 on neighbouring knots and segments: they share waypoints.
        for r in [112, 142, 574, 602, 116, 174, 576, 618] {
            let row = Guessed::build(vec![(r, qp.limits[r].free().to_vec(), 0.1)], newton).pop().unwrap();
            assert!(working.add(Rc::new(row)), "row {r} does not join");
        }
        let again = Guessed::build(vec![(142, qp.limits[142].free().to_vec(), 0.2)], newton).pop().unwrap();
        assert!(!working.add(Rc::new(again)), "a row already in the set joins it again");
        for i in [3, 0, 5] {
            working.remove(i);
        }
        let k = working.rows.len();
        let direct = DMatrix::from_fn(k, k, |i, j| working.rows[i].dot(&working.rows[j].solved));
        let factor = DMatrix::from_fn(k, k, |i, j| if j <= i { working.l[i][j] } else { 0.0 });
        let gap = (&factor * factor.transpose() - &direct).amax();
        assert!(gap < 1e-9 * direct.amax(), "L L' differs from A P^-1 A' by {gap}");
        assert!((0..k).all(|i| working.l[i].len() == i + 1 && working.l[i][i] > 0.0));
    }

    /// A new subproblem takes the thread's spare solver, built with more sides of the position
    /// limits guarded, by guarding them too, and finds the step a solver built for it finds.
    #[test]
    fn a_spare_solver_with_more_rows_guarded_is_taken() {
        let (problem, mut model, trust) = subproblem();
        let (n, dof) = (problem.n_timesteps(), problem.robot().dof());
        model.add_linear(1.0, 6, std::iter::repeat_n(0.1, dof));
        let x = problem.straight_line();
        let step = |guard_all: bool| {
            let mut qp = Qp::new(&problem, 100);
            if guard_all {
                qp.guard_all();
            }
            (qp.settings.tol_gap_abs, qp.settings.tol_gap_rel, qp.settings.tol_feas) = (1e-10, 1e-10, 1e-10);
            qp.assemble_objective(&model, trust);
            let step = qp.solve_guarded(&model, &x).expect("Clarabel solves the subproblem");
            (step, qp.guarded.iter().filter(|&&g| g).count())
        };
        SPARE.with(|spare| spare.borrow_mut().take());
        let (alone, guarded_alone) = step(false);
        assert_eq!(guarded_alone, 0, "no knot is near a position limit");
        // Dropped, the solver that guards every side is the spare of the next subproblem.
        let (with_all, _) = step(true);
        let (taken, guarded) = step(false);
        assert_eq!(guarded, 2 * (n - 2) * dof, "the spare's sides are guarded");
        for other in [&alone, &with_all] {
            let gap = taken.iter().zip(other).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(gap < 1e-6, "the steps differ by {gap}");
        }
    }

    /// A model over the iiwa's 20 waypoints from 0 to 0.5 rad that pulls joint 0 of waypoint 8
    /// up and joints 1 and 2 of waypoint 4 apart, past hinges of `weight` on how far they may go,
    /// while a velocity limit binds at waypoint 12; and two hinges that stay flat: one far from
    /// its kink, and one just short of it (first guessed at it) that the pull on waypoint 8 takes
    /// away.
    fn hinged_model(dof: usize, n: usize, weight: f64) -> ConvexModel {
        let mut model = ConvexModel::new(dof, n);
        for t in 1..n - 1 {
            model.add_waypoint_combination(1.0, &[(t, 1.0)], &vec![0.0; dof]);
        }
        model.add_linear(1.0, 8, (0..dof).map(|j| if j == 0 { -1.0 } else { 0.0 }));
        model.add_linear(1.0, 4, (0..dof).map(|j| match j {
            1 => -1.0,
            2 => 1.0,
            _ => 0.0,
        }));
        model.add_linear(1.0, 12, std::iter::repeat_n(1.0, dof));
        model.add_hinge(Hinge { weight, constant: -0.05, entries: vec![(8 * dof, 1.0)] });
        model.add_hinge(Hinge { weight, constant: -0.1, entries: vec![(4 * dof + 1, 1.0), (4 * dof + 2, -1.0)] });
        model.add_hinge(Hinge { weight, constant: -1.0, entries: vec![(8 * dof + 3, 1.0)] });
        model.add_hinge(Hinge { weight, constant: -0.5 * KINK_NEAR, entries: vec![(8 * dof, -1.0)] });
        model
    }

    /// Hinges that a subproblem's step reaches are held at their kinks by a guess and by the
    /// active-set method, as Clarabel holds them, while their weights can; those whose weights
    /// cannot are taken on their slopes.
    #[test]
    fn a_guess_and_the_active_set_method_hold_hinges_at_their_kinks() {
        let robot = Arc::new(Robot::iiwa14());
        let (n, dof, trust) = (20, robot.dof(), 0.3);
        let problem = Problem::new(robot.clone(), n, 0.1, vec![0.0; dof], vec![0.5; dof], Limits::of(&robot)).unwrap();
        let x = problem.straight_line();
        let mut qp = Qp::new(&problem, 100);
        qp.guard_all();
        (qp.settings.tol_gap_abs, qp.settings.tol_gap_rel, qp.settings.tol_feas) = (1e-10, 1e-10, 1e-10);
        // The guess's step for `model` and the active-set method's, checked against Clarabel's.
        let mut guessed_step = |model: &ConvexModel| {
            qp.assemble_objective(model, trust);
            let guessed = qp.guessed_step(model, &x).expect("a guess solves the subproblem");
            qp.seed.clear();
            let stepped = qp.active_set_step(model, &x).expect("the active-set method solves the subproblem");
            let solved = qp.solve_guarded(model, &x).expect("Clarabel solves the subproblem");
            for other in [&guessed, &stepped] {
                let gap = other.iter().zip(&solved).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(gap < 1e-6, "the steps differ by {gap}");
            }
            guessed
        };
        let model = hinged_model(dof, n, 10.0);
        let guessed = guessed_step(&model);
        for h in &model.hinges[..2] {
            let argument = h.argument(&guessed);
            assert!(argument.abs() < 1e-9, "a hinge's argument is {argument}, not at its kink");
        }
        assert!(model.hinges[3].argument(&guessed) < -1e-3, "the hinge just short of its kink is left flat");
        // Too weak to hold them, the hinges are pulled past their kinks, onto their slopes.
        let weak = hinged_model(dof, n, 0.1);
        let guessed = guessed_step(&weak);
        for h in &weak.hinges[..2] {
            let argument = h.argument(&guessed);
            assert!(argument > 1e-3, "a weak hinge's argument is {argument}, not past its kink");
        }
        assert!(weak.hinges[2..].iter().all(|h| h.argument(&guessed) < 0.0), "the far hinges stay flat");
    }

    /// A deadline stops Clarabel inside a subproblem, and a subproblem without one is solved by
    /// the same kept solver.
    #[test]
    fn a_deadline_stops_the_subproblem() {
        let robot = Arc::new(Robot::iiwa14());
        let (n, dof) = (20, robot.dof());
        let problem = Problem::new(robot.clone(), n, 0.1, vec![0.0; dof], vec![0.5; dof], Limits::of(&robot)).unwrap();
        let mut model = ConvexModel::new(dof, n);
        model.add_linear(1.0, 5, std::iter::repeat_n(1.0, dof));
        // A norm keeps the subproblem from being solved by a guess of its active rows.
        model.add_norm(Norm { weight: 1.0, constant: Vector3::new(0.1, 0.0, 0.0), entries: vec![(5 * dof, Vector3::x())] });
        let mut qp = Qp::new(&problem, 100);
        qp.deadline = Some(Instant::now());
        assert!(matches!(qp.solve(&model, &problem.straight_line(), 0.1), QpOutcome::Failed(SolverStatus::CallbackTerminated)));
        qp.deadline = None;
        assert!(matches!(qp.solve(&model, &problem.straight_line(), 0.1), QpOutcome::Step(_)));
    }
}
