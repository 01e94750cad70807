//! The page and the figures of a sweep's fronts.

use super::*;

pub(super) fn fmt(x: f64) -> String {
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
pub(super) fn verdict_row(m: &mut String, p: &Pareto, case: &str, cond: Condition) {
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
pub(super) fn law_fronts(m: &mut String, p: &Pareto, case: &str, cond: Condition) {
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
