//! The fronts: which points another dominates, whether one law's front
//! covers another's, and the axes they are drawn on.

use super::*;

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

/// The laws of a panel, in the order their settings ran (grouped by law).
pub(super) fn laws_of<'a>(panel: &[&'a Point]) -> Vec<&'a str> {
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
