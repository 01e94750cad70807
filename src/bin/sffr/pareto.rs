//! `sffr pareto`: each law's knob swept; the fronts.

use crate::common::{bad, failed, json, progress, write, Error};
use msgs::config::ControllerKind;
use runtime::ConfigArgs;
use std::path::Path;

pub(crate) fn pareto_grid(points: usize, noise_band: f64) -> Result<sffr::pareto::Grid, Error> {
    if points == 0 {
        return Err(bad("--points must be at least 1"));
    }
    if !(noise_band.is_finite() && noise_band >= 0.0) {
        return Err(Error::BadInput(format!("--noise-band must be ≥ 0, got {noise_band}")));
    }
    Ok(sffr::pareto::Grid { noise_band_sigmas: noise_band, ..sffr::pareto::Grid::new(points) })
}

/// `sffr pareto`.
pub(crate) fn pareto(
    config: &ConfigArgs,
    out: &Path,
    grid: &sffr::pareto::Grid,
    cases: &[&'static str],
    conds: &[sffr::pareto::Condition],
    kinds: &[ControllerKind],
    no_figures: bool,
) -> Result<(), Error> {
    use sffr::pareto::ParetoError;
    let file = msgs::config::MissionFile::read(&config.config).map_err(bad)?;
    let set = config.overrides();
    let cfg = file.load(&set).map_err(bad)?;
    flight::laws::check(&cfg).map_err(bad)?;
    let t0 = std::time::Instant::now();
    let per_case = sffr::pareto::settings(&cfg, grid, kinds).map_err(bad)?.len();
    let progress = progress(per_case * cases.len() * conds.len(), "sffr pareto");
    let mut p = sffr::pareto::pareto(&file, &set, cases, conds, kinds, grid, || {
        if let Ok(mut p) = progress.lock() {
            p.inc(1)
        }
    })
    .map_err(|e| match e {
        ParetoError::Config(_) | ParetoError::Law { .. } => bad(e),
        e => failed(e),
    })?;
    if let Ok(p) = progress.into_inner() {
        p.finish();
    }
    if !no_figures {
        p.figures = sffr::pareto::plots(&p, out).map_err(failed)?;
    }
    write(out, "pareto.json", &json(&p)?)?;
    let md = sffr::pareto::markdown(&p);
    write(out, "pareto.md", &md)?;
    println!("{md}");
    println!(
        "wrote {}/pareto.json and pareto.md ({} runs) in {:.1} s",
        out.display(),
        p.points.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
