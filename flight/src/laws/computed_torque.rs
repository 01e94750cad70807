//! `ctc-pd`: computed torque through the flight model with PD on the
//! tracking error, q̈_cmd = q̈_des − 2ω ė − ω² e (critically damped error
//! dynamics with natural frequency ω). No robust term and no reaching
//! gain: it is model-based by definition (the estimator is always `model`).

use super::{check_per_output, ControlLaw, LawError};
use crate::controller::Gains;
use msgs::config::{ControllerKind, LaunchConfig};
use reference::types::{Desired, VecN};
use serde::{Deserialize, Serialize};

/// `[laws.ctc-pd]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComputedTorqueGains {
    /// PD natural frequencies ω per output (1/s): Kp = ω², Kd = 2ω.
    /// Default = the sliding slopes λ (1, stiffer 4 on the arms), so the
    /// error dynamics are as fast as the sliding laws' surfaces.
    pub omega: Vec<f64>,
}

impl Default for ComputedTorqueGains {
    fn default() -> Self {
        Self { omega: vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 1.0, 1.0] }
    }
}

pub struct ComputedTorque {
    pub omega: VecN,
}

/// q̈_des − 2ω ė − ω² e.
pub fn ctc_pd_accel(qdd_des: &VecN, e: &VecN, ed: &VecN, omega: &VecN) -> VecN {
    VecN::from_fn(e.len(), |i| qdd_des[i] - 2.0 * omega[i] * ed[i] - omega[i] * omega[i] * e[i])
}

impl ControlLaw for ComputedTorque {
    fn eta(&self, _: &Gains, _: usize, _: f64) -> f64 {
        0.0
    }

    fn robust_term(&mut self, s: &VecN, _k: &VecN, _period_s: f64) -> VecN {
        s.zeros_like()
    }

    fn output_acceleration(&mut self, _: &Gains, desired: &Desired, e: &VecN, ed: &VecN, _w: &VecN) -> VecN {
        ctc_pd_accel(&desired.qdd, e, ed, &self.omega)
    }
}

pub fn build(cfg: &LaunchConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    let g: ComputedTorqueGains = super::gains(cfg, ControllerKind::CtcPd)?;
    Ok(Box::new(ComputedTorque { omega: check_per_output("ctc-pd", "omega", &g.omega, false, super::outputs(cfg))? }))
}

reference::state_fields!(ComputedTorque {} unsaved { omega });
