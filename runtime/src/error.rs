//! What stops a process shell, typed; the exit code a user sees follows
//! from it (2: bad input, 1: the run failed).

use crate::bus::BusError;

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
    /// 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            RuntimeError::Config(_) => 2,
            _ => 1,
        }
    }
}
