//! How the cost grows with the robot (docs/design/robot.md §6): for each
//! mission file, its robot's dynamics (ABA, an RK4 step), the control step
//! (RPEM + RSMC and model-based RSMC, unpaced) and the warm-restart
//! checkpoint's size, all robots measured in one run so their ratios share
//! a machine and a moment.

use super::all::{dynamics_of, machine, CallTime, Machine, StepTime};
use flight::app::{FlightApp, Link};
use flight::checkpoint::Layout;
use flight::controller::Estimator;
use msgs::config::LaunchConfig;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One robot's row.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotCost {
    /// The mission file.
    pub config: String,
    /// The URDF's robot name.
    pub robot: String,
    pub dof: usize,
    pub end_effectors: usize,
    /// The RPEM's parameters, summed over its per-output estimators (Σ p).
    pub rpem_parameters: usize,
    /// Their covariances' entries (Σ p²): the update's arithmetic.
    pub rpem_covariance_entries: usize,
    pub aba: CallTime,
    pub rk4_step: CallTime,
    pub rpem_rsmc: StepTime,
    pub model_rsmc: StepTime,
    /// p50 of the RPEM + RSMC step over ABA's.
    pub step_over_aba_p50: f64,
    /// p50 of the RPEM + RSMC step over the control period.
    pub step_over_period_p50: f64,
    pub checkpoint_snapshot_bytes: usize,
    pub checkpoint_region_bytes: usize,
}

impl RobotCost {
    /// Its row's name: the robot's, or the mission file's where it flies
    /// another robot's URDF in its own way (`arm13-pose`).
    pub fn label(&self) -> &str {
        let stem = Path::new(&self.config).file_stem().and_then(|s| s.to_str()).unwrap_or_default();
        if stem == "launch" || stem == self.robot {
            &self.robot
        } else {
            stem
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotsReport {
    pub machine: Machine,
    /// Dynamics calls and control cycles per robot.
    pub calls: usize,
    pub cycles: usize,
    /// Rounds over all robots; each row is its robot's median round.
    pub rounds: usize,
    /// In ascending DOF.
    pub robots: Vec<RobotCost>,
}

/// Every mission file of `configs`, measured in `rounds` rounds that take
/// the robots in turn (so a slow spell of the host falls on all of them);
/// per robot the round of its median RPEM + RSMC step is kept.
pub fn run(
    configs: &[(PathBuf, LaunchConfig)],
    calls: usize,
    cycles: usize,
    rounds: usize,
) -> Result<RobotsReport, String> {
    let mut runs: Vec<Vec<RobotCost>> = vec![Vec::with_capacity(rounds); configs.len()];
    for _ in 0..rounds.max(1) {
        for ((p, cfg), r) in configs.iter().zip(runs.iter_mut()) {
            r.push(robot(p, cfg, calls, cycles)?);
        }
    }
    let mut robots: Vec<RobotCost> = runs
        .into_iter()
        .map(|mut r| {
            r.sort_by(|a, b| a.rpem_rsmc.p50_us.total_cmp(&b.rpem_rsmc.p50_us));
            r.swap_remove(r.len() / 2)
        })
        .collect();
    robots.sort_by_key(|r| r.dof);
    Ok(RobotsReport { machine: machine(), calls, cycles, rounds: rounds.max(1), robots })
}

fn dir_of(path: &Path) -> PathBuf {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf()
}

fn robot(path: &Path, cfg: &LaunchConfig, calls: usize, cycles: usize) -> Result<RobotCost, String> {
    let dir = dir_of(path);
    let model = reference::robot::described(cfg, &dir).map_err(|e| e.to_string())?;
    let d = dynamics_of(&model, calls);
    let step = super::all::control_modes(cfg, &dir, cycles)?;
    let (parameters, covariance, snapshot, region) = estimator_size(cfg, &dir)?;
    let period = cfg.control_period();
    Ok(RobotCost {
        config: path.display().to_string(),
        robot: model.name.clone(),
        dof: model.nv(),
        end_effectors: cfg.robot.end_effectors.len(),
        rpem_parameters: parameters,
        rpem_covariance_entries: covariance,
        aba: d.forward_dynamics_aba,
        rk4_step: d.rk4_step,
        step_over_aba_p50: step.0.p50_us / d.forward_dynamics_aba.p50_us,
        step_over_period_p50: step.0.p50_us * 1e-6 / period,
        rpem_rsmc: step.0,
        model_rsmc: step.1,
        checkpoint_snapshot_bytes: snapshot,
        checkpoint_region_bytes: region,
    })
}

/// The RPEM's size (Σ p, Σ p²) and the checkpoint's (one snapshot, the
/// region) of `cfg`'s flight application at start.
fn estimator_size(cfg: &LaunchConfig, dir: &Path) -> Result<(usize, usize, usize, usize), String> {
    let mut plant = plant::SimPlant::new(cfg, dir).map_err(|e| e.to_string())?;
    let model = reference::robot::flight_model(cfg, dir).map_err(|e| e.to_string())?;
    let mut link = Link::for_robot(model.layout.robot);
    let first = link.take(&[plant.frame(&plant.zero())]).ok_or("no valid first frame")?;
    let app = FlightApp::new(cfg, model, link, first, false).map_err(|e| e.to_string())?;
    let p: Vec<usize> = match app.ctl.estimator() {
        Estimator::Rpem { model, .. } => model.models.iter().map(|m| m.theta().len()).collect(),
        Estimator::Model(..) => Vec::new(),
    };
    let layout = Layout::for_app(&app, cfg.flight.checkpoint.snapshot_every as u64);
    let snapshot = flight::checkpoint::snapshot_bytes(&app);
    Ok((p.iter().sum(), p.iter().map(|k| k * k).sum(), snapshot, layout.region_bytes()))
}

/// The table of the report, one row per robot.
pub fn markdown(r: &RobotsReport) -> String {
    let mut m = String::from("# How the cost grows with the robot\n\n");
    let _ = writeln!(
        m,
        "Cost by robot (`sffr bench robots`, {} × {} cores, {}, {}{}; {} dynamics calls, {} control cycles a robot, its median of {} rounds; p50, µs):\n",
        r.machine.cpu,
        r.machine.cores,
        r.machine.kernel,
        r.machine.date_utc,
        match r.machine.commit.as_str() {
            "" => String::new(),
            c => format!(", commit `{}`", &c[..c.len().min(12)]),
        },
        r.calls,
        r.cycles,
        r.rounds
    );
    let _ = writeln!(
        m,
        "Written by `sffr bench robots --out docs/robots-cost.json --markdown docs/robots-cost.md` from its data; EE: end-effectors; step: the control step; snapshot: the warm-restart checkpoint's whole flight state.\n"
    );
    let _ = writeln!(
        m,
        "| robot | DOF | EE | RPEM Σp / Σp² | ABA | RK4 step | RPEM + RSMC step | step / ABA | step / period | model-based RSMC | snapshot (B) |"
    );
    let _ = writeln!(m, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for x in &r.robots {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} / {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2e} | {:.2} | {} |",
            x.label(),
            x.dof,
            x.end_effectors,
            x.rpem_parameters,
            x.rpem_covariance_entries,
            x.aba.p50_us,
            x.rk4_step.p50_us,
            x.rpem_rsmc.p50_us,
            x.step_over_aba_p50,
            x.step_over_period_p50,
            x.model_rsmc.p50_us,
            x.checkpoint_snapshot_bytes
        );
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed table is its committed data's, rendered: the page
    /// cannot disagree with what it quotes.
    #[test]
    fn the_committed_table_is_rendered_from_its_data() {
        let data: RobotsReport = serde_json::from_str(include_str!("../../docs/robots-cost.json")).unwrap();
        assert_eq!(markdown(&data), include_str!("../../docs/robots-cost.md"));
    }
}
