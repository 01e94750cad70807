//! What stops a process's runtime (bus, clock, protocol), typed; its row of
//! the exit-code table ([`crate::exit`]) follows from it.

use crate::bus::BusError;
use crate::exit::{Exit, ExitError};

#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The mission file, an override or a file it names is bad.
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Bus(#[from] BusError),
    /// An operating-system call failed: which one (`op`), and why.
    #[error("{op}: {source}")]
    Io {
        op: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// The other side of an on-board or HIL link broke the protocol or
    /// went silent.
    #[error("{0}")]
    Protocol(String),
    /// The off-board (Zenoh) link failed: the endpoint, and why.
    #[error("link {endpoint}: {message}")]
    Link { endpoint: String, message: String },
    /// A recording could not be created or written: the file, and why.
    #[error("recording {path}: {message}")]
    Recording { path: String, message: String },
    /// The terminal could not be drawn or read.
    #[error("terminal: {0}")]
    Terminal(#[source] std::io::Error),
    /// A worker thread of this process ended abnormally.
    #[error("the {name} thread {how}")]
    Thread { name: &'static str, how: &'static str },
    /// The run itself failed (dynamics, a file that cannot be written).
    #[error("{0}")]
    Failed(String),
}

/// `map_err(io("creating the timer"))`: an `io::Error` named for the
/// operation it came from.
pub fn io(op: &'static str) -> impl FnOnce(std::io::Error) -> RuntimeError {
    move |source| RuntimeError::Io { op, source }
}

impl RuntimeError {
    /// Bad input for a bad mission file, failed otherwise.
    pub fn exit(&self) -> Exit {
        match self {
            RuntimeError::Config(_) => Exit::BadInput,
            _ => Exit::Failed,
        }
    }
}

impl ExitError for RuntimeError {
    fn exit(&self) -> Exit {
        RuntimeError::exit(self)
    }
}
