//! Reports from recordings: the paper's figures as PNG ([`mod@figures`]) and
//! its tables as markdown ([`mod@tables`]). `ground report run.mcap …` and
//! `sffr compare` both call [`write_report`]; several recordings of the
//! same case (CSMC and RSMC, …) are drawn side by side or on one axis.

pub mod figures;
pub mod tables;

pub use figures::{figures, TRUTH_GAINS};
pub use tables::tables;

use crate::plot::{Figure, ReportError};
use crate::recording::Recording;
use std::fmt::Write as _;
use std::path::Path;

/// Figures plus `report.md` into `dir`; returns the figures.
pub fn write_report(runs: &[&Recording], dir: &Path, title: &str) -> Result<Vec<Figure>, ReportError> {
    let figs = figures(runs, dir, "")?;
    let mut md = format!("# {title}\n\n");
    md.push_str(&tables(runs));
    md.push('\n');
    for f in &figs {
        let _ = writeln!(md, "## {}\n\n![{}]({})\n", f.caption, f.caption, f.file);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|source| ReportError::Io { path, source })?;
    Ok(figs)
}
