//! The mission file's lists checked against the robot they fly: one entry
//! per output (its degrees of freedom) or per joint. The robot is known
//! only once its URDF is parsed, after the file's own checks, so this is
//! the loader's second step (`reference::robot::described`).

use super::LaunchConfig;
use crate::Dims;

/// A list of another length than the robot's, or an index past it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SizeError {
    pub key: &'static str,
    pub message: String,
}

impl LaunchConfig {
    /// Every per-output list has the robot's `dof` entries, `robot.home_rad`
    /// its joints', and the RPEM's input lists name outputs and inputs of it.
    pub fn check_sizes(&self, dims: Dims) -> Result<(), SizeError> {
        let (dof, joints) = (dims.dof(), dims.joints());
        let c = &self.control;
        let s = &self.sine;
        for (key, v) in [
            ("control.lambda", &c.lambda),
            ("control.eta0", &c.eta0),
            ("control.s_act", &c.s_act),
            ("control.f_bound", &c.f_bound),
            ("sine.amplitude", &s.amplitude),
            ("sine.frequency_hz", &s.frequency_hz),
            ("sine.phase_rad", &s.phase_rad),
        ] {
            if v.len() != dof {
                let message = format!("needs {dof} entries (one per output of this {dof}-DOF robot), got {}", v.len());
                return Err(SizeError { key, message });
            }
        }
        if self.robot.home_rad.len() != joints {
            let message =
                format!("needs {joints} joint angles (this robot's joints), got {}", self.robot.home_rad.len());
            return Err(SizeError { key: "robot.home_rad", message });
        }
        self.check_rpem_indices(dof)
    }

    fn check_rpem_indices(&self, dof: usize) -> Result<(), SizeError> {
        let r = &self.estimator.rpem;
        let bad = |key, message| Err(SizeError { key, message });
        if !r.prominent.is_empty() && r.prominent.len() != dof {
            return bad(
                "estimator.rpem.prominent",
                format!("needs {dof} input lists (one per output), got {}", r.prominent.len()),
            );
        }
        for (i, p) in r.prominent.iter().enumerate() {
            if p.is_empty() || p.iter().any(|&j| j == 0 || j > dof) {
                let message = format!("output {}: inputs must be 1..={dof} and not empty, got {p:?}", i + 1);
                return bad("estimator.rpem.prominent", message);
            }
        }
        if let Some(p) = r.couplings.iter().find(|p| p.iter().any(|&k| k == 0 || k > dof)) {
            return bad("estimator.rpem.couplings", format!("[output, input] must be 1..={dof}, got {p:?}"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_of_another_robots_size_is_named_with_both_counts() {
        let cfg = LaunchConfig::default();
        assert_eq!(cfg.check_sizes(Dims::new(8, 2).unwrap()), Ok(()));
        let e = cfg.check_sizes(Dims::new(14, 2).unwrap()).unwrap_err();
        assert_eq!(e.to_string(), "control.lambda: needs 20 entries (one per output of this 20-DOF robot), got 14");
        let mut cfg = LaunchConfig::default();
        cfg.robot.home_rad.pop();
        assert_eq!(cfg.check_sizes(Dims::new(8, 2).unwrap()).unwrap_err().key, "robot.home_rad");
        let mut cfg = LaunchConfig::default();
        cfg.estimator.rpem.couplings = vec![[1, 15]];
        assert_eq!(cfg.check_sizes(Dims::new(8, 2).unwrap()).unwrap_err().key, "estimator.rpem.couplings");
    }
}
