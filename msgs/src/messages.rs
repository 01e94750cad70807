//! The on-board messages (docs/design/reference.md §1): fixed-size, `repr(C)`, no heap, sent
//! zero-copy over iceoryx2; the same types derive serde for postcard (the
//! off-board link, the HIL wire, recordings).
//!
//! Each type's iceoryx2 type name carries [`SCHEMA_VERSION`]: a process
//! built against another schema fails at connect time with
//! "incompatible types" instead of misreading bytes.

use crate::measurement::Measurement;
use crate::{Bounded, Dims, EE_MAX, N_MAX};
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

pub use crate::timing::{LoopStats, Percentiles};

/// Version of every message layout below; bump on any change.
pub const SCHEMA_VERSION: u32 = 6;

/// The robot a message is about (docs/design/robot.md §2): its sizes (the
/// lengths of the message's arrays) and a CRC-32 of what gives its arrays
/// their meaning — the kinematic tree, the end-effectors and the mission's
/// output list. Two processes of another robot refuse each other at connect.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, ZeroCopySend, Serialize, Deserialize)]
pub struct RobotId {
    /// Degrees of freedom, 6 + `joints`.
    pub dof: u16,
    pub joints: u8,
    pub end_effectors: u8,
    pub layout_crc: u32,
}

impl RobotId {
    /// The id of a robot of `dims` whose layout hashes to `layout_crc`.
    pub fn new(dims: Dims, layout_crc: u32) -> Self {
        // Dims are within the capacities (Dims::new), so they fit.
        Self { dof: dims.dof as u16, joints: dims.joints as u8, end_effectors: dims.end_effectors as u8, layout_crc }
    }

    /// The sizes it names, or `None` when a sender broke the contract
    /// (`dof` ≠ 6 + `joints`, or past the capacities).
    pub fn dims(&self) -> Option<Dims> {
        let d = Dims::new(self.joints as usize, self.end_effectors as usize).ok()?;
        (d.dof == self.dof as usize).then_some(d)
    }
}

impl std::fmt::Display for RobotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a {}-DOF robot (layout {:08x})", self.dof, self.layout_crc)
    }
}

/// The one line a process ends with when its peer flies another robot:
/// `theirs_who` flies `theirs`, `ours_who` flies `ours`.
pub fn robot_mismatch(theirs_who: &str, theirs: RobotId, ours_who: &str, ours: RobotId) -> String {
    format!(
        "{theirs_who} flies {theirs}, {ours_who} {ours}: the same URDF, end-effectors and robot.outputs on both \
         sides (docs/design/robot.md §2)"
    )
}

/// Common header.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct Header {
    pub schema_version: u32,
    /// The sender's robot (zero from the ground, whose telecommands name
    /// no arrays).
    pub robot: RobotId,
    /// Per publisher, from 0, +1 per message.
    pub sequence: u64,
    /// Simulated (mission) time of the content (s).
    pub sim_time_s: f64,
    /// Sender's CLOCK_MONOTONIC when sent (ns).
    pub sender_mono_ns: u64,
}

/// Sensor readings plus the plant's bookkeeping.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.SensorFrame.v4")]
pub struct SensorFrame {
    pub header: Header,
    pub measurement: Measurement,
    /// Energy per actuator so far (J), actuator order.
    pub energy_per_actuator_j: Bounded<f64, N_MAX>,
    /// Commands the plant rejected (non-finite or out of range) so far.
    pub rejected_commands: u64,
}

wire_enum! {
    /// What an [`ActuatorCommand`] asks of the plant.
    Mode {
        /// Normal control.
        Normal = 0, "NORMAL";
        /// SAFE: zero base thrust, zero joint torque.
        Safe = 1, "SAFE";
        /// The mission is over: the plant stops after this command.
        End = 2, "END";
    }
}

/// Actuator command, actuator order: base force (3, base axes, N), base
/// moment (3, base axes, N·m), joint torques (one per joint, N·m).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.ActuatorCommand.v4")]
pub struct ActuatorCommand {
    pub header: Header,
    pub command: Bounded<f64, N_MAX>,
    /// A [`Mode`] code.
    pub mode: u32,
    /// Sequence number of the sensor frame this command was computed from.
    pub sensor_sequence: u64,
}

/// Flight telemetry (decimated).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.Telemetry.v8")]
pub struct Telemetry {
    pub header: Header,
    pub outputs: Bounded<f64, N_MAX>,
    pub desired: Bounded<f64, N_MAX>,
    pub s: Bounded<f64, N_MAX>,
    pub eta: Bounded<f64, N_MAX>,
    pub k: Bounded<f64, N_MAX>,
    pub command: Bounded<f64, N_MAX>,
    /// Energy consumed so far (J), from the plant's bookkeeping.
    pub energy_j: f64,
    /// End-effector distances to the grasp points (m; 0 before release).
    pub ee_error_m: Bounded<f64, EE_MAX>,
    /// Estimator resets to the prior so far.
    pub estimator_resets: u64,
    /// 1 while in SAFE mode.
    pub safe: u32,
    pub sensor_frames: u64,
    pub sensor_rejected: u64,
    pub sensor_gaps: u64,
    pub sensor_duplicates: u64,
    /// Control cycle of this telemetry, of the last valid sensor frame, and
    /// at which SAFE was entered (0 if never).
    pub cycle: u64,
    pub last_frame_cycle: u64,
    pub safe_entered_cycle: u64,
    /// SAFE entries so far.
    pub safe_entries: u64,
    pub loop_stats: LoopStats,
    /// One of [`Phase`].
    pub phase: u32,
    /// One of [`controller`] and [`estimator`].
    pub controller: u32,
    pub estimator: u32,
    /// Chattering intensity factor so far, energy / nominal mission energy.
    /// The flight sends 0: the nominal is a figure of merit on the
    /// described robot, not the flight's to know. A ground tool fills it
    /// in (`ground monitor`, from its own mission file, and only when
    /// `mission_hash` is that file's).
    pub cif: f64,
    /// The flight's mission file as loaded, hashed
    /// (`reference::mission::mission_hash`): a ground station on another
    /// file (another duration, target, gains…) tells from it.
    pub mission_hash: u64,
    /// RPEM parameter histories per output (0 in model mode): the first
    /// A coefficient a₁ (of the model on the increment Δs) and b₀, the
    /// identified one-step gain B̂1 on the output's dominant input (the
    /// prominent input of largest prior gain).
    pub rpem_a1: Bounded<f64, N_MAX>,
    pub rpem_b0: Bounded<f64, N_MAX>,
}

fn dof_array(dims: Dims) -> Bounded<f64, N_MAX> {
    crate::measurement::zeroed(dims.dof)
}

impl SensorFrame {
    /// All zero, the arrays of `dims`' lengths.
    pub fn zeroed(dims: Dims) -> Self {
        Self { measurement: Measurement::zeroed(dims), energy_per_actuator_j: dof_array(dims), ..Self::default() }
    }
    /// Every array of its header's robot's length, nothing past it.
    pub fn has_shape(&self) -> bool {
        self.header.robot.dims().is_some_and(|d| {
            self.measurement.has_shape(d)
                && self.energy_per_actuator_j.len() == d.dof
                && self.energy_per_actuator_j.is_canonical()
        })
    }
}

impl ActuatorCommand {
    /// A zero command of `dims`' length.
    pub fn zeroed(dims: Dims) -> Self {
        Self { command: dof_array(dims), ..Self::default() }
    }
    /// The command of its header's robot's length, nothing past it.
    pub fn has_shape(&self) -> bool {
        self.header.robot.dims().is_some_and(|d| self.command.len() == d.dof && self.command.is_canonical())
    }
}

impl Telemetry {
    /// All zero, the arrays of `dims`' lengths.
    pub fn zeroed(dims: Dims) -> Self {
        let a = dof_array(dims);
        Self {
            outputs: a,
            desired: a,
            s: a,
            eta: a,
            k: a,
            command: a,
            ee_error_m: crate::measurement::zeroed(dims.end_effectors),
            rpem_a1: a,
            rpem_b0: a,
            ..Self::default()
        }
    }
    /// Every array of its header's robot's length, nothing past it.
    pub fn has_shape(&self) -> bool {
        let per_dof =
            [&self.outputs, &self.desired, &self.s, &self.eta, &self.k, &self.command, &self.rpem_a1, &self.rpem_b0];
        self.header.robot.dims().is_some_and(|d| {
            per_dof.iter().all(|a| a.len() == d.dof && a.is_canonical())
                && self.ee_error_m.len() == d.end_effectors
                && self.ee_error_m.is_canonical()
        })
    }
}

wire_enum! {
    /// Mission phases (sine: tracking; capture: approach, reach, grasp/hold).
    Phase {
        Track = 0, "TRACK";
        Approach = 1, "APPROACH";
        Reach = 2, "REACH";
        Hold = 3, "HOLD";
    }
}

/// Controller codes in [`Telemetry::controller`]: positions in
/// [`ControllerKind::ALL`](crate::config::ControllerKind::ALL).
pub mod controller {
    pub fn name(c: u32) -> &'static str {
        crate::config::ControllerKind::name_of_code(c)
    }
}

/// Estimator codes in [`Telemetry::estimator`]: positions in
/// [`EstimatorKind::ALL`](crate::config::EstimatorKind::ALL).
pub mod estimator {
    pub fn name(c: u32) -> &'static str {
        crate::config::EstimatorKind::name_of_code(c)
    }
}

wire_enum! {
    /// How much an event matters (F Prime's severities, the ones we use).
    Severity {
        /// Normal progress of the mission.
        Activity = 0, "ACTIVITY";
        /// Off-nominal but handled (the vehicle protected itself).
        Warning = 1, "WARNING";
    }
}

wire_enum! {
    /// What an [`Event`] reports. (Codes 5 and 7 are retired.)
    EventKind {
        MissionStart = 1, "MISSION_START";
        MissionEnd = 2, "MISSION_END";
        SafeEntered = 3, "SAFE_ENTERED";
        SafeLeft = 4, "SAFE_LEFT";
        EstimatorReset = 6, "ESTIMATOR_RESET";
        ControlFallback = 8, "CONTROL_FALLBACK";
        CommandAccepted = 9, "COMMAND_ACCEPTED";
        CommandRejected = 10, "COMMAND_REJECTED";
        CommandsDropped = 11, "COMMANDS_DROPPED";
        WarmRestart = 12, "WARM_RESTART";
        ColdStart = 13, "COLD_START";
    }
}

impl EventKind {
    pub const fn severity(self) -> Severity {
        match self {
            EventKind::SafeEntered
            | EventKind::EstimatorReset
            | EventKind::ControlFallback
            | EventKind::CommandRejected
            | EventKind::CommandsDropped
            | EventKind::WarmRestart
            | EventKind::ColdStart => Severity::Warning,
            EventKind::MissionStart | EventKind::MissionEnd | EventKind::SafeLeft | EventKind::CommandAccepted => {
                Severity::Activity
            }
        }
    }

    /// The operator's line for this kind; `{code}` is the event's text code.
    pub const fn format(self) -> &'static str {
        match self {
            EventKind::MissionStart => "mission started",
            EventKind::MissionEnd => "mission ended",
            EventKind::SafeEntered => "SAFE entered ({code}): zero actuation",
            EventKind::SafeLeft => "SAFE left ({code}): control resumes",
            EventKind::EstimatorReset => "estimator reset to its prior ({code})",
            EventKind::ControlFallback => "control step fell back ({code})",
            EventKind::CommandAccepted => "command accepted: {code}",
            EventKind::CommandRejected => "command rejected: {code}",
            EventKind::CommandsDropped => "commands beyond the rate limit dropped ({code})",
            EventKind::WarmRestart => "flight restarted from its checkpoint ({code})",
            EventKind::ColdStart => "flight started cold: {code}",
        }
    }
}

/// Something that happened, with a short text code.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.Event.v4")]
pub struct Event {
    pub header: Header,
    /// An [`EventKind`] code.
    pub kind: u32,
    /// NUL-padded ASCII.
    pub code: [u8; 32],
}

impl Event {
    pub fn new(header: Header, kind: EventKind, code: &str) -> Self {
        Self::from_parts(header, kind, &[code])
    }
    /// The code `parts` joined, cut at 32 bytes (no allocation).
    pub fn from_parts(header: Header, kind: EventKind, parts: &[&str]) -> Self {
        let mut c = [0u8; 32];
        for (d, s) in c.iter_mut().zip(parts.iter().flat_map(|p| p.bytes())) {
            *d = s;
        }
        Self { header, kind: kind.code(), code: c }
    }
    /// The kind, if the code is one we know.
    pub fn kind(&self) -> Option<EventKind> {
        EventKind::try_from(self.kind).ok()
    }
    /// The operator's line: severity, kind and its format with the code filled in.
    pub fn describe(&self) -> String {
        match self.kind() {
            Some(k) => {
                format!("{:<8} {:<15} {}", k.severity().name(), k.name(), k.format().replace("{code}", self.code_str()))
            }
            None => format!("{:<8} {:<15} {}", "?", format!("EVENT {}", self.kind), self.code_str()),
        }
    }
    pub fn code_str(&self) -> &str {
        let n = self.code.iter().position(|&b| b == 0).unwrap_or(32);
        std::str::from_utf8(&self.code[..n]).unwrap_or("?")
    }
}

/// Service name `sffr/<instance>/<topic>`.
pub fn service_name(instance: &str, topic: &str) -> String {
    format!("sffr/{instance}/{topic}")
}

/// Topics.
pub mod topic {
    pub const SENSOR: &str = "sensor";
    pub const SENSOR_READY: &str = "sensor_ready";
    pub const COMMAND: &str = "command";
    pub const COMMAND_READY: &str = "command_ready";
    pub const TELEMETRY: &str = "telemetry";
    pub const EVENTS: &str = "events";
    /// Plant → ground: [`MissionInfo`](crate::mission_info::MissionInfo), every second.
    pub const MISSION: &str = "mission";
    /// Ground → flight: [`Telecommand`](crate::telecommand::Telecommand).
    pub const TELECOMMAND: &str = "telecommand";
    /// Flight → ground: [`CommandAck`](crate::telecommand::CommandAck).
    pub const COMMAND_ACK: &str = "command_ack";
}
