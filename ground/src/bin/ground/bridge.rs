//! `ground bridge`: the on-board telemetry and events out over Zenoh, and
//! (on a link that carries them) telecommands in.

use crate::feed::{block_on, link_error, BusFeed, EndWatch, Incoming, Topics, WATCH};
use ground::link::{LinkConfig, Uplink};
use msgs::config::LaunchConfig;
use msgs::messages::topic;
use runtime::bus::Bus;
use runtime::RuntimeError;
use std::time::Duration;

/// What `ground bridge` forwarded.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BridgeReport {
    pub telemetry: u64,
    pub events: u64,
    /// Telecommands forwarded on board, acks sent down.
    pub commands: u64,
    pub acks: u64,
    /// Telecommand payloads that did not decode (dropped).
    pub command_decode_errors: u64,
}

/// `ground bridge`: telemetry and events from the on-board services out
/// over Zenoh, listening on `listen`, until the mission ends (+ `linger`
/// for the remote side to drain), `max_seconds`, or a signal.
pub fn bridge(
    cfg: &LaunchConfig,
    link: &LinkConfig,
    max_seconds: f64,
    linger: Duration,
    ready: impl FnOnce(),
) -> Result<BridgeReport, RuntimeError> {
    let mut up = Uplink::new(link, &cfg.mission.instance).map_err(link_error(link))?;
    let mut feed = BusFeed::start(&cfg.mission.instance, "ground_bridge", Topics::Downlink, 256)?;
    // Telecommands from the link go on board through this publisher (this thread's).
    let onboard = if link.commands {
        let bus = Bus::new(&cfg.mission.instance, "ground_bridge_uplink")?;
        let p = bus.publisher::<msgs::telecommand::Telecommand>(topic::TELECOMMAND)?;
        Some((bus, p))
    } else {
        None
    };
    ready();
    let mut rep = BridgeReport::default();
    let link = link_error(link);
    let sent = block_on(async {
        let deadline = tokio::time::sleep(Duration::from_secs_f64(max_seconds));
        tokio::pin!(deadline);
        let mut watch = tokio::time::interval(WATCH);
        let mut end = EndWatch::new(linger);
        loop {
            tokio::select! {
                m = feed.rx.recv() => match m {
                    Some(Incoming::Telemetry(t)) => {
                        rep.telemetry += 1;
                        up.telemetry(&t).map_err(&link)?;
                    }
                    Some(Incoming::Event(e)) => {
                        rep.events += 1;
                        end.see(&e);
                        up.event(&e).map_err(&link)?;
                    }
                    Some(Incoming::Ack(a)) => {
                        rep.acks += 1;
                        up.ack(&a).map_err(&link)?;
                    }
                    Some(Incoming::Mission(m)) => up.mission(&m).map_err(&link)?,
                    Some(_) => {}
                    None => break,
                },
                c = up.next_command() => {
                    let c = c.map_err(&link)?;
                    // Well-formed (it decoded, our schema): on board, where the flight judges it.
                    if let Some((_, p)) = &onboard {
                        runtime::bus::send(p, c)?;
                        rep.commands += 1;
                        tracing::info!(kind = msgs::telecommand::CommandKind::name_of(c.kind), sequence = c.header.sequence, "telecommand forwarded on board");
                    }
                }
                _ = watch.tick() => if end.over() { break },
                _ = &mut deadline => break,
            }
        }
        Ok::<(), RuntimeError>(())
    })?;
    let f = feed.finish();
    sent?;
    f?;
    rep.command_decode_errors = up.command_decode_errors;
    Ok(rep)
}
