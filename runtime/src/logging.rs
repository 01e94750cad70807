//! Structured logs for every process: `tracing` to stderr through a
//! non-blocking writer (a slow terminal or pipe never stalls a real-time
//! loop: lines are dropped instead), filtered by `RUST_LOG` (default
//! `info`, Zenoh at `warn`), as text or one JSON object a line; iceoryx2's
//! own log goes the same way.

use std::sync::OnceLock;
use tracing_subscriber::prelude::*;
use tracing_subscriber::EnvFilter;

/// How log lines are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object a line (machine-readable).
    Json,
}

/// The filter when `RUST_LOG` is unset.
pub const DEFAULT_FILTER: &str = "info,zenoh=warn,zenoh_transport=warn,zenoh_link_tcp=warn";

/// Flushes the log writer when dropped: hold it for the process's life.
#[must_use]
pub struct LogGuard(#[allow(dead_code)] Option<tracing_appender::non_blocking::WorkerGuard>);

/// Install the subscriber (once per process; later calls return an empty guard).
pub fn init(format: LogFormat) -> LogGuard {
    static ONCE: OnceLock<()> = OnceLock::new();
    if ONCE.set(()).is_err() {
        return LogGuard(None);
    }
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_FILTER));
    let (writer, guard) =
        tracing_appender::non_blocking::NonBlockingBuilder::default().lossy(true).finish(std::io::stderr());
    let layer = tracing_subscriber::fmt::layer().with_writer(writer).with_target(true);
    let ok = match format {
        LogFormat::Text => tracing_subscriber::registry()
            .with(filter)
            .with(layer.with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr())))
            .try_init(),
        LogFormat::Json => {
            tracing_subscriber::registry().with(filter).with(layer.json().flatten_event(true)).try_init()
        }
    };
    if ok.is_err() {
        return LogGuard(None);
    }
    route_iceoryx2();
    LogGuard(Some(guard))
}

/// Forwards iceoryx2's log records to `tracing` (target `iceoryx2`).
struct Iceoryx2ToTracing;

impl iceoryx2_log::Log for Iceoryx2ToTracing {
    fn log(&self, level: iceoryx2::prelude::LogLevel, origin: std::fmt::Arguments, message: std::fmt::Arguments) {
        use iceoryx2::prelude::LogLevel as L;
        match level {
            L::Trace => tracing::trace!(target: "iceoryx2", origin = %origin, "{message}"),
            L::Debug => tracing::debug!(target: "iceoryx2", origin = %origin, "{message}"),
            L::Info => tracing::info!(target: "iceoryx2", origin = %origin, "{message}"),
            L::Warn => tracing::warn!(target: "iceoryx2", origin = %origin, "{message}"),
            L::Error | L::Fatal => tracing::error!(target: "iceoryx2", origin = %origin, "{message}"),
        }
    }
}

fn route_iceoryx2() {
    static LOGGER: Iceoryx2ToTracing = Iceoryx2ToTracing;
    iceoryx2::prelude::set_logger(&LOGGER);
    // iceoryx2 filters before calling the logger: below debug only its
    // errors pass (its warning that no config file was found, so defaults
    // are used, is what we want and not worth a line in every process).
    use iceoryx2::prelude::LogLevel as L;
    let level = if tracing::enabled!(target: "iceoryx2", tracing::Level::TRACE) {
        L::Trace
    } else if tracing::enabled!(target: "iceoryx2", tracing::Level::DEBUG) {
        L::Debug
    } else {
        L::Error
    };
    iceoryx2::prelude::set_log_level(level);
}
