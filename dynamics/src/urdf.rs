//! Build a [`Model`] from a URDF (via `urdf-rs`). The URDF root link is the
//! floating base; revolute and continuous joints become bodies; fixed joints
//! are lumped into their parent and kept as frames.

use crate::model::{check_inertia, Body, Frame, Model};
use crate::spatial::{Pose, RigidInertia};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// What is wrong with a robot description.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read robot file {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("robot description does not parse: {0}")]
    Parse(String),
    #[error("robot has no links")]
    Empty,
    #[error("joint '{joint}' names unknown link '{link}'")]
    UnknownLink { joint: String, link: String },
    #[error("link '{link}' has two parent joints ('{first}' and '{second}')")]
    TwoParents { link: String, first: String, second: String },
    #[error("kinematic loop: links {links:?} are not reachable from a single root")]
    Loop { links: Vec<String> },
    #[error("robot has {count} root links ({names:?}); exactly one floating root is required")]
    ManyRoots { count: usize, names: Vec<String> },
    #[error("joint '{joint}' has type {kind}, which is not supported (revolute, continuous, fixed only)")]
    UnsupportedJoint { joint: String, kind: String },
    #[error("joint '{joint}' has a zero or non-finite axis")]
    BadAxis { joint: String },
    #[error("link '{link}' has mass {mass} kg; a moving link needs mass > 0")]
    NonPositiveMass { link: String, mass: f64 },
    #[error("link '{link}' has no inertial properties")]
    MissingInertia { link: String },
    #[error("link '{link}' has a non-physical inertia: {why}")]
    NonPhysicalInertia { link: String, why: &'static str },
    #[error("link '{link}' or joint '{joint}' has a non-finite origin")]
    BadOrigin { link: String, joint: String },
    #[error("link '{link}' has {count} <inertial> blocks; one is allowed")]
    DuplicateInertial { link: String, count: usize },
}

/// The first link with more than one `<inertial>` block and how many:
/// the parser refuses such a file without naming the link.
fn duplicate_inertial(text: &str) -> Option<(String, usize)> {
    text.split("<link").skip(1).find_map(|element| {
        let open_end = element.find('>')?;
        let body = if element[..open_end].ends_with('/') { "" } else { element.split("</link>").next()? };
        let count = body.matches("<inertial").count();
        let name = element[..open_end].split("name=\"").nth(1)?.split('"').next()?;
        (count > 1).then(|| (name.to_string(), count))
    })
}

fn pose_of(o: &urdf_rs::Pose) -> Pose {
    let [r, p, y] = o.rpy.0;
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
    let rot = Rotation3::from_euler_angles(r, p, y).into_inner();
    Pose::new(rot, Vector3::from(o.xyz.0))
}

fn finite_pose(o: &urdf_rs::Pose) -> bool {
    o.xyz.0.iter().chain(o.rpy.0.iter()).all(|x| x.is_finite())
}

fn link_inertia(link: &urdf_rs::Link) -> Result<RigidInertia, ModelError> {
    let i = &link.inertial;
    if !finite_pose(&i.origin) {
        return Err(ModelError::BadOrigin { link: link.name.clone(), joint: String::new() });
    }
    let t = &i.inertia;
    let m3 = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let frame = pose_of(&i.origin);
    Ok(RigidInertia { mass: i.mass.value, com: frame.trans, inertia_com: frame.rot * m3 * frame.rot.transpose() })
}

fn is_massless(link: &urdf_rs::Link) -> bool {
    let t = &link.inertial.inertia;
    link.inertial.mass.value == 0.0 && [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz].iter().all(|&x| x == 0.0)
}

fn check_moving(link: &urdf_rs::Link, inertia: &RigidInertia) -> Result<(), ModelError> {
    if is_massless(link) {
        return Err(ModelError::MissingInertia { link: link.name.clone() });
    }
    if !(inertia.mass > 0.0) || !inertia.mass.is_finite() {
        return Err(ModelError::NonPositiveMass { link: link.name.clone(), mass: inertia.mass });
    }
    check_inertia(&inertia.inertia_com).map_err(|why| ModelError::NonPhysicalInertia { link: link.name.clone(), why })
}

/// The one link without a parent joint, each link having at most one.
fn root_link(robot: &urdf_rs::Robot, link_index: &HashMap<&str, usize>) -> Result<usize, ModelError> {
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        for name in [&joint.parent.link, &joint.child.link] {
            if !link_index.contains_key(name.as_str()) {
                return Err(ModelError::UnknownLink { joint: joint.name.clone(), link: name.clone() });
            }
        }
        let c = link_index[joint.child.link.as_str()];
        if let Some(first) = parent_joint[c] {
            return Err(ModelError::TwoParents {
                link: joint.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: joint.name.clone(),
            });
        }
        parent_joint[c] = Some(j);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
    match roots.as_slice() {
        [] => Err(ModelError::Loop { links: robot.links.iter().map(|l| l.name.clone()).collect() }),
        [root] => Ok(*root),
        _ => Err(ModelError::ManyRoots {
            count: roots.len(),
            names: roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
        }),
    }
}

/// Revolute, continuous and fixed joints only, each with a finite origin.
fn check_joints(robot: &urdf_rs::Robot) -> Result<(), ModelError> {
    for joint in &robot.joints {
        use urdf_rs::JointType as J;
        match joint.joint_type {
            J::Revolute | J::Continuous | J::Fixed => {}
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
        if !finite_pose(&joint.origin) {
            return Err(ModelError::BadOrigin { link: joint.child.link.clone(), joint: joint.name.clone() });
        }
    }
    Ok(())
}

/// The tree as it is built: the bodies so far and where each URDF link
/// ended up (body, pose of the link in the body).
struct Placement {
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    placed: Vec<Option<(usize, Pose)>>,
}

impl Placement {
    /// The root link as body 0.
    fn at_root(robot: &urdf_rs::Robot, root: usize) -> Result<Self, ModelError> {
        let root_link = &robot.links[root];
        let root_inertia = link_inertia(root_link)?;
        check_moving(root_link, &root_inertia)?;
        let mut placed = vec![None; robot.links.len()];
        placed[root] = Some((0, Pose::identity()));
        let body = Body {
            name: root_link.name.clone(),
            joint_name: String::new(),
            parent: None,
            placement: Pose::identity(),
            axis: Vector3::zeros(),
            inertia: root_inertia,
            inertia6: root_inertia.matrix(),
        };
        Ok(Self { bodies: vec![body], frames: Vec::new(), placed })
    }

    /// Place `joint`'s child if its parent is placed: a fixed joint's
    /// child lumped into the parent body (a frame on it), a moving joint's
    /// its own body. False while the parent is not placed yet.
    fn place(
        &mut self,
        robot: &urdf_rs::Robot,
        link_index: &HashMap<&str, usize>,
        joint: &urdf_rs::Joint,
    ) -> Result<bool, ModelError> {
        let p = link_index[joint.parent.link.as_str()];
        let Some((pbody, plink_in_body)) = self.placed[p] else { return Ok(false) };
        let c = link_index[joint.child.link.as_str()];
        let link = &robot.links[c];
        let origin = plink_in_body.compose(&pose_of(&joint.origin));
        let inertia = link_inertia(link)?;
        if joint.joint_type == urdf_rs::JointType::Fixed {
            let lumped = self.bodies[pbody].inertia.add_attached(&inertia, &origin);
            if !is_massless(link) && !(inertia.mass > 0.0) {
                return Err(ModelError::NonPositiveMass { link: link.name.clone(), mass: inertia.mass });
            }
            self.bodies[pbody].inertia = lumped;
            self.bodies[pbody].inertia6 = lumped.matrix();
            self.frames.push(Frame { name: link.name.clone(), body: pbody, placement: origin });
            self.placed[c] = Some((pbody, origin));
            return Ok(true);
        }
        let a = Vector3::from(joint.axis.xyz.0);
        let n = a.norm();
        if !(n > 1e-12) || !n.is_finite() {
            return Err(ModelError::BadAxis { joint: joint.name.clone() });
        }
        check_moving(link, &inertia)?;
        self.bodies.push(Body {
            name: link.name.clone(),
            joint_name: joint.name.clone(),
            parent: Some(pbody),
            placement: origin,
            axis: a / n,
            inertia,
            inertia6: inertia.matrix(),
        });
        self.placed[c] = Some((self.bodies.len() - 1, Pose::identity()));
        Ok(true)
    }

    /// Every link reached (else a loop), and the lumped sums physical.
    fn finish(self, robot: &urdf_rs::Robot) -> Result<Model, ModelError> {
        let unreached: Vec<String> =
            (0..robot.links.len()).filter(|&l| self.placed[l].is_none()).map(|l| robot.links[l].name.clone()).collect();
        if !unreached.is_empty() {
            return Err(ModelError::Loop { links: unreached });
        }
        // Lumped links change a body's inertia: re-check the sums.
        for b in &self.bodies {
            check_inertia(&b.inertia.inertia_com)
                .map_err(|why| ModelError::NonPhysicalInertia { link: b.name.clone(), why })?;
        }
        let total_mass = self.bodies.iter().map(|b| b.inertia.mass).sum();
        Ok(Model { name: robot.name.clone(), bodies: self.bodies, frames: self.frames, total_mass })
    }
}

impl Model {
    /// Load a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| ModelError::Io { path: path.display().to_string(), source })?;
        Self::from_urdf_str(&text)
    }

    /// Load a URDF document.
    pub fn from_urdf_str(text: &str) -> Result<Model, ModelError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| match duplicate_inertial(text) {
            Some((link, count)) => ModelError::DuplicateInertial { link, count },
            None => ModelError::Parse(e.to_string()),
        })?;
        Self::from_urdf(&robot)
    }

    /// Build from a parsed URDF: the tree checked (one root, one parent a
    /// link, supported joints, finite origins), then the links placed
    /// from the root, fixed joints lumped into their parent body.
    pub fn from_urdf(robot: &urdf_rs::Robot) -> Result<Model, ModelError> {
        if robot.links.is_empty() {
            return Err(ModelError::Empty);
        }
        let link_index: HashMap<&str, usize> =
            robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
        let root = root_link(robot, &link_index)?;
        check_joints(robot)?;
        let mut tree = Placement::at_root(robot, root)?;
        // Joints in file order whose parent is already placed; repeat until
        // no progress. Keeps the file's joint order as the coordinate order
        // for any file whose joints are listed parent-first.
        let mut done = vec![false; robot.joints.len()];
        loop {
            let mut progress = false;
            for (j, joint) in robot.joints.iter().enumerate() {
                if !done[j] && tree.place(robot, &link_index, joint)? {
                    done[j] = true;
                    progress = true;
                }
            }
            if !progress {
                break;
            }
        }
        tree.finish(robot)
    }

    /// The reference robot `sffr14` (docs/design/reference.md §2), compiled in from
    /// `robots/sffr14.urdf`.
    pub fn sffr14() -> Model {
        Self::from_urdf_str(SFFR14_URDF).expect("the bundled sffr14.urdf is valid (checked by tests)")
    }
}

/// The bundled reference robot description.
pub const SFFR14_URDF: &str = include_str!("../../robots/sffr14.urdf");
