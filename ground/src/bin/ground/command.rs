//! `ground command`: one telecommand, on board or over the Zenoh link, and
//! its answer.

use crate::feed::endpoint;
use ground::link::LinkConfig;
use msgs::config::LaunchConfig;
use msgs::messages::{topic, Telemetry};
use runtime::bus::{drain, Bus};
use runtime::RuntimeError;
use std::time::{Duration, Instant};

/// What `ground command` sends and how long it waits.
pub struct CommandOptions {
    pub request: ground::command::CommandRequest,
    pub sender: String,
    /// None: wall-clock µs (grows across runs).
    pub sequence: Option<u64>,
    /// Absolute mission-time window; None: [now, now + valid_for_s] from
    /// the newest telemetry.
    pub window: Option<(f64, f64)>,
    pub valid_for_s: f64,
    pub timeout: Duration,
}

impl CommandOptions {
    /// The telecommand to send: the window given, or [now, now + valid_for]
    /// with `now` asked of the telemetry only then; the sequence given, or
    /// wall-clock µs.
    fn telecommand(
        &self,
        now: impl FnOnce() -> Result<f64, RuntimeError>,
    ) -> Result<msgs::telecommand::Telecommand, RuntimeError> {
        let (from, until) = match self.window {
            Some(w) => w,
            None => {
                let now = now()?;
                (now, now + self.valid_for_s)
            }
        };
        let sequence = self.sequence.unwrap_or_else(ground::command::wall_clock_sequence);
        ground::command::build(&self.request, &self.sender, sequence, from, until).map_err(RuntimeError::Config)
    }
}

/// `ground command`: learn the mission time from telemetry, send one
/// telecommand (on board, or over the Zenoh link) and wait for its answer.
pub fn command(
    cfg: &LaunchConfig,
    o: &CommandOptions,
    zenoh: Option<&LinkConfig>,
) -> Result<msgs::telecommand::CommandAck, RuntimeError> {
    match zenoh {
        Some(l) => command_over_link(cfg, o, l),
        None => command_on_board(cfg, o),
    }
}

fn command_over_link(
    cfg: &LaunchConfig,
    o: &CommandOptions,
    l: &LinkConfig,
) -> Result<msgs::telecommand::CommandAck, RuntimeError> {
    let link = crate::feed::link_error(l);
    let ep = endpoint(l);
    let st = ground::link::CommandStation::new(l, &cfg.mission.instance, o.timeout).map_err(|e| {
        RuntimeError::Link { endpoint: ep.to_string(), message: format!("cannot reach the bridge within {:.1} s ({e}): is it up, and does it accept this station's certificate?", o.timeout.as_secs_f64()) }
    })?;
    let tc = o.telecommand(|| {
        st.now(o.timeout).map_err(&link)?.ok_or_else(|| RuntimeError::Link {
            endpoint: ep.to_string(),
            message: format!(
                "no telemetry within {:.1} s: is the bridge up, and does it accept this station's certificate?",
                o.timeout.as_secs_f64()
            ),
        })
    })?;
    let sequence = tc.header.sequence;
    st.send(&tc).map_err(&link)?;
    tracing::info!(kind = o.request.kind.name(), sequence, sender = %o.sender, endpoint = ep, "telecommand sent over the link");
    st.ack(&tc.sender, sequence, o.timeout).map_err(&link)?.ok_or_else(|| RuntimeError::Link {
        endpoint: ep.to_string(),
        message: format!(
            "no answer to {} #{sequence} within {:.1} s (rate limit, or the bridge does not forward commands)",
            o.request.kind,
            o.timeout.as_secs_f64()
        ),
    })
}

fn command_on_board(cfg: &LaunchConfig, o: &CommandOptions) -> Result<msgs::telecommand::CommandAck, RuntimeError> {
    use msgs::telecommand::{CommandAck, Telecommand};
    let inst = &cfg.mission.instance;
    let bus = Bus::new(inst, "ground-command")?;
    let telemetry = bus.subscriber::<Telemetry>(topic::TELEMETRY)?;
    let acks = bus.subscriber_with_buffer::<CommandAck>(topic::COMMAND_ACK, 64)?;
    let uplink = bus.publisher::<Telecommand>(topic::TELECOMMAND)?;
    let t0 = Instant::now();
    let tc = o.telecommand(|| {
        // Telemetry goes out every `runtime.telemetry_every` cycles; the newest says "now".
        loop {
            let mut now = None;
            drain(&telemetry, |t| now = Some(t.header.sim_time_s))?;
            if let Some(now) = now {
                return Ok(now);
            }
            if t0.elapsed() > o.timeout {
                return Err(RuntimeError::Protocol(format!(
                    "no telemetry on sffr/{inst}/telemetry within {:.1} s: is the flight running?",
                    o.timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    })?;
    let sequence = tc.header.sequence;
    // The flight's subscriber must see this publisher before the send.
    while bus.subscribers::<Telecommand>(topic::TELECOMMAND)? == 0 {
        if t0.elapsed() > o.timeout {
            return Err(RuntimeError::Protocol(format!("no flight listens on sffr/{inst}/telecommand")));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    runtime::bus::send(&uplink, tc)?;
    tracing::info!(kind = o.request.kind.name(), sequence, sender = %o.sender, valid_from_s = tc.valid_from_s, valid_until_s = tc.valid_until_s, "telecommand sent");
    let sent = Instant::now();
    loop {
        let mut ack = None;
        drain(&acks, |a| {
            if a.command_sequence == sequence && a.sender == tc.sender {
                ack = Some(a);
            }
        })?;
        if let Some(a) = ack {
            return Ok(a);
        }
        if sent.elapsed() > o.timeout || bus.terminated() {
            return Err(RuntimeError::Protocol(format!(
                "no answer to {} #{sequence} within {:.1} s (dropped by the flight's rate limit, flight.commands, or the flight ended)",
                o.request.kind,
                o.timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
