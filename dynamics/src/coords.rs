//! The paper's generalized coordinates (Eq. 7) and the maps to and from the
//! twist coordinates of the plant.
//!
//! `q = (R_C0, δ0, θ)`: base origin position in inertial axes (m), the base
//! Euler angles `δ0 = (φ, ϑ, ψ)` = (roll about x, pitch about y, yaw about z)
//! with the base orientation `R = Rz(ψ) Ry(ϑ) Rx(φ)` (ZYX yaw-pitch-roll),
//! and the joint angles (rad). The rates are `q̇ = (Ṙ_C0, δ̇0, θ̇)`. Roll
//! first makes q4-q6 line up with the base moments u4-u6 near level flight.
//!
//! The twist coordinates relate by `v = T(q) q̇` with
//! `T = blockdiag(Rᵀ, E(δ0), 1)`, `E` mapping Euler rates to the body-frame
//! angular velocity. The generalized forces then map by `Q = Tᵀ τ`, so
//! `J_Q` of Eq. (19) is `Tᵀ = blockdiag(R, Eᵀ, 1)` for a base wrench given
//! in base axes (`T0 = R`, `S0 = E`), and Eq. (8) reads
//! `H_p = Tᵀ H T`, `C_p = Tᵀ (H Ṫ q̇ + b)`.

use crate::crba::crba;
use crate::data::Data;
use crate::model::Model;
use crate::rnea::bias;
use nalgebra::{DMatrix, DVector, Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Euler angles `(φ, ϑ, ψ)` (rad) of a unit quaternion `[x, y, z, w]`,
/// `R = Rz(ψ) Ry(ϑ) Rx(φ)`, with `ϑ ∈ [−π/2, π/2]`.
pub fn euler_zyx_from_quat(xyzw: &[f64]) -> Vector3<f64> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]));
    let (r, p, y) = q.euler_angles();
    Vector3::new(r, p, y)
}

/// Rotation matrix of a unit quaternion `[x, y, z, w]` (normalized first).
pub fn rot_from_quat(xyzw: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]))
        .to_rotation_matrix()
        .into_inner()
}

/// Unit quaternion `[x, y, z, w]` of a rotation matrix.
pub fn quat_from_rot(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    [q.i, q.j, q.k, q.w]
}

/// Euler angles `(φ, ϑ, ψ)` of a rotation matrix, as [`euler_zyx_from_quat`].
pub fn euler_zyx_from_rot(r: &Matrix3<f64>) -> Vector3<f64> {
    euler_zyx_from_quat(&quat_from_rot(r))
}

/// Unit quaternion `[x, y, z, w]` of Euler angles `(φ, ϑ, ψ)`.
pub fn quat_from_euler_zyx(d: &Vector3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_euler_angles(d[0], d[1], d[2]);
    [q.i, q.j, q.k, q.w]
}

/// Rotation `Rz(ψ) Ry(ϑ) Rx(φ)` (base → inertial).
pub fn rot_from_euler_zyx(d: &Vector3<f64>) -> Matrix3<f64> {
    Rotation3::from_euler_angles(d[0], d[1], d[2]).into_inner()
}

/// Euler angles `(0, ϑ, ψ)` (rad) that point the base x axis along the
/// line of sight `los` (inertial), with no roll: the capture's goal
/// attitude (SPEC §4.1). Its y axis carries the grasp points.
pub fn line_of_sight_euler(los: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(0.0, (-los.z).atan2(los.x.hypot(los.y)), los.y.atan2(los.x))
}

/// `E(δ)`: body-frame angular velocity `ω = E δ̇`. Singular at `ϑ = ±π/2`.
pub fn euler_rate_matrix(d: &Vector3<f64>) -> Matrix3<f64> {
    let (sf, cf) = d[0].sin_cos();
    let (st, ct) = d[1].sin_cos();
    Matrix3::new(1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct)
}

/// `Ė(δ, δ̇) δ̇`.
pub fn euler_rate_matrix_dot_times(d: &Vector3<f64>, dd: &Vector3<f64>) -> Vector3<f64> {
    let (sf, cf) = d[0].sin_cos();
    let (st, ct) = d[1].sin_cos();
    let (fd, td, pd) = (dd[0], dd[1], dd[2]);
    Vector3::new(
        -ct * td * pd,
        -sf * fd * td + (cf * fd * ct - sf * st * td) * pd,
        -cf * fd * td + (-sf * fd * ct - cf * st * td) * pd,
    )
}

/// Plant state `(q, v)` → paper coordinates `(q_p, q̇_p)` (both length nv).
pub fn paper_from_state(q: &[f64], v: &[f64], qp: &mut [f64], qdp: &mut [f64]) {
    let n = q.len() - 7;
    let d = euler_zyx_from_quat(&q[3..7]);
    let r = rot_from_euler_zyx(&d);
    qp[0..3].copy_from_slice(&q[0..3]);
    qp[3..6].copy_from_slice(d.as_slice());
    qp[6..6 + n].copy_from_slice(&q[7..7 + n]);
    let rdot = r * Vector3::new(v[0], v[1], v[2]);
    let e = euler_rate_matrix(&d);
    let dd = e.lu().solve(&Vector3::new(v[3], v[4], v[5])).unwrap_or_else(Vector3::zeros);
    qdp[0..3].copy_from_slice(rdot.as_slice());
    qdp[3..6].copy_from_slice(dd.as_slice());
    qdp[6..6 + n].copy_from_slice(&v[6..6 + n]);
}

/// Paper coordinates → plant state.
pub fn state_from_paper(qp: &[f64], qdp: &[f64], q: &mut [f64], v: &mut [f64]) {
    let n = qp.len() - 6;
    let d = Vector3::new(qp[3], qp[4], qp[5]);
    let r = rot_from_euler_zyx(&d);
    q[0..3].copy_from_slice(&qp[0..3]);
    q[3..7].copy_from_slice(&quat_from_euler_zyx(&d));
    q[7..7 + n].copy_from_slice(&qp[6..6 + n]);
    let vl = r.transpose() * Vector3::new(qdp[0], qdp[1], qdp[2]);
    let w = euler_rate_matrix(&d) * Vector3::new(qdp[3], qdp[4], qdp[5]);
    v[0..3].copy_from_slice(vl.as_slice());
    v[3..6].copy_from_slice(w.as_slice());
    v[6..6 + n].copy_from_slice(&qdp[6..6 + n]);
}

/// Fill `t` (nv × nv) with `T(q_p)`: `v = T q̇_p`.
pub fn twist_map(qp: &[f64], t: &mut DMatrix<f64>) {
    let d = Vector3::new(qp[3], qp[4], qp[5]);
    t.fill_with_identity();
    t.view_mut((0, 0), (3, 3)).copy_from(&rot_from_euler_zyx(&d).transpose());
    t.view_mut((3, 3), (3, 3)).copy_from(&euler_rate_matrix(&d));
}

/// Fill `jq` (nv × nv) with `J_Q` of Eq. (19): `Q = J_Q [f_s; n_s; τ]` for
/// a base force `f_s` and moment `n_s` in base axes at the base origin.
pub fn generalized_force_map(qp: &[f64], jq: &mut DMatrix<f64>) {
    let d = Vector3::new(qp[3], qp[4], qp[5]);
    jq.fill_with_identity();
    jq.view_mut((0, 0), (3, 3)).copy_from(&rot_from_euler_zyx(&d));
    jq.view_mut((3, 3), (3, 3)).copy_from(&euler_rate_matrix(&d).transpose());
}

/// `out = a b` (square, the same size, `b` sparse: its zeros skipped):
/// each entry a fused multiply-add chain over k in order from zero — the
/// arithmetic of the blocked kernel nalgebra hands dynamic-size products
/// to on an FMA host, bit for bit, without the packing buffer that kernel
/// allocates every call. A zero term adds ±0 to a sum that starts at +0
/// and so is never −0: skipping it changes no bit (for finite `a`), and
/// `T`'s columns have at most three non-zeros of n.
/// `nonzero`: scratch of capacity n (not grown).
fn product_into(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, nonzero: &mut Vec<usize>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA (checked just above).
        #[allow(unsafe_code)]
        return unsafe { fma_product_into(out, a, b, nonzero) };
    }
    product_chains(out, a, b, nonzero)
}

/// [`product_into`] compiled for FMA: each `mul_add` one instruction
/// instead of a call into the library's fused multiply-add (the same
/// single rounding either way, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn fma_product_into(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, nonzero: &mut Vec<usize>) {
    product_chains(out, a, b, nonzero)
}

#[inline(always)]
fn product_chains(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, nonzero: &mut Vec<usize>) {
    let n = a.nrows();
    assert!(out.shape() == (n, n) && a.shape() == (n, n) && b.shape() == (n, n), "{n} × {n} products");
    // Column by column of `out`, each entry's chain still over k in order:
    // the rows run innermost, over contiguous columns of `a`.
    for j in 0..n {
        nonzero.clear();
        nonzero.extend((0..n).filter(|&k| b[(k, j)] != 0.0));
        let out_j = &mut out.as_mut_slice()[j * n..(j + 1) * n];
        out_j.fill(0.0);
        for &k in nonzero.iter() {
            let (a_k, b_kj) = (&a.as_slice()[k * n..(k + 1) * n], b[(k, j)]);
            for (o, &x) in out_j.iter_mut().zip(a_k) {
                *o = x.mul_add(b_kj, *o);
            }
        }
    }
}

/// Workspace for Eq. (8) in paper coordinates.
#[derive(Clone, Debug)]
pub struct PaperDynamics {
    pub data: Data,
    /// `H_p(q)` of Eq. (8).
    pub h: DMatrix<f64>,
    /// `C_p(q, q̇)` of Eq. (8).
    pub c: DVector<f64>,
    /// `T(q)`.
    pub t: DMatrix<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    tmp: DMatrix<f64>,
    tdot_qd: DVector<f64>,
    tmpv: DVector<f64>,
    /// A column of `T`'s non-zero rows (capacity nv).
    nonzero: Vec<usize>,
}

impl PaperDynamics {
    pub fn new(model: &Model) -> Self {
        let nv = model.nv();
        Self {
            data: Data::new(model),
            h: DMatrix::zeros(nv, nv),
            c: DVector::zeros(nv),
            t: DMatrix::zeros(nv, nv),
            q: DVector::zeros(model.nq()),
            v: DVector::zeros(nv),
            tmp: DMatrix::zeros(nv, nv),
            tdot_qd: DVector::zeros(nv),
            tmpv: DVector::zeros(nv),
            nonzero: Vec::with_capacity(nv),
        }
    }

    /// Compute `H_p` and `C_p` at `(q_p, q̇_p)`.
    pub fn compute(&mut self, model: &Model, qp: &[f64], qdp: &[f64]) {
        state_from_paper(qp, qdp, self.q.as_mut_slice(), self.v.as_mut_slice());
        twist_map(qp, &mut self.t);
        crba(model, &mut self.data, self.q.as_slice());
        bias(model, &mut self.data, self.q.as_slice(), self.v.as_slice());
        // H_p = Tᵀ H T
        product_into(&mut self.tmp, &self.data.h, &self.t, &mut self.nonzero);
        self.h.gemm_tr(1.0, &self.t, &self.tmp, 0.0);
        // Ṫ q̇ = [−ω × v_lin; Ė δ̇; 0]
        let w = Vector3::new(self.v[3], self.v[4], self.v[5]);
        let vl = Vector3::new(self.v[0], self.v[1], self.v[2]);
        let d = Vector3::new(qp[3], qp[4], qp[5]);
        let dd = Vector3::new(qdp[3], qdp[4], qdp[5]);
        self.tdot_qd.fill(0.0);
        self.tdot_qd.rows_mut(0, 3).copy_from(&(-w.cross(&vl)));
        self.tdot_qd.rows_mut(3, 3).copy_from(&euler_rate_matrix_dot_times(&d, &dd));
        // C_p = Tᵀ (H Ṫq̇ + b)
        self.tmpv.copy_from(&self.data.bias);
        self.tmpv.gemv(1.0, &self.data.h, &self.tdot_qd, 1.0);
        self.c.gemv_tr(1.0, &self.t, &self.tmpv, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// `a b` with `b` sparse is every entry's fused chain over all k in
        /// order (zeros included), with and without the FMA build.
        #[test]
        fn the_sparse_product_is_the_full_fused_chain(
            n in 1usize..20,
            entries in proptest::collection::vec(-1e3f64..1e3, 2 * 20 * 20),
            keep in proptest::collection::vec(0u8..4, 20 * 20),
        ) {
            let a = DMatrix::from_column_slice(n, n, &entries[..n * n]);
            // About a quarter of b's entries non-zero, as in T.
            let b = DMatrix::from_fn(n, n, |i, j| if keep[i * n + j] == 0 { entries[n * n + i * n + j] } else { 0.0 });
            let want = DMatrix::from_fn(n, n, |i, j| (0..n).fold(0.0, |acc, k| a[(i, k)].mul_add(b[(k, j)], acc)));
            let (mut out, mut plain, mut nonzero) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), Vec::with_capacity(n));
            product_into(&mut out, &a, &b, &mut nonzero);
            product_chains(&mut plain, &a, &b, &mut nonzero);
            let bits = |m: &DMatrix<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&out), bits(&want));
            prop_assert_eq!(bits(&plain), bits(&want));
        }
    }
}
