//! The figures of merit of one mission, in two halves computed where their
//! inputs are, and the `summary.json` that joins them.
//!
//! * [`FlightReport`]: what the flight side measures from its own sensor
//!   frames and its own state (tracking, chattering counts, estimator
//!   statistics, loop timing). The flight process writes it.
//! * [`PlantReport`]: what only the truth side knows (energy consumed,
//!   the nominal energy of the planned motion on the true robot, thruster
//!   bookkeeping). The plant process (or the HIL bridge) writes it.
//! * [`Summary`]: both, plus the chattering intensity factor
//!   CIF = E / E_nom (paper Eq. 56) and the success verdict. The launcher
//!   (or the in-process simulator) assembles it.

use crate::config::{LaunchConfig, Scenario};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EstimatorError {
    /// 1-based output (sub-system i).
    pub output: usize,
    /// 1-based input (sub-system j).
    pub input: usize,
    /// Mean and variance of the one-step prediction error of the model
    /// that holds (i, j): under `estimator.rpem.structure = "per-output"`
    /// output i's multi-input model (every (i, j) of one output shares
    /// them), under `"per-pair"` the pair's own SISO model.
    pub mean: f64,
    pub variance: f64,
}

/// The control step's compute time over a mission (µs): median, 99th
/// percentile and the longest.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct StepTimes {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Gains {
    pub lambda: Vec<f64>,
    pub eta0: Vec<f64>,
    pub s_act: Vec<f64>,
    pub f_bound: Vec<f64>,
    pub d_diag: f64,
    pub d_offdiag: f64,
    pub erp: String,
    /// `control.uncertainty`: `fixed` or `estimated` (D, F per cycle).
    #[serde(default)]
    pub uncertainty: String,
    /// `estimator.rpem.structure`: `per-output` or `per-pair`.
    #[serde(default)]
    pub structure: String,
}

/// Identified against true input gains (in-process runs only: the one
/// place that sees both the flight's estimator and the truth). Relative
/// error |b̂ − b| / |b| of each output's gain on its dominant input, over
/// the second half of the mission.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GainError {
    pub median: f64,
    pub p95: f64,
    /// Median per output (14).
    pub per_output_median: Vec<f64>,
    /// Fraction of samples whose error is within the D_ii the law used on
    /// that cycle (`control.d_diag`, or the estimated one): how often the
    /// declared gain uncertainty of Eq. (29) really held.
    pub within_d: f64,
    /// Samples per output.
    pub samples: u64,
}

/// Cycles on which the control step fell back, by cause (each also raises
/// a `CONTROL_FALLBACK` event on its 1st, 10th, 100th, … occurrence).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct Fallbacks {
    /// Model mode: the flight model's mass matrix H was not positive
    /// definite (the free acceleration taken as zero).
    pub h_not_pd: u64,
    /// Model mode: the output Jacobian J was singular (zero acceleration).
    pub j_singular: u64,
    /// The MIMO sliding condition (Eq. 29) had no positive K: the diagonal
    /// bound was used.
    pub k_no_positive: u64,
    /// Some command entry was not finite and was zeroed.
    pub u_non_finite: u64,
    /// `control.uncertainty = "estimated"`: B̂1 was singular, so D could
    /// not be mapped; the mission file's fixed D was used.
    #[serde(default)]
    pub d_unavailable: u64,
}

/// The flight side's half (`flight.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FlightReport {
    pub scenario: String,
    pub controller: String,
    pub estimator: String,
    pub base_actuators: String,
    /// Mission time of the last sensor frame (s).
    #[serde(deserialize_with = "nan::scalar")]
    pub duration_s: f64,
    pub seed: u64,
    #[serde(deserialize_with = "nan::scalar")]
    pub flight_rate_hz: f64,
    /// Tracking from the sensor frames.
    #[serde(flatten)]
    pub tracking: Tracking,
    /// Σ_k |u(k) − u(k−1)| per actuator at the control rate (N, N·m).
    #[serde(deserialize_with = "nan::vec")]
    pub total_variation: Vec<f64>,
    pub sign_changes_u: Vec<u64>,
    pub sign_changes_s: Vec<u64>,
    /// Per output, the fraction of cycles with |s_i| ≥ s*_act,i: how much of
    /// the mission Eq. 30's full reaching gain η0 acts (RSMC), i.e. how far
    /// from the surface each law flies.
    #[serde(default)]
    pub beyond_s_act_fraction: Vec<f64>,
    pub estimator_error: Vec<EstimatorError>,
    /// Compute time of one control step (µs); null with `--no-timing`.
    pub control_step_us: Option<StepTimes>,
    /// Simulated seconds per wall-clock second; null with `--no-timing`.
    pub real_time_factor: Option<f64>,
    pub k_fallback_cycles: u64,
    #[serde(default)]
    pub fallbacks: Fallbacks,
    pub estimator_resets: u64,
    pub diverged: bool,
    /// Why the flight ended the mission before its last cycle (the plant
    /// stopped answering, a signal), having entered SAFE and sent END;
    /// absent when the mission ran to its end or diverged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aborted: Option<String>,
    /// Telecommands the flight took off the bus, judged and dropped.
    #[serde(default)]
    pub commands: crate::telecommand::CommandCounters,
    pub gains: Gains,
    /// Loop statistics of the flight process (absent in one process).
    #[serde(rename = "loop", default, skip_serializing_if = "Option::is_none")]
    pub r#loop: Option<crate::messages::LoopStats>,
    /// The response time's block maxima (a realtime loop; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response_blocks: Option<crate::timing::BlockMaxima>,
    /// The real-time setup in effect (absent in one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime_setup: Option<RealtimeInEffect>,
    /// Each warm restart of the flight process during the mission, oldest first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub restarts: Vec<Restart>,
    /// Why this process started cold although a checkpoint was there
    /// (absent: a warm start, or no checkpoint to refuse).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cold_start: Option<String>,
    /// The warm-restart checkpoint this process wrote (absent when off or in one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<CheckpointStats>,
}

/// What the flight process's checkpoint cost (`flight.checkpoint`).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CheckpointStats {
    /// The mapped region, the last snapshot, the largest journal entry (bytes).
    pub region_bytes: u64,
    pub snapshot_bytes: u64,
    pub entry_bytes: u64,
    pub snapshot_every: u64,
    /// Per cycle, the journal entry and the snapshot when one was due (µs).
    pub write_us: crate::messages::Percentiles,
    /// The cycles that wrote a snapshot: the snapshot alone (µs).
    pub snapshot_us: crate::messages::Percentiles,
}

/// One warm restart of the flight process (docs/design/warm-restart.md).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Restart {
    /// Mission time of the newest frame the restored state had flown on (s).
    pub sim_time_s: f64,
    /// Control cycles flown before the crash (the restored state's).
    pub cycle: u64,
    /// Cycles the snapshot held and the journal's cycles replayed after it.
    pub snapshot_cycle: u64,
    pub replayed_cycles: u64,
    /// Outage: the last command before the crash to the first after it
    /// (ms, CLOCK_MONOTONIC of both processes).
    pub outage_ms: f64,
    /// Sensor frames the plant sent during the outage, never flown on.
    pub frames_missed: u64,
}

/// How `sffr launch` supervised the flight process (present when it
/// restarted it or gave up).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Supervision {
    /// The policy: restarts allowed within the window (s).
    pub max_restarts: u32,
    pub window_s: f64,
    /// Each abnormal exit of a flight process, as the launcher saw it.
    pub flight_exits: Vec<String>,
    /// The flight's record of each warm restart.
    pub restarts: Vec<Restart>,
    /// Why the last flight process started cold, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cold_start: Option<String>,
    /// Why the launcher stopped restarting (the mission was aborted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gave_up: Option<String>,
}

/// Tracking figures of one mission, from the sensor frames (flight side)
/// or from the truth (plant side).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Tracking {
    /// Output minus the flight's reference, RMS and max per output (output units).
    #[serde(deserialize_with = "nan::vec")]
    pub tracking_rms: Vec<f64>,
    #[serde(deserialize_with = "nan::vec")]
    pub tracking_max: Vec<f64>,
    /// Capture only: end-effector distance to its grasp point at the end,
    /// and its maximum after release + reach + settle (m).
    #[serde(deserialize_with = "nan::vec")]
    pub ee_error_final_m: Vec<f64>,
    #[serde(deserialize_with = "nan::vec")]
    pub ee_error_max_after_settle_m: Vec<f64>,
    /// Capture only, per arm with `pose` (output-list order): the angle
    /// between its hand's attitude and the planned one at the end (rad).
    #[serde(default, deserialize_with = "nan::vec", skip_serializing_if = "Vec::is_empty")]
    pub ee_attitude_error_final_rad: Vec<f64>,
}

/// Tracking scored on the truth against the reference the flight flew
/// (the plant rebuilds the flight's plan from the mission file, the flight
/// model it declares and the first frame it was sent); the end-effectors
/// against the real target's grasp points.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct TruthTracking {
    #[serde(flatten)]
    pub tracking: Tracking,
    /// Some true output beyond the divergence limit, or non-finite.
    pub diverged: bool,
}

/// The truth side's half (`plant.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PlantReport {
    #[serde(deserialize_with = "nan::scalar")]
    pub plant_rate_hz: f64,
    /// Plant time at the end (s).
    #[serde(deserialize_with = "nan::scalar")]
    pub time_s: f64,
    /// Energy consumed per actuator, ∫|u_k ẋ_k| dt on the truth (J).
    #[serde(deserialize_with = "nan::vec")]
    pub energy_per_actuator_j: Vec<f64>,
    /// The same functional on the inverse-dynamics inputs along the
    /// planned motion on the true robot (J): CIF's denominator.
    #[serde(deserialize_with = "nan::scalar")]
    pub nominal_energy_j: f64,
    /// Largest inverse-kinematics residual along the plan (m).
    #[serde(deserialize_with = "nan::scalar")]
    pub nominal_ik_residual: f64,
    /// On-off valve events per base channel.
    pub onoff_switches: Vec<u64>,
    /// On-off amplitudes per base axis (N, N·m; zero for servo bases).
    #[serde(deserialize_with = "nan::vec")]
    pub onoff_amplitude: Vec<f64>,
    /// The fuel figure (N·s): Σ over base force axes of ∫|F| dt, or with a
    /// thruster cluster Σ thrust × time open over its thrusters.
    #[serde(deserialize_with = "nan::scalar")]
    pub thruster_impulse_ns: f64,
    /// The same figure along the plan (N·s): the inverse-dynamics forces'
    /// impulse, or with a cluster the least thrust that makes the plan's
    /// wrench, integrated. The impulse (fuel) CIF's denominator.
    #[serde(default)]
    pub nominal_impulse_ns: f64,
    /// Tracking on the truth; absent from a rig (HIL), whose truth the
    /// ground never sees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthTracking>,
    /// Three processes only: from the plant publishing a sensor frame to
    /// the plant receiving the command that answers it (µs, CLOCK_MONOTONIC
    /// on both ends: the flight's wait, compute and both IPC hops). Under
    /// HIL the bridge's end: a frame's arrival from the rig to its answer
    /// leaving for the rig (the wire not included; the rig measures the
    /// full round trip).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_to_command_us: Option<crate::messages::Percentiles>,
    /// HIL only: a frame stamped at the rig (its `sender_mono_ns`, this
    /// host's clock) → its answer leaving the bridge for the rig (µs): the
    /// rig → bridge → flight → bridge round trip, all but the one datagram
    /// back to the rig. Absent when the rig's stamps are not on this
    /// host's clock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_to_command_us: Option<crate::messages::Percentiles>,
    /// The real-time setup in effect (absent in one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime_setup: Option<RealtimeInEffect>,
    /// A plant on its own clock: time it held zero because no command came
    /// within `runtime.command_timeout_periods` (s), and how many times
    /// that began.
    #[serde(default)]
    pub zero_command_s: f64,
    #[serde(default)]
    pub command_timeouts: u64,
    /// Loop statistics of the plant's own clock (a realtime plant; absent
    /// in lockstep and in one process): its steps, their phases and
    /// deadlines at the plant's rate.
    #[serde(rename = "loop", default, skip_serializing_if = "Option::is_none")]
    pub r#loop: Option<crate::messages::LoopStats>,
}

/// The real-time setup in effect in one process: what the host granted,
/// not what the mission file asked for (the refusals say the difference).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RealtimeInEffect {
    /// SCHED_FIFO priority; 0 = normal scheduling.
    pub sched_fifo_priority: i32,
    pub mlockall: bool,
    /// CPUs the process is pinned to; empty = not pinned.
    pub cpu_affinity: Vec<usize>,
    /// The CPU idle-latency request held on `/dev/cpu_dma_latency` (µs);
    /// none when not asked for or refused.
    pub cpu_dma_latency_us: Option<i32>,
    /// Each step the host refused, and why.
    pub refused: Vec<String>,
}

/// The real-time setup of each process of a mission.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RealtimeSetups {
    pub flight: Option<RealtimeInEffect>,
    pub plant: Option<RealtimeInEffect>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub scenario: String,
    pub controller: String,
    pub estimator: String,
    pub base_actuators: String,
    #[serde(deserialize_with = "nan::scalar")]
    pub duration_s: f64,
    pub seed: u64,
    #[serde(deserialize_with = "nan::scalar")]
    pub flight_rate_hz: f64,
    #[serde(deserialize_with = "nan::scalar")]
    pub plant_rate_hz: f64,
    /// Energy consumed, Σ_k ∫|u_k ẋ_k| dt on the truth (J).
    #[serde(deserialize_with = "nan::scalar")]
    pub energy_j: f64,
    #[serde(deserialize_with = "nan::vec")]
    pub energy_per_actuator_j: Vec<f64>,
    /// Same functional on the inverse-dynamics inputs along the plan (J).
    #[serde(deserialize_with = "nan::scalar")]
    pub nominal_energy_j: f64,
    /// Chattering intensity factor E / E_nom (paper Eq. 56).
    #[serde(deserialize_with = "nan::scalar")]
    pub cif: f64,
    /// Where the tracking figures below come from: `truth` (the plant
    /// scored the true state) or `sensors` (a rig: the flight's frames).
    pub tracking_source: String,
    /// Tracking error per output over the mission (output units).
    #[serde(deserialize_with = "nan::vec")]
    pub tracking_rms: Vec<f64>,
    #[serde(deserialize_with = "nan::vec")]
    pub tracking_max: Vec<f64>,
    /// Capture only: end-effector distance to its grasp point at the end,
    /// and its maximum after release + reach + settle (m).
    #[serde(deserialize_with = "nan::vec")]
    pub ee_error_final_m: Vec<f64>,
    #[serde(deserialize_with = "nan::vec")]
    pub ee_error_max_after_settle_m: Vec<f64>,
    /// See [`Tracking::ee_attitude_error_final_rad`].
    #[serde(default, deserialize_with = "nan::vec", skip_serializing_if = "Vec::is_empty")]
    pub ee_attitude_error_final_rad: Vec<f64>,
    /// The same as the flight saw them in its sensor frames (equal to the
    /// above with noise-free sensors, up to the last frame).
    #[serde(deserialize_with = "nan::vec")]
    pub sensed_tracking_rms: Vec<f64>,
    #[serde(deserialize_with = "nan::vec")]
    pub sensed_ee_error_final_m: Vec<f64>,
    /// Σ_k |u(k) − u(k−1)| per actuator at the control rate (N, N·m).
    #[serde(deserialize_with = "nan::vec")]
    pub total_variation: Vec<f64>,
    pub sign_changes_u: Vec<u64>,
    pub sign_changes_s: Vec<u64>,
    /// See [`FlightReport::beyond_s_act_fraction`].
    #[serde(default)]
    #[serde(deserialize_with = "nan::vec")]
    pub beyond_s_act_fraction: Vec<f64>,
    /// On-off valve events per base channel.
    pub onoff_switches: Vec<u64>,
    #[serde(deserialize_with = "nan::vec")]
    pub onoff_amplitude: Vec<f64>,
    /// The fuel figure (N·s), see [`PlantReport::thruster_impulse_ns`].
    #[serde(deserialize_with = "nan::scalar")]
    pub thruster_impulse_ns: f64,
    /// The same along the plan (N·s) and the impulse CIF, impulse over
    /// nominal impulse (the fuel figure beside the energy CIF).
    #[serde(default)]
    #[serde(deserialize_with = "nan::scalar")]
    pub nominal_impulse_ns: f64,
    #[serde(default)]
    #[serde(deserialize_with = "nan::scalar")]
    pub impulse_cif: f64,
    pub estimator_error: Vec<EstimatorError>,
    /// Compute time of one control step (µs); null with `--no-timing`.
    pub control_step_us: Option<StepTimes>,
    /// Simulated seconds per wall-clock second; null with `--no-timing`.
    pub real_time_factor: Option<f64>,
    pub k_fallback_cycles: u64,
    pub fallbacks: Fallbacks,
    pub estimator_resets: u64,
    #[serde(deserialize_with = "nan::scalar")]
    pub nominal_ik_residual: f64,
    pub diverged: bool,
    /// The flight's reason for ending early (see [`FlightReport::aborted`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aborted: Option<String>,
    /// capture: not diverged, not aborted, and both end-effectors within
    /// `capture.success_tolerance_m` of their grasp points at the end;
    /// sine: not diverged and every output's RMS error ≤ 5 % of its amplitude.
    pub success: bool,
    pub gains: Gains,
    /// Identified vs true gains (`sffr sim` in `rpem` mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_error: Option<GainError>,
    /// Loop statistics of the flight process (absent in one process).
    #[serde(rename = "loop", default, skip_serializing_if = "Option::is_none")]
    pub r#loop: Option<crate::messages::LoopStats>,
    /// Sensor frame to answering command, measured at the plant (see
    /// [`PlantReport::sensor_to_command_us`]; absent in one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_to_command_us: Option<crate::messages::Percentiles>,
    /// See [`PlantReport::rig_to_command_us`] (HIL only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_to_command_us: Option<crate::messages::Percentiles>,
    /// Each process's real-time setup in effect (absent in one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime_setup: Option<RealtimeSetups>,
    /// See [`PlantReport::zero_command_s`] and [`PlantReport::command_timeouts`].
    #[serde(default)]
    #[serde(deserialize_with = "nan::scalar")]
    pub zero_command_s: f64,
    #[serde(default)]
    pub command_timeouts: u64,
    /// Restarts of the flight process (`sffr launch`; absent when none died).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supervision: Option<Supervision>,
    /// See [`FlightReport::checkpoint`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<CheckpointStats>,
    /// See [`PlantReport::loop`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_loop: Option<crate::messages::LoopStats>,
}

impl Summary {
    /// Join the two halves of one mission.
    pub fn assemble(cfg: &LaunchConfig, f: FlightReport, p: PlantReport) -> Self {
        let energy_j: f64 = p.energy_per_actuator_j.iter().sum();
        let (source, t, truth_diverged) = match p.truth {
            Some(t) => ("truth", t.tracking, t.diverged),
            None => ("sensors", f.tracking.clone(), false),
        };
        let diverged = f.diverged || truth_diverged;
        let success = !diverged
            && f.aborted.is_none()
            && match cfg.mission.scenario {
                Scenario::Capture => {
                    t.ee_error_final_m.iter().all(|&e| e <= cfg.capture.success_tolerance_m)
                        && t.ee_attitude_error_final_rad.iter().all(|&e| e <= cfg.capture.success_tolerance_rad)
                }
                Scenario::Sine => t.tracking_rms.iter().zip(&cfg.sine.amplitude).all(|(r, a)| *r <= 0.05 * a.abs()),
            };
        Summary {
            scenario: f.scenario,
            controller: f.controller,
            estimator: f.estimator,
            base_actuators: f.base_actuators,
            duration_s: p.time_s,
            seed: f.seed,
            flight_rate_hz: f.flight_rate_hz,
            plant_rate_hz: p.plant_rate_hz,
            energy_j,
            energy_per_actuator_j: p.energy_per_actuator_j,
            nominal_energy_j: p.nominal_energy_j,
            cif: energy_j / p.nominal_energy_j,
            tracking_source: source.into(),
            tracking_rms: t.tracking_rms,
            tracking_max: t.tracking_max,
            ee_error_final_m: t.ee_error_final_m,
            ee_error_max_after_settle_m: t.ee_error_max_after_settle_m,
            ee_attitude_error_final_rad: t.ee_attitude_error_final_rad,
            sensed_tracking_rms: f.tracking.tracking_rms,
            sensed_ee_error_final_m: f.tracking.ee_error_final_m,
            total_variation: f.total_variation,
            sign_changes_u: f.sign_changes_u,
            sign_changes_s: f.sign_changes_s,
            beyond_s_act_fraction: f.beyond_s_act_fraction,
            onoff_switches: p.onoff_switches,
            onoff_amplitude: p.onoff_amplitude,
            thruster_impulse_ns: p.thruster_impulse_ns,
            nominal_impulse_ns: p.nominal_impulse_ns,
            impulse_cif: p.thruster_impulse_ns / p.nominal_impulse_ns,
            estimator_error: f.estimator_error,
            control_step_us: f.control_step_us,
            // The flight's wall clock covers the mission; the plant's time is the truth's.
            real_time_factor: f.real_time_factor,
            k_fallback_cycles: f.k_fallback_cycles,
            fallbacks: f.fallbacks,
            estimator_resets: f.estimator_resets,
            nominal_ik_residual: p.nominal_ik_residual,
            diverged,
            aborted: f.aborted,
            success,
            gains: f.gains,
            gain_error: None,
            r#loop: f.r#loop,
            sensor_to_command_us: p.sensor_to_command_us,
            rig_to_command_us: p.rig_to_command_us,
            realtime_setup: (f.realtime_setup.is_some() || p.realtime_setup.is_some())
                .then_some(RealtimeSetups { flight: f.realtime_setup, plant: p.realtime_setup }),
            checkpoint: f.checkpoint,
            plant_loop: p.r#loop,
            zero_command_s: p.zero_command_s,
            command_timeouts: p.command_timeouts,
            supervision: (!f.restarts.is_empty() || f.cold_start.is_some()).then(|| Supervision {
                restarts: f.restarts,
                cold_start: f.cold_start,
                ..Default::default()
            }),
        }
    }
}

/// The `p`-quantile (0 ≤ p ≤ 1, nearest rank) of samples already sorted
/// ascending; NaN when there are none. The one percentile rule of the tree
/// (benchmarks, the sweep, the control-step figures).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize]
}

/// Sort `samples` and take the `p`-quantile ([`quantile_sorted`]).
pub fn quantile(samples: &mut [f64], p: f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    quantile_sorted(samples, p)
}

impl StepTimes {
    /// p50, p99 and max of `samples` (sorted in place); None when empty.
    pub fn of(samples: &mut [f64]) -> Option<Self> {
        if samples.is_empty() {
            return None;
        }
        samples.sort_by(f64::total_cmp);
        Some(Self {
            p50: quantile_sorted(samples, 0.5),
            p99: quantile_sorted(samples, 0.99),
            max: quantile_sorted(samples, 1.0),
        })
    }
}

/// JSON writes a NaN (an end-effector error never measured, say) as null;
/// read null back as NaN so a report survives its round trip.
mod nan {
    use serde::{Deserialize, Deserializer};

    pub fn scalar<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(d)?.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}
