//! Telecommands (docs/interfaces/telecommands.md): what the ground may ask of the
//! vehicle, and the flight's typed answer. Fixed-size, `repr(C)`, sent
//! zero-copy over iceoryx2 on board (`sffr/<instance>/telecommand`,
//! answers on `.../command_ack`) and postcard-encoded off board.
//!
//! A command names its sender, carries the sender's own sequence number
//! (strictly increasing per sender: a repeat is a replay) and the window of
//! mission time in which it may run. The flight validates it
//! (`flight::commanding`), runs it at the next cycle boundary and answers
//! every command it looked at with a [`CommandAck`]; commands beyond the
//! rate limit are counted and dropped without an answer.

use crate::messages::Header;
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Bytes of a sender identity (NUL-padded ASCII).
pub const SENDER_LEN: usize = 16;
/// Largest telemetry decimation a command may set (cycles per telemetry
/// message): 4 s at 250 Hz.
pub const MAX_TELEMETRY_DECIMATION: u64 = 1000;
/// Longest validity window a command may carry (s): a command is meant
/// for now, not for a stored sequence.
pub const MAX_WINDOW_S: f64 = 600.0;

wire_enum! {
    /// What a [`Telecommand`] asks.
    CommandKind {
        /// Enter SAFE (zero actuation) and stay there until RESUME.
        Safe = 1, "SAFE";
        /// Leave a commanded SAFE; control resumes on the plan at the current mission time.
        Resume = 2, "RESUME";
        /// End the mission safely: SAFE at once, then END to the plant, reports written.
        Abort = 3, "ABORT";
        /// Telemetry every `argument`-th cycle (1 ..= [`MAX_TELEMETRY_DECIMATION`]).
        SetTelemetryDecimation = 4, "SET_TLM_DECIMATION";
    }
}

wire_enum! {
    /// The flight's verdict on one command (F Prime's command response,
    /// with the reason spelled out). Anything but `Accepted` changed nothing.
    AckStatus {
        /// Validated and executed at this cycle boundary.
        Accepted = 0, "ACCEPTED";
        /// `kind` is no [`CommandKind`] code.
        UnknownKind = 1, "UNKNOWN_KIND";
        /// The argument is out of range for the kind (or set where none is taken).
        BadArgument = 2, "BAD_ARGUMENT";
        /// The sequence number is not above the last accepted one from this sender.
        Replayed = 3, "REPLAYED";
        /// Mission time is outside [valid_from_s, valid_until_s], or the window is malformed.
        OutOfWindow = 4, "OUT_OF_WINDOW";
        /// Not allowed in the current mode (RESUME outside a commanded SAFE, SAFE in SAFE).
        NotInMode = 5, "NOT_IN_MODE";
        /// `header.schema_version` is not this build's.
        WrongSchema = 6, "WRONG_SCHEMA";
        /// The sender identity is empty or not printable ASCII [A-Za-z0-9._-].
        BadSender = 7, "BAD_SENDER";
        /// A new sender while the flight already tracks its maximum of senders.
        SendersFull = 8, "SENDERS_FULL";
    }
}

/// A command from the ground.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.Telecommand.v4")]
pub struct Telecommand {
    /// `sequence`: the sender's command sequence number (strictly
    /// increasing per sender; `ground command` uses wall-clock µs).
    /// `sim_time_s`: the mission time the sender last saw (informative).
    pub header: Header,
    /// Who sends it: NUL-padded ASCII, [A-Za-z0-9._-], 1-16 bytes.
    pub sender: [u8; SENDER_LEN],
    /// A [`CommandKind`] code.
    pub kind: u32,
    /// The kind's argument (SET_TLM_DECIMATION: cycles); 0 for the others.
    pub argument: u64,
    /// Mission time window (s) in which the command may run, inclusive.
    pub valid_from_s: f64,
    pub valid_until_s: f64,
}

/// Command counts of one flight process (in every [`CommandAck`] and in
/// `flight.json`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize)]
pub struct CommandCounters {
    /// Commands taken off the bus (dropped ones included).
    pub received: u64,
    pub accepted: u64,
    pub rejected: u64,
    /// Beyond the rate limit: dropped unread, no answer.
    pub dropped: u64,
}

/// The flight's answer to one command.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.CommandAck.v4")]
pub struct CommandAck {
    /// The flight's header: `sim_time_s` is the mission time of the cycle
    /// boundary where the command was judged.
    pub header: Header,
    /// The command's sender, sequence and kind code, echoed.
    pub sender: [u8; SENDER_LEN],
    pub command_sequence: u64,
    pub kind: u32,
    /// An [`AckStatus`] code.
    pub status: u32,
    /// The flight's counts after this command.
    pub counters: CommandCounters,
}

/// Why a sender identity is refused (see [`Telecommand::sender`]).
pub fn check_sender(name: &str) -> Result<[u8; SENDER_LEN], String> {
    if name.is_empty() || name.len() > SENDER_LEN {
        return Err(format!("sender '{name}' must be 1-{SENDER_LEN} characters"));
    }
    if !name.bytes().all(|b| b.is_ascii_alphanumeric() || b"._-".contains(&b)) {
        return Err(format!("sender '{name}' may hold only A-Z a-z 0-9 . _ -"));
    }
    let mut s = [0u8; SENDER_LEN];
    s[..name.len()].copy_from_slice(name.as_bytes());
    Ok(s)
}

/// The sender identity if it is well formed (the inverse of [`check_sender`]).
pub fn sender_str(s: &[u8; SENDER_LEN]) -> Option<&str> {
    let n = s.iter().position(|&b| b == 0).unwrap_or(SENDER_LEN);
    let (name, pad) = s.split_at(n);
    let ok =
        n > 0 && pad.iter().all(|&b| b == 0) && name.iter().all(|&b| b.is_ascii_alphanumeric() || b"._-".contains(&b));
    // The bytes are ASCII by the check above.
    ok.then(|| std::str::from_utf8(name).unwrap_or("?"))
}

impl Telecommand {
    /// The kind, if the code is one we know.
    pub fn kind(&self) -> Option<CommandKind> {
        CommandKind::try_from(self.kind).ok()
    }
}

impl CommandAck {
    pub fn status(&self) -> Option<AckStatus> {
        AckStatus::try_from(self.status).ok()
    }
    /// The operator's line: `SAFE #12 from ground: ACCEPTED`.
    pub fn describe(&self) -> String {
        format!(
            "{} #{} from {}: {}",
            CommandKind::name_of(self.kind),
            self.command_sequence,
            sender_str(&self.sender).unwrap_or("?"),
            AckStatus::name_of(self.status)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sender_identities_round_trip_and_bad_ones_are_named() {
        let s = check_sender("ground-1.ops").unwrap();
        assert_eq!(sender_str(&s), Some("ground-1.ops"));
        assert!(check_sender("").unwrap_err().contains("1-16"));
        assert!(check_sender("a b").unwrap_err().contains("only"));
        assert!(check_sender("seventeen-chars-x").is_err());
        let mut bad = s;
        bad[14] = b'x'; // a byte after the NUL padding began
        assert_eq!(sender_str(&bad), None);
        assert_eq!(sender_str(&[0u8; SENDER_LEN]), None);
    }

    #[test]
    fn every_event_code_fits_kind_and_status() {
        // The flight's COMMAND_REJECTED event code is "<KIND> <STATUS>" in 32 bytes.
        for k in CommandKind::ALL {
            for s in AckStatus::ALL {
                assert!(k.name().len() + 1 + s.name().len() <= 32, "{k} {s}");
            }
        }
    }
}
