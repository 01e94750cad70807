//! `sffr bench all`: the performance report in one run on one machine —
//! dynamics, control step, IPC, loop timing, simulation speed — with the
//! machine description, medians, percentiles and the ratios the targets
//! are stated in. `--quick` shrinks every count (the CI smoke run).

use super::ipc::{self, Latency, Transport};
use super::looptiming;
use crate::sim::{Lockstep, SimOptions};
use dynamics::{aba, bias, crba, Data, Model, Rk4};
use msgs::config::LaunchConfig;
use msgs::summary::quantile_sorted;
use serde::{Deserialize, Serialize};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// Counts of one run.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Sizes {
    pub dynamics_calls: usize,
    pub control_cycles: usize,
    pub ipc_samples: usize,
    pub loop_seconds: f64,
    /// Mission length for the simulation-speed runs (s; 0 = the scenario's own).
    pub sim_duration_s: f64,
    /// Rounds of the cost by robot (each robot its median round).
    #[serde(default)]
    pub robot_rounds: usize,
}

impl Sizes {
    pub fn full() -> Self {
        Self {
            dynamics_calls: 200_000,
            control_cycles: 20_000,
            ipc_samples: 20_000,
            loop_seconds: 30.0,
            sim_duration_s: 0.0,
            robot_rounds: 3,
        }
    }
    pub fn quick() -> Self {
        Self {
            dynamics_calls: 2_000,
            control_cycles: 300,
            ipc_samples: 300,
            loop_seconds: 0.5,
            sim_duration_s: 2.0,
            robot_rounds: 1,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Machine {
    pub cpu: String,
    pub cores: usize,
    pub kernel: String,
    pub date_utc: String,
    /// The commit measured (`+dirty` with uncommitted changes); empty
    /// outside a git checkout.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub commit: String,
}

pub fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let date_utc = std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%dT%H:%M:%SZ"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let commit = Some(crate::results::commit(std::path::Path::new("."))).filter(|c| c != "unknown").unwrap_or_default();
    Machine { cpu, cores, kernel, date_utc, commit }
}

/// Per-call time (µs): median and p99 over batches of 100 calls.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct CallTime {
    pub p50_us: f64,
    pub p99_us: f64,
    pub min_us: f64,
}

fn batches(calls: usize, mut f: impl FnMut()) -> CallTime {
    const BATCH: usize = 100;
    for _ in 0..(calls / 20).max(BATCH) {
        f(); // warm
    }
    let mut per_call: Vec<f64> = (0..(calls / BATCH).max(1))
        .map(|_| {
            let t = Instant::now();
            for _ in 0..BATCH {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / BATCH as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    let at = |p: f64| quantile_sorted(&per_call, p);
    CallTime { p50_us: at(0.5), p99_us: at(0.99), min_us: at(0.0) }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Dynamics {
    pub mass_matrix_crba: CallTime,
    pub bias_rnea: CallTime,
    pub forward_dynamics_aba: CallTime,
    pub rk4_step: CallTime,
}

pub fn dynamics(calls: usize) -> Dynamics {
    dynamics_of(&Model::sffr14(), calls)
}

/// [`dynamics()`] on the robot `m`.
pub fn dynamics_of(m: &Model, calls: usize) -> Dynamics {
    let mut d = Data::new(m);
    let set = dynamics::samples::sample_states(m, 64, 0x9E3779B97F4A7C15);
    let mut i = 0;
    let mut next = move || {
        i = (i + 1) % 64;
        i
    };
    let h = batches(calls, || {
        let (s, _) = &set[next()];
        black_box(crba(m, &mut d, black_box(s.q.as_slice()))[(0, 0)]);
    });
    let b = batches(calls, || {
        let (s, _) = &set[next()];
        black_box(bias(m, &mut d, black_box(s.q.as_slice()), s.v.as_slice())[0]);
    });
    let a = batches(calls, || {
        let (s, tau) = &set[next()];
        black_box(
            aba(m, &mut d, black_box(s.q.as_slice()), s.v.as_slice(), tau.as_slice()).map(|x| x[0]).unwrap_or(0.0),
        );
    });
    let mut rk4 = Rk4::new(m);
    let mut st = set[0].0.clone();
    let r = batches(calls / 4, || {
        let (s, tau) = &set[next()];
        st.q.copy_from(&s.q);
        st.v.copy_from(&s.v);
        let _ = rk4.step(m, &mut st, black_box(tau.as_slice()), 1e-3);
        black_box(st.v[0]);
    });
    Dynamics { mass_matrix_crba: h, bias_rnea: b, forward_dynamics_aba: a, rk4_step: r }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct StepTime {
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

impl StepTime {
    /// The quantiles of per-step times (µs), in any order.
    pub fn of(mut t_us: Vec<f64>) -> Self {
        t_us.sort_by(f64::total_cmp);
        let at = |p: f64| quantile_sorted(&t_us, p);
        StepTime { p50_us: at(0.5), p99_us: at(0.99), max_us: at(1.0) }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ControlStep {
    pub rpem_rsmc: StepTime,
    pub model_rsmc: StepTime,
    /// model p50 / rpem p50 (the paper claims RPEM is the cheaper).
    pub model_over_rpem_p50: f64,
    /// RPEM + RSMC with the thread asleep for one control period before
    /// each timed step, as a paced loop is: what the step costs once the
    /// period has taken its code and data out of the core's caches.
    pub paced_rpem_rsmc: StepTime,
    /// Cycles of the paced run (each one costs a period of wall time).
    pub paced_cycles: usize,
    /// paced p50 / unpaced p50.
    pub paced_over_unpaced_p50: f64,
    /// The control for the paced figure: a fixed kernel of the
    /// estimator's size ([`Kernel`]) timed unpaced and paced in the same
    /// run. If our step's ratio is the control's, the rest is the host's
    /// (caches and CPU state after a period asleep), not our code's.
    #[serde(default)]
    pub kernel: Option<StepTime>,
    #[serde(default)]
    pub paced_kernel: Option<StepTime>,
    #[serde(default)]
    pub kernel_paced_over_unpaced_p50: Option<f64>,
    /// The warm-restart checkpoint's cost beside the cycle it records.
    #[serde(default)]
    pub checkpoint: Option<super::checkpoint::CheckpointCost>,
    /// What timing the cycle's phases costs beside the step.
    #[serde(default)]
    pub phase_timing: Option<super::phase_cost::PhaseTimingCost>,
}

/// The control kernel: as much arithmetic as our unpaced step (4 ABA
/// calls, about its time) and a multiply-add pass over as much memory as
/// the estimator's covariances (14 of 20 × 20, its largest models), on
/// fixed states: the same kinds of work and memory as our step, nothing
/// of our step's code.
pub struct Kernel {
    model: Model,
    data: Data,
    states: Vec<(dynamics::State, dynamics::samples::Tau)>,
    covariances: Vec<f64>,
}

impl Kernel {
    pub fn new() -> Self {
        let model = Model::sffr14();
        let data = Data::new(&model);
        let states = dynamics::samples::sample_states(&model, 4, 0x5DEECE66D);
        let covariances = vec![1e-3; model.nv() * 20 * 20];
        Self { model, data, states, covariances }
    }

    /// One run of the kernel; returns a value to keep it from being optimised away.
    pub fn run(&mut self) -> f64 {
        let mut acc = 0.0;
        for (s, tau) in &self.states {
            let qdd = aba(&self.model, &mut self.data, s.q.as_slice(), s.v.as_slice(), tau.as_slice());
            acc += qdd.map(|x| x[0]).unwrap_or(0.0);
        }
        for p in self.covariances.iter_mut() {
            *p = *p * 0.999_999 + 1e-9;
        }
        acc + self.covariances[0]
    }
}

impl Default for Kernel {
    fn default() -> Self {
        Self::new()
    }
}

/// The kernel `cycles` times, `pause` asleep before each.
fn kernel_mode(cycles: usize, pause: std::time::Duration) -> StepTime {
    let mut k = Kernel::new();
    let mut t_us = Vec::with_capacity(cycles);
    for _ in 0..cycles {
        if !pause.is_zero() {
            std::thread::sleep(pause);
        }
        let t = Instant::now();
        black_box(k.run());
        t_us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    StepTime::of(t_us)
}

/// `pause`: slept before each timed step (zero: none).
fn control_mode(
    cfg: &LaunchConfig,
    dir: &Path,
    estimator: &str,
    cycles: usize,
    pause: std::time::Duration,
) -> Result<StepTime, String> {
    let mut c = cfg.clone();
    c.mission.estimator = serde_json::from_value(serde_json::json!(estimator)).map_err(|e| e.to_string())?;
    let per_mission = (c.mission.duration() / c.control_period()) as usize;
    let new = || Lockstep::new(&c, dir).map_err(|e| e.to_string());
    let mut ls = new()?;
    let mut t_us = Vec::with_capacity(cycles);
    let mut k = 0;
    for _ in 0..cycles {
        if k == per_mission {
            ls = new()?;
            k = 0;
        }
        if !pause.is_zero() {
            std::thread::sleep(pause);
        }
        let t = Instant::now();
        let u = black_box(ls.control());
        t_us.push(t.elapsed().as_secs_f64() * 1e6);
        ls.advance(&u).map_err(|e| e.to_string())?;
        k += 1;
    }
    Ok(StepTime::of(t_us))
}

/// The paced run is at most [`PACED_CYCLES`] cycles (8 s at 250 Hz).
/// `dir`: the mission file's directory (its robot's URDF is relative to it).
pub fn control_step(cfg: &LaunchConfig, dir: &Path, cycles: usize) -> Result<ControlStep, String> {
    // As the flight loop holds it: a paced step then wakes a CPU that
    // stayed out of deep idle, in both the step's and the control's runs.
    let _rt = runtime::realtime::hold(
        &msgs::config::RealtimeSetup {
            cpu_dma_latency_us: cfg.flight.realtime.cpu_dma_latency_us,
            ..Default::default()
        },
        runtime::realtime::Scope::Waiter,
    );
    let period = std::time::Duration::from_secs_f64(cfg.control_period());
    let (rpem, model) = control_modes(cfg, dir, cycles)?;
    let paced_cycles = cycles.min(PACED_CYCLES);
    let paced = control_mode(cfg, dir, "rpem", paced_cycles, period)?;
    let kernel = kernel_mode(cycles, std::time::Duration::ZERO);
    let paced_kernel = kernel_mode(paced_cycles, period);
    let checkpoint = super::checkpoint::cost(cfg, dir, cycles)?;
    let phase_timing = super::phase_cost::cost(cfg, dir, cycles)?;
    Ok(ControlStep {
        checkpoint: Some(checkpoint),
        phase_timing: Some(phase_timing),
        kernel: Some(kernel),
        paced_kernel: Some(paced_kernel),
        kernel_paced_over_unpaced_p50: Some(paced_kernel.p50_us / kernel.p50_us),
        rpem_rsmc: rpem,
        model_rsmc: model,
        model_over_rpem_p50: model.p50_us / rpem.p50_us,
        paced_rpem_rsmc: paced,
        paced_cycles,
        paced_over_unpaced_p50: paced.p50_us / rpem.p50_us,
    })
}

/// The unpaced control step of `cfg`, RPEM + RSMC and model-based RSMC.
pub fn control_modes(cfg: &LaunchConfig, dir: &Path, cycles: usize) -> Result<(StepTime, StepTime), String> {
    let rpem = control_mode(cfg, dir, "rpem", cycles, std::time::Duration::ZERO)?;
    let model = control_mode(cfg, dir, "model", cycles, std::time::Duration::ZERO)?;
    Ok((rpem, model))
}

/// Longest paced control-step run, in cycles.
pub const PACED_CYCLES: usize = 2_000;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ipc {
    pub results: Vec<Latency>,
    /// p99 of each transport over iceoryx2's p99.
    pub p99_over_iceoryx2: Vec<(String, f64)>,
}

pub fn ipc(samples: usize) -> Result<Ipc, String> {
    let mut results = Vec::new();
    for t in [Transport::Iceoryx2, Transport::Zenoh, Transport::Udp] {
        results.push(ipc::ping(t, samples, (samples / 10).max(50))?);
    }
    let base = results[0].p99_us.max(1e-3);
    let p99_over_iceoryx2 = results.iter().map(|r| (r.transport.to_string(), r.p99_us / base)).collect();
    Ok(Ipc { results, p99_over_iceoryx2 })
}

/// The flight loop beside the host's floor ([`looptiming::measure`]).
pub fn flight_loop(cfg: &LaunchConfig, seconds: f64) -> Result<looptiming::LoopReport, String> {
    looptiming::measure(cfg, 1000.0, seconds, 80, cfg.flight.realtime.cpu_dma_latency_us)
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimSpeed {
    pub mission_s: f64,
    /// Wall time of one control period in one process (its plant steps,
    /// the control step and the bookkeeping): wall / periods (µs).
    #[serde(default)]
    pub one_process_period_us: f64,
    pub one_process_wall_s: f64,
    pub one_process_real_time_factor: f64,
    pub three_processes_wall_s: f64,
    pub three_processes_real_time_factor: f64,
    /// The truth's set-up alone (`plant::Setup::new`, mostly the nominal
    /// motion), timed once before the runs: both walls hold it (s).
    #[serde(default)]
    pub truth_setup_s: Option<f64>,
}

/// `sets`: the overrides `cfg` was loaded with, passed on to the launch so
/// that both runs fly the same mission.
pub fn sim_speed(config: &Path, sets: &[String], cfg: &LaunchConfig, duration_s: f64) -> Result<SimSpeed, String> {
    let mut c = cfg.clone();
    if duration_s > 0.0 {
        c.mission.duration_s = duration_s;
    }
    let mission_s = c.mission.duration();
    let dir = config.parent().unwrap_or(Path::new("."));
    let t = Instant::now();
    plant::Setup::new(&c, dir).map_err(|e| e.to_string())?;
    let truth_setup_s = Some(t.elapsed().as_secs_f64());
    let t = Instant::now();
    crate::sim::run(&c, dir, SimOptions { timing: false, timeseries_every: 0, progress: false })
        .map_err(|e| e.to_string())?;
    let one = t.elapsed().as_secs_f64();
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::env::temp_dir().join(format!("sffr-bench-launch-{}", std::process::id()));
    let t = Instant::now();
    let st = std::process::Command::new(exe)
        .args(["launch", "--config"])
        .arg(config)
        .args(sets.iter().flat_map(|s| ["--set", s.as_str()]))
        .args([
            "--set",
            &format!("mission.duration_s={mission_s}"),
            "--set",
            "runtime.mode=lockstep",
            "--instance",
            &format!("bench{}", std::process::id()),
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|e| e.to_string())?;
    let three = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    if !st.success() {
        return Err(format!("sffr launch exited with {st}"));
    }
    let periods = (mission_s * c.flight.rate_hz).round();
    Ok(SimSpeed {
        mission_s,
        one_process_period_us: one / periods * 1e6,
        one_process_wall_s: one,
        one_process_real_time_factor: mission_s / one,
        three_processes_wall_s: three,
        three_processes_real_time_factor: mission_s / three,
        truth_setup_s,
    })
}

/// [`sim_speed`] `runs` times, alternating one process and three, so
/// that both see the same machine load; medians.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimSpeedRuns {
    pub mission_s: f64,
    pub one_process_wall_s: Vec<f64>,
    pub three_processes_wall_s: Vec<f64>,
    pub one_process_wall_s_median: f64,
    pub three_processes_wall_s_median: f64,
    pub plant_max_step_s: f64,
}

pub fn sim_speed_runs(config: &Path, sets: &[String], cfg: &LaunchConfig, runs: usize) -> Result<SimSpeedRuns, String> {
    let (mut one, mut three) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let s = sim_speed(config, sets, cfg, 0.0)?;
        one.push(s.one_process_wall_s);
        three.push(s.three_processes_wall_s);
    }
    let median = |v: &[f64]| msgs::summary::quantile(&mut v.to_vec(), 0.5);
    Ok(SimSpeedRuns {
        mission_s: cfg.mission.duration(),
        one_process_wall_s_median: median(&one),
        three_processes_wall_s_median: median(&three),
        one_process_wall_s: one,
        three_processes_wall_s: three,
        plant_max_step_s: cfg.plant.max_step_s,
    })
}

/// Targets of the performance issue, checked against the numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Target {
    pub what: String,
    pub target: String,
    pub measured: String,
    pub met: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    pub machine: Machine,
    pub sizes: Sizes,
    pub dynamics: Dynamics,
    pub control_step: ControlStep,
    pub ipc: Ipc,
    #[serde(rename = "loop")]
    pub flight_loop: looptiming::LoopReport,
    pub sim_speed: SimSpeed,
    /// The cost by robot ([`super::robots`]) of the robots shipped beside
    /// the mission file (`robots/*.toml`), if any.
    #[serde(default)]
    pub robots: Option<super::robots::RobotsReport>,
    pub targets: Vec<Target>,
}

/// The mission `cfg` and the robots' mission files in `robots/` beside it.
fn shipped_robots(config: &Path, cfg: &LaunchConfig) -> Result<Vec<(std::path::PathBuf, LaunchConfig)>, String> {
    let dir = config.parent().unwrap_or(Path::new("."));
    let mut out = vec![(config.to_path_buf(), cfg.clone())];
    let Ok(entries) = std::fs::read_dir(dir.join("robots")) else { return Ok(out) };
    let mut files: Vec<_> =
        entries.flatten().map(|e| e.path()).filter(|p| p.extension() == Some("toml".as_ref())).collect();
    files.sort();
    for p in files {
        let c = LaunchConfig::load(&p, &[]).map_err(|e| e.to_string())?;
        out.push((p, c));
    }
    Ok(out)
}

/// The targets, each a ratio of two figures of the same run (absolute
/// times on shared machines move 2 × from one day to the next; ratios to
/// ABA, to another transport or to the host's floor much less).
pub fn targets(r: &Report) -> Vec<Target> {
    let aba = r.dynamics.forward_dynamics_aba.p50_us;
    let ice = &r.ipc.results[0];
    let zen = r.ipc.results.iter().find(|x| x.transport == "zenoh").map(|x| x.p99_us).unwrap_or(f64::NAN);
    let c = &r.control_step;
    let s = &r.sim_speed;
    let l = &r.flight_loop;
    let ratio = |what: &str, target: &str, v: f64, met: bool| Target {
        what: what.into(),
        target: target.into(),
        measured: format!("{v:.2}×"),
        met,
    };
    // The step at the speed of its own arithmetic: the paper's kernel of
    // dynamics and covariance work (a fixed step/ABA target would only
    // measure the robot's size).
    let step_kernel = c.kernel.map_or(f64::NAN, |k| c.rpem_rsmc.p50_us / k.p50_us);
    let step_p99 = c.rpem_rsmc.p99_us / aba;
    let period = s.one_process_period_us / aba;
    let three = s.three_processes_real_time_factor / s.one_process_real_time_factor;
    let mut t = vec![
        ratio("control step (RPEM + RSMC) p50 / control kernel p50", "≤ 1.1×", step_kernel, step_kernel <= 1.1),
        ratio("control step (RPEM + RSMC) p99 / ABA p50", "≤ 5×", step_p99, step_p99 <= 5.0),
        ratio("one control period in one process / ABA p50", "≤ 9×", period, period <= 9.0),
        ratio("three processes / one process, speed", "≥ 0.8×", three, three >= 0.8),
        ratio("paced / unpaced control step p50", "≤ 2×", c.paced_over_unpaced_p50, c.paced_over_unpaced_p50 <= 2.0),
        {
            // Ours against the control kernel's: ≤ 1.25 says the rest is the host's.
            let k = c.kernel_paced_over_unpaced_p50.unwrap_or(f64::NAN);
            let v = c.paced_over_unpaced_p50 / k;
            ratio("paced / unpaced: ours over the control kernel's", "≤ 1.25×", v, v <= 1.25)
        },
        {
            let v = c.checkpoint.as_ref().map_or(f64::NAN, |k| k.mean_per_cycle_us / c.rpem_rsmc.p50_us);
            ratio("checkpoint write per cycle (mean) / control step p50", "≤ 0.05×", v, v <= 0.05)
        },
        {
            let v = c.phase_timing.as_ref().map_or(f64::NAN, |p| p.direct_us / c.rpem_rsmc.p50_us);
            ratio("timing the cycle's phases (per cycle) / control step p50", "≤ 0.02×", v, v <= 0.02)
        },
        ratio("Zenoh p99 / iceoryx2 p99", "≥ 10×", zen / ice.p99_us, zen / ice.p99_us >= 10.0),
        ratio("loop misses, ours / bare loop (+1 each)", "≤ 2×", l.misses_over_floor(), l.misses_over_floor() <= 2.0),
        ratio(
            "loop wake-up p99, ours / bare loop",
            "≤ 1.5×",
            l.wakeup_p99_over_floor(),
            l.wakeup_p99_over_floor() <= 1.5,
        ),
    ];
    if let Some(ct) = &l.cyclictest {
        let v = (l.ours_realtime.stats.deadline_misses + 1) as f64 / (ct.misses + 1) as f64;
        t.push(ratio("loop misses, ours / cyclictest (+1 each)", "≤ 2×", v, v <= 2.0));
    }
    t
}

/// Everything, in one run.
pub fn all(
    config: &Path,
    sets: &[String],
    cfg: &LaunchConfig,
    sizes: Sizes,
    mut log: impl FnMut(&str),
) -> Result<Report, String> {
    log("dynamics");
    let dynamics = dynamics(sizes.dynamics_calls);
    log("control step");
    let dir = config.parent().unwrap_or(Path::new("."));
    let control_step = control_step(cfg, dir, sizes.control_cycles)?;
    log("ipc");
    let ipc = ipc(sizes.ipc_samples)?;
    log("loop");
    let flight_loop = flight_loop(cfg, sizes.loop_seconds)?;
    log("simulation speed");
    let sim_speed = sim_speed(config, sets, cfg, sizes.sim_duration_s)?;
    log("robots");
    let robots = shipped_robots(config, cfg)?;
    let robots = match robots.len() > 1 {
        true => {
            Some(super::robots::run(&robots, sizes.dynamics_calls / 2, sizes.control_cycles / 2, sizes.robot_rounds)?)
        }
        false => None,
    };
    let mut r = Report {
        machine: machine(),
        sizes,
        dynamics,
        control_step,
        ipc,
        flight_loop,
        sim_speed,
        robots,
        targets: Vec::new(),
    };
    r.targets = targets(&r);
    Ok(r)
}

/// The markdown table of a report (docs/performance.md).
/// From this line on, `docs/performance.md` belongs to other tools
/// (`benches/peers/peers.py`): `bench all --markdown` keeps it.
pub const KEPT_MARKER: &str = "<!-- kept by sffr bench all:";

pub fn markdown(r: &Report) -> String {
    use std::fmt::Write as _;
    let mut m = String::new();
    let _ = writeln!(m, "# Performance report\n");
    let _ = writeln!(m, "One run of `sffr bench all`, one machine; every figure below from the same run. Parts alone: `sffr bench dynamics | control-step | ipc | loop`; criterion versions: `cargo bench -p dynamics --bench dynamics`, `cargo bench --bench control_step`, `cargo bench -p flight --bench rpem`. Dynamics: per-call time over batches of 100 calls on 64 deterministic random states (p50/p99 of the batch means). Control step: each cycle of the closed-loop capture mission timed alone. IPC: ping-pong between two processes, one-way = round trip / 2, SensorFrame-sized payload. Control kernel: a fixed kernel of the step's arithmetic and the estimator's memory, paced and unpaced like the step. Loop: `sffr bench loop` at 1 kHz, our loop (the control step as the work) beside the host's floor: the bare loop with no work and cyclictest, same period, priority and CPU idle-latency request. Simulation: the 80 s capture, lockstep.\n");
    let _ = writeln!(
        m,
        "Machine: {} · {} cores · Linux {} · {}\n",
        r.machine.cpu, r.machine.cores, r.machine.kernel, r.machine.date_utc
    );
    let _ = writeln!(m, "| part | figure | p50 | p99 | other |");
    let _ = writeln!(m, "|---|---|---|---|---|");
    let d = &r.dynamics;
    for (n, c) in [
        ("mass matrix H (CRBA)", &d.mass_matrix_crba),
        ("bias C (RNEA)", &d.bias_rnea),
        ("forward dynamics (ABA)", &d.forward_dynamics_aba),
        ("RK4 step (4 ABA + kinematics)", &d.rk4_step),
    ] {
        let _ = writeln!(m, "| dynamics | {n} | {:.2} µs | {:.2} µs | min {:.2} µs |", c.p50_us, c.p99_us, c.min_us);
    }
    let c = &r.control_step;
    let _ = writeln!(
        m,
        "| control step | RPEM + RSMC | {:.1} µs | {:.1} µs | max {:.1} µs |",
        c.rpem_rsmc.p50_us, c.rpem_rsmc.p99_us, c.rpem_rsmc.max_us
    );
    let _ = writeln!(
        m,
        "| control step | model + RSMC | {:.1} µs | {:.1} µs | model / rpem = {:.2}× |",
        c.model_rsmc.p50_us, c.model_rsmc.p99_us, c.model_over_rpem_p50
    );
    let _ = writeln!(m, "| control step | RPEM + RSMC, asleep one period before each step ({} cycles) | {:.1} µs | {:.1} µs | paced / unpaced = {:.2}× |", c.paced_cycles, c.paced_rpem_rsmc.p50_us, c.paced_rpem_rsmc.p99_us, c.paced_over_unpaced_p50);
    if let (Some(k), Some(pk), Some(kr)) = (c.kernel, c.paced_kernel, c.kernel_paced_over_unpaced_p50) {
        let _ = writeln!(
            m,
            "| control step | the control: 4 ABA + a pass over 14 20×20 covariances, unpaced | {:.1} µs | {:.1} µs | |",
            k.p50_us, k.p99_us
        );
        let _ = writeln!(m, "| control step | the control, asleep one period before each run | {:.1} µs | {:.1} µs | paced / unpaced = {kr:.2}× (ours {:.2}×); asleep adds {:.1} µs (ours {:.1} µs) |", pk.p50_us, pk.p99_us, c.paced_over_unpaced_p50, pk.p50_us - k.p50_us, c.paced_rpem_rsmc.p50_us - c.rpem_rsmc.p50_us);
    }
    phase_timing_row(&mut m, c);
    for (x, (_, ratio)) in r.ipc.results.iter().zip(&r.ipc.p99_over_iceoryx2) {
        let _ = writeln!(
            m,
            "| IPC one-way, {} B | {} ({}) | {:.1} µs | {:.1} µs | p99.9 {:.1} µs, max {:.0} µs, p99 = {:.1}× iceoryx2 |",
            x.payload_bytes, x.transport, x.waiting, x.p50_us, x.p99_us, x.p999_us, x.max_us, ratio
        );
    }
    loop_rows(&mut m, &r.flight_loop);
    let s = &r.sim_speed;
    let _ = writeln!(
        m,
        "| simulation, {:.0} s capture | one process, lockstep | | | {:.2} s wall = {:.0}× real time{} |",
        s.mission_s,
        s.one_process_wall_s,
        s.one_process_real_time_factor,
        s.truth_setup_s.map(|t| format!("; the truth's set-up alone {t:.2} s (in both walls)")).unwrap_or_default()
    );
    let _ = writeln!(
        m,
        "| simulation, {:.0} s capture | three processes, lockstep | | | {:.2} s wall = {:.0}× real time |",
        s.mission_s, s.three_processes_wall_s, s.three_processes_real_time_factor
    );
    let _ = writeln!(m, "\n| target | goal | measured | met |\n|---|---|---|---|");
    for t in &r.targets {
        let _ =
            writeln!(m, "| {} | {} | {} | {} |", t.what, t.target, t.measured, if t.met { "yes" } else { "**no**" });
    }
    if let Some(robots) = &r.robots {
        let table = super::robots::markdown(robots);
        let _ = write!(m, "\n##{}", table.trim_start_matches('#'));
    }
    m
}

/// The timing's own cost beside the step it times.
fn phase_timing_row(m: &mut String, c: &ControlStep) {
    use std::fmt::Write as _;
    if let Some(p) = &c.phase_timing {
        let _ = writeln!(
            m,
            "| control step | the flight's cycle, untimed / each of its {} phases timed | {:.1} / {:.1} µs | {:.1} / {:.1} µs | the timing alone {:.2} µs a cycle = {:.1} % of the step; p50 difference {:+.2} µs |",
            p.phases, p.untimed_cycle.p50_us, p.timed_cycle.p50_us, p.untimed_cycle.p99_us, p.timed_cycle.p99_us,
            p.direct_us, 100.0 * p.direct_us / c.rpem_rsmc.p50_us, p.added_p50_us
        );
    }
}

/// The loop's rows: our passes, the bare loop and cyclictest, one table.
fn loop_rows(m: &mut String, l: &looptiming::LoopReport) {
    use std::fmt::Write as _;
    for p in [&l.ours_normal, &l.ours_realtime, &l.ours_realtime_spin, &l.bare_realtime] {
        let s = &p.stats;
        let _ = writeln!(
            m,
            "| loop {:.0} Hz, {:.0} s | {}: wake-up | {:.0} µs | {:.0} µs | {} misses ({} of them skipped periods) / {} periods ({:.1e}); p99.9 {:.0} µs; max {:.0} µs |",
            l.rate_hz, l.seconds, p.label, s.wakeup_us.p50, s.wakeup_us.p99, s.deadline_misses, s.skipped_cycles,
            s.cycles + s.skipped_cycles, p.miss_rate, s.wakeup_us.p999, s.wakeup_us.max
        );
    }
    let q = |v: Option<f64>, h: u64| v.map_or(format!("> {h} µs"), |v| format!("{v:.0} µs"));
    match (&l.cyclictest, &l.cyclictest_error) {
        (Some(c), _) => {
            let _ = writeln!(
                m,
                "| loop {:.0} Hz, {:.0} s | cyclictest (`{}`): latency | {} | {} | {} late by a period or more / {} ({:.1e}); p99.9 {}; max {:.0} µs |",
                l.rate_hz, l.seconds, c.command, q(c.p50_us, c.histogram_us), q(c.p99_us, c.histogram_us), c.misses,
                c.samples, c.miss_rate, q(c.p999_us, c.histogram_us), c.max_us
            );
        }
        (None, Some(e)) => {
            let _ = writeln!(m, "| loop | cyclictest | | | did not run: {e} |");
        }
        (None, None) => {
            let _ = writeln!(m, "| loop | cyclictest | | | not installed (rt-tests) |");
        }
    }
}
