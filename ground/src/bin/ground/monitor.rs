//! `ground monitor`: the terminal view (keys command the vehicle where the
//! feed carries telecommands), or one status line a second headless.

use crate::feed::{block_on, describe, link_error, Feed, Incoming, Topics, WATCH};
use ground::link::LinkConfig;
use ground::monitor::{render, status_line, MonitorState};
use msgs::config::LaunchConfig;
use msgs::messages::topic;
use runtime::bus::Bus;
use runtime::RuntimeError;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;

/// What this station knows of its mission file's mission.
pub struct Mission {
    /// CIF's denominator (J).
    pub nominal_energy_j: Option<f64>,
    /// The robot and output layout the flight's telemetry should name.
    pub robot: msgs::messages::RobotId,
    /// The outputs' names and units.
    pub labels: reference::layout::OutputLabels,
    /// Its mission file's hash, which the flight's telemetry names.
    pub mission_hash: u64,
}

/// `ground monitor`: the terminal view when stdout is a terminal and
/// `headless` is off, else one status line per second. Ends at the
/// mission-end event, after `max_seconds`, or on q / Ctrl-C.
pub fn monitor(
    cfg: &LaunchConfig,
    zenoh: Option<&LinkConfig>,
    headless: bool,
    max_seconds: f64,
    mission: Mission,
) -> Result<MonitorState, RuntimeError> {
    let mut feed = Feed::open(cfg, zenoh, "ground", Topics::Downlink, 256)?;
    let mut st = MonitorState::new(describe(cfg, zenoh));
    st.nominal_energy_j = mission.nominal_energy_j;
    st.robot = Some(mission.robot);
    st.labels = Some(mission.labels);
    st.mission_hash = Some(mission.mission_hash);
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
            tui_loop(&mut feed, &mut st, max_seconds, uplink.as_ref()).await.map_err(RuntimeError::Terminal)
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
                Some(Incoming::Mission(m)) => st.mission(&m),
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
    Link(ground::link::CommandStation, String),
}

impl MonitorUplink {
    fn bus(instance: &str) -> Result<Self, RuntimeError> {
        let bus = Bus::new(instance, "ground-monitor-uplink")?;
        let publisher = bus.publisher(topic::TELECOMMAND)?;
        Ok(Self::Bus { bus, publisher })
    }

    fn link(l: &LinkConfig, instance: &str) -> Result<Self, RuntimeError> {
        let st = ground::link::CommandStation::new(l, instance, Duration::from_secs(10)).map_err(link_error(l))?;
        let endpoint = crate::feed::endpoint(l).to_string();
        Ok(Self::Link(st, endpoint))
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
                MonitorUplink::Link(st, endpoint) => {
                    st.send(&tc).map_err(|e| RuntimeError::Link { endpoint: endpoint.clone(), message: e.to_string() })
                }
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
                    Some(Incoming::Mission(m)) => st.mission(&m),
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
