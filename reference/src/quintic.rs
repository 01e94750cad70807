//! Quintic blends: smooth 0 → 1 with zero rate and acceleration at both ends.

/// A blend over `[t0, t0 + duration]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic {
    pub t0: f64,
    pub duration: f64,
}

impl Quintic {
    pub fn new(t0: f64, duration: f64) -> Self {
        Self { t0, duration }
    }

    /// `(σ, σ̇, σ̈)` at time `t` (σ = 0 before, 1 after).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let tau = (t - self.t0) / self.duration;
        if tau <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if tau >= 1.0 {
            return (1.0, 0.0, 0.0);
        }
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / self.duration;
        let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (self.duration * self.duration);
        (s, ds, dds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let b = Quintic::new(2.0, 5.0);
        for i in 1..50 {
            let t = 2.0 + 5.0 * i as f64 / 50.0;
            let h = 1e-6;
            let (_, ds, dds) = b.eval(t);
            let fd1 = (b.eval(t + h).0 - b.eval(t - h).0) / (2.0 * h);
            let fd2 = (b.eval(t + h).1 - b.eval(t - h).1) / (2.0 * h);
            assert!((fd1 - ds).abs() < 1e-8 && (fd2 - dds).abs() < 1e-6);
        }
        assert_eq!(b.eval(2.0), (0.0, 0.0, 0.0));
        assert_eq!(b.eval(7.0), (1.0, 0.0, 0.0));
    }
}
