//! The robot a mission file describes ([`described`]: its URDF, or the
//! bundled `sffr14`), and the flight side's own copy of it
//! ([`flight_model`]: the same description with the mass and inertia error
//! the mission declares, `estimator.model.mass_error`, seeded). The truth
//! simulator integrates the description; the flight never sees it.

use crate::layout::{Layout, LayoutError};
use crate::output_model::OutputModel;
use crate::types::ArmOutputs;
use dynamics::{BodyPoint, Model, ModelError};
use msgs::config::{LaunchConfig, Scenario};
use msgs::N_BASE;
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("robot: {0}")]
    Model(#[from] ModelError),
    #[error("robot.end_effectors: link '{0}' is not in the robot")]
    UnknownLink(String),
    #[error("robot: {0} (docs/design/robot.md §2)")]
    Capacity(String),
    #[error(transparent)]
    Sizes(#[from] msgs::config::SizeError),
    #[error(transparent)]
    Layout(#[from] LayoutError),
}

/// The robot description of the mission file (relative URDF paths from
/// the mission file's directory; empty = the bundled `sffr14`).
pub fn described(cfg: &LaunchConfig, base_dir: &Path) -> Result<Model, RobotError> {
    let m = if cfg.robot.urdf.is_empty() {
        Model::sffr14()
    } else {
        Model::from_urdf_file(base_dir.join(&cfg.robot.urdf))?
    };
    let dims = msgs::Dims::new(m.n_joints(), cfg.robot.end_effectors.len()).map_err(RobotError::Capacity)?;
    cfg.check_sizes(dims)?;
    Ok(m)
}

/// The end-effector points `robot.end_effectors` names, in its order.
pub fn end_effectors(cfg: &LaunchConfig, model: &Model) -> Result<Vec<BodyPoint>, RobotError> {
    let point = |e: &msgs::config::EndEffector| {
        model.body_point(&e.link, Vector3::from(e.point_m)).ok_or_else(|| RobotError::UnknownLink(e.link.clone()))
    };
    cfg.robot.end_effectors.iter().map(point).collect()
}

/// The mission's output model on `model`: its end-effectors and the
/// scenario's output list, checked square at home (full rank in each
/// phase the scenario flies).
pub fn output_model(cfg: &LaunchConfig, model: Model) -> Result<OutputModel, RobotError> {
    let ee = end_effectors(cfg, &model)?;
    let layout = Layout::new(cfg, &model)?;
    let key = layout.key;
    let mut om = OutputModel::new(model, ee, layout);
    let mut home = crate::VecN::zeros(om.dof());
    home[N_BASE..].copy_from_slice(&cfg.robot.home_rad);
    let phases: &[ArmOutputs] = match cfg.mission.scenario {
        Scenario::Sine => &[ArmOutputs::Joints],
        Scenario::Capture => &[ArmOutputs::Joints, ArmOutputs::EndEffectors],
    };
    om.check_rank(&home, phases, key)?;
    Ok(om)
}

/// The names, units and figure panels of the mission's outputs, on the
/// robot the mission file describes.
pub fn output_labels(cfg: &LaunchConfig, base_dir: &Path) -> Result<crate::layout::OutputLabels, RobotError> {
    Ok(Layout::new(cfg, &described(cfg, base_dir)?)?.labels())
}

/// `model` with every body's mass and inertia off by a seeded uniform
/// factor in ±`mass_error`.
pub fn with_mass_error(model: &Model, mass_error: f64, seed: u64) -> Model {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    model.with_mass_scaling(|_| {
        let dm = mass_error * (2.0 * rng.random::<f64>() - 1.0);
        let di = mass_error * (2.0 * rng.random::<f64>() - 1.0);
        (dm, di)
    })
}

/// The flight side's model of the mission: description + declared error.
pub fn flight_model(cfg: &LaunchConfig, base_dir: &Path) -> Result<OutputModel, RobotError> {
    let description = described(cfg, base_dir)?;
    let model = with_mass_error(&description, cfg.estimator.model.mass_error, cfg.mission.seed);
    output_model(cfg, model)
}
