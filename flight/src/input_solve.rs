//! The control step's input solve `B̂1 u = r` (n × n; docs/design/reference.md
//! §4.3): LU with partial pivoting while B̂1 is well conditioned, else the
//! Tikhonov least-squares solution.
//!
//! Both on [`reference::linalg`]'s fixed-array factorizations, which give
//! nalgebra's results bit for bit, faster (the solve is about a seventh of
//! the control step).

use reference::linalg::{gram, transpose_times, Cholesky, Lu};
use reference::types::{MatN, VecN};

/// The input solve with its factorization kept from cycle to cycle (the
/// flight's `Data`: refactored in place, no copy of a matrix's capacity).
#[derive(Clone, Debug)]
pub struct InputSolve {
    lu: Lu,
}

impl InputSolve {
    /// For `n × n` input gains.
    pub fn new(n: usize) -> Self {
        Self { lu: Lu::new(&MatN::identity(n)) }
    }

    /// `B̂1 u = r`: LU while B̂1 is well conditioned (smallest |U_ii| above
    /// 1e-9 × the largest), else the Tikhonov least-squares solution
    /// `(B̂1ᵀB̂1 + μI) u = B̂1ᵀ r` with μ relative to the largest squared
    /// column norm (zeros if even that fails).
    pub fn solve(&mut self, b1: &MatN, rhs: &VecN, regularization: f64) -> VecN {
        self.lu.refactor(b1);
        solve_factored(&self.lu, b1, rhs, regularization)
    }
}

/// [`InputSolve::solve`] on a fresh factorization (tests, benches).
pub fn solve_input(b1: &MatN, rhs: &VecN, regularization: f64) -> VecN {
    solve_factored(&Lu::new(b1), b1, rhs, regularization)
}

fn solve_factored(lu: &Lu, b1: &MatN, rhs: &VecN, regularization: f64) -> VecN {
    let (lo, hi) =
        lu.u_diagonal().iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), d| (lo.min(d.abs()), hi.max(d.abs())));
    if hi > 0.0 && lo > 1e-9 * hi {
        if let Some(u) = lu.solve(rhs) {
            return u;
        }
    }
    let n = b1.n();
    let scale = (0..n).map(|j| b1.column_norm_squared(j)).fold(0.0, f64::max);
    let mut normal = gram(b1);
    for i in 0..n {
        normal[(i, i)] += regularization.max(1e-12) * scale;
    }
    Cholesky::new(&normal).as_ref().map(|c| c.solve(&transpose_times(b1, rhs))).unwrap_or_else(|| rhs.zeros_like())
}

#[cfg(test)]
mod tests {
    use super::*;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    /// The command the law gets is nalgebra's, well conditioned or not.
    #[test]
    fn the_input_solve_falls_back_on_a_singular_gain() {
        let mut b1 = MatN::identity(N);
        b1[(3, 3)] = 0.0;
        let r = VecN::from_element(N, 1.0);
        let u = solve_input(&b1, &r, 1e-9);
        assert!(u.iter().all(|x| x.is_finite()));
        assert!(u[3].abs() < 1e-6, "the unactuated output gets no command: {u:?}");
        type Fixed = nalgebra::SMatrix<f64, N, N>;
        let (fb, fr) = (Fixed::from_column_slice(b1.as_slice()), nalgebra::SVector::<f64, N>::from_column_slice(&r));
        let mut normal = fb.transpose() * fb;
        let scale = 1.0;
        for i in 0..N {
            normal[(i, i)] += 1e-9 * scale;
        }
        let want = normal.cholesky().map(|c| c.solve(&(fb.transpose() * fr))).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&u), bits(want.as_slice()));
        let well = MatN::identity(N) * 2.0;
        let fw = Fixed::from_column_slice(well.as_slice());
        assert_eq!(bits(&solve_input(&well, &r, 1e-9)), bits(fw.lu().solve(&fr).unwrap().as_slice()));
    }
}
