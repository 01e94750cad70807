//! The flight's mode: one state and its transitions in one `match`
//! (`FlightMode::next`), decided once per cycle from the operator's
//! standing request ([`Request`]) and whether the sensors went stale.
//!
//! The cause that holds SAFE now, in priority order: an accepted ABORT,
//! then a commanded SAFE (until RESUME), then `runtime.stale_cycles`
//! cycles without a valid frame.
//!
//! | mode now | cause now | next mode | event (code) |
//! |---|---|---|---|
//! | NOMINAL | none | NOMINAL | — |
//! | NOMINAL | abort, commanded, stale | SAFE(cause) | `SAFE_ENTERED` (`abort`, `commanded`, `stale_sensors`) |
//! | SAFE(c) | any cause c' | SAFE(c') | — |
//! | SAFE(commanded) | none | NOMINAL | `SAFE_LEFT` (`resumed`) |
//! | SAFE(stale) | none | NOMINAL | `SAFE_LEFT` (`sensors_back`) |
//!
//! SAFE(abort) is never left: the mission ends on the cycle that entered
//! it. In SAFE the command is zero; on leaving it the law restarts from
//! the frame in hand (`Controller::restart_after_gap`).

use msgs::telecommand::SENDER_LEN;
use reference::state::{Reader, State, StateError, Writer};

/// Why the flight is in SAFE.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SafeCause {
    /// No valid sensor frame for `runtime.stale_cycles` cycles.
    StaleSensors,
    /// A SAFE telecommand was accepted (until RESUME).
    Commanded,
    /// An ABORT telecommand was accepted: the mission ends.
    Abort,
}

impl SafeCause {
    /// The `SAFE_ENTERED` event's code.
    pub(crate) fn entered_code(self) -> &'static str {
        match self {
            SafeCause::StaleSensors => "stale_sensors",
            SafeCause::Commanded => "commanded",
            SafeCause::Abort => "abort",
        }
    }

    /// The `SAFE_LEFT` event's code, when this cause was the last to hold SAFE.
    pub(crate) fn left_code(self) -> &'static str {
        match self {
            SafeCause::Commanded | SafeCause::Abort => "resumed",
            SafeCause::StaleSensors => "sensors_back",
        }
    }
}

/// The flight's mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum FlightMode {
    /// The law flies the mission.
    #[default]
    Nominal,
    /// Zero command.
    Safe(SafeCause),
}

/// What the operator's accepted telecommands ask, standing until changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Request {
    #[default]
    None,
    /// SAFE, until a RESUME.
    Safe,
    /// ABORT by this sender with this sequence number (final).
    Abort { sender: [u8; SENDER_LEN], sequence: u64 },
}

impl Request {
    /// A command holds the flight in SAFE (what the telecommand rules see).
    pub(crate) fn holds_safe(self) -> bool {
        self != Request::None
    }
}

/// What a cycle's mode decision changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Transition {
    /// No mode change (the cause of SAFE may have changed silently).
    Stay,
    /// NOMINAL → SAFE for this cause.
    Entered(SafeCause),
    /// SAFE → NOMINAL; the cause that held SAFE last.
    Left(SafeCause),
}

impl FlightMode {
    /// The mode for this cycle from the standing `request` and whether
    /// the sensors are `stale`, with what changed (the table above).
    pub fn next(self, request: Request, stale: bool) -> (FlightMode, Transition) {
        let cause = match request {
            Request::Abort { .. } => Some(SafeCause::Abort),
            Request::Safe => Some(SafeCause::Commanded),
            Request::None if stale => Some(SafeCause::StaleSensors),
            Request::None => None,
        };
        match (self, cause) {
            (FlightMode::Nominal, None) => (FlightMode::Nominal, Transition::Stay),
            (FlightMode::Nominal, Some(c)) => (FlightMode::Safe(c), Transition::Entered(c)),
            (FlightMode::Safe(_), Some(c)) => (FlightMode::Safe(c), Transition::Stay),
            (FlightMode::Safe(held), None) => (FlightMode::Nominal, Transition::Left(held)),
        }
    }

    pub fn is_safe(self) -> bool {
        matches!(self, FlightMode::Safe(_))
    }
}

impl State for FlightMode {
    fn save(&self, w: &mut Writer) {
        w.u64(match self {
            FlightMode::Nominal => 0,
            FlightMode::Safe(SafeCause::StaleSensors) => 1,
            FlightMode::Safe(SafeCause::Commanded) => 2,
            FlightMode::Safe(SafeCause::Abort) => 3,
        });
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = match r.u64()? {
            0 => FlightMode::Nominal,
            1 => FlightMode::Safe(SafeCause::StaleSensors),
            2 => FlightMode::Safe(SafeCause::Commanded),
            3 => FlightMode::Safe(SafeCause::Abort),
            _ => return Err(StateError::Shape("a flight mode")),
        };
        Ok(())
    }
}

impl State for Request {
    fn save(&self, w: &mut Writer) {
        let (code, sender, sequence) = match *self {
            Request::None => (0, [0; SENDER_LEN], 0),
            Request::Safe => (1, [0; SENDER_LEN], 0),
            Request::Abort { sender, sequence } => (2, sender, sequence),
        };
        w.u64(code);
        sender.save(w);
        sequence.save(w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        let code = r.u64()?;
        let (mut sender, mut sequence) = ([0; SENDER_LEN], 0u64);
        sender.load(r)?;
        sequence.load(r)?;
        *self = match code {
            0 => Request::None,
            1 => Request::Safe,
            2 => Request::Abort { sender, sequence },
            _ => return Err(StateError::Shape("an operator request")),
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ABORT: Request = Request::Abort { sender: [0; SENDER_LEN], sequence: 1 };

    #[test]
    fn every_row_of_the_table() {
        use FlightMode::*;
        use SafeCause::*;
        use Transition::*;
        let rows = [
            (Nominal, Request::None, false, Nominal, Stay),
            (Nominal, ABORT, false, Safe(Abort), Entered(Abort)),
            (Nominal, Request::Safe, true, Safe(Commanded), Entered(Commanded)),
            (Nominal, Request::None, true, Safe(StaleSensors), Entered(StaleSensors)),
            (Safe(StaleSensors), Request::Safe, true, Safe(Commanded), Stay),
            (Safe(Commanded), Request::None, true, Safe(StaleSensors), Stay),
            (Safe(Commanded), ABORT, false, Safe(Abort), Stay),
            (Safe(Commanded), Request::None, false, Nominal, Left(Commanded)),
            (Safe(StaleSensors), Request::None, false, Nominal, Left(StaleSensors)),
        ];
        for (from, req, stale, to, tr) in rows {
            assert_eq!(from.next(req, stale), (to, tr), "{from:?} {req:?} stale={stale}");
        }
        assert_eq!(Commanded.left_code(), "resumed");
        assert_eq!(StaleSensors.left_code(), "sensors_back");
    }
}
