//! Actuator models (docs/reference.md §3, paper §7.1 and §9): what the plant really
//! applies for a command. Every step reports the applied outputs.

pub use msgs::config::{OnOffParams, ServoParams};

/// One servo channel with its lag state.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    pub params: ServoParams,
    output: f64,
}

impl Servo {
    pub fn new(params: ServoParams) -> Self {
        Self { params, output: 0.0 }
    }

    /// Output for `command` held over `dt` (s). A non-finite command gives 0.
    pub fn apply(&mut self, command: f64, dt: f64) -> f64 {
        let p = &self.params;
        let mut u = if command.is_finite() { command.clamp(-p.limit, p.limit) } else { 0.0 };
        if u.abs() < p.threshold {
            u = 0.0;
        }
        if p.resolution > 0.0 {
            u = ((u / p.resolution).round() * p.resolution).clamp(-p.limit, p.limit);
        }
        self.output = if p.lag_s > 0.0 {
            // Exact discretization of y' = (u − y) / lag for u held over dt.
            self.output + (1.0 - (-dt / p.lag_s).exp()) * (u - self.output)
        } else {
            u
        };
        self.output
    }

    pub fn reset(&mut self) {
        self.output = 0.0;
    }
}

/// One on-off channel: a three-level Schmitt trigger with minimum on-time.
#[derive(Clone, Copy, Debug)]
pub struct OnOff {
    pub params: OnOffParams,
    level: i8,
    on_time_s: f64,
    /// Valve events so far: off→on and on→off each count one.
    pub switches: u64,
}

impl OnOff {
    pub fn new(params: OnOffParams) -> Self {
        Self { params, level: 0, on_time_s: 0.0, switches: 0 }
    }

    /// Current level: −1, 0 or +1.
    pub fn level(&self) -> i8 {
        self.level
    }

    /// Output for `command` held over `dt` (s). A non-finite command asks for 0.
    pub fn apply(&mut self, command: f64, dt: f64) -> f64 {
        let p = &self.params;
        let u = if command.is_finite() { command } else { 0.0 };
        let on = p.on_fraction * p.amplitude;
        let off = p.off_fraction * p.amplitude;
        let wanted = |u: f64| -> i8 {
            if u >= on {
                1
            } else if u <= -on {
                -1
            } else {
                0
            }
        };
        let next = match self.level {
            0 => wanted(u),
            // The on-time is a whole number of ticks: compared with a
            // relative margin so that 20 × 1 ms and 5 × 4 ms both reach
            // a 20 ms minimum (a float sum of 1 ms ticks falls short).
            l if self.on_time_s < p.min_on_s * (1.0 - 1e-9) => l,
            l => {
                // Stay on while the command keeps its sign above the off level.
                if f64::from(l) * u >= off {
                    l
                } else {
                    wanted(u)
                }
            }
        };
        if next != self.level {
            self.switches += (next - self.level).unsigned_abs() as u64;
            self.level = next;
            self.on_time_s = 0.0;
        }
        if self.level != 0 {
            self.on_time_s += dt;
        }
        f64::from(self.level) * p.amplitude
    }

    pub fn reset(&mut self) {
        self.level = 0;
        self.on_time_s = 0.0;
    }
}

/// One actuator channel.
#[derive(Clone, Copy, Debug)]
pub enum Channel {
    Servo(Servo),
    OnOff(OnOff),
}

impl Channel {
    pub fn apply(&mut self, command: f64, dt: f64) -> f64 {
        match self {
            Channel::Servo(s) => s.apply(command, dt),
            Channel::OnOff(o) => o.apply(command, dt),
        }
    }
    pub fn switches(&self) -> u64 {
        match self {
            Channel::Servo(_) => 0,
            Channel::OnOff(o) => o.switches,
        }
    }
    pub fn reset(&mut self) {
        match self {
            Channel::Servo(s) => s.reset(),
            Channel::OnOff(o) => o.reset(),
        }
    }
}

/// All actuators in actuator order: base force (3, base axes), base moment
/// (3, base axes), joint torques.
#[derive(Clone, Debug)]
pub struct ActuatorBank {
    pub channels: Vec<Channel>,
}

impl ActuatorBank {
    /// Servos everywhere.
    pub fn servo(base_force: ServoParams, base_moment: ServoParams, joint: ServoParams, n_joints: usize) -> Self {
        let mut channels = vec![Channel::Servo(Servo::new(base_force)); 3];
        channels.extend(std::iter::repeat_n(Channel::Servo(Servo::new(base_moment)), 3));
        channels.extend(std::iter::repeat_n(Channel::Servo(Servo::new(joint)), n_joints));
        Self { channels }
    }

    /// On-off base (one parameter set per base axis), servo joints.
    pub fn onoff_base(base: [OnOffParams; 6], joint: ServoParams, n_joints: usize) -> Self {
        let mut channels: Vec<Channel> = base.iter().map(|p| Channel::OnOff(OnOff::new(*p))).collect();
        channels.extend(std::iter::repeat_n(Channel::Servo(Servo::new(joint)), n_joints));
        Self { channels }
    }

    /// Apply `commands` for `dt`, writing the outputs really applied.
    pub fn apply(&mut self, commands: &[f64], dt: f64, applied: &mut [f64]) {
        for ((ch, &c), out) in self.channels.iter_mut().zip(commands).zip(applied.iter_mut()) {
            *out = ch.apply(c, dt);
        }
    }

    pub fn reset(&mut self) {
        self.channels.iter_mut().for_each(Channel::reset);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SERVO: ServoParams = ServoParams { limit: 10.0, threshold: 4e-4, resolution: 1e-4, lag_s: 0.0 };

    #[test]
    fn servo_threshold_quantization_saturation() {
        let mut s = Servo::new(SERVO);
        assert_eq!(s.apply(3.9e-4, 1e-3), 0.0); // inside the dead zone
        assert_eq!(s.apply(-3.9e-4, 1e-3), 0.0);
        assert!((s.apply(4.0e-4, 1e-3) - 4.0e-4).abs() < 1e-15); // at the threshold: passes, no offset
        assert!((s.apply(1.23456, 1e-3) - 1.2346).abs() < 1e-12); // quantized to 1e-4
        assert!((s.apply(-1.23444, 1e-3) + 1.2344).abs() < 1e-12);
        assert_eq!(s.apply(25.0, 1e-3), 10.0); // saturated
        assert_eq!(s.apply(-25.0, 1e-3), -10.0);
        assert_eq!(s.apply(f64::NAN, 1e-3), 0.0); // never applied
        assert_eq!(s.apply(f64::INFINITY, 1e-3), 0.0);
    }

    #[test]
    fn servo_first_order_lag() {
        let mut s = Servo::new(ServoParams { lag_s: 0.1, resolution: 0.0, ..SERVO });
        let mut y = 0.0;
        for _ in 0..100 {
            y = s.apply(1.0, 1e-3);
        }
        // After one time constant: 1 − e⁻¹.
        assert!((y - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{y}");
    }

    const ONOFF: OnOffParams = OnOffParams { amplitude: 2.0, on_fraction: 0.5, off_fraction: 0.25, min_on_s: 0.01 };

    #[test]
    fn onoff_hysteresis() {
        let mut o = OnOff::new(ONOFF);
        let dt = 1e-3;
        assert_eq!(o.apply(0.9, dt), 0.0); // below on level (1.0)
        assert_eq!(o.apply(1.0, dt), 2.0); // on
        for _ in 0..20 {
            o.apply(2.0, dt);
        }
        assert_eq!(o.apply(0.6, dt), 2.0); // between off (0.5) and on: stays on
        assert_eq!(o.apply(0.49, dt), 0.0); // below off level: off
        assert_eq!(o.apply(0.6, dt), 0.0); // between: stays off
        assert_eq!(o.apply(-1.0, dt), -2.0);
        assert_eq!(o.switches, 3);
        assert_eq!(o.apply(f64::NAN, 1.0), -2.0); // min on-time still holds
        assert_eq!(o.apply(f64::NAN, dt), 0.0);
    }

    #[test]
    fn onoff_minimum_on_time() {
        let mut o = OnOff::new(ONOFF);
        let dt = 1e-3;
        assert_eq!(o.apply(5.0, dt), 2.0);
        // Command drops at once, but the valve stays on for 10 ms in all.
        let mut on_steps = 1;
        while o.apply(0.0, dt) != 0.0 {
            on_steps += 1;
        }
        assert_eq!(on_steps, 10);
        // A reversal after the minimum on-time is two valve events.
        let mut o = OnOff::new(ONOFF);
        for _ in 0..10 {
            o.apply(5.0, dt);
        }
        assert_eq!(o.apply(-5.0, dt), -2.0);
        assert_eq!(o.switches, 3);
    }
}
