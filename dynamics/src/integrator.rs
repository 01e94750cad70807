//! Fixed-step RK4 on the floating-base state, inputs held over the step.

use crate::aba::{aba, DynamicsError};
use crate::data::Data;
use crate::kinematics::base_pose;
use crate::model::Model;
use nalgebra::{DVector, Quaternion, Vector3};

/// Plant state: `q = [p, quat xyzw, θ]` (nq), `v = [v_lin, w, θ̇]` (nv),
/// base twist in base axes.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
}

impl State {
    /// At rest at the origin, level, all joints at `theta`.
    pub fn at_rest(model: &Model, theta: &[f64]) -> Self {
        let mut q = DVector::zeros(model.nq());
        q[6] = 1.0;
        q.rows_mut(7, model.n_joints()).copy_from_slice(theta);
        Self { q, v: DVector::zeros(model.nv()) }
    }
}

/// `q̇` from `v`: `ṗ = R v_lin`, `q̇uat = ½ quat ⊗ (w, 0)`, `θ̇`.
pub fn config_rate(q: &[f64], v: &[f64], qdot: &mut [f64]) {
    let base = base_pose(q);
    let pd = base.rot * Vector3::new(v[0], v[1], v[2]);
    let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
    let dq = quat * Quaternion::new(0.0, v[3], v[4], v[5]) * 0.5;
    qdot[0..3].copy_from_slice(pd.as_slice());
    qdot[3..7].copy_from_slice(&[dq.i, dq.j, dq.k, dq.w]);
    let n = v.len() - 6;
    qdot[7..7 + n].copy_from_slice(&v[6..6 + n]);
}

/// RK4 workspace. After [`Rk4::step`], `stage_v[k]` holds the velocity at
/// stage k, so that integrals of power can use the same quadrature.
#[derive(Clone, Debug)]
pub struct Rk4 {
    pub data: Data,
    kq: [DVector<f64>; 4],
    kv: [DVector<f64>; 4],
    pub stage_v: [DVector<f64>; 4],
    tmp_q: DVector<f64>,
}

impl Rk4 {
    pub fn new(model: &Model) -> Self {
        let (nq, nv) = (model.nq(), model.nv());
        let zq = || DVector::zeros(nq);
        let zv = || DVector::zeros(nv);
        Self {
            data: Data::new(model),
            kq: [zq(), zq(), zq(), zq()],
            kv: [zv(), zv(), zv(), zv()],
            stage_v: [zv(), zv(), zv(), zv()],
            tmp_q: zq(),
        }
    }

    /// Advance `state` by `dt` (s) under generalized forces `tau` held over
    /// the step. The quaternion is renormalized at the end.
    pub fn step(&mut self, model: &Model, state: &mut State, tau: &[f64], dt: f64) -> Result<(), DynamicsError> {
        const A: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for k in 0..4 {
            if k == 0 {
                self.tmp_q.copy_from(&state.q);
                self.stage_v[0].copy_from(&state.v);
            } else {
                let h = A[k] * dt;
                self.tmp_q.copy_from(&state.q);
                self.tmp_q.axpy(h, &self.kq[k - 1], 1.0);
                let (sv, kv) = (&mut self.stage_v[k], &self.kv[k - 1]);
                sv.copy_from(&state.v);
                sv.axpy(h, kv, 1.0);
            }
            config_rate(self.tmp_q.as_slice(), self.stage_v[k].as_slice(), self.kq[k].as_mut_slice());
            let qdd = aba(model, &mut self.data, self.tmp_q.as_slice(), self.stage_v[k].as_slice(), tau)?;
            self.kv[k].copy_from(qdd);
        }
        for (k, w) in [1.0, 2.0, 2.0, 1.0].into_iter().enumerate() {
            state.q.axpy(w * dt / 6.0, &self.kq[k], 1.0);
            state.v.axpy(w * dt / 6.0, &self.kv[k], 1.0);
        }
        let n = state.q.rows(3, 4).norm();
        state.q.rows_mut(3, 4).unscale_mut(n);
        Ok(())
    }
}
