//! Building telecommands on the ground (docs/interfaces/telecommands.md): the command
//! line's words into a [`Telecommand`], checked here first so an operator's
//! typo is named before anything is sent (the flight checks again).

use msgs::messages::{Header, SCHEMA_VERSION};
use msgs::telecommand::{check_sender, CommandKind, Telecommand, MAX_TELEMETRY_DECIMATION, MAX_WINDOW_S};

/// What the operator asked, before it has a sequence number and a window.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandRequest {
    pub kind: CommandKind,
    pub argument: u64,
}

/// `SAFE`, `resume`, `abort`, `set_tlm_decimation 50` (any case; `-` for `_`).
pub fn parse(kind: &str, argument: Option<&str>) -> Result<CommandRequest, String> {
    let want = kind.to_ascii_uppercase().replace('-', "_");
    let names = || CommandKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ");
    let kind = *CommandKind::ALL
        .iter()
        .find(|k| k.name() == want)
        .ok_or_else(|| format!("unknown command '{kind}' (known: {})", names()))?;
    let argument = match (kind, argument) {
        (CommandKind::SetTelemetryDecimation, Some(a)) => {
            let n: u64 = a.parse().map_err(|_| format!("{kind}: '{a}' is not a whole number of cycles"))?;
            if !(1..=MAX_TELEMETRY_DECIMATION).contains(&n) {
                return Err(format!("{kind}: {n} cycles is outside 1-{MAX_TELEMETRY_DECIMATION}"));
            }
            n
        }
        (CommandKind::SetTelemetryDecimation, None) => {
            return Err(format!("{kind} needs the decimation (cycles per telemetry message)"))
        }
        (_, Some(a)) => return Err(format!("{kind} takes no argument, got '{a}'")),
        (_, None) => 0,
    };
    Ok(CommandRequest { kind, argument })
}

/// The command from `sender` with `sequence`, valid for mission times
/// `[from_s, until_s]`.
pub fn build(
    req: &CommandRequest,
    sender: &str,
    sequence: u64,
    from_s: f64,
    until_s: f64,
) -> Result<Telecommand, String> {
    let sender = check_sender(sender)?;
    if !(from_s.is_finite() && until_s.is_finite() && from_s <= until_s && until_s - from_s <= MAX_WINDOW_S) {
        return Err(format!(
            "validity window [{from_s}, {until_s}] s must be finite, ordered and at most {MAX_WINDOW_S} s long"
        ));
    }
    Ok(Telecommand {
        header: Header {
            schema_version: SCHEMA_VERSION,
            // A telecommand names no arrays: any robot's flight takes it.
            robot: Default::default(),
            sequence,
            sim_time_s: from_s,
            sender_mono_ns: runtime::clock::mono_ns(),
        },
        sender,
        kind: req.kind.code(),
        argument: req.argument,
        valid_from_s: from_s,
        valid_until_s: until_s,
    })
}

/// A sequence number that grows across runs of `ground command` from one
/// sender: microseconds of the wall clock.
pub fn wall_clock_sequence() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_become_commands_and_typos_are_named() {
        assert_eq!(parse("safe", None).unwrap(), CommandRequest { kind: CommandKind::Safe, argument: 0 });
        assert_eq!(
            parse("set-tlm-decimation", Some("50")).unwrap(),
            CommandRequest { kind: CommandKind::SetTelemetryDecimation, argument: 50 }
        );
        assert!(parse("SAVE", None).unwrap_err().contains("known: SAFE, RESUME, ABORT, SET_TLM_DECIMATION"));
        assert!(parse("abort", Some("1")).unwrap_err().contains("takes no argument"));
        assert!(parse("set_tlm_decimation", None).unwrap_err().contains("needs"));
        assert!(parse("set_tlm_decimation", Some("0")).unwrap_err().contains("outside 1-1000"));
        assert!(parse("set_tlm_decimation", Some("x")).unwrap_err().contains("whole number"));
        let r = parse("resume", None).unwrap();
        let c = build(&r, "ops", 9, 1.0, 11.0).unwrap();
        assert_eq!(
            (c.kind(), c.header.sequence, c.valid_from_s, c.valid_until_s),
            (Some(CommandKind::Resume), 9, 1.0, 11.0)
        );
        assert!(build(&r, "o p s", 9, 1.0, 2.0).is_err());
        assert!(build(&r, "ops", 9, 2.0, 1.0).unwrap_err().contains("ordered"));
        assert!(build(&r, "ops", 9, 0.0, 1e4).is_err());
    }
}
