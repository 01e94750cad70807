//! `[estimator]`: the flight model's declared error (`model`) and the
//! recursive prediction-error estimator (`rpem`).

use super::mission::{GainPrior, ModelStructure};
use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelEstimator {
    /// Flight-model mass-property error: each body's mass and inertia scaled
    /// by 1 + U(−e, e), seeded by `mission.seed`.
    pub mass_error: f64,
}

impl Default for ModelEstimator {
    fn default() -> Self {
        Self { mass_error: 0.10 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rpem {
    /// `[na nb nc nd nf nk]` of Eq. (38).
    pub orders: [usize; 6],
    /// Prominent inputs of each output (1-based actuator numbers); empty =
    /// each output's own actuator group plus `couplings`
    /// (`reference::Layout::prominent_inputs`).
    pub prominent: Vec<Vec<usize>>,
    /// `[output, input]` pairs (1-based) added to the default prominent
    /// inputs: sffr14's are the paper's Table-1 sub-systems.
    pub couplings: Vec<[usize; 2]>,
    /// Parameter drift covariance R1 per step (random walk), relative to
    /// each parameter's prior magnitude squared, like `p0`.
    pub r1: f64,
    /// Innovation variance R2 (prior; tracked online).
    pub r2: f64,
    /// P(0) = p0 · I, relative to each parameter's prior magnitude squared
    /// (absolute for parameters with zero prior).
    pub p0: f64,
    /// Forgetting of the innovation-variance tracker (0..1).
    pub variance_forgetting: f64,
    /// Covariance cap: each parameter's variance stays ≤ p_cap × its P(0)
    /// (a diagonal congruence; low excitation cannot wind P up).
    pub p_cap: f64,
    /// What the estimator is told of the input gains: `model`,
    /// `model-live` or `magnitude` ([`GainPrior`]).
    pub prior: GainPrior,
    /// `per-output` (one multi-input model per output) or `per-pair` (one
    /// SISO model per prominent (i, j), the paper's sub-systems).
    pub structure: ModelStructure,
    /// The covariance P updated every k-th cycle (θ every cycle, with the
    /// P in hand): a speed option beside the paper's estimator, which is
    /// k = 1 (the default).
    pub covariance_every: u32,
}

impl Default for Rpem {
    fn default() -> Self {
        Self {
            orders: [2, 3, 1, 1, 1, 1],
            prominent: Vec::new(),
            couplings: vec![[2, 7], [5, 12], [8, 14]],
            r1: 1e-8,
            r2: 1e-10,
            p0: 1e-4,
            variance_forgetting: 0.995,
            p_cap: 1.0,
            prior: GainPrior::Model,
            structure: ModelStructure::PerOutput,
            covariance_every: 1,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct Estimator {
    pub model: ModelEstimator,
    pub rpem: Rpem,
}

impl Estimator {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        let r = &self.rpem;
        if r.orders[1] == 0 || r.orders[5] == 0 {
            return Err(c.bad(
                "estimator.rpem.orders",
                "nb and nk must be ≥ 1 (the control needs u(t) to act on s(t+1))".into(),
            ));
        }
        if r.covariance_every == 0 {
            return Err(c.bad("estimator.rpem.covariance_every", "must be ≥ 1 (1: every cycle, the paper)".into()));
        }
        if r.orders[5] != 1 {
            return Err(c.bad(
                "estimator.rpem.orders",
                format!("nk = {} is not supported by the one-step control law; use nk = 1", r.orders[5]),
            ));
        }
        // The lists' sizes and indices are the robot's: `LaunchConfig::check_sizes`.
        c.positive("estimator.rpem.r2", r.r2)?;
        c.non_negative("estimator.rpem.r1", r.r1)?;
        c.non_negative("estimator.rpem.p0", r.p0)?;
        c.positive("estimator.rpem.p_cap", r.p_cap)?;
        c.non_negative("estimator.model.mass_error", self.model.mass_error)
    }
}
