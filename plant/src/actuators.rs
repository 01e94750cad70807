//! Actuator models (docs/design/reference.md §3, paper §7.1 and §9): what the plant really
//! applies for a command. Every step reports the applied outputs.

use crate::thrusters::Cluster;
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

/// One on-off channel: a valve driver (three-level Schmitt trigger with
/// minimum on- and off-times) and the valve, which follows the driver's
/// decisions after a transport delay.
#[derive(Clone, Debug)]
pub struct OnOff {
    pub params: OnOffParams,
    /// The driver's decision: −1, 0 or +1.
    level: i8,
    /// Time since the decision last changed (s); ∞ before the first.
    held_s: f64,
    /// The valve: the decision `delay_s` ago.
    valve: i8,
    /// Decisions on their way to the valve: (channel time due, level).
    pending: std::collections::VecDeque<(f64, i8)>,
    /// Channel time at the start of the next tick (s).
    clock_s: f64,
    /// Valve events so far: off→on and on→off each count one.
    pub switches: u64,
}

impl OnOff {
    pub fn new(params: OnOffParams) -> Self {
        Self {
            params,
            level: 0,
            held_s: f64::INFINITY,
            valve: 0,
            pending: std::collections::VecDeque::with_capacity(8),
            clock_s: 0.0,
            switches: 0,
        }
    }

    /// The valve's level: −1, 0 or +1.
    pub fn valve_level(&self) -> i8 {
        self.valve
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
        // Times are whole numbers of ticks: compared with a relative margin
        // so that 20 × 1 ms and 5 × 4 ms both reach 20 ms (a float sum of
        // 1 ms ticks falls short).
        let reached = |t: f64, min: f64| t >= min * (1.0 - 1e-9);
        let next = match self.level {
            0 if !reached(self.held_s, p.min_off_s) => 0,
            0 => wanted(u),
            l if !reached(self.held_s, p.min_on_s) => l,
            l => {
                // Stay on while the command keeps its sign above the off
                // level; a reversal closes first when off-time is required.
                match wanted(u) {
                    _ if f64::from(l) * u >= off => l,
                    w if w == -l && p.min_off_s > 0.0 => 0,
                    w => w,
                }
            }
        };
        if next != self.level {
            self.level = next;
            self.held_s = 0.0;
            self.pending.push_back((self.clock_s + p.delay_s, next));
        }
        // The valve takes every decision due by this tick's start.
        while let Some(&(due, l)) = self.pending.front() {
            if due > self.clock_s + 1e-9 * dt {
                break;
            }
            self.switches += (l - self.valve).unsigned_abs() as u64;
            self.valve = l;
            self.pending.pop_front();
        }
        self.held_s += dt;
        self.clock_s += dt;
        f64::from(self.valve) * p.amplitude
    }

    /// Driver and valve closed, nothing in flight.
    pub fn reset(&mut self) {
        self.level = 0;
        self.valve = 0;
        self.pending.clear();
        self.held_s = f64::INFINITY;
    }
}

/// One actuator channel.
#[derive(Clone, Debug)]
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

/// The base's actuators: one channel per axis (servos, or the paper's
/// on-off channel of ±A per axis), or a thruster cluster that allocates
/// the base wrench to its thrusters.
#[derive(Clone, Debug)]
pub enum Base {
    Channels(Vec<Channel>),
    Cluster(Box<Cluster>),
}

/// All actuators in actuator order: base force (3, base axes), base moment
/// (3, base axes), joint torques.
#[derive(Clone, Debug)]
pub struct ActuatorBank {
    pub base: Base,
    pub joints: Vec<Servo>,
}

impl ActuatorBank {
    /// Servos everywhere.
    pub fn servo(base_force: ServoParams, base_moment: ServoParams, joint: ServoParams, n_joints: usize) -> Self {
        let mut channels = vec![Channel::Servo(Servo::new(base_force)); 3];
        channels.extend(std::iter::repeat_n(Channel::Servo(Servo::new(base_moment)), 3));
        Self { base: Base::Channels(channels), joints: vec![Servo::new(joint); n_joints] }
    }

    /// On-off base (one parameter set per base axis), servo joints.
    pub fn onoff_base(base: [OnOffParams; 6], joint: ServoParams, n_joints: usize) -> Self {
        let channels = base.iter().map(|p| Channel::OnOff(OnOff::new(*p))).collect();
        Self { base: Base::Channels(channels), joints: vec![Servo::new(joint); n_joints] }
    }

    /// A thruster cluster on the base, servo joints.
    pub fn cluster_base(cluster: Cluster, joint: ServoParams, n_joints: usize) -> Self {
        Self { base: Base::Cluster(Box::new(cluster)), joints: vec![Servo::new(joint); n_joints] }
    }

    /// Number of actuator outputs (6 + joints).
    pub fn outputs(&self) -> usize {
        6 + self.joints.len()
    }

    /// Apply `commands` for `dt`, writing the outputs really applied.
    pub fn apply(&mut self, commands: &[f64], dt: f64, applied: &mut [f64]) {
        let (base_out, joint_out) = applied.split_at_mut(6);
        match &mut self.base {
            Base::Channels(channels) => {
                for ((ch, &c), out) in channels.iter_mut().zip(commands).zip(base_out.iter_mut()) {
                    *out = ch.apply(c, dt);
                }
            }
            Base::Cluster(cluster) => cluster.apply(&commands[..6], dt, base_out),
        }
        for ((s, &c), out) in self.joints.iter_mut().zip(&commands[6..]).zip(joint_out.iter_mut()) {
            *out = s.apply(c, dt);
        }
    }

    /// Valve events per base channel; with a cluster, of the four
    /// thrusters firing along each base force axis (moment slots 0).
    pub fn switches(&self) -> [u64; 6] {
        match &self.base {
            Base::Channels(channels) => std::array::from_fn(|k| channels[k].switches()),
            Base::Cluster(c) => {
                let s = c.switches_per_axis();
                [s[0], s[1], s[2], 0, 0, 0]
            }
        }
    }

    /// The cluster's propellant figure (N·s), if the base has a cluster.
    pub fn propellant_ns(&self) -> Option<f64> {
        match &self.base {
            Base::Cluster(c) => Some(c.propellant_ns),
            Base::Channels(_) => None,
        }
    }

    pub fn reset(&mut self) {
        match &mut self.base {
            Base::Channels(channels) => channels.iter_mut().for_each(Channel::reset),
            Base::Cluster(c) => c.reset(),
        }
        self.joints.iter_mut().for_each(Servo::reset);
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

    const ONOFF: OnOffParams = OnOffParams {
        amplitude: 2.0,
        on_fraction: 0.5,
        off_fraction: 0.25,
        min_on_s: 0.01,
        min_off_s: 0.0,
        delay_s: 0.0,
    };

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

    /// A valve delay of k ticks is the ideal valve's output k ticks later,
    /// for any command sequence (the driver's decisions are the same; the
    /// valve only follows them late), with the same valve events.
    #[test]
    fn a_valve_delay_shifts_the_output_by_whole_ticks() {
        use proptest::prelude::*;
        proptest!(|(commands in proptest::collection::vec(-5.0f64..5.0, 1..300), k in 0usize..12, min_off in 0usize..6)| {
            let dt = 1e-3;
            let p = OnOffParams { min_off_s: min_off as f64 * dt, ..ONOFF };
            let (mut ideal, mut late) = (OnOff::new(p), OnOff::new(OnOffParams { delay_s: k as f64 * dt, ..p }));
            let a: Vec<f64> = commands.iter().map(|&c| ideal.apply(c, dt)).collect();
            let b: Vec<f64> = commands.iter().map(|&c| late.apply(c, dt)).collect();
            prop_assert!(b[..k.min(b.len())].iter().all(|&y| y == 0.0));
            for t in k..b.len() {
                prop_assert_eq!(b[t], a[t - k], "tick {}", t);
            }
            // The events still in flight at the end are the last k ticks'.
            let tail = |v: &[f64]| v.windows(2).map(|w| ((w[1] - w[0]) / 2.0).abs() as u64).sum::<u64>() + (v[0] / 2.0).abs() as u64;
            prop_assert_eq!(late.switches, if b.len() > k { tail(&a[..b.len() - k]) } else { 0 });
        });
    }

    /// Every pulse lasts at least the minimum on-time (the minimum impulse
    /// bit A · min_on_s) and every gap between pulses at least the minimum
    /// off-time, a reversal included, whatever the commands.
    #[test]
    fn pulses_and_gaps_respect_the_minimum_times() {
        use proptest::prelude::*;
        proptest!(|(commands in proptest::collection::vec(-5.0f64..5.0, 1..400), min_on in 1usize..8, min_off in 1usize..8, k in 0usize..4)| {
            let dt = 1e-3;
            let p = OnOffParams { min_on_s: min_on as f64 * dt, min_off_s: min_off as f64 * dt, delay_s: k as f64 * dt, ..ONOFF };
            let mut o = OnOff::new(p);
            let y: Vec<i8> = commands.iter().map(|&c| (o.apply(c, dt) / ONOFF.amplitude) as i8).collect();
            // Runs of equal levels; the first and the last may be cut short by the sequence.
            let mut runs: Vec<(i8, usize)> = Vec::new();
            for &l in &y {
                match runs.last_mut() {
                    Some((m, n)) if *m == l => *n += 1,
                    _ => runs.push((l, 1)),
                }
            }
            for (i, w) in runs.windows(2).enumerate() {
                prop_assert!(w[0].0 == 0 || w[1].0 == 0, "a reversal without passing through off: {:?}", w);
                if i > 0 {
                    let min = if w[0].0 == 0 { min_off } else { min_on };
                    prop_assert!(w[0].1 >= min, "run {:?} shorter than {} ticks", w[0], min);
                }
            }
        });
    }
}
