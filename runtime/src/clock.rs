//! CLOCK_MONOTONIC and a fixed-rate tick on absolute deadlines (`timerfd`),
//! not iceoryx2's WaitSet interval (rounded to whole milliseconds on Linux).

use std::io;

pub use msgs::messages::mono_ns;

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
}

impl Ticker {
    pub fn new(period_ns: u64) -> io::Result<Self> {
        // SAFETY: plain syscall; the fd is owned by this struct and closed on drop.
        let fd = unsafe { libc::timerfd_create(libc::CLOCK_MONOTONIC, libc::TFD_CLOEXEC) };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        let start = mono_ns() + period_ns;
        let spec = libc::itimerspec {
            it_interval: libc::timespec { tv_sec: (period_ns / 1_000_000_000) as _, tv_nsec: (period_ns % 1_000_000_000) as _ },
            it_value: libc::timespec { tv_sec: (start / 1_000_000_000) as _, tv_nsec: (start % 1_000_000_000) as _ },
        };
        // SAFETY: valid fd and itimerspec.
        let r = unsafe { libc::timerfd_settime(fd, libc::TFD_TIMER_ABSTIME, &spec, std::ptr::null_mut()) };
        if r < 0 {
            let e = io::Error::last_os_error();
            // SAFETY: fd is ours.
            unsafe { libc::close(fd) };
            return Err(e);
        }
        Ok(Self { fd, period_ns, next_ns: start })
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
        Ok(Tick { planned_ns: planned, earliest_ns: earliest, periods: count })
    }
}

impl Drop for Ticker {
    fn drop(&mut self) {
        // SAFETY: fd is ours and closed once.
        unsafe { libc::close(self.fd) };
    }
}

/// Apply the optional real-time setup; returns a warning per step that
/// could not be applied (not permitted, bad CPU).
pub fn realtime_setup(rt: &msgs::config::RealtimeSetup) -> Vec<String> {
    let mut warnings = Vec::new();
    if rt.mlockall {
        // SAFETY: plain syscall.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
            warnings.push(format!("mlockall failed: {}", io::Error::last_os_error()));
        }
    }
    if !rt.cpu_affinity.is_empty() {
        // SAFETY: cpu_set_t is plain data; CPU_SET writes within it.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for &c in &rt.cpu_affinity {
                libc::CPU_SET(c, &mut set);
            }
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                warnings.push(format!("CPU affinity {:?} failed: {}", rt.cpu_affinity, io::Error::last_os_error()));
            }
        }
    }
    if rt.sched_fifo_priority > 0 {
        let p = libc::sched_param { sched_priority: rt.sched_fifo_priority };
        // SAFETY: valid sched_param.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) } != 0 {
            warnings.push(format!("SCHED_FIFO {} failed: {}", rt.sched_fifo_priority, io::Error::last_os_error()));
        }
    }
    warnings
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
