//! `[robot]`: the robot description, its named points, its arms and the
//! controlled outputs q̂ of each scenario (docs/design/robot.md §3).

use super::{Check, ConfigError};
use serde::{Deserialize, Serialize};
use std::fmt;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffector {
    pub link: String,
    pub point_m: [f64; 3],
}

/// An arm: its joints are outputs until release, then its end-effector's
/// position (and attitude with `pose`); as many joints as end-effector
/// outputs (3, or 6 with `pose`), so an output list stays square in both
/// phases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    /// URDF joint names, in output order.
    pub joints: Vec<String>,
    /// Index into `robot.end_effectors`.
    pub end_effector: usize,
    /// After release the end-effector's attitude too (ZYX Euler angles of
    /// its link, inertial): 6 outputs, 6 joints.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pose: bool,
}

impl Arm {
    /// Its end-effector's outputs after release: 3, or 6 with `pose`.
    pub fn end_effector_outputs(&self) -> usize {
        if self.pose {
            6
        } else {
            3
        }
    }
}

/// One entry of an output list, as the mission file names it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum OutputName {
    /// `base.position`: C0, inertial (3).
    BasePosition,
    /// `base.attitude`: the ZYX Euler angles δ0 (3).
    BaseAttitude,
    /// `base.target_offset`: C0 − target centre, inertial (3; capture).
    BaseTargetOffset,
    /// `arm.K`: arm K of `robot.arms` (its joints, then its end-effector).
    Arm(usize),
    /// `joint.NAME`: one joint angle (1).
    Joint(String),
}

impl TryFrom<String> for OutputName {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.as_str() {
            "base.position" => return Ok(Self::BasePosition),
            "base.attitude" => return Ok(Self::BaseAttitude),
            "base.target_offset" => return Ok(Self::BaseTargetOffset),
            _ => {}
        }
        if let Some(k) = s.strip_prefix("arm.") {
            return k.parse().map(Self::Arm).map_err(|_| format!("'{s}': an arm is arm.K, K its index in robot.arms"));
        }
        match s.strip_prefix("joint.") {
            Some(name) if !name.is_empty() => Ok(Self::Joint(name.to_string())),
            _ => Err(format!(
                "unknown output '{s}', expected base.position, base.attitude, base.target_offset, arm.K or joint.NAME"
            )),
        }
    }
}

impl From<OutputName> for String {
    fn from(o: OutputName) -> String {
        o.to_string()
    }
}

impl fmt::Display for OutputName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BasePosition => f.write_str("base.position"),
            Self::BaseAttitude => f.write_str("base.attitude"),
            Self::BaseTargetOffset => f.write_str("base.target_offset"),
            Self::Arm(k) => write!(f, "arm.{k}"),
            Self::Joint(name) => write!(f, "joint.{name}"),
        }
    }
}

/// `[robot.outputs]`: the controlled outputs of each scenario, in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Outputs {
    pub sine: Vec<OutputName>,
    pub capture: Vec<OutputName>,
}

impl Default for Outputs {
    /// sffr14's layout (SPEC §4.1).
    fn default() -> Self {
        use OutputName::*;
        let antenna = || [Joint("j7_mast_azimuth".into()), Joint("j8_dish_elevation".into())];
        let [az, el] = antenna();
        let [az2, el2] = antenna();
        Self {
            sine: vec![BasePosition, BaseAttitude, Arm(0), Arm(1), az, el],
            capture: vec![BaseAttitude, BaseTargetOffset, Arm(0), Arm(1), az2, el2],
        }
    }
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
    /// Link of the antenna dish; its z axis is the pointing axis. Its
    /// joint (elevation) and its parent's (azimuth) point it in capture;
    /// empty = no antenna.
    pub antenna_link: String,
    pub arms: Vec<Arm>,
    pub outputs: Outputs,
}

impl Default for Robot {
    fn default() -> Self {
        let arm = |joints: [&str; 3], end_effector| Arm {
            joints: joints.map(String::from).to_vec(),
            end_effector,
            pose: false,
        };
        Self {
            urdf: String::new(),
            home_rad: vec![0.0, 1.0, -2.0, 0.0, 1.0, -2.0, 0.0, 0.5],
            end_effectors: vec![
                EndEffector { link: "fore_1".into(), point_m: [0.75, 0.0, 0.0] },
                EndEffector { link: "fore_2".into(), point_m: [0.75, 0.0, 0.0] },
            ],
            antenna_link: "dish".into(),
            arms: vec![
                arm(["j1_shoulder1_yaw", "j2_upper1_pitch", "j3_fore1_pitch"], 0),
                arm(["j4_shoulder2_yaw", "j5_upper2_pitch", "j6_fore2_pitch"], 1),
            ],
            outputs: Outputs::default(),
        }
    }
}

impl Robot {
    pub(super) fn validate(&self, c: &Check) -> Result<(), ConfigError> {
        if self.home_rad.is_empty() || self.home_rad.len() > crate::J_MAX {
            let n = self.home_rad.len();
            return Err(c.bad("robot.home_rad", format!("needs one angle per joint (1..={}), got {n}", crate::J_MAX)));
        }
        let ee = self.end_effectors.len();
        if ee == 0 || ee > crate::EE_MAX {
            return Err(c.bad("robot.end_effectors", format!("needs 1..={} end-effectors, got {ee}", crate::EE_MAX)));
        }
        for (k, arm) in self.arms.iter().enumerate() {
            self.validate_arm(c, k, arm)?;
        }
        self.validate_outputs(c, "robot.outputs.sine", &self.outputs.sine)?;
        self.validate_outputs(c, "robot.outputs.capture", &self.outputs.capture)?;
        let capture = &self.outputs.capture;
        for needed in [OutputName::BaseAttitude, OutputName::BaseTargetOffset] {
            if !capture.contains(&needed) {
                return Err(c.bad("robot.outputs.capture", format!("needs {needed}: the approach flies it")));
            }
        }
        if self.outputs.sine.contains(&OutputName::BaseTargetOffset) {
            return Err(c.bad("robot.outputs.sine", "base.target_offset is a capture output".into()));
        }
        Ok(())
    }

    fn validate_arm(&self, c: &Check, k: usize, arm: &Arm) -> Result<(), ConfigError> {
        let key = format!("robot.arms[{k}]");
        let (n, want) = (arm.joints.len(), arm.end_effector_outputs());
        if n != want {
            let what = if arm.pose { "6 pose outputs (pose = true)" } else { "3 position outputs" };
            return Err(c.bad(&key, format!("{n} joints for its end-effector's {what}")));
        }
        if arm.end_effector >= self.end_effectors.len() {
            let n = self.end_effectors.len();
            return Err(c.bad(&key, format!("end_effector = {}, robot.end_effectors has {n}", arm.end_effector)));
        }
        Ok(())
    }

    fn validate_outputs(&self, c: &Check, key: &str, list: &[OutputName]) -> Result<(), ConfigError> {
        for (i, o) in list.iter().enumerate() {
            if list[..i].contains(o) {
                return Err(c.bad(key, format!("{o} is listed twice")));
            }
            if let OutputName::Arm(k) = o {
                if *k >= self.arms.len() {
                    return Err(c.bad(key, format!("{o}: robot.arms has {} arms", self.arms.len())));
                }
            }
        }
        Ok(())
    }
}
