//! Nothing allocated in the loops: a counting global allocator counts, per
//! thread, the allocations of the flight's control step and of the plant's
//! period (integration and sensor frame) over steady-state cycles, after
//! the first cycles have sized every scratch buffer.

use crate::common::config;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting on threads that asked it to.
struct Counting;

thread_local! {
    /// `Some(n)`: this thread counts, `n` allocations so far.
    static COUNT: Cell<Option<u64>> = const { Cell::new(None) };
}

fn note() {
    let _ = COUNT.try_with(|c| {
        if let Some(n) = c.get() {
            c.set(Some(n + 1));
        }
    });
}

// SAFETY: every call is passed to `System` unchanged; counting touches
// only a thread-local `Cell` (no allocation, no lock).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// `f`'s result and the allocations it made on this thread.
fn counted<T>(f: impl FnOnce() -> T) -> (T, u64) {
    COUNT.with(|c| c.set(Some(0)));
    let out = f();
    let n = COUNT.with(|c| c.replace(None)).unwrap_or(0);
    (out, n)
}

/// Allocations of the flight's step and of the plant's period over
/// `cycles` cycles after `warm_up`.
fn loop_allocations(sets: &[&str], warm_up: usize, cycles: usize) -> (u64, u64) {
    loop_allocations_of(&config(sets), std::path::Path::new(env!("CARGO_MANIFEST_DIR")), warm_up, cycles)
}

/// [`loop_allocations`] of mission `cfg` (its files relative to `root`).
fn loop_allocations_of(cfg: &msgs::LaunchConfig, root: &std::path::Path, warm_up: usize, cycles: usize) -> (u64, u64) {
    let mut ls = sffr::sim::Lockstep::new(cfg, root).unwrap();
    for _ in 0..warm_up {
        let u = ls.control();
        ls.advance(&u).unwrap();
    }
    let (mut flight, mut plant) = (0, 0);
    for _ in 0..cycles {
        let (u, n) = counted(|| ls.control());
        flight += n;
        let (r, n) = counted(|| ls.advance(&u));
        r.unwrap();
        plant += n;
    }
    (flight, plant)
}

#[test]
fn the_counter_sees_an_allocation() {
    let (v, n) = counted(|| std::hint::black_box(vec![1u8; 64]));
    assert_eq!((v.len(), n), (64, 1));
}

#[test]
fn the_flight_step_and_the_plant_period_allocate_nothing_in_steady_state() {
    for sets in [
        &[][..],
        &["mission.scenario=sine"],
        &["mission.base_actuators=onoff"],
        &["mission.estimator=model"],
        &["estimator.rpem.prior=model-live"],
        &["mission.controller=csmc", "plant.sensors.position_m=0"],
    ] {
        let (flight, plant) = loop_allocations(sets, 50, 200);
        assert_eq!((flight, plant), (0, 0), "{sets:?}: allocations (flight step, plant period) over 200 cycles");
    }
}

/// After release (40 s, cycle 10 000 at 250 Hz) the arms' outputs are the
/// end-effectors: Jacobians and their rate terms every cycle in model mode.
#[test]
fn after_release_the_loops_allocate_nothing_either() {
    for sets in [&["mission.duration_s=42"][..], &["mission.duration_s=42", "mission.estimator=model"]] {
        let (flight, plant) = loop_allocations(sets, 10_050, 200);
        assert_eq!((flight, plant), (0, 0), "{sets:?}: allocations (flight step, plant period) after release");
    }
}

/// The 20-DOF robot (two 7-joint arms): its loops allocate nothing either,
/// before release and after, RPEM and model mode.
#[test]
fn the_twenty_dof_robots_loops_allocate_nothing_before_and_after_release() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    for sets in [vec![], vec!["mission.estimator=model".to_string()]] {
        let cfg = msgs::LaunchConfig::load(&dir.join("dual-arm20.toml"), &sets).unwrap();
        for warm_up in [50, 10_050] {
            let (flight, plant) = loop_allocations_of(&cfg, &dir, warm_up, 200);
            assert_eq!(
                (flight, plant),
                (0, 0),
                "{sets:?}, after {warm_up} cycles: allocations (flight step, plant period)"
            );
        }
    }
}

/// The flight application's ports, keeping only the newest command.
#[derive(Default)]
struct LastCommand {
    command: Option<msgs::messages::ActuatorCommand>,
    telemetry: u64,
}

impl flight::app::FlightPorts for LastCommand {
    type Error = std::convert::Infallible;
    fn command(&mut self, c: &msgs::messages::ActuatorCommand) -> Result<(), Self::Error> {
        self.command = Some(*c);
        Ok(())
    }
    fn telemetry(&mut self, _: &msgs::messages::Telemetry) -> Result<(), Self::Error> {
        self.telemetry += 1;
        Ok(())
    }
    fn event(&mut self, _: &msgs::messages::Event) -> Result<(), Self::Error> {
        Ok(())
    }
    fn ack(&mut self, _: &msgs::telecommand::CommandAck) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// The whole flight cycle as the `flight` binary runs it — the sensor
/// link taking the frame, validation, the step, telemetry, the command
/// out — with the step's compute time kept (`timing`), each phase timed
/// into the loop's histograms, and the loop's statistics in the telemetry.
#[test]
fn the_flight_applications_cycle_allocates_nothing_in_steady_state() {
    let cfg = config(&[]);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut plant = plant::SimPlant::new(&cfg, root).unwrap();
    let model = reference::robot::flight_model(&cfg, root).unwrap();
    let mut link = flight::app::Link::for_robot(model.layout.robot);
    let first = link.take(&[plant.frame(&plant.zero())]).unwrap();
    let mut app = flight::app::FlightApp::new(&cfg, model, link, first, true).unwrap();
    app.time_phases();
    let mut stats = runtime::LoopCounters::with_phases(flight::app::FLIGHT_PHASES);
    let mut ports = LastCommand::default();
    app.start(&mut ports).unwrap();
    let mut frame = first;
    let mut allocations = 0;
    for k in 0..300 {
        let (out, n) = counted(|| {
            app.laps().begin();
            // The first cycle flies the frame the application was built from.
            let newest = if k == 0 { Some(frame) } else { app.link.take(std::slice::from_ref(&frame)) };
            app.laps().lap(msgs::timing::CyclePhase::Receive);
            let out = app.cycle(newest, &mut ports, || stats.snapshot());
            let at = msgs::timing::Worst { cycle: k, time_s: app.frame().header.sim_time_s };
            stats.record_compute(app.laps().execution_ns(), at);
            stats.record_phases(app.laps(), at);
            out
        });
        out.unwrap();
        if k >= 50 {
            allocations += n;
        }
        let u = plant.admit(&ports.command.take().expect("a command each cycle"));
        let applied = plant.advance_period(&u).unwrap();
        frame = plant.frame(&applied);
    }
    assert!(ports.telemetry > 0, "telemetry went out");
    assert_eq!(allocations, 0, "allocations over 250 steady-state cycles of the flight application");
    assert_eq!(stats.snapshot().phase(msgs::timing::CyclePhase::Estimator).map(|p| p.us.samples), Some(300));
}
