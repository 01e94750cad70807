//! A mission file's planned motion, as the truth starts it: the described
//! robot at rest (or on its sine), the target where the file puts it, the
//! plan the flight will make from exact first readings, and the nominal
//! inputs and energy along it (CIF's denominator, docs/design/reference.md §4.5).
//!
//! The truth builds its run from this; the launcher and the monitor take
//! the nominal energy from it without building the truth.

use crate::layout::Layout;
use crate::nominal::{nominal, Nominal};
use crate::plan::{InitialState, Plan};
use crate::robot::{described, output_model, RobotError};
use crate::types::VecN;
use dynamics::coords::{paper_from_state, state_from_paper};
use dynamics::{BodyPoint, Model, State};
use msgs::config::{LaunchConfig, Scenario};
use nalgebra::Vector3;
use std::path::Path;

/// A hash of the whole mission file as loaded (every key, `--set`s
/// included): what the flight's checkpoint and telemetry name their
/// mission by, so a station on another file can tell.
pub fn mission_hash(cfg: &LaunchConfig) -> u64 {
    let json = serde_json::to_vec(cfg).unwrap_or_default();
    let (a, b) = json.split_at(json.len() / 2);
    ((crc32fast::hash(a) as u64) << 32) | crc32fast::hash(b) as u64
}

/// What the truth side tells the ground of the mission `cfg` on `layout`
/// whose nominal motion costs `nominal_energy_j` (the header is the
/// sender's to fill).
pub fn mission_info(cfg: &LaunchConfig, layout: &Layout, nominal_energy_j: f64) -> msgs::MissionInfo {
    let mut info = msgs::MissionInfo {
        mission_hash: mission_hash(cfg),
        nominal_energy_j,
        duration_s: cfg.mission.duration(),
        ..Default::default()
    };
    info.header.robot = layout.robot;
    layout.labels().write_into(&mut info);
    info
}

/// The described robot, its start and the nominal motion of a mission.
pub struct PlannedMission {
    /// The robot the mission file describes (no flight-model error).
    pub model: Model,
    pub end_effectors: Vec<BodyPoint>,
    /// The state at t = 0 ([`initial_state`]).
    pub initial: State,
    /// Exact first readings: base pose, target relative to C0 and its
    /// velocity (inertial, m and m/s).
    pub readings: InitialState,
    pub nominal: Nominal,
    /// The robot and the mission's output layout, as headers name them.
    pub robot: msgs::messages::RobotId,
}

impl PlannedMission {
    pub fn new(cfg: &LaunchConfig, base_dir: &Path) -> Result<Self, RobotError> {
        let model = described(cfg, base_dir)?;
        // The plan as the flight will make it, with the described model.
        let mut om = output_model(cfg, model.clone())?;
        let end_effectors = om.end_effectors.clone();
        let initial = initial_state(cfg, &model, &om.layout);
        let c0 = Vector3::new(initial.q[0], initial.q[1], initial.q[2]);
        let readings = InitialState {
            base_position_m: c0,
            base_quat_xyzw: [initial.q[3], initial.q[4], initial.q[5], initial.q[6]],
            // (C0 + p) − C0, as the truth's target gives it, to the last bit.
            target_rel_m: (c0 + Vector3::from(cfg.target.position_m)) - c0,
            target_velocity_mps: Vector3::from(cfg.target.velocity_mps),
        };
        let layout = om.layout.clone();
        let plan = Plan::new(cfg, &layout, &readings, |c, e, j| om.ee_poses(c, e, j));
        let n = om.dof();
        let (mut qp0, mut qdp0) = (VecN::zeros(n), VecN::zeros(n));
        paper_from_state(initial.q.as_slice(), initial.v.as_slice(), &mut qp0, &mut qdp0);
        let nominal = nominal(&mut om, &plan, qp0, cfg.mission.duration(), cfg.control_period());
        Ok(Self { model, end_effectors, initial, readings, nominal, robot: layout.robot })
    }
}

/// The state at t = 0: `capture` at rest, level, at the origin, joints at
/// home; `sine` on its trajectory (position and rate; its outputs are
/// configuration coordinates, in `layout`'s order).
pub fn initial_state(cfg: &LaunchConfig, model: &Model, layout: &Layout) -> State {
    let mut s = State::at_rest(model, &cfg.robot.home_rad);
    if cfg.mission.scenario == Scenario::Sine {
        let plan = Plan::new(cfg, layout, &InitialState::at_rest(), |_, _, _| {
            let at_rest = crate::types::EePose { position: Vector3::zeros(), euler: Vector3::zeros() };
            vec![at_rest; cfg.robot.end_effectors.len()]
        });
        let d = plan.desired(0.0);
        let (mut qp, mut qdp) = (VecN::zeros(layout.dof), VecN::zeros(layout.dof));
        for row in 0..layout.dof {
            let c = layout.coordinate(row).expect("sine outputs are configuration coordinates");
            qp[c] = d.q[row];
            qdp[c] = d.qd[row];
        }
        state_from_paper(&qp, &qdp, s.q.as_mut_slice(), s.v.as_mut_slice());
    }
    s
}
