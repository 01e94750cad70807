//! The paper's figures (Figs. 5-10, 13, 16) from recordings, each a
//! function of the runs of one case, drawn side by side or on
//! one axis.

use crate::plot::{figure, side_by_side, Figure, Panel, ReportError, Series};
use crate::recording::Recording;
use msgs::messages::Phase;
use msgs::N_BASE;
use reference::layout::OutputLabels;
use std::path::Path;

/// The metadata record of identified / true gains an in-process run
/// writes (`sffr sim --record`, `sffr compare`).
pub const TRUTH_GAINS: &str = "truth_gains";

/// Identified over true gain per output, sampled over the mission.
#[derive(serde::Deserialize)]
struct TruthGains {
    time_s: Vec<f64>,
    ratio: Vec<Vec<f64>>,
}

impl TruthGains {
    fn of(r: &Recording) -> Option<Self> {
        serde_json::from_str(r.metadata.get(TRUTH_GAINS)?.get("json")?).ok()
    }
}

fn tel_series(
    r: &Recording,
    idx: impl IntoIterator<Item = usize>,
    names: &[String],
    f: impl Fn(&msgs::messages::Telemetry, usize) -> f64,
) -> Vec<Series> {
    idx.into_iter()
        .map(|i| Series {
            name: names[i].clone(),
            points: r.telemetry.iter().map(|t| (t.header.sim_time_s, f(t, i))).collect(),
        })
        .collect()
}

/// The outputs' names, units and panels, as the running mission told the
/// recorder (its `mission` record), else as the recorder's mission file
/// stated them; every run's telemetry and commands of as many entries.
fn output_labels(first: &Recording, runs: &[&Recording]) -> Result<OutputLabels, ReportError> {
    let of = |record: &str| first.meta(record, "outputs").and_then(|j| serde_json::from_str::<OutputLabels>(j).ok());
    let labels = of("mission").or_else(|| of("sffr")).ok_or(ReportError::NoOutputs)?;
    let names = labels.names.len();
    for r in runs {
        let tel = r.telemetry.iter().map(|t| t.outputs.len()).find(|&n| n != names);
        let cmd = r.command.iter().map(|c| c.command.len()).find(|&n| n != names);
        if let Some((topic, found)) = tel.map(|n| ("telemetry", n)).or(cmd.map(|n| ("commands", n))) {
            return Err(ReportError::Shape { topic, found, names });
        }
    }
    Ok(labels)
}

fn is_sine(r: &Recording) -> bool {
    r.telemetry.first().is_some_and(|t| t.phase == Phase::Track.code())
}

fn is_onoff(r: &Recording) -> bool {
    r.meta("sffr", "base_actuators") == Some("onoff")
}

fn uses_rpem(r: &Recording) -> bool {
    r.telemetry.first().is_some_and(|t| t.estimator == msgs::config::EstimatorKind::Rpem.code())
}

/// The caption line of a run's figures: case, estimator, sensors, seed
/// and the laws in panel order, from the recording's metadata.
fn case_line(first: &Recording, runs: &[&Recording]) -> String {
    let m = |k: &str| first.meta("sffr", k).unwrap_or("?").to_string();
    let laws: Vec<String> = runs.iter().map(|r| r.label()).collect();
    let sensors = first.meta("sffr", "sensors").map(|s| format!("sensors {s}")).unwrap_or_default();
    format!(
        "{}/{}, estimator {}, seed {}; {} | {sensors}",
        m("scenario"),
        m("base_actuators"),
        m("estimator"),
        m("seed"),
        laws.join(", ")
    )
}

fn end_time(r: &Recording) -> f64 {
    r.telemetry.last().map(|t| t.header.sim_time_s).unwrap_or(1.0)
}

/// What every figure of a report shares.
struct Figures<'a> {
    runs: &'a [&'a Recording],
    /// The first run with telemetry: its case and output names.
    first: &'a Recording,
    dir: &'a Path,
    prefix: &'a str,
    outputs: OutputLabels,
    case: String,
}

impl Figures<'_> {
    fn name(&self, s: &str) -> String {
        format!("{}{s}", self.prefix)
    }
}

/// Every figure the recordings support, into `dir`; `prefix` starts each
/// file name.
pub fn figures(runs: &[&Recording], dir: &Path, prefix: &str) -> Result<Vec<Figure>, ReportError> {
    let Some(first) = runs.iter().find(|r| !r.telemetry.is_empty()) else { return Err(ReportError::Empty) };
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let c = Figures { runs, first, dir, prefix, outputs: output_labels(first, runs)?, case: case_line(first, runs) };
    let mut out = vec![fig05_desired(&c)?, fig06_sliding(&c)?];
    out.extend(fig07_08_commands(&c)?);
    out.extend(fig09_rpem(&c)?);
    out.extend(fig10_ee_error(&c)?);
    out.push(fig13_energy(&c)?);
    out.extend(fig16_onoff(&c)?);
    Ok(out)
}

/// Fig. 5: desired trajectories.
fn fig05_desired(c: &Figures) -> Result<Figure, ReportError> {
    let panels: Vec<(Panel, Vec<Series>)> = c
        .outputs
        .panels
        .iter()
        .map(|(a, b, label)| {
            (
                Panel { x_label: "time (s)", title: label, y_label: label, x_range: None, log_y: false },
                tel_series(c.first, *a..*b, &c.outputs.names, |t, i| t.desired[i]),
            )
        })
        .collect();
    figure(
        c.dir,
        &c.name("fig05_desired.png"),
        "Desired trajectories of the outputs (Fig. 5)",
        &c.case,
        (1600, 1000),
        (2, 2),
        &panels,
    )
}

/// Fig. 6: sliding distances, whole mission and a magnified window.
fn fig06_sliding(c: &Figures) -> Result<Figure, ReportError> {
    let t_end = end_time(c.first);
    let w0 = (t_end * 0.5).max(0.0);
    let window = (w0, w0 + (t_end * 0.01).clamp(0.2, 2.0));
    // One y scale per unit: the angle outputs' s in rad/s, the position
    // outputs' in m/s, each whole and magnified.
    let units = &c.outputs.units;
    let (angles, positions): (Vec<usize>, Vec<usize>) = (0..units.len()).partition(|&i| units[i] == "rad");
    let groups = [(&angles, "angle outputs", "s (rad/s)"), (&positions, "position outputs", "s (m/s)")];
    let titles: Vec<[String; 4]> = c
        .runs
        .iter()
        .map(|r| {
            groups.map(|(_, g, _)| {
                [
                    format!("{}: s(t), {g}", r.label()),
                    format!("{}: s(t), {g}, {:.1}-{:.1} s", r.label(), window.0, window.1),
                ]
            })
        })
        .map(|[[a, b], [c, d]]| [a, b, c, d])
        .collect();
    let mut panels = Vec::new();
    for (r, t) in c.runs.iter().zip(&titles) {
        for (k, (idx, _, unit)) in groups.iter().enumerate() {
            panels.push((
                Panel { x_label: "time (s)", title: &t[2 * k], y_label: unit, x_range: None, log_y: false },
                tel_series(r, idx.iter().copied(), &c.outputs.names, |t, i| t.s[i]),
            ));
            panels.push((
                Panel { x_label: "time (s)", title: &t[2 * k + 1], y_label: unit, x_range: Some(window), log_y: false },
                tel_series(r, idx.iter().copied(), &c.outputs.names, |t, i| t.s[i]),
            ));
        }
    }
    figure(
        c.dir,
        &c.name("fig06_sliding.png"),
        "Sliding distances, whole mission and magnified (Fig. 6)",
        &c.case,
        (1600, 840 * c.runs.len() as u32),
        (2 * c.runs.len(), 2),
        &panels,
    )
}

/// Figs. 7-8 / 11-12: base moments and joint torques, side by side.
fn fig07_08_commands(c: &Figures) -> Result<Vec<Figure>, ReportError> {
    let mut out = Vec::new();
    let cmd = |r: &Recording, idx: std::ops::Range<usize>, labels: &[&str]| -> Vec<Series> {
        idx.enumerate()
            .map(|(k, i)| Series {
                name: labels[k].to_string(),
                points: r.command.iter().map(|c| (c.header.sim_time_s, c.command[i])).collect(),
            })
            .collect()
    };
    let titles: Vec<String> = c.runs.iter().map(|r| format!("{}: base moments", r.label())).collect();
    let panels: Vec<(Panel, Vec<Series>)> = c
        .runs
        .iter()
        .zip(&titles)
        .map(|(r, t)| {
            (
                Panel { x_label: "time (s)", title: t, y_label: "moment (N·m)", x_range: None, log_y: false },
                cmd(r, 3..6, &["Mx", "My", "Mz"]),
            )
        })
        .collect();
    let (rows, cols) = side_by_side(c.runs.len());
    out.push(figure(
        c.dir,
        &c.name("fig07_base_moments.png"),
        "Commanded base moments (Figs. 7, 11)",
        &c.case,
        (800 * cols as u32, 600 * rows as u32),
        (rows, cols),
        &panels,
    )?);
    let titles: Vec<String> = c.runs.iter().map(|r| format!("{}: joint torques", r.label())).collect();
    let dof = c.outputs.names.len();
    let joints: Vec<String> = (1..=dof.saturating_sub(N_BASE)).map(|j| format!("τ{j}")).collect();
    let joints: Vec<&str> = joints.iter().map(String::as_str).collect();
    let panels: Vec<(Panel, Vec<Series>)> = c
        .runs
        .iter()
        .zip(&titles)
        .map(|(r, t)| {
            (
                Panel { x_label: "time (s)", title: t, y_label: "torque (N·m)", x_range: None, log_y: false },
                cmd(r, N_BASE..dof, &joints),
            )
        })
        .collect();
    out.push(figure(
        c.dir,
        &c.name("fig08_joint_torques.png"),
        "Commanded joint torques (Figs. 8, 12)",
        &c.case,
        (800 * cols as u32, 600 * rows as u32),
        (rows, cols),
        &panels,
    )?);

    Ok(out)
}

/// Figs. 9, 17-19: RPEM parameter histories. The gain panel shows each
/// output's identified gain on its dominant input over the true one when
/// the recording has the truth (in-process runs), else over its prior.
fn fig09_rpem(c: &Figures) -> Result<Option<Figure>, ReportError> {
    let rpem: Vec<&&Recording> = c.runs.iter().filter(|r| uses_rpem(r)).collect();
    if rpem.is_empty() {
        return Ok(None);
    }
    {
        let dof = c.outputs.names.len();
        let truth: Vec<Option<TruthGains>> = rpem.iter().map(|r| TruthGains::of(r)).collect();
        let titles: Vec<(String, String)> = rpem
            .iter()
            .zip(&truth)
            .map(|(r, t)| {
                let b = if t.is_some() {
                    "identified / true gain per output (dominant input)"
                } else {
                    "identified gain / its prior per output (dominant input)"
                };
                (format!("{}: a₁ per output (model on Δs)", r.label()), format!("{}: {b}", r.label()))
            })
            .collect();
        let mut panels = Vec::new();
        for ((r, (ta, tb)), t) in rpem.iter().zip(&titles).zip(&truth) {
            panels.push((
                Panel { x_label: "time (s)", title: ta, y_label: "a₁ (-)", x_range: None, log_y: false },
                tel_series(r, 0..dof, &c.outputs.names, |t, i| t.rpem_a1[i]),
            ));
            let series = match t {
                Some(g) => (0..dof)
                    .map(|i| Series {
                        name: c.outputs.names[i].clone(),
                        points: g.time_s.iter().zip(&g.ratio).filter_map(|(t, r)| Some((*t, *r.get(i)?))).collect(),
                    })
                    .collect(),
                None => {
                    let b00: Vec<f64> = (0..dof)
                        .map(|i| r.telemetry.first().map(|t| t.rpem_b0[i]).filter(|b| b.abs() > 0.0).unwrap_or(1.0))
                        .collect();
                    tel_series(r, 0..dof, &c.outputs.names, |t, i| t.rpem_b0[i] / b00[i])
                }
            };
            let y_label = if t.is_some() { "b̂ / b_true (1 = the truth)" } else { "b̂ / b̂(0)" };
            panels.push((Panel { x_label: "time (s)", title: tb, y_label, x_range: None, log_y: false }, series));
        }
        let m = rpem.len();
        figure(
            c.dir,
            &c.name("fig09_rpem_parameters.png"),
            "RPEM parameter estimates (Figs. 9, 17-19)",
            &c.case,
            (1600, 500 * m as u32),
            (m, 2),
            &panels,
        )
        .map(Some)
    }
}

/// Figs. 10, 15: end-effector errors (capture), log scale.
fn fig10_ee_error(c: &Figures) -> Result<Option<Figure>, ReportError> {
    if is_sine(c.first) {
        return Ok(None);
    }
    {
        let mut series = Vec::new();
        for r in c.runs {
            let end_effectors = r.telemetry.first().map_or(0, |t| t.ee_error_m.len());
            for arm in 0..end_effectors {
                series.push(Series {
                    name: format!("{} EE{}", r.label(), arm + 1),
                    points: r
                        .telemetry
                        .iter()
                        .filter_map(|t| t.ee_error_m.get(arm).filter(|&&e| e > 0.0).map(|&e| (t.header.sim_time_s, e)))
                        .collect(),
                });
            }
        }
        let p = Panel {
            x_label: "time (s)",
            title: "end-effector distance to its grasp point",
            y_label: "distance (m)",
            x_range: None,
            log_y: true,
        };
        figure(
            c.dir,
            &c.name("fig10_ee_error.png"),
            "End-effector tracking errors (Figs. 10, 15)",
            &c.case,
            (1400, 700),
            (1, 1),
            &[(p, series)],
        )
        .map(Some)
    }
}

/// Fig. 13: energy over time.
fn fig13_energy(c: &Figures) -> Result<Figure, ReportError> {
    let series: Vec<Series> = c
        .runs
        .iter()
        .map(|r| Series {
            name: r.label(),
            points: r.telemetry.iter().map(|t| (t.header.sim_time_s, t.energy_j)).collect(),
        })
        .collect();
    let p = Panel { x_label: "time (s)", title: "energy consumed", y_label: "energy (J)", x_range: None, log_y: false };
    figure(
        c.dir,
        &c.name("fig13_energy.png"),
        "Energy consumed over time (Fig. 13)",
        &c.case,
        (1400, 700),
        (1, 1),
        &[(p, series)],
    )
}

/// Fig. 16: on-off base thrust really applied.
fn fig16_onoff(c: &Figures) -> Result<Option<Figure>, ReportError> {
    let onoff: Vec<&&Recording> = c.runs.iter().filter(|r| is_onoff(r)).collect();
    if onoff.is_empty() {
        return Ok(None);
    }
    {
        let titles: Vec<String> = onoff.iter().map(|r| format!("{}: applied base force", r.label())).collect();
        let panels: Vec<(Panel, Vec<Series>)> = onoff
            .iter()
            .zip(&titles)
            .map(|(r, t)| {
                let s = (0..3)
                    .map(|i| Series {
                        name: ["Fx", "Fy", "Fz"][i].into(),
                        points: r.sensor.iter().map(|f| (f.header.sim_time_s, f.measurement.applied[i])).collect(),
                    })
                    .collect();
                (Panel { x_label: "time (s)", title: t, y_label: "force (N)", x_range: None, log_y: false }, s)
            })
            .collect();
        let (rows, cols) = side_by_side(onoff.len());
        figure(
            c.dir,
            &c.name("fig16_onoff_base.png"),
            "On-off base thrusters, applied force (Fig. 16)",
            &c.case,
            (800 * cols as u32, 600 * rows as u32),
            (rows, cols),
            &panels,
        )
        .map(Some)
    }
}
