//! Shared helpers for the dynamics integration tests.
#![allow(dead_code)]

use dynamics::{Model, State};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use proptest::prelude::*;

pub fn model() -> Model {
    Model::sffr14()
}

/// A random state: any pose, joints anywhere, moderate rates.
pub fn arb_state() -> impl Strategy<Value = State> {
    (
        prop::array::uniform3(-2.0f64..2.0),
        prop::array::uniform3(-3.0f64..3.0),
        prop::array::uniform6(-0.5f64..0.5),
        prop::collection::vec(-3.1f64..3.1, 8),
        prop::collection::vec(-1.0f64..1.0, 8),
    )
        .prop_map(|(p, rv, tw, th, thd)| {
            let quat = UnitQuaternion::from_scaled_axis(Vector3::from(rv));
            let mut q = DVector::zeros(15);
            q.rows_mut(0, 3).copy_from_slice(&p);
            q.rows_mut(3, 4).copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
            q.rows_mut(7, 8).copy_from_slice(&th);
            let mut v = DVector::zeros(14);
            v.rows_mut(0, 6).copy_from_slice(&tw);
            v.rows_mut(6, 8).copy_from_slice(&thd);
            State { q, v }
        })
}

pub fn arb_tau() -> impl Strategy<Value = DVector<f64>> {
    prop::collection::vec(-10.0f64..10.0, 14).prop_map(DVector::from_vec)
}

pub fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}
