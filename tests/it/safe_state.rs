//! The flight application's safety logic in one process, cycle by cycle:
//! frame validation at each bound, the sensor link's counters, and the
//! SAFE state machine (stale sensors → zero command, back on the next
//! valid frame), driven with frames from the simulated plant and every
//! message the application sends kept for inspection. The same code runs
//! in the `flight` binary (tests/it/faults.rs tests it across processes).

use flight::app::{
    frame_is_valid, FlightApp, FlightPorts, Link, Outcome, MAX_POSITION_M, MAX_QUAT_NORM_ERROR, MAX_RATE,
};
use msgs::messages::{ActuatorCommand, Event, EventKind, LoopStats, Mode, SensorFrame, Telemetry, SCHEMA_VERSION};
use msgs::Bounded;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use std::path::Path;

#[derive(Default)]
struct Sent {
    commands: Vec<ActuatorCommand>,
    telemetry: Vec<Telemetry>,
    events: Vec<Event>,
    acks: Vec<msgs::telecommand::CommandAck>,
}

impl FlightPorts for Sent {
    type Error = std::convert::Infallible;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), Self::Error> {
        self.commands.push(*c);
        Ok(())
    }
    fn telemetry(&mut self, t: &Telemetry) -> Result<(), Self::Error> {
        self.telemetry.push(*t);
        Ok(())
    }
    fn event(&mut self, e: &Event) -> Result<(), Self::Error> {
        self.events.push(*e);
        Ok(())
    }
    fn ack(&mut self, a: &msgs::telecommand::CommandAck) -> Result<(), Self::Error> {
        self.acks.push(*a);
        Ok(())
    }
}

impl Sent {
    fn kinds(&self) -> Vec<EventKind> {
        self.events.iter().filter_map(|e| e.kind()).collect()
    }
}

struct Mission {
    plant: plant::SimPlant,
    app: FlightApp,
    sent: Sent,
    cfg: msgs::LaunchConfig,
}

fn mission(sets: &[&str]) -> Mission {
    mission_timed(sets, false)
}

fn mission_timed(sets: &[&str], timing: bool) -> Mission {
    let base = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let cfg = msgs::LaunchConfig::load(&base.join("launch.toml"), &sets).unwrap();
    let mut plant = plant::SimPlant::new(&cfg, base).unwrap();
    let frame = plant.frame(&[0.0; N]);
    let model = reference::robot::flight_model(&cfg, base).unwrap();
    let mut link = Link::for_robot(model.layout.robot);
    let first = link.take(&[frame]).expect("first frame valid");
    let mut app = FlightApp::new(&cfg, model, link, first, timing).unwrap();
    let mut sent = Sent::default();
    app.start(&mut sent).unwrap();
    Mission { plant, app, sent, cfg }
}

impl Mission {
    /// One cycle on `frame` (None: nothing came); the plant applies what
    /// was commanded (holding the last command when none came).
    fn cycle(&mut self, frame: Option<SensorFrame>) -> (Outcome, Option<ActuatorCommand>) {
        let newest = frame.and_then(|f| self.app.link.take(&[f]));
        self.cycle_on(newest)
    }

    /// One cycle on a frame the link already took.
    fn cycle_on(&mut self, newest: Option<SensorFrame>) -> (Outcome, Option<ActuatorCommand>) {
        let before = self.sent.commands.len();
        let out = self.app.cycle(newest, &mut self.sent, LoopStats::default).unwrap();
        let cmd = self.sent.commands.get(before).copied();
        (out, cmd)
    }

    /// The plant's next frame after applying `cmd` (zeros if none).
    fn advance(&mut self, cmd: Option<ActuatorCommand>) -> SensorFrame {
        let u = cmd.map(|c| self.plant.admit(&c)).unwrap_or_else(|| self.plant.zero());
        let applied = self.plant.advance_period(&u).unwrap();
        self.plant.frame(&applied)
    }

    /// `n` nominal cycles; returns the next frame.
    /// `n` nominal cycles from the start (the first on the frame the
    /// application was built from); returns the next frame.
    fn fly(&mut self, n: usize) -> SensorFrame {
        let (_, cmd) = self.cycle_on(Some(*self.app.frame()));
        let mut next = self.advance(cmd);
        for _ in 1..n {
            let (_, cmd) = self.cycle(Some(next));
            next = self.advance(cmd);
        }
        next
    }
}

fn a_frame() -> SensorFrame {
    let m = mission(&["mission.duration_s=1"]);
    *m.app.frame()
}

#[test]
fn each_validity_rule_rejects_at_its_bound_and_accepts_inside() {
    let good = a_frame();
    assert!(frame_is_valid(&good));
    let check = |edit: &dyn Fn(&mut SensorFrame), valid: bool, what: &str| {
        let mut f = good;
        edit(&mut f);
        assert_eq!(frame_is_valid(&f), valid, "{what}");
    };
    check(&|f| f.header.schema_version = SCHEMA_VERSION + 1, false, "foreign schema");
    check(&|f| f.header.sim_time_s = f64::NAN, false, "NaN time");
    check(&|f| f.header.sim_time_s = f64::INFINITY, false, "infinite time");
    check(&|f| f.measurement.joint_angle_rad[4] = f64::NAN, false, "NaN joint angle");
    check(&|f| f.measurement.target_rel_velocity_mps[1] = f64::NEG_INFINITY, false, "-Inf target velocity");
    // Every array of the header's robot's size, nothing past it.
    let joints = good.measurement.joint_angle_rad.len();
    check(&|f| f.measurement.joint_angle_rad = Bounded::zeroed(joints - 1).unwrap(), false, "a joint short");
    check(&|f| f.measurement.applied = Bounded::zeroed(joints + 7).unwrap(), false, "applied one long");
    check(&|f| f.energy_per_actuator_j = Bounded::default(), false, "no energies");
    check(&|f| f.measurement.ee_position_m = Bounded::zeroed(1).unwrap(), false, "an end-effector short");
    check(&|f| f.header.robot.joints += 1, false, "a header of one joint more");
    // Positions: the base's and the target's, at the 1 km bound.
    check(&|f| f.measurement.base_position_m[0] = MAX_POSITION_M, true, "base at the bound");
    check(&|f| f.measurement.base_position_m[0] = -MAX_POSITION_M * (1.0 + 1e-12), false, "base beyond");
    check(&|f| f.measurement.target_rel_position_m[2] = MAX_POSITION_M, true, "target at the bound");
    check(&|f| f.measurement.target_rel_position_m[2] = MAX_POSITION_M * (1.0 + 1e-12), false, "target beyond");
    // Rates: the base twist's and the joints', at 100.
    check(&|f| f.measurement.base_twist[5] = -MAX_RATE, true, "twist at the bound");
    check(&|f| f.measurement.base_twist[5] = MAX_RATE * (1.0 + 1e-12), false, "twist beyond");
    check(&|f| f.measurement.joint_rate_radps[0] = MAX_RATE, true, "joint rate at the bound");
    check(&|f| f.measurement.joint_rate_radps[0] = -MAX_RATE * (1.0 + 1e-12), false, "joint rate beyond");
    // The quaternion's norm within 1e-3 of 1.
    let scale = |s: f64| move |f: &mut SensorFrame| f.measurement.base_quat_xyzw.iter_mut().for_each(|q| *q *= s);
    check(&scale(1.0 + 0.9 * MAX_QUAT_NORM_ERROR), true, "norm 1 + 0.9e-3");
    check(&scale(1.0 - 0.9 * MAX_QUAT_NORM_ERROR), true, "norm 1 − 0.9e-3");
    check(&scale(1.0 + 1.1 * MAX_QUAT_NORM_ERROR), false, "norm 1 + 1.1e-3");
    check(&scale(1.0 - 1.1 * MAX_QUAT_NORM_ERROR), false, "norm 1 − 1.1e-3");
}

#[test]
fn the_link_counts_frames_rejects_duplicates_and_gaps_exactly() {
    let good = a_frame();
    let at = |seq: u64| {
        let mut f = good;
        f.header.sequence = seq;
        f
    };
    let mut bad = at(9);
    bad.measurement.base_twist[0] = f64::NAN;
    let mut link = Link::for_robot(good.header.robot);
    assert_eq!(link.take(&[at(0)]).map(|f| f.header.sequence), Some(0));
    // Oldest first; the newest valid new one is taken.
    assert_eq!(link.take(&[at(1), at(2), at(3)]).map(|f| f.header.sequence), Some(3));
    assert_eq!(link.take(&[at(3), at(2)]), None, "a repeat and an older one");
    assert_eq!(link.take(&[bad]), None, "an invalid one");
    assert_eq!(link.take(&[at(8)]).map(|f| f.header.sequence), Some(8), "4..=7 lost");
    assert_eq!(link.take(&[]), None);
    assert_eq!((link.frames, link.rejected, link.duplicates, link.gaps), (8, 1, 2, 4));
    // An invalid frame does not move the sequence: the next one is no gap.
    assert_eq!(link.take(&[at(9)]).map(|f| f.header.sequence), Some(9));
    assert_eq!(link.gaps, 4);
}

/// Mid-mission, a frame naming another robot is dropped and counted like
/// any invalid one (its arrays mean something else): no command flies on
/// it, and the next frame of this robot does.
#[test]
fn a_frame_of_another_robot_mid_mission_is_dropped_and_counted() {
    let mut m = mission(&["mission.duration_s=1"]);
    let next = m.fly(10);
    let mut other = next;
    other.header.robot.layout_crc ^= 1;
    let rejected = m.app.link.rejected;
    let (_, cmd) = m.cycle(Some(other));
    assert!(cmd.is_none(), "a command flew on another robot's frame: {cmd:?}");
    assert_eq!(m.app.link.rejected, rejected + 1);
    let (_, cmd) = m.cycle(Some(next));
    assert!(cmd.is_some_and(|c| c.mode == Mode::Normal.code()), "the next frame of this robot flies");
}

/// Below the stale limit a missing frame holds the last command (nothing
/// is sent); at the limit SAFE sends exactly zero, once an event, every
/// cycle a SAFE command and telemetry showing the zero really sent; the
/// next valid frame leaves SAFE with an event and a NORMAL command.
#[test]
fn stale_sensors_enter_safe_at_the_limit_with_zero_commands_and_leave_on_a_frame() {
    let mut m = mission(&["mission.duration_s=4"]);
    let limit = m.cfg.runtime.stale_cycles as usize;
    let next = m.fly(300);
    let nominal = m.sent.commands.last().copied().unwrap();
    assert_eq!(nominal.mode, Mode::Normal.code());
    assert!(nominal.command.iter().any(|&u| u != 0.0), "the mission actuates");
    assert!(!m.sent.kinds().contains(&EventKind::SafeEntered));
    for k in 1..limit {
        let tel = m.sent.telemetry.len();
        let (out, cmd) = m.cycle(None);
        assert_eq!(out, Outcome::Continue);
        assert!(cmd.is_none(), "stale cycle {k} < {limit}: the last command is held");
        assert_eq!(m.sent.telemetry.len(), tel + 1, "telemetry on every stale cycle: the ground sees the outage");
    }
    let tel_before = m.sent.telemetry.len();
    for k in 0..5 {
        let (_, cmd) = m.cycle(None);
        let cmd = cmd.expect("SAFE sends a command every cycle");
        assert_eq!(cmd.mode, Mode::Safe.code(), "stale cycle {}", limit + k);
        assert!(cmd.command.iter().all(|&u| u == 0.0), "SAFE sends zero: {:?}", cmd.command);
        let t = m.sent.telemetry.last().unwrap();
        assert_eq!(t.safe, 1);
        assert!(t.command.iter().all(|&u| u == 0.0), "telemetry shows the zero really sent");
    }
    assert_eq!(m.sent.telemetry.len() - tel_before, 5, "telemetry every SAFE cycle");
    assert_eq!(m.sent.kinds().iter().filter(|k| **k == EventKind::SafeEntered).count(), 1, "one SAFE_ENTERED");
    let t = m.sent.telemetry.last().unwrap();
    assert_eq!(t.safe_entries, 1);
    assert_eq!(t.safe_entered_cycle - t.last_frame_cycle, limit as u64);
    // An invalid frame does not end SAFE.
    let mut bad = next;
    bad.measurement.base_position_m[0] = 2.0 * MAX_POSITION_M;
    let (_, cmd) = m.cycle(Some(bad));
    assert_eq!(cmd.unwrap().mode, Mode::Safe.code());
    // A valid one does.
    let (_, cmd) = m.cycle(Some(next));
    let cmd = cmd.unwrap();
    assert_eq!(cmd.mode, Mode::Normal.code());
    assert_eq!(cmd.sensor_sequence, next.header.sequence);
    assert_eq!(m.sent.kinds().last(), Some(&EventKind::SafeLeft));
    let mut f = m.advance(Some(cmd));
    for _ in 0..m.cfg.runtime.telemetry_every {
        let (_, cmd) = m.cycle(Some(f));
        f = m.advance(cmd);
    }
    let t = m.sent.telemetry.last().unwrap();
    assert_eq!(t.safe, 0);
    assert!(t.command.iter().any(|&u| u != 0.0), "NORMAL again");
}

/// A second outage is a second SAFE entry; telemetry decimation is back
/// once the frames flow.
#[test]
fn every_outage_is_counted_and_decimation_resumes() {
    let mut m = mission(&["mission.duration_s=4"]);
    let limit = m.cfg.runtime.stale_cycles as usize;
    let every = m.cfg.runtime.telemetry_every as usize;
    let mut next = m.fly(50);
    for _ in 0..2 {
        for _ in 0..limit + 2 {
            m.cycle(None);
        }
        let (_, cmd) = m.cycle(Some(next));
        next = m.advance(cmd);
    }
    assert_eq!(m.sent.telemetry.last().unwrap().safe_entries, 2);
    let before = m.sent.telemetry.len();
    let mut f = Some(next);
    for _ in 0..4 * every {
        let (_, cmd) = m.cycle(f);
        f = Some(m.advance(cmd));
    }
    assert_eq!(m.sent.telemetry.len() - before, 4, "one telemetry per {every} cycles");
}

/// The mission ends with END (zero), the last telemetry and MISSION_END.
#[test]
fn the_mission_ends_with_a_zero_end_command() {
    let mut m = mission_timed(&["mission.duration_s=1"], true);
    let next = m.fly(FlightApp::mission_cycles(&m.cfg) as usize);
    let Mission { app, mut sent, cfg, .. } = m;
    let report = app.finish(&cfg, Some(next), &mut sent, LoopStats::default(), false).unwrap();
    let end = sent.commands.last().unwrap();
    assert_eq!(end.mode, Mode::End.code());
    assert!(end.command.iter().all(|&u| u == 0.0));
    assert_eq!(sent.kinds().first(), Some(&EventKind::MissionStart));
    assert_eq!(sent.kinds().last(), Some(&EventKind::MissionEnd));
    assert!(!report.diverged);
    // The applied outputs of every cycle reached the figures of merit.
    assert!(report.total_variation.iter().sum::<f64>() > 0.0, "total variation {:?}", report.total_variation);
    assert!(report.tracking.tracking_rms.iter().all(|&x| x > 0.0 && x < 1e-3), "{:?}", report.tracking.tracking_rms);
    // Timed: each control step's compute time, in µs (a step is
    // microseconds, not nanoseconds or seconds).
    let step = report.control_step_us.expect("timed");
    assert!(step.p50 > 0.1 && step.p50 < 10_000.0, "control step p50 {} µs", step.p50);
}

/// Telemetry reports the link's own counters.
#[test]
fn telemetry_carries_the_links_counters() {
    let mut m = mission(&["mission.duration_s=2"]);
    let mut next = m.fly(10);
    let mut bad = next;
    bad.measurement.base_twist[1] = f64::NAN;
    m.cycle(Some(bad));
    let (_, cmd) = m.cycle(Some(next));
    let old = next;
    next = m.advance(cmd);
    next.header.sequence += 2;
    m.cycle(Some(old));
    let every = m.cfg.runtime.telemetry_every as usize;
    let mut compared = 0;
    for _ in 0..2 * every {
        let before = m.sent.telemetry.len();
        let (_, cmd) = m.cycle(Some(next));
        next = m.advance(cmd);
        next.header.sequence += 2;
        if m.sent.telemetry.len() > before {
            // Telemetry of this cycle: the link's counters as they are now.
            let t = m.sent.telemetry.last().unwrap();
            let l = m.app.link;
            assert_eq!(
                (t.sensor_frames, t.sensor_rejected, t.sensor_gaps, t.sensor_duplicates),
                (l.frames, l.rejected, l.gaps, l.duplicates)
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 2);
    let l = m.app.link;
    assert_eq!((l.rejected, l.duplicates), (1, 1));
    assert_eq!(l.gaps, 2, "one jump of 2 (the numbering stays offset after it)");
}

/// The plant's command validation at its edges: up to 10 × each
/// actuator's limit is a (saturating) command, beyond is corrupt; a NaN,
/// a foreign schema, another robot or an unknown mode is refused and counted; SAFE and
/// END apply zero without counting.
#[test]
fn the_plant_admits_commands_within_ten_limits_and_counts_the_rest() {
    use plant::sim_plant::{command_is_valid, COMMAND_LIMIT_FACTOR};
    let m = mission(&["mission.duration_s=1"]);
    let mut plant = m.plant;
    let limits = plant::sim_plant::limits(&m.cfg, N);
    let robot = plant.robot;
    let cmd = |u: [f64; N], mode: Mode| ActuatorCommand {
        header: msgs::messages::Header { schema_version: SCHEMA_VERSION, robot, ..Default::default() },
        command: u.into(),
        mode: mode.code(),
        sensor_sequence: 0,
    };
    for i in [0, 4, 9, 13] {
        let mut u = [0.0; N];
        u[i] = -COMMAND_LIMIT_FACTOR * limits[i];
        assert!(command_is_valid(&cmd(u, Mode::Normal), &limits, &robot), "channel {i} at 10 × its limit");
        assert_eq!(plant.admit(&cmd(u, Mode::Normal)).as_slice(), u);
        u[i] *= 1.0 + 1e-12;
        assert!(!command_is_valid(&cmd(u, Mode::Normal), &limits, &robot), "channel {i} beyond");
    }
    assert_eq!(plant.rejected, 0);
    let mut u = [0.1; N];
    let mut bad = Vec::new();
    u[6] = f64::NAN;
    bad.push(cmd(u, Mode::Normal));
    u[6] = f64::INFINITY;
    bad.push(cmd(u, Mode::Normal));
    let mut foreign = cmd([0.1; N], Mode::Normal);
    foreign.header.schema_version = SCHEMA_VERSION + 1;
    bad.push(foreign);
    let mut other_robot = cmd([0.1; N], Mode::Normal);
    other_robot.header.robot.layout_crc ^= 1;
    bad.push(other_robot);
    let mut unknown = cmd([0.1; N], Mode::Normal);
    unknown.mode = 7;
    bad.push(unknown);
    for (n, c) in bad.iter().enumerate() {
        assert_eq!(plant.admit(c).as_slice(), [0.0; N]);
        assert_eq!(plant.rejected, n as u64 + 1);
    }
    for mode in [Mode::Safe, Mode::End] {
        assert_eq!(plant.admit(&cmd([0.1; N], mode)).as_slice(), [0.0; N], "{mode:?} applies zero");
    }
    assert_eq!(plant.rejected, 5, "SAFE and END are valid commands");
}

/// A telecommand from `sender`, valid over the whole mission.
fn telecommand(
    sender: &str,
    sequence: u64,
    kind: msgs::telecommand::CommandKind,
    argument: u64,
) -> msgs::telecommand::Telecommand {
    msgs::telecommand::Telecommand {
        header: msgs::messages::Header { schema_version: SCHEMA_VERSION, sequence, ..Default::default() },
        sender: msgs::telecommand::check_sender(sender).unwrap(),
        kind: kind.code(),
        argument,
        valid_from_s: 0.0,
        valid_until_s: 100.0,
    }
}

/// SAFE by command: the next cycle sends zero (SAFE_ENTERED "commanded"),
/// valid frames do not leave it, a RESUME does ("resumed") and control
/// comes back; a replayed RESUME is answered REPLAYED and changes nothing;
/// a commanded SAFE survives the sensors coming back from an outage.
#[test]
fn commanded_safe_holds_through_frames_until_resume_and_replays_change_nothing() {
    use msgs::telecommand::{AckStatus, CommandKind};
    let mut m = mission(&["mission.duration_s=4"]);
    let mut next = m.fly(100);
    m.app.telecommand(&telecommand("ops", 1, CommandKind::Safe, 0), &mut m.sent).unwrap();
    assert_eq!(m.sent.acks.last().unwrap().status(), Some(AckStatus::Accepted));
    for k in 0..20 {
        let (out, cmd) = m.cycle(Some(next));
        let cmd = cmd.unwrap();
        assert_eq!(out, Outcome::Continue);
        assert_eq!(cmd.mode, Mode::Safe.code(), "cycle {k} after SAFE");
        assert!(cmd.command.iter().all(|&u| u == 0.0));
        next = m.advance(Some(cmd));
    }
    let entered = m.sent.events.iter().filter(|e| e.kind() == Some(EventKind::SafeEntered)).collect::<Vec<_>>();
    assert_eq!(entered.len(), 1);
    assert_eq!(entered[0].code_str(), "commanded");
    // A second SAFE is not allowed in SAFE; a RESUME with the SAFE's sequence is a replay.
    m.app.telecommand(&telecommand("ops", 2, CommandKind::Safe, 0), &mut m.sent).unwrap();
    assert_eq!(m.sent.acks.last().unwrap().status(), Some(AckStatus::NotInMode));
    m.app.telecommand(&telecommand("ops", 1, CommandKind::Resume, 0), &mut m.sent).unwrap();
    assert_eq!(m.sent.acks.last().unwrap().status(), Some(AckStatus::Replayed));
    let (_, cmd) = m.cycle(Some(next));
    assert_eq!(cmd.unwrap().mode, Mode::Safe.code(), "rejected commands change nothing");
    next = m.advance(cmd);
    m.app.telecommand(&telecommand("ops", 3, CommandKind::Resume, 0), &mut m.sent).unwrap();
    assert_eq!(m.sent.acks.last().unwrap().status(), Some(AckStatus::Accepted));
    let (_, cmd) = m.cycle(Some(next));
    assert_eq!(cmd.unwrap().mode, Mode::Normal.code(), "RESUME: control at the next cycle");
    assert_eq!(m.sent.events.last().map(|e| e.code_str().to_string()).as_deref(), Some("resumed"));
    next = m.advance(cmd);
    // SAFE during an outage stays SAFE when the frames come back.
    m.app.telecommand(&telecommand("ops", 4, CommandKind::Safe, 0), &mut m.sent).unwrap();
    for _ in 0..(m.cfg.runtime.stale_cycles + 2) {
        m.cycle(None);
    }
    let (_, cmd) = m.cycle(Some(next));
    assert_eq!(cmd.unwrap().mode, Mode::Safe.code(), "frames back, still commanded SAFE");
    let acks: Vec<_> = m.sent.acks.iter().map(|a| a.status().unwrap()).collect();
    assert_eq!(
        acks,
        [AckStatus::Accepted, AckStatus::NotInMode, AckStatus::Replayed, AckStatus::Accepted, AckStatus::Accepted]
    );
    let rejected: Vec<_> = m
        .sent
        .events
        .iter()
        .filter(|e| e.kind() == Some(EventKind::CommandRejected))
        .map(|e| e.code_str().to_string())
        .collect();
    assert_eq!(rejected, ["SAFE NOT_IN_MODE", "RESUME REPLAYED"]);
}

/// ABORT: the next cycle commands zero (SAFE_ENTERED "abort") and says
/// Aborted; the report counts the command and names who aborted.
#[test]
fn abort_zeroes_the_next_cycle_and_names_its_sender() {
    use msgs::telecommand::CommandKind;
    let mut m = mission(&["mission.duration_s=4"]);
    let next = m.fly(50);
    m.app.telecommand(&telecommand("ops", 7, CommandKind::Abort, 0), &mut m.sent).unwrap();
    let (out, cmd) = m.cycle(Some(next));
    assert_eq!(out, Outcome::Aborted);
    let cmd = cmd.unwrap();
    assert_eq!(cmd.mode, Mode::Safe.code());
    assert!(cmd.command.iter().all(|&u| u == 0.0));
    assert_eq!(m.sent.events.iter().find(|e| e.kind() == Some(EventKind::SafeEntered)).unwrap().code_str(), "abort");
    assert_eq!(m.app.abort_cause().unwrap(), "ABORT commanded by ops (sequence 7)");
}

/// An ABORT is final: a RESUME judged at the same cycle boundary (the
/// gate accepts it, SAFE being held) changes nothing; the cycle commands
/// zero and the mission ends aborted.
#[test]
fn a_resume_after_abort_leaves_it_an_abort() {
    use msgs::telecommand::CommandKind;
    let mut m = mission(&["mission.duration_s=4"]);
    let next = m.fly(50);
    m.app.telecommand(&telecommand("ops", 7, CommandKind::Abort, 0), &mut m.sent).unwrap();
    m.app.telecommand(&telecommand("ops", 8, CommandKind::Resume, 0), &mut m.sent).unwrap();
    let (out, cmd) = m.cycle(Some(next));
    assert_eq!(out, Outcome::Aborted);
    assert_eq!(cmd.unwrap().mode, Mode::Safe.code());
    assert_eq!(m.app.abort_cause().unwrap(), "ABORT commanded by ops (sequence 7)");
}

/// A second of commanded SAFE in a sine mission, then RESUME: control
/// picks up from where the vehicle drifted to (the estimator's histories
/// restart at the first frame after SAFE, its estimate kept) and the
/// mission ends without diverging, every output within the sine's 5 %
/// criterion. Reading the jump across the gap as one period's response
/// to SAFE's zero commands made this diverge within 0.3 s of RESUME.
#[test]
fn control_resumes_after_a_second_of_safe_without_diverging() {
    use msgs::telecommand::CommandKind;
    let mut m = mission(&["mission.scenario=sine", "mission.duration_s=6"]);
    let cycles = FlightApp::mission_cycles(&m.cfg) as usize;
    let mut next = m.fly(500);
    m.app.telecommand(&telecommand("ops", 1, CommandKind::Safe, 0), &mut m.sent).unwrap();
    for k in 500..cycles {
        if k == 750 {
            m.app.telecommand(&telecommand("ops", 2, CommandKind::Resume, 0), &mut m.sent).unwrap();
        }
        let (out, cmd) = m.cycle(Some(next));
        assert_eq!(out, Outcome::Continue, "cycle {k}");
        next = m.advance(cmd);
    }
    assert_eq!(m.sent.commands.iter().filter(|c| c.mode == Mode::Safe.code()).count(), 250);
    let cfg = m.cfg.clone();
    // Recovered: at the end every output is back within 5 % of its amplitude.
    let t = m.sent.telemetry.last().copied().unwrap();
    let r = m.app.finish(&cfg, Some(next), &mut m.sent, LoopStats::default(), false).unwrap();
    assert!(!r.diverged);
    for i in 0..N {
        let (e, a) = ((t.outputs[i] - t.desired[i]).abs(), cfg.sine.amplitude[i]);
        eprintln!(
            "output {}: error at {:.2} s {e:.3e}, max over the mission {:.3e} (amplitude {a:.3})",
            i + 1,
            t.header.sim_time_s,
            r.tracking.tracking_max[i]
        );
        assert!(e <= 0.05 * a, "output {}: error {e:.3e} at the end > 5 % of {a}", i + 1);
    }
}
