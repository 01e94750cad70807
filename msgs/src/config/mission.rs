//! `[mission]`: what is flown — scenario, law, estimator, base actuators,
//! length, seed, instance — and the name table of every mission enum.

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    Sine,
    Capture,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    Rsmc,
    Csmc,
    /// Boundary-layer SMC: sat(s/Φ) instead of sgn(s), conventional η0.
    #[serde(rename = "bl-smc")]
    BlSmc,
    /// Super-twisting (second-order) SMC.
    #[serde(rename = "st-smc")]
    StSmc,
    /// Computed torque with the flight model plus PD on e (no robust term).
    #[serde(rename = "ctc-pd")]
    CtcPd,
    /// Sliding mode with a smooth tanh robust term: the example law of
    /// `docs/design/adding-a-law.md`.
    #[serde(rename = "tanh-smc")]
    TanhSmc,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorKind {
    Rpem,
    Model,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BaseActuators {
    Servo,
    Onoff,
}

/// Etta Regulating Procedure variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErpVariant {
    /// Eq. (30): regulated inside the activity margin, η0 beyond.
    Eq30,
    /// Eq. (31): regulated everywhere.
    Eq31,
}

/// Where the direct model's input gains come from (`estimator.rpem.prior`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GainPrior {
    /// The flight model's gain T·J H⁻¹ J_Q, once at start (the end-effector
    /// rows at the planned release configuration); the non-prominent
    /// entries are fixed known couplings.
    #[serde(rename = "model")]
    Model,
    /// As `model`, the non-prominent couplings re-evaluated from the flight
    /// model at the measured state every cycle.
    #[serde(rename = "model-live")]
    ModelLive,
    /// Model-free: each prominent gain's prior is only its sign and power
    /// of ten; the non-prominent couplings are zero (not known).
    #[serde(rename = "magnitude")]
    Magnitude,
}

/// How the direct model is split into RPEM estimators
/// (`estimator.rpem.structure`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelStructure {
    /// One multi-input model per output i over all of its prominent inputs.
    #[serde(rename = "per-output")]
    PerOutput,
    /// The paper's sub-systems: one SISO model per prominent pair (i, j),
    /// each identified on output i's increment less the other inputs'
    /// current gains (the other pairs' identified ones, the known
    /// couplings), so each pair has its own prediction error (Table 1).
    #[serde(rename = "per-pair")]
    PerPair,
}

/// Where the sliding condition's uncertainty bounds D (input gain) and F
/// (free dynamics) come from (`control.uncertainty`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum UncertaintySource {
    /// The mission file's `d_diag`, `d_offdiag`; F = max(f_bound, f_sigmas·σ_ε/T).
    #[serde(rename = "fixed")]
    Fixed,
    /// From the estimator, every cycle (`rpem` only): each identified
    /// gain's `d_sigmas`·√P bound and each known coupling's
    /// `estimator.model.mass_error` share, mapped through B̂1⁻¹ into the
    /// relative D of Eq. (29); F from the innovation with its
    /// differenced-sensor-noise part taken off.
    #[serde(rename = "estimated")]
    Estimated,
}

/// Which target motion the capture's reach aims at (`capture.target_estimate`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TargetEstimate {
    /// The first sensor frame's relative position and velocity, extrapolated
    /// over the whole mission (a velocity error of σ_v becomes σ_v · t).
    #[serde(rename = "first-frame")]
    FirstFrame,
    /// A least-squares constant-velocity line through every frame's target
    /// position before release, and the reach re-aimed at it at release.
    #[serde(rename = "fit")]
    Fit,
}

/// The one name table of a mission enum: its values in order (`ALL`),
/// each value's mission-file spelling (`name`, the same as serde's) and its
/// wire code (`code`, the position in `ALL`: what telemetry carries).
/// Exported for the batch tools' own enums (`sffr::pareto::Condition`).
#[macro_export]
macro_rules! names {
    ($t:ident { $($v:ident = $n:literal),+ $(,)? }) => {
        impl $t {
            /// Every value, in mission-file order.
            pub const ALL: &'static [$t] = &[$($t::$v),+];
            /// The mission-file spelling.
            pub fn name(self) -> &'static str {
                match self { $($t::$v => $n),+ }
            }
            /// The value of a mission-file spelling.
            pub fn from_name(name: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|v| v.name() == name)
            }
            /// Position in [`Self::ALL`] (the wire code).
            pub fn code(self) -> u32 {
                Self::ALL.iter().position(|v| *v == self).unwrap_or(0) as u32
            }
            /// The name of wire code `code` ("?" if unknown).
            pub fn name_of_code(code: u32) -> &'static str {
                Self::ALL.get(code as usize).map(|v| v.name()).unwrap_or("?")
            }
        }
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

names!(Scenario { Sine = "sine", Capture = "capture" });
names!(ControllerKind { Rsmc = "rsmc", Csmc = "csmc", BlSmc = "bl-smc", StSmc = "st-smc", CtcPd = "ctc-pd", TanhSmc = "tanh-smc" });
names!(EstimatorKind { Rpem = "rpem", Model = "model" });
names!(BaseActuators { Servo = "servo", Onoff = "onoff" });
names!(ErpVariant { Eq30 = "eq30", Eq31 = "eq31" });
names!(GainPrior { Model = "model", ModelLive = "model-live", Magnitude = "magnitude" });
names!(ModelStructure { PerOutput = "per-output", PerPair = "per-pair" });
names!(UncertaintySource { Fixed = "fixed", Estimated = "estimated" });
names!(TargetEstimate { FirstFrame = "first-frame", Fit = "fit" });

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mission {
    pub scenario: Scenario,
    pub controller: ControllerKind,
    pub estimator: EstimatorKind,
    pub base_actuators: BaseActuators,
    /// Mission length (s); 0 = the scenario's default (sine 60, capture 80).
    pub duration_s: f64,
    /// Seeds every random draw (flight-model mass error, sensor noise).
    pub seed: u64,
    /// Prefix of every service name: `sffr/<instance>/<topic>`.
    pub instance: String,
}

impl Default for Mission {
    fn default() -> Self {
        Self {
            scenario: Scenario::Capture,
            controller: ControllerKind::Rsmc,
            estimator: EstimatorKind::Rpem,
            base_actuators: BaseActuators::Servo,
            duration_s: 0.0,
            seed: 1,
            instance: "sffr".into(),
        }
    }
}

impl Mission {
    pub fn duration(&self) -> f64 {
        if self.duration_s > 0.0 {
            self.duration_s
        } else {
            match self.scenario {
                Scenario::Sine => 60.0,
                Scenario::Capture => 80.0,
            }
        }
    }
}

impl Mission {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        c.non_negative("mission.duration_s", self.duration_s)?;
        if self.instance.is_empty()
            || !self.instance.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
        {
            return Err(c.bad(
                "mission.instance",
                format!("'{}' must be non-empty ASCII letters, digits, '_' or '-'", self.instance),
            ));
        }
        Ok(())
    }
}
