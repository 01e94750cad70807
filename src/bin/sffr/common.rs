//! What every subcommand shares: the error (and its exit code), the
//! mission file loaded with every law's gains checked, writing results.

use msgs::LaunchConfig;
use runtime::ConfigArgs;
use runtime::{Exit, ExitError};
use std::path::{Path, PathBuf};

/// Why `sffr` stopped early ([`runtime::exit`] has the codes).
#[derive(Debug, thiserror::Error)]
pub(crate) enum Error {
    /// The mission file, an option, an input file.
    #[error("{0}")]
    BadInput(String),
    #[error("{0}")]
    Failed(String),
    /// The mission ended early but cleanly, its summary saying why.
    #[error("mission aborted: {0}")]
    Aborted(String),
    #[error(transparent)]
    Sim(#[from] sffr::sim::SimError),
}

impl ExitError for Error {
    fn exit(&self) -> Exit {
        match self {
            Error::BadInput(_) => Exit::BadInput,
            Error::Failed(_) => Exit::Failed,
            Error::Aborted(_) => Exit::Aborted,
            Error::Sim(e) => e.exit(),
        }
    }
}

pub(crate) fn bad(e: impl std::fmt::Display) -> Error {
    Error::BadInput(e.to_string())
}

pub(crate) fn failed(e: impl std::fmt::Display) -> Error {
    Error::Failed(e.to_string())
}

/// The mission file with its lists checked against its robot, then
/// every law's gains given.
pub(crate) fn load(args: &ConfigArgs) -> Result<(LaunchConfig, PathBuf), Error> {
    let (cfg, dir) = args.load().map_err(Error::BadInput)?;
    reference::robot::described(&cfg, &dir).map_err(bad)?;
    flight::laws::check(&cfg).map_err(bad)?;
    Ok((cfg, dir))
}

/// `text` to `dir/name`.
pub(crate) fn write(dir: &Path, name: &str, text: &str) -> Result<(), Error> {
    runtime::cli::write_file(dir, name, text).map_err(Error::Failed)
}

/// `value` as pretty JSON with a final newline.
pub(crate) fn json(value: &impl serde::Serialize) -> Result<String, Error> {
    Ok(serde_json::to_string_pretty(value).map_err(failed)? + "\n")
}

/// A progress bar of `total` steps that a campaign's workers advance.
pub(crate) fn progress(total: usize, name: &str) -> std::sync::Mutex<ground::progress::Progress> {
    std::sync::Mutex::new(ground::progress::Progress::new(total as u64, name))
}
