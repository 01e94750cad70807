//! A faulty datagram link for HIL tests: loss, delay with jitter,
//! duplication and reordering at given rates, deterministic from a seed.
//! The real-time rig emulator puts one on each direction
//! (`plant rig-emulator --loss … --delay-ms …`).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Fault rates and delays (defaults: a perfect link).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkFaults {
    /// Probability a datagram is lost (0-1).
    pub loss: f64,
    /// Fixed one-way delay (s).
    pub delay_s: f64,
    /// Extra delay, uniform in [0, jitter_s) (s).
    pub jitter_s: f64,
    /// Probability a datagram arrives twice (the copy with its own jitter).
    pub duplicate: f64,
    /// Probability a datagram is held back by `reorder_hold_s` more, so
    /// later ones overtake it.
    pub reorder: f64,
}

impl LinkFaults {
    /// Every rate in [0, 1] and every delay finite and ≥ 0.
    pub fn validate(&self) -> Result<(), String> {
        for (n, p) in [("loss", self.loss), ("duplicate", self.duplicate), ("reorder", self.reorder)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{n} = {p}: a probability in [0, 1]"));
            }
        }
        for (n, d) in [("delay", self.delay_s), ("jitter", self.jitter_s)] {
            if !(d.is_finite() && d >= 0.0) {
                return Err(format!("{n} = {d} s: a duration ≥ 0"));
            }
        }
        Ok(())
    }

    pub fn is_perfect(&self) -> bool {
        *self == Self::default()
    }
}

/// What a link did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FaultCounters {
    pub offered: u64,
    pub lost: u64,
    pub duplicated: u64,
    pub reordered: u64,
    pub delivered: u64,
}

/// One direction of a faulty link: datagrams in, datagrams out when due.
pub struct FaultyLink {
    faults: LinkFaults,
    /// Extra hold of a reordered datagram (s): one control period.
    reorder_hold_s: f64,
    rng: ChaCha8Rng,
    /// (due ns, arrival order, bytes), earliest first.
    queue: BinaryHeap<Reverse<(u64, u64, Vec<u8>)>>,
    order: u64,
    pub counters: FaultCounters,
}

impl FaultyLink {
    pub fn new(faults: LinkFaults, reorder_hold_s: f64, seed: u64) -> Self {
        Self {
            faults,
            reorder_hold_s,
            rng: ChaCha8Rng::seed_from_u64(seed),
            queue: BinaryHeap::new(),
            order: 0,
            counters: FaultCounters::default(),
        }
    }

    /// A datagram offered at `now_ns`.
    pub fn push(&mut self, now_ns: u64, datagram: &[u8]) {
        self.counters.offered += 1;
        if self.rng.random::<f64>() < self.faults.loss {
            self.counters.lost += 1;
            return;
        }
        let copies = if self.rng.random::<f64>() < self.faults.duplicate {
            self.counters.duplicated += 1;
            2
        } else {
            1
        };
        for _ in 0..copies {
            let mut d = self.faults.delay_s + self.faults.jitter_s * self.rng.random::<f64>();
            if self.rng.random::<f64>() < self.faults.reorder {
                self.counters.reordered += 1;
                d += self.reorder_hold_s;
            }
            self.order += 1;
            self.queue.push(Reverse((now_ns + (d * 1e9) as u64, self.order, datagram.to_vec())));
        }
    }

    /// The next datagram due at `now_ns`, if any.
    pub fn pop_due(&mut self, now_ns: u64) -> Option<Vec<u8>> {
        match self.queue.peek() {
            Some(Reverse((due, _, _))) if *due <= now_ns => {
                self.counters.delivered += 1;
                self.queue.pop().map(|Reverse((_, _, b))| b)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_perfect_link_delivers_everything_at_once_in_order() {
        let mut l = FaultyLink::new(LinkFaults::default(), 0.004, 1);
        for i in 0..100u8 {
            l.push(1000, &[i]);
        }
        let got: Vec<u8> = std::iter::from_fn(|| l.pop_due(1000)).map(|b| b[0]).collect();
        assert_eq!(got, (0..100).collect::<Vec<_>>());
    }

    #[test]
    fn delay_holds_datagrams_until_due() {
        let mut l = FaultyLink::new(LinkFaults { delay_s: 0.002, ..Default::default() }, 0.004, 1);
        l.push(0, b"x");
        assert!(l.pop_due(1_999_999).is_none());
        assert_eq!(l.pop_due(2_000_000).as_deref(), Some(&b"x"[..]));
    }

    #[test]
    fn bad_rates_are_refused() {
        assert!(LinkFaults { loss: 1.5, ..Default::default() }.validate().is_err());
        assert!(LinkFaults { jitter_s: f64::NAN, ..Default::default() }.validate().is_err());
        assert!(LinkFaults { loss: 0.3, duplicate: 0.1, ..Default::default() }.validate().is_ok());
    }

    proptest! {
        /// Counts add up: delivered = offered − lost + duplicated once all
        /// are due; the rates come out near the configured ones.
        #[test]
        fn counts_add_up_and_rates_hold(loss in 0.0f64..0.9, dup in 0.0f64..0.5, seed in 0u64..1000) {
            let f = LinkFaults { loss, duplicate: dup, jitter_s: 0.001, reorder: 0.1, ..Default::default() };
            let mut l = FaultyLink::new(f, 0.004, seed);
            let n = 4000u64;
            for i in 0..n {
                l.push(i * 1_000_000, &i.to_le_bytes());
            }
            let mut delivered = 0;
            while l.pop_due(u64::MAX).is_some() {
                delivered += 1;
            }
            let c = l.counters;
            prop_assert_eq!(c.offered, n);
            prop_assert_eq!(delivered, n - c.lost + c.duplicated);
            prop_assert_eq!(c.delivered, delivered);
            prop_assert!((c.lost as f64 / n as f64 - loss).abs() < 0.05);
        }
    }
}
