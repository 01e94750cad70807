//! `sffr launch`: the mission as three supervised processes.

use crate::common::{bad, load, Error};
use runtime::ConfigArgs;
use std::path::Path;

/// `sffr launch`: exit 0 done, 2 bad mission file, 3 aborted (summary.json says why), 1 failed.
pub(crate) fn launch(config: &ConfigArgs, out: &Path, record: Option<&Path>) -> Result<(), Error> {
    // Validate here once, so a bad file is one error with exit code 2.
    let (cfg, dir) = load(config)?;
    // The robot it names, so that a bad one is bad input too.
    reference::robot::flight_model(&cfg, &dir).map_err(bad)?;
    if cfg.runtime.mode == msgs::config::TimingMode::Realtime {
        let host = sffr::doctor::examine(Path::new("/"), &sffr::doctor::probe());
        match host.verdict {
            sffr::doctor::Verdict::Warn => tracing::warn!(verdict = %host.one_line(), "real-time readiness"),
            _ => tracing::info!(verdict = %host.one_line(), "real-time readiness"),
        }
    }
    let s = sffr::launch::launch(config, out, &cfg, record).map_err(Error::Failed)?;
    sffr::summary::print_summary(&s);
    println!("wrote {}/summary.json", out.display());
    match &s.aborted {
        Some(why) => Err(Error::Aborted(why.clone())),
        None => Ok(()),
    }
}
