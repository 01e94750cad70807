//! The exit codes of every SFFR binary (`sffr`, `plant`, `flight`,
//! `ground`), one table; each binary's error type maps onto it.
//!
//! | code | [`Exit`] | meaning |
//! |---|---|---|
//! | 0 | — | done: the command or the mission ran to its end (a diverged mission too: its report says so) |
//! | 1 | [`Exit::Failed`] | the run failed: I/O, the dynamics, a peer that broke the protocol or went silent; no report |
//! | 2 | [`Exit::BadInput`] | bad input: the mission file, an override, an option, a file it names; nothing ran |
//! | 3 | [`Exit::Aborted`] | the mission ended early but cleanly (ABORT, the plant silent, a signal): SAFE, END, the report written saying why |
//! | 4 | [`Exit::Rejected`] | `ground command`: the flight answered, and rejected the telecommand |
//!
//! A process killed by a signal has no code (the launcher sees the signal).

/// How a process ended, when not with success.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Exit {
    Failed = 1,
    BadInput = 2,
    Aborted = 3,
    Rejected = 4,
}

impl Exit {
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The table's row for a process's exit code (None for 0 and unknown codes).
    pub fn from_code(code: i32) -> Option<Exit> {
        [Exit::Failed, Exit::BadInput, Exit::Aborted, Exit::Rejected].into_iter().find(|e| e.code() as i32 == code)
    }
}

/// An error a process shell stops with: its message and its row of the table.
pub trait ExitError: std::fmt::Display {
    fn exit(&self) -> Exit;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip() {
        for e in [Exit::Failed, Exit::BadInput, Exit::Aborted, Exit::Rejected] {
            assert_eq!(Exit::from_code(e.code() as i32), Some(e));
        }
        assert_eq!(Exit::from_code(0), None);
        assert_eq!(Exit::from_code(101), None);
    }
}
