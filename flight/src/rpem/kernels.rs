//! The two n² kernels of an RPEM update, on Q (n × n, symmetric, full
//! column-major storage; see [`super::Rpem`]):
//!
//! * [`symmetric_times`]: `a = Q x` (n), Eq. (34)'s `P ψ` in Q's scale;
//! * [`diagonal`]: the drift added to Q's diagonal, the updated variances
//!   checked for divergence and capped (D rescaled where a cap binds);
//! * [`downdate`]: `Q ← Q − b bᵀ` (n × n, in place), the rest of the
//!   Riccati update of Eq. (35) in Q's scale.
//!
//! Each is instantiated at compile time for the common parameter counts
//! (the default orders give 4 + 4m: 8 … 24), so the loops are unrolled
//! and `a` stays in registers, with a plain loop for the rest; and, on
//! x86-64, compiled once more for AVX and chosen at run time when the CPU
//! has it. Every instance does the same operations in the same order as
//! the plain loop — Rust never contracts `a * b + c` into an FMA, and AVX
//! adds and multiplies round as SSE2 does — so the result is bit for bit
//! the same whichever runs.

reference::avx_dispatch!(
    /// `out = Q x`, accumulated column by column (k = 0, 1, …), from 0.
    pub(crate) fn symmetric_times = times_sized / avx_symmetric_times (q: &[f64], x: &[f64], out: &mut [f64])
);

reference::avx_dispatch!(
    /// `Q ← Q − b bᵀ` over both triangles: `b_r b_c` is the same product for
    /// (r, c) and (c, r), so Q stays exactly symmetric.
    pub(crate) fn downdate = downdate_sized / avx_downdate (q: &mut [f64], b: &[f64])
);

/// What the diagonal pass found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Diagonal {
    /// A variance (before or after the update) beyond the divergence limit, or NaN.
    pub diverged: bool,
    /// Some variance reached its cap (its D_k shrunk).
    pub capped: bool,
    /// Some D_k fell below [`D_FLOOR`].
    pub renormalize: bool,
}

/// An entry's flags as one mask, ORed over the entries: a fold over N
/// triples of bools costs more than the arithmetic.
const DIVERGED: u8 = 1;
const CAPPED: u8 = 2;
const RENORMALIZE: u8 = 4;

impl Diagonal {
    /// The flags of the entries' ORed masks.
    #[inline(always)]
    fn from_mask(all: u8) -> Self {
        Self { diverged: all & DIVERGED != 0, capped: all & CAPPED != 0, renormalize: all & RENORMALIZE != 0 }
    }
}

/// Below this, D is folded back into Q (Q's entries grow as D shrinks).
pub(crate) const D_FLOOR: f64 = 1.0 / 65536.0;
/// A variance this many times its cap is divergence (reset), not wind-up.
pub(crate) const DIVERGENCE_FACTOR: f64 = 1e6;

reference::avx_dispatch!(
    /// The updated diagonal, `P_kk = D_k² (Q_kk + R1_k/D_k² − b_k²)` for each
    /// k (`r1_t` holds R1_k/D_k²): Q_kk gets its drift (the downdate then only
    /// subtracts b bᵀ); a variance beyond [`DIVERGENCE_FACTOR`] × max(cap_k,
    /// R1_k), before or after, is divergence (a blown-up variance of an observed
    /// parameter comes out of the update small again, the difference of two
    /// huge numbers, so the one it went in with is checked too); one beyond its
    /// cap rescales `D_k ← D_k √(cap_k / P_kk)` and refreshes `r1_t[k]`.
    /// Computed for every k and selected where a cap binds, so the roots and
    /// divisions run four at a time; the values kept are the same operations.
    pub fn diagonal = diagonal_sized / avx_diagonal (
        q: &mut [f64], b: &[f64], cap: &[f64], r1: &[f64], r1_t: &mut [f64], d: &mut [f64]
    ) -> Diagonal
);

/// [`reference::by_size!`] over the default orders' parameter counts.
macro_rules! by_size {
    ($n:expr, $f:ident, $any:ident, $($arg:expr),*) => {
        reference::by_size!($n, [8, 12, 16, 20, 24], $f, $any, ($($arg),*))
    };
}

#[inline(always)]
fn times_sized(q: &[f64], x: &[f64], out: &mut [f64]) {
    by_size!(x.len(), times_n, times_any, q, x, out)
}

#[inline(always)]
fn downdate_sized(q: &mut [f64], b: &[f64]) {
    by_size!(b.len(), downdate_n, downdate_any, q, b)
}

#[inline(always)]
fn diagonal_sized(q: &mut [f64], b: &[f64], cap: &[f64], r1: &[f64], r1_t: &mut [f64], d: &mut [f64]) -> Diagonal {
    by_size!(b.len(), diagonal_n, diagonal_any, q, b, cap, r1, r1_t, d)
}

/// One entry of [`diagonal`]: `(drifted Q_kk, new D_k, new r1_t[k])` and
/// its flags' mask (diverged, capped, below the floor).
#[inline(always)]
fn diagonal_entry(qkk: f64, b: f64, cap: f64, r1: f64, r1_t: f64, dk: f64) -> ([f64; 3], u8) {
    let drifted = qkk + r1_t;
    let d2 = dk * dk;
    let old = d2 * qkk;
    let new = d2 * (drifted - b * b);
    let limit = DIVERGENCE_FACTOR * cap.max(r1);
    let diverged = !(old <= limit) | !(new <= limit);
    let capped = new > cap;
    let d_capped = dk * (cap / new).sqrt();
    let r1_capped = r1 / (d_capped * d_capped);
    let (dk, r1_t) = if capped { (d_capped, r1_capped) } else { (dk, r1_t) };
    let below = capped & !(dk >= D_FLOOR);
    ([drifted, dk, r1_t], (diverged as u8 * DIVERGED) | (capped as u8 * CAPPED) | (below as u8 * RENORMALIZE))
}

#[inline(always)]
fn diagonal_n<const N: usize>(
    q: &mut [f64],
    b: &[f64],
    cap: &[f64],
    r1: &[f64],
    r1_t: &mut [f64],
    d: &mut [f64],
) -> Diagonal {
    let (b, cap, r1): (&[f64; N], &[f64; N], &[f64; N]) =
        (b.try_into().expect("N"), cap.try_into().expect("N"), r1.try_into().expect("N"));
    let (r1_t, d): (&mut [f64; N], &mut [f64; N]) = (r1_t.try_into().expect("N"), d.try_into().expect("N"));
    assert_eq!(q.len(), N * N, "Q is {N} × {N}");
    let mut qd = [0.0; N];
    for k in 0..N {
        qd[k] = q[k * (N + 1)];
    }
    let mut flags = [0u8; N];
    for k in 0..N {
        let ([drifted, dk, r1_tk], f) = diagonal_entry(qd[k], b[k], cap[k], r1[k], r1_t[k], d[k]);
        (qd[k], d[k], r1_t[k], flags[k]) = (drifted, dk, r1_tk, f);
    }
    for k in 0..N {
        q[k * (N + 1)] = qd[k];
    }
    Diagonal::from_mask(flags.iter().fold(0, |acc, &f| acc | f))
}

#[inline(always)]
fn diagonal_any(q: &mut [f64], b: &[f64], cap: &[f64], r1: &[f64], r1_t: &mut [f64], d: &mut [f64]) -> Diagonal {
    let n = b.len();
    let mut all = 0;
    for k in 0..n {
        let ([drifted, dk, r1_tk], f) = diagonal_entry(q[k * (n + 1)], b[k], cap[k], r1[k], r1_t[k], d[k]);
        (q[k * (n + 1)], d[k], r1_t[k]) = (drifted, dk, r1_tk);
        all |= f;
    }
    Diagonal::from_mask(all)
}

#[inline(always)]
fn times_n<const N: usize>(q: &[f64], x: &[f64], out: &mut [f64]) {
    let x: &[f64; N] = x.try_into().expect("x has N entries");
    let mut o = [0.0; N];
    for (col, &xk) in q.chunks_exact(N).zip(x) {
        let col: &[f64; N] = col.try_into().expect("a column has N entries");
        for i in 0..N {
            o[i] += col[i] * xk;
        }
    }
    out.copy_from_slice(&o);
}

#[inline(always)]
fn times_any(q: &[f64], x: &[f64], out: &mut [f64]) {
    let n = x.len();
    out.fill(0.0);
    for (col, &xk) in q.chunks_exact(n).zip(x) {
        for (oi, ci) in out.iter_mut().zip(col) {
            *oi += ci * xk;
        }
    }
}

#[inline(always)]
fn downdate_n<const N: usize>(q: &mut [f64], b: &[f64]) {
    let b: &[f64; N] = b.try_into().expect("b has N entries");
    for (col, &bc) in q.chunks_exact_mut(N).zip(b) {
        let col: &mut [f64; N] = col.try_into().expect("a column has N entries");
        for r in 0..N {
            col[r] -= b[r] * bc;
        }
    }
}

#[inline(always)]
fn downdate_any(q: &mut [f64], b: &[f64]) {
    let n = b.len();
    for (col, &bc) in q.chunks_exact_mut(n).zip(b) {
        for (qr, &br) in col.iter_mut().zip(b) {
            *qr -= br * bc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.37e-3).collect();
        let mut q = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                q[c * n + r] = (((r + c) * 13 % 7) as f64 + 1.0) * 1e-4 / (1.0 + (r as f64 - c as f64).abs());
            }
        }
        (q, x)
    }

    /// Every instance gives the plain loop's bits, for sized and other n.
    #[test]
    fn every_instance_is_bit_identical_to_the_plain_loop() {
        for n in [1, 7, 8, 12, 13, 16, 20, 24, 30] {
            let (q, x) = data(n);
            let (mut a, mut want) = (vec![0.0; n], vec![0.0; n]);
            symmetric_times(&q, &x, &mut a);
            times_any(&q, &x, &mut want);
            assert_eq!(a, want, "Q x, n = {n}");
            let (mut q1, mut q2) = (q.clone(), q.clone());
            downdate(&mut q1, &x);
            downdate_any(&mut q2, &x);
            assert_eq!(q1, q2, "downdate, n = {n}");
            times_sized(&q, &x, &mut a);
            assert_eq!(a, want, "Q x without AVX, n = {n}");
            downdate_sized(&mut q2, &x);
            downdate_any(&mut q1, &x);
            assert_eq!(q1, q2, "downdate without AVX, n = {n}");
        }
    }

    /// The diagonal pass's values and flags are the plain loop's, for sized
    /// and other n, with no flag, a cap binding, a divergence and a D
    /// pushed below the floor (each on a middle entry).
    #[test]
    fn every_diagonal_instance_is_the_plain_loop() {
        for n in [1, 7, 8, 12, 13, 16, 20, 24, 30] {
            let (q0, b) = data(n);
            let k = n / 2;
            for case in 0..4 {
                let (mut q, mut cap, r1, mut d) = (q0.clone(), vec![1e-2; n], vec![1e-8; n], vec![1.0; n]);
                match case {
                    1 => cap[k] = 1e-9,
                    2 => q[k * (n + 1)] = 1e10,
                    3 => (cap[k], d[k]) = (1e-12, 2e-5),
                    _ => {}
                }
                let r1_t: Vec<f64> = r1.iter().zip(&d).map(|(r, d)| r / (d * d)).collect();
                let want = {
                    let (mut q, mut r1_t, mut d) = (q.clone(), r1_t.clone(), d.clone());
                    let f = diagonal_any(&mut q, &b, &cap, &r1, &mut r1_t, &mut d);
                    (f, q, r1_t, d)
                };
                assert_ne!(want.0 == Diagonal::default(), case > 0, "n = {n}, case {case}: {:?}", want.0);
                for sized in [false, true] {
                    let (mut q, mut r1_t, mut d) = (q.clone(), r1_t.clone(), d.clone());
                    let f = if sized {
                        diagonal_sized(&mut q, &b, &cap, &r1, &mut r1_t, &mut d)
                    } else {
                        diagonal(&mut q, &b, &cap, &r1, &mut r1_t, &mut d)
                    };
                    assert_eq!((f, q, r1_t, d), want.clone(), "n = {n}, case {case}, without AVX: {sized}");
                }
            }
        }
    }
}
