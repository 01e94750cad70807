//! `sffr compare`: CSMC against RSMC on the paper's three cases —
//! `capture`/servo (Table 2), `capture`/onoff (§9) and `sine` (Table 1) —
//! with every gain shared, beside the paper's published values.

use crate::sim::{run, run_recorded, SimError, SimOptions};
use msgs::config::{BaseActuators, ControllerKind, LaunchConfig, Scenario};
use msgs::summary::Summary;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The paper's Table 2 (capture, servo): energy (J) and CIF.
pub const PAPER_TABLE2: [(&str, f64, f64); 3] =
    [("CSMC", 317.0090, 17.1789), ("RSMC", 53.3674, 2.8920), ("nominal", 18.4534, 1.0)];
/// A row of the paper's Table 1: sub-system (output, input), CSMC mean,
/// RSMC mean, CSMC variance, RSMC variance.
pub type Table1Row = ((usize, usize), f64, f64, f64, f64);
/// The paper's Table 1 (sine).
pub const PAPER_TABLE1: [Table1Row; 3] = [
    ((2, 7), 0.0148, 0.0122, 0.0712, 0.0711),
    ((5, 12), 0.0096, 0.0087, 0.0474, 0.0474),
    ((8, 14), 0.0116, 0.0082, 0.0409, 0.0407),
];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Case {
    pub name: String,
    pub csmc: Summary,
    pub rsmc: Summary,
    /// The other laws on the same case (`--baselines`, `--also`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub baselines: Vec<Summary>,
}

impl Case {
    /// Every controller run on the case, RSMC first.
    pub fn all(&self) -> impl Iterator<Item = &Summary> {
        [&self.rsmc, &self.csmc].into_iter().chain(self.baselines.iter())
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Comparison {
    /// The sensors and the navigation filter every case flew with.
    pub sensors: String,
    pub navigation: String,
    pub cases: Vec<Case>,
    /// Figures written per case (the ground report's plots), if asked.
    #[serde(default)]
    pub figures: Vec<(String, Vec<ground::plot::Figure>)>,
}

/// Telemetry decimation of the in-memory recordings behind the figures
/// (200 Hz at the default 1 kHz control rate: chattering stays visible).
const FIGURE_TELEMETRY_EVERY: u32 = 5;

/// One mission, recorded in memory when figures are wanted.
fn run_case(
    cfg: &LaunchConfig,
    base_dir: &Path,
    opts: SimOptions,
    record: bool,
) -> Result<(Summary, Option<ground::Recording>), SimError> {
    if !record {
        return Ok((run(cfg, base_dir, opts)?.summary, None));
    }
    let mut cfg = cfg.clone();
    cfg.runtime.telemetry_every = FIGURE_TELEMETRY_EVERY;
    let mut rec = ground::Recording::default();
    let outputs = reference::robot::output_labels(&cfg, base_dir)?;
    rec.metadata.insert("sffr".into(), ground::recorder::recording_metadata(&cfg, "sffr compare", &outputs));
    let out = run_recorded(&cfg, base_dir, opts, Some(&mut rec))?;
    Ok((out.summary, Some(rec)))
}

fn variant(base: &LaunchConfig, scenario: Scenario, act: BaseActuators, ctl: ControllerKind) -> LaunchConfig {
    let mut c = base.clone();
    c.mission.scenario = scenario;
    c.mission.base_actuators = act;
    c.mission.controller = ctl;
    c
}

/// The baselines of `--baselines`.
pub const BASELINES: [ControllerKind; 3] = [ControllerKind::BlSmc, ControllerKind::StSmc, ControllerKind::CtcPd];

/// Run RSMC and CSMC on each case, plus the laws in `extra` (two at a
/// time, one per core); with `figures`, also draw each case's report
/// figures there (`<case>_figNN_….png`).
/// The paper's three cases: (name, scenario, base actuators).
pub const CASES: [(&str, Scenario, BaseActuators); 3] = [
    ("capture/servo", Scenario::Capture, BaseActuators::Servo),
    ("capture/onoff", Scenario::Capture, BaseActuators::Onoff),
    ("sine", Scenario::Sine, BaseActuators::Servo),
];

pub fn compare(
    base: &LaunchConfig,
    base_dir: &Path,
    opts: SimOptions,
    figures: Option<&Path>,
    extra: &[ControllerKind],
) -> Result<Comparison, SimError> {
    use rayon::prelude::*;
    let cases = CASES;
    let mut out = Vec::new();
    let mut figs = Vec::new();
    let mut progress = ground::progress::Progress::new(cases.len() as u64, "sffr compare");
    for (name, sc, act) in cases {
        let rec = figures.is_some();
        let mut kinds = vec![ControllerKind::Rsmc, ControllerKind::Csmc];
        kinds.extend(extra.iter().copied().filter(|k| !matches!(k, ControllerKind::Rsmc | ControllerKind::Csmc)));
        let runs: Vec<Result<(Summary, Option<ground::Recording>), SimError>> =
            kinds.par_iter().map(|&k| run_case(&variant(base, sc, act, k), base_dir, opts, rec)).collect();
        let mut summaries = Vec::new();
        let mut recordings = Vec::new();
        for r in runs {
            let (s, rc) = r?;
            summaries.push(s);
            recordings.extend(rc);
        }
        if let Some(dir) = figures {
            let prefix = format!("{}_", name.replace('/', "_"));
            let refs: Vec<&ground::Recording> = recordings.iter().collect();
            figs.push((name.to_string(), ground::report::figures(&refs, dir, &prefix)?));
        }
        let mut it = summaries.into_iter();
        let (rs, cs) = (it.next().expect("rsmc run"), it.next().expect("csmc run"));
        out.push(Case { name: name.to_string(), csmc: cs, rsmc: rs, baselines: it.collect() });
        progress.inc(1);
    }
    progress.finish();
    Ok(Comparison {
        sensors: base.plant.sensors.to_string(),
        navigation: base.flight.navigation.to_string(),
        cases: out,
        figures: figs,
    })
}

/// A run's CIF as a table cell: a diverged run stopped early, so its CIF
/// covers only the part of the mission it flew, and the cell says so.
fn cif_cell(s: &Summary) -> String {
    if s.diverged {
        format!("{:.3} (diverged at {:.1} s: partial)", s.cif, s.duration_s)
    } else {
        format!("{:.3}", s.cif)
    }
}

fn fmt_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.2e}")).collect::<Vec<_>>().join(" ")
}

/// The comparison as Markdown.
pub fn markdown(cmp: &Comparison) -> String {
    let mut m = String::new();
    md_head(&mut m, cmp);
    md_table2(&mut m, cmp);
    md_table1(&mut m, cmp);
    md_all_cases(&mut m, cmp);
    md_gain_errors(&mut m, cmp);
    md_baselines(&mut m, cmp);
    md_tracking_and_gains(&mut m, cmp);
    m
}

/// The title, the estimator and the sensors.
fn md_head(m: &mut String, cmp: &Comparison) {
    let _ = writeln!(m, "# CSMC vs RSMC\n");
    let _ = writeln!(
        m,
        "Same gains and bounds for both controllers (they differ in η(t) alone); estimator `{}`.\n",
        cmp.cases[0].rsmc.estimator
    );
    let _ = writeln!(
        m,
        "Sensors: {}. Navigation filter: {}. (The paper's tables: `--profile noise-free`.)\n",
        cmp.sensors, cmp.navigation
    );
}

/// The paper's Table 2: capture with servo actuators.
fn md_table2(m: &mut String, cmp: &Comparison) {
    if let Some(c) = cmp.cases.iter().find(|c| c.name == "capture/servo") {
        let _ = writeln!(m, "## Table 2 — capture, servo actuators\n");
        let _ = writeln!(m, "| | CSMC | RSMC | nominal | CSMC / RSMC energy |");
        let _ = writeln!(m, "|---|---|---|---|---|");
        let _ = writeln!(
            m,
            "| energy (J), ours | {:.4} | {:.4} | {:.4} | {:.1} |",
            c.csmc.energy_j,
            c.rsmc.energy_j,
            c.rsmc.nominal_energy_j,
            c.csmc.energy_j / c.rsmc.energy_j
        );
        let _ = writeln!(m, "| CIF, ours | {} | {} | 1.00 | |", cif_cell(&c.csmc), cif_cell(&c.rsmc));
        let _ = writeln!(
            m,
            "| energy (J), paper | {:.4} | {:.4} | {:.4} | {:.2} |",
            PAPER_TABLE2[0].1,
            PAPER_TABLE2[1].1,
            PAPER_TABLE2[2].1,
            PAPER_TABLE2[0].1 / PAPER_TABLE2[1].1
        );
        let _ = writeln!(m, "| CIF, paper | {:.4} | {:.4} | 1.00 | |\n", PAPER_TABLE2[0].2, PAPER_TABLE2[1].2);
    }
}

/// The paper's Table 1: the RPEM's one-step prediction error on the sine.
fn md_table1(m: &mut String, cmp: &Comparison) {
    if let Some(c) = cmp.cases.iter().find(|c| c.name == "sine") {
        let _ = writeln!(m, "## Table 1 — sine: one-step prediction error of the RPEM direct model\n");
        let per_pair = c.rsmc.gains.structure == "per-pair";
        let _ = writeln!(
            m,
            "{}\n",
            if per_pair {
                "Model structure `per-pair`: each row is the sub-system's own SISO model (the paper's)."
            } else {
                "Model structure `per-output`: each row is output i's multi-input model (rows of one output repeat; `--set estimator.rpem.structure=per-pair` gives each (i, j) its own)."
            }
        );
        let _ = writeln!(m, "| sub-system (i, j) | CSMC mean | RSMC mean | CSMC variance | RSMC variance | paper CSMC mean / var | paper RSMC mean / var |");
        let _ = writeln!(m, "|---|---|---|---|---|---|---|");
        for ((i, j), pcm, prm, pcv, prv) in PAPER_TABLE1 {
            let find = |s: &Summary| {
                s.estimator_error.iter().find(|e| e.output == i && e.input == j).map(|e| (e.mean, e.variance))
            };
            let (cm, cv) = find(&c.csmc).unwrap_or((f64::NAN, f64::NAN));
            let (rm, rv) = find(&c.rsmc).unwrap_or((f64::NAN, f64::NAN));
            let _ = writeln!(
                m,
                "| ({i}, {j}) | {cm:.3e} | {rm:.3e} | {cv:.3e} | {rv:.3e} | {pcm} / {pcv} | {prm} / {prv} |"
            );
        }
        let _ = writeln!(m);
    }
}

/// Every case's figures.
fn md_all_cases(m: &mut String, cmp: &Comparison) {
    let _ = writeln!(m, "## All cases\n");
    let _ = writeln!(m, "| case | controller | energy (J) | nominal (J) | CIF | EE error at end (m) | EE max after settle (m) | Σ total variation | Σ sign changes u | on-off switches | impulse (N·s) | success | diverged | step p50 / p99 (µs) |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for c in &cmp.cases {
        for (name, s) in [("CSMC", &c.csmc), ("RSMC", &c.rsmc)] {
            let step = s.control_step_us.map(|p| format!("{:.1} / {:.1}", p.p50, p.p99)).unwrap_or_else(|| "—".into());
            let _ = writeln!(
                m,
                "| {} | {} | {:.4} | {:.4} | {} | {} | {} | {:.1} | {} | {} | {:.3} | {} | {} | {} |",
                c.name,
                name,
                s.energy_j,
                s.nominal_energy_j,
                cif_cell(s),
                fmt_list(&s.ee_error_final_m),
                fmt_list(&s.ee_error_max_after_settle_m),
                s.total_variation.iter().sum::<f64>(),
                s.sign_changes_u.iter().sum::<u64>(),
                s.onoff_switches.iter().sum::<u64>(),
                s.thruster_impulse_ns,
                s.success,
                s.diverged,
                step
            );
        }
    }
}

/// The identified gains against the truth's.
fn md_gain_errors(m: &mut String, cmp: &Comparison) {
    let _ = writeln!(m, "\n## Identified vs true input gains\n");
    let _ = writeln!(m, "Each output's identified one-step gain on its dominant input against the truth's at the same state, second half of the mission (relative error); `within D` is the fraction of samples inside the law's declared uncertainty `control.d_diag`.\n");
    let _ = writeln!(m, "| case | controller | median | p95 | within D | worst output median |");
    let _ = writeln!(m, "|---|---|---|---|---|---|");
    for c in &cmp.cases {
        for s in c.all() {
            if let Some(g) = &s.gain_error {
                let worst = g.per_output_median.iter().copied().fold(0.0f64, f64::max);
                let _ = writeln!(
                    m,
                    "| {} | {} | {:.3} | {:.3} | {:.2} | {:.3} |",
                    c.name,
                    s.controller.to_uppercase(),
                    g.median,
                    g.p95,
                    g.within_d,
                    worst
                );
            }
        }
    }
}

/// The chattering-free baselines, when run.
fn md_baselines(m: &mut String, cmp: &Comparison) {
    if cmp.cases.iter().any(|c| !c.baselines.is_empty()) {
        let _ = writeln!(m, "\n## Against the chattering-free baselines\n");
        let _ = writeln!(m, "Same mission, sensors, actuators, flight model and λ for all; see docs/design/baselines.md for each law and its tuning.\n");
        let _ = writeln!(m, "| case | controller | energy (J) | CIF | tracking RMS, worst output | tracking max, worst output | EE error at end (m) | Σ total variation | Σ sign changes u | on-off switches | success | step p50 (µs) |");
        let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for c in &cmp.cases {
            for s in c.all() {
                let worst = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                let step = s.control_step_us.map(|p| format!("{:.1}", p.p50)).unwrap_or_else(|| "—".into());
                let _ = writeln!(
                    m,
                    "| {} | {} | {:.4} | {} | {:.2e} | {:.2e} | {} | {:.1} | {} | {} | {} | {} |",
                    c.name,
                    s.controller.to_uppercase(),
                    s.energy_j,
                    cif_cell(s),
                    worst(&s.tracking_rms),
                    worst(&s.tracking_max),
                    fmt_list(&s.ee_error_final_m),
                    s.total_variation.iter().sum::<f64>(),
                    s.sign_changes_u.iter().sum::<u64>(),
                    s.onoff_switches.iter().sum::<u64>(),
                    s.success,
                    step
                );
            }
        }
    }
}

/// Tracking RMS per output, the figures and the shared gains.
fn md_tracking_and_gains(m: &mut String, cmp: &Comparison) {
    let _ = writeln!(m, "\n## Tracking RMS per output (output units: m, rad)\n");
    let n = cmp.cases.first().map_or(0, |c| c.rsmc.tracking_rms.len());
    let _ = writeln!(m, "| case | controller | outputs 1-{n} |");
    let _ = writeln!(m, "|---|---|---|");
    for c in &cmp.cases {
        for (name, s) in [("CSMC", &c.csmc), ("RSMC", &c.rsmc)] {
            let _ = writeln!(m, "| {} | {} | {} |", c.name, name, fmt_list(&s.tracking_rms));
        }
    }
    for (case, figs) in &cmp.figures {
        let _ = writeln!(m, "\n## Figures — {case}\n");
        for f in figs {
            let _ = writeln!(m, "![{} — {case}]({})\n", f.caption, f.file);
        }
    }
    let g = &cmp.cases[0].rsmc.gains;
    let _ = writeln!(
        m,
        "\n## Gains (shared)\n\nλ = {:?}\n\nη0 = {:?}\n\ns*_act = {:?}\n\nF floor = {:?}, D_ii = {}, D_ij = {}, ERP {}",
        g.lambda, g.eta0, g.s_act, g.f_bound, g.d_diag, g.d_offdiag, g.erp
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_diverged_runs_cif_is_marked_partial() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let cfg = LaunchConfig::load(&root.join("launch.toml"), &["mission.duration_s=1".to_string()]).unwrap();
        let s = run(&cfg, root, SimOptions { timing: false, timeseries_every: 0, progress: false }).unwrap().summary;
        assert!(!s.diverged);
        assert_eq!(cif_cell(&s), format!("{:.3}", s.cif));
        let d = Summary { diverged: true, duration_s: 23.44, ..s };
        assert_eq!(cif_cell(&d), format!("{:.3} (diverged at 23.4 s: partial)", d.cif));
    }
}
