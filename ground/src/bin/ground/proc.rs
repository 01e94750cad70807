//! The ground process shells: `ground monitor` (terminal view or headless
//! status lines), `ground record` (MCAP), `ground bridge` (iceoryx2 →
//! Zenoh). The data comes from the on-board services or, from another
//! machine, over Zenoh.

use ground::recorder::recording_metadata;
use msgs::messages::mono_ns;
use runtime::bus::{drain, Bus, Sub, RECORDER_BUFFER};
use runtime::RuntimeError;
use ground::link::{Downlink, LinkConfig, Uplink};
use ground::monitor::{render, status_line, MonitorState};
use ground::recorder::{McapRecorder, RecordStats};
use ground::Message;
use msgs::config::LaunchConfig;
use msgs::messages::{EventKind, topic, ActuatorCommand, Event, SensorFrame, Telemetry};
use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

/// A message from a [`Source`].
pub enum Incoming {
    Telemetry(Telemetry),
    Event(Event),
}

/// Where telemetry and events come from.
pub enum Source {
    Bus { bus: Bus, telemetry: Sub<Telemetry>, events: Sub<Event> },
    Zenoh(Box<Downlink>),
}

impl Source {
    /// The on-board services, or Zenoh at `zenoh` (`tcp/HOST:PORT`).
    pub fn open(cfg: &LaunchConfig, zenoh: Option<&str>, role: &str) -> Result<Self, RuntimeError> {
        match zenoh {
            Some(ep) => {
                runtime::clock::catch_signals();
                let link = Downlink::new(&LinkConfig::station(ep), &cfg.mission.instance).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
                Ok(Source::Zenoh(Box::new(link)))
            }
            None => {
                let bus = Bus::new(&cfg.mission.instance, role)?;
                let telemetry = bus.subscriber_with_buffer::<Telemetry>(topic::TELEMETRY, 256)?;
                let events = bus.subscriber_with_buffer::<Event>(topic::EVENTS, 256)?;
                Ok(Source::Bus { bus, telemetry, events })
            }
        }
    }

    pub fn describe(&self, cfg: &LaunchConfig, zenoh: Option<&str>) -> String {
        match zenoh {
            Some(ep) => format!("zenoh {ep} sffr/{}", cfg.mission.instance),
            None => format!("iceoryx2 sffr/{}", cfg.mission.instance),
        }
    }

    /// Everything waiting into `into`, oldest first (waits up to
    /// `timeout` on Zenoh, sleeps on the bus).
    pub fn poll(&mut self, timeout: Duration, into: &mut Vec<Incoming>) -> Result<(), RuntimeError> {
        match self {
            Source::Bus { telemetry, events, .. } => {
                std::thread::sleep(timeout);
                drain(telemetry, |t| into.push(Incoming::Telemetry(t)))?;
                drain(events, |e| into.push(Incoming::Event(e)))?;
            }
            Source::Zenoh(link) => {
                let mut evs = Vec::new();
                link.poll(timeout, |t| into.push(Incoming::Telemetry(t)), |e| evs.push(Incoming::Event(e)), mono_ns)
                    .map_err(|e| RuntimeError::Protocol(e.to_string()))?;
                into.append(&mut evs);
            }
        }
        Ok(())
    }

    pub fn decode_errors(&self) -> u64 {
        match self {
            Source::Bus { .. } => 0,
            Source::Zenoh(l) => l.counters.decode_errors,
        }
    }

    pub fn terminated(&self) -> bool {
        match self {
            Source::Bus { bus, .. } => bus.terminated(),
            Source::Zenoh(_) => runtime::clock::signalled(),
        }
    }
}

/// `ground monitor`: the terminal view when stdout is a terminal and
/// `headless` is off, else one status line per second. Ends at the
/// mission-end event, after `max_seconds`, or on q / Ctrl-C.
pub fn monitor(cfg: &LaunchConfig, zenoh: Option<&str>, headless: bool, max_seconds: f64, nominal_energy_j: Option<f64>) -> Result<MonitorState, RuntimeError> {
    let mut src = Source::open(cfg, zenoh, "ground")?;
    let mut st = MonitorState::new(src.describe(cfg, zenoh));
    st.nominal_energy_j = nominal_energy_j;
    if headless || !std::io::stdout().is_terminal() {
        headless_loop(&mut src, &mut st, max_seconds)?;
    } else {
        tui_loop(&mut src, &mut st, max_seconds).map_err(|e| RuntimeError::Protocol(format!("terminal: {e}")))?;
    }
    Ok(st)
}

fn headless_loop(src: &mut Source, st: &mut MonitorState, max_seconds: f64) -> Result<(), RuntimeError> {
    let start = Instant::now();
    let mut next_line = start + Duration::from_secs(1);
    while !st.ended && start.elapsed().as_secs_f64() < max_seconds && !src.terminated() {
        // Poll often (so the mission-end event is not missed), print once a second.
        let mut got = Vec::new();
        src.poll(Duration::from_millis(20), &mut got)?;
        for m in got {
            match m {
                Incoming::Telemetry(t) => st.telemetry(&t),
                Incoming::Event(e) => println!("ground: event {}", st.event(&e)),
            }
        }
        st.decode_errors = src.decode_errors();
        if Instant::now() >= next_line || st.ended {
            next_line += Duration::from_secs(1);
            println!("{}", status_line(st));
        }
    }
    Ok(())
}

fn tui_loop(src: &mut Source, st: &mut MonitorState, max_seconds: f64) -> std::io::Result<()> {
    use ground::ratatui::crossterm::event::{self as ct, Event as CtEvent, KeyCode, KeyModifiers};
    let mut terminal = ground::ratatui::init();
    let start = Instant::now();
    let result = (|| -> std::io::Result<()> {
        while start.elapsed().as_secs_f64() < max_seconds && !src.terminated() {
            let mut got = Vec::new();
            src.poll(Duration::from_millis(10), &mut got).map_err(|e| std::io::Error::other(e.to_string()))?;
            for m in got {
                match m {
                    Incoming::Telemetry(t) => st.telemetry(&t),
                    Incoming::Event(e) => {
                        st.event(&e);
                    }
                }
            }
            st.decode_errors = src.decode_errors();
            terminal.draw(|f| render(f, st))?;
            if ct::poll(Duration::from_millis(40))? {
                if let CtEvent::Key(k) = ct::read()? {
                    match k.code {
                        KeyCode::Char('q') => break,
                        KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => break,
                        KeyCode::Up => st.select_next(-1),
                        KeyCode::Down => st.select_next(1),
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    })();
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
    pub wall_s: f64,
    /// Zenoh payloads that were not our messages (counted, skipped).
    pub decode_errors: u64,
}

/// Sequence-gap accounting per topic.
#[derive(Default)]
struct Gaps {
    next: [Option<u64>; 4],
    lost: [u64; 4],
}

impl Gaps {
    fn see<T: Message>(&mut self, m: &T) {
        let i = T::TOPIC.index();
        let s = m.header().sequence;
        if let Some(n) = self.next[i] {
            if s > n {
                self.lost[i] += s - n;
            }
        }
        self.next[i] = Some(s + 1);
    }
}

fn write_or_protocol<T: Message>(rec: &mut McapRecorder<std::io::BufWriter<std::fs::File>>, gaps: &mut Gaps, m: &T) -> Result<(), RuntimeError> {
    gaps.see(m);
    rec.write(m).map_err(|e| RuntimeError::Protocol(e.to_string()))
}

/// `ground record`: every topic into `out` until the mission ends (or
/// `max_seconds`, or a signal). Over Zenoh only telemetry and events
/// exist. `ready` is called once the subscribers are up.
pub fn record(cfg: &LaunchConfig, out: &Path, zenoh: Option<&str>, max_seconds: f64, ready: impl FnOnce()) -> Result<RecordReport, RuntimeError> {
    let start = Instant::now();
    let mut gaps = Gaps::default();
    let source = match zenoh {
        Some(ep) => format!("zenoh {ep}"),
        None => "iceoryx2".to_string(),
    };
    let mut rec = McapRecorder::create(out, &recording_metadata(cfg, &source)).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
    let mut ended_at: Option<Instant> = None;
    let mut decode_errors = 0;
    // After the mission-end event, keep draining briefly for stragglers.
    let grace = Duration::from_millis(300);
    match zenoh {
        Some(_) => {
            let mut src = Source::open(cfg, zenoh, "ground_record")?;
            ready();
            let mut got = Vec::new();
            while start.elapsed().as_secs_f64() < max_seconds && !src.terminated() && ended_at.is_none_or(|t| t.elapsed() < grace) {
                got.clear();
                src.poll(Duration::from_millis(20), &mut got)?;
                decode_errors = src.decode_errors();
                for m in &got {
                    match m {
                        Incoming::Telemetry(t) => write_or_protocol(&mut rec, &mut gaps, t)?,
                        Incoming::Event(e) => {
                            if e.kind() == Some(EventKind::MissionEnd) {
                                ended_at.get_or_insert_with(Instant::now);
                            }
                            write_or_protocol(&mut rec, &mut gaps, e)?
                        }
                    }
                }
            }
        }
        None => {
            let bus = Bus::new(&cfg.mission.instance, "ground_record")?;
            let sensor = bus.subscriber_with_buffer::<SensorFrame>(topic::SENSOR, RECORDER_BUFFER)?;
            let command = bus.subscriber_with_buffer::<ActuatorCommand>(topic::COMMAND, RECORDER_BUFFER)?;
            let telemetry = bus.subscriber_with_buffer::<Telemetry>(topic::TELEMETRY, RECORDER_BUFFER)?;
            let events = bus.subscriber_with_buffer::<Event>(topic::EVENTS, RECORDER_BUFFER)?;
            ready();
            // Buffers sized once; the samples are copied out of shared
            // memory at once so the publishers' slots free up.
            let (mut fs, mut cs, mut ts, mut es) = (Vec::with_capacity(RECORDER_BUFFER), Vec::with_capacity(RECORDER_BUFFER), Vec::new(), Vec::new());
            while start.elapsed().as_secs_f64() < max_seconds && !bus.terminated() && ended_at.is_none_or(|t| t.elapsed() < grace) {
                std::thread::sleep(Duration::from_millis(1));
                drain(&sensor, |m| fs.push(m))?;
                drain(&command, |m| cs.push(m))?;
                drain(&telemetry, |m| ts.push(m))?;
                drain(&events, |m| es.push(m))?;
                for m in fs.drain(..) {
                    write_or_protocol(&mut rec, &mut gaps, &m)?;
                }
                for m in cs.drain(..) {
                    write_or_protocol(&mut rec, &mut gaps, &m)?;
                }
                for m in ts.drain(..) {
                    write_or_protocol(&mut rec, &mut gaps, &m)?;
                }
                for m in es.drain(..) {
                    if m.kind() == Some(EventKind::MissionEnd) {
                        ended_at.get_or_insert_with(Instant::now);
                    }
                    write_or_protocol(&mut rec, &mut gaps, &m)?;
                }
            }
        }
    }
    let json_bytes = rec.stats().json_bytes;
    let stats: RecordStats = rec.finish().map_err(|e| RuntimeError::Protocol(e.to_string()))?;
    let file_bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(RecordReport { messages: stats.messages, lost: gaps.lost, json_bytes, file_bytes, wall_s: start.elapsed().as_secs_f64(), decode_errors })
}

/// What `ground bridge` forwarded.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BridgeReport {
    pub telemetry: u64,
    pub events: u64,
}

/// `ground bridge`: telemetry and events from the on-board services out
/// over Zenoh, listening on `listen`, until the mission ends (+ a grace
/// for the remote side to drain), `max_seconds`, or a signal.
pub fn bridge(cfg: &LaunchConfig, listen: &str, max_seconds: f64, linger: Duration, ready: impl FnOnce()) -> Result<BridgeReport, RuntimeError> {
    let mut up = Uplink::new(&LinkConfig::bridge(listen), &cfg.mission.instance).map_err(|e| RuntimeError::Protocol(e.to_string()))?;
    let bus = Bus::new(&cfg.mission.instance, "ground_bridge")?;
    let telemetry = bus.subscriber_with_buffer::<Telemetry>(topic::TELEMETRY, 256)?;
    let events = bus.subscriber_with_buffer::<Event>(topic::EVENTS, 256)?;
    ready();
    let start = Instant::now();
    let mut rep = BridgeReport::default();
    let mut ended_at: Option<Instant> = None;
    let (mut ts, mut es) = (Vec::with_capacity(256), Vec::with_capacity(256));
    while start.elapsed().as_secs_f64() < max_seconds && !bus.terminated() && ended_at.is_none_or(|t| t.elapsed() < linger) {
        std::thread::sleep(Duration::from_millis(2));
        ts.clear();
        es.clear();
        drain(&telemetry, |t| ts.push(t))?;
        drain(&events, |e| es.push(e))?;
        let link = |e: ground::link::LinkError| RuntimeError::Protocol(e.to_string());
        for t in &ts {
            rep.telemetry += 1;
            up.telemetry(t).map_err(link)?;
        }
        for e in &es {
            rep.events += 1;
            if e.kind() == Some(EventKind::MissionEnd) {
                ended_at.get_or_insert_with(Instant::now);
            }
            up.event(e).map_err(link)?;
        }
    }
    Ok(rep)
}
