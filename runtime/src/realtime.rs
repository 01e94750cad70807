//! A process's real-time setup (`[plant.realtime]`, `[flight.realtime]`):
//! SCHED_FIFO, mlockall, CPU affinity, and the CPU idle-latency request.
//!
//! The idle-latency request is the kernel's PM QoS interface: while a
//! process holds `/dev/cpu_dma_latency` open with a value written to it,
//! no CPU enters an idle state whose exit latency exceeds that value
//! (Documentation/power/pm_qos_interface.rst). Closing the file releases
//! it, so [`Held`] keeps the file for the process's lifetime. Without it a
//! timer or event wake-up on an idle CPU pays the deep state's exit — on a
//! `haltpoll` VM a halted vCPU, milliseconds — which is why cyclictest
//! holds the same request by default.
//!
//! Each step the host refuses is a warning, never an error: the mission
//! flies without it, and the summary records what was in effect.

use msgs::config::RealtimeSetup;
use msgs::summary::RealtimeInEffect;
use std::fs::File;
use std::io::{self, Write};

/// The kernel's PM QoS file for the CPU idle-latency request.
pub const CPU_DMA_LATENCY: &str = "/dev/cpu_dma_latency";

/// Which parts of the setup a process takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// A realtime loop: scheduling, memory, affinity and idle latency.
    Loop,
    /// A lockstep process that waits on events: the idle-latency request
    /// only (its wake-ups pay the idle exit the same way; priority and
    /// pinning are for deadlines it does not have).
    Waiter,
}

impl Scope {
    /// What a process in `mode` takes.
    pub fn of(mode: msgs::config::TimingMode) -> Self {
        match mode {
            msgs::config::TimingMode::Lockstep => Scope::Waiter,
            msgs::config::TimingMode::Realtime => Scope::Loop,
        }
    }
}

/// The setup in effect; holds the idle-latency request until dropped.
#[derive(Debug)]
pub struct Held {
    _qos: Option<File>,
    pub in_effect: RealtimeInEffect,
}

/// Open `path` and write the request `us` (the kernel takes a binary s32).
pub fn request_idle_latency(path: &str, us: i32) -> io::Result<File> {
    let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.write_all(&us.to_ne_bytes())?;
    Ok(f)
}

/// Apply `rt` as `scope` says; log each refused step as a warning.
pub fn hold(rt: &RealtimeSetup, scope: Scope) -> Held {
    let mut e = RealtimeInEffect::default();
    let qos = idle_latency(rt, &mut e);
    if scope == Scope::Loop {
        memory(rt, &mut e);
        affinity(rt, &mut e);
        priority(rt, &mut e);
    }
    for w in &e.refused {
        tracing::warn!(what = %w, "real-time setup refused; continuing without it");
    }
    tracing::info!(
        sched_fifo_priority = e.sched_fifo_priority,
        mlockall = e.mlockall,
        cpu_affinity = ?e.cpu_affinity,
        cpu_dma_latency_us = ?e.cpu_dma_latency_us,
        "real-time setup in effect"
    );
    Held { _qos: qos, in_effect: e }
}

fn idle_latency(rt: &RealtimeSetup, e: &mut RealtimeInEffect) -> Option<File> {
    if rt.cpu_dma_latency_us < 0 {
        return None;
    }
    match request_idle_latency(CPU_DMA_LATENCY, rt.cpu_dma_latency_us) {
        Ok(f) => {
            e.cpu_dma_latency_us = Some(rt.cpu_dma_latency_us);
            Some(f)
        }
        Err(err) => {
            e.refused.push(format!(
                "CPU idle-latency request {} µs on {CPU_DMA_LATENCY}: {err} (needs write access; \
                 sffr doctor says how)",
                rt.cpu_dma_latency_us
            ));
            None
        }
    }
}

fn memory(rt: &RealtimeSetup, e: &mut RealtimeInEffect) {
    if !rt.mlockall {
        return;
    }
    // SAFETY: plain syscall.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        e.mlockall = true;
    } else {
        e.refused.push(format!("mlockall: {}", io::Error::last_os_error()));
    }
}

fn affinity(rt: &RealtimeSetup, e: &mut RealtimeInEffect) {
    if rt.cpu_affinity.is_empty() {
        return;
    }
    // SAFETY: cpu_set_t is plain data; CPU_SET writes within it (the
    // config bounds the CPU numbers below CPU_SETSIZE).
    let ok = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in &rt.cpu_affinity {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
    };
    if ok {
        e.cpu_affinity = rt.cpu_affinity.clone();
    } else {
        e.refused.push(format!("CPU affinity {:?}: {}", rt.cpu_affinity, io::Error::last_os_error()));
    }
}

fn priority(rt: &RealtimeSetup, e: &mut RealtimeInEffect) {
    if rt.sched_fifo_priority <= 0 {
        return;
    }
    let p = libc::sched_param { sched_priority: rt.sched_fifo_priority };
    // SAFETY: valid sched_param.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) } == 0 {
        e.sched_fifo_priority = rt.sched_fifo_priority;
    } else {
        e.refused.push(format!("SCHED_FIFO {}: {}", rt.sched_fifo_priority, io::Error::last_os_error()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_request_is_recorded_with_why_and_nothing_is_held() {
        let e = request_idle_latency("/nonexistent/cpu_dma_latency", 0).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        let rt = RealtimeSetup { cpu_dma_latency_us: -1, ..Default::default() };
        let h = hold(&rt, Scope::Loop);
        assert_eq!(h.in_effect, RealtimeInEffect::default());
    }

    #[test]
    fn the_request_is_written_as_the_kernels_binary_s32() {
        let dir = std::env::temp_dir().join(format!("sffr-qos-{}", std::process::id()));
        std::fs::write(&dir, b"").unwrap();
        drop(request_idle_latency(dir.to_str().unwrap(), 7).unwrap());
        assert_eq!(std::fs::read(&dir).unwrap(), 7i32.to_ne_bytes());
        let _ = std::fs::remove_file(&dir);
    }
}
