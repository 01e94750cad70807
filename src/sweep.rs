//! `sffr sweep`: a seeded Monte-Carlo campaign over the mismatch a real
//! mission has — flight-model mass properties (uniform ±20 %), target
//! velocity and initial offset, sensor noise (each σ × U[0.5, 2] around
//! the mission's; from noise-free sensors U[0, 2e-5]), actuator threshold
//! and resolution, control rate — for every controller, in parallel (rayon).
//!
//! Each run is a list of `--set` overrides on the mission file, so any run
//! replays exactly with `sffr sim --set …` (the worst one is printed).

use crate::sim::{run_on, SimError, SimOptions};
use msgs::config::{ConfigError, ControllerKind, LaunchConfig};
use msgs::summary::Summary;
use plant::Setup;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("run {run} ({controller}): {source}")]
    Sim { run: usize, controller: &'static str, source: SimError },
    #[error("plot: {0}")]
    Report(#[from] ground::plot::ReportError),
    #[error("cannot write '{path}': {source}")]
    Io { path: PathBuf, source: std::io::Error },
}

/// The campaign's ranges (documented in `sweep.md`).
pub const MASS_ERROR: f64 = 0.20;
pub const TARGET_OFFSET_M: f64 = 0.10;
pub const TARGET_VELOCITY_MPS: f64 = 0.005;
pub const SENSOR_NOISE_MAX: [f64; 4] = [2e-5, 2e-5, 2e-5, 2e-5];
pub const ACTUATOR_SCALE: (f64, f64) = (0.5, 2.0);
/// Each σ's factor around a noisy mission's own sensors.
pub const SENSOR_SCALE: (f64, f64) = (0.5, 2.0);
pub const CONTROL_RATES_HZ: [f64; 3] = [200.0, 250.0, 500.0];

/// One run's draw, as mission-file overrides.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Draw {
    pub run: usize,
    pub seed: u64,
    pub overrides: Vec<String>,
}

fn list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(","))
}

/// Run `run`'s draw from the nominal mission `base` (seed `seed0 + run`).
pub fn draw(base: &LaunchConfig, seed0: u64, run: usize) -> Draw {
    let seed = seed0 + run as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5eed);
    let mut u = |a: f64, b: f64| a + (b - a) * rng.random::<f64>();
    let t = &base.target;
    let pos: Vec<f64> = t.position_m.iter().map(|x| x + u(-TARGET_OFFSET_M, TARGET_OFFSET_M)).collect();
    let vel: Vec<f64> = t.velocity_mps.iter().map(|x| x + u(-TARGET_VELOCITY_MPS, TARGET_VELOCITY_MPS)).collect();
    // Four uniform draws on [0, SENSOR_NOISE_MAX] in this place whatever
    // the mission's sensors, so every later draw is the same in both modes.
    let n: Vec<f64> = SENSOR_NOISE_MAX.iter().map(|m| u(0.0, *m)).collect();
    let a = &base.actuators;
    let mut o = vec![
        format!("mission.seed={seed}"),
        format!("estimator.model.mass_error={MASS_ERROR}"),
        format!("target.position_m={}", list(&pos)),
        format!("target.velocity_mps={}", list(&vel)),
    ];
    for (name, ch) in [("base_force", &a.base_force), ("base_moment", &a.base_moment), ("joint", &a.joint)] {
        o.push(format!("actuators.{name}.threshold={:.3e}", ch.threshold * u(ACTUATOR_SCALE.0, ACTUATOR_SCALE.1)));
        o.push(format!("actuators.{name}.resolution={:.3e}", ch.resolution * u(ACTUATOR_SCALE.0, ACTUATOR_SCALE.1)));
    }
    let rate =
        CONTROL_RATES_HZ[((u(0.0, 1.0) * CONTROL_RATES_HZ.len() as f64) as usize).min(CONTROL_RATES_HZ.len() - 1)];
    o.push(format!("flight.rate_hz={rate}"));
    let sn = &base.plant.sensors;
    let sigma: [f64; 6] = if sn.is_noise_free() {
        // The paper's perfect sensors: σ ∈ U[0, SENSOR_NOISE_MAX] per kind,
        // the joint encoders with the star tracker's and the gyro's σ (the
        // campaign before they were set apart).
        [n[0], n[1], n[2], n[3], n[2], n[3]]
    } else {
        // Real sensors: each σ × U[0.5, 2] around the mission's, as the
        // actuators' thresholds; the joint encoders draw their own.
        let f = |k: usize| SENSOR_SCALE.0 + (SENSOR_SCALE.1 - SENSOR_SCALE.0) * n[k] / SENSOR_NOISE_MAX[k];
        let (ja, jr) = (u(SENSOR_SCALE.0, SENSOR_SCALE.1), u(SENSOR_SCALE.0, SENSOR_SCALE.1));
        [
            sn.position_m * f(0),
            sn.velocity_mps * f(1),
            sn.angle_rad * f(2),
            sn.rate_radps * f(3),
            sn.joint_angle_rad * ja,
            sn.joint_rate_radps * jr,
        ]
    };
    for (k, x) in ["position_m", "velocity_mps", "angle_rad", "rate_radps", "joint_angle_rad", "joint_rate_radps"]
        .iter()
        .zip(sigma)
    {
        o.push(format!("plant.sensors.{k}={x:.3e}"));
    }
    Draw { run, seed, overrides: o }
}

/// One controller on one draw.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Outcome {
    pub run: usize,
    pub controller: String,
    pub success: bool,
    pub diverged: bool,
    pub cif: f64,
    pub energy_j: f64,
    /// Worse of the two end-effectors at the end (m); ∞ for a run that
    /// diverged before release (JSON `null`, read back as ∞).
    #[serde(deserialize_with = "null_is_infinite")]
    pub ee_error_final_m: f64,
    /// Base-force impulse over its nominal (the fuel figure; 0 in outputs
    /// written before 2026-12-17).
    #[serde(default)]
    pub impulse_cif: f64,
    /// Valve events of the on-off base thrusters (0 with servos).
    #[serde(default)]
    pub valve_switches: u64,
}

/// JSON writes ∞ as `null`; read it back as ∞.
pub(crate) fn null_is_infinite<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

impl Outcome {
    fn of(run: usize, s: &Summary) -> Self {
        let ee = s.ee_error_final_m.iter().fold(0.0f64, |a, x| if x.is_nan() { f64::INFINITY } else { a.max(*x) });
        Self {
            run,
            controller: s.controller.clone(),
            success: s.success,
            diverged: s.diverged,
            cif: s.cif,
            energy_j: s.energy_j,
            ee_error_final_m: ee,
            impulse_cif: s.impulse_cif,
            valve_switches: s.onoff_switches.iter().sum(),
        }
    }
}

/// A quantile over no runs is NaN, which JSON writes as null: read back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Per controller over the campaign.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Aggregate {
    pub controller: String,
    pub runs: usize,
    #[serde(deserialize_with = "nan_if_null")]
    pub success_rate: f64,
    /// Runs that diverged (stopped early): their CIF and energy cover part
    /// of a mission, so the CIF and energy quantiles leave them out.
    pub diverged: usize,
    /// CIF and energy quantiles over the runs that did not diverge.
    #[serde(deserialize_with = "nan_if_null")]
    pub cif_median: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub cif_p95: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub ee_error_median_m: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub ee_error_p95_m: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_median_j: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub energy_p95_j: f64,
    /// Impulse CIF and valve events, over the runs that did not diverge.
    #[serde(deserialize_with = "nan_if_null")]
    pub impulse_cif_median: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub impulse_cif_p95: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub valve_switches_median: f64,
    /// The run with the largest end-effector error (a failure first).
    pub worst_run: usize,
    pub worst_replay: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Sweep {
    pub scenario: String,
    pub base_actuators: String,
    pub seed0: u64,
    pub success_criterion: String,
    pub ranges: serde_json::Value,
    pub draws: Vec<Draw>,
    pub outcomes: Vec<Outcome>,
    /// Per controller, in the order the controllers were given (a shard's
    /// cover its share; `merge` recomputes them from every shard's outcomes).
    pub aggregates: Vec<Aggregate>,
    /// A shard's output only (`--shard K/M`): which share it ran and what
    /// `merge` needs to rebuild the whole campaign. Absent in a whole one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardInfo>,
}

/// `--shard K/M`: run `r` belongs to shard `r mod M` (0-based K, as a
/// Kubernetes Indexed Job's `JOB_COMPLETION_INDEX`; a Slurm array from 0).
/// Every shard draws the same seeded campaign and runs only its share, so
/// shards are independent and their merge equals the whole run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: expected K/M with 0 ≤ K < M, e.g. 0/4");
        let (k, m) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (k.trim().parse::<usize>().map_err(|_| bad())?, m.trim().parse::<usize>().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    pub fn contains(&self, run: usize) -> bool {
        run % self.count == self.index
    }
}

/// What a shard file carries beyond its outcomes.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShardInfo {
    pub index: usize,
    pub count: usize,
    /// The campaign's size and the overrides it ran on (for the replay lines).
    pub runs: usize,
    pub sets: Vec<String>,
    pub controllers: Vec<String>,
}

fn quantile(v: &[f64], p: f64) -> f64 {
    msgs::summary::quantile(&mut v.to_vec(), p)
}

/// Run the campaign: `runs` draws × `controllers`, on the mission file
/// `config` with `sets` applied first; with `shard`, only its share of the
/// runs (the draws are the whole campaign's).
pub fn sweep(
    config: &Path,
    sets: &[String],
    runs: usize,
    controllers: &[ControllerKind],
    shard: Option<Shard>,
    mut on_done: impl FnMut() + Send,
) -> Result<Sweep, SweepError> {
    use rayon::prelude::*;
    let base = LaunchConfig::load(config, sets)?;
    let base_dir = config.parent().map(Path::to_path_buf).unwrap_or_default();
    let seed0 = base.mission.seed;
    let draws: Vec<Draw> = (0..runs).map(|r| draw(&base, seed0, r)).collect();
    let mine: Vec<usize> = (0..runs).filter(|&r| shard.is_none_or(|s| s.contains(r))).collect();
    let done = std::sync::Mutex::new(&mut on_done);
    let opts = SimOptions { timing: false, timeseries_every: 0, progress: false };
    // A run's laws differ in `mission.controller` alone, which the truth
    // does not read: its truth and nominal motion are built once.
    let results: Vec<Result<Vec<Outcome>, SweepError>> = mine
        .par_iter()
        .map(|&r| {
            let cfgs = controllers
                .iter()
                .map(|k| {
                    let mut set = sets.to_vec();
                    set.extend(draws[r].overrides.iter().cloned());
                    set.push(format!("mission.controller={}", k.name()));
                    LaunchConfig::load(config, &set)
                })
                .collect::<Result<Vec<_>, _>>()?;
            let failed = |k: ControllerKind| move |source| SweepError::Sim { run: r, controller: k.name(), source };
            let Some(first) = cfgs.first() else { return Ok(Vec::new()) };
            let setup = Setup::new(first, &base_dir).map_err(|e| failed(controllers[0])(e.into()))?;
            cfgs.par_iter()
                .zip(controllers.par_iter())
                .map(|(cfg, &k)| {
                    let out = run_on(cfg, &base_dir, opts, &setup).map_err(failed(k))?;
                    if let Ok(mut f) = done.lock() {
                        (*f)();
                    }
                    Ok(Outcome::of(r, &out.summary))
                })
                .collect()
        })
        .collect();
    let outcomes: Vec<Outcome> = results.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter().flatten().collect();
    let names: Vec<String> = controllers.iter().map(|k| k.name().to_string()).collect();
    let aggregates = aggregates(&outcomes, &draws, &names, sets);
    let name = |v: serde_json::Value| v.as_str().unwrap_or("?").to_string();
    Ok(Sweep {
        scenario: name(serde_json::json!(base.mission.scenario)),
        base_actuators: name(serde_json::json!(base.mission.base_actuators)),
        seed0,
        success_criterion: format!(
            "capture: not diverged and both end-effectors within capture.success_tolerance_m = {} m of their grasp points at the end; sine: not diverged and every output's RMS error ≤ 5 % of its amplitude",
            base.capture.success_tolerance_m
        ),
        ranges: serde_json::json!({
            "flight_model_mass_error": format!("uniform ±{:.0} % per body (mass and inertia)", MASS_ERROR * 100.0),
            "target_initial_offset_m": format!("nominal + uniform ±{TARGET_OFFSET_M} per axis"),
            "target_velocity_mps": format!("nominal + uniform ±{TARGET_VELOCITY_MPS} per axis"),
            "sensor_noise_sigma": if base.plant.sensors.is_noise_free() {
                format!("uniform [0, {:.0e}] per kind (position m, velocity m/s, angle rad and joint angle rad, rate rad/s and joint rate rad/s)", SENSOR_NOISE_MAX[0])
            } else {
                format!("the mission's × uniform [{}, {}] per kind ({})", SENSOR_SCALE.0, SENSOR_SCALE.1, base.plant.sensors)
            },
            "navigation_filter": base.flight.navigation.to_string(),
            "actuator_threshold_resolution": format!("nominal × uniform [{}, {}]", ACTUATOR_SCALE.0, ACTUATOR_SCALE.1),
            "control_rate_hz": CONTROL_RATES_HZ,
        }),
        draws,
        outcomes,
        aggregates,
        shard: shard.map(|s| ShardInfo { index: s.index, count: s.count, runs, sets: sets.to_vec(), controllers: names }),
    })
}

/// Per controller (in `controllers` order) over `outcomes`.
fn aggregates(outcomes: &[Outcome], draws: &[Draw], controllers: &[String], sets: &[String]) -> Vec<Aggregate> {
    let mut aggregates = Vec::new();
    for k in controllers {
        let mine: Vec<&Outcome> = outcomes.iter().filter(|o| &o.controller == k).collect();
        let whole: Vec<&Outcome> = mine.iter().copied().filter(|o| !o.diverged).collect();
        let col = |of: &[&Outcome], f: fn(&Outcome) -> f64| of.iter().map(|o| f(o)).collect::<Vec<f64>>();
        let (cif, ee, en) = (col(&whole, |o| o.cif), col(&mine, |o| o.ee_error_final_m), col(&whole, |o| o.energy_j));
        let (imp, valves) = (col(&whole, |o| o.impulse_cif), col(&whole, |o| o.valve_switches as f64));
        let worst = mine.iter().max_by(|a, b| {
            (!a.success, a.ee_error_final_m)
                .partial_cmp(&(!b.success, b.ee_error_final_m))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let worst_run = worst.map(|o| o.run).unwrap_or(0);
        let mut replay = format!("sffr sim --set mission.controller={k}");
        for s in sets.iter().chain(draws.get(worst_run).map(|d| d.overrides.as_slice()).unwrap_or(&[])) {
            let _ = write!(replay, " --set '{s}'");
        }
        aggregates.push(Aggregate {
            controller: k.clone(),
            runs: mine.len(),
            success_rate: mine.iter().filter(|o| o.success).count() as f64 / mine.len().max(1) as f64,
            diverged: mine.len() - whole.len(),
            cif_median: quantile(&cif, 0.5),
            cif_p95: quantile(&cif, 0.95),
            ee_error_median_m: quantile(&ee, 0.5),
            ee_error_p95_m: quantile(&ee, 0.95),
            energy_median_j: quantile(&en, 0.5),
            energy_p95_j: quantile(&en, 0.95),
            impulse_cif_median: quantile(&imp, 0.5),
            impulse_cif_p95: quantile(&imp, 0.95),
            valve_switches_median: quantile(&valves, 0.5),
            worst_run,
            worst_replay: replay,
        });
    }
    aggregates
}

/// Join the shard outputs of one campaign into the whole campaign's
/// `Sweep`, equal to an unsharded run's: every shard of the same campaign
/// (size, seeds, overrides, controllers), each index exactly once.
pub fn merge(shards: Vec<Sweep>) -> Result<Sweep, String> {
    let first = shards.first().ok_or("no shard outputs given")?;
    let info = first
        .shard
        .clone()
        .ok_or("not a shard output (it has no 'shard' field): give the directories that `sweep --shard K/M` wrote")?;
    let mut seen = vec![false; info.count];
    for s in &shards {
        let i = s.shard.as_ref().ok_or("a given output is not a shard output")?;
        if (i.count, i.runs, &i.sets, &i.controllers) != (info.count, info.runs, &info.sets, &info.controllers)
            || (s.seed0, &s.scenario, &s.base_actuators, &s.draws)
                != (first.seed0, &first.scenario, &first.base_actuators, &first.draws)
        {
            return Err(format!(
                "shard {}/{} is of another campaign than shard {}/{}",
                i.index, i.count, info.index, info.count
            ));
        }
        if std::mem::replace(&mut seen[i.index], true) {
            return Err(format!("shard {}/{} given twice", i.index, i.count));
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(format!("shard {missing}/{} is missing", info.count));
    }
    let order = |c: &str| info.controllers.iter().position(|k| k == c).unwrap_or(usize::MAX);
    let mut outcomes: Vec<Outcome> = shards.iter().flat_map(|s| s.outcomes.iter().cloned()).collect();
    // The unsharded order: run-major, controllers as given.
    outcomes.sort_by_key(|o| (o.run, order(&o.controller)));
    let mut whole = first.clone();
    whole.aggregates = aggregates(&outcomes, &whole.draws, &info.controllers, &info.sets);
    whole.outcomes = outcomes;
    whole.shard = None;
    Ok(whole)
}

/// `sweep.md`.
pub fn markdown(s: &Sweep) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Monte-Carlo sweep: {} runs, {} / {}\n", s.draws.len(), s.scenario, s.base_actuators);
    let _ = writeln!(m, "Success: {}.\n", s.success_criterion);
    let _ = writeln!(m, "Ranges (seeded from mission.seed = {}, run r uses seed {} + r):\n", s.seed0, s.seed0);
    if let Some(o) = s.ranges.as_object() {
        for (k, v) in o {
            let _ = writeln!(m, "- {k}: {v}");
        }
    }
    let _ = writeln!(m, "\n| controller | runs | success | diverged | CIF median | CIF p95 | EE error median (m) | EE error p95 (m) | energy median (J) | energy p95 (J) | impulse CIF median | impulse CIF p95 | valve events median | worst run |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for a in &s.aggregates {
        let _ = writeln!(
            m,
            "| {} | {} | {:.1} % | {} | {:.3} | {:.3} | {:.2e} | {:.2e} | {:.4} | {:.4} | {:.3} | {:.3} | {:.0} | {} |",
            a.controller.to_uppercase(),
            a.runs,
            100.0 * a.success_rate,
            a.diverged,
            a.cif_median,
            a.cif_p95,
            a.ee_error_median_m,
            a.ee_error_p95_m,
            a.energy_median_j,
            a.energy_p95_j,
            a.impulse_cif_median,
            a.impulse_cif_p95,
            a.valve_switches_median,
            a.worst_run
        );
    }
    let _ = writeln!(m, "\nCIF, energy, impulse CIF (base-force impulse ∫|F|dt over its nominal) and valve events: quantiles over the runs that did not diverge (a diverged run stops early, so its figures cover part of a mission; it counts as a failure and in the end-effector error, ∞ before release).");
    let _ = writeln!(m, "\nReplay the worst run of each controller:\n");
    for a in &s.aggregates {
        let _ = writeln!(m, "- {}: `{}`", a.controller.to_uppercase(), a.worst_replay);
    }
    let _ = writeln!(m, "\n![CIF distribution](sweep_cif.png)\n\n![End-effector error distribution](sweep_ee_error.png)\n\n![Energy distribution](sweep_energy.png)");
    m
}

/// Distribution plots (quantile curves per controller).
pub fn plots(s: &Sweep, dir: &Path) -> Result<Vec<ground::plot::Figure>, SweepError> {
    let curves = |f: fn(&Outcome) -> f64| -> Vec<ground::plot::Series> {
        s.aggregates
            .iter()
            .map(|a| {
                let mut v: Vec<f64> = s
                    .outcomes
                    .iter()
                    .filter(|o| o.controller == a.controller)
                    .map(f)
                    .filter(|x| x.is_finite())
                    .collect();
                v.sort_by(f64::total_cmp);
                let n = v.len().max(1) as f64;
                ground::plot::Series {
                    name: a.controller.to_uppercase(),
                    points: v.iter().enumerate().map(|(i, &x)| ((i as f64 + 0.5) / n, x)).collect(),
                }
            })
            .collect()
    };
    let mut out = Vec::new();
    for (file, title, y, f) in [
        ("sweep_cif.png", "CIF over the campaign", "CIF = E / E_nom (-)", (|o: &Outcome| o.cif) as fn(&Outcome) -> f64),
        ("sweep_ee_error.png", "end-effector error at the end", "distance to grasp point (m)", |o: &Outcome| {
            o.ee_error_final_m
        }),
        ("sweep_energy.png", "energy consumed", "energy (J)", |o: &Outcome| o.energy_j),
    ] {
        let case = format!("{} runs of {}/{}, seeded from mission.seed = {} | one curve per law, its runs sorted (diverged runs left out)", s.draws.len(), s.scenario, s.base_actuators, s.seed0);
        out.push(ground::plot::quantile_figure(dir, file, title, &case, y, curves(f))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sharing a run's truth among its laws changes no outcome: each is
    /// the one a mission built on its own gives.
    #[test]
    fn a_shared_truth_gives_each_law_its_own_runs_outcome() {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch.toml");
        let sets = vec!["mission.duration_s=2".to_string()];
        let laws = [ControllerKind::Rsmc, ControllerKind::Csmc];
        let s = sweep(&config, &sets, 2, &laws, None, || {}).unwrap();
        let base = LaunchConfig::load(&config, &sets).unwrap();
        let opts = SimOptions { timing: false, timeseries_every: 0, progress: false };
        for o in &s.outcomes {
            let mut set = sets.clone();
            set.extend(draw(&base, base.mission.seed, o.run).overrides);
            set.push(format!("mission.controller={}", o.controller));
            let cfg = LaunchConfig::load(&config, &set).unwrap();
            let alone = crate::sim::run(&cfg, config.parent().unwrap(), opts).unwrap();
            let want = Outcome::of(o.run, &alone.summary);
            assert_eq!(serde_json::to_string(o).unwrap(), serde_json::to_string(&want).unwrap());
        }
        assert_eq!(s.outcomes.len(), 4);
    }

    /// A diverged run counts as a failure and in the end-effector error but
    /// not in the CIF and energy quantiles (its figures cover part of a mission).
    #[test]
    fn diverged_runs_are_counted_and_left_out_of_cif() {
        let o = |run: usize, diverged: bool, cif: f64| Outcome {
            run,
            controller: "rsmc".into(),
            success: !diverged,
            diverged,
            cif,
            energy_j: cif,
            ee_error_final_m: if diverged { f64::INFINITY } else { 1e-6 },
            impulse_cif: cif,
            valve_switches: 0,
        };
        let outcomes = [o(0, false, 1.0), o(1, true, 0.01), o(2, false, 3.0)];
        let draws: Vec<Draw> = (0..3).map(|run| Draw { run, seed: run as u64, overrides: Vec::new() }).collect();
        let a = &aggregates(&outcomes, &draws, &["rsmc".into()], &[])[0];
        assert_eq!((a.runs, a.diverged), (3, 1));
        assert!((a.success_rate - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(
            (a.cif_median, a.cif_p95, a.energy_median_j),
            (3.0, 3.0, 3.0),
            "the diverged run's 0.01 is left out"
        );
        assert_eq!(a.ee_error_p95_m, f64::INFINITY);
        assert_eq!(a.worst_run, 1);
    }
}
