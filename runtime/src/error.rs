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
    #[error("timer: {0}")]
    Timer(#[from] std::io::Error),
    /// The other side of a link broke the protocol or went silent.
    #[error("{0}")]
    Protocol(String),
    /// The run itself failed (dynamics, a file that cannot be written).
    #[error("{0}")]
    Failed(String),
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
