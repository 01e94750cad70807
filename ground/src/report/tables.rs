//! The markdown tables of a report (Table 2 style; Table 1 when the
//! recordings' summaries hold estimator statistics), read from each
//! recording's summary as [`Summary`].

use crate::recording::Recording;
use msgs::summary::Summary;
use std::fmt::Write as _;

/// The mission summary a recording carries (`sffr sim --record`,
/// `sffr compare`); None in a recording of separate processes.
fn summary(r: &Recording) -> Option<Summary> {
    serde_json::from_str(r.meta("summary", "json")?).ok()
}

/// Markdown tables of the runs (Table 2 style; Table 1 when summaries
/// with estimator statistics are in the recordings).
pub fn tables(runs: &[&Recording]) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "| run | scenario | base actuators | energy (J) | nominal (J) | CIF | EE error at end (m) | commands | telemetry | events |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let s = summary(r);
        let last = r.telemetry.last();
        let energy = s.as_ref().map(|s| s.energy_j).or(last.map(|t| t.energy_j));
        let nominal = s.as_ref().map(|s| s.nominal_energy_j);
        let cif = s.as_ref().map(|s| s.cif).or(last.map(|t| t.cif));
        let ee = last
            .map(|t| t.ee_error_m.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>().join(" / "))
            .unwrap_or_default();
        let f = |x: Option<f64>, p: usize| x.map(|v| format!("{v:.p$}")).unwrap_or_else(|| "–".into());
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.label(),
            r.meta("sffr", "scenario").unwrap_or("?"),
            r.meta("sffr", "base_actuators").unwrap_or("?"),
            f(energy, 4),
            f(nominal, 4),
            f(cif, 3),
            ee,
            r.command.len(),
            r.telemetry.len(),
            r.events.len()
        );
    }
    let with_stats: Vec<(String, Summary)> = runs
        .iter()
        .filter_map(|r| summary(r).map(|s| (r.label(), s)))
        .filter(|(_, s)| !s.estimator_error.is_empty())
        .collect();
    if !with_stats.is_empty() {
        let _ = writeln!(m, "\nOne-step prediction errors of the RPEM direct model (Table 1 statistics):\n");
        let _ = writeln!(m, "| run | output i | input j | mean | variance |");
        let _ = writeln!(m, "|---|---|---|---|---|");
        for (label, s) in &with_stats {
            for e in &s.estimator_error {
                let _ = writeln!(m, "| {label} | {} | {} | {:.3e} | {:.3e} |", e.output, e.input, e.mean, e.variance);
            }
        }
    }
    m
}
