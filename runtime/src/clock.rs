//! CLOCK_MONOTONIC and a fixed-rate tick on absolute deadlines (`timerfd`),
//! not iceoryx2's WaitSet interval (rounded to whole milliseconds on Linux).

use std::io;

/// This host's CLOCK_MONOTONIC (ns): the clock of
/// [`Header::sender_mono_ns`](msgs::messages::Header::sender_mono_ns).
pub fn mono_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// One expiration of a [`Ticker`], as [`Ticker::wait`] reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tick {
    /// Planned start of the period now beginning (CLOCK_MONOTONIC ns); its
    /// deadline is one period later.
    pub planned_ns: u64,
    /// Planned start of the earliest period not served yet (= `planned_ns`
    /// when on time). Wake-up latency is measured from here, as cyclictest
    /// measures from the intended wake time: measuring from `planned_ns`
    /// would hide how late the cycle is.
    pub earliest_ns: u64,
    /// Periods elapsed since the previous wait: 1 = on time, more = the
    /// loop slept through `periods − 1` periods (each a missed deadline).
    pub periods: u64,
}

impl Tick {
    /// Periods that passed without a cycle.
    pub fn skipped(&self) -> u64 {
        self.periods.saturating_sub(1)
    }
}

/// A periodic timer whose expirations are absolute multiples of the period
/// from its start; `wait` reports how many periods passed (1 = on time,
/// more = overrun: periods skipped).
pub struct Ticker {
    fd: i32,
    pub period_ns: u64,
    /// Planned start of the next period (CLOCK_MONOTONIC ns).
    pub next_ns: u64,
    /// Sleep then spin: the timer fires this long before each period
    /// starts and `wait` spins on the clock for the rest (0 = sleep only).
    spin_ns: u64,
}

fn timespec(ns: u64) -> libc::timespec {
    libc::timespec { tv_sec: (ns / 1_000_000_000) as _, tv_nsec: (ns % 1_000_000_000) as _ }
}

impl Ticker {
    /// First expiration one period from now.
    pub fn new(period_ns: u64) -> io::Result<Self> {
        Self::starting_at(mono_ns() + period_ns, period_ns)
    }

    /// First expiration at `start_ns` (CLOCK_MONOTONIC; in the past: at once).
    pub fn starting_at(start_ns: u64, period_ns: u64) -> io::Result<Self> {
        // SAFETY: plain syscall; the fd is owned by this struct and closed on drop.
        let fd = unsafe { libc::timerfd_create(libc::CLOCK_MONOTONIC, libc::TFD_CLOEXEC) };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        let t = Self { fd, period_ns, next_ns: start_ns, spin_ns: 0 };
        // On error `t` is dropped, which closes the fd.
        t.arm()?;
        Ok(t)
    }

    /// Sleep until `spin_ns` before each period starts, then spin on the
    /// clock to it: the timer's wake-up latency (a timer interrupt, a CPU
    /// leaving idle) is paid inside the margin instead of after the start.
    /// The margin is a busy CPU each period; less than half a period.
    pub fn with_spin(mut self, spin_ns: u64) -> io::Result<Self> {
        self.spin_ns = spin_ns.min(self.period_ns / 2);
        self.arm()?;
        Ok(self)
    }

    fn arm(&self) -> io::Result<()> {
        let first = self.next_ns.saturating_sub(self.spin_ns).max(1);
        let spec = libc::itimerspec { it_interval: timespec(self.period_ns), it_value: timespec(first) };
        // SAFETY: valid fd and itimerspec.
        let r = unsafe { libc::timerfd_settime(self.fd, libc::TFD_TIMER_ABSTIME, &spec, std::ptr::null_mut()) };
        if r < 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(())
    }

    /// Move the phase: the next period starts `delta_ns` later (earlier if
    /// negative) and the ones after keep the period from there. Call it
    /// after a `wait`, before the next; a start already past fires at once.
    pub fn shift(&mut self, delta_ns: i64) -> io::Result<()> {
        self.next_ns = self.next_ns.saturating_add_signed(delta_ns);
        self.arm()
    }

    /// Block until the next expiration (at once if it has passed).
    pub fn wait(&mut self) -> io::Result<Tick> {
        let mut count: u64 = 0;
        loop {
            // SAFETY: reading 8 bytes into a u64 from our timerfd.
            let n = unsafe { libc::read(self.fd, &mut count as *mut u64 as *mut libc::c_void, 8) };
            if n == 8 {
                break;
            }
            let e = io::Error::last_os_error();
            // A signal (SIGCONT after SIGSTOP, a debugger) interrupts the
            // read; the timer keeps counting, so read again.
            if e.kind() != io::ErrorKind::Interrupted {
                return Err(e);
            }
        }
        let earliest = self.next_ns;
        let planned = earliest + (count - 1) * self.period_ns;
        self.next_ns = planned + self.period_ns;
        if self.spin_ns > 0 {
            while mono_ns() < planned {
                std::hint::spin_loop();
            }
        }
        Ok(Tick { planned_ns: planned, earliest_ns: earliest, periods: count })
    }
}

impl Drop for Ticker {
    fn drop(&mut self) {
        // SAFETY: fd is ours and closed once.
        unsafe { libc::close(self.fd) };
    }
}

/// A stamp more than this far behind this host's clock is taken for
/// another clock (another host), not for a slow link.
pub const STAMP_WINDOW_NS: u64 = 1_000_000_000;

/// A message stamp (`Header.sender_mono_ns`) read as this host's
/// CLOCK_MONOTONIC at `now_ns`: not ahead of it and less than
/// [`STAMP_WINDOW_NS`] behind; else another host's clock, or no stamp.
pub fn stamp_on_this_clock(stamp_ns: u64, now_ns: u64) -> Option<u64> {
    (stamp_ns > 0 && stamp_ns <= now_ns && now_ns - stamp_ns < STAMP_WINDOW_NS).then_some(stamp_ns)
}

/// Keeps a loop's period starting `lead_ns` before the frames of a
/// periodic stream it consumes arrive (a phase-locked loop on the frames'
/// stamps), so a cycle acts on a frame a few µs old instead of up to a
/// period old. Pure: it is told each frame's stamp and the planned start
/// of the period that took it, and answers how far to move the ticker.
///
/// The error of one frame is its phase in the period less `lead_ns`,
/// wrapped into [−P/2, P/2) (the stream's phase is only defined modulo a
/// period: a frame taken a period late is the same phase). Over
/// [`PhaseLock::WINDOW`] frames the median error is taken; beyond
/// `lead_ns / 2` the ticker is moved by it and the window restarts. Jitter
/// and late outliers do not move it; a rig on its own clock that drifts is
/// followed in steps.
#[derive(Clone, Debug)]
pub struct PhaseLock {
    period_ns: i64,
    lead_ns: i64,
    errors: [i64; Self::WINDOW as usize],
    n: u32,
    /// Moves of the ticker so far (the first lock included).
    pub shifts: u64,
}

impl PhaseLock {
    pub const WINDOW: u32 = 16;

    pub fn new(period_ns: u64, lead_ns: u64) -> Self {
        Self {
            period_ns: period_ns as i64,
            lead_ns: lead_ns as i64,
            errors: [0; Self::WINDOW as usize],
            n: 0,
            shifts: 0,
        }
    }

    /// The error of a frame stamped `stamp_ns`, taken in the period planned
    /// to start at `planned_ns` (ns, wrapped into [−P/2, P/2)).
    pub fn error_ns(&self, planned_ns: u64, stamp_ns: u64) -> i64 {
        self.wrap(stamp_ns as i128 - planned_ns as i128 - self.lead_ns as i128)
    }

    fn wrap(&self, x: i128) -> i64 {
        let p = self.period_ns;
        let e = x.rem_euclid(p as i128) as i64;
        if e >= p / 2 {
            e - p
        } else {
            e
        }
    }

    /// Whether a frame stamped `stamp_ns` is the one of the period planned
    /// at `planned_ns` (expected `lead` after its start), not an earlier
    /// period's left pending: stamped at most half a period before the
    /// expected time. A loop that flew on earlier periods' frames would
    /// settle a whole period behind, which [`PhaseLock::observe`], reading
    /// phases modulo a period, cannot see.
    pub fn is_this_periods(&self, planned_ns: u64, stamp_ns: u64) -> bool {
        stamp_ns as i128 + self.period_ns as i128 / 2 >= planned_ns as i128 + self.lead_ns as i128
    }

    /// Note one frame; `Some(delta)` when the ticker should move by `delta_ns`.
    pub fn observe(&mut self, planned_ns: u64, stamp_ns: u64) -> Option<i64> {
        let e = self.error_ns(planned_ns, stamp_ns);
        // Unwrapped around the window's first error, so a window whose
        // errors straddle ±P/2 does not split in two.
        let i = self.n as usize;
        self.errors[i] = if i == 0 { e } else { self.errors[0] + self.wrap((e - self.errors[0]) as i128) };
        self.n += 1;
        if self.n < Self::WINDOW {
            return None;
        }
        self.n = 0;
        // The median: a few frames published late (a plant that woke
        // late) do not move the phase of all the others.
        self.errors.sort_unstable();
        let median = self.errors[Self::WINDOW as usize / 2];
        (median.abs() > self.lead_ns / 2).then(|| {
            self.shifts += 1;
            median
        })
    }
}

static SIGNALLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    SIGNALLED.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Note SIGINT and SIGTERM in a flag (processes without an iceoryx2 node,
/// which otherwise does this).
pub fn catch_signals() {
    // SAFETY: the handler only stores to an atomic (async-signal-safe).
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// SIGINT or SIGTERM arrived since [`catch_signals`].
pub fn signalled() -> bool {
    SIGNALLED.load(std::sync::atomic::Ordering::Relaxed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn sleep_then_spin_never_returns_before_the_period_starts() {
        let period = 2_000_000;
        let mut t = Ticker::new(period).unwrap().with_spin(500_000).unwrap();
        for _ in 0..20 {
            let tick = t.wait().unwrap();
            assert!(mono_ns() >= tick.planned_ns, "returned before the period start");
        }
        // The margin is bounded: at most half a period.
        let t = Ticker::new(period).unwrap().with_spin(10 * period).unwrap();
        assert_eq!(t.spin_ns, period / 2);
    }

    proptest! {
        /// From any phase between a stream of period P (jittered) and the
        /// loop, the lock brings the frames to `lead` after the period
        /// start within a few windows and keeps them there.
        #[test]
        fn the_phase_lock_brings_frames_to_lead_after_the_period_start(
            offset in 0u64..4_000_000, jitter in 0u64..60_000, seed in any::<u64>(),
        ) {
            const P: u64 = 4_000_000;
            const LEAD: u64 = 300_000;
            let mut lock = PhaseLock::new(P, LEAD);
            let mut start = 1_000_000_000u64; // the loop's next period start
            let mut rng = seed | 1;
            let mut errors = Vec::new();
            for k in 0..400u64 {
                rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
                let stamp = 1_000_000_000 + offset + k * P + rng % (jitter + 1);
                // The loop's period that takes this frame: the one it falls in.
                while start + P <= stamp { start += P; }
                while start > stamp { start -= P; }
                errors.push(lock.error_ns(start, stamp).abs());
                if let Some(d) = lock.observe(start, stamp) {
                    start = start.saturating_add_signed(d);
                }
            }
            let settled = &errors[200..];
            let worst = *settled.iter().max().unwrap() as u64;
            prop_assert!(worst <= LEAD / 2 + jitter, "worst error {} ns after settling", worst);
            prop_assert!(lock.shifts <= 3, "{} shifts", lock.shifts);
        }
    }

    /// Frames half a period from the wanted phase, jittering across the
    /// wrap (errors near +P/2 and −P/2 alike): still one move, by ~P/2.
    #[test]
    fn a_window_straddling_half_a_period_still_moves_the_ticker() {
        const P: u64 = 4_000_000;
        let mut lock = PhaseLock::new(P, 300_000);
        let mut moved = None;
        for k in 0..PhaseLock::WINDOW as u64 {
            let stamp = 1_000_000_000 + 300_000 + P / 2 - 20_000 + (k % 2) * 40_000;
            moved = moved.or(lock.observe(1_000_000_000, stamp));
        }
        let d = moved.expect("no move");
        assert!(d.unsigned_abs() > P / 2 - 30_000, "moved {d} ns");
    }

    /// The frame pending at the tick from the period before is not this
    /// period's; one just before the period start, or late in it, is.
    #[test]
    fn a_frame_of_the_period_before_is_not_this_periods() {
        const P: u64 = 4_000_000;
        let l = PhaseLock::new(P, 300_000);
        let start = 1_000_000_000;
        assert!(!l.is_this_periods(start, start - 3_600_000), "the previous period's frame");
        assert!(!l.is_this_periods(start, start - 1_800_000));
        assert!(l.is_this_periods(start, start - 1_600_000));
        assert!(l.is_this_periods(start, start - 100_000), "just before the start");
        assert!(l.is_this_periods(start, start + 300_000), "on time");
        assert!(l.is_this_periods(start, start + 1_900_000), "late in the period");
    }

    /// A frame a whole period late has the same phase; the error wraps.
    #[test]
    fn the_phase_error_wraps_modulo_the_period() {
        let l = PhaseLock::new(4_000, 300);
        assert_eq!(l.error_ns(10_000, 10_300), 0);
        assert_eq!(l.error_ns(10_000, 6_300), 0);
        assert_eq!(l.error_ns(10_000, 10_200), -100);
        assert_eq!(l.error_ns(10_000, 9_900), -400);
        assert_eq!(l.error_ns(10_000, 13_000), -1_300);
        assert_eq!(l.error_ns(10_000, 12_300), -2_000);
        assert_eq!(l.error_ns(10_000, 12_200), 1_900);
    }

    /// A shifted ticker fires at the new phase and keeps the period.
    #[test]
    fn a_shifted_ticker_keeps_its_period_from_the_new_phase() {
        let period = 10_000_000;
        let mut t = Ticker::new(period).unwrap();
        let first = t.wait().unwrap();
        t.shift(3_000_000).unwrap();
        let next = t.wait().unwrap();
        assert_eq!(next.planned_ns, first.planned_ns + period + 3_000_000);
        assert!(mono_ns() >= next.planned_ns);
        let after = t.wait().unwrap();
        assert_eq!(after.planned_ns, next.planned_ns + period);
    }

    /// Sleeping through periods is reported as such: the count, the
    /// earliest unserved start (the first expiration) and the latest.
    #[test]
    fn a_late_wait_reports_every_period_it_slept_through() {
        let period = 20_000_000;
        let mut t = Ticker::new(period).unwrap();
        let first = t.next_ns;
        let on_time = t.wait().unwrap();
        assert_eq!((on_time.planned_ns, on_time.earliest_ns, on_time.periods), (first, first, 1));
        // Expirations at first + 20, 40, 60 ms have all passed after 75 ms.
        std::thread::sleep(std::time::Duration::from_millis(75));
        let late = t.wait().unwrap();
        assert!(late.periods >= 3, "{late:?}");
        assert_eq!(late.earliest_ns, first + period);
        assert_eq!(late.planned_ns, first + late.periods * period);
        assert_eq!(late.skipped(), late.periods - 1);
        assert_eq!(t.next_ns, late.planned_ns + period);
    }
}
