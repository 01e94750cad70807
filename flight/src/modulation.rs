//! Command shaping for the actuators' dead zone: a servo outputs nothing
//! for |u| below its input threshold, so a smooth small command (RSMC near
//! the surface) would never act. First-order sigma-delta modulation
//! replaces a sub-threshold command by threshold-sized pulses with the
//! same running mean; commands at or above the threshold pass unchanged.

use crate::types::{V14, N};

#[derive(Clone, Debug)]
pub struct DeadZoneModulator {
    /// Input threshold per actuator (0 = channel not modulated).
    pub threshold: V14,
    acc: V14,
}

impl DeadZoneModulator {
    pub fn new(threshold: V14) -> Self {
        Self { threshold, acc: V14::zeros() }
    }

    /// The command to send for the wanted `u`.
    pub fn shape(&mut self, u: &V14) -> V14 {
        let mut out = *u;
        for i in 0..N {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_threshold_commands_keep_their_mean() {
        let mut m = DeadZoneModulator::new(V14::from_element(4e-4));
        let mut u = V14::zeros();
        u[0] = 1e-4;
        u[1] = -2.5e-4;
        u[2] = 1e-3; // above threshold: unchanged
        let mut sum = V14::zeros();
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
