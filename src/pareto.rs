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

/// The knob values (factors on each law's configured gains) of a sweep
/// with `points` per knob.
#[derive(Clone, Debug)]
pub struct Grid {
    /// η0 (CSMC, RSMC), Φ (boundary layer), L (super-twisting): 1e-2 … 1e1.
    pub gain: Vec<f64>,
    /// RSMC's s*_act: 1e-1 … 1e1.
    pub s_act: Vec<f64>,
    /// Computed torque's ω: 0.25 … 2.
    pub omega: Vec<f64>,
    /// RSMC-NB, RSMC with the noise band of this many σ̂
    /// (`laws.rsmc.noise_band_sigmas`), η0 swept at s*_act as configured;
    /// 0 leaves it out.
    pub noise_band_sigmas: f64,
}

/// `n` log-spaced values from `a` to `b` (`n` ≤ 1: the gains as configured).
fn log_grid(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![1.0];
    }
    (0..n).map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64)).collect()
}

impl Grid {
    pub fn new(points: usize) -> Self {
        Self {
            gain: log_grid(1e-2, 1e1, points),
            s_act: log_grid(1e-1, 1e1, points.clamp(1, 3)),
            omega: log_grid(0.25, 2.0, points),
            noise_band_sigmas: 1.5,
        }
    }
}

/// One law at one knob setting.
#[derive(Clone, Debug, Serialize)]
pub struct Setting {
    /// The curve's name: a controller, or `rsmc-nb` (RSMC with its noise band).
    pub law: &'static str,
    /// `mission.controller`.
    pub controller: &'static str,
    /// The knob as written in tables, e.g. `η0 × 0.1`.
    pub knob: String,
    pub overrides: Vec<String>,
}

fn list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.6e}")).collect::<Vec<_>>().join(","))
}

fn scaled(v: &[f64], f: f64) -> String {
    list(&v.iter().map(|x| x * f).collect::<Vec<_>>())
}

fn law_err(law: &'static str) -> impl Fn(flight::laws::LawError) -> ParetoError {
    move |e| ParetoError::Law { law, why: e.to_string() }
}

/// Every law's settings on the grid, from the gains of `cfg`.
pub fn settings(cfg: &LaunchConfig, grid: &Grid, laws: &[ControllerKind]) -> Result<Vec<Setting>, ParetoError> {
    let mut out = Vec::new();
    let c = &cfg.control;
    for &k in laws {
        let law = k.name();
        let set = |knob: String, o: Vec<String>| Setting { law, controller: law, knob, overrides: o };
        match k {
            ControllerKind::Rsmc => {
                for &g in &grid.s_act {
                    for &f in &grid.gain {
                        out.push(set(
                            format!("η0 × {f:.3}, s*_act × {g:.2}"),
                            vec![
                                format!("control.eta0={}", scaled(&c.eta0, f)),
                                format!("control.s_act={}", scaled(&c.s_act, g)),
                            ],
                        ));
                    }
                }
                if grid.noise_band_sigmas > 0.0 {
                    let n = grid.noise_band_sigmas;
                    for &f in &grid.gain {
                        out.push(Setting {
                            law: "rsmc-nb",
                            controller: law,
                            knob: format!("η0 × {f:.3}, band {n} σ̂"),
                            overrides: vec![
                                format!("control.eta0={}", scaled(&c.eta0, f)),
                                format!("laws.rsmc.noise_band_sigmas={n}"),
                            ],
                        });
                    }
                }
            }
            ControllerKind::Csmc => {
                for &f in &grid.gain {
                    out.push(set(format!("η0 × {f:.3}"), vec![format!("control.eta0={}", scaled(&c.eta0, f))]));
                }
            }
            ControllerKind::BlSmc => {
                let g: BoundaryLayerGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.gain {
                    out.push(set(
                        format!("Φ × {f:.3}"),
                        vec![format!("laws.bl-smc.boundary_layer={}", scaled(&g.boundary_layer, f))],
                    ));
                }
            }
            ControllerKind::StSmc => {
                // k1 = 1.5 √L, k2 = 1.1 L: scaling L by f scales k1 by √f.
                let g: SuperTwistingGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.gain {
                    out.push(set(
                        format!("L × {f:.3}"),
                        vec![
                            format!("laws.st-smc.k1={}", scaled(&g.k1, f.sqrt())),
                            format!("laws.st-smc.k2={}", scaled(&g.k2, f)),
                        ],
                    ));
                }
            }
            ControllerKind::CtcPd => {
                let g: ComputedTorqueGains = gains(cfg, k).map_err(law_err(law))?;
                for &f in &grid.omega {
                    out.push(set(format!("ω × {f:.3}"), vec![format!("laws.ctc-pd.omega={}", scaled(&g.omega, f))]));
                }
            }
            ControllerKind::TanhSmc => {}
        }
    }
    Ok(out)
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

/// `dominated[i]`: some other point is at least as good on both `x` and
/// `y` (smaller is better) and better on one. Ineligible points are
/// dominated and dominate nothing.
pub fn dominated(points: &[&Point], x: fn(&Point) -> f64, y: fn(&Point) -> f64) -> Vec<bool> {
    points
        .iter()
        .map(|p| {
            !p.eligible()
                || points.iter().any(|q| q.eligible() && x(q) <= x(p) && y(q) <= y(p) && (x(q) < x(p) || y(q) < y(p)))
        })
        .collect()
}

/// Does front `a` weakly dominate front `b`: every eligible, non-dominated
/// point of `b` has a point of `a` at least as good on both objectives?
/// `None` when `b` has no eligible point.
pub fn covers(a: &[&Point], b: &[&Point], x: fn(&Point) -> f64, y: fn(&Point) -> f64) -> Option<bool> {
    let bf: Vec<&&Point> = b.iter().filter(|p| p.on_law_front).collect();
    if bf.is_empty() {
        return None;
    }
    Some(bf.iter().all(|p| a.iter().any(|q| q.eligible() && x(q) <= x(p) && y(q) <= y(p))))
}

pub fn cif(p: &Point) -> f64 {
    p.cif
}
pub fn impulse_cif(p: &Point) -> f64 {
    p.impulse_cif
}
pub fn tracking(p: &Point) -> f64 {
    p.tracking_rms_worst
}
pub fn ee_error(p: &Point) -> f64 {
    p.ee_error_final_m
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

/// The laws of a panel, in the order their settings ran (grouped by law).
fn laws_of<'a>(panel: &[&'a Point]) -> Vec<&'a str> {
    let mut laws: Vec<&str> = panel.iter().map(|p| p.law.as_str()).collect();
    laws.dedup();
    laws
}

/// Mark, per case and condition, each law's front and the common front
/// (CIF against worst-output tracking RMS).
pub fn mark_fronts(points: &mut [Point]) {
    let mut panels: Vec<(String, Condition)> = points.iter().map(|p| (p.case.clone(), p.condition)).collect();
    panels.sort_by_key(|(c, k)| (c.clone(), *k as u8));
    panels.dedup();
    for (case, cond) in panels {
        let idx: Vec<usize> =
            (0..points.len()).filter(|&i| points[i].case == case && points[i].condition == cond).collect();
        let all: Vec<&Point> = idx.iter().map(|&i| &points[i]).collect();
        let global = dominated(&all, tracking, cif);
        let mut law_front = vec![false; idx.len()];
        let laws: Vec<String> = laws_of(&all).into_iter().map(String::from).collect();
        for law in laws {
            let mine: Vec<usize> = (0..idx.len()).filter(|&j| all[j].law == law).collect();
            let pts: Vec<&Point> = mine.iter().map(|&j| all[j]).collect();
            for (j, d) in mine.iter().zip(dominated(&pts, tracking, cif)) {
                law_front[*j] = !d;
            }
        }
        for (j, &i) in idx.iter().enumerate() {
            points[i].on_front = !global[j];
            points[i].on_law_front = law_front[j];
        }
    }
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3e}")
    } else {
        "—".into()
    }
}

/// `pareto.md`: per case and condition, each law's non-dominated points
/// and what dominates what.
pub fn markdown(p: &Pareto) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Pareto fronts: every law tuned on its own terms\n");
    let _ = writeln!(m, "Each law's knob swept over a log grid (factors on the mission file's gains): CSMC η0; RSMC η0 × s*_act; RSMC-NB (RSMC with its noise band, beyond the paper) η0; BL-SMC Φ; ST-SMC L (k1 ∝ √L, k2 ∝ L); CTC-PD ω. Objectives, smaller is better: CIF (energy / nominal energy) against the worst output's tracking RMS on the truth (m or rad). A point counts only if the run succeeded and did not diverge. Every point replays with `sffr sim` and the overrides in `pareto.json`.\n");
    let _ = writeln!(m, "Conditions:\n");
    for (c, o) in &p.condition_overrides {
        let _ = writeln!(
            m,
            "- **{}**: {}",
            c.name(),
            if o.is_empty() { "the mission file as it is".to_string() } else { format!("`{}`", o.join("` `")) }
        );
    }
    if !p.sets.is_empty() {
        let _ = writeln!(m, "\nEvery run also: `{}`", p.sets.join("` `"));
    }
    let _ = writeln!(m, "\n## Verdicts\n");
    let _ = writeln!(m, "| case | condition | RSMC front covers CSMC's | CSMC front covers RSMC's | RSMC-NB front covers BL-SMC's | laws on the common front (points) | failed or diverged runs per law |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|");
    for case in &p.cases {
        for &cond in &p.conditions {
            verdict_row(&mut m, p, case, cond);
        }
    }
    let _ = writeln!(m, "\n\"Covers\": every non-dominated point of the other law has a point of this one at least as good on both CIF and tracking.\n");
    for case in &p.cases {
        for &cond in &p.conditions {
            law_fronts(&mut m, p, case, cond);
        }
    }
    for f in &p.figures {
        let _ = writeln!(m, "![{}]({})\n", f.caption, f.file);
    }
    m
}

/// One row of the verdicts: which fronts cover which, who is on the common front.
fn verdict_row(m: &mut String, p: &Pareto, case: &str, cond: Condition) {
    let panel = p.panel(case, cond);
    let of = |law: &str| panel.iter().copied().filter(|q| q.law == law).collect::<Vec<&Point>>();
    let (r, c, nb, bl) = (of("rsmc"), of("csmc"), of("rsmc-nb"), of("bl-smc"));
    let yes = |v: Option<bool>| match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "—",
    };
    let laws = laws_of(&panel);
    let on: Vec<String> = laws
        .iter()
        .filter_map(|l| {
            let n = panel.iter().filter(|q| q.law == *l && q.on_front).count();
            (n > 0).then(|| format!("{} ({n})", l.to_uppercase()))
        })
        .collect();
    let failed: Vec<String> = laws
        .iter()
        .map(|l| {
            let v = of(l);
            format!("{} {}/{}", l.to_uppercase(), v.iter().filter(|q| !q.eligible()).count(), v.len())
        })
        .collect();
    let nb_bl = if nb.is_empty() { None } else { covers(&nb, &bl, tracking, cif) };
    let _ = writeln!(
        m,
        "| {case} | {} | {} | {} | {} | {} | {} |",
        cond.name(),
        yes(covers(&r, &c, tracking, cif)),
        yes(covers(&c, &r, tracking, cif)),
        yes(nb_bl),
        on.join(", "),
        failed.join(", ")
    );
}

/// Each law's non-dominated points of one case and condition.
fn law_fronts(m: &mut String, p: &Pareto, case: &str, cond: Condition) {
    let _ = writeln!(m, "## {case} — {}\n", cond.name());
    let _ = writeln!(m, "Each law's non-dominated points (★: on the common front).\n");
    let _ = writeln!(
        m,
        "| law | knob | CIF | impulse CIF | tracking RMS, worst | EE error at end (m) | fraction \\|s\\| ≥ s*_act | |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|");
    let mut panel = p.panel(case, cond);
    panel.sort_by(|a, b| {
        (&a.law, a.tracking_rms_worst).partial_cmp(&(&b.law, b.tracking_rms_worst)).unwrap_or(std::cmp::Ordering::Equal)
    });
    for q in panel.iter().filter(|q| q.on_law_front) {
        let _ = writeln!(
            m,
            "| {} | {} | {:.3} | {} | {} | {} | {:.3} | {} |",
            q.law.to_uppercase(),
            q.knob,
            q.cif,
            fmt(q.impulse_cif),
            fmt(q.tracking_rms_worst),
            fmt(q.ee_error_final_m),
            q.beyond_s_act,
            if q.on_front { "★" } else { "" }
        );
    }
    let _ = writeln!(m);
}

/// A panel's axes: x label, y label, x and y of a point.
type Axes = (&'static str, &'static str, fn(&Point) -> f64, fn(&Point) -> f64);

/// One figure per case: a row per condition; CIF and impulse CIF against
/// tracking, and on capture CIF against the end-effector error.
pub fn plots(p: &Pareto, dir: &Path) -> Result<Vec<ground::plot::Figure>, ParetoError> {
    use ground::plot::{front_figure, FrontPanel, FrontSeries};
    let mut out = Vec::new();
    for case in &p.cases {
        let capture = case.starts_with("capture");
        let mut panels = Vec::new();
        for &cond in &p.conditions {
            let panel = p.panel(case, cond);
            let laws = laws_of(&panel);
            let mut axes: Vec<Axes> = vec![
                ("tracking RMS, worst output (m or rad)", "CIF (-)", tracking, cif),
                ("tracking RMS, worst output (m or rad)", "impulse CIF (-)", tracking, impulse_cif),
            ];
            if capture {
                axes.push(("end-effector error at the end (m)", "CIF (-)", ee_error, cif));
            }
            for (xl, yl, x, y) in axes {
                let dom = dominated(&panel, x, y);
                let series = laws
                    .iter()
                    .map(|l| FrontSeries {
                        name: l.to_uppercase(),
                        points: panel
                            .iter()
                            .zip(&dom)
                            .filter(|(q, _)| q.law == *l && q.eligible())
                            .map(|(q, d)| (x(q), y(q), !*d))
                            .collect(),
                    })
                    .collect();
                panels.push(FrontPanel {
                    title: format!("{case}, {}", cond.name()),
                    x_label: xl.into(),
                    y_label: yl.into(),
                    series,
                });
            }
        }
        let file = format!("pareto_{}.png", case.replace('/', "_"));
        let cols = if capture { 3 } else { 2 };
        let caption = format!("{case}: energy against tracking per law over its knob; rows: {} | line: the law's own front; filled: on the common front of all laws; hollow: dominated", p.conditions.iter().map(|c| c.name()).collect::<Vec<_>>().join(", "));
        out.push(front_figure(dir, &file, &caption, (cols, p.conditions.len()), &panels)?);
    }
    Ok(out)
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
