//! The mission file `launch.toml`: every parameter of the stack with its
//! default (SPEC §2-§5). Every table is optional; unknown keys are errors.
//!
//! Per-output arrays have 14 entries in output order (SPEC §4.1):
//! 1-3 base Euler angles (roll, pitch, yaw), 4-6 base C0 position (relative
//! to the target in `capture`), 7-9 arm 1, 10-12 arm 2 (joint angles, or
//! end-effector positions after release in `capture`), 13-14 antenna.
//! Per-actuator arrays follow the actuator order: 1-3 base force, 4-6 base
//! moment (base axes), 7-14 joint torques.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Number of outputs and of actuators of the reference robot.
pub const N: usize = 14;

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

/// The one name table of a mission enum: its values in order ([`ALL`]),
/// each value's mission-file spelling (`name`, the same as serde's) and its
/// wire code (`code`, the position in `ALL`: what telemetry carries).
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
names!(ControllerKind { Rsmc = "rsmc", Csmc = "csmc", BlSmc = "bl-smc", StSmc = "st-smc", CtcPd = "ctc-pd" });
names!(EstimatorKind { Rpem = "rpem", Model = "model" });
names!(BaseActuators { Servo = "servo", Onoff = "onoff" });
names!(ErpVariant { Eq30 = "eq30", Eq31 = "eq31" });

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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffector {
    pub link: String,
    pub point_m: [f64; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robot {
    /// URDF path, relative to the mission file's directory; empty = the
    /// bundled `robots/sffr14.urdf`.
    pub urdf: String,
    /// Home joint angles (rad).
    pub home_rad: Vec<f64>,
    pub end_effectors: Vec<EndEffector>,
    /// Link of the antenna dish; its z axis is the pointing axis.
    pub antenna_link: String,
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            urdf: String::new(),
            home_rad: vec![0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5],
            end_effectors: vec![
                EndEffector { link: "fore_1".into(), point_m: [0.75, 0.0, 0.0] },
                EndEffector { link: "fore_2".into(), point_m: [0.75, 0.0, 0.0] },
            ],
            antenna_link: "dish".into(),
        }
    }
}

/// Servo channel (paper Fig. 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// Saturation limit, |output| ≤ limit (N or N·m).
    pub limit: f64,
    /// Input threshold: |command| below it gives 0 (dead zone, no offset).
    pub threshold: f64,
    /// Output resolution: the output is a multiple of this step (0 = exact).
    pub resolution: f64,
    /// First-order lag time constant (s); 0 = none.
    #[serde(default)]
    pub lag_s: f64,
}

/// On-off channel (paper §9, Fig. 14): −A, 0 or +A.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnOffParams {
    /// Output amplitude A (N or N·m).
    pub amplitude: f64,
    /// Switch on when |command| ≥ on_fraction · A.
    pub on_fraction: f64,
    /// Switch off when |command| < off_fraction · A (≤ on_fraction).
    pub off_fraction: f64,
    /// Once on, stay on at least this long (s).
    pub min_on_s: f64,
}

/// On-off base thrusters; A per axis is `amplitude_scale` × the mean
/// |force| (|moment|) of that axis from inverse dynamics along the plan,
/// at least `amplitude_min`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnOffConfig {
    pub amplitude_scale: f64,
    /// Smallest amplitude (N for forces, N·m for moments).
    pub amplitude_min: f64,
    pub on_fraction: f64,
    pub off_fraction: f64,
    pub min_on_s: f64,
}

impl Default for OnOffConfig {
    fn default() -> Self {
        Self { amplitude_scale: 10.0, amplitude_min: 0.05, on_fraction: 0.5, off_fraction: 0.25, min_on_s: 0.02 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Actuators {
    pub base_force: ServoParams,
    pub base_moment: ServoParams,
    pub joint: ServoParams,
    pub onoff: OnOffConfig,
}

impl Default for Actuators {
    fn default() -> Self {
        Self {
            base_force: ServoParams { limit: 10.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            base_moment: ServoParams { limit: 5.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            joint: ServoParams { limit: 10.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            onoff: OnOffConfig::default(),
        }
    }
}

/// Sensor noise, one standard deviation, white Gaussian per sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensors {
    /// Positions: base, end-effectors, target relative (m).
    pub position_m: f64,
    /// Linear velocities (m/s).
    pub velocity_mps: f64,
    /// Base attitude, per axis (rad) and joint angles (rad).
    pub angle_rad: f64,
    /// Angular and joint rates (rad/s).
    pub rate_radps: f64,
}

impl Default for Sensors {
    fn default() -> Self {
        Self { position_m: 0.0, velocity_mps: 0.0, angle_rad: 0.0, rate_radps: 0.0 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Plant {
    /// Integration and actuator rate (Hz); RK4 step = 1 / rate.
    pub rate_hz: f64,
    pub sensors: Sensors,
}

impl Default for Plant {
    fn default() -> Self {
        Self { rate_hz: 1000.0, sensors: Sensors::default() }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Target {
    /// Centre at t = 0 relative to the base C0, inertial axes (m).
    pub position_m: [f64; 3],
    /// Constant velocity, inertial (m/s).
    pub velocity_mps: [f64; 3],
    /// Grasp points at ± this along the base y axis from the centre (m).
    pub grasp_half_span_m: f64,
    /// Base C0 stand-off from the target along the base x axis (m).
    pub standoff_m: f64,
    /// Inertial direction the antenna dish z axis keeps (normalized on use).
    pub antenna_direction: [f64; 3],
}

impl Default for Target {
    fn default() -> Self {
        Self {
            position_m: [2.5, 0.3, -0.2],
            velocity_mps: [0.01, 0.005, -0.003],
            grasp_half_span_m: 0.15,
            standoff_m: 1.6,
            antenna_direction: [-1.0, 0.0, 0.3],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Flight {
    /// Control rate (Hz).
    pub rate_hz: f64,
}

impl Default for Flight {
    fn default() -> Self {
        Self { rate_hz: 250.0 }
    }
}

/// Sliding-mode gains and bounds, shared by CSMC and RSMC (they differ in
/// η(t) alone).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// Sliding-surface slopes λ (1/s).
    pub lambda: Vec<f64>,
    /// Reaching gains η0 (output units / s²).
    pub eta0: Vec<f64>,
    /// ERP activity margins s*_act (output units / s).
    pub s_act: Vec<f64>,
    pub erp: ErpVariant,
    /// Bound F on |f̂ − f| (output units / s²) in `model` mode; in `rpem`
    /// mode the floor under the innovation-based bound.
    pub f_bound: Vec<f64>,
    /// Relative input-gain uncertainty D_ii in `model` mode (and the floor
    /// in `rpem`); off-diagonal D_ij = d_offdiag.
    pub d_diag: f64,
    pub d_offdiag: f64,
    /// In `rpem` mode F_i = f_sigmas · σ_ε,i / T.
    pub f_sigmas: f64,
    /// Tikhonov regularization of the input solve, relative to the largest
    /// squared column norm of B̂1.
    pub regularization: f64,
    /// Replace sub-threshold servo commands by threshold pulses with the
    /// same running mean (sigma-delta), so that small commands act.
    pub deadzone_modulation: bool,
    /// `bl-smc`: boundary-layer widths Φ (output units / s).
    pub boundary_layer: Vec<f64>,
    /// `st-smc`: super-twisting gains, ṡ = −k1 |s|^½ sgn s + v, v̇ = −k2 sgn s.
    pub st_k1: Vec<f64>,
    pub st_k2: Vec<f64>,
    /// `ctc-pd`: PD natural frequencies ω (1/s): Kp = ω², Kd = 2ω.
    pub ctc_omega: Vec<f64>,
}

impl Default for Control {
    fn default() -> Self {
        Self {
            lambda: vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 1.0, 1.0],
            eta0: vec![0.05; N],
            s_act: vec![0.02; N],
            erp: ErpVariant::Eq30,
            f_bound: vec![1e-4; N],
            d_diag: 0.1,
            d_offdiag: 0.0,
            f_sigmas: 1.0,
            regularization: 1e-9,
            deadzone_modulation: true,
            boundary_layer: vec![5e-4; N],
            st_k1: vec![0.3; N],
            st_k2: vec![0.044; N],
            ctc_omega: vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 1.0, 1.0],
        }
    }
}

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
    /// the scenario default (see [`Rpem::prominent_inputs`]).
    pub prominent: Vec<Vec<usize>>,
    /// Parameter drift covariance R1 = r1 · I (random walk).
    pub r1: f64,
    /// Innovation variance R2 (prior; tracked online).
    pub r2: f64,
    /// P(0) = p0 · I, relative to each parameter's prior magnitude squared
    /// (absolute for parameters with zero prior).
    pub p0: f64,
    /// Forgetting of the innovation-variance tracker (0..1).
    pub variance_forgetting: f64,
}

impl Default for Rpem {
    fn default() -> Self {
        Self { orders: [2, 3, 1, 1, 1, 1], prominent: Vec::new(), r1: 1e-12, r2: 1e-10, p0: 1e-4, variance_forgetting: 0.995 }
    }
}

impl Rpem {
    /// The prominent inputs in force (0-based): the file's, or the
    /// scenario default — each output's own actuator group (base position ←
    /// base forces, Euler angles ← base moments, each arm ← its three joint
    /// torques, antenna ← its two), plus the paper's Table-1 sub-systems
    /// (2,7), (5,12), (8,14).
    pub fn prominent_inputs(&self, scenario: Scenario) -> Vec<Vec<usize>> {
        if !self.prominent.is_empty() {
            return self.prominent.iter().map(|p| p.iter().map(|j| j - 1).collect()).collect();
        }
        let (first, second) = match scenario {
            Scenario::Sine => (vec![0, 1, 2], vec![3, 4, 5]),
            Scenario::Capture => (vec![3, 4, 5], vec![0, 1, 2]),
        };
        let mut p = vec![first.clone(), first.clone(), first, second.clone(), second.clone(), second];
        p.extend(std::iter::repeat_n(vec![6, 7, 8], 3));
        p.extend(std::iter::repeat_n(vec![9, 10, 11], 3));
        p.extend(std::iter::repeat_n(vec![12, 13], 2));
        for (i, j) in [(1, 6), (4, 11), (7, 13)] {
            p[i].push(j);
        }
        p
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Estimator {
    pub model: ModelEstimator,
    pub rpem: Rpem,
}

impl Default for Estimator {
    fn default() -> Self {
        Self { model: ModelEstimator::default(), rpem: Rpem::default() }
    }
}

/// `sine` scenario: `q̂_des,i = q̂_home,i + A_i sin(2π f_i t + φ_i)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sine {
    /// Amplitudes (m for positions, rad for angles).
    pub amplitude: Vec<f64>,
    pub frequency_hz: Vec<f64>,
    pub phase_rad: Vec<f64>,
}

impl Default for Sine {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self {
            // q order: base position, base Euler angles, joints.
            amplitude: [[0.05; 3].as_slice(), &[5.0 * deg; 3], &[15.0 * deg; 8]].concat(),
            frequency_hz: vec![0.02, 0.025, 0.03, 0.03, 0.035, 0.04, 0.05, 0.06, 0.07, 0.055, 0.065, 0.075, 0.08, 0.1],
            phase_rad: vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 0.3, 0.8, 1.3, 1.8, 2.3, 2.8, 0.6],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Capture {
    /// Phase-2 start: the arms are released (s).
    pub t_release_s: f64,
    /// Phase-1 approach: attitude and stand-off blends last this long (s).
    pub approach_s: f64,
    /// Antenna blend from home to the pointing direction (s).
    pub antenna_blend_s: f64,
    /// Phase-2 reach: end-effectors blend onto the grasp points (s).
    pub reach_s: f64,
    /// Settling allowance after the reach for the "max after settle" figures (s).
    pub settle_s: f64,
    /// Success: both end-effectors within this of their grasp points at the end (m).
    pub success_tolerance_m: f64,
}

impl Default for Capture {
    fn default() -> Self {
        Self {
            t_release_s: 40.0,
            approach_s: 30.0,
            antenna_blend_s: 20.0,
            reach_s: 20.0,
            settle_s: 5.0,
            success_tolerance_m: 0.005,
        }
    }
}

/// How the processes keep time (SPEC §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimingMode {
    /// The plant advances one control period per command: deterministic,
    /// as fast as the processes go.
    Lockstep,
    /// The plant runs on its own clock, the flight loop on absolute deadlines.
    Realtime,
}

/// Optional real-time setup of the realtime plant and flight loops; falls back with a warning
/// where not permitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealtimeSetup {
    /// SCHED_FIFO priority 1-99; 0 = normal scheduling.
    pub sched_fifo_priority: i32,
    /// Lock all pages in memory (mlockall).
    pub mlockall: bool,
    /// CPUs to pin the flight loop to; empty = no pinning.
    pub cpu_affinity: Vec<usize>,
}

impl Default for RealtimeSetup {
    fn default() -> Self {
        Self { sched_fifo_priority: 0, mlockall: false, cpu_affinity: Vec::new() }
    }
}

/// Which plant `sffr launch` starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The simulated plant (`plant run`).
    Sim,
    /// The HIL bridge to `runtime.rig` (`plant hil`).
    Hil,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Runtime {
    pub mode: TimingMode,
    pub plant: PlantKind,
    /// The rig for `plant = "hil"`: udp://HOST:PORT.
    pub rig: String,
    /// Flight enters SAFE after this many control periods without a new
    /// valid sensor frame.
    pub stale_cycles: u32,
    /// Plant zeroes all actuation after this many control periods without
    /// a new command (realtime mode).
    pub command_timeout_periods: u32,
    /// Publish telemetry every n-th control cycle.
    pub telemetry_every: u32,
    pub realtime: RealtimeSetup,
}

impl Default for Runtime {
    fn default() -> Self {
        Self { mode: TimingMode::Lockstep, plant: PlantKind::Sim, rig: "udp://127.0.0.1:47100".into(), stale_cycles: 3, command_timeout_periods: 3, telemetry_every: 25, realtime: RealtimeSetup::default() }
    }
}

/// The whole mission file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaunchConfig {
    pub mission: Mission,
    pub robot: Robot,
    pub plant: Plant,
    pub actuators: Actuators,
    pub target: Target,
    pub flight: Flight,
    pub control: Control,
    pub estimator: Estimator,
    pub sine: Sine,
    pub capture: Capture,
    pub runtime: Runtime,
}

/// What is wrong with a mission file or an override.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}:{line}:{column}: {message}")]
    Parse { path: String, line: usize, column: usize, message: String },
    #[error("--set {arg}: expected key=value with a dotted key, e.g. mission.controller=csmc")]
    BadOverride { arg: String },
    #[error("--set {key}: '{key}' is not a table in the mission file")]
    OverrideNotTable { key: String },
    #[error("{path}: {key}: {message}")]
    Invalid { path: String, key: String, message: String },
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    // A span inside a multi-byte character falls back to the nearest boundary before it.
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |p| before.len() - p - 1) + 1;
    (line, column)
}

/// Parse an override value as TOML (numbers, booleans, arrays), or as a
/// bare string (`mission.controller=csmc`).
fn override_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

impl LaunchConfig {
    /// Read `path`, apply `overrides` (`dotted.key=value`), check.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml(&text, &path.display().to_string(), overrides)
    }

    /// Parse mission-file text (named `path` in errors).
    pub fn from_toml(text: &str, path: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        let parse_err = |e: toml::de::Error, text: &str| {
            let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            ConfigError::Parse { path: path.to_string(), line, column, message: e.message().trim().to_string() }
        };
        let mut table: toml::Table = text.parse().map_err(|e| parse_err(e, text))?;
        for arg in overrides {
            let (key, raw) = arg.split_once('=').ok_or_else(|| ConfigError::BadOverride { arg: arg.clone() })?;
            let parts: Vec<&str> = key.trim().split('.').collect();
            if parts.iter().any(|p| p.is_empty()) {
                return Err(ConfigError::BadOverride { arg: arg.clone() });
            }
            let mut t = &mut table;
            for p in &parts[..parts.len() - 1] {
                let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(Default::default()));
                t = entry.as_table_mut().ok_or_else(|| ConfigError::OverrideNotTable { key: key.to_string() })?;
            }
            t.insert(parts[parts.len() - 1].to_string(), override_value(raw.trim()));
        }
        // Re-serialize so that errors in overridden values also carry a line.
        let merged = if overrides.is_empty() { text.to_string() } else { toml::to_string(&table).unwrap_or_default() };
        let cfg: LaunchConfig = toml::from_str(&merged).map_err(|e| parse_err(e, &merged))?;
        cfg.validate(path)?;
        Ok(cfg)
    }

    /// Semantic checks that the types cannot express.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let bad = |key: &str, message: String| ConfigError::Invalid { path: path.to_string(), key: key.to_string(), message };
        let positive = |key: &str, x: f64| if x > 0.0 && x.is_finite() { Ok(()) } else { Err(bad(key, format!("must be a positive number, got {x}"))) };
        let non_negative = |key: &str, x: f64| if x >= 0.0 && x.is_finite() { Ok(()) } else { Err(bad(key, format!("must be ≥ 0, got {x}"))) };
        let len14 = |key: &str, v: &[f64]| {
            if v.len() != N {
                return Err(bad(key, format!("needs {N} entries (one per output), got {}", v.len())));
            }
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(bad(key, format!("entry {} is not finite", i + 1))),
                None => Ok(()),
            }
        };
        positive("plant.rate_hz", self.plant.rate_hz)?;
        positive("flight.rate_hz", self.flight.rate_hz)?;
        if self.flight.rate_hz > self.plant.rate_hz {
            return Err(bad("flight.rate_hz", format!("{} Hz is above plant.rate_hz = {} Hz", self.flight.rate_hz, self.plant.rate_hz)));
        }
        let ratio = self.plant.rate_hz / self.flight.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return Err(bad("flight.rate_hz", format!("plant.rate_hz / flight.rate_hz = {ratio} must be a whole number")));
        }
        non_negative("mission.duration_s", self.mission.duration_s)?;
        if self.robot.home_rad.len() != 8 {
            return Err(bad("robot.home_rad", format!("needs 8 joint angles, got {}", self.robot.home_rad.len())));
        }
        if self.robot.end_effectors.len() != 2 {
            return Err(bad("robot.end_effectors", format!("needs 2 end-effectors, got {}", self.robot.end_effectors.len())));
        }
        for (name, s) in [("actuators.base_force", &self.actuators.base_force), ("actuators.base_moment", &self.actuators.base_moment), ("actuators.joint", &self.actuators.joint)] {
            positive(&format!("{name}.limit"), s.limit)?;
            non_negative(&format!("{name}.threshold"), s.threshold)?;
            non_negative(&format!("{name}.resolution"), s.resolution)?;
            non_negative(&format!("{name}.lag_s"), s.lag_s)?;
        }
        let o = &self.actuators.onoff;
        positive("actuators.onoff.amplitude_scale", o.amplitude_scale)?;
        non_negative("actuators.onoff.amplitude_min", o.amplitude_min)?;
        non_negative("actuators.onoff.min_on_s", o.min_on_s)?;
        if !(o.off_fraction >= 0.0 && o.off_fraction <= o.on_fraction) {
            return Err(bad("actuators.onoff.off_fraction", format!("must be in [0, on_fraction = {}], got {}", o.on_fraction, o.off_fraction)));
        }
        let s = &self.plant.sensors;
        for (k, x) in [("position_m", s.position_m), ("velocity_mps", s.velocity_mps), ("angle_rad", s.angle_rad), ("rate_radps", s.rate_radps)] {
            non_negative(&format!("plant.sensors.{k}"), x)?;
        }
        let c = &self.control;
        len14("control.lambda", &c.lambda)?;
        len14("control.eta0", &c.eta0)?;
        len14("control.s_act", &c.s_act)?;
        len14("control.f_bound", &c.f_bound)?;
        len14("control.boundary_layer", &c.boundary_layer)?;
        len14("control.st_k1", &c.st_k1)?;
        len14("control.st_k2", &c.st_k2)?;
        len14("control.ctc_omega", &c.ctc_omega)?;
        for (k, v) in [("control.lambda", &c.lambda), ("control.eta0", &c.eta0), ("control.boundary_layer", &c.boundary_layer), ("control.ctc_omega", &c.ctc_omega)] {
            if let Some(i) = v.iter().position(|&x| x <= 0.0) {
                return Err(bad(k, format!("entry {} must be > 0", i + 1)));
            }
        }
        for (k, v) in [("control.st_k1", &c.st_k1), ("control.st_k2", &c.st_k2)] {
            if let Some(i) = v.iter().position(|&x| x < 0.0) {
                return Err(bad(k, format!("entry {} must be ≥ 0", i + 1)));
            }
        }
        for (k, x) in [("control.d_diag", c.d_diag), ("control.d_offdiag", c.d_offdiag), ("control.f_sigmas", c.f_sigmas), ("control.regularization", c.regularization)] {
            non_negative(k, x)?;
        }
        if c.d_diag >= 1.0 {
            return Err(bad("control.d_diag", format!("must be < 1 for the sliding condition to have a solution, got {}", c.d_diag)));
        }
        let r = &self.estimator.rpem;
        if r.orders[1] == 0 || r.orders[5] == 0 {
            return Err(bad("estimator.rpem.orders", "nb and nk must be ≥ 1 (the control needs u(t) to act on s(t+1))".into()));
        }
        if r.orders[5] != 1 {
            return Err(bad("estimator.rpem.orders", format!("nk = {} is not supported by the one-step control law; use nk = 1", r.orders[5])));
        }
        if !r.prominent.is_empty() && r.prominent.len() != N {
            return Err(bad("estimator.rpem.prominent", format!("needs {N} input lists (one per output), got {}", r.prominent.len())));
        }
        for (i, p) in r.prominent.iter().enumerate() {
            if p.is_empty() || p.iter().any(|&j| j == 0 || j > N) {
                return Err(bad("estimator.rpem.prominent", format!("output {}: inputs must be 1..={N} and not empty, got {p:?}", i + 1)));
            }
        }
        positive("estimator.rpem.r2", r.r2)?;
        non_negative("estimator.rpem.r1", r.r1)?;
        non_negative("estimator.rpem.p0", r.p0)?;
        non_negative("estimator.model.mass_error", self.estimator.model.mass_error)?;
        len14("sine.amplitude", &self.sine.amplitude)?;
        len14("sine.frequency_hz", &self.sine.frequency_hz)?;
        len14("sine.phase_rad", &self.sine.phase_rad)?;
        let cap = &self.capture;
        positive("capture.approach_s", cap.approach_s)?;
        positive("capture.reach_s", cap.reach_s)?;
        positive("capture.antenna_blend_s", cap.antenna_blend_s)?;
        if cap.approach_s > cap.t_release_s {
            return Err(bad("capture.approach_s", format!("{} s ends after capture.t_release_s = {} s", cap.approach_s, cap.t_release_s)));
        }
        positive("target.standoff_m", self.target.standoff_m)?;
        let rt = &self.runtime;
        let rig_ok = rt.rig.strip_prefix("udp://").is_some_and(|a| a.parse::<std::net::SocketAddr>().is_ok());
        if !rig_ok {
            return Err(bad("runtime.rig", format!("'{}' is not udp://IP:PORT", rt.rig)));
        }
        if rt.stale_cycles == 0 || rt.command_timeout_periods == 0 || rt.telemetry_every == 0 {
            return Err(bad("runtime", "stale_cycles, command_timeout_periods and telemetry_every must be ≥ 1".into()));
        }
        if !(0..=99).contains(&rt.realtime.sched_fifo_priority) {
            return Err(bad("runtime.realtime.sched_fifo_priority", format!("must be 0 (off) or 1-99, got {}", rt.realtime.sched_fifo_priority)));
        }
        if self.mission.instance.is_empty() || !self.mission.instance.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return Err(bad("mission.instance", format!("'{}' must be non-empty ASCII letters, digits, '_' or '-'", self.mission.instance)));
        }
        let d = self.target.antenna_direction;
        if !(d.iter().map(|x| x * x).sum::<f64>() > 1e-12) {
            return Err(bad("target.antenna_direction", "must be a non-zero vector".into()));
        }
        Ok(())
    }

    /// Control period (s).
    pub fn control_period(&self) -> f64 {
        1.0 / self.flight.rate_hz
    }
    /// Plant steps per control period.
    pub fn substeps(&self) -> usize {
        (self.plant.rate_hz / self.flight.rate_hz).round() as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_gives_defaults() {
        let c = LaunchConfig::from_toml("", "x.toml", &[]).unwrap();
        assert_eq!(c, LaunchConfig::default());
    }

    #[test]
    fn overrides_by_dotted_path() {
        let c = LaunchConfig::from_toml(
            "[mission]\nscenario = \"sine\"\n",
            "x.toml",
            &["mission.controller=csmc".into(), "flight.rate_hz=500".into(), "control.d_diag=0.2".into()],
        )
        .unwrap();
        assert_eq!(c.mission.scenario, Scenario::Sine);
        assert_eq!(c.mission.controller, ControllerKind::Csmc);
        assert_eq!(c.flight.rate_hz, 500.0);
        assert_eq!(c.control.d_diag, 0.2);
    }

    #[test]
    fn errors_name_key_and_line() {
        let e = LaunchConfig::from_toml("[mission]\n\nscenario = \"orbit\"\n", "m.toml", &[]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("m.toml:3:"), "{msg}");
        assert!(msg.contains("orbit") || msg.contains("variant"), "{msg}");
        let e = LaunchConfig::from_toml("[mission]\nscenery = 1\n", "m.toml", &[]).unwrap_err();
        assert!(e.to_string().contains("scenery"), "{e}");
        let e = LaunchConfig::from_toml("[flight]\nrate_hz = 2000\n", "m.toml", &[]).unwrap_err();
        assert_eq!(e.to_string(), "m.toml: flight.rate_hz: 2000 Hz is above plant.rate_hz = 1000 Hz");
        let e = LaunchConfig::from_toml("", "m.toml", &["nokey".into()]).unwrap_err();
        assert!(matches!(e, ConfigError::BadOverride { .. }));
    }
}

#[cfg(test)]
mod launch_file {
    use super::*;

    /// The shipped mission file states exactly the defaults.
    #[test]
    fn launch_toml_is_the_defaults() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml");
        let c = LaunchConfig::load(Path::new(path), &[]).unwrap();
        assert_eq!(c, LaunchConfig::default());
    }
}

#[cfg(test)]
mod loader_never_panics {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        /// The bounded, in-CI version of the loader fuzz target.
        #[test]
        fn arbitrary_text_and_overrides(text in "\\PC{0,300}", key in "[a-z_.]{0,30}", value in "\\PC{0,20}") {
            let _ = LaunchConfig::from_toml(&text, "fuzz.toml", &[]);
            let _ = LaunchConfig::from_toml("", "fuzz.toml", &[format!("{key}={value}")]);
        }

        /// Mutations of the shipped file: any single line replaced.
        #[test]
        fn mutated_launch_file(line in 0usize..140, junk in "\\PC{0,40}") {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml");
            let text = std::fs::read_to_string(path).unwrap();
            let mut lines: Vec<&str> = text.lines().collect();
            if line < lines.len() {
                lines[line] = &junk;
            }
            let _ = LaunchConfig::from_toml(&lines.join("\n"), "fuzz.toml", &[]);
        }
    }
}
