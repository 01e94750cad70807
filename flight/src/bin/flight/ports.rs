//! The flight's ports on the on-board bus: commands, telemetry, events and
//! acknowledgements out; sensor frames and telecommands in. Buffers are
//! sized once (no allocation per cycle).

use crate::fault::Fault;
use crate::store::Store;
use flight::app::{FlightApp, FlightPorts};
use flight::checkpoint::Entry;
use msgs::config::LaunchConfig;
use msgs::messages::{topic, ActuatorCommand, Event, SensorFrame, Telemetry};
use msgs::telecommand::{CommandAck, Telecommand};
use msgs::timing::{CyclePhase, Worst};
use runtime::bus::{drain, send, Bus, BusError, Listen, Notify, Pub, Sub};
use runtime::clock::mono_ns;

/// Telecommands one cycle takes off the bus at most (a journal entry holds as many).
pub const UPLINK_BUFFER: usize = flight::checkpoint::MAX_TELECOMMANDS;

/// Where the flight application's messages go.
pub struct BusPorts {
    commands: Pub<ActuatorCommand>,
    command_ready: Notify,
    telemetry: Pub<Telemetry>,
    events: Pub<Event>,
    acks: Pub<CommandAck>,
    /// When the last command went out (monotonic ns).
    pub last_command_ns: u64,
}

impl FlightPorts for BusPorts {
    type Error = BusError;
    fn command(&mut self, c: &ActuatorCommand) -> Result<(), BusError> {
        let mut c = *c;
        c.header.sender_mono_ns = mono_ns();
        self.last_command_ns = c.header.sender_mono_ns;
        send(&self.commands, c)?;
        let _ = self.command_ready.notify();
        Ok(())
    }
    fn telemetry(&mut self, t: &Telemetry) -> Result<(), BusError> {
        send(&self.telemetry, *t)
    }
    fn event(&mut self, e: &Event) -> Result<(), BusError> {
        send(&self.events, *e)
    }
    fn ack(&mut self, a: &CommandAck) -> Result<(), BusError> {
        let mut a = *a;
        a.header.sender_mono_ns = mono_ns();
        send(&self.acks, a)
    }
}

/// Telecommands pending on the bus. The subscriber holds
/// [`UPLINK_BUFFER`] samples: under a flood the oldest are overwritten
/// in shared memory, so a cycle never looks at more than that many.
pub struct Telecommands {
    sub: Sub<Telecommand>,
    buf: Vec<Telecommand>,
}

impl Telecommands {
    /// The commands pending at this cycle boundary (none allocates).
    pub fn take(&mut self) -> Result<&[Telecommand], BusError> {
        self.buf.clear();
        let buf = &mut self.buf;
        drain(&self.sub, |c| {
            if buf.len() < UPLINK_BUFFER {
                buf.push(c)
            }
        })?;
        Ok(&self.buf)
    }
}

/// The sensor side: frames land in a buffer sized once.
pub struct Sensors {
    pub sub: Sub<SensorFrame>,
    pub ready: Listen,
    buf: Vec<SensorFrame>,
}

impl Sensors {
    /// Pending frames, oldest first.
    pub fn pending(&mut self) -> Result<&[SensorFrame], BusError> {
        self.buf.clear();
        let buf = &mut self.buf;
        drain(&self.sub, |f| buf.push(f))?;
        Ok(&self.buf)
    }
}

/// Everything the flight process holds on the bus, and its checkpoint.
pub struct FlightBus {
    pub bus: Bus,
    pub sensors: Sensors,
    pub ports: BusPorts,
    pub telecommands: Telecommands,
    /// The warm-restart checkpoint (`flight.checkpoint.enabled`).
    pub store: Option<Store>,
    pub fault: Fault,
}

impl FlightBus {
    pub fn open(cfg: &LaunchConfig) -> Result<Self, BusError> {
        let bus = Bus::new(&cfg.mission.instance, "flight")?;
        let sensors = Sensors {
            sub: bus.subscriber::<SensorFrame>(topic::SENSOR)?,
            ready: bus.listener(topic::SENSOR_READY)?,
            buf: Vec::with_capacity(16),
        };
        let ports = BusPorts {
            commands: bus.publisher::<ActuatorCommand>(topic::COMMAND)?,
            command_ready: bus.notifier(topic::COMMAND_READY)?,
            telemetry: bus.publisher::<Telemetry>(topic::TELEMETRY)?,
            events: bus.publisher::<Event>(topic::EVENTS)?,
            acks: bus.publisher::<CommandAck>(topic::COMMAND_ACK)?,
            last_command_ns: 0,
        };
        let telecommands = Telecommands {
            sub: bus.subscriber_with_buffer::<Telecommand>(topic::TELECOMMAND, UPLINK_BUFFER)?,
            buf: Vec::with_capacity(UPLINK_BUFFER),
        };
        // A lockstep plant woken without the command it waits for offers its
        // newest frame again: this wakes it for a flight that starts (or
        // restarts) after that frame went out, not its re-offer timeout.
        let _ = ports.command_ready.notify();
        Ok(Self { bus, sensors, ports, telecommands, store: None, fault: Fault::from_env() })
    }

    /// The cycle's inputs journaled, the telecommands judged, one cycle of
    /// the application, a snapshot when one is due; each phase lapped on
    /// the application's phase clock.
    pub fn cycle(
        &mut self,
        app: &mut FlightApp,
        newest: Option<SensorFrame>,
        stats: &runtime::LoopCounters,
    ) -> Result<flight::Outcome, BusError> {
        let tcs = self.telecommands.take()?;
        app.laps().lap(CyclePhase::Telecommands);
        let t0 = mono_ns();
        let entry = Entry { link: app.link, frame: newest, telecommands: tcs };
        let entry_bytes = self.store.as_mut().map_or(0, |s| s.checkpoint().journal(app.cycles_done(), &entry));
        let journal_ns = mono_ns() - t0;
        app.laps().lap(CyclePhase::Journal);
        let t_s = newest.map_or(app.frame().header.sim_time_s, |f| f.header.sim_time_s);
        self.fault.before_cycle(t_s, app.laps());
        for c in tcs {
            app.telecommand(c, &mut self.ports)?;
        }
        app.laps().lap(CyclePhase::Telecommands);
        let outcome = app.cycle(newest, &mut self.ports, || stats.snapshot())?;
        if let Some(s) = self.store.as_mut() {
            let t1 = mono_ns();
            let mut ck = s.checkpoint();
            let n = ck.snapshot(app);
            ck.set_last_command_ns(self.ports.last_command_ns);
            let snapshot_ns = mono_ns() - t1;
            s.record(journal_ns + snapshot_ns, entry_bytes, (n > 0).then_some((snapshot_ns, n)));
            app.laps().lap(CyclePhase::Snapshot);
        }
        Ok(outcome)
    }

    /// The cycle just run, for its high-water marks: its number (as its
    /// telemetry's) and its frame's mission time.
    pub fn cycle_id(app: &FlightApp) -> Worst {
        Worst { cycle: app.cycles_done().saturating_sub(1), time_s: app.frame().header.sim_time_s }
    }
}
