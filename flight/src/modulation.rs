//! Command shaping between a law and its actuators.
//!
//! * `DeadZoneModulator`: a servo outputs nothing for |u| below its input
//!   threshold, so a smooth small command (RSMC near the surface) would
//!   never act. First-order sigma-delta modulation replaces a
//!   sub-threshold command by threshold-sized pulses with the same running
//!   mean; commands at or above the threshold pass unchanged.
//! * [`Pwpf`]: a pulse-width pulse-frequency modulator for on-off
//!   thrusters (`[flight.pwpf]`): the law's continuous base command becomes
//!   pulses of the rated thrust whose duty cycle follows it.

use msgs::config::Pwpf as PwpfParams;
use reference::types::VecN;

#[derive(Clone, Debug, Default)]
pub(crate) struct DeadZoneModulator {
    /// Input threshold per actuator (0 = channel not modulated).
    pub threshold: VecN,
    acc: VecN,
}

impl DeadZoneModulator {
    pub fn new(threshold: VecN) -> Self {
        Self { acc: threshold.zeros_like(), threshold }
    }

    /// The command to send for the wanted `u`.
    pub fn shape(&mut self, u: &VecN) -> VecN {
        let mut out = *u;
        for i in 0..u.len() {
            let th = self.threshold[i];
            if th <= 0.0 {
                continue;
            }
            if u[i].abs() >= th {
                self.acc[i] = 0.0;
                continue;
            }
            self.acc[i] += u[i];
            out[i] = if self.acc[i].abs() >= th { th * self.acc[i].signum() } else { 0.0 };
            self.acc[i] -= out[i];
        }
        out
    }
}

/// Pulse-width pulse-frequency modulation, per base axis k (the six base
/// channels; joints pass through):
///
/// ```text
/// f ← f + α (K_m (u − y) − f),  α = 1 − e^(−T/τ_m)   (first-order filter, exact for u − y held over T)
/// y = sgn(f) A   when |f| ≥ u_on A;   y = 0 when |f| < u_off A;   else y held
/// ```
///
/// with A the rated thrust of the axis. The output's feedback makes the
/// pulses' duty cycle tend to |u| / A for a constant command above the
/// dead zone u_on A / K_m (Wie, *Space Vehicle Dynamics and Control*,
/// §7.3), so the valves see whole pulses whose mean is the law's command
/// instead of a threshold on it. No allocation per step.
#[derive(Clone, Debug, Default)]
pub struct Pwpf {
    /// Rated thrust per base axis (N, N·m).
    pub amplitude: [f64; 6],
    km: f64,
    alpha: f64,
    on: [f64; 6],
    off: [f64; 6],
    f: [f64; 6],
    y: [f64; 6],
}

impl Pwpf {
    /// The modulator of `params` for the rated `amplitude`, stepped every
    /// `period_s`.
    pub fn new(params: &PwpfParams, amplitude: [f64; 6], period_s: f64) -> Self {
        Self {
            amplitude,
            km: params.km,
            alpha: 1.0 - (-period_s / params.tau_m_s).exp(),
            on: amplitude.map(|a| params.u_on * a),
            off: amplitude.map(|a| params.u_off * a),
            f: [0.0; 6],
            y: [0.0; 6],
        }
    }

    /// The command to send for the law's `u`: 0 or ±A on the base, the
    /// joints unchanged. A non-finite command counts as 0.
    pub fn shape(&mut self, u: &VecN) -> VecN {
        let mut out = *u;
        for k in 0..6 {
            let uk = if u[k].is_finite() { u[k] } else { 0.0 };
            self.f[k] += self.alpha * (self.km * (uk - self.y[k]) - self.f[k]);
            let f = self.f[k];
            if f.abs() >= self.on[k] {
                self.y[k] = self.amplitude[k].copysign(f);
            } else if f.abs() < self.off[k] {
                self.y[k] = 0.0;
            }
            out[k] = self.y[k];
        }
        out
    }

    /// Filter and trigger back to rest (after SAFE).
    pub fn reset(&mut self) {
        self.f = [0.0; 6];
        self.y = [0.0; 6];
    }
}

reference::state_fields!(DeadZoneModulator { acc } unsaved { threshold });
reference::state_fields!(Pwpf { f, y } unsaved { amplitude, km, alpha, on, off });

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    /// sffr14's degrees of freedom (the reference robot these tests fly).
    const N: usize = 14;

    fn pwpf() -> Pwpf {
        Pwpf::new(&PwpfParams { enabled: true, ..PwpfParams::default() }, [2.0, 1.0, 1.0, 0.5, 0.5, 0.5], 0.004)
    }

    proptest! {
        /// Its output is 0 or ± the rated thrust, and for a constant
        /// command between twice the dead zone and the rating the mean
        /// output over 20 s follows the command: below it by at most 10 %
        /// of the rating (measured: 0.06-0.07 A, the filter's offset at
        /// these gains) and rising with it; the joints pass unchanged.
        #[test]
        fn the_pulses_mean_follows_the_command(frac in 0.2f64..0.9, sign in prop::bool::ANY, joint in -5.0f64..5.0) {
            let mean_of = |frac: f64| -> Result<[f64; 6], TestCaseError> {
                let mut m = pwpf();
                let mut u = VecN::zeros(N);
                for k in 0..6 {
                    u[k] = if sign { frac } else { -frac } * m.amplitude[k];
                }
                u[9] = joint;
                let steps = 5000;
                let mut sum = [0.0; 6];
                for _ in 0..steps {
                    let o = m.shape(&u);
                    for k in 0..6 {
                        prop_assert!(o[k] == 0.0 || o[k].abs() == m.amplitude[k], "axis {} output {}", k, o[k]);
                        sum[k] += o[k];
                    }
                    prop_assert_eq!(o[9], joint);
                }
                Ok(std::array::from_fn(|k| sum[k] / steps as f64 / m.amplitude[k] * if sign { 1.0 } else { -1.0 }))
            };
            let (here, above) = (mean_of(frac)?, mean_of(frac + 0.05)?);
            for k in 0..6 {
                prop_assert!(here[k] <= frac && here[k] >= frac - 0.1, "axis {}: mean {} A for {} A", k, here[k], frac);
                prop_assert!(above[k] > here[k], "axis {}: {} A at {} A, {} A at {} A", k, here[k], frac, above[k], frac + 0.05);
            }
        }
    }

    /// Below the dead zone u_on A / K_m nothing fires; a reset forgets
    /// the filter.
    #[test]
    fn nothing_fires_below_the_dead_zone() {
        let mut m = pwpf();
        let mut u = VecN::zeros(N);
        u[0] = 0.9 * 0.45 * 2.0 / 4.5;
        assert!((0..10_000).all(|_| m.shape(&u)[0] == 0.0));
        u[0] = 1.5;
        assert!((0..100).any(|_| m.shape(&u)[0] == 2.0));
        m.reset();
        assert_eq!(m.shape(&VecN::zeros(N))[0], 0.0);
    }

    #[test]
    fn sub_threshold_commands_keep_their_mean() {
        let mut m = DeadZoneModulator::new(VecN::from_element(N, 4e-4));
        let mut u = VecN::zeros(N);
        u[0] = 1e-4;
        u[1] = -2.5e-4;
        u[2] = 1e-3; // above threshold: unchanged
        let mut sum = VecN::zeros(N);
        for _ in 0..10_000 {
            let o = m.shape(&u);
            assert!(o[0] == 0.0 || (o[0].abs() - 4e-4).abs() < 1e-18);
            assert_eq!(o[2], 1e-3);
            sum += o;
        }
        assert!((sum[0] / 10_000.0 - 1e-4).abs() < 1e-7);
        assert!((sum[1] / 10_000.0 + 2.5e-4).abs() < 1e-7);
    }
}
