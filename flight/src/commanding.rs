//! The telecommand gate (docs/interfaces/telecommands.md): every command the flight
//! takes off the bus passes here before anything changes. Pure and
//! allocation-free: a token bucket in mission time, a fixed table of
//! senders with their last accepted sequence number, and the validation
//! rules in the document's order. The application
//! ([`FlightApp::telecommand`](crate::app::FlightApp::telecommand)) executes
//! what is accepted at the next cycle boundary and answers.

use msgs::config::Commands;
use msgs::messages::SCHEMA_VERSION;
use msgs::telecommand::{
    sender_str, AckStatus, CommandCounters, CommandKind, Telecommand, MAX_TELEMETRY_DECIMATION, MAX_WINDOW_S,
    SENDER_LEN,
};

/// Senders the flight tracks sequence numbers for; a ninth is refused
/// (`SENDERS_FULL`) rather than evicting one, which would reopen its replays.
pub(crate) const MAX_SENDERS: usize = 8;

/// What an accepted command does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Safe,
    Resume,
    Abort,
    SetTelemetryDecimation(u32),
}

/// The flight's mode as the command rules see it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct ModeView {
    /// SAFE because a command asked (until RESUME).
    pub commanded_safe: bool,
}

/// The gate's verdict on one command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Beyond the rate limit: dropped unread, no answer.
    Dropped,
    Rejected(AckStatus),
    Accepted(Action),
}

/// Rate limit, sender table and counts of one mission.
#[derive(Clone, Debug)]
pub struct CommandGate {
    rate_per_s: f64,
    burst: f64,
    tokens: f64,
    senders: [([u8; SENDER_LEN], u64); MAX_SENDERS],
    n_senders: usize,
    pub counters: CommandCounters,
}

impl CommandGate {
    /// A full bucket (`burst` tokens).
    pub fn new(cfg: &Commands) -> Self {
        let burst = cfg.burst.max(1) as f64;
        Self {
            rate_per_s: cfg.rate_per_s,
            burst,
            tokens: burst,
            senders: [([0; SENDER_LEN], 0); MAX_SENDERS],
            n_senders: 0,
            counters: CommandCounters::default(),
        }
    }

    /// Refill for `dt_s` of mission time (once per cycle).
    pub fn tick(&mut self, dt_s: f64) {
        self.tokens = (self.tokens + self.rate_per_s * dt_s).min(self.burst);
    }

    /// Judge `tc` at mission time `now_s` in `mode`. An accepted command's
    /// sequence number is recorded; nothing else changes on a rejection.
    pub(crate) fn judge(&mut self, tc: &Telecommand, now_s: f64, mode: ModeView) -> Verdict {
        self.counters.received += 1;
        // The bucket first: a flood costs one comparison per command.
        if self.tokens < 1.0 {
            self.counters.dropped += 1;
            return Verdict::Dropped;
        }
        self.tokens -= 1.0;
        match self.check(tc, now_s, mode) {
            Ok(a) => {
                self.commit(tc);
                self.counters.accepted += 1;
                Verdict::Accepted(a)
            }
            Err(s) => {
                self.counters.rejected += 1;
                Verdict::Rejected(s)
            }
        }
    }

    /// The rules, in the order docs/interfaces/telecommands.md lists them.
    fn check(&self, tc: &Telecommand, now_s: f64, mode: ModeView) -> Result<Action, AckStatus> {
        if tc.header.schema_version != SCHEMA_VERSION {
            return Err(AckStatus::WrongSchema);
        }
        let kind = tc.kind().ok_or(AckStatus::UnknownKind)?;
        sender_str(&tc.sender).ok_or(AckStatus::BadSender)?;
        let action = match kind {
            CommandKind::SetTelemetryDecimation if (1..=MAX_TELEMETRY_DECIMATION).contains(&tc.argument) => {
                Action::SetTelemetryDecimation(tc.argument as u32)
            }
            CommandKind::SetTelemetryDecimation => return Err(AckStatus::BadArgument),
            _ if tc.argument != 0 => return Err(AckStatus::BadArgument),
            CommandKind::Safe => Action::Safe,
            CommandKind::Resume => Action::Resume,
            CommandKind::Abort => Action::Abort,
        };
        let (from, until) = (tc.valid_from_s, tc.valid_until_s);
        let window_ok = from.is_finite() && until.is_finite() && from <= until && until - from <= MAX_WINDOW_S;
        if !window_ok || now_s < from || now_s > until {
            return Err(AckStatus::OutOfWindow);
        }
        match self.last_sequence(&tc.sender) {
            Some(last) if tc.header.sequence <= last => return Err(AckStatus::Replayed),
            None if self.n_senders == MAX_SENDERS => return Err(AckStatus::SendersFull),
            _ => {}
        }
        match action {
            Action::Safe if mode.commanded_safe => Err(AckStatus::NotInMode),
            Action::Resume if !mode.commanded_safe => Err(AckStatus::NotInMode),
            a => Ok(a),
        }
    }

    fn last_sequence(&self, sender: &[u8; SENDER_LEN]) -> Option<u64> {
        self.senders[..self.n_senders].iter().find(|(s, _)| s == sender).map(|&(_, q)| q)
    }

    fn commit(&mut self, tc: &Telecommand) {
        match self.senders[..self.n_senders].iter_mut().find(|(s, _)| *s == tc.sender) {
            Some(e) => e.1 = tc.header.sequence,
            None => {
                self.senders[self.n_senders] = (tc.sender, tc.header.sequence);
                self.n_senders += 1;
            }
        }
    }
}

reference::state_fields!(CommandGate { tokens, senders, n_senders, counters } unsaved { rate_per_s, burst });

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::messages::Header;
    use msgs::telecommand::check_sender;
    use proptest::prelude::*;

    fn tc(sender: &str, seq: u64, kind: CommandKind, argument: u64) -> Telecommand {
        Telecommand {
            header: Header { schema_version: SCHEMA_VERSION, sequence: seq, ..Default::default() },
            sender: check_sender(sender).unwrap(),
            kind: kind.code(),
            argument,
            valid_from_s: 0.0,
            valid_until_s: 10.0,
        }
    }

    fn gate() -> CommandGate {
        CommandGate::new(&Commands { rate_per_s: 10.0, burst: 100 })
    }

    const NORMAL: ModeView = ModeView { commanded_safe: false };
    const SAFE: ModeView = ModeView { commanded_safe: true };

    #[test]
    fn each_rule_names_its_reason_and_a_rejection_consumes_no_sequence() {
        let mut g = gate();
        assert_eq!(g.judge(&tc("ops", 5, CommandKind::Safe, 0), 1.0, NORMAL), Verdict::Accepted(Action::Safe));
        assert_eq!(g.judge(&tc("ops", 5, CommandKind::Resume, 0), 1.0, SAFE), Verdict::Rejected(AckStatus::Replayed));
        assert_eq!(g.judge(&tc("ops", 4, CommandKind::Resume, 0), 1.0, SAFE), Verdict::Rejected(AckStatus::Replayed));
        // Another sender has its own sequence.
        assert_eq!(g.judge(&tc("ops2", 1, CommandKind::Safe, 0), 1.0, SAFE), Verdict::Rejected(AckStatus::NotInMode));
        // …and the rejection above did not consume ops2's 1.
        assert_eq!(g.judge(&tc("ops2", 1, CommandKind::Resume, 0), 1.0, SAFE), Verdict::Accepted(Action::Resume));
        assert_eq!(
            g.judge(&tc("ops", 6, CommandKind::Resume, 0), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::NotInMode)
        );
        assert_eq!(
            g.judge(&tc("ops", 7, CommandKind::Safe, 0), 11.0, NORMAL),
            Verdict::Rejected(AckStatus::OutOfWindow)
        );
        assert_eq!(
            g.judge(&tc("ops", 7, CommandKind::Safe, 3), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::BadArgument)
        );
        assert_eq!(
            g.judge(&tc("ops", 7, CommandKind::SetTelemetryDecimation, 0), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::BadArgument)
        );
        assert_eq!(
            g.judge(&tc("ops", 7, CommandKind::SetTelemetryDecimation, 1001), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::BadArgument)
        );
        assert_eq!(
            g.judge(&tc("ops", 7, CommandKind::SetTelemetryDecimation, 50), 1.0, NORMAL),
            Verdict::Accepted(Action::SetTelemetryDecimation(50))
        );
        let mut c = tc("ops", 8, CommandKind::Abort, 0);
        c.kind = 99;
        assert_eq!(g.judge(&c, 1.0, NORMAL), Verdict::Rejected(AckStatus::UnknownKind));
        c = tc("ops", 8, CommandKind::Abort, 0);
        c.header.schema_version = SCHEMA_VERSION + 1;
        assert_eq!(g.judge(&c, 1.0, NORMAL), Verdict::Rejected(AckStatus::WrongSchema));
        c = tc("ops", 8, CommandKind::Abort, 0);
        c.sender[3] = b' ';
        assert_eq!(g.judge(&c, 1.0, NORMAL), Verdict::Rejected(AckStatus::BadSender));
        c = tc("ops", 8, CommandKind::Abort, 0);
        (c.valid_from_s, c.valid_until_s) = (0.0, MAX_WINDOW_S + 1.0);
        assert_eq!(g.judge(&c, 1.0, NORMAL), Verdict::Rejected(AckStatus::OutOfWindow));
        c.valid_until_s = f64::NAN;
        assert_eq!(g.judge(&c, 1.0, NORMAL), Verdict::Rejected(AckStatus::OutOfWindow));
        assert_eq!(g.judge(&tc("ops", 8, CommandKind::Abort, 0), 1.0, NORMAL), Verdict::Accepted(Action::Abort));
        assert_eq!(g.counters, CommandCounters { received: 17, accepted: 4, rejected: 13, dropped: 0 });
    }

    #[test]
    fn a_ninth_sender_is_refused_not_evicting_one() {
        let mut g = gate();
        for i in 0..MAX_SENDERS {
            assert_eq!(
                g.judge(&tc(&format!("s{i}"), 1, CommandKind::SetTelemetryDecimation, 1), 1.0, NORMAL),
                Verdict::Accepted(Action::SetTelemetryDecimation(1))
            );
        }
        assert_eq!(
            g.judge(&tc("s8", 1, CommandKind::SetTelemetryDecimation, 1), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::SendersFull)
        );
        assert_eq!(
            g.judge(&tc("s0", 1, CommandKind::SetTelemetryDecimation, 1), 1.0, NORMAL),
            Verdict::Rejected(AckStatus::Replayed)
        );
    }

    #[test]
    fn the_bucket_admits_the_burst_then_the_rate() {
        let mut g = CommandGate::new(&Commands { rate_per_s: 10.0, burst: 5 });
        let mut seq = 0;
        let mut accepted = 0;
        // 10 s of mission at 250 Hz, 20 commands a cycle (a 5000/s flood).
        for _ in 0..2500 {
            for _ in 0..20 {
                seq += 1;
                if let Verdict::Accepted(_) =
                    g.judge(&tc("flood", seq, CommandKind::SetTelemetryDecimation, 25), 1.0, NORMAL)
                {
                    accepted += 1;
                }
            }
            g.tick(1.0 / 250.0);
        }
        // 5 at once, then 10 a second.
        assert!((104..=106).contains(&accepted), "{accepted}");
        assert_eq!(g.counters.dropped, 50_000 - accepted);
    }

    proptest! {
        /// Any bytes in any field: a verdict, never a panic; the counts add up;
        /// an accepted command always has a fresh sequence and lies in its window.
        #[test]
        fn arbitrary_commands_get_a_verdict(
            raw in proptest::collection::vec((any::<u32>(), any::<u64>(), any::<[u8; SENDER_LEN]>(), 0u32..8, any::<u64>(), -10.0f64..700.0, -10.0f64..700.0), 1..40),
            now in -5.0f64..700.0,
        ) {
            let mut g = gate();
            let mut last: Vec<([u8; SENDER_LEN], u64)> = Vec::new();
            for (schema, seq, sender, kind, arg, from, until) in raw {
                let mut c = tc("x", seq, CommandKind::Safe, 0);
                c.header.schema_version = if schema % 2 == 0 { SCHEMA_VERSION } else { schema };
                c.sender = if sender[0] % 2 == 0 { check_sender("ops").unwrap() } else { sender };
                c.kind = kind;
                c.argument = arg % 3;
                (c.valid_from_s, c.valid_until_s) = (from, until);
                if let Verdict::Accepted(_) = g.judge(&c, now, NORMAL) {
                    prop_assert!(c.valid_from_s <= now && now <= c.valid_until_s);
                    let prev = last.iter().find(|(s, _)| *s == c.sender).map(|&(_, q)| q);
                    prop_assert!(prev.is_none_or(|p| seq > p));
                    last.retain(|(s, _)| *s != c.sender);
                    last.push((c.sender, seq));
                }
            }
            let k = g.counters;
            prop_assert_eq!(k.received, k.accepted + k.rejected + k.dropped);
        }
    }
}
