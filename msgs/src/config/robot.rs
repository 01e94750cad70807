//! `[robot]`: the robot description and its named points.

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffector {
    pub link: String,
    pub point_m: [f64; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robot {
    /// URDF path, relative to the mission file's directory; empty = the
    /// bundled `robots/sffr14.urdf`.
    pub urdf: String,
    /// Home joint angles (rad).
    pub home_rad: Vec<f64>,
    pub end_effectors: Vec<EndEffector>,
    /// Link of the antenna dish; its z axis is the pointing axis.
    pub antenna_link: String,
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            urdf: String::new(),
            home_rad: vec![0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5],
            end_effectors: vec![
                EndEffector { link: "fore_1".into(), point_m: [0.75, 0.0, 0.0] },
                EndEffector { link: "fore_2".into(), point_m: [0.75, 0.0, 0.0] },
            ],
            antenna_link: "dish".into(),
        }
    }
}

impl Robot {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        if self.home_rad.len() != 8 {
            return Err(c.bad("robot.home_rad", format!("needs 8 joint angles, got {}", self.home_rad.len())));
        }
        if self.end_effectors.len() != 2 {
            return Err(
                c.bad("robot.end_effectors", format!("needs 2 end-effectors, got {}", self.end_effectors.len()))
            );
        }
        Ok(())
    }
}
