//! CLOCK_MONOTONIC and a fixed-rate tick on absolute deadlines (`timerfd`),
//! not iceoryx2's WaitSet interval (rounded to whole milliseconds on Linux).

use std::io;

pub use msgs::messages::mono_ns;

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

    /// Block until the next expiration. Returns `(planned_ns, periods)`:
    /// the planned start of the period now beginning and how many periods
    /// elapsed since the last wait.
    pub fn wait(&mut self) -> io::Result<(u64, u64)> {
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
        let planned = self.next_ns + (count - 1) * self.period_ns;
        self.next_ns = planned + self.period_ns;
        Ok((planned, count))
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
