//! `sffr compare`: CSMC against RSMC (and the baselines) on the paper's cases.

use crate::common::{json, load, write, Error};
use msgs::config::ControllerKind;
use runtime::ConfigArgs;
use std::path::Path;

/// `sffr compare`.
pub(crate) fn compare(
    config: &ConfigArgs,
    out: &Path,
    timing: bool,
    figures: bool,
    baselines: bool,
    also: &[ControllerKind],
) -> Result<(), Error> {
    let (cfg, dir) = load(config)?;
    let opts = sffr::sim::SimOptions { timing, timeseries_every: 0, progress: false };
    let mut extra: Vec<ControllerKind> = if baselines { sffr::compare::BASELINES.to_vec() } else { Vec::new() };
    extra.extend_from_slice(also);
    let cmp = sffr::compare::compare(&cfg, &dir, opts, figures.then_some(out), &extra)?;
    let md = sffr::compare::markdown(&cmp);
    write(out, "compare.md", &md)?;
    write(out, "compare.json", &json(&cmp)?)?;
    println!("{md}");
    println!("wrote {}/compare.md and compare.json", out.display());
    Ok(())
}
