//! Waiting for child processes without a sleep loop: each child's pidfd
//! (Linux ≥ 5.3) is polled, so a parent wakes the moment one exits or a
//! signal arrives (`poll` is never restarted after a handler), and at the
//! timeout otherwise.

use std::os::fd::{FromRawFd, OwnedFd};
use std::process::Child;
use std::time::Duration;

/// The child's pidfd; None where the kernel has no `pidfd_open`.
fn pidfd(child: &Child) -> Option<OwnedFd> {
    // SAFETY: pidfd_open takes a pid and flags and returns a new descriptor or -1.
    let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, child.id() as libc::pid_t, 0) };
    // SAFETY: a descriptor pidfd_open just returned is ours alone.
    (fd >= 0).then(|| unsafe { OwnedFd::from_raw_fd(fd as i32) })
}

/// Block until one of `children` exits, a signal arrives, or `timeout`
/// passes, whichever is first; the caller then reaps with `try_wait`.
/// Children that have exited are not waited for (one reaped earlier
/// would end every wait at once); with none left, or no pidfds, a short
/// sleep (the caller polls).
pub fn wait_any(children: &mut [&mut Child], timeout: Duration) {
    use std::os::fd::AsRawFd;
    let mut fds: Option<Vec<OwnedFd>> = Some(Vec::with_capacity(children.len()));
    for c in children.iter_mut() {
        if matches!(c.try_wait(), Ok(None)) {
            fds = fds.zip(pidfd(c)).map(|(mut v, f)| {
                v.push(f);
                v
            });
        }
    }
    let Some(fds) = fds.filter(|f| !f.is_empty()) else {
        std::thread::sleep(timeout.min(Duration::from_millis(5)));
        return;
    };
    let mut polled: Vec<libc::pollfd> =
        fds.iter().map(|f| libc::pollfd { fd: f.as_raw_fd(), events: libc::POLLIN, revents: 0 }).collect();
    // Rounded up: a wait shorter than a millisecond still sleeps.
    let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    // SAFETY: `polled` holds valid pollfds, open for the duration of the call.
    unsafe { libc::poll(polled.as_mut_ptr(), polled.len() as libc::nfds_t, ms) };
}

/// `child`'s exit status once it exits within `timeout`, else None.
pub fn wait_timeout(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let deadline = std::time::Instant::now() + timeout;
    loop {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if left.is_zero() {
            return None;
        }
        wait_any(&mut [child], left);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;
    use std::time::Instant;

    #[test]
    fn an_exit_wakes_the_wait_at_once_and_a_live_child_times_out() {
        let mut quick = Command::new("sleep").arg("0.05").spawn().unwrap();
        let t = Instant::now();
        assert!(wait_timeout(&mut quick, Duration::from_secs(5)).is_some_and(|s| s.success()));
        assert!(t.elapsed() < Duration::from_secs(4), "woken by the exit, not the timeout");
        let mut slow = Command::new("sleep").arg("30").spawn().unwrap();
        assert!(wait_timeout(&mut slow, Duration::from_millis(50)).is_none());
        // A child reaped earlier does not end the wait for the others.
        let t = Instant::now();
        wait_any(&mut [&mut quick, &mut slow], Duration::from_millis(200));
        assert!(t.elapsed() >= Duration::from_millis(150));
        slow.kill().unwrap();
        assert!(wait_timeout(&mut slow, Duration::from_secs(5)).is_some());
    }
}
