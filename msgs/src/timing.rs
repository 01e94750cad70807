//! A fixed-rate loop's timing figures as its process reports them (in
//! telemetry, `flight.json` / `plant.json` and `summary.json`):
//! deadlines, release jitter, execution and response time, and each
//! phase of the cycle — every quantity with its high-water mark's cycle
//! and mission time (docs/design/timing.md).

use crate::Bounded;
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

wire_enum! {
    /// The phases of a cycle, timed back to back: a cycle's phases add up
    /// to its execution time. The flight's run from `receive` to
    /// `snapshot`, the plant's from `plant_commands` to `publish`.
    CyclePhase {
        /// The newest sensor frames taken off the bus and checked.
        Receive = 0, "receive";
        /// The cycle's inputs written to the warm-restart journal.
        Journal = 1, "journal";
        /// Telecommands taken off the bus and judged.
        Telecommands = 2, "telecommands";
        /// The stale count, the SAFE transitions and their events.
        Mode = 3, "mode";
        /// The complementary filters on the frame.
        Navigation = 4, "navigation";
        /// The plan, the measured outputs and the sliding variables.
        Outputs = 5, "outputs";
        /// The estimator's update and prediction (RPEM), or the flight
        /// model's J, H and C (model mode).
        Estimator = 6, "estimator";
        /// The switching gain and the reaching step.
        Law = 7, "law";
        /// The input solve `B̂1 u = r` (or the model's inverse dynamics).
        InputSolve = 8, "input_solve";
        /// Saturation and the modulators.
        Shape = 9, "shape";
        /// The command (and the estimator's events) published.
        Command = 10, "command";
        /// The telemetry built and published (decimated).
        Telemetry = 11, "telemetry";
        /// The warm-restart snapshot (when one is due).
        Snapshot = 12, "snapshot";
        /// The plant: the flight's commands taken off the bus.
        PlantCommands = 13, "plant_commands";
        /// The plant: one integration step of the truth.
        Integrate = 14, "integrate";
        /// The plant: the sensor frame measured.
        Sense = 15, "sense";
        /// The plant: the frame (and the mission) published.
        Publish = 16, "publish";
    }
}

/// How many [`CyclePhase`] codes there are (codes are `0..PHASES`).
pub const PHASES: usize = CyclePhase::ALL.len();

/// Capacity of one loop's phase table (the flight's 13 phases fit).
pub const PHASES_MAX: usize = 16;

/// Quantiles of one timed quantity (µs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct Percentiles {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    /// How many values the quantiles are of; 0: not measured (the
    /// quantiles are then 0 and mean nothing).
    #[serde(default)]
    pub samples: u64,
}

impl Percentiles {
    pub fn measured(&self) -> bool {
        self.samples > 0
    }
}

/// Where a quantity's high-water mark (its quantiles' `max`) was seen.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct Worst {
    /// The loop's cycle (the flight: its control cycle, as in
    /// [`Telemetry::cycle`](crate::Telemetry); the plant: its step).
    pub cycle: u64,
    /// Mission time of that cycle (s).
    pub time_s: f64,
}

/// One phase of the cycle: its time per cycle it ran in, and its worst.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct PhaseTiming {
    /// A [`CyclePhase`] code (its name in JSON).
    #[serde(serialize_with = "phase_out", deserialize_with = "phase_in")]
    pub phase: u32,
    pub us: Percentiles,
    pub worst: Worst,
}

impl PhaseTiming {
    pub fn name(&self) -> &'static str {
        CyclePhase::name_of(self.phase)
    }
}

/// A phase by name in JSON (people read it), by code in postcard.
fn phase_out<S: Serializer>(code: &u32, s: S) -> Result<S::Ok, S::Error> {
    if s.is_human_readable() {
        s.serialize_str(CyclePhase::name_of(*code))
    } else {
        s.serialize_u32(*code)
    }
}

fn phase_in<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    use serde::de::Error;
    if !d.is_human_readable() {
        return u32::deserialize(d);
    }
    let name = String::deserialize(d)?;
    CyclePhase::from_name(&name)
        .map(CyclePhase::code)
        .ok_or_else(|| D::Error::custom(format!("unknown cycle phase {name:?}")))
}

/// Loop statistics of a fixed-rate loop (µs), like `cyclictest`, and its
/// timing analysis: release jitter (`wakeup_us`), execution time
/// (`compute_us`, the sum of `phases`) and response time (`response_us`)
/// kept apart, each with its worst cycle.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct LoopStats {
    pub cycles: u64,
    /// Periods whose deadline passed without their cycle completing
    /// (skipped periods included).
    pub deadline_misses: u64,
    /// Of the misses, the periods slept through because a cycle overran
    /// (timer overruns): no cycle ran for them.
    pub skipped_cycles: u64,
    /// Release jitter (wake-up latency): actual start − planned start of
    /// the earliest period not yet served.
    pub wakeup_us: Percentiles,
    #[serde(default)]
    pub wakeup_worst: Worst,
    /// After the wake-up, the wait for the period's sensor frame (a
    /// phase-locked realtime loop, `runtime.frame_lead_us`; ~0 otherwise).
    pub frame_wait_us: Percentiles,
    /// Execution time of the cycle: the sum of its phases (the frame wait
    /// not included).
    pub compute_us: Percentiles,
    #[serde(default)]
    pub compute_worst: Worst,
    /// Response time: from the period's planned start (the earliest not
    /// yet served) to the end of its cycle (command sent). A response
    /// over the period is a deadline miss.
    #[serde(default)]
    pub response_us: Percentiles,
    #[serde(default)]
    pub response_worst: Worst,
    /// Of the compute time, the control law's step alone (estimator and
    /// law; not the link, SAFE logic, command or telemetry). All zero
    /// until a law step has run.
    pub law_us: Percentiles,
    /// Age of the sensor frame used at the cycle start: from its stamp
    /// (`Header.sender_mono_ns`, the plant's or the rig's publish time).
    pub sensor_age_us: Percentiles,
    /// From the frame's stamp to the end of the cycle that sent the
    /// command answering it (the flight's view of sensor → command).
    pub sensor_to_command_us: Percentiles,
    /// Times SAFE mode was entered.
    pub safe_entries: u64,
    /// Each phase the cycles ran, in code order (empty: not timed).
    #[serde(default)]
    pub phases: Bounded<PhaseTiming, PHASES_MAX>,
}

impl LoopStats {
    /// The timing of `phase`, if the loop ran it.
    pub fn phase(&self, phase: CyclePhase) -> Option<&PhaseTiming> {
        self.phases.iter().find(|p| p.phase == phase.code())
    }
}

/// The response time's maximum over each block of `block_periods`
/// control periods, in mission order: the series a block-maxima
/// extreme-value fit needs (the histograms keep no order, and a per-cycle
/// series of a 30-minute soak would be 450 000 values).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BlockMaxima {
    /// Periods a block spans (slept-through periods count).
    pub block_periods: u64,
    /// The control period (s).
    pub period_s: f64,
    /// Each whole block's largest response time (µs).
    pub response_max_us: Vec<f32>,
    /// Blocks past the capacity reserved at start, not kept.
    pub dropped: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_read_by_name_in_json_and_by_code_in_postcard() {
        let mut l = LoopStats::default();
        let p = PhaseTiming { phase: CyclePhase::InputSolve.code(), ..Default::default() };
        l.phases = Bounded::from_slice(&[p]).unwrap();
        let json = serde_json::to_string(&l).unwrap();
        assert!(json.contains(r#""phase":"input_solve""#), "{json}");
        assert_eq!(serde_json::from_str::<LoopStats>(&json).unwrap(), l);
        let bytes = postcard::to_allocvec(&l).unwrap();
        assert_eq!(postcard::from_bytes::<LoopStats>(&bytes).unwrap(), l);
        let bad = json.replace("input_solve", "warp_drive");
        let e = serde_json::from_str::<LoopStats>(&bad).unwrap_err().to_string();
        assert!(e.contains("unknown cycle phase \"warp_drive\""), "{e}");
    }

    #[test]
    fn codes_index_the_phase_tables() {
        for (i, p) in CyclePhase::ALL.iter().enumerate() {
            assert_eq!(p.code() as usize, i, "{p}");
        }
    }
}
