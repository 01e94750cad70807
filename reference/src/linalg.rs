//! 14 × 14 dense linear algebra on fixed arrays, each routine doing the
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
//! They serve the hot paths that solve 14 × 14 systems many times: the
//! flight's input solve every control period and the nominal's inverse
//! kinematics at every sample of the plan.

use crate::types::{MatN, VecN, N};

/// Column-major copy: `m[c][r]`.
type Cols = [[f64; N]; N];

fn columns(a: &MatN) -> Cols {
    std::array::from_fn(|c| std::array::from_fn(|r| a[(r, c)]))
}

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
    lu: Cols,
    /// Row swaps `(i, pivot row)`, the first `n_swaps` of them.
    swaps: [(usize, usize); N],
    n_swaps: usize,
}

impl Lu {
    /// Column by column: the pivot is the first row of largest |a| at or
    /// below the diagonal (a column of zeros is skipped), rows swapped in
    /// the whole matrix, the column below scaled by 1/pivot, the rest
    /// updated `a_rc ← a_rc − a_ic l_r`.
    pub fn new(a: &MatN) -> Self {
        lu(a)
    }

    /// `U_ii`, the pivots.
    pub fn u_diagonal(&self) -> [f64; N] {
        std::array::from_fn(|i| self.lu[i][i])
    }

    /// `x` with `A x = b`: the swaps, then L and U substituted; None when a
    /// pivot is zero.
    pub fn solve(&self, b: &VecN) -> Option<VecN> {
        let mut x: [f64; N] = std::array::from_fn(|i| b[i]);
        for &(i, p) in &self.swaps[..self.n_swaps] {
            x.swap(i, p);
        }
        for i in 0..N - 1 {
            let coeff = x[i];
            for r in i + 1..N {
                x[r] -= coeff * self.lu[i][r];
            }
        }
        for i in (0..N).rev() {
            let diag = self.lu[i][i];
            if diag == 0.0 {
                return None;
            }
            let coeff = x[i] / diag;
            x[i] = coeff;
            for r in 0..i {
                x[r] -= coeff * self.lu[i][r];
            }
        }
        Some(VecN::from_column_slice(&x))
    }
}

avx_dispatch!(fn lu = lu_factor / avx_lu (a: &MatN) -> Lu);

#[inline(always)]
fn lu_factor(a: &MatN) -> Lu {
    let mut lu = columns(a);
    let (mut swaps, mut n_swaps) = ([(0, 0); N], 0);
    for i in 0..N {
        let piv = pivot_row(&lu[i], i);
        let diag = lu[i][piv];
        if diag == 0.0 {
            continue;
        }
        if piv != i {
            swaps[n_swaps] = (i, piv);
            n_swaps += 1;
            for col in &mut lu[..=i] {
                col.swap(i, piv);
            }
        }
        let inv_diag = 1.0 / diag;
        let (done, rest) = lu.split_at_mut(i + 1);
        let l = &mut done[i];
        for x in &mut l[i + 1..] {
            *x *= inv_diag;
        }
        for col in rest {
            if piv != i {
                col.swap(i, piv);
            }
            let p = col[i];
            for r in i + 1..N {
                col[r] -= p * l[r];
            }
        }
    }
    Lu { lu, swaps, n_swaps }
}

/// The first row `r ≥ i` of largest |col[r]| (NaN never wins).
#[inline(always)]
fn pivot_row(col: &[f64; N], i: usize) -> usize {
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
    l: Cols,
}

impl Cholesky {
    /// Column by column: `a_jr ← a_jr − l_jk l_rk` for the earlier columns
    /// k, then `l_jj = √a_jj` and the column below divided by it. None when
    /// a diagonal is zero, negative or NaN.
    pub fn new(a: &MatN) -> Option<Self> {
        cholesky(a)
    }

    /// `x` with `A x = b`: `L y = b` forward, then `Lᵀ x = y` backward.
    pub fn solve(&self, b: &VecN) -> VecN {
        let l = &self.l;
        let mut x: [f64; N] = std::array::from_fn(|i| b[i]);
        for i in 0..N {
            let coeff = x[i] / l[i][i];
            x[i] = coeff;
            for r in i + 1..N {
                x[r] += -coeff * l[i][r];
            }
        }
        for i in (0..N).rev() {
            let dot = unrolled_dot(&l[i][i + 1..], &x[i + 1..]);
            x[i] = (x[i] - dot) / l[i][i];
        }
        VecN::from_column_slice(&x)
    }
}

avx_dispatch!(fn cholesky = cholesky_factor / avx_cholesky (a: &MatN) -> Option<Cholesky>);

#[inline(always)]
fn cholesky_factor(a: &MatN) -> Option<Cholesky> {
    let mut l = columns(a);
    for j in 0..N {
        let (done, rest) = l.split_at_mut(j);
        let col = &mut rest[0];
        for k in done.iter() {
            let factor = -k[j];
            for r in j..N {
                col[r] += factor * k[r];
            }
        }
        let diag = col[j];
        if diag == 0.0 || !(diag >= 0.0) {
            return None;
        }
        let denom = diag.sqrt();
        col[j] = denom;
        for x in &mut col[j + 1..] {
            *x /= denom;
        }
    }
    Some(Cholesky { l })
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
    /// `Aᵀ A` (N × N), each entry summed over the rows of A in order, as
    /// nalgebra's product of two fixed-size matrices sums it.
    pub fn gram = gram_plain / avx_gram (a: &MatN) -> MatN
);

#[inline(always)]
fn gram_plain(a: &MatN) -> MatN {
    let cols = columns(a);
    let mut out = MatN::zeros();
    for (c, col_c) in cols.iter().enumerate() {
        // Column c of AᵀA is Σ_k (row k of A)ᵀ a_kc, accumulated over k.
        let mut y: [f64; N] = std::array::from_fn(|i| cols[i][0] * col_c[0]);
        for k in 1..N {
            for i in 0..N {
                y[i] += cols[i][k] * col_c[k];
            }
        }
        out.column_mut(c).copy_from_slice(&y);
    }
    out
}

/// `Aᵀ b`, each entry summed over the rows of A in order (nalgebra's).
pub fn transpose_times(a: &MatN, b: &VecN) -> VecN {
    VecN::from_fn(|i, _| {
        let col = a.column(i);
        (1..N).fold(col[0] * b[0], |s, k| col[k] * b[k] + s)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
        v.into_iter().map(f64::to_bits).collect()
    }

    fn check_lu(a: &MatN, rhs: &VecN) {
        let ours = Lu::new(a);
        let theirs = a.lu();
        assert_eq!(bits(ours.u_diagonal()), bits(theirs.u().diagonal().iter().copied()));
        let (got, want) = (ours.solve(rhs), theirs.solve(rhs));
        assert_eq!(got.map(|v| bits(v.iter().copied())), want.map(|v| bits(v.iter().copied())), "{a}");
    }

    /// Dense entries, with one column zeroed and one repeated when the
    /// index lands inside the matrix (singular cases).
    fn matrix(entries: &[f64], zero_col: usize, copy_col: usize) -> MatN {
        let mut a = MatN::from_column_slice(entries);
        if zero_col < N {
            a.column_mut(zero_col).fill(0.0);
        }
        if copy_col + 1 < N {
            let c = a.column(copy_col).clone_owned();
            a.set_column(copy_col + 1, &c);
        }
        a
    }

    proptest! {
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
            let b = VecN::from_column_slice(&rhs);
            let g = gram(&a);
            prop_assert_eq!(bits(g.iter().copied()), bits((a.transpose() * a).iter().copied()));
            prop_assert_eq!(bits(transpose_times(&a, &b).iter().copied()), bits((a.transpose() * b).iter().copied()));
            let spd = g + MatN::identity() * damping;
            let (ours, theirs) = (Cholesky::new(&spd), spd.cholesky());
            prop_assert_eq!(ours.is_some(), theirs.is_some());
            if let (Some(o), Some(t)) = (ours, theirs) {
                prop_assert_eq!(bits(o.solve(&b).iter().copied()), bits(t.solve(&b).iter().copied()));
            }
            // An arbitrary (not symmetric) matrix: only its lower triangle is read.
            let (ours, theirs) = (Cholesky::new(&a), a.cholesky());
            prop_assert_eq!(ours.is_some(), theirs.is_some());
            if let (Some(o), Some(t)) = (ours, theirs) {
                prop_assert_eq!(bits(o.solve(&b).iter().copied()), bits(t.solve(&b).iter().copied()));
            }
        }
    }

    #[test]
    fn the_identity_factors_to_itself() {
        let r = VecN::from_element(1.0);
        check_lu(&MatN::identity(), &r);
        assert_eq!(Cholesky::new(&MatN::identity()).map(|c| c.solve(&r)), Some(r));
        assert!(Cholesky::new(&MatN::zeros()).is_none());
    }
}
