//! `sffr doctor`: this host's real-time readiness in one screen — each
//! item the real-time Linux guides check before trusting a loop's
//! timing, with a verdict and their remedy.
//!
//! The files are read under a root (`/` on a host; a directory in tests),
//! so every verdict is a pure function of what the kernel exposes. The
//! probes that must act (may this process take SCHED_FIFO, lock its
//! memory, hold the idle-latency request?) run on a scratch thread and
//! undo what they did.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How an item stands for a realtime loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Ok,
    /// Fine for most loops; a tighter one wants the remedy.
    Note,
    /// Costs deadline misses or latency: apply the remedy.
    Warn,
}

/// One item checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Check {
    pub item: String,
    pub value: String,
    pub verdict: Verdict,
    /// What to do when the verdict is not ok (empty when ok).
    pub remedy: String,
}

/// The whole report.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    pub checks: Vec<Check>,
    /// The worst verdict.
    pub verdict: Verdict,
}

impl Report {
    /// One line: the verdict and the items that are not ok.
    pub fn one_line(&self) -> String {
        let not_ok: Vec<&str> =
            self.checks.iter().filter(|c| c.verdict == Verdict::Warn).map(|c| c.item.as_str()).collect();
        match self.verdict {
            Verdict::Warn => format!("host not ready for realtime: {} (sffr doctor says how)", not_ok.join(", ")),
            Verdict::Note => "host ready for realtime, with notes (sffr doctor)".into(),
            Verdict::Ok => "host ready for realtime".into(),
        }
    }
}

/// What the probes that act found (this process's permissions).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Probes {
    /// `Err` with why, when this process may not take SCHED_FIFO.
    pub sched_fifo: Result<(), String>,
    pub mlockall: Result<(), String>,
    pub cpu_dma_latency: Result<(), String>,
    /// RLIMIT_RTPRIO and RLIMIT_MEMLOCK (soft; `None` = unlimited).
    pub rlimit_rtprio: Option<u64>,
    pub rlimit_memlock_bytes: Option<u64>,
    /// The process's timer slack (ns).
    pub timer_slack_ns: u64,
    /// The idle-latency limit in force now, from every holder's request
    /// (µs; the kernel's 2 000 000 000 = none held); `None` if unreadable.
    pub cpu_dma_latency_now_us: Option<i32>,
}

impl Default for Probes {
    /// Everything permitted, no limits.
    fn default() -> Self {
        Self {
            sched_fifo: Ok(()),
            mlockall: Ok(()),
            cpu_dma_latency: Ok(()),
            rlimit_rtprio: None,
            rlimit_memlock_bytes: None,
            timer_slack_ns: 0,
            cpu_dma_latency_now_us: None,
        }
    }
}

struct Sys(PathBuf);

impl Sys {
    fn read(&self, p: &str) -> Option<String> {
        std::fs::read_to_string(self.0.join(p.trim_start_matches('/'))).ok().map(|s| s.trim().to_string())
    }
}

fn check(item: &str, value: impl Into<String>, verdict: Verdict, remedy: &str) -> Check {
    let remedy = if verdict == Verdict::Ok { String::new() } else { remedy.to_string() };
    Check { item: item.into(), value: value.into(), verdict, remedy }
}

/// The report for the kernel files under `root` and the probes' findings.
pub fn examine(root: &Path, p: &Probes) -> Report {
    let s = Sys(root.to_path_buf());
    let mut checks = vec![preemption(&s), clocksource(&s)];
    checks.extend(idle(&s, p.cpu_dma_latency_now_us));
    checks.push(frequency(&s));
    checks.push(isolation(&s));
    checks.push(smt(&s));
    checks.push(rt_throttling(&s));
    checks.extend(permissions(p));
    let verdict = checks.iter().map(|c| c.verdict).max().unwrap_or(Verdict::Ok);
    Report { checks, verdict }
}

fn preemption(s: &Sys) -> Check {
    let version = s.read("proc/sys/kernel/version").unwrap_or_default();
    let rt = s.read("sys/kernel/realtime").as_deref() == Some("1") || version.contains("PREEMPT_RT");
    let model = s.read("sys/kernel/debug/sched/preempt").unwrap_or_else(|| {
        if version.contains("PREEMPT_DYNAMIC") {
            "PREEMPT_DYNAMIC".into()
        } else if version.contains("PREEMPT") {
            "PREEMPT".into()
        } else {
            "none/voluntary".into()
        }
    });
    if rt {
        check("kernel preemption", "PREEMPT_RT", Verdict::Ok, "")
    } else {
        check(
            "kernel preemption",
            model,
            Verdict::Note,
            "a PREEMPT_RT kernel (Debian: linux-image-rt-amd64) bounds the kernel's own latency; \
             without it priority alone cannot",
        )
    }
}

fn clocksource(s: &Sys) -> Check {
    let c = s.read("sys/devices/system/clocksource/clocksource0/current_clocksource").unwrap_or_default();
    let v = match c.as_str() {
        "tsc" | "kvm-clock" | "arch_sys_counter" => Verdict::Ok,
        "" => Verdict::Note,
        _ => Verdict::Warn,
    };
    check(
        "clocksource",
        if c.is_empty() { "unknown".into() } else { c },
        v,
        "use tsc (clocksource=tsc tsc=reliable on the kernel command line)",
    )
}

/// The idle driver and governor, the deepest state's exit latency, and
/// whether an idle-latency request is held now.
fn idle(s: &Sys, held_now_us: Option<i32>) -> Vec<Check> {
    let driver = s.read("sys/devices/system/cpu/cpuidle/current_driver").unwrap_or_else(|| "none".into());
    let governor = s
        .read("sys/devices/system/cpu/cpuidle/current_governor")
        .or_else(|| s.read("sys/devices/system/cpu/cpuidle/current_governor_ro"))
        .unwrap_or_else(|| "none".into());
    let mut states = Vec::new();
    for k in 0..16 {
        let dir = format!("sys/devices/system/cpu/cpu0/cpuidle/state{k}");
        let Some(name) = s.read(&format!("{dir}/name")) else { break };
        let lat: u64 = s.read(&format!("{dir}/latency")).and_then(|l| l.parse().ok()).unwrap_or(0);
        states.push((name, lat));
    }
    let deep = states.iter().map(|(_, l)| *l).max().unwrap_or(0);
    let names: Vec<String> = states.iter().map(|(n, l)| format!("{n} {l} µs")).collect();
    // A halting idle driver (haltpoll: a vCPU that halts) wakes late
    // whatever its states claim, so it counts as deep.
    let deep_idle = deep > 10 || driver == "haltpoll";
    let idle_check = check(
        "CPU idle",
        format!(
            "driver {driver}, governor {governor}; states: {}",
            if names.is_empty() { "none".into() } else { names.join(", ") }
        ),
        if deep_idle { Verdict::Note } else { Verdict::Ok },
        "idle states with an exit latency are what the CPU idle-latency request holds off: keep \
         `cpu_dma_latency_us = 0` in [plant.realtime] and [flight.realtime] (the default), or boot \
         with idle=poll / cpuidle.off=1 on a dedicated machine",
    );
    let held = match held_now_us {
        None => check("idle-latency limit now", "unreadable", Verdict::Ok, ""),
        Some(v) if v >= 2_000_000_000 => check("idle-latency limit now", "no request held", Verdict::Ok, ""),
        Some(v) => check("idle-latency limit now", format!("{v} µs (a process holds a request)"), Verdict::Ok, ""),
    };
    vec![idle_check, held]
}

fn frequency(s: &Sys) -> Check {
    match s.read("sys/devices/system/cpu/cpu0/cpufreq/scaling_governor") {
        None => check("CPU frequency governor", "none exposed (a VM, or fixed frequency)", Verdict::Ok, ""),
        Some(g) if g == "performance" => check("CPU frequency governor", g, Verdict::Ok, ""),
        Some(g) => check(
            "CPU frequency governor",
            g,
            Verdict::Warn,
            "cpupower frequency-set -g performance (a ramping clock stretches the first cycles after idle)",
        ),
    }
}

fn isolation(s: &Sys) -> Check {
    let cmdline = s.read("proc/cmdline").unwrap_or_default();
    let keys: Vec<&str> = cmdline
        .split_whitespace()
        .filter(|w| ["isolcpus=", "nohz_full=", "rcu_nocbs=", "irqaffinity="].iter().any(|k| w.starts_with(k)))
        .collect();
    if keys.is_empty() {
        check(
            "CPU isolation",
            "none (no isolcpus, nohz_full, rcu_nocbs)",
            Verdict::Note,
            "give the flight loop a CPU of its own: isolcpus=N nohz_full=N rcu_nocbs=N on the kernel command \
             line, then [flight.realtime] cpu_affinity = [N]",
        )
    } else {
        check("CPU isolation", keys.join(" "), Verdict::Ok, "")
    }
}

fn smt(s: &Sys) -> Check {
    match s.read("sys/devices/system/cpu/smt/active").as_deref() {
        Some("1") => check(
            "SMT (hyper-threads)",
            "active",
            Verdict::Note,
            "a sibling thread shares the core's pipeline: pin the loop to a core whose sibling is idle or \
             offline (echo off > /sys/devices/system/cpu/smt/control)",
        ),
        Some(v) => {
            check("SMT (hyper-threads)", if v == "0" { "off".to_string() } else { v.to_string() }, Verdict::Ok, "")
        }
        None => check("SMT (hyper-threads)", "not exposed", Verdict::Ok, ""),
    }
}

fn rt_throttling(s: &Sys) -> Check {
    let rt = s.read("proc/sys/kernel/sched_rt_runtime_us").unwrap_or_default();
    let period = s.read("proc/sys/kernel/sched_rt_period_us").unwrap_or_default();
    let v = if rt == "-1" { Verdict::Ok } else { Verdict::Note };
    check(
        "RT throttling",
        format!("sched_rt_runtime_us {rt} of sched_rt_period_us {period}"),
        v,
        "a SCHED_FIFO loop that overruns is stopped for the rest of each period; keep it (a runaway loop \
         cannot hang the machine) or sysctl kernel.sched_rt_runtime_us=-1 on a dedicated machine",
    )
}

fn permissions(p: &Probes) -> Vec<Check> {
    let res = |item: &str, r: &Result<(), String>, remedy: &str| match r {
        Ok(()) => check(item, "permitted", Verdict::Ok, ""),
        Err(e) => check(item, format!("refused: {e}"), Verdict::Warn, remedy),
    };
    let limit = |v: Option<u64>| v.map_or("unlimited".to_string(), |v| v.to_string());
    vec![
        res(
            "SCHED_FIFO",
            &p.sched_fifo,
            "run as root, give the binary CAP_SYS_NICE (setcap cap_sys_nice+ep target/release/flight), or raise \
             rtprio in /etc/security/limits.conf",
        ),
        res("mlockall", &p.mlockall, "raise memlock in /etc/security/limits.conf (or CAP_IPC_LOCK)"),
        res(
            "CPU idle-latency request",
            &p.cpu_dma_latency,
            "write access to /dev/cpu_dma_latency (root, or a udev rule giving the flight's group rw)",
        ),
        check(
            "limits",
            format!("RLIMIT_RTPRIO {}, RLIMIT_MEMLOCK {}", limit(p.rlimit_rtprio), limit(p.rlimit_memlock_bytes)),
            Verdict::Ok,
            "",
        ),
        check(
            "timer slack",
            format!("{} ns", p.timer_slack_ns),
            if p.timer_slack_ns > 50_000 { Verdict::Warn } else { Verdict::Ok },
            "prctl(PR_SET_TIMERSLACK); SCHED_FIFO threads have none",
        ),
    ]
}

/// Probe this process's permissions, undoing each.
pub fn probe() -> Probes {
    let os = || std::io::Error::last_os_error().to_string();
    let sched_fifo = std::thread::spawn(move || {
        let p = libc::sched_param { sched_priority: 1 };
        // SAFETY: plain syscalls on this scratch thread with valid params.
        unsafe {
            if libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) != 0 {
                return Err(os());
            }
            let n = libc::sched_param { sched_priority: 0 };
            libc::sched_setscheduler(0, libc::SCHED_OTHER, &n);
        }
        Ok(())
    })
    .join()
    .unwrap_or_else(|_| Err("probe thread failed".into()));
    // SAFETY: plain syscalls; the lock is undone at once.
    let mlockall = unsafe {
        if libc::mlockall(libc::MCL_CURRENT) != 0 {
            Err(os())
        } else {
            libc::munlockall();
            Ok(())
        }
    };
    let cpu_dma_latency = runtime::realtime::request_idle_latency(runtime::realtime::CPU_DMA_LATENCY, 0)
        .map(drop)
        .map_err(|e| e.to_string());
    let rlimit = |r| {
        let mut l = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
        // SAFETY: valid out-pointer.
        unsafe { libc::getrlimit(r, &mut l) };
        (l.rlim_cur != libc::RLIM_INFINITY).then_some(l.rlim_cur)
    };
    // SAFETY: PR_GET_TIMERSLACK takes no pointer.
    let slack = unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) };
    let now = std::fs::read(runtime::realtime::CPU_DMA_LATENCY)
        .ok()
        .and_then(|b| <[u8; 4]>::try_from(b.get(..4)?).ok())
        .map(i32::from_ne_bytes);
    Probes {
        cpu_dma_latency_now_us: now,
        sched_fifo,
        mlockall,
        cpu_dma_latency,
        rlimit_rtprio: rlimit(libc::RLIMIT_RTPRIO),
        rlimit_memlock_bytes: rlimit(libc::RLIMIT_MEMLOCK),
        timer_slack_ns: slack.max(0) as u64,
    }
}

/// The report as a table.
pub fn text(r: &Report) -> String {
    let mut out = String::new();
    for c in &r.checks {
        let mark = match c.verdict {
            Verdict::Ok => "ok  ",
            Verdict::Note => "note",
            Verdict::Warn => "WARN",
        };
        out.push_str(&format!("{mark}  {:<26} {}\n", c.item, c.value));
        if !c.remedy.is_empty() {
            out.push_str(&format!("      {:<26} → {}\n", "", c.remedy));
        }
    }
    out.push_str(&format!("\n{}\n", r.one_line()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(files: &[(&str, &str)]) -> PathBuf {
        let root = std::env::temp_dir().join(format!("sffr-doctor-{}-{}", std::process::id(), files.len()));
        let _ = std::fs::remove_dir_all(&root);
        for (p, text) in files {
            let f = root.join(p);
            std::fs::create_dir_all(f.parent().unwrap()).unwrap();
            std::fs::write(f, text).unwrap();
        }
        root
    }

    fn verdict(r: &Report, item: &str) -> Verdict {
        r.checks.iter().find(|c| c.item == item).unwrap().verdict
    }

    #[test]
    fn a_haltpoll_vm_without_permissions_is_not_ready_and_says_why() {
        let root = tree(&[
            ("sys/devices/system/cpu/cpuidle/current_driver", "haltpoll\n"),
            ("sys/devices/system/cpu/cpu0/cpuidle/state0/name", "POLL"),
            ("sys/devices/system/cpu/cpu0/cpuidle/state0/latency", "0"),
            ("sys/devices/system/cpu/cpu0/cpuidle/state1/name", "haltpoll"),
            ("sys/devices/system/cpu/cpu0/cpuidle/state1/latency", "1"),
            ("sys/devices/system/cpu/cpu0/cpufreq/scaling_governor", "powersave"),
            ("proc/sys/kernel/version", "#1 SMP PREEMPT_DYNAMIC"),
            ("proc/cmdline", "root=/dev/vda console=ttyS0"),
        ]);
        let p = Probes { sched_fifo: Err("Operation not permitted".into()), ..Default::default() };
        let r = examine(&root, &p);
        assert_eq!(verdict(&r, "CPU idle"), Verdict::Note);
        assert_eq!(verdict(&r, "CPU frequency governor"), Verdict::Warn);
        assert_eq!(verdict(&r, "SCHED_FIFO"), Verdict::Warn);
        assert_eq!(verdict(&r, "kernel preemption"), Verdict::Note);
        assert_eq!(r.verdict, Verdict::Warn);
        assert!(r.one_line().contains("SCHED_FIFO"), "{}", r.one_line());
        assert!(text(&r).contains("cpupower frequency-set -g performance"));
        let _ = std::fs::remove_dir_all(root);
    }

    #[test]
    fn an_isolated_rt_host_is_ready() {
        let root = tree(&[
            ("sys/kernel/realtime", "1"),
            ("sys/devices/system/clocksource/clocksource0/current_clocksource", "tsc"),
            ("sys/devices/system/cpu/smt/active", "0"),
            ("proc/cmdline", "isolcpus=1 nohz_full=1 rcu_nocbs=1"),
            ("proc/sys/kernel/sched_rt_runtime_us", "-1"),
        ]);
        let r = examine(&root, &Probes::default());
        assert_eq!(r.verdict, Verdict::Ok, "{}", text(&r));
        let _ = std::fs::remove_dir_all(root);
    }
}
