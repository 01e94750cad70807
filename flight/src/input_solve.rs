//! The control step's input solve `B̂1 u = r` (14 × 14; docs/design/reference.md
//! §4.3): LU with partial pivoting while B̂1 is well conditioned, else the
//! Tikhonov least-squares solution.
//!
//! The LU is [`Lu`], on fixed arrays: the operations, and their order,
//! of nalgebra's `LU::new` and `LU::solve` (so the command is bit for bit
//! the one nalgebra's LU gives — a test holds it), without the copy of U
//! that reading its diagonal through nalgebra takes, nor the generic
//! views' index arithmetic, and compiled for AVX where the CPU has it
//! (the solve is about a seventh of the control step).

use reference::types::{MatN, VecN, N};

/// `B̂1 u = r`: LU while B̂1 is well conditioned (smallest |U_ii| above
/// 1e-9 × the largest), else the Tikhonov least-squares solution
/// `(B̂1ᵀB̂1 + μI) u = B̂1ᵀ r` with μ relative to the largest squared
/// column norm (zeros if even that fails).
pub fn solve_input(b1: &MatN, rhs: &VecN, regularization: f64) -> VecN {
    let lu = Lu::new(b1);
    let (lo, hi) = lu.lu.iter().enumerate().fold((f64::INFINITY, 0.0f64), |(lo, hi), (i, col)| {
        let x = col[i].abs();
        (lo.min(x), hi.max(x))
    });
    if hi > 0.0 && lo > 1e-9 * hi {
        if let Some(u) = lu.solve(rhs) {
            return u;
        }
    }
    let scale = (0..N).map(|j| b1.column(j).norm_squared()).fold(0.0, f64::max);
    let mut normal = b1.transpose() * b1;
    for i in 0..N {
        normal[(i, i)] += regularization.max(1e-12) * scale;
    }
    normal.cholesky().map(|c| c.solve(&(b1.transpose() * rhs))).unwrap_or_else(VecN::zeros)
}

/// `P A = L U` of an N × N matrix: L unit lower (below the diagonal of
/// `lu`), U upper (on and above it), P the row swaps in order.
#[derive(Clone, Debug)]
pub struct Lu {
    /// Column-major: `lu[c][r]`.
    lu: [[f64; N]; N],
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
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { avx_factor(a) };
        }
        factor(a)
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

/// [`Lu::new`] compiled for AVX (4-wide eliminations; the same
/// operations: AVX without FMA rounds as SSE2 does).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn avx_factor(a: &MatN) -> Lu {
    factor(a)
}

#[inline(always)]
fn factor(a: &MatN) -> Lu {
    let mut lu: [[f64; N]; N] = std::array::from_fn(|c| std::array::from_fn(|r| a[(r, c)]));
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// nalgebra's LU path of the same solve, for comparison.
    fn nalgebra_solve(b1: &MatN, rhs: &VecN) -> (Vec<f64>, Option<VecN>) {
        let lu = b1.lu();
        (lu.u().diagonal().iter().copied().collect(), lu.solve(rhs))
    }

    fn check(b1: &MatN, rhs: &VecN) {
        let ours = Lu::new(b1);
        let (diag, want) = nalgebra_solve(b1, rhs);
        let got_diag: Vec<f64> = (0..N).map(|i| ours.lu[i][i]).collect();
        assert_eq!(
            got_diag.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            diag.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let got = ours.solve(rhs);
        assert_eq!(got.map(|v| v.map(f64::to_bits)), want.map(|v| v.map(f64::to_bits)), "{b1}");
    }

    proptest! {
        /// Bit for bit nalgebra's LU (U's diagonal and the solution) on
        /// dense matrices, with some columns zeroed or repeated.
        #[test]
        fn the_lu_is_nalgebras_bit_for_bit(
            entries in proptest::collection::vec(-1e3f64..1e3, N * N),
            rhs in proptest::collection::vec(-1.0f64..1.0, N),
            zero_col in 0..2 * N,
            copy_col in 0..2 * N,
        ) {
            let mut b1 = MatN::from_column_slice(&entries);
            if zero_col < N {
                b1.column_mut(zero_col).fill(0.0);
            }
            if copy_col + 1 < N {
                let c = b1.column(copy_col).clone_owned();
                b1.set_column(copy_col + 1, &c);
            }
            check(&b1, &VecN::from_column_slice(&rhs));
        }
    }

    /// The command the law gets is nalgebra's, well conditioned or not.
    #[test]
    fn the_input_solve_falls_back_on_a_singular_gain() {
        let mut b1 = MatN::identity();
        b1[(3, 3)] = 0.0;
        let r = VecN::from_element(1.0);
        let u = solve_input(&b1, &r, 1e-9);
        assert!(u.iter().all(|x| x.is_finite()));
        assert!(u[3].abs() < 1e-6, "the unactuated output gets no command: {u}");
        check(&MatN::identity(), &r);
    }
}
