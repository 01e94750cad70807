//! The flight process: the controller on a fixed-rate loop (realtime:
//! absolute deadlines on a timerfd; lockstep: one cycle per sensor frame),
//! rate-group accounting, SAFE mode on stale sensors, telemetry, events,
//! and the mission summary.

use super::clock::{mono_ns, realtime_setup, Ticker};
use super::plant_proc::RuntimeError;
use super::stats::LoopCounters;
use super::transport::{drain, send, wait, Bus, Pub};
use crate::record::{MissionRecorder, PlantTotals};
use crate::telemetry::{telemetry, FlightHeaders, FlightTopic, LinkCounters, TelemetryContext};
use crate::setup::{Setup, SetupError};
use crate::summary::Summary;
use flight::output_model::OutputModel;
use flight::Controller;
use msgs::config::{LaunchConfig, TimingMode};
use msgs::messages::{event, mode, topic, ActuatorCommand, Event, SensorFrame, Telemetry, SCHEMA_VERSION};
use std::path::Path;
use std::time::{Duration, Instant};

/// A frame the controller may use: our schema, every number finite, a
/// unit quaternion, magnitudes within documented limits (positions
/// ≤ 1 km, rates ≤ 100 rad/s or m/s).
pub fn frame_is_valid(f: &SensorFrame) -> bool {
    let m = &f.measurement;
    if f.header.schema_version != SCHEMA_VERSION || !m.is_finite() || !f.header.sim_time_s.is_finite() {
        return false;
    }
    let qn: f64 = m.base_quat_xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
    (qn - 1.0).abs() < 1e-3
        && m.base_position_m.iter().chain(m.target_rel_position_m.iter()).all(|x| x.abs() <= 1e3)
        && m.base_twist.iter().chain(m.joint_rate_radps.iter()).all(|x| x.abs() <= 100.0)
}

/// Sensor-link accounting.
#[derive(Default, Clone, Copy, Debug)]
pub struct Link {
    pub frames: u64,
    pub rejected: u64,
    pub gaps: u64,
    pub duplicates: u64,
    last_seq: Option<u64>,
}

impl Link {
    /// Newest valid frame among `frames` (oldest first), if any is new.
    fn take(&mut self, frames: &[SensorFrame]) -> Option<SensorFrame> {
        let mut newest = None;
        for f in frames {
            self.frames += 1;
            if !frame_is_valid(f) {
                self.rejected += 1;
                continue;
            }
            match self.last_seq {
                Some(s) if f.header.sequence <= s => {
                    self.duplicates += 1;
                    continue;
                }
                Some(s) if f.header.sequence > s + 1 => self.gaps += f.header.sequence - s - 1,
                _ => {}
            }
            self.last_seq = Some(f.header.sequence);
            newest = Some(*f);
        }
        newest
    }
}

struct FlightSide {
    bus: Bus,
    sensors: super::transport::Sub<SensorFrame>,
    sensor_ready: iceoryx2::port::listener::Listener<iceoryx2::prelude::ipc::Service>,
    commands: Pub<ActuatorCommand>,
    command_ready: iceoryx2::port::notifier::Notifier<iceoryx2::prelude::ipc::Service>,
    telemetry: Pub<Telemetry>,
    events: Pub<Event>,
    headers: FlightHeaders,
    buf: Vec<SensorFrame>,
}

impl FlightSide {
    fn telemetry(&mut self, cx: &TelemetryContext, ctl: &Controller, frame: &SensorFrame, safe: bool, link: &Link, st: &LinkCounters, stats: &LoopCounters) -> Result<(), RuntimeError> {
        let header = self.headers.next(FlightTopic::Telemetry, frame.header.sim_time_s);
        let counters = LinkCounters { frames: link.frames, rejected: link.rejected, gaps: link.gaps, duplicates: link.duplicates, ..*st };
        send(&self.telemetry, telemetry(header, cx, ctl, frame, safe, &counters, stats.snapshot()))?;
        Ok(())
    }
    fn command(&mut self, t: f64, u: [f64; 14], m: u32, sensor_sequence: u64) -> Result<(), RuntimeError> {
        let header = self.headers.next(FlightTopic::Command, t);
        send(&self.commands, ActuatorCommand { header, command: u, mode: m, sensor_sequence })?;
        let _ = self.command_ready.notify();
        Ok(())
    }
    fn event(&mut self, t: f64, kind: u32, code: &str) -> Result<(), RuntimeError> {
        let header = self.headers.next(FlightTopic::Event, t);
        send(&self.events, Event::new(header, kind, code))?;
        Ok(())
    }
    /// Pending frames, oldest first.
    fn pending(&mut self) -> Result<&[SensorFrame], RuntimeError> {
        self.buf.clear();
        let buf = &mut self.buf;
        drain(&self.sensors, |f| buf.push(f))?;
        Ok(&self.buf)
    }
}

/// An Event when the estimator reset itself to the prior (divergence).
fn estimator_events(io: &mut FlightSide, ctl: &Controller, frame: &SensorFrame, seen: &mut u64) -> Result<(), RuntimeError> {
    if let flight::Estimator::Rpem { model, .. } = &ctl.estimator {
        let r = model.resets();
        if r > *seen {
            *seen = r;
            io.event(frame.header.sim_time_s, event::ESTIMATOR_RESET, "rpem_reset_to_prior")?;
        }
    }
    Ok(())
}

fn totals(f: &SensorFrame) -> PlantTotals {
    PlantTotals {
        time_s: f.header.sim_time_s,
        energy_per_actuator_j: f.energy_per_actuator_j,
        thruster_impulse_ns: f.measurement.thruster_impulse_ns,
        switches: f.measurement.switches,
    }
}

/// Run the mission; returns its summary (with `loop`).
pub fn run(cfg: &LaunchConfig, base_dir: &Path, timing: bool) -> Result<Summary, RuntimeError> {
    let setup = Setup::new(cfg, base_dir)?;
    let bus = Bus::new(&cfg.mission.instance, "flight")?;
    let mut io = FlightSide {
        sensors: bus.subscriber::<SensorFrame>(topic::SENSOR)?,
        sensor_ready: bus.listener(topic::SENSOR_READY)?,
        commands: bus.publisher::<ActuatorCommand>(topic::COMMAND)?,
        command_ready: bus.notifier(topic::COMMAND_READY)?,
        telemetry: bus.publisher::<Telemetry>(topic::TELEMETRY)?,
        events: bus.publisher::<Event>(topic::EVENTS)?,
        bus,
        headers: FlightHeaders::default(),
        buf: Vec::with_capacity(16),
    };
    let period = cfg.control_period();
    let cycles = (cfg.mission.duration() / period).round() as usize;
    let mut link = Link::default();
    // Wait for the plant (any start order): its first frame.
    let start_wait = Instant::now();
    let mut frame = loop {
        let newest = link.take(io.pending()?);
        if let Some(f) = newest {
            break f;
        }
        if io.bus.terminated() {
            return Err(RuntimeError::Protocol("stopped before the plant appeared".into()));
        }
        if start_wait.elapsed() > Duration::from_secs(60) {
            return Err(RuntimeError::Protocol(format!("no sensor frame on sffr/{}/sensor within 60 s: is the plant running?", cfg.mission.instance)));
        }
        wait(&io.sensor_ready, Duration::from_millis(100))?;
    };
    let om = OutputModel::new(setup.flight_model.clone(), setup.end_effectors);
    let mut ctl = Controller::new(cfg, om, &frame.measurement).map_err(SetupError::from)?;
    // Compute times go to the loop's HDR histogram (bounded memory in a
    // mission of any length), not to the recorder's per-cycle list.
    let mut rec = MissionRecorder::new(cfg, cycles, false);
    let mut stats = LoopCounters::default();
    io.event(frame.header.sim_time_s, event::MISSION_START, "mission_start")?;
    let tel_every = cfg.runtime.telemetry_every as usize;
    let wall = Instant::now();
    let mut safe = false;
    let mut st = LinkCounters::default();
    let cx = TelemetryContext::new(cfg, setup.nominal.energy_j);
    let mut resets = 0u64;
    match cfg.runtime.mode {
        TimingMode::Lockstep => {
            for k in 0..cycles {
                let t0 = mono_ns();
                let u = ctl.step(&frame.measurement);
                let t1 = mono_ns();
                stats.record_compute(t1 - t0);
                rec.record_cycle(&ctl, &frame.measurement);
                io.command(frame.header.sim_time_s, std::array::from_fn(|i| u[i]), mode::NORMAL, frame.header.sequence)?;
                if k % tel_every == 0 {
                    io.telemetry(&cx, &ctl, &frame, false, &link, &st, &stats)?;
                }
                st.cycle = k as u64;
                st.last_frame_cycle = k as u64;
                estimator_events(&mut io, &ctl, &frame, &mut resets)?;
                // The plant answers with the next frame.
                let want = frame.header.sequence + 1;
                let asked = Instant::now();
                let next = loop {
                    let newest = link.take(io.pending()?);
                    if let Some(f) = newest {
                        if f.header.sequence == want {
                            break f;
                        }
                    }
                    if io.bus.terminated() {
                        return Err(RuntimeError::Protocol("stopped by a signal".into()));
                    }
                    if asked.elapsed() > Duration::from_secs(10) {
                        io.event(frame.header.sim_time_s, event::SAFE_ENTERED, "plant_silent")?;
                        return Err(RuntimeError::Protocol(format!("the plant sent no frame {want} within 10 s")));
                    }
                    wait(&io.sensor_ready, Duration::from_millis(50))?;
                };
                frame = next;
                if !rec.record_applied(&frame.measurement.applied) {
                    break;
                }
            }
        }
        TimingMode::Realtime => {
            for w in realtime_setup(&cfg.runtime.realtime) {
                eprintln!("flight: warning: {w}; continuing without it");
            }
            let period_ns = (period * 1e9).round() as u64;
            let mut ticker = Ticker::new(period_ns)?;
            let mut stale = 0u32;
            let mut have_cycle = false;
            for k in 0..cycles {
                let (planned, periods) = ticker.wait()?;
                let woke = mono_ns();
                stats.skipped_cycles += periods - 1;
                // No allocation per cycle: frames land in a buffer sized once.
                let newest = link.take(io.pending()?);
                match newest {
                    Some(f) => {
                        if have_cycle && !rec.record_applied(&f.measurement.applied) {
                            break;
                        }
                        frame = f;
                        stale = 0;
                        st.last_frame_cycle = k as u64;
                        if safe {
                            safe = false;
                            io.event(frame.header.sim_time_s, event::SAFE_LEFT, "sensors_back")?;
                        }
                    }
                    None => stale += 1,
                }
                st.cycle = k as u64;
                if stale >= cfg.runtime.stale_cycles {
                    if !safe {
                        safe = true;
                        st.safe_entered_cycle = k as u64;
                        st.safe_entries += 1;
                        io.event(frame.header.sim_time_s, event::SAFE_ENTERED, "stale_sensors")?;
                    }
                    io.command(frame.header.sim_time_s, [0.0; 14], mode::SAFE, frame.header.sequence)?;
                    have_cycle = false;
                } else if stale == 0 {
                    let u = ctl.step(&frame.measurement);
                    rec.record_cycle(&ctl, &frame.measurement);
                    have_cycle = true;
                    estimator_events(&mut io, &ctl, &frame, &mut resets)?;
                    io.command(frame.header.sim_time_s, std::array::from_fn(|i| u[i]), mode::NORMAL, frame.header.sequence)?;
                }
                // Every cycle while SAFE or just out of it, so ground sees the timing.
                if k % tel_every == 0 || safe || stale > 0 {
                    io.telemetry(&cx, &ctl, &frame, safe, &link, &st, &stats)?;
                }
                let done = mono_ns();
                stats.record(planned, woke, done, planned + period_ns, Some(woke.saturating_sub(frame.header.sender_mono_ns)));
                if io.bus.terminated() {
                    break;
                }
            }
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    rec.record_final(&ctl, &frame.measurement);
    io.command(frame.header.sim_time_s, [0.0; 14], mode::END, frame.header.sequence)?;
    io.telemetry(&cx, &ctl, &frame, safe, &link, &st, &stats)?;
    io.event(frame.header.sim_time_s, event::MISSION_END, "mission_end")?;
    let mut summary = rec.finish(
        cfg,
        &ctl,
        setup.nominal.energy_j,
        setup.nominal.max_ik_residual,
        setup.onoff_amplitude,
        &totals(&frame),
        timing.then_some(wall_s),
    );
    let mut l = stats.snapshot();
    l.safe_entries = st.safe_entries;
    if timing {
        summary.control_step_us = Some(crate::summary::Percentiles { p50: l.compute_us.p50, p99: l.compute_us.p99, max: l.compute_us.max });
    }
    summary.r#loop = Some(l);
    Ok(summary)
}
