//! The ground process shells: `ground monitor` (terminal view or headless
//! status lines), `ground record` (MCAP), `ground bridge` (iceoryx2 →
//! Zenoh). Each is one async loop (`tokio::select!` over the data, the
//! terminal's keys and a tick). The on-board side is drained on a blocking
//! thread that feeds a bounded channel (iceoryx2 has no async wake-up for
//! these topics); the Zenoh side is awaited directly.

use ground::link::{Downlink, LinkConfig, Received, Uplink};
use ground::monitor::{render, status_line, MonitorState};
use ground::recorder::{recording_metadata, McapRecorder, RecordStats};
use ground::Message;
use msgs::config::LaunchConfig;
use msgs::messages::{topic, ActuatorCommand, Event, EventKind, SensorFrame, Telemetry};
use runtime::bus::{drain, Bus, RECORDER_BUFFER};
use runtime::clock::mono_ns;
use runtime::RuntimeError;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// Anything a ground loop receives.
// Plain `Copy` messages moved once from the bus to the consumer: boxing the
// large ones would only add an allocation per message.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum Incoming {
    Sensor(SensorFrame),
    Command(ActuatorCommand),
    Telemetry(Telemetry),
    Event(Event),
    Ack(msgs::telecommand::CommandAck),
}

impl From<Received> for Incoming {
    fn from(r: Received) -> Self {
        match r {
            Received::Telemetry(t) => Incoming::Telemetry(t),
            Received::Event(e) => Incoming::Event(e),
        }
    }
}

/// Which on-board topics a feeder drains.
#[derive(Clone, Copy)]
enum Topics {
    /// Telemetry and events (monitor, bridge).
    Downlink,
    /// Every topic (recorder).
    All,
}

/// The on-board services drained on a blocking thread into a channel.
struct BusFeed {
    rx: mpsc::Receiver<Incoming>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), RuntimeError>>>,
}

impl BusFeed {
    /// Subscribe (on the thread: iceoryx2 ports stay on the thread that
    /// made them); returns once the subscribers exist.
    fn start(instance: &str, role: &str, topics: Topics, buffer: usize) -> Result<Self, RuntimeError> {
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
                Ok((bus, sensor, command, telemetry, events, acks))
            })();
            let (bus, sensor, command, telemetry, events, acks) = match made {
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
            Ok(Err(e)) => Err(RuntimeError::Protocol(e)),
            Err(_) => Err(RuntimeError::Protocol("the bus thread died".into())),
        }
    }

    /// Stop the thread and report how it ended.
    fn finish(mut self) -> Result<(), RuntimeError> {
        self.stop.store(true, Ordering::Relaxed);
        self.rx.close();
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(RuntimeError::Protocol("the bus thread panicked".into())),
            None => Ok(()),
        }
    }
}

/// Where a ground loop's data comes from.
enum Feed {
    Bus(BusFeed),
    Zenoh(Box<Downlink>),
}

impl Feed {
    fn open(
        cfg: &LaunchConfig,
        zenoh: Option<&LinkConfig>,
        role: &str,
        topics: Topics,
        buffer: usize,
    ) -> Result<Self, RuntimeError> {
        match zenoh {
            Some(l) => {
                runtime::clock::catch_signals();
                let link =
                    Downlink::new(l, &cfg.mission.instance).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
                Ok(Feed::Zenoh(Box::new(link)))
            }
            None => Ok(Feed::Bus(BusFeed::start(&cfg.mission.instance, role, topics, buffer)?)),
        }
    }

    /// The next message; None once the source is gone (bus: a signal).
    async fn recv(&mut self) -> Option<Incoming> {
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

    fn decode_errors(&self) -> u64 {
        match self {
            Feed::Bus(_) => 0,
            Feed::Zenoh(d) => d.counters.decode_errors,
        }
    }

    fn finish(self) -> Result<(), RuntimeError> {
        match self {
            Feed::Bus(b) => b.finish(),
            Feed::Zenoh(_) => Ok(()),
        }
    }
}

/// The endpoint a station connects to.
fn endpoint(l: &LinkConfig) -> &str {
    l.connect.first().or(l.listen.first()).map(String::as_str).unwrap_or("?")
}

fn describe(cfg: &LaunchConfig, zenoh: Option<&LinkConfig>) -> String {
    match zenoh {
        Some(l) => format!("zenoh {} sffr/{}", endpoint(l), cfg.mission.instance),
        None => format!("iceoryx2 sffr/{}", cfg.mission.instance),
    }
}

/// A single-threaded tokio runtime for one ground loop.
fn block_on<F: std::future::Future>(f: F) -> Result<F::Output, RuntimeError> {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    Ok(rt.block_on(f))
}

/// How often a loop looks at signals and deadlines it cannot await.
const WATCH: Duration = Duration::from_millis(50);

/// `ground monitor`: the terminal view when stdout is a terminal and
/// `headless` is off, else one status line per second. Ends at the
/// mission-end event, after `max_seconds`, or on q / Ctrl-C.
pub fn monitor(
    cfg: &LaunchConfig,
    zenoh: Option<&LinkConfig>,
    headless: bool,
    max_seconds: f64,
    nominal_energy_j: Option<f64>,
) -> Result<MonitorState, RuntimeError> {
    let mut feed = Feed::open(cfg, zenoh, "ground", Topics::Downlink, 256)?;
    let mut st = MonitorState::new(describe(cfg, zenoh));
    st.nominal_energy_j = nominal_energy_j;
    let tui = !headless && std::io::stdout().is_terminal();
    // The terminal view commands (keys s, r, a + y) on board, and over a
    // link that carries telecommands (mutual TLS, or link.allow_insecure).
    let uplink = match (&feed, zenoh, tui) {
        (Feed::Bus(_), _, true) => Some(MonitorUplink::bus(&cfg.mission.instance)?),
        (Feed::Zenoh(_), Some(l), true) if l.commands => Some(MonitorUplink::link(l, &cfg.mission.instance)?),
        _ => None,
    };
    st.can_command = uplink.is_some();
    let r = block_on(async {
        if tui {
            tui_loop(&mut feed, &mut st, max_seconds, uplink.as_ref())
                .await
                .map_err(|e| RuntimeError::Protocol(format!("terminal: {e}")))
        } else {
            headless_loop(&mut feed, &mut st, max_seconds).await;
            Ok(())
        }
    })?;
    let f = feed.finish();
    r?;
    f?;
    Ok(st)
}

async fn headless_loop(feed: &mut Feed, st: &mut MonitorState, max_seconds: f64) {
    let deadline = tokio::time::sleep(Duration::from_secs_f64(max_seconds));
    tokio::pin!(deadline);
    let mut line =
        tokio::time::interval_at(tokio::time::Instant::now() + Duration::from_secs(1), Duration::from_secs(1));
    let mut watch = tokio::time::interval(WATCH);
    loop {
        tokio::select! {
            m = feed.recv() => match m {
                Some(Incoming::Telemetry(t)) => st.telemetry(&t),
                Some(Incoming::Event(e)) => println!("ground: event {}", st.event(&e)),
                Some(_) => {}
                None => break,
            },
            _ = line.tick() => {
                st.decode_errors = feed.decode_errors();
                println!("{}", status_line(st));
            }
            _ = watch.tick() => if runtime::clock::signalled() { break },
            _ = &mut deadline => break,
        }
        if st.ended {
            st.decode_errors = feed.decode_errors();
            println!("{}", status_line(st));
            break;
        }
    }
}

/// The terminal monitor's command path: its answers come back as the
/// flight's COMMAND_ACCEPTED / COMMAND_REJECTED events in the event log.
enum MonitorUplink {
    Bus { bus: Bus, publisher: runtime::bus::Pub<msgs::telecommand::Telecommand> },
    Link(ground::link::CommandStation),
}

impl MonitorUplink {
    fn bus(instance: &str) -> Result<Self, RuntimeError> {
        let bus = Bus::new(instance, "ground-monitor-uplink")?;
        let publisher = bus.publisher(topic::TELECOMMAND)?;
        Ok(Self::Bus { bus, publisher })
    }

    fn link(l: &LinkConfig, instance: &str) -> Result<Self, RuntimeError> {
        let st = ground::link::CommandStation::new(l, instance, Duration::from_secs(10))
            .map_err(|e| RuntimeError::Protocol(e.to_string()))?;
        Ok(Self::Link(st))
    }

    /// Send `kind` valid for 10 s of mission time from `now_s`; the line for the log.
    fn send(&self, kind: msgs::telecommand::CommandKind, now_s: f64) -> String {
        let req = ground::command::CommandRequest { kind, argument: 0 };
        let seq = ground::command::wall_clock_sequence();
        let sent = ground::command::build(&req, "monitor", seq, now_s, now_s + 10.0)
            .map_err(RuntimeError::Config)
            .and_then(|tc| match self {
                MonitorUplink::Bus { bus, publisher } => {
                    if bus.subscribers::<msgs::telecommand::Telecommand>(topic::TELECOMMAND)? == 0 {
                        return Err(RuntimeError::Protocol("no flight listens".into()));
                    }
                    Ok(runtime::bus::send(publisher, tc)?)
                }
                MonitorUplink::Link(st) => st.send(&tc).map_err(|e| RuntimeError::Protocol(e.to_string())),
            });
        match sent {
            Ok(()) => format!("t={now_s:8.3} s  monitor  sent {kind} #{seq}"),
            Err(e) => format!("t={now_s:8.3} s  monitor  {kind} not sent: {e}"),
        }
    }
}

async fn tui_loop(
    feed: &mut Feed,
    st: &mut MonitorState,
    max_seconds: f64,
    uplink: Option<&MonitorUplink>,
) -> std::io::Result<()> {
    use ground::ratatui::crossterm::event::{self as ct, Event as CtEvent, KeyCode, KeyEvent, KeyModifiers};
    // Keys from a blocking reader thread (crossterm's reader blocks).
    let (ktx, mut krx) = mpsc::channel::<KeyEvent>(64);
    let quit = Arc::new(AtomicBool::new(false));
    let quit2 = quit.clone();
    std::thread::spawn(move || {
        while !quit2.load(Ordering::Relaxed) {
            if let Ok(true) = ct::poll(Duration::from_millis(50)) {
                if let Ok(CtEvent::Key(k)) = ct::read() {
                    if ktx.blocking_send(k).is_err() {
                        break;
                    }
                }
            }
        }
    });
    let mut terminal = ground::ratatui::init();
    let deadline = tokio::time::sleep(Duration::from_secs_f64(max_seconds));
    tokio::pin!(deadline);
    let mut frame = tokio::time::interval(Duration::from_millis(50));
    let result = async {
        loop {
            tokio::select! {
                m = feed.recv() => match m {
                    Some(Incoming::Telemetry(t)) => st.telemetry(&t),
                    Some(Incoming::Event(e)) => {
                        st.event(&e);
                    }
                    Some(_) => {}
                    None => break,
                },
                Some(k) = krx.recv() => match k.code {
                    KeyCode::Char('q') => break,
                    KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => break,
                    KeyCode::Up => st.select_next(-1),
                    KeyCode::Down => st.select_next(1),
                    KeyCode::Char(c) => {
                        let now = st.last.map(|t| t.header.sim_time_s).unwrap_or(0.0);
                        match (st.key(c), uplink) {
                            (ground::monitor::KeyAction::Command(kind), Some(u)) => {
                                let line = u.send(kind, now);
                                st.note(line);
                            }
                            (ground::monitor::KeyAction::Note(n), _) => st.note(format!("t={now:8.3} s  monitor  {n}")),
                            _ => {}
                        }
                    }
                    _ => {}
                },
                _ = frame.tick() => {
                    st.decode_errors = feed.decode_errors();
                    terminal.draw(|f| render(f, st))?;
                    if runtime::clock::signalled() {
                        break;
                    }
                }
                _ = &mut deadline => break,
            }
        }
        Ok(())
    }
    .await;
    quit.store(true, Ordering::Relaxed);
    ground::ratatui::restore();
    result
}

/// What `ground record` saw.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct RecordReport {
    /// Messages written per topic: sensor, command, telemetry, events.
    pub messages: [u64; 4],
    /// Samples lost per topic (sequence gaps: the recorder fell behind).
    pub lost: [u64; 4],
    pub json_bytes: u64,
    pub file_bytes: u64,
    /// Messages on the 3D scene's channels (0 without `--scene`).
    pub scene_messages: u64,
    pub wall_s: f64,
    /// Zenoh payloads that were not our messages (counted, skipped).
    pub decode_errors: u64,
}

/// Sequence-gap accounting per topic. Every publisher numbers from 0, so
/// messages before the first one received are lost too (a recorder that
/// attached late, or missed the start).
#[derive(Default)]
struct Gaps {
    next: [u64; 4],
    lost: [u64; 4],
}

impl Gaps {
    fn see<T: Message>(&mut self, m: &T) {
        let i = T::TOPIC.index();
        let s = m.header().sequence;
        if s > self.next[i] {
            self.lost[i] += s - self.next[i];
        }
        self.next[i] = s + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::Gaps;
    use msgs::messages::{Header, Telemetry};

    fn tel(sequence: u64) -> Telemetry {
        Telemetry { header: Header { sequence, ..Default::default() }, ..Default::default() }
    }

    #[test]
    fn losses_before_the_first_message_and_in_gaps_are_counted() {
        let mut g = Gaps::default();
        for s in [3, 4, 7] {
            g.see(&tel(s));
        }
        // 0, 1, 2 before the first; 5, 6 in the gap; other topics untouched.
        let mut want = [0u64; 4];
        want[ground::Topic::Telemetry.index()] = 5;
        assert_eq!(g.lost, want);
    }
}

fn write_or_protocol<T: Message>(
    rec: &mut McapRecorder<std::io::BufWriter<std::fs::File>>,
    gaps: &mut Gaps,
    m: &T,
) -> Result<(), RuntimeError> {
    gaps.see(m);
    rec.write(m).map_err(|e| RuntimeError::Protocol(e.to_string()))
}

/// When a ground loop is done with a mission: its END event seen, then a
/// grace for the stragglers still in flight (the one rule of every loop).
struct EndWatch {
    ended_at: Option<Instant>,
    grace: Duration,
}

impl EndWatch {
    fn new(grace: Duration) -> Self {
        Self { ended_at: None, grace }
    }

    fn see(&mut self, e: &msgs::messages::Event) {
        if e.kind() == Some(EventKind::MissionEnd) {
            self.ended_at.get_or_insert_with(Instant::now);
        }
    }

    fn over(&self) -> bool {
        self.ended_at.is_some_and(|t| t.elapsed() >= self.grace)
    }
}

/// Hand every message of `feed` to `on` until the mission ends (its END
/// event, then a short grace for stragglers), `max_seconds`, a signal, or
/// the source goes; `on`'s first error ends it.
fn pump(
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

/// What `ground foxglove` served.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct FoxgloveReport {
    /// Messages taken off the source per topic (sensor, command, telemetry, events).
    pub messages: [u64; 4],
    /// Sequence gaps per topic (the server's feed fell behind, or started late).
    pub lost: [u64; 4],
    pub server: ground::foxglove_ws::ServerStats,
    pub wall_s: f64,
}

/// `ground foxglove`: the mission live over Foxglove's WebSocket protocol on
/// `listen` (with the 3D scene unless `scene` is None) until it ends.
pub fn foxglove(
    cfg: &LaunchConfig,
    listen: &str,
    zenoh: Option<&LinkConfig>,
    scene: Option<ground::scene::Scene>,
    scene_hz: f64,
    max_seconds: f64,
    ready: impl FnOnce(std::net::SocketAddr),
) -> Result<FoxgloveReport, RuntimeError> {
    use ground::foxglove_ws::{mission_channels, Live, Server};
    let start = Instant::now();
    let server = Server::bind(
        listen,
        &format!("sffr/{} ({})", cfg.mission.instance, describe(cfg, zenoh)),
        mission_channels(scene.is_some()),
    )
    .map_err(|e| RuntimeError::Protocol(format!("cannot listen on {listen}: {e}")))?;
    let addr = server.local_addr();
    let mut live = Live::new(server, scene, &cfg.mission.instance, scene_hz);
    let mut feed = Feed::open(cfg, zenoh, "ground_foxglove", Topics::All, RECORDER_BUFFER)?;
    ready(addr);
    let mut rep = FoxgloveReport::default();
    let mut gaps = Gaps::default();
    let served = pump(&mut feed, max_seconds, |m| {
        fn serve<T: ground::Message>(live: &mut Live, gaps: &mut Gaps, rep: &mut FoxgloveReport, m: &T) {
            gaps.see(m);
            live.message(m);
            rep.messages[T::TOPIC.index()] += 1;
        }
        match m {
            Incoming::Sensor(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Command(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Telemetry(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Event(m) => serve(&mut live, &mut gaps, &mut rep, &m),
            Incoming::Ack(_) => {}
        }
        Ok(())
    })?;
    let f = feed.finish();
    served?;
    f?;
    // Let the client threads write what is queued before the server goes.
    std::thread::sleep(Duration::from_millis(200));
    rep.server = live.server().stats();
    rep.lost = gaps.lost;
    rep.wall_s = start.elapsed().as_secs_f64();
    Ok(rep)
}

/// `ground record`: every topic into `out` until the mission ends (or
/// `max_seconds`, or a signal). Over Zenoh only telemetry and events
/// exist. `ready` is called once the subscribers are up.
pub fn record(
    cfg: &LaunchConfig,
    out: &Path,
    zenoh: Option<&LinkConfig>,
    scene: Option<ground::scene::Scene>,
    max_seconds: f64,
    ready: impl FnOnce(),
) -> Result<RecordReport, RuntimeError> {
    let start = Instant::now();
    let source = match zenoh {
        Some(l) => format!("zenoh {}", endpoint(l)),
        None => "iceoryx2".to_string(),
    };
    let meta = recording_metadata(cfg, &source);
    let rec = match scene {
        Some(scene) => McapRecorder::create_with_scene(out, &meta, scene),
        None => McapRecorder::create(out, &meta),
    };
    let mut rec = rec.map_err(|e| RuntimeError::Protocol(e.to_string()))?;
    let mut feed = Feed::open(cfg, zenoh, "ground_record", Topics::All, RECORDER_BUFFER)?;
    ready();
    let mut gaps = Gaps::default();
    let written = pump(&mut feed, max_seconds, |m| match m {
        Incoming::Sensor(m) => write_or_protocol(&mut rec, &mut gaps, &m),
        Incoming::Command(m) => write_or_protocol(&mut rec, &mut gaps, &m),
        Incoming::Telemetry(m) => write_or_protocol(&mut rec, &mut gaps, &m),
        Incoming::Event(m) => write_or_protocol(&mut rec, &mut gaps, &m),
        // The recorder keeps the four flight topics; command outcomes are in its events.
        Incoming::Ack(_) => Ok(()),
    })?;
    let decode_errors = feed.decode_errors();
    let f = feed.finish();
    written?;
    f?;
    let json_bytes = rec.stats().json_bytes;
    let stats: RecordStats = rec.finish().map_err(|e| RuntimeError::Protocol(e.to_string()))?;
    let file_bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(RecordReport {
        messages: stats.messages,
        lost: gaps.lost,
        json_bytes,
        file_bytes,
        scene_messages: stats.scene_messages,
        wall_s: start.elapsed().as_secs_f64(),
        decode_errors,
    })
}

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
    let mut up = Uplink::new(link, &cfg.mission.instance).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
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
    let link = |e: ground::link::LinkError| RuntimeError::Protocol(e.to_string());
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
                        up.telemetry(&t).map_err(link)?;
                    }
                    Some(Incoming::Event(e)) => {
                        rep.events += 1;
                        end.see(&e);
                        up.event(&e).map_err(link)?;
                    }
                    Some(Incoming::Ack(a)) => {
                        rep.acks += 1;
                        up.ack(&a).map_err(link)?;
                    }
                    Some(_) => {}
                    None => break,
                },
                c = up.next_command() => {
                    let c = c.map_err(link)?;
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
    let link = |e: ground::link::LinkError| RuntimeError::Protocol(e.to_string());
    let ep = endpoint(l);
    let st = ground::link::CommandStation::new(l, &cfg.mission.instance, o.timeout).map_err(|e| {
        RuntimeError::Protocol(format!("cannot reach the bridge at {ep} within {:.1} s ({e}): is it up, and does it accept this station's certificate?", o.timeout.as_secs_f64()))
    })?;
    let tc = o.telecommand(|| {
        st.now(o.timeout).map_err(link)?.ok_or_else(|| {
            RuntimeError::Protocol(format!("no telemetry from {ep} within {:.1} s: is the bridge up, and does it accept this station's certificate?", o.timeout.as_secs_f64()))
        })
    })?;
    let sequence = tc.header.sequence;
    st.send(&tc).map_err(link)?;
    tracing::info!(kind = o.request.kind.name(), sequence, sender = %o.sender, endpoint = ep, "telecommand sent over the link");
    st.ack(&tc.sender, sequence, o.timeout).map_err(link)?.ok_or_else(|| {
        RuntimeError::Protocol(format!("no answer to {} #{sequence} over {ep} within {:.1} s (rate limit, or the bridge does not forward commands)", o.request.kind, o.timeout.as_secs_f64()))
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
