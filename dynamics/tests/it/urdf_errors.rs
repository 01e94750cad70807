//! Every rejected robot description gets its own typed error and message.

use dynamics::{Model, ModelError, SFFR14_URDF};

fn err(text: &str) -> ModelError {
    Model::from_urdf_str(text).expect_err("must be rejected")
}

fn link(name: &str, mass: f64, inertia: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/><inertia {inertia}/></inertial></link>"#
    )
}

const GOOD_I: &str = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#;

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!(r#"<robot name="t">{}</robot>"#, parts.concat())
}

#[test]
fn bundled_robot_loads_as_specified() {
    let m = Model::from_urdf_str(SFFR14_URDF).unwrap();
    assert_eq!(m.nq(), 15);
    assert_eq!(m.nv(), 14);
    assert!((m.total_mass - 155.0).abs() < 1e-12);
    let names: Vec<&str> = m.joint_names().collect();
    assert_eq!(
        names,
        [
            "j1_shoulder1_yaw",
            "j2_upper1_pitch",
            "j3_fore1_pitch",
            "j4_shoulder2_yaw",
            "j5_upper2_pitch",
            "j6_fore2_pitch",
            "j7_mast_azimuth",
            "j8_dish_elevation"
        ]
    );
    assert_eq!(m.bodies[3].name, "fore_1");
    assert_eq!(m.bodies[3].axis, nalgebra::Vector3::new(0.0, 1.0, 0.0));
}

#[test]
fn does_not_parse() {
    let e = err("<robot name='x'><link name='a'>");
    assert!(matches!(e, ModelError::Parse(_)), "{e}");
    assert!(e.to_string().starts_with("robot description does not parse"));
}

#[test]
fn kinematic_loop() {
    let r = robot(&[
        link("base", 1.0, GOOD_I),
        link("a", 1.0, GOOD_I),
        link("b", 1.0, GOOD_I),
        joint("j1", "revolute", "a", "b"),
        joint("j2", "revolute", "b", "a"),
    ]);
    let e = err(&r);
    assert!(matches!(e, ModelError::Loop { .. }), "{e}");
    assert!(e.to_string().contains("kinematic loop"), "{e}");
}

#[test]
fn two_parents() {
    let r = robot(&[
        link("base", 1.0, GOOD_I),
        link("a", 1.0, GOOD_I),
        link("b", 1.0, GOOD_I),
        joint("j1", "revolute", "base", "a"),
        joint("j2", "revolute", "base", "b"),
        joint("j3", "revolute", "a", "b"),
    ]);
    let e = err(&r);
    assert_eq!(e.to_string(), "link 'b' has two parent joints ('j2' and 'j3')");
}

#[test]
fn unsupported_joint() {
    let r = robot(&[link("base", 1.0, GOOD_I), link("a", 1.0, GOOD_I), joint("slide", "prismatic", "base", "a")]);
    let e = err(&r);
    assert_eq!(
        e.to_string(),
        "joint 'slide' has type prismatic, which is not supported (revolute, continuous, fixed only)"
    );
}

#[test]
fn missing_inertia() {
    let r = robot(&[link("base", 1.0, GOOD_I), r#"<link name="a"/>"#.to_string(), joint("j", "revolute", "base", "a")]);
    assert_eq!(err(&r).to_string(), "link 'a' has no inertial properties");
}

#[test]
fn non_positive_mass() {
    let r = robot(&[link("base", 1.0, GOOD_I), link("a", -2.0, GOOD_I), joint("j", "revolute", "base", "a")]);
    assert_eq!(err(&r).to_string(), "link 'a' has mass -2 kg; a moving link needs mass > 0");
    let r = robot(&[link("base", 0.0, GOOD_I)]);
    assert!(matches!(err(&r), ModelError::NonPositiveMass { .. }));
}

#[test]
fn not_positive_definite() {
    let bad = r#"ixx="1" ixy="0" ixz="0" iyy="-1" iyz="0" izz="1""#;
    let r = robot(&[link("base", 1.0, GOOD_I), link("a", 1.0, bad), joint("j", "revolute", "base", "a")]);
    assert_eq!(err(&r).to_string(), "link 'a' has a non-physical inertia: inertia is not positive definite");
}

#[test]
fn triangle_inequality() {
    let bad = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3""#;
    let r = robot(&[link("base", 1.0, bad)]);
    assert_eq!(
        err(&r).to_string(),
        "link 'base' has a non-physical inertia: principal moments break the triangle inequality"
    );
}

#[test]
fn unknown_link_and_many_roots() {
    let r = robot(&[link("base", 1.0, GOOD_I), joint("j", "revolute", "base", "ghost")]);
    assert_eq!(err(&r).to_string(), "joint 'j' names unknown link 'ghost'");
    let r = robot(&[link("base", 1.0, GOOD_I), link("other", 1.0, GOOD_I)]);
    assert!(matches!(err(&r), ModelError::ManyRoots { count: 2, .. }));
}

#[test]
fn zero_axis() {
    let j = r#"<joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;
    let r = robot(&[link("base", 1.0, GOOD_I), link("a", 1.0, GOOD_I), j.to_string()]);
    assert_eq!(err(&r).to_string(), "joint 'j' has a zero or non-finite axis");
}

#[test]
fn missing_file() {
    let e = Model::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(e.to_string().starts_with("cannot read robot file /nonexistent/robot.urdf"), "{e}");
}

#[test]
fn fixed_links_are_lumped_exactly() {
    // A two-link body split by a fixed joint has the mass and inertia of the whole.
    let r = robot(&[
        link("base", 2.0, GOOD_I),
        link("tip", 1.0, GOOD_I),
        joint("weld", "fixed", "base", "tip"),
        r#"<link name="marker"/>"#.to_string(),
        joint("frame", "fixed", "tip", "marker"),
    ]);
    let m = Model::from_urdf_str(&r).unwrap();
    assert_eq!(m.bodies.len(), 1);
    assert!((m.total_mass - 3.0).abs() < 1e-12);
    let i = &m.bodies[0].inertia;
    assert!((i.com.x - 0.1 / 3.0).abs() < 1e-12);
    // Parallel axis: 2 + 2·(0.1/3)² + 1·(0.2/3)² about y.
    let iyy = 2.0 + 2.0 * (0.1f64 / 3.0).powi(2) + (0.2f64 / 3.0).powi(2);
    assert!((i.inertia_com[(1, 1)] - iyy).abs() < 1e-12);
    assert_eq!(m.body_id("marker"), Some(0));
}

/// Two `<inertial>` blocks in one link: which one a parser keeps is its
/// own choice, so the file is refused with the link named.
#[test]
fn duplicate_inertial_blocks() {
    let inertial = r#"<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    let twice = format!(r#"<link name="a">{inertial}{inertial}</link>"#);
    let r = robot(&[link("base", 1.0, GOOD_I), twice, joint("j", "revolute", "base", "a")]);
    assert_eq!(err(&r).to_string(), "link 'a' has 2 <inertial> blocks; one is allowed");
}
