//! `summary.json`: the figures of merit of one run (SPEC §4.5).

use serde::Serialize;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EstimatorError {
    /// 1-based output (sub-system i).
    pub output: usize,
    /// 1-based input (sub-system j).
    pub input: usize,
    /// Mean and variance of output i's one-step prediction error (its
    /// model covers all of its prominent inputs, so every (i, j) of one
    /// output shares them).
    pub mean: f64,
    pub variance: f64,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Percentiles {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Gains {
    pub lambda: Vec<f64>,
    pub eta0: Vec<f64>,
    pub s_act: Vec<f64>,
    pub f_bound: Vec<f64>,
    pub d_diag: f64,
    pub d_offdiag: f64,
    pub erp: String,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub scenario: String,
    pub controller: String,
    pub estimator: String,
    pub base_actuators: String,
    pub duration_s: f64,
    pub seed: u64,
    pub flight_rate_hz: f64,
    pub plant_rate_hz: f64,
    /// Energy consumed, Σ_k ∫|u_k ẋ_k| dt on the truth (J).
    pub energy_j: f64,
    pub energy_per_actuator_j: Vec<f64>,
    /// Same functional on the inverse-dynamics inputs along the plan (J).
    pub nominal_energy_j: f64,
    /// Chattering intensity factor E / E_nom (Eq. 56).
    pub cif: f64,
    /// Tracking error per output over the mission (output units).
    pub tracking_rms: Vec<f64>,
    pub tracking_max: Vec<f64>,
    /// Capture only: end-effector distance to its grasp point at the end,
    /// and its maximum after release + reach + settle (m).
    pub ee_error_final_m: Vec<f64>,
    pub ee_error_max_after_settle_m: Vec<f64>,
    /// Σ_k |u(k) − u(k−1)| per actuator at the control rate (N, N·m).
    pub total_variation: Vec<f64>,
    pub sign_changes_u: Vec<u64>,
    pub sign_changes_s: Vec<u64>,
    /// On-off valve events per base channel.
    pub onoff_switches: Vec<u64>,
    pub onoff_amplitude: Vec<f64>,
    /// Σ over base force axes of ∫|F| dt (N·s).
    pub thruster_impulse_ns: f64,
    pub estimator_error: Vec<EstimatorError>,
    /// Compute time of one control step (µs); null with `--no-timing`.
    pub control_step_us: Option<Percentiles>,
    /// Simulated seconds per wall-clock second; null with `--no-timing`.
    pub real_time_factor: Option<f64>,
    pub k_fallback_cycles: u64,
    pub estimator_resets: u64,
    pub nominal_ik_residual: f64,
    pub diverged: bool,
    /// capture: not diverged and both end-effectors within
    /// `capture.success_tolerance_m` of their grasp points at the end;
    /// sine: not diverged and every output's RMS error ≤ 5 % of its amplitude.
    pub success: bool,
    pub gains: Gains,
    /// Loop statistics of the flight process (absent in one process).
    #[serde(rename = "loop", skip_serializing_if = "Option::is_none")]
    pub r#loop: Option<msgs::messages::LoopStats>,
}
