//! The Cholesky factorization of a subproblem's objective in band storage.
//!
//! `P` couples each free waypoint's joints with each other and each joint with itself at most
//! [`BANDWIDTH`](crate::costs::BANDWIDTH) waypoints away. Ordered waypoint by waypoint, its
//! entries lie within `BANDWIDTH * dof` of the diagonal, and so does its Cholesky factor: no fill
//! outside the band, and no symbolic analysis to find it. Ordered joint by joint where no block
//! couples two joints, the band is `BANDWIDTH` wide. The guesses of the active rows solve with
//! the factor once per row, several rows at a time ([`BandCholesky::solve_many`]). On a matrix of
//! the pattern of the suite's `P` at T = 20 (126 free steps, a band of 14; a microbenchmark not
//! kept), a row's `P^-1 a` took 1.0 us four at a time and 1.5 us alone against 2.3 us with the
//! general sparse `LDL'` used before (QDLDL's, after its fill-reducing ordering), and a
//! factorization 8 us against 15 us; with the rows shared and built together that came with it,
//! `benches/suite.py`'s T = 20 problems took 12 % less time.

/// Right-hand sides solved side by side.
const LANES: usize = 4;

/// `P = L L'` of a symmetric positive definite matrix, its variables reordered so that its
/// entries lie within `width` of the diagonal.
#[derive(Default)]
pub(crate) struct BandCholesky {
    /// `position[i]`: variable `i`'s place in the band's order.
    position: Vec<usize>,
    width: usize,
    /// Column `k` of `L` (in the band's order) at `k * (width + 1)`: the reciprocal of its
    /// diagonal, then the `width` entries below it, zero past the last row. Every column the same
    /// length, and no division, keep the solves' short loops tight.
    band: Vec<f64>,
    /// Row `k` of `L` left of its diagonal at `k * width`, zero before the first column: the
    /// backward solve goes by rows, as the forward one by columns, so that neither waits on a
    /// sum.
    rows: Vec<f64>,
    /// Right-hand sides in the band's order, side by side, `width` zeros on either side.
    work: Vec<f64>,
}

impl BandCholesky {
    /// Factors the matrix given by triplets of one triangle (duplicates add up), its variable `i`
    /// at `position[i]` of the band's order; `None` unless it is positive definite.
    pub fn factor(&mut self, position: Vec<usize>, rows: &[usize], cols: &[usize], values: &[f64]) -> Option<()> {
        let n = position.len();
        let width = rows.iter().zip(cols).map(|(&r, &c)| position[r].abs_diff(position[c])).max().unwrap_or(0);
        let stride = width + 1;
        self.band.clear();
        self.band.resize(n * stride, 0.0);
        for ((&r, &c), v) in rows.iter().zip(cols).zip(values) {
            let (i, k) = (position[r].max(position[c]), position[r].min(position[c]));
            self.band[k * stride + i - k] += v;
        }
        let band = &mut self.band;
        for k in 0..n {
            let pivot = band[k * stride];
            if pivot.is_nan() || pivot <= 0.0 {
                return None;
            }
            let inverse = 1.0 / pivot.sqrt();
            let below = width.min(n - 1 - k);
            let column = &mut band[k * stride..k * stride + below + 1];
            column[0] = inverse;
            column[1..].iter_mut().for_each(|l| *l *= inverse);
            // The columns the band holds after `k` lose its outer product.
            for m in 1..=below {
                let (head, tail) = band.split_at_mut((k + m) * stride);
                let column = &head[k * stride + m..k * stride + below + 1];
                let scale = column[0];
                tail[..column.len()].iter_mut().zip(column).for_each(|(a, l)| *a -= l * scale);
            }
        }
        self.rows.clear();
        self.rows.resize(n * width, 0.0);
        for k in 0..n {
            for m in 1..=width.min(n - 1 - k) {
                self.rows[(k + m) * width + width - m] = self.band[k * stride + m];
            }
        }
        self.position = position;
        self.width = width;
        Some(())
    }

    /// The order of the factored matrix.
    pub fn dim(&self) -> usize {
        self.position.len()
    }

    /// Solves `P v = rhs` in place for each right-hand side with the last factorization,
    /// [`LANES`] at a time: each loop carries their independent sums side by side, where one
    /// right-hand side alone waits on each sum before the next (the module's figures).
    pub fn solve_many(&mut self, rhs: &mut [Vec<f64>]) {
        for group in rhs.chunks_mut(LANES) {
            if let [alone] = group {
                self.solve_lanes::<1>(std::slice::from_mut(alone));
            } else {
                self.solve_lanes::<LANES>(group);
            }
        }
    }

    fn solve_lanes<const L: usize>(&mut self, rhs: &mut [Vec<f64>]) {
        let (n, width) = (self.dim(), self.width);
        let work = &mut self.work;
        work.clear();
        work.resize((n + 2 * width) * L, 0.0);
        for (lane, v) in rhs.iter().enumerate() {
            v.iter().zip(&self.position).for_each(|(x, &p)| work[(width + p) * L + lane] = *x);
        }
        // L y = rhs by columns, from the first entry that is not zero (a row's right-hand side
        // has a few).
        let first = work[width * L..].iter().position(|&x| x != 0.0).map_or(n, |i| i / L);
        for (k, column) in self.band.chunks_exact(width + 1).enumerate().skip(first) {
            let segment = &mut work[(width + k) * L..(2 * width + k + 1) * L];
            let mut y = [0.0; L];
            y.iter_mut().zip(&mut segment[..L]).for_each(|(y, w)| {
                *y = *w * column[0];
                *w = *y;
            });
            for (w, l) in segment[L..].chunks_exact_mut(L).zip(&column[1..]) {
                w.iter_mut().zip(&y).for_each(|(w, y)| *w -= l * y);
            }
        }
        // L' v = y by rows, from the last.
        for (k, inverse) in self.band.iter().step_by(width + 1).enumerate().rev() {
            let mut v = [0.0; L];
            v.iter_mut().zip(&mut work[(width + k) * L..(width + k + 1) * L]).for_each(|(v, w)| {
                *v = *w * inverse;
                *w = *v;
            });
            for (w, l) in work[k * L..(width + k) * L].chunks_exact_mut(L).zip(&self.rows[k * width..(k + 1) * width]) {
                w.iter_mut().zip(&v).for_each(|(w, v)| *w -= l * v);
            }
        }
        for (lane, v) in rhs.iter_mut().enumerate() {
            v.iter_mut().zip(&self.position).for_each(|(x, &p)| *x = work[(width + p) * L + lane]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A positive definite matrix coupling each variable with those up to `width` away in
    /// `order`, and its upper triangle as triplets, one entry split in two.
    fn banded(order: &[usize], width: usize) -> (DMatrix<f64>, Vec<usize>, Vec<usize>, Vec<f64>) {
        let n = order.len();
        let mut m = DMatrix::zeros(n, n);
        for (a, &i) in order.iter().enumerate() {
            m[(i, i)] = 1.0 + 2.0 * width as f64 + (a % 3) as f64;
            for (b, &j) in order.iter().enumerate().skip(a + 1).take(width) {
                let v = 0.9 * ((a + 2 * b) as f64).sin();
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        let (mut rows, mut cols, mut values) = (Vec::new(), Vec::new(), Vec::new());
        for c in 0..n {
            for r in 0..=c {
                if m[(r, c)] != 0.0 {
                    rows.extend([r, r]);
                    cols.extend([c, c]);
                    values.extend([0.25 * m[(r, c)], 0.75 * m[(r, c)]]);
                }
            }
        }
        (m, rows, cols, values)
    }

    /// Solves match a dense LU's, in the natural order and a shuffled one, for right-hand sides
    /// dense and with leading zeros.
    #[test]
    fn solves_match_a_dense_solve() {
        let n = 23;
        let shuffled: Vec<usize> = (0..n).map(|i| (i * 7) % n).collect();
        for (order, width) in [((0..n).collect::<Vec<_>>(), 5), (shuffled, 3), ((0..n).collect(), 0)] {
            let (m, rows, cols, values) = banded(&order, width);
            let mut position = vec![0; n];
            order.iter().enumerate().for_each(|(p, &i)| position[i] = p);
            let mut factor = BandCholesky::default();
            factor.factor(position, &rows, &cols, &values).expect("positive definite");
            assert_eq!(factor.width, width);
            for rhs in [DVector::from_fn(n, |i, _| (i as f64).cos()), DVector::from_fn(n, |i, _| if i < 15 { 0.0 } else { 1.0 + i as f64 })] {
                let expected = m.clone().lu().solve(&rhs).expect("invertible");
                let mut v = vec![rhs.as_slice().to_vec()];
                factor.solve_many(&mut v);
                let gap = (DVector::from_vec(v.remove(0)) - &expected).amax();
                assert!(gap < 1e-12 * expected.amax(), "off by {gap}");
            }
        }
    }

    /// Right-hand sides solved together, more than a batch of them, are each solved as alone.
    #[test]
    fn solves_together_are_solves_alone() {
        let n = 17;
        let order: Vec<usize> = (0..n).collect();
        let (_, rows, cols, values) = banded(&order, 4);
        let mut factor = BandCholesky::default();
        factor.factor(order, &rows, &cols, &values).expect("positive definite");
        let rhs: Vec<Vec<f64>> = (0..6).map(|k| (0..n).map(|i| if i < 2 * k { 0.0 } else { (i * k) as f64 - 3.0 }).collect()).collect();
        let mut together = rhs.clone();
        factor.solve_many(&mut together);
        for (alone, together) in rhs.into_iter().zip(together) {
            let mut alone = vec![alone];
            factor.solve_many(&mut alone);
            assert_eq!(alone[0], together);
        }
    }

    /// A matrix that is not positive definite, or holds a NaN, is refused.
    #[test]
    fn an_indefinite_matrix_is_refused() {
        let position: Vec<usize> = (0..3).collect();
        let mut factor = BandCholesky::default();
        let (rows, cols) = ([0, 0, 1, 1, 2], [0, 1, 1, 2, 2]);
        assert!(factor.factor(position.clone(), &rows, &cols, &[1.0, 2.0, 1.0, 0.0, 1.0]).is_none());
        assert!(factor.factor(position.clone(), &rows, &cols, &[1.0, f64::NAN, 3.0, 0.0, 1.0]).is_none());
        assert!(factor.factor(position, &rows, &cols, &[1.0, 0.5, 3.0, 0.0, 1.0]).is_some());
    }
}
