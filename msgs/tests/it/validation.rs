//! Every mission-file rule at its edge, in process: the value just inside
//! is accepted, the value just outside is refused with an error naming
//! the key and the override that set it. (`tests/it/bad_config.rs` checks the
//! same errors through each binary's command line.)

use msgs::config::{LaunchConfig, Scenario};

/// The repository's mission file with `sets`.
fn load(sets: &[&str]) -> Result<LaunchConfig, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../launch.toml")).unwrap();
    LaunchConfig::from_toml(&text, "m.toml", &sets).map_err(|e| e.to_string())
}

fn refused(set: &str, key: &str) {
    let e = load(&[set]).expect_err(set);
    assert!(e.starts_with(&format!("--set {set}: {key}:")), "{set}: {e}");
}

fn accepted(set: &str) {
    if let Err(e) = load(&[set]) {
        panic!("{set} refused: {e}");
    }
}

/// (accepted just inside, refused just outside, key).
const EDGES: &[(&str, &str, &str)] = &[
    ("plant.rate_hz=250", "plant.rate_hz=0", "plant.rate_hz"),
    ("plant.max_step_s=1e-9", "plant.max_step_s=0", "plant.max_step_s"),
    ("plant.sensors.position_m=0", "plant.sensors.position_m=-1e-12", "plant.sensors.position_m"),
    ("plant.sensors.rate_radps=0", "plant.sensors.rate_radps=-1e-12", "plant.sensors.rate_radps"),
    ("plant.sensors.joint_angle_rad=0", "plant.sensors.joint_angle_rad=-1e-12", "plant.sensors.joint_angle_rad"),
    ("plant.sensors.joint_rate_radps=0", "plant.sensors.joint_rate_radps=-1e-12", "plant.sensors.joint_rate_radps"),
    (
        "flight.navigation.position_tau_s=0",
        "flight.navigation.position_tau_s=-1e-9",
        "flight.navigation.position_tau_s",
    ),
    (
        "flight.navigation.attitude_tau_s=0",
        "flight.navigation.attitude_tau_s=-1e-9",
        "flight.navigation.attitude_tau_s",
    ),
    ("flight.navigation.joint_tau_s=0", "flight.navigation.joint_tau_s=-1e-9", "flight.navigation.joint_tau_s"),
    ("flight.rate_hz=1000", "flight.rate_hz=0", "flight.rate_hz"),
    ("runtime.frame_lead_us=1999", "runtime.frame_lead_us=2000", "runtime.frame_lead_us"),
    ("mission.duration_s=0", "mission.duration_s=-1", "mission.duration_s"),
    ("mission.instance=a_b-9", "mission.instance=a.b", "mission.instance"),
    ("actuators.joint.limit=1e-9", "actuators.joint.limit=0", "actuators.joint.limit"),
    ("actuators.base_force.threshold=0", "actuators.base_force.threshold=-1e-9", "actuators.base_force.threshold"),
    (
        "actuators.base_moment.resolution=0",
        "actuators.base_moment.resolution=-1e-9",
        "actuators.base_moment.resolution",
    ),
    ("actuators.joint.lag_s=0", "actuators.joint.lag_s=-1e-9", "actuators.joint.lag_s"),
    ("actuators.onoff.amplitude_scale=1e-9", "actuators.onoff.amplitude_scale=0", "actuators.onoff.amplitude_scale"),
    ("actuators.onoff.amplitude_min=0", "actuators.onoff.amplitude_min=-1e-9", "actuators.onoff.amplitude_min"),
    ("actuators.onoff.min_on_s=0", "actuators.onoff.min_on_s=-1e-9", "actuators.onoff.min_on_s"),
    ("actuators.onoff.off_fraction=0", "actuators.onoff.off_fraction=-1e-9", "actuators.onoff.off_fraction"),
    ("control.d_diag=0.999", "control.d_diag=1.0", "control.d_diag"),
    ("control.d_offdiag=0", "control.d_offdiag=-1e-9", "control.d_offdiag"),
    ("control.f_sigmas=0", "control.f_sigmas=-1e-9", "control.f_sigmas"),
    ("control.regularization=0", "control.regularization=-1e-9", "control.regularization"),
    ("control.d_sigmas=1e-9", "control.d_sigmas=0", "control.d_sigmas"),
    ("control.d_max=0.999", "control.d_max=1.0", "control.d_max"),
    ("control.d_max=1e-9", "control.d_max=0", "control.d_max"),
    ("estimator.rpem.r2=1e-30", "estimator.rpem.r2=0", "estimator.rpem.r2"),
    ("estimator.rpem.r1=0", "estimator.rpem.r1=-1e-30", "estimator.rpem.r1"),
    ("estimator.rpem.p0=0", "estimator.rpem.p0=-1e-30", "estimator.rpem.p0"),
    ("estimator.rpem.p_cap=1e-9", "estimator.rpem.p_cap=0", "estimator.rpem.p_cap"),
    ("estimator.rpem.covariance_every=1", "estimator.rpem.covariance_every=0", "estimator.rpem.covariance_every"),
    ("estimator.model.mass_error=0", "estimator.model.mass_error=-1e-9", "estimator.model.mass_error"),
    ("estimator.rpem.orders=[2, 1, 1, 1, 1, 1]", "estimator.rpem.orders=[2, 0, 1, 1, 1, 1]", "estimator.rpem.orders"),
    ("estimator.rpem.orders=[0, 3, 0, 0, 0, 1]", "estimator.rpem.orders=[2, 3, 1, 1, 1, 0]", "estimator.rpem.orders"),
    ("target.standoff_m=1e-9", "target.standoff_m=0", "target.standoff_m"),
    ("target.antenna_direction=[0, 0, 1e-5]", "target.antenna_direction=[0, 0, 1e-7]", "target.antenna_direction"),
    ("capture.approach_s=40", "capture.approach_s=40.000001", "capture.approach_s"),
    ("capture.approach_s=1e-9", "capture.approach_s=0", "capture.approach_s"),
    ("capture.reach_s=1e-9", "capture.reach_s=0", "capture.reach_s"),
    ("capture.antenna_blend_s=1e-9", "capture.antenna_blend_s=0", "capture.antenna_blend_s"),
    ("robot.home_rad=[0]", "robot.home_rad=[]", "robot.home_rad"),
    ("runtime.rig=\"udp://127.0.0.1:9\"", "runtime.rig=\"udp://127.0.0.1\"", "runtime.rig"),
    ("runtime.stale_cycles=1", "runtime.stale_cycles=0", "runtime"),
    ("runtime.command_timeout_periods=1", "runtime.command_timeout_periods=0", "runtime"),
    ("runtime.telemetry_every=1", "runtime.telemetry_every=0", "runtime"),
    (
        "plant.realtime.sched_fifo_priority=99",
        "plant.realtime.sched_fifo_priority=100",
        "plant.realtime.sched_fifo_priority",
    ),
    (
        "flight.realtime.sched_fifo_priority=0",
        "flight.realtime.sched_fifo_priority=-1",
        "flight.realtime.sched_fifo_priority",
    ),
    // NaN or ±inf anywhere, inside lists too.
    ("target.position_m=[1, 0, 0]", "target.position_m=[nan, 0, 0]", "target.position_m"),
    (
        "control.f_bound=[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]",
        "control.f_bound=[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, inf]",
        "control.f_bound",
    ),
];

#[test]
fn every_rule_holds_at_its_edge() {
    for (inside, outside, key) in EDGES {
        accepted(inside);
        refused(outside, key);
    }
}

/// The mission file with `sets`, then its lists against sffr14's sizes
/// (14 outputs, 8 joints): what the loader checks once the URDF is read.
fn sized(sets: &[&str]) -> Result<(), String> {
    let cfg = load(sets)?;
    cfg.check_sizes(msgs::Dims::new(8, 2).unwrap()).map_err(|e| e.to_string())
}

fn refused_for_sffr14(set: &str, key: &str) {
    let e = sized(&[set]).expect_err(set);
    assert!(e.starts_with(&format!("{key}:")), "{set}: {e}");
}

#[test]
fn per_output_lists_need_an_entry_per_output_of_the_robot() {
    let fourteen = format!("[{}]", ["0.1"; 14].join(", "));
    for key in [
        "control.lambda",
        "control.eta0",
        "control.s_act",
        "control.f_bound",
        "sine.amplitude",
        "sine.frequency_hz",
        "sine.phase_rad",
    ] {
        assert_eq!(sized(&[&format!("{key}={fourteen}")]), Ok(()), "{key}");
        // The file alone takes any count up to the capacity; the robot's is 14.
        accepted(&format!("{key}=[{}]", ["0.1"; 13].join(", ")));
        refused_for_sffr14(&format!("{key}=[{}]", ["0.1"; 13].join(", ")), key);
        refused_for_sffr14(&format!("{key}=[{}]", ["0.1"; 15].join(", ")), key);
        refused(&format!("{key}=[]"), key);
        refused(&format!("{key}=[{}]", ["0.1"; msgs::N_MAX + 1].join(", ")), key);
    }
    // λ and η0 must be positive entry by entry.
    let mut v = ["0.1"; 14];
    v[13] = "0";
    refused(&format!("control.eta0=[{}]", v.join(", ")), "control.eta0");
    refused(&format!("control.lambda=[{}]", v.join(", ")), "control.lambda");
    assert_eq!(sized(&["robot.home_rad=[0, 0, 0, 0, 0, 0, 0, 0]"]), Ok(()));
    refused_for_sffr14("robot.home_rad=[0, 0, 0, 0, 0, 0, 0]", "robot.home_rad");
}

#[test]
fn prominent_inputs_are_a_list_per_output_of_actuators_of_the_robot() {
    let ok = format!("estimator.rpem.prominent=[{}]", ["[1, 14]"; 14].join(", "));
    assert_eq!(load(&[&ok]).unwrap().estimator.rpem.prominent, vec![vec![1, 14]; 14], "1-based in the file");
    assert_eq!(sized(&[&ok]), Ok(()));
    for bad in ["[0]", "[15]", "[]"] {
        let mut lists = vec!["[1]"; 14];
        lists[5] = bad;
        refused_for_sffr14(&format!("estimator.rpem.prominent=[{}]", lists.join(", ")), "estimator.rpem.prominent");
    }
    refused_for_sffr14(&format!("estimator.rpem.prominent=[{}]", ["[1]"; 13].join(", ")), "estimator.rpem.prominent");
    assert_eq!(sized(&["estimator.rpem.couplings=[[1, 14]]"]), Ok(()));
    assert_eq!(sized(&["estimator.rpem.couplings=[]"]), Ok(()));
    refused_for_sffr14("estimator.rpem.couplings=[[0, 3]]", "estimator.rpem.couplings");
    refused_for_sffr14("estimator.rpem.couplings=[[2, 15]]", "estimator.rpem.couplings");
}

/// What the file alone can tell of an output list: its names, its arms,
/// what each scenario needs (the robot's own checks: `reference::layout`).
#[test]
fn output_lists_and_arms_are_checked_by_name() {
    let list = |key: &str, names: &[&str]| {
        let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
        format!("robot.outputs.{key}=[{}]", quoted.join(", "))
    };
    let antenna = ["joint.j7_mast_azimuth", "joint.j8_dish_elevation"];
    let capture = |first: &str| {
        let mut v = vec!["base.attitude", first, "arm.0", "arm.1"];
        v.extend(antenna);
        list("capture", &v)
    };
    accepted(&capture("base.target_offset"));
    refused(&capture("base.position"), "robot.outputs.capture");
    refused(&capture("arm.2"), "robot.outputs.capture");
    refused(&capture("arm.0"), "robot.outputs.capture");
    refused(
        &list("sine", &["base.target_offset", "base.attitude", "arm.0", "arm.1", antenna[0], antenna[1]]),
        "robot.outputs.sine",
    );
    let e = load(&[&capture("base.velocity")]).unwrap_err();
    assert!(e.contains("unknown output 'base.velocity'"), "{e}");
    let arms = |first: &str| {
        format!(
            "robot.arms=[{{ joints = [{first}], end_effector = 0 }}, {{ joints = [\"j4_shoulder2_yaw\", \"j5_upper2_pitch\", \"j6_fore2_pitch\"], end_effector = 1 }}]"
        )
    };
    accepted(&arms("\"j1_shoulder1_yaw\", \"j2_upper1_pitch\", \"j3_fore1_pitch\""));
    refused(&arms("\"j1_shoulder1_yaw\", \"j2_upper1_pitch\""), "robot.arms[0]");
    // An arm flying its hand's attitude too needs six joints.
    let posed = |joints: &str| format!("robot.arms=[{{ joints = [{joints}], end_effector = 0, pose = true }}]");
    let e = load(&[&posed("\"j1_shoulder1_yaw\", \"j2_upper1_pitch\", \"j3_fore1_pitch\"")]).unwrap_err();
    assert!(e.contains("robot.arms[0]: 3 joints for its end-effector's 6 pose outputs (pose = true)"), "{e}");
    let e = load(&["target.grasp_attitudes_rad=[[0.0, 0.0, 0.0]]"]).unwrap_err();
    assert!(e.contains("target.grasp_attitudes_rad: 1 attitudes for 2 end-effectors (one each, or none)"), "{e}");
}

#[test]
fn rates_periods_and_durations() {
    let c = load(&["flight.rate_hz=250", "plant.rate_hz=1000"]).unwrap();
    assert_eq!(c.control_period(), 0.004);
    assert_eq!(c.substeps(), 4);
    accepted("flight.rate_hz=1000");
    refused("flight.rate_hz=1000.001", "flight.rate_hz");
    refused("flight.rate_hz=300", "flight.rate_hz");
    let mut c = LaunchConfig::default();
    assert_eq!(c.mission.duration(), 80.0, "capture default");
    c.mission.scenario = Scenario::Sine;
    assert_eq!(c.mission.duration(), 60.0, "sine default");
    c.mission.duration_s = 1e-3;
    assert_eq!(c.mission.duration(), 1e-3);
}

#[test]
fn validate_refuses_what_was_built_wrong_in_code() {
    let mut c = LaunchConfig::default();
    assert!(c.validate("x").is_ok());
    c.control.d_diag = 2.0;
    assert!(c.validate("x").unwrap_err().to_string().starts_with("x: control.d_diag"));
    let mut c = LaunchConfig::default();
    c.control.eta0[2] = f64::NAN;
    assert!(c.validate("x").unwrap_err().to_string().contains("control.eta0"), "a NaN inside a list is found");
}

/// Errors in the file name its line and column, counted from 1.
#[test]
fn file_errors_name_line_and_column() {
    let e = LaunchConfig::from_toml("[mission]\n\nseed = \"x\"\n", "f.toml", &[]).unwrap_err().to_string();
    assert!(e.starts_with("f.toml:3:8:"), "{e}");
    let e = LaunchConfig::from_toml("[mission]\nseed = 1\nscenery = 2\n", "f.toml", &[]).unwrap_err().to_string();
    assert!(e.starts_with("f.toml:3:1:"), "{e}");
    // A multi-byte character before the error does not shift the column.
    let e = LaunchConfig::from_toml("# λ η\n[mission]\nseed = \"x\"\n", "f.toml", &[]).unwrap_err().to_string();
    assert!(e.starts_with("f.toml:3:8:"), "{e}");
}

/// An error is attributed to the override that set the key, or a table
/// above it, else to the file.
#[test]
fn errors_name_the_override_that_caused_them() {
    let e = load(&["mission.seed=1", "control.d_diag=1.5"]).unwrap_err();
    assert!(e.starts_with("--set control.d_diag=1.5: control.d_diag:"), "{e}");
    let e = LaunchConfig::from_toml("[control]\nd_diag = 1.5\n", "f.toml", &["mission.seed=1".into()])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("f.toml: control.d_diag:"), "{e}");
    // An override of a whole table owns the errors of its keys.
    let e = LaunchConfig::from_toml("", "f.toml", &["control={ d_diag = 1.5 }".into()]).unwrap_err().to_string();
    assert!(e.starts_with("--set control={ d_diag = 1.5 }: control.d_diag:"), "{e}");
}

/// A profile is its overrides at its place among the others: later `--set`s
/// win over it, it wins over earlier ones; an unknown profile is refused
/// with the ones the file has; a bad value in a profile is refused like
/// the same `--set`.
#[test]
fn profiles_are_overrides_in_their_place() {
    use msgs::config::{Navigation, Sensors};
    let c = load(&["profile=realistic-sensors"]).unwrap();
    assert_eq!((c.plant.sensors, c.flight.navigation), (Sensors::FLIGHT_GRADE, Navigation::OFF));
    let later = load(&["profile=noise-free", "plant.sensors.position_m=1e-4"]).unwrap();
    assert_eq!(later.plant.sensors.position_m, 1e-4);
    let earlier = load(&["plant.sensors.position_m=1e-4", "profile=noise-free"]).unwrap();
    assert_eq!(earlier.plant.sensors.position_m, 0.0);
    let back = load(&["profile=noise-free", "profile=flight-grade"]).unwrap();
    assert_eq!((back.plant.sensors, back.flight.navigation), (Sensors::FLIGHT_GRADE, Navigation::FLIGHT_GRADE));
    let paper = load(&["profile=flight-grade", "profile=noise-free"]).unwrap();
    assert_eq!((paper.plant.sensors, paper.flight.navigation), (Sensors::NOISE_FREE, Navigation::OFF));
    let e = load(&["profile=nope"]).unwrap_err();
    assert!(e.contains("no [profiles.nope]") && e.contains("flight-grade, noise-free, realistic-sensors"), "{e}");
    let text = "[profiles.bad]\n\"plant.sensors.position_m\" = -1.0\n";
    let e = LaunchConfig::from_toml(text, "m.toml", &["profile=bad".into()]).unwrap_err().to_string();
    assert!(e.contains("plant.sensors.position_m") && e.contains("-1"), "{e}");
}

/// The defaults are flight-grade, in the mission file and in the code
/// alike (a file that omits the table flies the same sensors); the joint
/// encoders are set apart from the star tracker and the gyro.
#[test]
fn the_default_sensors_are_flight_grade_and_the_joints_their_own() {
    use msgs::config::{Navigation, Sensors};
    let c = load(&[]).unwrap();
    assert_eq!((c.plant.sensors, c.flight.navigation), (Sensors::FLIGHT_GRADE, Navigation::FLIGHT_GRADE));
    let bare = LaunchConfig::from_toml("", "bare.toml", &[]).unwrap();
    assert_eq!((bare.plant.sensors, bare.flight.navigation), (Sensors::FLIGHT_GRADE, Navigation::FLIGHT_GRADE));
    assert!(!c.plant.sensors.is_noise_free() && Sensors::NOISE_FREE.is_noise_free());
    let c = load(&["plant.sensors.angle_rad=3e-5", "plant.sensors.rate_radps=4e-6"]).unwrap();
    assert_eq!((c.plant.sensors.joint_angle_rad, c.plant.sensors.joint_rate_radps), (2e-6, 5e-5));
    let c = load(&["profile=noise-free", "plant.sensors.joint_angle_rad=1e-6"]).unwrap();
    assert_eq!((c.plant.sensors.angle_rad, c.plant.sensors.joint_angle_rad), (0.0, 1e-6));
    assert!(!c.plant.sensors.is_noise_free());
}
