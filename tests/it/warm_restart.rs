//! Warm restart in one process: the flight application of a mission
//! flown on the simulated plant, dropped mid-cycle ("crashed") at several
//! phases and restored from its checkpoint region, flies on exactly as the
//! undisturbed mission; a region that is corrupt, truncated, of another
//! version, mission or run is refused with its reason. The processes'
//! side (SIGKILL, panic, the launcher's policy) is in tests/it/restart.rs.

use flight::app::{FlightApp, FlightPorts, Link};
use flight::checkpoint::{restore, ColdStart, Entry, Layout};
use msgs::messages::{ActuatorCommand, Event, LoopStats, SensorFrame, Telemetry};
use msgs::telecommand::{CommandAck, Telecommand};
use msgs::LaunchConfig;
use plant::SimPlant;
use std::path::Path;

#[derive(Default)]
struct Ports {
    command: Option<ActuatorCommand>,
    events: Vec<Event>,
}

impl FlightPorts for Ports {
    type Error = std::convert::Infallible;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), Self::Error> {
        self.command = Some(*c);
        Ok(())
    }
    fn telemetry(&mut self, _: &Telemetry) -> Result<(), Self::Error> {
        Ok(())
    }
    fn event(&mut self, e: &Event) -> Result<(), Self::Error> {
        self.events.push(*e);
        Ok(())
    }
    fn ack(&mut self, _: &CommandAck) -> Result<(), Self::Error> {
        Ok(())
    }
}

fn base() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn model(cfg: &LaunchConfig) -> reference::OutputModel {
    reference::robot::flight_model(cfg, base()).unwrap()
}

/// A telecommand the gate accepts: SET_TELEMETRY_DECIMATION from "test".
fn decimation(sequence: u64, n: u64) -> Telecommand {
    let mut t = Telecommand::default();
    t.header.schema_version = msgs::messages::SCHEMA_VERSION;
    t.header.sequence = sequence;
    t.kind = msgs::telecommand::CommandKind::SetTelemetryDecimation.code();
    t.argument = n;
    t.valid_until_s = 500.0;
    t.sender[..4].copy_from_slice(b"test");
    t
}

/// What one flown mission produced: every command's bits, the report.
struct Flown {
    commands: Vec<Vec<u64>>,
    report: serde_json::Value,
    region: Vec<u8>,
    events: Vec<Event>,
}

/// Fly `cfg` lockstep with a checkpoint; at each cycle in `crash_at`,
/// after journaling its inputs, the application is dropped and restored
/// from the region (then, as the binary does, the last command goes out again).
fn fly(cfg: &LaunchConfig, crash_at: &[u64]) -> Flown {
    let mut plant = SimPlant::new(cfg, base()).unwrap();
    let mut link = Link::for_robot(plant.robot);
    let first = link.take(&[plant.frame(&plant.zero())]).unwrap();
    let mut app = FlightApp::new(cfg, model(cfg), link, first, false).unwrap();
    let layout = Layout::for_app(&app, cfg.flight.checkpoint.snapshot_every as u64);
    let mut region = vec![0u8; layout.region_bytes()];
    let mission = flight::checkpoint::mission_hash(cfg);
    let mut ports = Ports::default();
    let mut commands = Vec::new();
    let mut newest = Some(first);
    let cycles = FlightApp::mission_cycles(cfg);
    let mut k = 0;
    {
        let mut ck = flight::checkpoint::Checkpoint::format(&mut region, layout, mission, &first);
        ck.snapshot(&app);
    }
    while k < cycles {
        let tcs: Vec<Telecommand> = if k % 1000 == 500 { vec![decimation(k, 5 + k / 1000)] } else { vec![] };
        let mut ck = flight::checkpoint::Checkpoint::open(&mut region, layout);
        ck.journal(k, &Entry { link: app.link, frame: newest, telecommands: &tcs });
        if crash_at.contains(&k) {
            let live = newest.unwrap();
            let r = restore(&region, cfg, model(cfg), &live).unwrap();
            app = r.app;
            assert_eq!(app.cycles_done(), k + 1, "the journaled cycle was replayed");
            app.resume(r.snapshot_cycle, r.replayed, 0, 0);
            app.resend_last_command(&mut ports).unwrap();
        } else {
            for t in &tcs {
                app.telecommand(t, &mut ports).unwrap();
            }
            app.cycle(newest.take(), &mut ports, LoopStats::default).unwrap();
            ck.snapshot(&app);
        }
        let c = ports.command.take().expect("a command every cycle");
        commands.push(c.command.iter().map(|x| x.to_bits()).chain([c.header.sequence]).collect());
        let u = plant.admit(&c);
        let applied = plant.advance_period(&u).unwrap();
        newest = app.link.take(&[plant.frame(&applied)]);
        k += 1;
    }
    let report = app.finish(cfg, newest, &mut ports, LoopStats::default(), false).unwrap();
    let mut report = serde_json::to_value(report).unwrap();
    report.as_object_mut().unwrap().remove("restarts");
    Flown { commands, report, region, events: ports.events }
}

#[test]
fn a_crash_at_any_phase_flies_on_exactly_as_the_undisturbed_mission() {
    // Before the first snapshot, the approach, the reach, holding; every
    // snapshot period (25) and one a cycle.
    for every in ["25", "1"] {
        let set = format!("flight.checkpoint.snapshot_every={every}");
        let cfg = crate::common::config(&[&set]);
        let plain = fly(&cfg, &[]);
        let crashed = fly(&cfg, &[3, 5000, 11_250, 11_251, 17_512]);
        assert_eq!(plain.commands.len(), crashed.commands.len());
        for (k, (a, b)) in plain.commands.iter().zip(&crashed.commands).enumerate() {
            assert_eq!(a, b, "snapshot every {every}: command {k} differs");
        }
        assert_eq!(plain.report, crashed.report, "snapshot every {every}: the flight reports differ");
        let warm = crashed.events.iter().filter(|e| e.kind() == Some(msgs::messages::EventKind::WarmRestart)).count();
        assert_eq!(warm, 5, "one WARM_RESTART event per restart");
    }
}

/// A short mission's region with 200 cycles flown, and the frame after.
fn flown_region(cfg: &LaunchConfig) -> (Vec<u8>, SensorFrame) {
    let f = fly(cfg, &[]);
    let mut plant = SimPlant::new(cfg, base()).unwrap();
    let mut live = plant.frame(&plant.zero());
    live.header.sequence = u64::MAX / 2;
    (f.region, live)
}

fn refused(region: &[u8], cfg: &LaunchConfig, live: &SensorFrame) -> ColdStart {
    match restore(region, cfg, model(cfg), live) {
        Ok(_) => panic!("the region was restored"),
        Err(e) => e,
    }
}

#[test]
fn a_bad_region_is_refused_with_its_reason_and_a_good_one_restores() {
    let cfg = crate::common::config(&["mission.duration_s=0.8"]);
    let (region, live) = flown_region(&cfg);
    let r = restore(&region, &cfg, model(&cfg), &live).unwrap();
    assert_eq!(r.app.cycles_done(), 200);

    assert_eq!(refused(&vec![0u8; region.len()], &cfg, &live), ColdStart::Missing);
    assert!(matches!(refused(&region[..region.len() - 100], &cfg, &live), ColdStart::Layout(_)));
    let mut huge = region.clone();
    huge[24..32].fill(0xff);
    assert!(
        matches!(refused(&huge, &cfg, &live), ColdStart::Layout(_)),
        "a header's absurd size is refused, not computed with"
    );
    let mut v = region.clone();
    v[8] ^= 0x02;
    assert!(matches!(refused(&v, &cfg, &live), ColdStart::Version(_)));
    let other = crate::common::config(&["mission.duration_s=0.8", "mission.seed=2"]);
    assert!(matches!(refused(&region, &other, &live), ColdStart::OtherMission { .. }));
    let mut early = live;
    early.header.sequence = 0;
    assert!(matches!(refused(&region, &cfg, &early), ColdStart::EarlierRun { .. }));
    // Bytes flipped in every snapshot and journal entry: nothing valid
    // reaches back to the start.
    let mut flipped = region.clone();
    let first_frame_end = 64 + 24 + 1024;
    for b in flipped[first_frame_end..].iter_mut().step_by(97) {
        *b ^= 0x5a;
    }
    assert_eq!(refused(&flipped, &cfg, &live), ColdStart::NoSnapshot);
    let mut frame = region.clone();
    frame[64 + 24 + 3] ^= 1;
    assert_eq!(refused(&frame, &cfg, &live), ColdStart::FirstFrame);
}

/// An ABORT journaled in the cycle the process died in is an abort after
/// the restart; a command accepted before is a replay after.
#[test]
fn an_abort_and_the_senders_sequences_survive_the_crash() {
    let cfg = crate::common::config(&["mission.duration_s=2"]);
    let mut plant = SimPlant::new(&cfg, base()).unwrap();
    let mut link = Link::for_robot(plant.robot);
    let first = link.take(&[plant.frame(&plant.zero())]).unwrap();
    let app = FlightApp::new(&cfg, model(&cfg), link, first, false).unwrap();
    let layout = Layout::for_app(&app, 100);
    let mut region = vec![0u8; layout.region_bytes()];
    let mission = flight::checkpoint::mission_hash(&cfg);
    let mut ck = flight::checkpoint::Checkpoint::format(&mut region, layout, mission, &first);
    let mut ports = Ports::default();
    let accepted = decimation(7, 3);
    let mut abort = decimation(8, 0);
    abort.kind = msgs::telecommand::CommandKind::Abort.code();
    ck.journal(0, &Entry { link: app.link, frame: Some(first), telecommands: &[accepted, abort] });
    // The process dies before judging them: the replay judges them.
    let mut r = restore(&region, &cfg, model(&cfg), &first).unwrap().app;
    assert!(r.abort_cause().is_some_and(|c| c.starts_with("ABORT commanded by test")), "{:?}", r.abort_cause());
    let before = ports.events.len();
    r.telecommand(&accepted, &mut ports).unwrap();
    let code = ports.events[before].code_str().to_string();
    assert_eq!(code, "SET_TLM_DECIMATION REPLAYED", "{code}");
}
