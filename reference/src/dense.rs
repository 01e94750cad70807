//! Vectors and square matrices over the robot's `n` outputs or actuators:
//! a run-time length `n ≤ msgs::N_MAX`, a fixed capacity, `Copy`, never on
//! the heap (the flight and plant loops allocate nothing).
//!
//! The arithmetic is nalgebra's: elementwise operations here, reductions
//! and products through nalgebra views of the first `n` entries
//! ([`VecN::as_view`], [`MatN::as_view`]), in nalgebra's order, so a result
//! is bit for bit what `SVector<f64, n>` / `SMatrix<f64, n, n>` give (the
//! tests below hold each to it). A length mismatch between operands is a
//! programming error and panics; lengths from outside are checked where
//! they enter (`msgs::SensorFrame::has_shape`, the loader).

use msgs::N_MAX;
use nalgebra::{DMatrixView, DMatrixViewMut, DVectorView, DVectorViewMut};
use std::ops::{Add, AddAssign, Deref, DerefMut, Div, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign};
use wide::f64x4;

/// A vector of `n` entries; entries past `n` are zero.
#[derive(Clone, Copy, PartialEq)]
pub struct VecN {
    n: usize,
    data: [f64; N_MAX],
}

impl Default for VecN {
    /// The empty vector (n = 0).
    fn default() -> Self {
        Self::zeros(0)
    }
}

impl VecN {
    /// `n` zeros. Panics past `N_MAX`.
    #[inline]
    pub fn zeros(n: usize) -> Self {
        assert!(n <= N_MAX, "a vector of {n} entries; the capacity is msgs::N_MAX = {N_MAX}");
        Self { n, data: [0.0; N_MAX] }
    }

    /// `n` copies of `x`.
    pub fn from_element(n: usize, x: f64) -> Self {
        Self::from_fn(n, |_| x)
    }

    /// Entry `i` is `f(i)`.
    #[inline]
    pub fn from_fn(n: usize, mut f: impl FnMut(usize) -> f64) -> Self {
        let mut v = Self::zeros(n);
        v.data[..n].iter_mut().enumerate().for_each(|(i, x)| *x = f(i));
        v
    }

    /// The entries of `s`, `n = s.len()`.
    #[inline]
    pub fn from_column_slice(s: &[f64]) -> Self {
        let mut v = Self::zeros(s.len());
        v.data[..s.len()].copy_from_slice(s);
        v
    }

    /// The zero vector of this one's length.
    #[inline]
    pub fn zeros_like(&self) -> Self {
        Self::zeros(self.n)
    }

    #[inline]
    pub fn as_slice(&self) -> &[f64] {
        &self.data[..self.n]
    }

    #[inline]
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data[..self.n]
    }

    /// The `n` entries as a nalgebra column (no copy).
    pub fn as_view(&self) -> DVectorView<'_, f64> {
        DVectorView::from_slice(self.as_slice(), self.n)
    }

    pub fn as_view_mut(&mut self) -> DVectorViewMut<'_, f64> {
        let n = self.n;
        DVectorViewMut::from_slice(self.as_mut_slice(), n)
    }

    /// `f` of each entry.
    pub fn map(&self, mut f: impl FnMut(f64) -> f64) -> Self {
        Self::from_fn(self.n, |i| f(self.data[i]))
    }

    /// `f` of each pair of entries.
    pub fn zip_map(&self, other: &Self, mut f: impl FnMut(f64, f64) -> f64) -> Self {
        self.same_len(other);
        Self::from_fn(self.n, |i| f(self.data[i], other.data[i]))
    }

    /// Entrywise product.
    pub fn component_mul(&self, other: &Self) -> Self {
        self.zip_map(other, |a, b| a * b)
    }

    /// `Σ aᵢ bᵢ`, nalgebra's unrolled sum.
    pub fn dot(&self, other: &Self) -> f64 {
        self.same_len(other);
        self.as_view().dot(&other.as_view())
    }

    pub fn norm_squared(&self) -> f64 {
        self.as_view().norm_squared()
    }

    pub fn norm(&self) -> f64 {
        self.as_view().norm()
    }

    /// The largest |entry| (0 for the empty vector).
    pub fn amax(&self) -> f64 {
        self.as_view().amax()
    }

    /// |entry| of each entry.
    pub fn abs(&self) -> Self {
        self.map(f64::abs)
    }

    fn same_len(&self, other: &Self) {
        assert_eq!(self.n, other.n, "vectors of {} and {} entries", self.n, other.n);
    }
}

/// A message's array of the vector's length.
impl From<VecN> for msgs::Bounded<f64, N_MAX> {
    fn from(v: VecN) -> Self {
        Self::from_slice(v.as_slice()).expect("a VecN is within N_MAX")
    }
}

impl Deref for VecN {
    type Target = [f64];
    #[inline]
    fn deref(&self) -> &[f64] {
        self.as_slice()
    }
}

impl DerefMut for VecN {
    #[inline]
    fn deref_mut(&mut self) -> &mut [f64] {
        self.as_mut_slice()
    }
}

impl std::fmt::Debug for VecN {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_slice().fmt(f)
    }
}

/// `$op` entrywise over two vectors, for every mix of values and references.
macro_rules! entrywise {
    ($tr:ident $f:ident $op:tt, $tra:ident $fa:ident) => {
        impl $tr<&VecN> for &VecN {
            type Output = VecN;
            fn $f(self, rhs: &VecN) -> VecN {
                self.zip_map(rhs, |a, b| a $op b)
            }
        }
        impl $tr<VecN> for VecN {
            type Output = VecN;
            fn $f(self, rhs: VecN) -> VecN {
                &self $op &rhs
            }
        }
        impl $tr<&VecN> for VecN {
            type Output = VecN;
            fn $f(self, rhs: &VecN) -> VecN {
                &self $op rhs
            }
        }
        impl $tr<VecN> for &VecN {
            type Output = VecN;
            fn $f(self, rhs: VecN) -> VecN {
                self $op &rhs
            }
        }
        impl $tra<&VecN> for VecN {
            fn $fa(&mut self, rhs: &VecN) {
                *self = &*self $op rhs;
            }
        }
        impl $tra<VecN> for VecN {
            fn $fa(&mut self, rhs: VecN) {
                *self = &*self $op &rhs;
            }
        }
    };
}
entrywise!(Add add +, AddAssign add_assign);
entrywise!(Sub sub -, SubAssign sub_assign);

/// `$op` of every entry with a scalar on the right.
macro_rules! scalar_right {
    ($tr:ident $f:ident $op:tt) => {
        impl $tr<f64> for VecN {
            type Output = VecN;
            fn $f(self, k: f64) -> VecN {
                self.map(|a| a $op k)
            }
        }
        impl $tr<f64> for &VecN {
            type Output = VecN;
            fn $f(self, k: f64) -> VecN {
                self.map(|a| a $op k)
            }
        }
    };
}
scalar_right!(Mul mul *);
scalar_right!(Div div /);

impl Mul<VecN> for f64 {
    type Output = VecN;
    fn mul(self, v: VecN) -> VecN {
        v.map(|a| self * a)
    }
}

impl MulAssign<f64> for VecN {
    fn mul_assign(&mut self, k: f64) {
        self.as_mut_slice().iter_mut().for_each(|a| *a *= k);
    }
}

impl Neg for VecN {
    type Output = VecN;
    fn neg(self) -> VecN {
        self.map(|a| -a)
    }
}

impl Neg for &VecN {
    type Output = VecN;
    fn neg(self) -> VecN {
        self.map(|a| -a)
    }
}

/// An `n × n` matrix, column-major with column stride `n` (the first `n²`
/// entries of its buffer, nalgebra's layout); entries past them zero.
/// A product takes its left matrix by reference (`&a * x`): a copy of
/// the capacity (8 KiB) per product is what the loop must not pay.
#[derive(Clone, Copy, PartialEq)]
pub struct MatN {
    n: usize,
    data: [f64; N_MAX * N_MAX],
}

impl Default for MatN {
    /// The empty matrix (n = 0).
    fn default() -> Self {
        Self::zeros(0)
    }
}

impl MatN {
    /// The `n × n` zero matrix. Panics past `N_MAX`.
    #[inline]
    pub fn zeros(n: usize) -> Self {
        assert!(n <= N_MAX, "a {n} × {n} matrix; the capacity is msgs::N_MAX = {N_MAX}");
        Self { n, data: [0.0; N_MAX * N_MAX] }
    }

    pub fn identity(n: usize) -> Self {
        Self::from_fn(n, |i, j| if i == j { 1.0 } else { 0.0 })
    }

    pub fn from_element(n: usize, x: f64) -> Self {
        Self::from_fn(n, |_, _| x)
    }

    /// Entry `(i, j)` is `f(i, j)`, filled column by column.
    pub fn from_fn(n: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut m = Self::zeros(n);
        for j in 0..n {
            for i in 0..n {
                m.data[j * n + i] = f(i, j);
            }
        }
        m
    }

    /// `n × n` from `n²` entries in column-major order. Panics on another count.
    pub fn from_column_slice(n: usize, s: &[f64]) -> Self {
        assert_eq!(s.len(), n * n, "{} entries for a {n} × {n} matrix", s.len());
        let mut m = Self::zeros(n);
        m.data[..n * n].copy_from_slice(s);
        m
    }

    /// The zero matrix of this one's size.
    #[inline]
    pub fn zeros_like(&self) -> Self {
        Self::zeros(self.n)
    }

    /// Rows = columns = n.
    #[inline]
    pub fn n(&self) -> usize {
        self.n
    }

    #[inline]
    pub fn nrows(&self) -> usize {
        self.n
    }

    #[inline]
    pub fn ncols(&self) -> usize {
        self.n
    }

    /// The `n²` entries, column-major.
    #[inline]
    pub fn as_slice(&self) -> &[f64] {
        &self.data[..self.n * self.n]
    }

    #[inline]
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data[..self.n * self.n]
    }

    /// The entries, column-major.
    pub fn iter(&self) -> std::slice::Iter<'_, f64> {
        self.as_slice().iter()
    }

    pub fn iter_mut(&mut self) -> std::slice::IterMut<'_, f64> {
        self.as_mut_slice().iter_mut()
    }

    /// Column `j`.
    #[inline]
    pub fn column(&self, j: usize) -> &[f64] {
        &self.data[j * self.n..(j + 1) * self.n]
    }

    #[inline]
    pub fn column_mut(&mut self, j: usize) -> &mut [f64] {
        let n = self.n;
        &mut self.data[j * n..(j + 1) * n]
    }

    /// The columns, each `n` long.
    pub fn columns_mut(&mut self) -> std::slice::ChunksExactMut<'_, f64> {
        let n = self.n.max(1);
        self.data[..self.n * self.n].chunks_exact_mut(n)
    }

    /// The matrix as a nalgebra matrix (no copy).
    pub fn as_view(&self) -> DMatrixView<'_, f64> {
        DMatrixView::from_slice(self.as_slice(), self.n, self.n)
    }

    pub fn as_view_mut(&mut self) -> DMatrixViewMut<'_, f64> {
        let n = self.n;
        DMatrixViewMut::from_slice(self.as_mut_slice(), n, n)
    }

    pub fn fill(&mut self, x: f64) {
        self.as_mut_slice().fill(x);
    }

    /// Take `other`'s entries (the same `n`): `n²` copied, not the capacity.
    pub fn copy_from(&mut self, other: &MatN) {
        assert_eq!(self.n, other.n, "a {0} × {0} matrix from a {1} × {1} one", self.n, other.n);
        self.as_mut_slice().copy_from_slice(other.as_slice());
    }

    pub fn diagonal(&self) -> VecN {
        VecN::from_fn(self.n, |i| self[(i, i)])
    }

    pub fn transpose(&self) -> Self {
        Self::from_fn(self.n, |i, j| self[(j, i)])
    }

    /// `f` of each entry.
    pub fn map(&self, mut f: impl FnMut(f64) -> f64) -> Self {
        let mut m = *self;
        m.iter_mut().for_each(|x| *x = f(*x));
        m
    }

    /// The largest |entry|.
    pub fn amax(&self) -> f64 {
        self.as_view().amax()
    }

    /// |entry| of each entry.
    pub fn abs(&self) -> Self {
        self.map(f64::abs)
    }

    /// `|a_j|²` of column `j`, nalgebra's unrolled sum.
    pub fn column_norm_squared(&self, j: usize) -> f64 {
        DVectorView::from_slice(self.column(j), self.n).norm_squared()
    }

    /// `A⁻¹` as nalgebra's `try_inverse` computes it (partial-pivoting LU,
    /// the identity solved column by column); None when a pivot is zero.
    pub fn try_inverse(&self) -> Option<Self> {
        let lu = crate::linalg::Lu::new(self);
        let mut inv = self.zeros_like();
        for j in 0..self.n {
            let x = lu.solve(&VecN::from_fn(self.n, |i| if i == j { 1.0 } else { 0.0 }))?;
            inv.column_mut(j).copy_from_slice(&x);
        }
        Some(inv)
    }

    /// `y = A x`, nalgebra's order: `a₀ x₀`, then `+ aⱼ xⱼ` column by column.
    fn times(&self, x: &VecN) -> VecN {
        assert_eq!(self.n, x.len(), "a {0} × {0} matrix times {1} entries", self.n, x.len());
        let mut y = VecN::zeros(self.n);
        gemv(self.as_slice(), x.as_slice(), y.as_mut_slice());
        y
    }

    /// `A B`, column by column as [`MatN::times`].
    fn times_matrix(&self, b: &MatN) -> MatN {
        assert_eq!(self.n, b.n, "a {0} × {0} matrix times a {1} × {1} one", self.n, b.n);
        let mut out = self.zeros_like();
        let n = self.n;
        for j in 0..n {
            gemv(self.as_slice(), b.column(j), &mut out.data[j * n..(j + 1) * n]);
        }
        out
    }

    fn entrywise(&self, other: &MatN, f: impl Fn(f64, f64) -> f64) -> MatN {
        assert_eq!(self.n, other.n, "a {0} × {0} matrix and a {1} × {1} one", self.n, other.n);
        let mut m = *self;
        m.iter_mut().zip(other.iter()).for_each(|(a, b)| *a = f(*a, *b));
        m
    }
}

crate::avx_dispatch!(
    /// `y = A x` for column-major `A` (`y.len()` rows, `x.len()` columns)
    /// as nalgebra's `gemv(1, A, x, 0)` computes it — `y = a₀ x₀`, then
    /// `y ← y + aⱼ xⱼ` for each later column, no fused multiply-add — over
    /// plain slices, four rows a step where the CPU has AVX: nalgebra's
    /// run-time-size views pay index arithmetic on every entry.
    fn gemv = gemv_plain / avx_gemv (a: &[f64], x: &[f64], y: &mut [f64])
);

/// `$sized::<n>(args)` (the arguments in one parenthesis) where `n` is
/// one of `[sizes]` (compiled with the size known: loops unrolled, short
/// columns in registers), `$any(args)` for any other; each pair of
/// instances does the same operations in the same order. The flight's
/// RPEM kernels use it too, over their own sizes.
#[macro_export]
macro_rules! by_size {
    ($n:expr, [$($size:literal),*], $sized:ident, $any:ident, $args:tt) => {
        match $n {
            $($size => $sized::<$size> $args,)*
            _ => $any $args,
        }
    };
}

/// [`by_size!`] over the shipped robots' sizes (rows of the n × n kernels).
macro_rules! by_rows {
    ($n:expr, $sized:ident, $any:ident, $($arg:expr),*) => {
        $crate::by_size!($n, [9, 12, 13, 14, 20], $sized, $any, ($($arg),*))
    };
}
pub(crate) use by_rows;

/// `y_k ← y_k − c a_k` over two equally long slices.
#[inline(always)]
pub fn sub_scaled(y: &mut [f64], c: f64, a: &[f64]) {
    let cv = f64x4::splat(c);
    zip_lanes(y, a, |y, a| y - cv * a, |y, a| y - c * a);
}

/// `y_k ← y_k + a_k x` over two equally long slices.
#[inline(always)]
pub fn add_scaled(y: &mut [f64], a: &[f64], x: f64) {
    let xv = f64x4::splat(x);
    zip_lanes(y, a, |y, a| y + a * xv, |y, a| y + a * x);
}

/// `y_k ← a_k x` over two equally long slices.
#[inline(always)]
pub fn set_scaled(y: &mut [f64], a: &[f64], x: f64) {
    let xv = f64x4::splat(x);
    zip_lanes(y, a, |_, a| a * xv, |_, a| a * x);
}

/// `y_k ← f(y_k, a_k)` four entries at a time, then the rest one by one:
/// each lane does the scalar operations (no fused multiply-add), so the
/// result is the plain loop's, where LLVM's vectorizer wants sixteen
/// entries and leaves a 14-row column scalar.
#[inline(always)]
fn zip_lanes(y: &mut [f64], a: &[f64], lanes: impl Fn(f64x4, f64x4) -> f64x4, one: impl Fn(f64, f64) -> f64) {
    assert_eq!(y.len(), a.len(), "zipped slices of {} and {} entries", y.len(), a.len());
    let (mut ys, mut as_) = (y.chunks_exact_mut(4), a.chunks_exact(4));
    for (yb, ab) in (&mut ys).zip(&mut as_) {
        let (yv, av) =
            (f64x4::from(<[f64; 4]>::try_from(&*yb).unwrap()), f64x4::from(<[f64; 4]>::try_from(ab).unwrap()));
        yb.copy_from_slice(&lanes(yv, av).to_array());
    }
    for (yk, &ak) in ys.into_remainder().iter_mut().zip(as_.remainder()) {
        *yk = one(*yk, ak);
    }
}

#[inline(always)]
fn gemv_plain(a: &[f64], x: &[f64], y: &mut [f64]) {
    let rows = y.len();
    assert_eq!(a.len(), rows * x.len(), "a matrix of {} entries for {} × {}", a.len(), rows, x.len());
    if x.is_empty() {
        y.fill(0.0);
        return;
    }
    // y held in registers across the columns where the row count is known.
    by_rows!(rows, gemv_rows, gemv_any, a, x, y)
}

#[inline(always)]
fn gemv_rows<const R: usize>(a: &[f64], x: &[f64], y: &mut [f64]) {
    let column = |j: usize| -> &[f64; R] { a[j * R..(j + 1) * R].try_into().expect("R rows") };
    let a0 = column(0);
    let mut acc: [f64; R] = std::array::from_fn(|k| a0[k] * x[0]);
    for (j, &xj) in x.iter().enumerate().skip(1) {
        let aj = column(j);
        for k in 0..R {
            acc[k] += aj[k] * xj;
        }
    }
    y.copy_from_slice(&acc);
}

#[inline(always)]
fn gemv_any(a: &[f64], x: &[f64], y: &mut [f64]) {
    let rows = y.len();
    set_scaled(y, &a[..rows], x[0]);
    for (col, &xj) in a[rows..].chunks_exact(rows).zip(&x[1..]) {
        add_scaled(y, col, xj);
    }
}

impl Index<(usize, usize)> for MatN {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        assert!(i < self.n && j < self.n, "entry ({i}, {j}) of a {0} × {0} matrix", self.n);
        &self.data[j * self.n + i]
    }
}

impl IndexMut<(usize, usize)> for MatN {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        assert!(i < self.n && j < self.n, "entry ({i}, {j}) of a {0} × {0} matrix", self.n);
        &mut self.data[j * self.n + i]
    }
}

impl Mul<&VecN> for &MatN {
    type Output = VecN;
    fn mul(self, x: &VecN) -> VecN {
        self.times(x)
    }
}

impl Mul<VecN> for &MatN {
    type Output = VecN;
    fn mul(self, x: VecN) -> VecN {
        self.times(&x)
    }
}

impl Mul<&MatN> for &MatN {
    type Output = MatN;
    fn mul(self, b: &MatN) -> MatN {
        self.times_matrix(b)
    }
}

impl Mul<MatN> for &MatN {
    type Output = MatN;
    fn mul(self, b: MatN) -> MatN {
        self.times_matrix(&b)
    }
}

impl Neg for MatN {
    type Output = MatN;
    fn neg(self) -> MatN {
        self.map(|a| -a)
    }
}

impl Neg for &MatN {
    type Output = MatN;
    fn neg(self) -> MatN {
        self.map(|a| -a)
    }
}

impl Mul<f64> for MatN {
    type Output = MatN;
    fn mul(self, k: f64) -> MatN {
        self.map(|a| a * k)
    }
}

impl Mul<f64> for &MatN {
    type Output = MatN;
    fn mul(self, k: f64) -> MatN {
        self.map(|a| a * k)
    }
}

impl Add<MatN> for MatN {
    type Output = MatN;
    fn add(self, b: MatN) -> MatN {
        self.entrywise(&b, |x, y| x + y)
    }
}

impl Sub<MatN> for MatN {
    type Output = MatN;
    fn sub(self, b: MatN) -> MatN {
        self.entrywise(&b, |x, y| x - y)
    }
}

impl std::fmt::Debug for MatN {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_view().fmt(f)
    }
}

impl std::fmt::Display for MatN {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_view().fmt(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};
    use proptest::prelude::*;

    const K: usize = 14;

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    proptest! {
        /// Products, reductions and the inverse are `SMatrix<f64, 14, 14>`'s
        /// bit for bit (the sizes the reference missions fly).
        #[test]
        fn the_arithmetic_is_nalgebras_fixed_size_bit_for_bit(
            a in proptest::collection::vec(-1e3f64..1e3, K * K),
            b in proptest::collection::vec(-1e3f64..1e3, K * K),
            x in proptest::collection::vec(-1.0f64..1.0, K),
        ) {
            let (sa, sb, sx) = (SMatrix::<f64, K, K>::from_column_slice(&a), SMatrix::<f64, K, K>::from_column_slice(&b), SVector::<f64, K>::from_column_slice(&x));
            let (ma, mb, vx) = (MatN::from_column_slice(K, &a), MatN::from_column_slice(K, &b), VecN::from_column_slice(&x));
            prop_assert_eq!(bits(&(&ma * vx)), bits((sa * sx).as_slice()));
            prop_assert_eq!(bits((&ma * mb).as_slice()), bits((sa * sb).as_slice()));
            prop_assert_eq!(bits(ma.transpose().as_slice()), bits(sa.transpose().as_slice()));
            prop_assert_eq!(vx.norm().to_bits(), sx.norm().to_bits());
            prop_assert_eq!(vx.dot(&(&ma * vx)).to_bits(), sx.dot(&(sa * sx)).to_bits());
            prop_assert_eq!(ma.amax().to_bits(), sa.amax().to_bits());
            let (ours, theirs) = (ma.try_inverse(), sa.try_inverse());
            prop_assert_eq!(ours.map(|m| bits(m.as_slice())), theirs.map(|m| bits(m.as_slice())));
        }
    }

    proptest! {
        /// The product compiled for a known row count is the run-time one's
        /// bit for bit, at every size compiled so.
        #[test]
        fn the_sized_product_is_the_run_time_one(
            size in prop::sample::select(vec![9usize, 12, 13, 14, 20]),
            entries in proptest::collection::vec(-1e3f64..1e3, 20 * 20),
            x in proptest::collection::vec(-1.0f64..1.0, 20),
        ) {
            let (a, x) = (&entries[..size * size], &x[..size]);
            let (mut sized, mut any) = (vec![0.0; size], vec![0.0; size]);
            gemv_plain(a, x, &mut sized);
            gemv_any(a, x, &mut any);
            prop_assert_eq!(bits(&sized), bits(&any));
        }
    }

    #[test]
    fn a_singular_matrix_has_no_inverse_and_entries_past_n_stay_zero() {
        let mut m = MatN::identity(7);
        m[(3, 3)] = 0.0;
        assert!(m.try_inverse().is_none());
        let v = VecN::from_element(7, 2.0) * 3.0 - VecN::from_element(7, 1.0);
        assert_eq!(v.as_slice(), &[5.0; 7]);
        assert!(v.data[7..].iter().all(|&x| x == 0.0));
        assert_eq!(VecN::zeros(0).amax(), 0.0);
    }

    #[test]
    #[should_panic(expected = "vectors of 7 and 8 entries")]
    fn a_length_mismatch_is_named() {
        let _ = VecN::zeros(7) + VecN::zeros(8);
    }
}
