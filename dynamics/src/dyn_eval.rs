//! `dyn-eval`: evaluate the dynamics at states given as JSON, so any other
//! rigid-body library can check ours (docs/design/reference.md §2, check 5). Pure: text in,
//! text out; the binary does the I/O.

use crate::aba::aba;
use crate::centroidal::{kinetic_energy, momentum};
use crate::crba::crba;
use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::rnea::bias;
use serde::{Deserialize, Serialize};

/// One input state. `q = [p (3), quat xyzw (4), θ]`,
/// `v = [v_lin (3), w (3) in base axes, θ̇]`,
/// `tau = [base force (3), base moment (3) in base axes at the base origin, joint torques]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateIn {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub tau: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    pub states: Vec<StateIn>,
}

/// Result for one state; momenta in inertial axes.
#[derive(Debug, Serialize)]
pub struct StateOut {
    #[serde(rename = "H")]
    pub h: Vec<Vec<f64>>,
    pub bias: Vec<f64>,
    pub qdd: Vec<f64>,
    pub kinetic_energy: f64,
    pub com: [f64; 3],
    pub linear_momentum: [f64; 3],
    pub angular_momentum_com: [f64; 3],
}

#[derive(Debug, Serialize)]
pub struct Output {
    pub results: Vec<StateOut>,
}

/// What is wrong with the input.
#[derive(Debug, thiserror::Error)]
pub enum DynEvalError {
    #[error("input is not valid JSON of the form {{\"states\":[{{\"q\":[..],\"v\":[..],\"tau\":[..]}}]}}: {0}")]
    Json(#[from] serde_json::Error),
    #[error("state {index}: '{field}' has {got} numbers, expected {expected}")]
    Length { index: usize, field: &'static str, got: usize, expected: usize },
    #[error("state {index}: '{field}'[{at}] is not finite")]
    NotFinite { index: usize, field: &'static str, at: usize },
    #[error("state {index}: quaternion q[3..7] has norm {norm}, expected 1 (within 1e-6)")]
    NotUnitQuaternion { index: usize, norm: f64 },
    #[error("state {index}: {source}")]
    Dynamics { index: usize, source: crate::aba::DynamicsError },
}

fn check(index: usize, field: &'static str, x: &[f64], expected: usize) -> Result<(), DynEvalError> {
    if x.len() != expected {
        return Err(DynEvalError::Length { index, field, got: x.len(), expected });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(at) => Err(DynEvalError::NotFinite { index, field, at }),
        None => Ok(()),
    }
}

/// Evaluate every state of `input`; all are validated before any result.
pub fn evaluate(model: &Model, input: &Input) -> Result<Output, DynEvalError> {
    for (index, s) in input.states.iter().enumerate() {
        check(index, "q", &s.q, model.nq())?;
        check(index, "v", &s.v, model.nv())?;
        check(index, "tau", &s.tau, model.nv())?;
        let norm = s.q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(DynEvalError::NotUnitQuaternion { index, norm });
        }
    }
    let mut data = Data::new(model);
    let mut results = Vec::with_capacity(input.states.len());
    for (index, s) in input.states.iter().enumerate() {
        let h = crba(model, &mut data, &s.q);
        let h: Vec<Vec<f64>> = h.row_iter().map(|r| r.iter().copied().collect()).collect();
        let b = bias(model, &mut data, &s.q, &s.v).as_slice().to_vec();
        let qdd = aba(model, &mut data, &s.q, &s.v, &s.tau)
            .map_err(|source| DynEvalError::Dynamics { index, source })?
            .as_slice()
            .to_vec();
        forward_kinematics(model, &mut data, &s.q, &s.v);
        let m = momentum(model, &data);
        results.push(StateOut {
            h,
            bias: b,
            qdd,
            kinetic_energy: kinetic_energy(model, &data),
            com: m.com.into(),
            linear_momentum: m.linear.into(),
            angular_momentum_com: m.angular_com.into(),
        });
    }
    Ok(Output { results })
}

/// Parse, evaluate and print as pretty JSON.
pub fn evaluate_json(model: &Model, text: &str) -> Result<String, DynEvalError> {
    let input: Input = serde_json::from_str(text)?;
    let out = evaluate(model, &input)?;
    Ok(serde_json::to_string_pretty(&out)?)
}
