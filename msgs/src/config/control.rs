//! `[flight]` and `[control]`: the control rate, the flight loop's
//! real-time setup and the sliding-mode gains of every law.

use super::mission::{ErpVariant, UncertaintySource};
use super::runtime::RealtimeSetup;
use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Flight {
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Real-time setup of the realtime flight loop (`flight run`).
    pub realtime: RealtimeSetup,
    /// The telecommand gate (docs/interfaces/telecommands.md).
    pub commands: Commands,
    /// The navigation filter between the sensor frames and the law.
    pub navigation: Navigation,
    /// The on-off thrusters' pulse modulator.
    pub pwpf: Pwpf,
    /// The warm-restart checkpoint the flight process writes.
    pub checkpoint: Checkpoint,
}

/// `[flight.checkpoint]`: the flight process's warm-restart checkpoint
/// (`flight::checkpoint`, docs/design/warm-restart.md): every cycle's
/// inputs journaled, a snapshot of the whole state every `snapshot_every`
/// cycles, in a shared-memory file a crashed process leaves behind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Checkpoint {
    /// Write it, and warm-start from it (default true).
    pub enabled: bool,
    /// Cycles between snapshots (default 100, 0.4 s at 250 Hz); a restore
    /// replays at most twice this many cycles of the journal.
    pub snapshot_every: u32,
    /// The file; "" = `/dev/shm/sffr-<instance>.flight-checkpoint`.
    pub path: String,
}

impl Default for Checkpoint {
    fn default() -> Self {
        Self { enabled: true, snapshot_every: 100, path: String::new() }
    }
}

impl Checkpoint {
    /// The file of `instance`'s checkpoint.
    pub fn file(&self, instance: &str) -> std::path::PathBuf {
        if self.path.is_empty() {
            std::path::PathBuf::from(format!("/dev/shm/sffr-{instance}.flight-checkpoint"))
        } else {
            std::path::PathBuf::from(&self.path)
        }
    }
}

impl Default for Flight {
    fn default() -> Self {
        Self {
            rate_hz: 250.0,
            realtime: RealtimeSetup::default(),
            commands: Commands::default(),
            navigation: Navigation::default(),
            pwpf: Pwpf::default(),
            checkpoint: Checkpoint::default(),
        }
    }
}

/// `[flight.pwpf]`: a pulse-width pulse-frequency modulator between any
/// law and the on-off base thrusters (`flight::modulation::Pwpf`): the
/// law's continuous command becomes pulses of the rated thrust whose duty
/// cycle follows it. Off by default (the plant's valves then threshold
/// the continuous command themselves, the paper's §9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pwpf {
    pub enabled: bool,
    /// Filter gain K_m (default 4.5).
    pub km: f64,
    /// Filter time constant τ_m (s, default 0.1).
    pub tau_m_s: f64,
    /// Trigger on at |f| ≥ u_on · A (default 0.45) and off below
    /// u_off · A (default 0.15), A the rated thrust of the axis.
    pub u_on: f64,
    pub u_off: f64,
}

impl Default for Pwpf {
    fn default() -> Self {
        Self { enabled: false, km: 4.5, tau_m_s: 0.1, u_on: 0.45, u_off: 0.15 }
    }
}

/// `[flight.navigation]`: complementary filters that integrate each
/// measured rate and pull the integral towards the measured position with
/// time constant τ (`flight::navigation`). τ = 0 passes the frame through
/// ([`Navigation::OFF`]: the paper's law on the raw sensors). The best τ is
/// about σ(position) / σ(rate) of the sensors' datasheets; the default is
/// [`Navigation::FLIGHT_GRADE`], matched to [`super::Sensors::FLIGHT_GRADE`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Navigation {
    /// Base, end-effector and target-relative positions against their velocities (s).
    pub position_tau_s: f64,
    /// Base attitude against the body rates (s).
    pub attitude_tau_s: f64,
    /// Joint angles against the joint rates (s).
    pub joint_tau_s: f64,
}

impl Navigation {
    /// Raw frames to the law.
    pub const OFF: Navigation = Navigation { position_tau_s: 0.0, attitude_tau_s: 0.0, joint_tau_s: 0.0 };
    /// τ = σ(position) / σ(rate) of the flight-grade sensors: 1e-4 m / 1e-5
    /// m/s, 2e-5 rad / 5e-6 rad/s, 2e-6 rad / 5e-5 rad/s.
    pub const FLIGHT_GRADE: Navigation = Navigation { position_tau_s: 10.0, attitude_tau_s: 4.0, joint_tau_s: 0.04 };
}

/// One line for reports: `off` or the three τ.
impl std::fmt::Display for Navigation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if *self == Self::OFF {
            return f.write_str("off (raw frames to the law)");
        }
        write!(
            f,
            "τ position {} s, attitude {} s, joints {} s",
            self.position_tau_s, self.attitude_tau_s, self.joint_tau_s
        )
    }
}

impl Default for Navigation {
    fn default() -> Self {
        Self::FLIGHT_GRADE
    }
}

/// `[flight.commands]`: how many telecommands the flight looks at. A token
/// bucket in mission time: `rate_per_s` tokens a second up to `burst`; a
/// command without a token is counted and dropped unread.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Commands {
    /// Sustained commands per second (default 10: an operator's pace, far
    /// below a script's flood).
    pub rate_per_s: f64,
    /// Commands that may arrive at once (default 10).
    pub burst: u32,
}

impl Default for Commands {
    fn default() -> Self {
        Self { rate_per_s: 10.0, burst: 10 }
    }
}

/// Sliding-mode gains and bounds shared by every law (CSMC and RSMC differ
/// in η(t) alone); each law's own gains are its `[laws.<name>]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// Sliding-surface slopes λ (1/s).
    pub lambda: Vec<f64>,
    /// Reaching gains η0 (output units / s²).
    pub eta0: Vec<f64>,
    /// ERP activity margins s*_act (output units / s).
    pub s_act: Vec<f64>,
    pub erp: ErpVariant,
    /// Bound F on |f̂ − f| (output units / s²) in `model` mode; in `rpem`
    /// mode the floor under the innovation-based bound.
    pub f_bound: Vec<f64>,
    /// Relative input-gain uncertainty D_ii in `model` mode (and the floor
    /// in `rpem`); off-diagonal D_ij = d_offdiag.
    pub d_diag: f64,
    pub d_offdiag: f64,
    /// In `rpem` mode F_i = f_sigmas · σ_ε,i / T.
    pub f_sigmas: f64,
    /// `fixed` (d_diag, d_offdiag, f_sigmas above) or `estimated` (D and F
    /// from the estimator every cycle; `rpem` only).
    pub uncertainty: UncertaintySource,
    /// With `estimated`: the σ count of each bound (D from the parameter
    /// covariance, F from the innovation).
    pub d_sigmas: f64,
    /// With `estimated`: the largest D_ii (the condition needs D_ii < 1).
    pub d_max: f64,
    /// Tikhonov regularization of the input solve, relative to the largest
    /// squared column norm of B̂1.
    pub regularization: f64,
    /// Replace sub-threshold servo commands by threshold pulses with the
    /// same running mean (sigma-delta), so that small commands act.
    pub deadzone_modulation: bool,
}

impl Default for Control {
    /// sffr14's: one entry per output of the default robot.
    fn default() -> Self {
        let lambda = vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 1.0, 1.0];
        let n = lambda.len();
        Self {
            lambda,
            eta0: vec![0.05; n],
            s_act: vec![0.02; n],
            erp: ErpVariant::Eq30,
            f_bound: vec![1e-4; n],
            d_diag: 0.1,
            d_offdiag: 0.0,
            f_sigmas: 1.0,
            uncertainty: UncertaintySource::Fixed,
            d_sigmas: 3.0,
            d_max: 0.9,
            regularization: 1e-9,
            deadzone_modulation: true,
        }
    }
}

impl Flight {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        c.positive("flight.rate_hz", self.rate_hz)?;
        c.positive("flight.commands.rate_per_s", self.commands.rate_per_s)?;
        if self.commands.burst == 0 {
            return Err(c.bad("flight.commands.burst", "must be ≥ 1".into()));
        }
        let n = &self.navigation;
        for (k, x) in
            [("position_tau_s", n.position_tau_s), ("attitude_tau_s", n.attitude_tau_s), ("joint_tau_s", n.joint_tau_s)]
        {
            c.non_negative(&format!("flight.navigation.{k}"), x)?;
        }
        let p = &self.pwpf;
        c.positive("flight.pwpf.km", p.km)?;
        c.positive("flight.pwpf.tau_m_s", p.tau_m_s)?;
        if !(p.u_on > 0.0 && p.u_on <= 1.0) {
            return Err(c.bad("flight.pwpf.u_on", format!("must be in (0, 1], got {}", p.u_on)));
        }
        if !(p.u_off >= 0.0 && p.u_off < p.u_on) {
            return Err(c.bad("flight.pwpf.u_off", format!("must be in [0, u_on = {}), got {}", p.u_on, p.u_off)));
        }
        if self.checkpoint.snapshot_every == 0 {
            return Err(c.bad("flight.checkpoint.snapshot_every", "must be ≥ 1 cycle".into()));
        }
        self.realtime.validate(c, "flight.realtime")
    }
}

impl Control {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        for (k, v) in [
            ("control.lambda", &self.lambda),
            ("control.eta0", &self.eta0),
            ("control.s_act", &self.s_act),
            ("control.f_bound", &self.f_bound),
        ] {
            c.per_output(k, v)?;
        }
        for (k, v) in [("control.lambda", &self.lambda), ("control.eta0", &self.eta0)] {
            if let Some(i) = v.iter().position(|&x| x <= 0.0) {
                return Err(c.bad(k, format!("entry {} must be > 0", i + 1)));
            }
        }
        for (k, x) in [
            ("control.d_diag", self.d_diag),
            ("control.d_offdiag", self.d_offdiag),
            ("control.f_sigmas", self.f_sigmas),
            ("control.regularization", self.regularization),
        ] {
            c.non_negative(k, x)?;
        }
        c.positive("control.d_sigmas", self.d_sigmas)?;
        if !(self.d_max > 0.0 && self.d_max < 1.0) {
            return Err(c.bad("control.d_max", format!("must be in (0, 1), got {}", self.d_max)));
        }
        if self.d_diag >= 1.0 {
            return Err(c.bad(
                "control.d_diag",
                format!("must be < 1 for the sliding condition to have a solution, got {}", self.d_diag),
            ));
        }
        Ok(())
    }
}
