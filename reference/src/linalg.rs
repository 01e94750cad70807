//! n × n dense linear algebra on [`MatN`], each routine doing the
//! operations of its nalgebra counterpart in nalgebra's order, so that its
//! result is nalgebra's bit for bit (the tests below hold each to it):
//!
//! * [`Lu`]: `LU::new` and `LU::solve` (partial pivoting);
//! * [`Cholesky`]: `Cholesky::new` and `Cholesky::solve`;
//! * [`gram`] and [`transpose_times`]: `Aᵀ A` and `Aᵀ b`.
//!
//! Without nalgebra's generic views' index arithmetic and copies, and
//! compiled for AVX where the CPU has it: AVX without FMA rounds every
//! operation as SSE2 does, so the dispatch changes speed, not results.
//! They serve the hot paths that solve n × n systems many times: the
//! flight's input solve every control period and the nominal's inverse
//! kinematics at every sample of the plan.

use crate::dense::{add_scaled, by_rows, sub_scaled};
use crate::types::{MatN, VecN};
use msgs::N_MAX;

/// `fn $name`: `$plain` compiled once more for AVX (as `$avx`) and that
/// copy run where the CPU has AVX (the flight's RPEM kernels use it too).
/// The same operations in the same order either way — Rust never
/// contracts `a * b + c` into an FMA, and AVX adds and multiplies round as
/// SSE2 does — so the result is bit for bit the same whichever runs.
#[macro_export]
macro_rules! avx_dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident = $plain:ident / $avx:ident ($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX (checked just above).
                return unsafe { $avx($($arg),*) };
            }
            $plain($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx")]
        fn $avx($($arg: $ty),*) $(-> $ret)? {
            $plain($($arg),*)
        }
    };
}

/// `P A = L U`: L unit lower (below the diagonal of `lu`), U upper (on and
/// above it), P the row swaps in order.
#[derive(Clone, Debug)]
pub struct Lu {
    lu: MatN,
    /// Row swaps `(i, pivot row)`, the first `n_swaps` of them.
    swaps: [(usize, usize); N_MAX],
    n_swaps: usize,
}

impl Lu {
    /// Column by column: the pivot is the first row of largest |a| at or
    /// below the diagonal (a column of zeros is skipped), rows swapped in
    /// the whole matrix, the column below scaled by 1/pivot, the rest
    /// updated `a_rc ← a_rc − a_ic l_r`.
    pub fn new(a: &MatN) -> Self {
        let mut lu = Self { lu: a.zeros_like(), swaps: [(0, 0); N_MAX], n_swaps: 0 };
        lu.refactor(a);
        lu
    }

    /// Factor `a` in this one's storage: `n²` entries copied, not the
    /// capacity (the flight's input solve, every control period).
    pub fn refactor(&mut self, a: &MatN) {
        lu_into(self, a);
    }

    /// `U_ii`, the pivots.
    pub fn u_diagonal(&self) -> VecN {
        self.lu.diagonal()
    }

    /// `x` with `A x = b`: the swaps, then L and U substituted; None when a
    /// pivot is zero.
    pub fn solve(&self, b: &VecN) -> Option<VecN> {
        let n = self.lu.n();
        assert_eq!(b.len(), n, "a {n} × {n} system with {} right-hand entries", b.len());
        let mut out = *b;
        let (lu, swaps) = (self.lu.as_slice(), &self.swaps[..self.n_swaps]);
        by_rows!(n, solve_rows, solve_any, lu, swaps, out.as_mut_slice()).then_some(out)
    }
}

/// [`Lu::solve`] in place on `x` (n entries; `lu` n × n): false at a zero pivot.
#[inline(always)]
fn solve_any(lu: &[f64], swaps: &[(usize, usize)], x: &mut [f64]) -> bool {
    let n = x.len();
    for &(i, p) in swaps {
        x.swap(i, p);
    }
    // Each row's update is its own: split, the loops carry no index checks.
    for i in 0..n.saturating_sub(1) {
        let (head, below) = x.split_at_mut(i + 1);
        sub_scaled(below, head[i], &lu[i * n + i + 1..(i + 1) * n]);
    }
    for i in (0..n).rev() {
        let u = &lu[i * n..(i + 1) * n];
        if u[i] == 0.0 {
            return false;
        }
        let (above, rest) = x.split_at_mut(i);
        let coeff = rest[0] / u[i];
        rest[0] = coeff;
        sub_scaled(above, coeff, &u[..i]);
    }
    true
}

/// [`solve_any`] for `N` known.
#[inline(always)]
fn solve_rows<const N: usize>(lu: &[f64], swaps: &[(usize, usize)], x: &mut [f64]) -> bool {
    let x: &mut [f64; N] = x.try_into().expect("N entries");
    let column = |j: usize| -> &[f64; N] { lu[j * N..(j + 1) * N].try_into().expect("N rows") };
    for &(i, p) in swaps {
        x.swap(i, p);
    }
    for i in 0..N - 1 {
        let (l, coeff) = (column(i), x[i]);
        for r in i + 1..N {
            x[r] -= coeff * l[r];
        }
    }
    for i in (0..N).rev() {
        let u = column(i);
        if u[i] == 0.0 {
            return false;
        }
        let coeff = x[i] / u[i];
        x[i] = coeff;
        for r in 0..i {
            x[r] -= coeff * u[r];
        }
    }
    true
}

avx_dispatch!(fn lu_into = lu_factor / avx_lu (out: &mut Lu, a: &MatN));

#[inline(always)]
fn lu_factor(out: &mut Lu, a: &MatN) {
    let n = a.n();
    if out.lu.n() == n {
        out.lu.copy_from(a);
    } else {
        out.lu = *a;
    }
    let Lu { lu, swaps, n_swaps } = out;
    *n_swaps = 0;
    for i in 0..n {
        let piv = pivot_row(lu.column(i), i);
        let diag = lu[(piv, i)];
        if diag == 0.0 {
            continue;
        }
        if piv != i {
            swaps[*n_swaps] = (i, piv);
            *n_swaps += 1;
            for c in 0..=i {
                lu.column_mut(c).swap(i, piv);
            }
        }
        let inv_diag = 1.0 / diag;
        let (done, rest) = lu.as_mut_slice().split_at_mut((i + 1) * n);
        let l = &mut done[i * n + i + 1..];
        for x in l.iter_mut() {
            *x *= inv_diag;
        }
        for col in rest.chunks_exact_mut(n) {
            if piv != i {
                col.swap(i, piv);
            }
            let (head, below) = col.split_at_mut(i + 1);
            sub_scaled(below, head[i], l);
        }
    }
}

/// The first row `r ≥ i` of largest |col[r]| (NaN never wins).
#[inline(always)]
fn pivot_row(col: &[f64], i: usize) -> usize {
    let (mut best, mut max) = (i, col[i].abs());
    for (r, x) in col.iter().enumerate().skip(i + 1) {
        if x.abs() > max {
            (best, max) = (r, x.abs());
        }
    }
    best
}

/// `A = L Lᵀ` of a symmetric positive-definite matrix (its lower triangle
/// read): L on and below the diagonal of `l`.
#[derive(Clone, Debug)]
pub struct Cholesky {
    l: MatN,
}

impl Cholesky {
    /// Column by column: `a_jr ← a_jr − l_jk l_rk` for the earlier columns
    /// k, then `l_jj = √a_jj` and the column below divided by it. None when
    /// a diagonal is zero, negative or NaN.
    pub fn new(a: &MatN) -> Option<Self> {
        let mut c = Self { l: a.zeros_like() };
        c.refactor(a).then_some(c)
    }

    /// The factor of the `n × n` identity (itself): storage for
    /// [`Cholesky::refactor`] to fill.
    pub fn identity(n: usize) -> Self {
        Self { l: MatN::identity(n) }
    }

    /// Factor `a` in this one's storage (`n²` entries copied, not the
    /// capacity: the model-based law, every control period); false, and
    /// the storage not a factor, when [`Cholesky::new`] gives None.
    pub fn refactor(&mut self, a: &MatN) -> bool {
        cholesky_into(self, a)
    }

    /// `x` with `A x = b`: `L y = b` forward, then `Lᵀ x = y` backward.
    pub fn solve(&self, b: &VecN) -> VecN {
        let (l, n) = (&self.l, self.l.n());
        assert_eq!(b.len(), n, "a {n} × {n} system with {} right-hand entries", b.len());
        let mut out = *b;
        let x = out.as_mut_slice();
        for i in 0..n {
            let col = l.column(i);
            let coeff = x[i] / col[i];
            x[i] = coeff;
            let (_, below) = x.split_at_mut(i + 1);
            add_scaled(below, &col[i + 1..], -coeff);
        }
        for i in (0..n).rev() {
            let col = l.column(i);
            let dot = unrolled_dot(&col[i + 1..], &x[i + 1..]);
            x[i] = (x[i] - dot) / col[i];
        }
        out
    }

    /// `X` with `A X = B`, column by column (nalgebra's matrix solve).
    pub fn solve_matrix(&self, b: &MatN) -> MatN {
        let mut x = *b;
        for j in 0..b.n() {
            let col = self.solve(&VecN::from_column_slice(b.column(j)));
            x.column_mut(j).copy_from_slice(&col);
        }
        x
    }
}

avx_dispatch!(fn cholesky_into = cholesky_factor / avx_cholesky (out: &mut Cholesky, a: &MatN) -> bool);

#[inline(always)]
fn cholesky_factor(out: &mut Cholesky, a: &MatN) -> bool {
    let n = a.n();
    let l = &mut out.l;
    if l.n() == n {
        l.copy_from(a);
    } else {
        *l = *a;
    }
    for j in 0..n {
        let (done, rest) = l.as_mut_slice().split_at_mut(j * n);
        let col = &mut rest[..n];
        for k in done.chunks_exact(n) {
            add_scaled(&mut col[j..], &k[j..], -k[j]);
        }
        let diag = col[j];
        if diag == 0.0 || !(diag >= 0.0) {
            return false;
        }
        let denom = diag.sqrt();
        col[j] = denom;
        for x in &mut col[j + 1..] {
            *x /= denom;
        }
    }
    true
}

/// `Σ a_i b_i` as nalgebra sums a run-time-length dot product: eight
/// running sums over whole blocks of eight, folded in pairs (0 with 4,
/// 1 with 5, …), then the tail one by one.
#[inline(always)]
fn unrolled_dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let blocks = a.len() / 8;
    for blk in 0..blocks {
        for (k, s) in acc.iter_mut().enumerate() {
            *s += a[8 * blk + k] * b[8 * blk + k];
        }
    }
    let mut res = 0.0;
    for k in 0..4 {
        res += acc[k] + acc[k + 4];
    }
    for i in 8 * blocks..a.len() {
        res += a[i] * b[i];
    }
    res
}

avx_dispatch!(
    /// `Aᵀ A` (n × n) into `out`, each entry summed over the rows of A in
    /// order, as nalgebra's product of two fixed-size matrices sums it.
    pub fn gram_into = gram_plain / avx_gram (a: &MatN, out: &mut MatN)
);

/// [`gram_into`] into a new matrix.
pub fn gram(a: &MatN) -> MatN {
    let mut out = a.zeros_like();
    gram_into(a, &mut out);
    out
}

#[inline(always)]
fn gram_plain(a: &MatN, out: &mut MatN) {
    let n = a.n();
    assert_eq!(out.n(), n, "Aᵀ A of a {n} × {n} matrix into a {0} × {0} one", out.n());
    // Entry (i, c) is column i · column c summed from row 0 on: the same
    // terms in the same order as the product's, and (c, i) the same
    // products commuted, so the upper triangle is mirrored, not recomputed.
    for c in 0..n {
        let col_c = a.column(c);
        for i in 0..=c {
            let col_i = a.column(i);
            let mut y = col_i[0] * col_c[0];
            for k in 1..n {
                y += col_i[k] * col_c[k];
            }
            out[(i, c)] = y;
            out[(c, i)] = y;
        }
    }
}

/// `Aᵀ b`, each entry summed over the rows of A in order (nalgebra's).
pub fn transpose_times(a: &MatN, b: &VecN) -> VecN {
    let n = a.n();
    VecN::from_fn(n, |i| {
        let col = a.column(i);
        (1..n).fold(col[0] * b[0], |s, k| col[k] * b[k] + s)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};
    use proptest::prelude::*;

    /// The reference missions' size; nalgebra's fixed-size types are the oracle.
    const N: usize = 14;
    type Fixed = SMatrix<f64, N, N>;

    fn bits<'a>(v: impl IntoIterator<Item = &'a f64>) -> Vec<u64> {
        v.into_iter().map(|x| x.to_bits()).collect()
    }

    fn fixed(a: &MatN) -> Fixed {
        Fixed::from_column_slice(a.as_slice())
    }

    fn check_lu(a: &MatN, rhs: &VecN) {
        let ours = Lu::new(a);
        let theirs = fixed(a).lu();
        assert_eq!(bits(ours.u_diagonal().iter()), bits(theirs.u().diagonal().iter()));
        let (got, want) = (ours.solve(rhs), theirs.solve(&SVector::<f64, N>::from_column_slice(rhs)));
        assert_eq!(got.map(|v| bits(v.iter())), want.map(|v| bits(v.iter())), "{a}");
    }

    /// Dense entries, with one column zeroed and one repeated when the
    /// index lands inside the matrix (singular cases).
    fn matrix(entries: &[f64], zero_col: usize, copy_col: usize) -> MatN {
        let mut a = MatN::from_column_slice(N, entries);
        if zero_col < N {
            a.column_mut(zero_col).fill(0.0);
        }
        if copy_col + 1 < N {
            let c = VecN::from_column_slice(a.column(copy_col));
            a.column_mut(copy_col + 1).copy_from_slice(&c);
        }
        a
    }

    proptest! {
        /// The substitution compiled for a known size is the run-time one's
        /// bit for bit, at every size compiled so (singular cases included).
        #[test]
        fn the_sized_solve_is_the_run_time_one(
            size in prop::sample::select(vec![9usize, 12, 13, 14, 20]),
            entries in proptest::collection::vec(-1e3f64..1e3, 20 * 20),
            rhs in proptest::collection::vec(-1.0f64..1.0, 20),
            zero_col in 0..40usize,
        ) {
            let mut a = MatN::from_column_slice(size, &entries[..size * size]);
            if zero_col < size {
                a.column_mut(zero_col).fill(0.0);
            }
            let lu = Lu::new(&a);
            let (factors, swaps) = (lu.lu.as_slice(), &lu.swaps[..lu.n_swaps]);
            let (mut sized, mut any) = (rhs[..size].to_vec(), rhs[..size].to_vec());
            let ok = by_rows!(size, solve_rows, solve_any, factors, swaps, &mut sized);
            prop_assert_eq!(ok, solve_any(factors, swaps, &mut any));
            prop_assert_eq!(bits(&sized), bits(&any));
        }

        #[test]
        fn the_lu_is_nalgebras_bit_for_bit(
            entries in proptest::collection::vec(-1e3f64..1e3, N * N),
            rhs in proptest::collection::vec(-1.0f64..1.0, N),
            zero_col in 0..2 * N,
            copy_col in 0..2 * N,
        ) {
            check_lu(&matrix(&entries, zero_col, copy_col), &VecN::from_column_slice(&rhs));
        }

        /// On Gram matrices (positive semi-definite, the damped ones
        /// definite) and on indefinite ones (both fail at the same column).
        #[test]
        fn the_cholesky_and_the_products_are_nalgebras_bit_for_bit(
            entries in proptest::collection::vec(-1e2f64..1e2, N * N),
            rhs in proptest::collection::vec(-1.0f64..1.0, N),
            zero_col in 0..2 * N,
            damping in prop_oneof![Just(0.0), 1e-9f64..1.0, -1.0f64..-1e-3],
        ) {
            let a = matrix(&entries, zero_col, 2 * N);
            let (fa, b) = (fixed(&a), VecN::from_column_slice(&rhs));
            let fb = SVector::<f64, N>::from_column_slice(&rhs);
            let g = gram(&a);
            prop_assert_eq!(bits(g.iter()), bits((fa.transpose() * fa).iter()));
            prop_assert_eq!(bits(transpose_times(&a, &b).iter()), bits((fa.transpose() * fb).iter()));
            let spd = g + MatN::identity(N) * damping;
            let (ours, theirs) = (Cholesky::new(&spd), fixed(&spd).cholesky());
            prop_assert_eq!(ours.is_some(), theirs.is_some());
            if let (Some(o), Some(t)) = (ours, theirs) {
                prop_assert_eq!(bits(o.solve(&b).iter()), bits(t.solve(&fb).iter()));
                prop_assert_eq!(bits(o.solve_matrix(&a).iter()), bits(t.solve(&fa).iter()));
            }
            // An arbitrary (not symmetric) matrix: only its lower triangle is read.
            let (ours, theirs) = (Cholesky::new(&a), fa.cholesky());
            prop_assert_eq!(ours.is_some(), theirs.is_some());
            if let (Some(o), Some(t)) = (ours, theirs) {
                prop_assert_eq!(bits(o.solve(&b).iter()), bits(t.solve(&fb).iter()));
            }
        }
    }

    #[test]
    fn the_identity_factors_to_itself() {
        let r = VecN::from_element(N, 1.0);
        check_lu(&MatN::identity(N), &r);
        assert_eq!(Cholesky::new(&MatN::identity(N)).map(|c| c.solve(&r)), Some(r));
        assert_eq!(Cholesky::identity(N).solve(&r), r);
        assert!(Cholesky::new(&MatN::zeros(N)).is_none());
    }
}
