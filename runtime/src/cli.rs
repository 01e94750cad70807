//! Options every process takes, and their loading.

use crate::exit::ExitError;
use crate::logging::LogFormat;
use msgs::LaunchConfig;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Clone, Debug)]
pub struct ConfigArgs {
    /// Mission file.
    #[arg(long, default_value = "launch.toml")]
    pub config: PathBuf,
    /// Apply the mission file's `[profiles.NAME]` (before any --set), e.g.
    /// `noise-free` or `realistic-sensors`.
    #[arg(long = "profile", value_name = "NAME")]
    pub profile: Vec<String>,
    /// Override a mission-file value by dotted path, e.g. mission.controller=csmc.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Service-name instance (overrides mission.instance): `sffr/<instance>/<topic>`.
    #[arg(long)]
    pub instance: Option<String>,
}

#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct LogArgs {
    /// Log lines on stderr as text or one JSON object a line (filter: RUST_LOG).
    #[arg(long, value_enum, default_value_t = LogFormat::Text, global = true)]
    pub log_format: LogFormat,
}

impl ConfigArgs {
    /// The overrides: the profiles (as `profile=NAME`), the `--set`s, `--instance`.
    pub fn overrides(&self) -> Vec<String> {
        let mut set: Vec<String> = self.profile.iter().map(|p| format!("profile={p}")).collect();
        set.extend(self.set.iter().cloned());
        if let Some(i) = &self.instance {
            set.push(format!("mission.instance={i}"));
        }
        set
    }

    /// The mission and the directory its relative paths start from.
    pub fn load(&self) -> Result<(LaunchConfig, PathBuf), String> {
        let cfg = LaunchConfig::load(&self.config, &self.overrides()).map_err(|e| e.to_string())?;
        let dir = self.config.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok((cfg, dir))
    }

    /// The same options for a child process.
    pub fn apply(&self, c: &mut std::process::Command) {
        c.arg("--config").arg(&self.config);
        for p in &self.profile {
            c.arg("--profile").arg(p);
        }
        for s in &self.set {
            c.arg("--set").arg(s);
        }
        if let Some(i) = &self.instance {
            c.arg("--instance").arg(i);
        }
    }
}

/// Write `text` to `dir/name`, creating `dir`.
pub fn write_file(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let p = dir.join(name);
    std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))
}

/// A process's `main` around `run`: logging set up first and flushed at
/// the end; a failure is one line `NAME: error: …` on stderr (whatever
/// `RUST_LOG` says) and its exit code ([`crate::exit`]).
pub fn main_with<E: ExitError>(
    name: &str,
    format: LogFormat,
    run: impl FnOnce() -> Result<(), E>,
) -> std::process::ExitCode {
    let guard = crate::logging::init(format);
    let result = run();
    drop(guard);
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e}");
            std::process::ExitCode::from(e.exit().code())
        }
    }
}
