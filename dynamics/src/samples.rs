//! Deterministic pseudo-random states of a model (xorshift), so benchmark
//! runs compare across machines and days.

use crate::integrator::State;
use crate::model::Model;
use nalgebra::{DVector, UnitQuaternion, Vector3};

/// A generalized force (N, N·m), as the samples carry it.
pub type Tau = DVector<f64>;

/// `n` states (base anywhere within ±1 m, any attitude, joints within
/// ±3 rad, rates within ±0.5) with joint torques within ±10 N·m.
pub fn sample_states(model: &Model, n: usize, seed: u64) -> Vec<(State, Tau)> {
    let mut x: u64 = seed | 1;
    let mut r = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (nq, nv) = (model.nq(), model.nv());
    (0..n)
        .map(|_| {
            let quat = UnitQuaternion::from_scaled_axis(Vector3::new(r(), r(), r()) * 3.0);
            let mut q = DVector::zeros(nq);
            q.rows_mut(0, 3).copy_from_slice(&[r(), r(), r()]);
            q.rows_mut(3, 4).copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
            for k in 7..nq {
                q[k] = 3.0 * r();
            }
            let v = DVector::from_fn(nv, |_, _| 0.5 * r());
            let tau = DVector::from_fn(nv, |_, _| 10.0 * r());
            (State { q, v }, tau)
        })
        .collect()
}
