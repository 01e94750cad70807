//! The control step's input solve `B̂1 u = r` (14 × 14; docs/design/reference.md
//! §4.3): LU with partial pivoting while B̂1 is well conditioned, else the
//! Tikhonov least-squares solution.
//!
//! Both on [`reference::linalg`]'s fixed-array factorizations, which give
//! nalgebra's results bit for bit, faster (the solve is about a seventh of
//! the control step).

use reference::linalg::{gram, transpose_times, Cholesky, Lu};
use reference::types::{MatN, VecN, N};

/// `B̂1 u = r`: LU while B̂1 is well conditioned (smallest |U_ii| above
/// 1e-9 × the largest), else the Tikhonov least-squares solution
/// `(B̂1ᵀB̂1 + μI) u = B̂1ᵀ r` with μ relative to the largest squared
/// column norm (zeros if even that fails).
pub fn solve_input(b1: &MatN, rhs: &VecN, regularization: f64) -> VecN {
    let lu = Lu::new(b1);
    let (lo, hi) =
        lu.u_diagonal().iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), d| (lo.min(d.abs()), hi.max(d.abs())));
    if hi > 0.0 && lo > 1e-9 * hi {
        if let Some(u) = lu.solve(rhs) {
            return u;
        }
    }
    let scale = (0..N).map(|j| b1.column(j).norm_squared()).fold(0.0, f64::max);
    let mut normal = gram(b1);
    for i in 0..N {
        normal[(i, i)] += regularization.max(1e-12) * scale;
    }
    Cholesky::new(&normal).map(|c| c.solve(&transpose_times(b1, rhs))).unwrap_or_else(VecN::zeros)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The command the law gets is nalgebra's, well conditioned or not.
    #[test]
    fn the_input_solve_falls_back_on_a_singular_gain() {
        let mut b1 = MatN::identity();
        b1[(3, 3)] = 0.0;
        let r = VecN::from_element(1.0);
        let u = solve_input(&b1, &r, 1e-9);
        assert!(u.iter().all(|x| x.is_finite()));
        assert!(u[3].abs() < 1e-6, "the unactuated output gets no command: {u}");
        let mut normal = b1.transpose() * b1;
        let scale = 1.0;
        for i in 0..N {
            normal[(i, i)] += 1e-9 * scale;
        }
        let want = normal.cholesky().map(|c| c.solve(&(b1.transpose() * r))).unwrap();
        assert_eq!(u.map(f64::to_bits), want.map(f64::to_bits));
        let well = MatN::identity() * 2.0;
        assert_eq!(solve_input(&well, &r, 1e-9).map(f64::to_bits), well.lu().solve(&r).unwrap().map(f64::to_bits));
    }
}
