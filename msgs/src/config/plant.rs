//! `[plant]` and `[actuators]`: the truth side's rate, sensors and
//! actuator models, and the plant loop's real-time setup.

use super::runtime::RealtimeSetup;
use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

/// Servo channel (paper Fig. 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// Saturation limit, |output| ≤ limit (N or N·m).
    pub limit: f64,
    /// Input threshold: |command| below it gives 0 (dead zone, no offset).
    pub threshold: f64,
    /// Output resolution: the output is a multiple of this step (0 = exact).
    pub resolution: f64,
    /// First-order lag time constant (s); 0 = none.
    #[serde(default)]
    pub lag_s: f64,
}

/// On-off channel (paper §9, Fig. 14): −A, 0 or +A.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnOffParams {
    /// Output amplitude A (N or N·m).
    pub amplitude: f64,
    /// Switch on when |command| ≥ on_fraction · A.
    pub on_fraction: f64,
    /// Switch off when |command| < off_fraction · A (≤ on_fraction).
    pub off_fraction: f64,
    /// Once on, stay on at least this long (s): with A, the minimum
    /// impulse bit A · min_on_s.
    pub min_on_s: f64,
    /// Once off, stay off at least this long (s); a reversal passes
    /// through off (0 = may reopen on the next tick).
    pub min_off_s: f64,
    /// Valve delay (s): the valve opens and closes this long after the
    /// driver decides (a pure transport delay; 0 = on the same tick).
    pub delay_s: f64,
}

/// On-off base thrusters; A per axis is `amplitude_scale` × the mean
/// |force| (|moment|) of that axis from inverse dynamics along the plan,
/// at least `amplitude_min`. The default 20 × comes from the amplitude ×
/// minimum on-time sweep (docs/history/onoff-sweep-40): the smallest scale at
/// which every law but CSMC captures in ≥ 90 % of 40 seeded draws.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnOffConfig {
    /// Thrust per base axis as rated (N for forces, N·m for moments, base
    /// axes); all zero = derived, `amplitude_scale` × the plan's mean.
    /// The flight's PWPF modulator needs it (it cannot know the plant's
    /// nominal).
    pub amplitude: [f64; 6],
    pub amplitude_scale: f64,
    /// Smallest amplitude (N for forces, N·m for moments).
    pub amplitude_min: f64,
    pub on_fraction: f64,
    pub off_fraction: f64,
    pub min_on_s: f64,
    /// See [`OnOffParams::min_off_s`] (default 0).
    pub min_off_s: f64,
    /// See [`OnOffParams::delay_s`] (default 0: an ideal valve).
    pub delay_s: f64,
    /// Twelve thrusters of one rating instead of one ±A channel per axis
    /// (off by default: the paper's channels).
    pub cluster: ClusterConfig,
}

impl OnOffConfig {
    /// One valve channel of these settings at `amplitude` (N or N·m).
    pub fn valve(&self, amplitude: f64) -> OnOffParams {
        OnOffParams {
            amplitude,
            on_fraction: self.on_fraction,
            off_fraction: self.off_fraction,
            min_on_s: self.min_on_s,
            min_off_s: self.min_off_s,
            delay_s: self.delay_s,
        }
    }

    /// The rated thrust per base axis, if the mission gives one: the
    /// per-axis rating, or with a cluster the most it makes per axis.
    pub fn rated(&self) -> Option<[f64; 6]> {
        if self.cluster.is_on() {
            return Some(self.cluster.axis_capacity());
        }
        self.amplitude.iter().all(|&a| a > 0.0).then_some(self.amplitude)
    }
}

/// `[actuators.onoff.cluster]`: twelve on-off thrusters of one rated
/// thrust in the decoupled four-per-axis layout (plant/src/thrusters.rs):
/// those firing along base axis i sit at ±`arm_m` along axis i + 1, so each
/// axis' force and the moment about axis i + 2 share four thrusters. The
/// plant allocates the commanded base wrench to them at the least thrust;
/// the valve settings above (Schmitt levels, minimum times, delay) apply to
/// each thruster.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClusterConfig {
    /// Rated thrust of each thruster (N); 0 = no cluster (default).
    pub thrust_n: f64,
    /// Lever arm (m): the thrusters' offset from the base origin across
    /// their firing axis. Default 0.3 m, inside the 0.75 m base cube.
    pub arm_m: f64,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        Self { thrust_n: 0.0, arm_m: 0.3 }
    }
}

impl ClusterConfig {
    pub fn is_on(&self) -> bool {
        self.thrust_n > 0.0
    }

    /// Largest force (N) and moment (N·m) per base axis: two thrusters.
    pub fn axis_capacity(&self) -> [f64; 6] {
        let (f, m) = (2.0 * self.thrust_n, 2.0 * self.thrust_n * self.arm_m);
        [f, f, f, m, m, m]
    }
}

impl Default for OnOffConfig {
    fn default() -> Self {
        Self {
            amplitude: [0.0; 6],
            amplitude_scale: 20.0,
            amplitude_min: 0.05,
            on_fraction: 0.5,
            off_fraction: 0.25,
            min_on_s: 0.02,
            min_off_s: 0.0,
            delay_s: 0.0,
            cluster: ClusterConfig::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Actuators {
    pub base_force: ServoParams,
    pub base_moment: ServoParams,
    pub joint: ServoParams,
    pub onoff: OnOffConfig,
}

impl Actuators {
    /// Each actuator's limit, actuator order (base force N, base moment
    /// N·m, joint torques N·m).
    pub fn limits(&self, dof: usize) -> Vec<f64> {
        (0..dof).map(|i| self.limit(i)).collect()
    }

    /// Actuator `i`'s limit (actuator order).
    pub fn limit(&self, i: usize) -> f64 {
        match i {
            0..=2 => self.base_force.limit,
            3..=5 => self.base_moment.limit,
            _ => self.joint.limit,
        }
    }
}

impl Default for Actuators {
    fn default() -> Self {
        Self {
            base_force: ServoParams { limit: 10.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            base_moment: ServoParams { limit: 5.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            joint: ServoParams { limit: 10.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 },
            onoff: OnOffConfig::default(),
        }
    }
}

/// Sensor noise, one standard deviation, white Gaussian per sample.
/// The default is [`Sensors::FLIGHT_GRADE`]; [`Sensors::NOISE_FREE`] is the
/// paper's (its tables; profile `noise-free`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensors {
    /// Positions: base, end-effectors, target relative (m).
    pub position_m: f64,
    /// Linear velocities (m/s).
    pub velocity_mps: f64,
    /// Base attitude, per axis (rad) and joint angles (rad).
    pub angle_rad: f64,
    /// Angular and joint rates (rad/s).
    pub rate_radps: f64,
    /// Joint angles (rad): the joint encoders, apart from the star tracker.
    pub joint_angle_rad: f64,
    /// Joint rates (rad/s).
    pub joint_rate_radps: f64,
}

impl Sensors {
    /// Perfect readings: the paper's Tables 1-2 and on-off case.
    pub const NOISE_FREE: Sensors = Sensors {
        position_m: 0.0,
        velocity_mps: 0.0,
        angle_rad: 0.0,
        rate_radps: 0.0,
        joint_angle_rad: 0.0,
        joint_rate_radps: 0.0,
    };
    /// Sensors of a vehicle of this class at the 250 Hz control rate, each
    /// figure derived in docs/design/sensors.md: close-range relative
    /// navigation 1e-4 m and 1e-5 m/s, star tracker 2e-5 rad (≈ 4″),
    /// fibre-optic gyro 5e-6 rad/s (ARW 0.001 °/√h), 20-bit joint encoder
    /// 2e-6 rad (LSB/√12), 17-bit motor encoder through 100:1 differenced
    /// 5e-5 rad/s.
    pub const FLIGHT_GRADE: Sensors = Sensors {
        position_m: 1e-4,
        velocity_mps: 1e-5,
        angle_rad: 2e-5,
        rate_radps: 5e-6,
        joint_angle_rad: 2e-6,
        joint_rate_radps: 5e-5,
    };

    /// Every σ zero.
    pub fn is_noise_free(&self) -> bool {
        *self == Self::NOISE_FREE
    }
}

/// One line for reports: `noise-free` or each σ with its unit.
impl std::fmt::Display for Sensors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_noise_free() {
            return f.write_str("noise-free");
        }
        write!(
            f,
            "σ position {:e} m, velocity {:e} m/s, attitude {:e} rad, body rate {:e} rad/s, joint angle {:e} rad, joint rate {:e} rad/s",
            self.position_m, self.velocity_mps, self.angle_rad, self.rate_radps, self.joint_angle_rad, self.joint_rate_radps
        )
    }
}

impl Default for Sensors {
    fn default() -> Self {
        Self::FLIGHT_GRADE
    }
}

/// Disturbances of the truth that the flight model does not know (all off
/// by default): what a space robot meets and a reaching gain must reject.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbance {
    /// Joint Coulomb friction (N·m), smoothed as `tanh(θ̇ / friction_velocity_radps)`.
    pub joint_coulomb_nm: f64,
    /// Joint viscous friction (N·m·s/rad).
    pub joint_viscous_nms: f64,
    /// Smoothing rate of the Coulomb term (rad/s): stiff enough to stick,
    /// smooth enough for RK4.
    pub friction_velocity_radps: f64,
    /// Thrust-direction error: the base force turns by this angle about the
    /// base z axis (rad).
    pub thruster_misalignment_rad: f64,
    /// Offset of the thrust line from C0, base axes (m): a moment r × F.
    pub thrust_offset_m: [f64; 3],
    /// Capture only: the target's mass (kg), half of it rigidly attached at
    /// each end-effector at grasp (the end of the reach), in a momentum-
    /// conserving plastic impact at the target's velocity.
    pub payload_kg: f64,
    /// Capture only: an extra contact impulse at each end-effector at grasp,
    /// inertial axes (N·s).
    pub grasp_impulse_ns: [f64; 3],
}

impl Default for Disturbance {
    fn default() -> Self {
        Self {
            joint_coulomb_nm: 0.0,
            joint_viscous_nms: 0.0,
            friction_velocity_radps: 1e-3,
            thruster_misalignment_rad: 0.0,
            thrust_offset_m: [0.0; 3],
            payload_kg: 0.0,
            grasp_impulse_ns: [0.0; 3],
        }
    }
}

impl Disturbance {
    /// Does any of it act?
    pub fn any(&self) -> bool {
        self.joint_coulomb_nm != 0.0
            || self.joint_viscous_nms != 0.0
            || self.thruster_misalignment_rad != 0.0
            || self.thrust_offset_m != [0.0; 3]
            || self.payload_kg != 0.0
            || self.grasp_impulse_ns != [0.0; 3]
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Plant {
    /// Actuator update rate (Hz): servos and valves act on whole ticks of
    /// 1 / rate; the realtime plant also integrates one RK4 step a tick.
    pub rate_hz: f64,
    /// Longest RK4 step (s) over ticks whose actuator outputs are equal, in
    /// lockstep (one control period's commands known in advance). Default
    /// 0.004 s = the control period: one step a period unless a valve
    /// switches mid-period; `1 / rate_hz` integrates every tick. With
    /// disturbances on, every tick is its own step (friction depends on
    /// the velocity).
    pub max_step_s: f64,
    pub sensors: Sensors,
    /// Unmodelled disturbances of the truth (off by default).
    pub disturbance: Disturbance,
    /// Real-time setup of the realtime plant loop (`plant run`).
    pub realtime: RealtimeSetup,
}

impl Default for Plant {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            max_step_s: 0.004,
            sensors: Sensors::default(),
            disturbance: Disturbance::default(),
            realtime: RealtimeSetup::default(),
        }
    }
}

impl Actuators {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        for (name, s) in [
            ("actuators.base_force", &self.base_force),
            ("actuators.base_moment", &self.base_moment),
            ("actuators.joint", &self.joint),
        ] {
            c.positive(&format!("{name}.limit"), s.limit)?;
            c.non_negative(&format!("{name}.threshold"), s.threshold)?;
            c.non_negative(&format!("{name}.resolution"), s.resolution)?;
            c.non_negative(&format!("{name}.lag_s"), s.lag_s)?;
        }
        let o = &self.onoff;
        c.non_negative("actuators.onoff.cluster.thrust_n", o.cluster.thrust_n)?;
        c.positive("actuators.onoff.cluster.arm_m", o.cluster.arm_m)?;
        if o.cluster.is_on() && o.amplitude.iter().any(|&a| a != 0.0) {
            return Err(c.bad("actuators.onoff.amplitude", format!("a thruster cluster (cluster.thrust_n = {}) sets the thrust; leave the per-axis rating at 0, got {:?}", o.cluster.thrust_n, o.amplitude)));
        }
        if o.rated().is_none() && o.amplitude.iter().any(|&a| a != 0.0) {
            return Err(c.bad(
                "actuators.onoff.amplitude",
                format!("all six > 0 (a rating per base axis) or all 0 (derived), got {:?}", o.amplitude),
            ));
        }
        c.positive("actuators.onoff.amplitude_scale", o.amplitude_scale)?;
        c.non_negative("actuators.onoff.amplitude_min", o.amplitude_min)?;
        c.non_negative("actuators.onoff.min_on_s", o.min_on_s)?;
        c.non_negative("actuators.onoff.min_off_s", o.min_off_s)?;
        c.non_negative("actuators.onoff.delay_s", o.delay_s)?;
        if !(o.off_fraction >= 0.0 && o.off_fraction <= o.on_fraction) {
            return Err(c.bad(
                "actuators.onoff.off_fraction",
                format!("must be in [0, on_fraction = {}], got {}", o.on_fraction, o.off_fraction),
            ));
        }
        Ok(())
    }
}

impl Plant {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        c.positive("plant.rate_hz", self.rate_hz)?;
        c.positive("plant.max_step_s", self.max_step_s)?;
        let s = &self.sensors;
        for (k, x) in [
            ("position_m", s.position_m),
            ("velocity_mps", s.velocity_mps),
            ("angle_rad", s.angle_rad),
            ("rate_radps", s.rate_radps),
            ("joint_angle_rad", s.joint_angle_rad),
            ("joint_rate_radps", s.joint_rate_radps),
        ] {
            c.non_negative(&format!("plant.sensors.{k}"), x)?;
        }
        let d = &self.disturbance;
        c.non_negative("plant.disturbance.joint_coulomb_nm", d.joint_coulomb_nm)?;
        c.non_negative("plant.disturbance.joint_viscous_nms", d.joint_viscous_nms)?;
        c.positive("plant.disturbance.friction_velocity_radps", d.friction_velocity_radps)?;
        c.non_negative("plant.disturbance.payload_kg", d.payload_kg)?;
        if d.thruster_misalignment_rad.abs() > 0.5 {
            return Err(c.bad(
                "plant.disturbance.thruster_misalignment_rad",
                format!("|angle| must be at most 0.5 rad, got {}", d.thruster_misalignment_rad),
            ));
        }
        self.realtime.validate(c, "plant.realtime")
    }
}
