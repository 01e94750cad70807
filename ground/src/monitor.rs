//! The live monitor: what a flight engineer keeps open during a mission.
//! [`MonitorState`] folds telemetry and events; [`render`] draws it with
//! ratatui (any backend: the terminal, or a test buffer); [`status_line`]
//! is the headless form, one line per second.

use msgs::messages::{controller, estimator, Event, EventKind, Phase, Telemetry};
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, List, ListItem, Paragraph, Row, Sparkline, Table};
use ratatui::Frame;
use runtime::stats::quantiles_text;
use std::collections::VecDeque;

/// Samples kept per output for the history columns.
pub const HISTORY: usize = 120;
/// Events kept for the log.
pub const EVENT_LOG: usize = 200;

/// Everything the monitor shows, folded from the messages.
#[derive(Clone, Debug)]
pub struct MonitorState {
    /// Where the data comes from (`iceoryx2 sffr/<inst>` or `zenoh tcp/...`).
    pub source: String,
    pub last: Option<Telemetry>,
    pub telemetry_received: u64,
    pub events_received: u64,
    /// Payloads the link could not decode (Zenoh).
    pub decode_errors: u64,
    /// |s| per output, newest last.
    /// Per output of the telemetry's robot (as many as its `s`).
    pub s_history: Vec<VecDeque<f64>>,
    pub events: VecDeque<String>,
    /// The output whose η and K are shown.
    pub selected: usize,
    pub ended: bool,
    /// The mission's nominal energy (J), if this ground station knows it:
    /// CIF so far = energy / nominal (the flight cannot know it).
    pub nominal_energy_j: Option<f64>,
    /// `a` was pressed: the next key confirms ABORT (`y`) or cancels it.
    pub confirm_abort: bool,
    /// Whether this station can command (on board, or over a TLS link); else the keys say why not.
    pub can_command: bool,
    /// WARM_RESTART events seen (the flight process died and came back),
    /// and the last one's code (its outage).
    pub restarts: u64,
    pub last_restart: Option<String>,
    /// The robot and output layout of this station's mission file.
    pub robot: Option<msgs::messages::RobotId>,
    /// The flight's, when its telemetry names another: this station's
    /// nominal (and so CIF) and output names are then not the flight's.
    pub other_robot: Option<msgs::messages::RobotId>,
    /// The hash of this station's mission file as loaded
    /// (`reference::mission::mission_hash`).
    pub mission_hash: Option<u64>,
    /// The flight's, when its telemetry names another file: this
    /// station's nominal (and so CIF) is then not the flight's mission's.
    pub other_mission: Option<u64>,
    /// The outputs' names and units, from this station's mission file.
    pub labels: Option<reference::layout::OutputLabels>,
    /// The running mission as the plant tells it on the bus
    /// ([`MonitorState::mission`]), with its labels: when the flight's
    /// telemetry names it, its nominal and names are shown whatever this
    /// station's own file says.
    pub running: Option<(msgs::MissionInfo, reference::layout::OutputLabels)>,
}

/// What a key asks of the monitor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyAction {
    Nothing,
    /// Send this command.
    Command(msgs::telecommand::CommandKind),
    /// Say this on the event log (a refusal, a cancelled ABORT).
    Note(&'static str),
}

impl MonitorState {
    pub fn new(source: impl Into<String>) -> Self {
        Self {
            source: source.into(),
            last: None,
            telemetry_received: 0,
            events_received: 0,
            decode_errors: 0,
            s_history: Vec::new(),
            events: VecDeque::with_capacity(EVENT_LOG),
            selected: 0,
            ended: false,
            nominal_energy_j: None,
            confirm_abort: false,
            can_command: false,
            restarts: 0,
            last_restart: None,
            robot: None,
            other_robot: None,
            mission_hash: None,
            other_mission: None,
            labels: None,
            running: None,
        }
    }

    /// The running mission, from the plant (refused when malformed).
    pub fn mission(&mut self, m: &msgs::MissionInfo) {
        if m.has_shape() {
            self.running = Some((*m, reference::layout::OutputLabels::from_info(m)));
        }
    }

    /// The running mission's info when the telemetry `t` is of it.
    fn running_of(&self, t: &Telemetry) -> Option<&(msgs::MissionInfo, reference::layout::OutputLabels)> {
        self.running.as_ref().filter(|(m, _)| m.mission_hash == t.mission_hash && m.header.robot == t.header.robot)
    }

    /// The command keys: `s` SAFE, `r` RESUME, `a` then `y` ABORT (any
    /// other key after `a` cancels it).
    pub fn key(&mut self, c: char) -> KeyAction {
        use msgs::telecommand::CommandKind;
        if std::mem::take(&mut self.confirm_abort) {
            return if c == 'y' { KeyAction::Command(CommandKind::Abort) } else { KeyAction::Note("ABORT cancelled") };
        }
        let kind = match c {
            's' => CommandKind::Safe,
            'r' => CommandKind::Resume,
            'a' => CommandKind::Abort,
            _ => return KeyAction::Nothing,
        };
        if !self.can_command {
            return KeyAction::Note(
                "this link carries no telecommands: watch over tls/ with [link] certificates to command",
            );
        }
        if kind == CommandKind::Abort {
            self.confirm_abort = true;
            return KeyAction::Nothing;
        }
        KeyAction::Command(kind)
    }

    /// A line of the monitor's own in the event log.
    pub fn note(&mut self, line: String) {
        if self.events.len() == EVENT_LOG {
            self.events.pop_front();
        }
        self.events.push_back(line);
    }

    /// The key help line.
    pub fn help(&self) -> &'static str {
        match (self.confirm_abort, self.can_command) {
            (true, _) => "ABORT the mission? y = yes (SAFE, then END) · any other key cancels",
            (false, true) => "q quit · ↑/↓ output for η and K · s SAFE · r RESUME · a ABORT",
            (false, false) => "q / Ctrl-C quit · ↑/↓ select output for η and K",
        }
    }

    pub fn telemetry(&mut self, t: &Telemetry) {
        self.telemetry_received += 1;
        if self.s_history.len() != t.s.len() {
            self.s_history = vec![VecDeque::with_capacity(HISTORY); t.s.len()];
        }
        for (h, &s) in self.s_history.iter_mut().zip(&t.s) {
            if h.len() == HISTORY {
                h.pop_front();
            }
            h.push_back(s.abs());
        }
        let mut t = *t;
        self.other_robot = self.robot.filter(|r| *r != t.header.robot).map(|_| t.header.robot);
        self.other_mission = self.mission_hash.filter(|h| *h != t.mission_hash).map(|_| t.mission_hash);
        let own = self.nominal_energy_j.filter(|_| self.other_robot.is_none() && self.other_mission.is_none());
        let nominal = self.running_of(&t).map(|(m, _)| m.nominal_energy_j).or(own);
        if let Some(n) = nominal.filter(|n| *n > 0.0) {
            t.cif = t.energy_j / n;
        }
        self.last = Some(t);
    }

    /// Fold an event; returns its log line.
    pub fn event(&mut self, e: &Event) -> String {
        self.events_received += 1;
        match e.kind() {
            Some(EventKind::MissionEnd) => self.ended = true,
            Some(EventKind::WarmRestart) => {
                self.restarts += 1;
                self.last_restart = Some(e.code_str().to_string());
            }
            _ => {}
        }
        let line = format!("t={:8.3} s  {}", e.header.sim_time_s, e.describe());
        if self.events.len() == EVENT_LOG {
            self.events.pop_front();
        }
        self.events.push_back(line.clone());
        line
    }

    /// CIF so far, or "—" when this station does not know the nominal
    /// energy (the flight cannot know it).
    pub fn cif_text(&self, t: &Telemetry) -> String {
        let withheld = (self.other_robot.is_some() || self.other_mission.is_some()) && self.running_of(t).is_none();
        if (self.nominal_energy_j.is_none() || withheld) && self.running_of(t).is_none() && t.cif == 0.0 {
            "—".into()
        } else {
            format!("{:.3}", t.cif)
        }
    }

    /// What differs between the flight's mission and this station's, if
    /// anything: shown on the header and the status line, never hidden.
    pub fn mismatch_text(&self) -> Option<String> {
        let from_bus = self.last.as_ref().and_then(|t| self.running_of(t)).is_some();
        if let (Some(theirs), Some(ours)) = (self.other_robot, self.robot) {
            let what = if from_bus {
                "CIF and names the running mission's (from the plant)"
            } else {
                "CIF and names withheld"
            };
            return Some(format!("MISMATCH: the flight flies {theirs}, this station's mission file {ours}: {what}"));
        }
        let (theirs, ours) = (self.other_mission?, self.mission_hash?);
        let what = if from_bus { "CIF the running mission's (from the plant)" } else { "CIF withheld" };
        Some(format!(
            "MISMATCH: the flight flies mission file {theirs:016x}, this station's is {ours:016x} (another file or --set): {what}"
        ))
    }

    /// The end-effectors' distances to their grasp points, or "—" before
    /// release (there is no grasp error yet).
    pub fn ee_text(t: &Telemetry) -> String {
        if !t.ee_error_m.iter().any(|&e| e > 0.0) {
            return "—".into();
        }
        let each: Vec<String> = t.ee_error_m.iter().map(|e| format!("{e:.2e}")).collect();
        format!("[{}] m", each.join(", "))
    }

    pub fn select_next(&mut self, step: isize) {
        let n = self.s_history.len().max(1) as isize;
        self.selected = (self.selected as isize + step).rem_euclid(n) as usize;
    }

    /// Output `i`'s label and unit: the mission file's, unless the flight
    /// flies another robot (then only its number).
    fn label(&self, i: usize) -> (String, &str) {
        let running = self.last.as_ref().and_then(|t| self.running_of(t)).map(|(_, l)| l);
        let own = self.labels.as_ref().filter(|_| self.other_robot.is_none());
        match running.or(own) {
            Some(l) if i < l.names.len() => (l.names[i].clone(), l.units[i].as_str()),
            _ => (format!("q̂{}", i + 1), ""),
        }
    }
}

/// Eight-level text sparkline of `v` on a log scale (|s| spans decades).
pub fn text_sparkline(v: &VecDeque<f64>, width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let tail: Vec<f64> = v.iter().rev().take(width).rev().copied().collect();
    let logs: Vec<f64> = tail.iter().map(|x| x.max(1e-12).log10()).collect();
    let (lo, hi) = logs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    logs.iter()
        .map(|&x| {
            let f = if hi - lo > 1e-9 { (x - lo) / (hi - lo) } else { 0.0 };
            BARS[((f * 7.0).round() as usize).min(7)]
        })
        .collect()
}

/// The headless status line.
pub fn status_line(st: &MonitorState) -> String {
    match &st.last {
        None => format!("ground: waiting for telemetry ({})", st.source),
        Some(t) if st.running_of(t).is_none() && st.mismatch_text().is_some() => {
            format!("ground: {}", st.mismatch_text().unwrap_or_default())
        }
        Some(t) => {
            let l = &t.loop_stats;
            let s2c = l.sensor_to_command_us;
            let emax = t.outputs.iter().zip(&t.desired).map(|(y, d)| (y - d).abs()).fold(0.0, f64::max);
            let note = st.mismatch_text().map(|m| format!("{m} | ")).unwrap_or_default();
            format!(
                "ground: {note}t={:7.2} s {} {} {}/{} energy={:.4} J CIF={} |e|max={:.2e} ee={} cycles={} misses={} wake p99={} µs compute p99={} µs law p99={} µs worst phase={} sensor age p99={} µs sensor→command p50/p99/max={} µs frames={} rejected={} gaps={} restarts={} telemetry={} decode_errors={}",
                t.header.sim_time_s,
                Phase::name_of(t.phase),
                if t.safe != 0 { "SAFE" } else { "NOMINAL" },
                controller::name(t.controller),
                estimator::name(t.estimator),
                t.energy_j,
                st.cif_text(t),
                emax,
                MonitorState::ee_text(t),
                l.cycles,
                l.deadline_misses,
                quantiles_text(&l.wakeup_us, &[l.wakeup_us.p99], 0),
                quantiles_text(&l.compute_us, &[l.compute_us.p99], 1),
                quantiles_text(&l.law_us, &[l.law_us.p99], 1),
                runtime::stats::worst_phase_text(l),
                quantiles_text(&l.sensor_age_us, &[l.sensor_age_us.p99], 0),
                quantiles_text(&s2c, &[s2c.p50, s2c.p99, s2c.max], 0),
                t.sensor_frames,
                t.sensor_rejected,
                t.sensor_gaps,
                st.restarts,
                st.telemetry_received,
                st.decode_errors
            )
        }
    }
}

/// Draw the monitor into `area` of `f`.
pub fn render(f: &mut Frame, st: &MonitorState) {
    let area = f.area();
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(4), Constraint::Min(18), Constraint::Length(8), Constraint::Length(1)])
        .split(area);
    render_header(f, rows[0], st);
    let mid = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(58), Constraint::Percentage(42)])
        .split(rows[1]);
    render_outputs(f, mid[0], st);
    let right = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(6), Constraint::Length(10), Constraint::Min(5)])
        .split(mid[1]);
    render_selected(f, right[0], st);
    render_loop(f, right[1], st);
    render_link(f, right[2], st);
    let items: Vec<ListItem> = st
        .events
        .iter()
        .rev()
        .take(rows[2].height.saturating_sub(2) as usize)
        .map(|l| ListItem::new(l.as_str()))
        .collect();
    f.render_widget(
        List::new(items).block(Block::default().borders(Borders::ALL).title(" events (newest first) ")),
        rows[2],
    );
    f.render_widget(Paragraph::new(st.help()), rows[3]);
}

fn render_header(f: &mut Frame, area: Rect, st: &MonitorState) {
    let block = Block::default().borders(Borders::ALL).title(format!(" SFFR mission · {} ", st.source));
    let lines = match &st.last {
        None => vec![Line::from("waiting for telemetry…")],
        Some(t) => {
            let mode = if t.safe != 0 {
                Span::styled(" SAFE ", Style::default().fg(Color::Black).bg(Color::Red).add_modifier(Modifier::BOLD))
            } else {
                Span::styled(" NOMINAL ", Style::default().fg(Color::Black).bg(Color::Green))
            };
            vec![
                Line::from(vec![
                    Span::raw(format!("phase {:<8} t = {:8.2} s  ", Phase::name_of(t.phase), t.header.sim_time_s)),
                    mode,
                    Span::raw(format!(
                        "  controller {} · estimator {}{}",
                        controller::name(t.controller).to_uppercase(),
                        estimator::name(t.estimator),
                        if st.ended { " · MISSION ENDED" } else { "" }
                    )),
                ]),
                match st.mismatch_text() {
                    Some(m) => Line::from(Span::styled(m, Style::default().fg(Color::Black).bg(Color::Yellow))),
                    None => Line::from(format!(
                        "energy {:.4} J   CIF {}   EE→grasp {}   estimator resets {}",
                        t.energy_j,
                        st.cif_text(t),
                        MonitorState::ee_text(t),
                        t.estimator_resets
                    )),
                },
            ]
        }
    };
    f.render_widget(Paragraph::new(lines).block(block), area);
}

fn render_outputs(f: &mut Frame, area: Rect, st: &MonitorState) {
    let width = area.width.saturating_sub(40).clamp(4, 40) as usize;
    let rows: Vec<Row> = (0..st.s_history.len())
        .map(|i| {
            let (e, s) = st.last.map(|t| (t.outputs[i] - t.desired[i], t.s[i])).unwrap_or((0.0, 0.0));
            let style =
                if i == st.selected { Style::default().add_modifier(Modifier::REVERSED) } else { Style::default() };
            let (name, unit) = st.label(i);
            Row::new(vec![
                format!("{:>2}", i + 1),
                name,
                format!("{:>10.2e} {}", e, unit),
                format!("{:>9.2e}", s.abs()),
                text_sparkline(&st.s_history[i], width),
            ])
            .style(style)
        })
        .collect();
    let table = Table::new(
        rows,
        [
            Constraint::Length(2),
            Constraint::Length(7),
            Constraint::Length(14), // "{:>10.2e} {unit}"
            Constraint::Length(9),
            Constraint::Min(4),
        ],
    )
    .header(
        Row::new(vec!["#", "output", "error e", "|s|", "|s| history (log)"])
            .style(Style::default().add_modifier(Modifier::BOLD)),
    )
    .block(Block::default().borders(Borders::ALL).title(" tracking "));
    f.render_widget(table, area);
}

fn render_selected(f: &mut Frame, area: Rect, st: &MonitorState) {
    let i = st.selected;
    let (eta, k) = st.last.map(|t| (t.eta[i], t.k[i])).unwrap_or((0.0, 0.0));
    let block = Block::default().borders(Borders::ALL).title(format!(
        " output {} {}: η {:.3e} · K {:.3e} ",
        i + 1,
        st.label(i).0,
        eta,
        k
    ));
    // Sparkline wants integers: |s| in log decades above 1e-12.
    let data: Vec<u64> =
        st.s_history[i].iter().map(|x| ((x.max(1e-12).log10() + 12.0) * 10.0).max(0.0) as u64).collect();
    let tail = &data[data.len().saturating_sub(area.width.saturating_sub(2) as usize)..];
    f.render_widget(Sparkline::default().block(block).data(tail), area);
}

fn render_loop(f: &mut Frame, area: Rect, st: &MonitorState) {
    let lines: Vec<Line> = match &st.last {
        None => vec![],
        Some(t) => {
            let l = &t.loop_stats;
            vec![
                Line::from(format!(
                    "cycles {}  misses {} (skipped periods {})",
                    l.cycles, l.deadline_misses, l.skipped_cycles
                )),
                Line::from(format!(
                    "wake-up p99 {} µs  max {} µs",
                    quantiles_text(&l.wakeup_us, &[l.wakeup_us.p99], 0),
                    quantiles_text(&l.wakeup_us, &[l.wakeup_us.max], 0)
                )),
                Line::from(format!(
                    "compute p50 {} µs  p99 {} µs (law p50 {})",
                    quantiles_text(&l.compute_us, &[l.compute_us.p50], 1),
                    quantiles_text(&l.compute_us, &[l.compute_us.p99], 1),
                    quantiles_text(&l.law_us, &[l.law_us.p50], 1)
                )),
                Line::from(format!(
                    "response p99 {} µs  max {} µs at cycle {}",
                    quantiles_text(&l.response_us, &[l.response_us.p99], 0),
                    quantiles_text(&l.response_us, &[l.response_us.max], 0),
                    l.response_worst.cycle
                )),
                Line::from(format!("worst phase {}", runtime::stats::worst_phase_text(l))),
                Line::from(format!(
                    "frame wait p99 {} µs  sensor age p99 {} µs",
                    quantiles_text(&l.frame_wait_us, &[l.frame_wait_us.p99], 0),
                    quantiles_text(&l.sensor_age_us, &[l.sensor_age_us.p99], 0)
                )),
                Line::from(format!(
                    "sensor→command p50/p99/max {} µs",
                    quantiles_text(
                        &l.sensor_to_command_us,
                        &[l.sensor_to_command_us.p50, l.sensor_to_command_us.p99, l.sensor_to_command_us.max],
                        0
                    )
                )),
                Line::from(format!(
                    "SAFE entries {}  restarts {}{}",
                    t.safe_entries,
                    st.restarts,
                    // The last one's outage (its code's first clause).
                    st.last_restart
                        .as_deref()
                        .and_then(|c| c.split(',').next())
                        .map(|c| format!(": {c}"))
                        .unwrap_or_default()
                )),
            ]
        }
    };
    f.render_widget(Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(" flight loop ")), area);
}

fn render_link(f: &mut Frame, area: Rect, st: &MonitorState) {
    let mut lines = vec![Line::from(format!(
        "telemetry {}  events {}  decode errors {}",
        st.telemetry_received, st.events_received, st.decode_errors
    ))];
    if let Some(t) = &st.last {
        lines.push(Line::from(format!(
            "sensor frames {}  rejected {}  gaps {}  duplicates {}",
            t.sensor_frames, t.sensor_rejected, t.sensor_gaps, t.sensor_duplicates
        )));
    }
    f.render_widget(Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(" link ")), area);
}

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::messages::{Header, Percentiles};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    #[test]
    fn command_keys_need_the_on_board_link_and_abort_needs_a_yes() {
        use msgs::telecommand::CommandKind;
        let mut st = MonitorState::new("zenoh");
        assert!(matches!(st.key('s'), KeyAction::Note(n) if n.contains("no telecommands")));
        st.can_command = true;
        assert_eq!(st.key('s'), KeyAction::Command(CommandKind::Safe));
        assert_eq!(st.key('r'), KeyAction::Command(CommandKind::Resume));
        assert_eq!(st.key('x'), KeyAction::Nothing);
        assert_eq!(st.key('a'), KeyAction::Nothing);
        assert!(st.help().starts_with("ABORT the mission?"));
        assert_eq!(st.key('n'), KeyAction::Note("ABORT cancelled"));
        assert_eq!(st.key('y'), KeyAction::Nothing, "a y without an a first does nothing");
        st.key('a');
        assert_eq!(st.key('y'), KeyAction::Command(CommandKind::Abort));
        assert!(st.help().contains("s SAFE"));
    }

    fn telemetry(t: f64) -> Telemetry {
        let mut tel = Telemetry {
            header: Header { sim_time_s: t, ..Default::default() },
            ..Telemetry::zeroed(msgs::Dims::new(8, 2).unwrap())
        };
        tel.phase = Phase::Reach.code();
        tel.controller = 0;
        tel.cif = 1.3504;
        tel.energy_j = 0.0123;
        tel.loop_stats.cycles = 40_000;
        tel.loop_stats.deadline_misses = 3;
        tel.loop_stats.wakeup_us = Percentiles { p99: 157.0, samples: 40_000, ..Default::default() };
        tel.loop_stats.compute_us = Percentiles { p50: 41.5, samples: 40_000, ..Default::default() };
        tel.loop_stats.law_us = Percentiles { p50: 31.3, p99: 62.5, samples: 40_000, ..Default::default() };
        tel.ee_error_m = [1.5e-5, 2.5e-5].into();
        let s: [f64; 14] = std::array::from_fn(|i| 1e-6 * (i as f64 + 1.0) * (1.0 + (t * 3.0).sin()));
        tel.s = s.into();
        tel.desired[6] = 0.5;
        tel.outputs[6] = 0.5 + 2e-5;
        tel
    }

    fn screen(st: &MonitorState) -> String {
        let mut term = Terminal::new(TestBackend::new(120, 40)).unwrap();
        term.draw(|f| render(f, st)).unwrap();
        let buf = term.backend().buffer().clone();
        (0..buf.area.height)
            .map(|y| (0..buf.area.width).map(|x| buf[(x, y)].symbol().to_string()).collect::<String>())
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Telemetry of another robot than this station's mission file: CIF
    /// from this file's nominal and the output names are withheld, and the
    /// header and status line say why; the same robot gets CIF.
    #[test]
    fn a_flight_of_another_robot_is_shown_as_a_mismatch_never_scored() {
        use msgs::messages::RobotId;
        let ours = RobotId { dof: 14, joints: 8, end_effectors: 2, layout_crc: 0x1111_1111 };
        let theirs = RobotId { layout_crc: 0x2222_2222, ..ours };
        let mut st = MonitorState::new("iceoryx2 sffr/test");
        st.robot = Some(ours);
        st.nominal_energy_j = Some(0.01);
        let mut t = telemetry(41.0);
        t.cif = 0.0;
        t.header.robot = theirs;
        st.telemetry(&t);
        assert_eq!(st.cif_text(st.last.as_ref().unwrap()), "—");
        let line = status_line(&st);
        assert!(line.starts_with("ground: MISMATCH: the flight flies a 14-DOF robot (layout 22222222), this station's mission file a 14-DOF robot (layout 11111111)"), "{line}");
        assert!(screen(&st).contains("MISMATCH: the flight flies"));
        t.header.robot = ours;
        st.telemetry(&t);
        assert_eq!(st.mismatch_text(), None);
        assert_eq!(st.cif_text(st.last.as_ref().unwrap()), "1.230", "energy 0.0123 J over a 0.01 J nominal");
        // The same robot on another mission file (e.g. another duration):
        // this station's nominal is not the flight's mission's.
        st.mission_hash = Some(0xaaaa);
        t.mission_hash = 0xbbbb;
        st.telemetry(&t);
        assert_eq!(st.cif_text(st.last.as_ref().unwrap()), "—");
        let line = status_line(&st);
        assert!(
            line.contains(
                "MISMATCH: the flight flies mission file 000000000000bbbb, this station's is 000000000000aaaa"
            ),
            "{line}"
        );
        t.mission_hash = 0xaaaa;
        st.telemetry(&t);
        assert_eq!((st.mismatch_text(), st.cif_text(st.last.as_ref().unwrap()).as_str()), (None, "1.230"));
    }

    #[test]
    fn the_view_shows_phase_misses_and_cif() {
        let mut st = MonitorState::new("iceoryx2 sffr/test");
        let cfg = msgs::LaunchConfig::default();
        st.labels = Some(reference::Layout::new(&cfg, &dynamics::Model::sffr14()).unwrap().labels());
        for k in 0..200 {
            st.telemetry(&telemetry(40.0 + k as f64 * 0.025));
        }
        st.event(&Event::new(
            Header { sim_time_s: 41.0, ..Default::default() },
            EventKind::SafeEntered,
            "stale_sensors",
        ));
        st.event(&Event::new(
            Header { sim_time_s: 41.5, ..Default::default() },
            EventKind::WarmRestart,
            "outage 87 ms, 21 frames missed",
        ));
        let s = screen(&st);
        assert!(s.contains("SAFE entries 0  restarts 1: outage 87 ms"), "{s}");
        assert!(s.contains("WARM_RESTART"), "{s}");
        assert!(s.contains("phase REACH"), "{s}");
        assert!(s.contains("misses 3"), "{s}");
        assert!(s.contains("CIF 1.350"), "{s}");
        assert!(s.contains("controller RSMC"), "{s}");
        assert!(s.contains("SAFE_ENTERED"), "{s}");
        assert!(s.contains("EE1 x"), "{s}");
        assert!(s.contains("2.00e-5 m"), "{s}");
        assert!(s.contains("wake-up p99 157 µs"), "{s}");
        assert!(s.contains("compute p50 41.5 µs") && s.contains("(law p50 31.3)"), "{s}");
    }

    #[test]
    fn selection_wraps_and_the_headless_line_has_the_figures() {
        let mut st = MonitorState::new("zenoh tcp/127.0.0.1:1");
        assert!(status_line(&st).contains("waiting"));
        st.telemetry(&telemetry(1.0));
        st.select_next(-1);
        assert_eq!(st.selected, 13);
        st.select_next(2);
        assert_eq!(st.selected, 1);
        let l = status_line(&st);
        assert!(l.contains("REACH") && l.contains("CIF=1.350") && l.contains("misses=3"), "{l}");
        assert!(l.contains("law p99=62.5 µs") && l.contains("ee=[1.50e-5, 2.50e-5] m"), "{l}");
    }

    /// What was not measured or is not defined yet reads "—", never 0: a
    /// lockstep loop's wake-up and sensor age, the grasp error before
    /// release, CIF without the nominal.
    #[test]
    fn figures_not_measured_or_not_defined_yet_are_dashes() {
        let mut tel = telemetry(1.0);
        tel.cif = 0.0;
        tel.ee_error_m = [0.0; 2].into();
        tel.loop_stats.wakeup_us = Percentiles::default();
        let mut st = MonitorState::new("iceoryx2 sffr/test");
        st.telemetry(&tel);
        let l = status_line(&st);
        for want in ["CIF=—", "ee=—", "wake p99=— µs", "sensor age p99=— µs", "compute p99=0.0 µs"] {
            assert!(l.contains(want), "{want}: {l}");
        }
        let s = screen(&st);
        assert!(s.contains("EE→grasp —") && s.contains("wake-up p99 — µs"), "{s}");
        let line = runtime::stats::loop_line(&tel.loop_stats);
        assert!(
            line.contains("wake-up p50/p99/p99.9/max — µs") && line.contains("compute p50/p99 41.5/0.0 µs"),
            "{line}"
        );
    }

    #[test]
    fn sparkline_is_as_wide_as_asked() {
        let v: VecDeque<f64> = (0..50).map(|k| 10f64.powi(-(k % 7))).collect();
        assert_eq!(text_sparkline(&v, 20).chars().count(), 20);
        assert_eq!(text_sparkline(&VecDeque::new(), 20), "");
    }
}
