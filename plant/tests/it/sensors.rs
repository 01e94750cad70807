//! Each sensor's noise reaches only its own measurements.

use msgs::LaunchConfig;
/// sffr14's degrees of freedom (the reference robot these tests fly).
const N: usize = 14;
use plant::sim_plant::SimPlant;
use std::path::Path;

fn frame(sets: &[&str]) -> msgs::Measurement {
    // From perfect readings (the defaults are flight-grade), then `sets`.
    let zero = ["position_m", "velocity_mps", "angle_rad", "rate_radps", "joint_angle_rad", "joint_rate_radps"]
        .map(|k| format!("plant.sensors.{k}=0"));
    let sets: Vec<String> = zero.into_iter().chain(sets.iter().map(|s| s.to_string())).collect();
    let cfg = LaunchConfig::from_toml("", "test", &sets).unwrap();
    let mut p = SimPlant::new(&cfg, &Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
    p.frame(&[0.0; N]).measurement
}

/// Joint-encoder noise set apart from the star tracker's: the base
/// attitude stays exact and every joint angle moves; the reverse too.
#[test]
fn joint_encoder_noise_is_apart_from_the_star_trackers() {
    let exact = frame(&[]);
    let joints = frame(&["plant.sensors.joint_angle_rad=1e-3", "plant.sensors.joint_rate_radps=1e-3"]);
    assert_eq!(joints.base_quat_xyzw, exact.base_quat_xyzw);
    assert_eq!(joints.base_twist, exact.base_twist);
    assert!(joints.joint_angle_rad.iter().zip(&exact.joint_angle_rad).all(|(a, b)| a != b && (a - b).abs() < 1e-2));
    assert!(joints.joint_rate_radps.iter().zip(&exact.joint_rate_radps).all(|(a, b)| a != b));
    let base = frame(&[
        "plant.sensors.angle_rad=1e-3",
        "plant.sensors.rate_radps=1e-3",
        "plant.sensors.joint_angle_rad=0",
        "plant.sensors.joint_rate_radps=0",
    ]);
    assert_ne!(base.base_quat_xyzw, exact.base_quat_xyzw);
    assert_eq!(base.joint_angle_rad, exact.joint_angle_rad);
    assert_eq!(base.joint_rate_radps, exact.joint_rate_radps);
}
