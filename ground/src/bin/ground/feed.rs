//! What every ground loop shares: where its messages come from (the
//! on-board bus drained on a blocking thread into a bounded channel —
//! iceoryx2 has no async wake-up for these topics — or the Zenoh link,
//! awaited directly), the single-threaded runtime it runs on, and the
//! one rule of when a mission is over.

use ground::link::{Downlink, LinkConfig, Received};
use msgs::config::LaunchConfig;
use msgs::messages::{topic, ActuatorCommand, Event, EventKind, SensorFrame, Telemetry};
use runtime::bus::{drain, Bus};
use runtime::clock::mono_ns;
use runtime::RuntimeError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// Anything a ground loop receives.
// Plain `Copy` messages moved once from the bus to the consumer: boxing the
// large ones would only add an allocation per message.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub(crate) enum Incoming {
    Sensor(SensorFrame),
    Command(ActuatorCommand),
    Telemetry(Telemetry),
    Event(Event),
    Ack(msgs::telecommand::CommandAck),
    Mission(msgs::MissionInfo),
}

impl From<Received> for Incoming {
    fn from(r: Received) -> Self {
        match r {
            Received::Telemetry(t) => Incoming::Telemetry(t),
            Received::Event(e) => Incoming::Event(e),
            Received::Mission(m) => Incoming::Mission(m),
        }
    }
}

/// Which on-board topics a feeder drains.
#[derive(Clone, Copy)]
pub(crate) enum Topics {
    /// Telemetry, events and the mission (monitor, bridge).
    Downlink,
    /// Every flight topic and the mission (recorder).
    All,
}

/// The on-board services drained on a blocking thread into a channel.
pub(crate) struct BusFeed {
    pub(crate) rx: mpsc::Receiver<Incoming>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), RuntimeError>>>,
}

impl BusFeed {
    /// Subscribe (on the thread: iceoryx2 ports stay on the thread that
    /// made them); returns once the subscribers exist.
    pub(crate) fn start(instance: &str, role: &str, topics: Topics, buffer: usize) -> Result<Self, RuntimeError> {
        let (tx, rx) = mpsc::channel(16 * buffer.max(256));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let stop = Arc::new(AtomicBool::new(false));
        let (instance, role, stop2) = (instance.to_string(), role.to_string(), stop.clone());
        let thread = std::thread::spawn(move || -> Result<(), RuntimeError> {
            let made = (|| -> Result<_, RuntimeError> {
                let bus = Bus::new(&instance, &role)?;
                let all = matches!(topics, Topics::All);
                let sensor =
                    if all { Some(bus.subscriber_with_buffer::<SensorFrame>(topic::SENSOR, buffer)?) } else { None };
                let command = if all {
                    Some(bus.subscriber_with_buffer::<ActuatorCommand>(topic::COMMAND, buffer)?)
                } else {
                    None
                };
                let telemetry = bus.subscriber_with_buffer::<Telemetry>(topic::TELEMETRY, buffer)?;
                let events = bus.subscriber_with_buffer::<Event>(topic::EVENTS, buffer)?;
                let acks = if all {
                    None
                } else {
                    Some(bus.subscriber_with_buffer::<msgs::telecommand::CommandAck>(topic::COMMAND_ACK, 64)?)
                };
                let mission = Some(bus.subscriber_with_buffer::<msgs::MissionInfo>(topic::MISSION, 4)?);
                Ok((bus, sensor, command, telemetry, events, acks, mission))
            })();
            let (bus, sensor, command, telemetry, events, acks, mission) = match made {
                Ok(x) => {
                    let _ = ready_tx.send(Ok(()));
                    x
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.to_string()));
                    return Err(e);
                }
            };
            // Copied out of shared memory at once, so the publishers' slots free up.
            let mut batch = Vec::with_capacity(4 * buffer);
            while !stop2.load(Ordering::Relaxed) && !bus.terminated() {
                std::thread::sleep(Duration::from_millis(1));
                if let Some(s) = &sensor {
                    drain(s, |m| batch.push(Incoming::Sensor(m)))?;
                }
                if let Some(c) = &command {
                    drain(c, |m| batch.push(Incoming::Command(m)))?;
                }
                drain(&telemetry, |m| batch.push(Incoming::Telemetry(m)))?;
                drain(&events, |m| batch.push(Incoming::Event(m)))?;
                if let Some(a) = &acks {
                    drain(a, |m| batch.push(Incoming::Ack(m)))?;
                }
                if let Some(m) = &mission {
                    drain(m, |m| batch.push(Incoming::Mission(m)))?;
                }
                for m in batch.drain(..) {
                    if tx.blocking_send(m).is_err() {
                        return Ok(());
                    }
                }
            }
            Ok(())
        });
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self { rx, stop, thread: Some(thread) }),
            Ok(Err(e)) => Err(RuntimeError::Failed(format!("on-board bus: {e}"))),
            Err(_) => Err(RuntimeError::Thread { name: "bus", how: "ended before it subscribed" }),
        }
    }

    /// Stop the thread and report how it ended.
    pub(crate) fn finish(mut self) -> Result<(), RuntimeError> {
        self.stop.store(true, Ordering::Relaxed);
        self.rx.close();
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(RuntimeError::Thread { name: "bus", how: "panicked" }),
            None => Ok(()),
        }
    }
}

/// Where a ground loop's data comes from.
pub(crate) enum Feed {
    Bus(BusFeed),
    Zenoh(Box<Downlink>),
}

impl Feed {
    pub(crate) fn open(
        cfg: &LaunchConfig,
        zenoh: Option<&LinkConfig>,
        role: &str,
        topics: Topics,
        buffer: usize,
    ) -> Result<Self, RuntimeError> {
        match zenoh {
            Some(l) => {
                runtime::clock::catch_signals();
                let link = Downlink::new(l, &cfg.mission.instance).map_err(link_error(l))?;
                Ok(Feed::Zenoh(Box::new(link)))
            }
            None => Ok(Feed::Bus(BusFeed::start(&cfg.mission.instance, role, topics, buffer)?)),
        }
    }

    /// The next message; None once the source is gone (bus: a signal).
    pub(crate) async fn recv(&mut self) -> Option<Incoming> {
        match self {
            Feed::Bus(b) => b.rx.recv().await,
            Feed::Zenoh(d) => match d.next(mono_ns).await {
                Ok(m) => Some(m.into()),
                Err(e) => {
                    tracing::error!(error = %e, "zenoh downlink failed");
                    None
                }
            },
        }
    }

    pub(crate) fn decode_errors(&self) -> u64 {
        match self {
            Feed::Bus(_) => 0,
            Feed::Zenoh(d) => d.counters.decode_errors,
        }
    }

    pub(crate) fn finish(self) -> Result<(), RuntimeError> {
        match self {
            Feed::Bus(b) => b.finish(),
            Feed::Zenoh(_) => Ok(()),
        }
    }
}

/// A link error, named for the endpoint it concerns.
pub(crate) fn link_error(l: &LinkConfig) -> impl Fn(ground::link::LinkError) -> RuntimeError + '_ {
    move |e| RuntimeError::Link { endpoint: endpoint(l).to_string(), message: e.to_string() }
}

/// The endpoint a station connects to.
pub(crate) fn endpoint(l: &LinkConfig) -> &str {
    l.connect.first().or(l.listen.first()).map(String::as_str).unwrap_or("?")
}

pub(crate) fn describe(cfg: &LaunchConfig, zenoh: Option<&LinkConfig>) -> String {
    match zenoh {
        Some(l) => format!("zenoh {} sffr/{}", endpoint(l), cfg.mission.instance),
        None => format!("iceoryx2 sffr/{}", cfg.mission.instance),
    }
}

/// A single-threaded tokio runtime for one ground loop.
pub(crate) fn block_on<F: std::future::Future>(f: F) -> Result<F::Output, RuntimeError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(runtime::error::io("starting the tokio runtime"))?;
    Ok(rt.block_on(f))
}

/// How often a loop looks at signals and deadlines it cannot await.
pub(crate) const WATCH: Duration = Duration::from_millis(50);

/// When a ground loop is done with a mission: its END event seen, then a
/// grace for the stragglers still in flight (the one rule of every loop).
pub(crate) struct EndWatch {
    ended_at: Option<Instant>,
    grace: Duration,
}

impl EndWatch {
    pub(crate) fn new(grace: Duration) -> Self {
        Self { ended_at: None, grace }
    }

    pub(crate) fn see(&mut self, e: &msgs::messages::Event) {
        if e.kind() == Some(EventKind::MissionEnd) {
            self.ended_at.get_or_insert_with(Instant::now);
        }
    }

    pub(crate) fn over(&self) -> bool {
        self.ended_at.is_some_and(|t| t.elapsed() >= self.grace)
    }
}

/// Hand every message of `feed` to `on` until the mission ends (its END
/// event, then a short grace for stragglers), `max_seconds`, a signal, or
/// the source goes; `on`'s first error ends it.
pub(crate) fn pump(
    feed: &mut Feed,
    max_seconds: f64,
    mut on: impl FnMut(Incoming) -> Result<(), RuntimeError>,
) -> Result<Result<(), RuntimeError>, RuntimeError> {
    block_on(async {
        let deadline = tokio::time::sleep(Duration::from_secs_f64(max_seconds));
        tokio::pin!(deadline);
        let mut watch = tokio::time::interval(WATCH);
        let mut end = EndWatch::new(Duration::from_millis(300));
        loop {
            tokio::select! {
                m = feed.recv() => match m {
                    Some(m) => {
                        if let Incoming::Event(e) = &m {
                            end.see(e);
                        }
                        on(m)?
                    }
                    None => break,
                },
                _ = watch.tick() => {
                    if runtime::clock::signalled() || end.over() {
                        break;
                    }
                }
                _ = &mut deadline => break,
            }
        }
        Ok::<(), RuntimeError>(())
    })
}
