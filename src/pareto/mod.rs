//! `sffr pareto`: every law tuned on its own terms. Each law's robustness
//! knob is swept over a log grid (CSMC η0; RSMC η0 × s*_act; boundary
//! layer Φ; super-twisting L; computed torque ω) on the paper's three
//! cases, nominal, with noise and mismatch, and under the disturbances
//! the flight model does not know; the comparison is between the fronts
//! of energy (CIF, impulse CIF) against tracking, not between two points.
//!
//! Every point is a list of `--set` overrides on the mission file, so any
//! point replays with `sffr sim --set …`.

use crate::sim::{run_on, SimError, SimOptions};
use flight::laws::{
    boundary_layer::BoundaryLayerGains, computed_torque::ComputedTorqueGains, gains, super_twisting::SuperTwistingGains,
};
use msgs::config::{ConfigError, ControllerKind, LaunchConfig, MissionFile};
use msgs::summary::Summary;
use plant::Setup;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod front;
mod grid;
mod render;

use front::laws_of;
pub use front::{cif, covers, dominated, ee_error, impulse_cif, mark_fronts, tracking};
pub use grid::{settings, Grid, Setting};
pub use render::{markdown, plots};

#[derive(Debug, thiserror::Error)]
pub enum ParetoError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{law} gains: {why}")]
    Law { law: &'static str, why: String },
    #[error("{case} / {condition} / {law} {knob}: {source}")]
    Sim { case: &'static str, condition: &'static str, law: &'static str, knob: String, source: Box<SimError> },
    #[error("plot: {0}")]
    Report(#[from] ground::plot::ReportError),
    #[error("cannot write '{path}': {source}")]
    Io { path: PathBuf, source: std::io::Error },
}

pub use crate::compare::CASES;

/// What the mission meets beyond the nominal file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Condition {
    /// The mission file as it is.
    Nominal,
    /// Sensor noise σ = 1e-5 on every reading and a ±20 % flight model.
    Noisy,
    /// Joint friction, a 1° misaligned and 1 cm offset thrust line, and on
    /// capture a 10 kg payload with a contact impulse at grasp.
    Disturbed,
}

msgs::names!(Condition { Nominal = "nominal", Noisy = "noisy", Disturbed = "disturbed" });

impl Condition {
    /// Its mission-file overrides.
    pub fn overrides(self) -> Vec<String> {
        let v: &[&str] = match self {
            Condition::Nominal => &[],
            Condition::Noisy => &[
                "plant.sensors.position_m=1e-5",
                "plant.sensors.velocity_mps=1e-5",
                "plant.sensors.angle_rad=1e-5",
                "plant.sensors.rate_radps=1e-5",
                "plant.sensors.joint_angle_rad=1e-5",
                "plant.sensors.joint_rate_radps=1e-5",
                "estimator.model.mass_error=0.2",
            ],
            Condition::Disturbed => &[
                "plant.disturbance.joint_coulomb_nm=0.05",
                "plant.disturbance.joint_viscous_nms=0.05",
                "plant.disturbance.thruster_misalignment_rad=0.0175",
                "plant.disturbance.thrust_offset_m=[0.0,0.01,0.01]",
                "plant.disturbance.payload_kg=10.0",
                "plant.disturbance.grasp_impulse_ns=[-0.05,0.0,0.0]",
            ],
        };
        v.iter().map(|s| s.to_string()).collect()
    }
}

/// One run of the sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Point {
    pub case: String,
    pub condition: Condition,
    pub law: String,
    pub knob: String,
    pub success: bool,
    pub diverged: bool,
    pub cif: f64,
    pub impulse_cif: f64,
    /// Largest per-output tracking RMS on the truth (m or rad); ∞ where
    /// not finite (JSON `null`).
    #[serde(deserialize_with = "crate::sweep::null_is_infinite")]
    pub tracking_rms_worst: f64,
    /// Worse end-effector distance to its grasp point at the end (m;
    /// capture); ∞ where it diverged (JSON `null`).
    #[serde(deserialize_with = "crate::sweep::null_is_infinite")]
    pub ee_error_final_m: f64,
    /// Mean over the outputs of the fraction of cycles with |s| ≥ s*_act.
    pub beyond_s_act: f64,
    /// On the front of its own law (CIF against tracking RMS).
    pub on_law_front: bool,
    /// On the front of all laws together.
    pub on_front: bool,
    /// `sffr sim` replays it with these.
    pub overrides: Vec<String>,
}

impl Point {
    fn of(case: &'static str, condition: Condition, s: &Setting, overrides: Vec<String>, r: &Summary) -> Self {
        let worst =
            |v: &[f64]| v.iter().fold(0.0f64, |a, x| if x.is_finite() { a.max(x.abs()) } else { f64::INFINITY });
        let n = r.beyond_s_act_fraction.len().max(1) as f64;
        Self {
            case: case.into(),
            condition,
            law: s.law.into(),
            knob: s.knob.clone(),
            success: r.success,
            diverged: r.diverged,
            cif: r.cif,
            impulse_cif: r.impulse_cif,
            tracking_rms_worst: worst(&r.tracking_rms),
            ee_error_final_m: if r.ee_error_final_m.is_empty() { f64::NAN } else { worst(&r.ee_error_final_m) },
            beyond_s_act: r.beyond_s_act_fraction.iter().sum::<f64>() / n,
            on_law_front: false,
            on_front: false,
            overrides,
        }
    }

    /// Counts towards a front: it flew the mission (a diverged run's CIF
    /// covers part of it; a failed capture missed the target).
    pub fn eligible(&self) -> bool {
        self.success && !self.diverged && self.cif.is_finite() && self.tracking_rms_worst.is_finite()
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pareto {
    pub cases: Vec<String>,
    pub conditions: Vec<Condition>,
    pub condition_overrides: Vec<(Condition, Vec<String>)>,
    /// Overrides every point starts from (`--set`).
    pub sets: Vec<String>,
    pub points: Vec<Point>,
    #[serde(default)]
    pub figures: Vec<ground::plot::Figure>,
}

impl Pareto {
    /// The points of one case and condition.
    pub fn panel(&self, case: &str, condition: Condition) -> Vec<&Point> {
        self.points.iter().filter(|p| p.case == case && p.condition == condition).collect()
    }
}

/// Run the sweep: every case in `cases` × condition × law setting, in
/// parallel; mark each law's front and the common one.
#[allow(clippy::too_many_arguments)]
pub fn pareto(
    config: &MissionFile,
    sets: &[String],
    cases: &[&'static str],
    conditions: &[Condition],
    laws: &[ControllerKind],
    grid: &Grid,
    mut on_done: impl FnMut() + Send,
) -> Result<Pareto, ParetoError> {
    use rayon::prelude::*;
    let base = config.load(sets)?;
    let base_dir = config.dir();
    let settings = settings(&base, grid, laws)?;
    let panels = panels(sets, cases, conditions, &settings);
    let done = std::sync::Mutex::new(&mut on_done);
    let results: Vec<Result<Vec<Point>, ParetoError>> =
        panels.par_iter().map(|p| fly_panel(config, &base_dir, sets.len(), p, &done)).collect();
    let mut points: Vec<Point> = results.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter().flatten().collect();
    mark_fronts(&mut points);
    Ok(Pareto {
        cases: cases.iter().map(|c| c.to_string()).collect(),
        conditions: conditions.to_vec(),
        condition_overrides: conditions.iter().map(|c| (*c, c.overrides())).collect(),
        sets: sets.to_vec(),
        points,
        figures: Vec::new(),
    })
}

/// One case under one condition: every setting's mission-file overrides
/// (`sets` first, then the case, the law, the condition and the knobs).
struct Panel<'a> {
    case: &'static str,
    condition: Condition,
    missions: Vec<(&'a Setting, Vec<String>)>,
}

fn panels<'a>(
    sets: &[String],
    cases: &[&'static str],
    conditions: &[Condition],
    settings: &'a [Setting],
) -> Vec<Panel<'a>> {
    let mut panels = Vec::new();
    for &(case, sc, act) in CASES.iter().filter(|c| cases.contains(&c.0)) {
        for &condition in conditions {
            let missions = settings
                .iter()
                .map(|s| {
                    let mut o = sets.to_vec();
                    o.push(format!("mission.scenario={}", sc.name()));
                    o.push(format!("mission.base_actuators={}", act.name()));
                    o.push(format!("mission.controller={}", s.controller));
                    o.extend(condition.overrides());
                    o.extend(s.overrides.iter().cloned());
                    (s, o)
                })
                .collect();
            panels.push(Panel { case, condition, missions });
        }
    }
    panels
}

/// A panel's missions differ in the law and its knobs alone, which the
/// truth does not read: its truth and nominal motion are built once, and
/// every setting flies on them.
fn fly_panel<F: FnMut() + Send>(
    config: &MissionFile,
    base_dir: &Path,
    n_sets: usize,
    p: &Panel,
    done: &std::sync::Mutex<&mut F>,
) -> Result<Vec<Point>, ParetoError> {
    use rayon::prelude::*;
    let cfgs = p.missions.iter().map(|(_, o)| config.load(o)).collect::<Result<Vec<_>, _>>()?;
    let failed = |s: &Setting| {
        let (law, knob) = (s.law, s.knob.clone());
        move |source| ParetoError::Sim {
            case: p.case,
            condition: p.condition.name(),
            law,
            knob,
            source: Box::new(source),
        }
    };
    let (Some(first), Some((s0, _))) = (cfgs.first(), p.missions.first()) else { return Ok(Vec::new()) };
    let setup = Setup::new(first, base_dir).map_err(|e| failed(s0)(e.into()))?;
    let opts = SimOptions { timing: false, timeseries_every: 0, progress: false };
    cfgs.par_iter()
        .zip(&p.missions)
        .map(|(cfg, (s, o))| {
            let r = run_on(cfg, base_dir, opts, &setup).map_err(failed(s))?;
            if let Ok(mut f) = done.lock() {
                (*f)();
            }
            // The replay needs only what differs from the mission file.
            Ok(Point::of(p.case, p.condition, s, o[n_sets..].to_vec(), &r.summary))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(law: &'static str, cif: f64, tr: f64, ok: bool) -> Point {
        Point {
            case: "sine".into(),
            condition: Condition::Nominal,
            law: law.into(),
            knob: String::new(),
            success: ok,
            diverged: false,
            cif,
            impulse_cif: cif,
            tracking_rms_worst: tr,
            ee_error_final_m: f64::NAN,
            beyond_s_act: 0.0,
            on_law_front: false,
            on_front: false,
            overrides: Vec::new(),
        }
    }

    #[test]
    fn fronts_and_cover() {
        let mut v = vec![
            pt("rsmc", 1.0, 3.0, true),
            pt("rsmc", 2.0, 1.0, true),
            pt("rsmc", 2.5, 2.5, true),  // dominated by (2, 1)
            pt("csmc", 3.0, 1.0, true),  // dominated by rsmc (2, 1)
            pt("csmc", 1.5, 4.0, true),  // dominated by rsmc (1, 3)
            pt("csmc", 0.5, 0.5, false), // failed: never counts
        ];
        mark_fronts(&mut v);
        assert_eq!(v.iter().map(|p| p.on_law_front).collect::<Vec<_>>(), [true, true, false, true, true, false]);
        assert_eq!(v.iter().map(|p| p.on_front).collect::<Vec<_>>(), [true, true, false, false, false, false]);
        let (r, c): (Vec<&Point>, Vec<&Point>) =
            (v.iter().filter(|p| p.law == "rsmc").collect(), v.iter().filter(|p| p.law == "csmc").collect());
        assert_eq!(covers(&r, &c, tracking, cif), Some(true));
        assert_eq!(covers(&c, &r, tracking, cif), Some(false));
        // A CSMC point RSMC cannot match breaks the cover.
        v.push(pt("csmc", 0.9, 0.9, true));
        mark_fronts(&mut v);
        let (r, c): (Vec<&Point>, Vec<&Point>) =
            (v.iter().filter(|p| p.law == "rsmc").collect(), v.iter().filter(|p| p.law == "csmc").collect());
        assert_eq!(covers(&r, &c, tracking, cif), Some(false));
    }

    #[test]
    fn every_law_gets_its_own_knob() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let cfg = LaunchConfig::load(&root.join("launch.toml"), &[]).unwrap();
        let grid = Grid::new(3);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(grid.gain[0], 1e-2) && close(grid.gain[1], 10f64.powf(-0.5)) && close(grid.gain[2], 10.0));
        assert!(close(grid.s_act[0], 0.1) && close(grid.s_act[1], 1.0) && close(grid.s_act[2], 10.0));
        assert!(close(grid.omega[0], 0.25) && close(grid.omega[2], 2.0));
        let s = settings(&cfg, &grid, ControllerKind::ALL).unwrap();
        let count = |l: &str| s.iter().filter(|x| x.law == l).count();
        assert_eq!(
            (count("rsmc"), count("rsmc-nb"), count("csmc"), count("bl-smc"), count("st-smc"), count("ctc-pd")),
            (9, 3, 3, 3, 3, 3)
        );
        // Each setting is a valid mission.
        for x in &s {
            let mut o = x.overrides.clone();
            o.push(format!("mission.controller={}", x.controller));
            LaunchConfig::load(&root.join("launch.toml"), &o).unwrap_or_else(|e| panic!("{}: {e}", x.knob));
        }
        for &c in Condition::ALL {
            LaunchConfig::load(&root.join("launch.toml"), &c.overrides()).unwrap();
        }
    }

    /// A panel's shared truth changes no point: each is the one its
    /// mission gives when built and flown alone (`sffr sim` with the
    /// point's overrides). The noisy condition changes the flight model's
    /// mass error (the truth keeps that model to score tracking); on-off
    /// takes its valve amplitudes from the nominal motion.
    #[test]
    fn a_panels_shared_truth_gives_each_setting_its_own_missions_point() {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch.toml");
        let sets = vec!["mission.duration_s=2".to_string()];
        let laws = [ControllerKind::Rsmc, ControllerKind::Csmc];
        let (grid, conditions) = (Grid::new(2), [Condition::Nominal, Condition::Noisy]);
        let p =
            pareto(&MissionFile::read(&config).unwrap(), &sets, &["capture/onoff"], &conditions, &laws, &grid, || {})
                .unwrap();
        let base = LaunchConfig::load(&config, &sets).unwrap();
        let settings = settings(&base, &grid, &laws).unwrap();
        let opts = SimOptions { timing: false, timeseries_every: 0, progress: false };
        for pt in &p.points {
            let s = settings.iter().find(|s| s.law == pt.law && s.knob == pt.knob).unwrap();
            let set: Vec<String> = sets.iter().chain(&pt.overrides).cloned().collect();
            let alone = crate::sim::run(&LaunchConfig::load(&config, &set).unwrap(), config.parent().unwrap(), opts);
            let mut want = Point::of("capture/onoff", pt.condition, s, pt.overrides.clone(), &alone.unwrap().summary);
            (want.on_law_front, want.on_front) = (pt.on_law_front, pt.on_front);
            assert_eq!(serde_json::to_string(pt).unwrap(), serde_json::to_string(&want).unwrap());
        }
        assert_eq!(p.points.len(), 2 * settings.len());
    }
}
