//! `sffr summary`: the halves of separately started processes joined.

use crate::common::{load, Error};
use runtime::ConfigArgs;
use std::path::Path;

/// `sffr summary`: the halves of separately started processes joined.
pub(crate) fn summary(config: &ConfigArgs, dir: &Path) -> Result<(), Error> {
    let (cfg, _) = load(config)?;
    let s = sffr::summary::assemble_dir(&cfg, dir, std::time::Duration::ZERO).map_err(Error::BadInput)?;
    sffr::summary::print_summary(&s);
    println!("wrote {}/summary.json", dir.display());
    Ok(())
}
