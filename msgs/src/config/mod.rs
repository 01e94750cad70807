//! The mission file `launch.toml`: every parameter of the stack with its
//! default, one module a section, each with its validation beside it.
//! Every table is optional; unknown keys are errors.
//!
//! Per-output arrays have an entry per output, in the order
//! `[robot.outputs]` lists them (sffr14's 14: 1-3 base Euler angles, 4-6
//! C0 − target in `capture`, 7-12 the arms, 13-14 the antenna; `sine`
//! starts with the base position). Per-actuator arrays follow the
//! actuator order: 1-3 base force, 4-6 base moment (base axes), then the
//! joint torques in URDF order.
//!
//! * [`mission`]: `[mission]` and the mission enums' name table.
//! * [`robot`]: `[robot]` (the URDF, home angles, end-effector points,
//!   arms) and `[robot.outputs]` (the controlled outputs of each scenario).
//! * [`plant`]: `[plant]` (rate, sensors, real-time setup) and `[actuators]`.
//! * [`control`]: `[flight]` (rate, real-time setup) and `[control]` (gains).
//! * [`estimator`]: `[estimator.model]`, `[estimator.rpem]`.
//! * [`scenario`]: `[target]`, `[sine]`, `[capture]`.
//! * [`runtime`]: `[runtime]` (timing mode, plant kind, link limits).
//! * [`link`]: `[link]` (the off-board link's TLS files, the insecure opt-in).

use serde::{Deserialize, Serialize};
use std::path::Path;

pub mod control;
pub mod estimator;
pub mod link;
pub mod mission;
pub mod plant;
pub mod robot;
pub mod runtime;
pub mod scenario;
pub mod sizes;

pub use control::{Checkpoint, Commands, Control, Flight, Navigation, Pwpf};
pub use estimator::{Estimator, ModelEstimator, Rpem};
pub use link::Link;
pub use mission::{
    BaseActuators, ControllerKind, ErpVariant, EstimatorKind, GainPrior, Mission, ModelStructure, Scenario,
    TargetEstimate, UncertaintySource,
};
pub use plant::{Actuators, ClusterConfig, Disturbance, OnOffConfig, OnOffParams, Plant, Sensors, ServoParams};
pub use robot::{Arm, EndEffector, OutputName, Outputs, Robot};
pub use runtime::{PlantKind, RealtimeSetup, RestartPolicy, Runtime, TimingMode};
pub use scenario::{Capture, Sine, Target};
pub use sizes::SizeError;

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
    /// The off-board link's security.
    pub link: Link,
    /// Each law's own gains, `[laws.<mission.controller name>]`; read and
    /// checked by the law itself (`flight::laws`), defaults there.
    pub laws: std::collections::BTreeMap<String, toml::Table>,
    /// Named sets of overrides, `[profiles.<name>]` with dotted keys (e.g.
    /// `"plant.sensors.position_m" = 0.0`), applied by the override
    /// `profile=<name>` (`--profile <name>`) at its place among the others.
    #[serde(skip_serializing)]
    pub profiles: std::collections::BTreeMap<String, toml::Table>,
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
    #[error("--profile {name}: the mission file has no [profiles.{name}] (profiles: {known})")]
    UnknownProfile { name: String, known: String },
    /// An override whose value the schema refuses.
    #[error("--set {arg}: {message}")]
    Override { arg: String, message: String },
    /// `path` is the file, or `--set KEY=VALUE` when an override set the key.
    #[error("{path}: {key}: {message}")]
    Invalid { path: String, key: String, message: String },
}

/// The checks every section's `validate` uses; names the file, or the
/// override that set the key.
pub struct Check<'a> {
    path: &'a str,
    overrides: &'a [String],
}

impl Check<'_> {
    /// `key: message`, attributed to the override that set `key` (or a
    /// table above it), else to the file.
    pub fn bad(&self, key: &str, message: String) -> ConfigError {
        let by = self.overrides.iter().rev().find(|o| {
            let k = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
            k == key
                || key.starts_with(&format!("{k}."))
                || key.starts_with(&format!("{k}["))
                || k.starts_with(&format!("{key}."))
        });
        let path = match by {
            Some(o) => format!("--set {o}"),
            None => self.path.to_string(),
        };
        ConfigError::Invalid { path, key: key.to_string(), message }
    }
    pub fn positive(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        if x > 0.0 && x.is_finite() {
            Ok(())
        } else {
            Err(self.bad(key, format!("must be a positive number, got {x}")))
        }
    }
    pub fn non_negative(&self, key: &str, x: f64) -> Result<(), ConfigError> {
        if x >= 0.0 && x.is_finite() {
            Ok(())
        } else {
            Err(self.bad(key, format!("must be ≥ 0, got {x}")))
        }
    }
    /// Finite entries, one per output: how many the robot has is checked
    /// once its URDF is read ([`LaunchConfig::check_sizes`]).
    pub fn per_output(&self, key: &str, v: &[f64]) -> Result<(), ConfigError> {
        if v.is_empty() || v.len() > crate::N_MAX {
            return Err(self.bad(key, format!("needs one entry per output (1..={}), got {}", crate::N_MAX, v.len())));
        }
        match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(self.bad(key, format!("entry {} is not finite", i + 1))),
            None => Ok(()),
        }
    }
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

/// A mission file read once: a batch tool that loads it under many sets
/// of overrides parses its text again, and reads the disk once.
#[derive(Clone, Debug)]
pub struct MissionFile {
    pub path: std::path::PathBuf,
    text: String,
}

impl MissionFile {
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Ok(Self { path: path.to_path_buf(), text })
    }

    /// The mission with `overrides`, checked.
    pub fn load(&self, overrides: &[String]) -> Result<LaunchConfig, ConfigError> {
        LaunchConfig::from_toml(&self.text, &self.path.display().to_string(), overrides)
    }

    /// The directory its relative paths start from.
    pub fn dir(&self) -> std::path::PathBuf {
        self.path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

impl LaunchConfig {
    /// Read `path`, apply `overrides` (`dotted.key=value`), check.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.display().to_string(), source })?;
        Self::from_toml(&text, &path.display().to_string(), overrides)
    }

    /// Parse mission-file text (named `path` in errors). The file is read
    /// first on its own, so its errors carry its line and column; then
    /// each override in turn, so an override's error names the override.
    pub fn from_toml(text: &str, path: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        let parse_err = |e: toml::de::Error| {
            let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            ConfigError::Parse { path: path.to_string(), line, column, message: e.message().trim().to_string() }
        };
        let mut table: toml::Table = text.parse().map_err(parse_err)?;
        let mut cfg: LaunchConfig = toml::from_str(text).map_err(parse_err)?;
        let overrides = &cfg.expand_profiles(overrides)?;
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
            cfg = toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| ConfigError::Override {
                arg: arg.clone(),
                message: e.message().trim().to_string(),
            })?;
        }
        cfg.validate_with(path, overrides)?;
        Ok(cfg)
    }

    /// `overrides` with each `profile=<name>` replaced by that profile's
    /// `key=value`s, in the profile's key order.
    fn expand_profiles(&self, overrides: &[String]) -> Result<Vec<String>, ConfigError> {
        fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
            for (k, v) in t {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                match v {
                    toml::Value::Table(inner) => flatten(&key, inner, out),
                    v => out.push(format!("{key}={v}")),
                }
            }
        }
        let mut out = Vec::with_capacity(overrides.len());
        for arg in overrides {
            match arg.split_once('=') {
                Some((k, name)) if k.trim() == "profile" => {
                    let name = name.trim();
                    let profile = self.profiles.get(name).ok_or_else(|| ConfigError::UnknownProfile {
                        name: name.to_string(),
                        known: if self.profiles.is_empty() {
                            "none".into()
                        } else {
                            self.profiles.keys().cloned().collect::<Vec<_>>().join(", ")
                        },
                    })?;
                    flatten("", profile, &mut out);
                }
                _ => out.push(arg.clone()),
            }
        }
        Ok(out)
    }

    /// Semantic checks that the types cannot express (errors name `path`).
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        self.validate_with(path, &[])
    }

    fn validate_with(&self, path: &str, overrides: &[String]) -> Result<(), ConfigError> {
        let c = Check { path, overrides };
        // No number of a mission may be NaN or infinite (TOML spells them
        // `nan` and `inf`): one check for every key, before the per-key rules
        // (whose comparisons a NaN would slip through).
        if let Ok(v) = toml::Value::try_from(self) {
            if let Some((key, x)) = first_non_finite(&v, "") {
                return Err(c.bad(&key, format!("must be a finite number, got {x}")));
            }
        }
        self.plant.validate(&c)?;
        self.flight.validate(&c)?;
        // Across sections: the plant integrates whole sub-steps of a control period.
        if self.flight.rate_hz > self.plant.rate_hz {
            return Err(c.bad(
                "flight.rate_hz",
                format!("{} Hz is above plant.rate_hz = {} Hz", self.flight.rate_hz, self.plant.rate_hz),
            ));
        }
        let ratio = self.plant.rate_hz / self.flight.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return Err(
                c.bad("flight.rate_hz", format!("plant.rate_hz / flight.rate_hz = {ratio} must be a whole number"))
            );
        }
        self.mission.validate(&c)?;
        self.robot.validate(&c)?;
        self.actuators.validate(&c)?;
        if self.flight.pwpf.enabled {
            if self.mission.base_actuators != BaseActuators::Onoff {
                return Err(c.bad(
                    "flight.pwpf.enabled",
                    "the modulator drives on-off thrusters: needs mission.base_actuators = \"onoff\"".into(),
                ));
            }
            if self.actuators.onoff.rated().is_none() {
                return Err(c.bad("flight.pwpf.enabled", "the modulator pulses at the rated thrust: needs actuators.onoff.amplitude (six values > 0) or actuators.onoff.cluster.thrust_n > 0".into()));
            }
        }
        self.control.validate(&c)?;
        self.estimator.validate(&c)?;
        if self.control.uncertainty == UncertaintySource::Estimated && self.mission.estimator != EstimatorKind::Rpem {
            return Err(c.bad(
                "control.uncertainty",
                "`estimated` needs mission.estimator = \"rpem\" (the bounds come from its covariance)".into(),
            ));
        }
        self.sine.validate(&c)?;
        self.capture.validate(&c)?;
        self.target.validate(&c, self.robot.end_effectors.len())?;
        if let Some(name) = self.laws.keys().find(|k| ControllerKind::from_name(k).is_none()) {
            let known: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
            return Err(c.bad(&format!("laws.{name}"), format!("no such law (laws: {})", known.join(", "))));
        }
        self.link.validate(&c)?;
        // The cycle waits for its frame until half a period: the lead must leave room.
        if self.runtime.frame_lead_us as f64 * 1e-6 >= self.control_period() / 2.0 {
            return Err(c.bad(
                "runtime.frame_lead_us",
                format!(
                    "{} µs is not less than half the {:.0} µs control period",
                    self.runtime.frame_lead_us,
                    self.control_period() * 1e6
                ),
            ));
        }
        // The plant's period is the shorter: the spin must leave it room to work.
        if self.runtime.realtime_spin_us as f64 * 1e-6 >= 0.5 / self.plant.rate_hz {
            return Err(c.bad(
                "runtime.realtime_spin_us",
                format!(
                    "{} µs is not less than half the plant's {:.0} µs period",
                    self.runtime.realtime_spin_us,
                    1e6 / self.plant.rate_hz
                ),
            ));
        }
        self.runtime.validate(&c)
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

/// The dotted path and value of the first NaN or infinite number in `v`.
fn first_non_finite(v: &toml::Value, path: &str) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some((path.to_string(), *x)),
        toml::Value::Table(t) => t
            .iter()
            .find_map(|(k, v)| first_non_finite(v, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") })),
        toml::Value::Array(a) => a.iter().find_map(|v| first_non_finite(v, path)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimated_uncertainty_needs_the_rpem_and_a_d_max_below_one() {
        let sets = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let ok = LaunchConfig::from_toml("", "m.toml", &sets(&["control.uncertainty=estimated"])).unwrap();
        assert_eq!(ok.control.uncertainty, UncertaintySource::Estimated);
        let e =
            LaunchConfig::from_toml("", "m.toml", &sets(&["control.uncertainty=estimated", "mission.estimator=model"]))
                .unwrap_err();
        assert!(e.to_string().contains("control.uncertainty") && e.to_string().contains("rpem"), "{e}");
        let e = LaunchConfig::from_toml("", "m.toml", &sets(&["control.d_max=1.0"])).unwrap_err();
        assert!(e.to_string().contains("control.d_max"), "{e}");
        let c = LaunchConfig::from_toml("", "m.toml", &sets(&["estimator.rpem.structure=per-pair"])).unwrap();
        assert_eq!(c.estimator.rpem.structure, ModelStructure::PerPair);
    }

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

    #[test]
    fn grasp_points_are_one_per_end_effector() {
        let one = "[robot]\nend_effectors = [{ link = \"fore_1\", point_m = [0.75, 0.0, 0.0] }]\narms = [{ joints = [\"a\", \"b\", \"c\"], end_effector = 0 }, { joints = [\"d\", \"e\", \"f\"], end_effector = 0 }]\n";
        let load = |extra: &str| LaunchConfig::from_toml(&format!("{one}{extra}"), "m.toml", &[]);
        let e = load("").unwrap_err().to_string();
        assert_eq!(
            e,
            "m.toml: target.grasp_points_m: needs 1 point (one per end-effector), none (grasp_half_span_m places 2)"
        );
        let e = load("[target]\ngrasp_points_m = [[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]]\n").unwrap_err().to_string();
        assert!(e.ends_with("needs 1 point (one per end-effector), got 2"), "{e}");
        let c = load("[target]\ngrasp_points_m = [[-0.15, 0.0, 0.0]]\n").unwrap();
        assert_eq!(c.target.grasp_points(), vec![[-0.15, 0.0, 0.0]]);
        assert_eq!(LaunchConfig::default().target.grasp_points(), vec![[0.0, 0.15, 0.0], [0.0, -0.15, 0.0]]);
    }

    #[test]
    fn an_override_error_names_the_override_not_a_line() {
        let e = LaunchConfig::from_toml(
            "[mission]\nseed = 2\n",
            "m.toml",
            &["mission.seed=3".into(), "mission.controller=foo".into()],
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("--set mission.controller=foo: unknown variant `foo`"), "{msg}");
        let e = LaunchConfig::from_toml("", "m.toml", &["mission.scenery=1".into()]).unwrap_err();
        assert!(e.to_string().starts_with("--set mission.scenery=1: unknown field `scenery`"), "{e}");
        // A semantic error in an overridden key names the override.
        let e = LaunchConfig::from_toml("", "m.toml", &["flight.rate_hz=5000".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--set flight.rate_hz=5000: flight.rate_hz: 5000 Hz is above plant.rate_hz = 1000 Hz"
        );
        // The file's own error keeps its position even with overrides present.
        let e = LaunchConfig::from_toml("[mission]\nseed = \"x\"\n", "m.toml", &["mission.seed=3".into()]).unwrap_err();
        assert!(e.to_string().starts_with("m.toml:2:"), "{e}");
        // ... and a semantic error the override did not cause names the file.
        let e = LaunchConfig::from_toml("[control]\nd_diag = 1.5\n", "m.toml", &["mission.seed=3".into()]).unwrap_err();
        assert!(e.to_string().starts_with("m.toml: control.d_diag"), "{e}");
    }

    #[test]
    fn plant_and_flight_loops_have_their_own_real_time_setup() {
        let c = LaunchConfig::from_toml(
            "[plant.realtime]\ncpu_affinity = [0]\n[flight.realtime]\nsched_fifo_priority = 80\ncpu_affinity = [1]\n",
            "m.toml",
            &[],
        )
        .unwrap();
        assert_eq!(c.plant.realtime.cpu_affinity, vec![0]);
        assert_eq!((c.flight.realtime.sched_fifo_priority, c.flight.realtime.cpu_affinity.clone()), (80, vec![1]));
        assert_eq!(c.plant.realtime.sched_fifo_priority, 0);
        let e = LaunchConfig::from_toml("[flight.realtime]\nsched_fifo_priority = 120\n", "m.toml", &[]).unwrap_err();
        assert_eq!(e.to_string(), "m.toml: flight.realtime.sched_fifo_priority: must be 0 (off) or 1-99, got 120");
    }
}

#[cfg(test)]
mod launch_file {
    use super::*;

    /// The shipped mission file states exactly the defaults.
    #[test]
    fn launch_toml_is_the_defaults() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml");
        let mut c = LaunchConfig::load(Path::new(path), &[]).unwrap();
        // The law tables are checked against each law's defaults in flight::laws.
        assert_eq!(
            c.laws.keys().map(String::as_str).collect::<Vec<_>>(),
            ["bl-smc", "ctc-pd", "rsmc", "st-smc", "tanh-smc"]
        );
        c.laws.clear();
        // The profiles are named override sets, not defaults; each must load.
        assert_eq!(
            c.profiles.keys().map(String::as_str).collect::<Vec<_>>(),
            ["flight-grade", "noise-free", "realistic-sensors"]
        );
        for name in c.profiles.keys() {
            LaunchConfig::load(Path::new(path), &[format!("profile={name}")])
                .unwrap_or_else(|e| panic!("profile {name}: {e}"));
        }
        c.profiles.clear();
        assert_eq!(c, LaunchConfig::default());
    }
}

#[cfg(test)]
mod loader_never_panics {
    use super::*;
    use proptest::prelude::*;

    fn all_finite(v: &toml::Value) -> bool {
        match v {
            toml::Value::Float(x) => x.is_finite(),
            toml::Value::Table(t) => t.values().all(all_finite),
            toml::Value::Array(a) => a.iter().all(all_finite),
            _ => true,
        }
    }

    /// Dotted paths of every leaf value of the default mission.
    fn leaf_keys() -> Vec<String> {
        fn walk(v: &toml::Value, path: &str, out: &mut Vec<String>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, v) in t {
                        walk(v, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, out);
                    }
                }
                _ => out.push(path.to_string()),
            }
        }
        let mut out = Vec::new();
        walk(&toml::Value::try_from(LaunchConfig::default()).unwrap(), "", &mut out);
        assert!(out.len() > 50, "{out:?}");
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// The bounded, in-CI version of the loader fuzz target.
        #[test]
        fn arbitrary_text_and_overrides(text in "\\PC{0,300}", key in "[a-z_.]{0,30}", value in "\\PC{0,20}") {
            let _ = LaunchConfig::from_toml(&text, "fuzz.toml", &[]);
            let _ = LaunchConfig::from_toml("", "fuzz.toml", &[format!("{key}={value}")]);
        }

        /// Structure-aware: every key of the file (from the defaults) set
        /// to a value of any type and range. The loader either refuses it
        /// with an error naming the override or returns a mission that
        /// passes its own validation — never a panic.
        #[test]
        fn every_key_with_any_value(k in any::<prop::sample::Index>(), value in prop_oneof![
            Just("nan".to_string()), Just("inf".to_string()), Just("-inf".to_string()), Just("-1e308".to_string()),
            Just("0".to_string()), Just("-1".to_string()), Just("1e300".to_string()), Just("[]".to_string()),
            Just("\"\"".to_string()), Just("true".to_string()), "-?[0-9]{1,6}(\\.[0-9]{1,3})?".prop_map(|s| s),
            "\\[(-?[0-9]{1,3}, ){0,15}\\]".prop_map(|s| s), "\"[a-z-]{0,12}\"".prop_map(|s| s),
        ]) {
            let keys = leaf_keys();
            let key = &keys[k.index(keys.len())];
            let set = format!("{key}={value}");
            match LaunchConfig::from_toml("", "fuzz.toml", std::slice::from_ref(&set)) {
                Ok(c) => {
                    prop_assert!(c.validate("fuzz.toml").is_ok(), "{set}");
                    let v = toml::Value::try_from(&c).unwrap();
                    prop_assert!(all_finite(&v), "{set} was accepted with a non-finite number");
                }
                Err(e) => prop_assert!(e.to_string().contains(key.rsplit('.').next().unwrap()) || e.to_string().starts_with("--set"), "{set}: {e}"),
            }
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
