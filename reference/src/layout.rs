//! The controlled outputs q̂ of a mission resolved against a robot
//! (docs/design/robot.md §3): which rows of the output vector each entry
//! of `robot.outputs.<scenario>` fills, with joints as coordinate indices
//! and end-effectors as indices into `robot.end_effectors`.
//!
//! Built once, when the mission is loaded; the loop only iterates it.

use dynamics::Model;
use msgs::config::{LaunchConfig, OutputName, Scenario};
use msgs::messages::RobotId;
use std::ops::Range;

/// What one entry of the output list is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Kind {
    /// C0, inertial (3 rows).
    BasePosition,
    /// The ZYX Euler angles δ0 (3 rows, wrapped in errors).
    BaseAttitude,
    /// C0 − target centre, inertial (3 rows).
    BaseTargetOffset,
    /// An arm's joint angles before release, then its end-effector's
    /// position (inertial) and, with `pose`, its link's ZYX Euler angles
    /// (inertial, wrapped in errors); as many joints as rows.
    Arm { joints: Vec<usize>, end_effector: usize, pose: bool },
    /// One joint angle (1 row).
    Joint(usize),
}

/// One output entry and the first row it fills.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    pub row: usize,
    pub kind: Kind,
    /// As the mission file names it (`arm.0`, `joint.j8_dish_elevation`).
    pub name: String,
}

impl Entry {
    /// The rows this entry fills.
    pub fn rows(&self) -> Range<usize> {
        let n = match &self.kind {
            Kind::Joint(_) => 1,
            Kind::Arm { joints, .. } => joints.len(),
            _ => 3,
        };
        self.row..self.row + n
    }
}

/// The antenna's two pointing joints: azimuth (the dish's parent joint)
/// and elevation (the dish's own), each with its output row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Antenna {
    /// `[(row, joint); 2]`: azimuth, then elevation.
    pub joints: [(usize, usize); 2],
}

/// The resolved output list of one scenario.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    pub entries: Vec<Entry>,
    /// Rows of the base Euler angles, if they are outputs.
    pub attitude: Option<Range<usize>>,
    /// Rows of C0 − target, if they are outputs.
    pub target_offset: Option<Range<usize>>,
    /// The antenna, pointed in capture.
    pub antenna: Option<Antenna>,
    /// The rows that change meaning at release (the arms'), ascending.
    pub arm_rows: Vec<usize>,
    /// The rows of end-effector attitudes after release (`pose` arms').
    pub ee_attitude_rows: Vec<usize>,
    /// Outputs in all: the robot's degrees of freedom.
    pub dof: usize,
    /// The mission-file key of the list (`robot.outputs.capture`).
    pub key: &'static str,
    /// The robot and this layout, as every message's header names them.
    pub robot: RobotId,
    pub scenario: Scenario,
}

/// How the ground names and draws the outputs: per row a short label and
/// its unit, and the panels of the desired-trajectory figure.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputLabels {
    /// Per row: `roll`, `C0 x`, `EE1 y`, `ant az`, `θ7`.
    pub names: Vec<String>,
    /// Per row: `rad` or `m`.
    pub units: Vec<String>,
    /// Rows and title of each panel: `(6, 12, "end-effector positions (m)")`.
    pub panels: Vec<(usize, usize, String)>,
    /// Capture: per end-effector (in `robot.end_effectors` order) the first
    /// of the three rows of its position after release; empty for sine.
    #[serde(default)]
    pub end_effector_rows: Vec<usize>,
}

impl OutputLabels {
    /// The labels a [`MissionInfo`](msgs::MissionInfo) carries.
    pub fn from_info(info: &msgs::MissionInfo) -> Self {
        use msgs::mission_info::text_of;
        Self {
            names: info.outputs.iter().map(|o| text_of(&o.name)).collect(),
            units: info.outputs.iter().map(|o| text_of(&o.unit)).collect(),
            panels: info.panels.iter().map(|p| (p.first as usize, p.end as usize, text_of(&p.title))).collect(),
            end_effector_rows: info.end_effector_rows.iter().map(|&r| r as usize).collect(),
        }
    }

    /// These labels into `info` (names and titles cut to their fields'
    /// bytes; panels past [`PANELS_MAX`](msgs::mission_info::PANELS_MAX) left out).
    pub fn write_into(&self, info: &mut msgs::MissionInfo) {
        use msgs::mission_info::{fixed_text, OutputLabel, Panel, PANELS_MAX};
        let labels: Vec<OutputLabel> = (self.names.iter().zip(&self.units))
            .map(|(n, u)| OutputLabel { name: fixed_text(n), unit: fixed_text(u) })
            .collect();
        let panels: Vec<Panel> = (self.panels.iter().take(PANELS_MAX))
            .map(|(a, b, t)| Panel { first: *a as u16, end: *b as u16, title: fixed_text(t) })
            .collect();
        let rows: Vec<u16> = self.end_effector_rows.iter().map(|&r| r as u16).collect();
        info.outputs = msgs::Bounded::from_slice(&labels).unwrap_or_default();
        info.panels = msgs::Bounded::from_slice(&panels).unwrap_or_default();
        info.end_effector_rows = msgs::Bounded::from_slice(&rows).unwrap_or_default();
    }
}

/// An output list that does not fit the robot: the key and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct LayoutError {
    pub key: String,
    pub message: String,
}

fn bad(key: &str, message: String) -> LayoutError {
    LayoutError { key: key.to_string(), message }
}

impl Layout {
    /// The output list of `cfg`'s scenario resolved against `model`.
    pub fn new(cfg: &LaunchConfig, model: &Model) -> Result<Self, LayoutError> {
        let (key, list) = match cfg.mission.scenario {
            Scenario::Sine => ("robot.outputs.sine", &cfg.robot.outputs.sine),
            Scenario::Capture => ("robot.outputs.capture", &cfg.robot.outputs.capture),
        };
        let joint = |name: &str, key: &str| {
            model
                .joint_names()
                .position(|j| j == name)
                .ok_or_else(|| bad(key, format!("no joint '{name}' in the robot")))
        };
        let mut entries = Vec::with_capacity(list.len());
        let mut row = 0;
        for o in list {
            let kind = match o {
                OutputName::BasePosition => Kind::BasePosition,
                OutputName::BaseAttitude => Kind::BaseAttitude,
                OutputName::BaseTargetOffset => Kind::BaseTargetOffset,
                OutputName::Joint(name) => Kind::Joint(joint(name, key)?),
                OutputName::Arm(k) => {
                    let arm = cfg.robot.arms.get(*k).ok_or_else(|| bad(key, format!("{o}: no such arm")))?;
                    let akey = format!("robot.arms[{k}]");
                    let joints = arm.joints.iter().map(|j| joint(j, &akey)).collect::<Result<_, _>>()?;
                    Kind::Arm { joints, end_effector: arm.end_effector, pose: arm.pose }
                }
            };
            let entry = Entry { row, kind, name: o.to_string() };
            row = entry.rows().end;
            entries.push(entry);
        }
        let layout = Self::from_entries(entries, model.nv(), key, cfg.mission.scenario);
        layout.check(key, model)?;
        let antenna = layout.antenna_of(cfg, model)?;
        let dims =
            msgs::Dims::new(model.n_joints(), cfg.robot.end_effectors.len()).map_err(|m| bad("robot.urdf", m))?;
        Ok(Self { antenna, robot: robot_id(cfg, model, list, dims), ..layout })
    }

    fn from_entries(entries: Vec<Entry>, dof: usize, key: &'static str, scenario: Scenario) -> Self {
        let rows_of = |want: Kind| entries.iter().find(|e| e.kind == want).map(Entry::rows);
        let attitude = rows_of(Kind::BaseAttitude);
        let target_offset = rows_of(Kind::BaseTargetOffset);
        let arm_rows = entries.iter().filter(|e| matches!(e.kind, Kind::Arm { .. })).flat_map(Entry::rows).collect();
        let posed = entries.iter().filter(|e| matches!(e.kind, Kind::Arm { pose: true, .. }));
        let ee_attitude_rows = posed.flat_map(|e| e.row + 3..e.row + 6).collect();
        Self {
            entries,
            attitude,
            target_offset,
            antenna: None,
            arm_rows,
            ee_attitude_rows,
            dof,
            key,
            robot: RobotId::default(),
            scenario,
        }
    }

    /// Square, and every joint at most once.
    fn check(&self, key: &str, model: &Model) -> Result<(), LayoutError> {
        let rows = self.entries.last().map_or(0, |e| e.rows().end);
        if rows != self.dof {
            return Err(bad(key, format!("{rows} outputs for a {}-DOF robot ({})", self.dof, model.name)));
        }
        let mut seen = vec![false; model.n_joints()];
        for j in self.entries.iter().flat_map(|e| e.joints()) {
            if std::mem::replace(&mut seen[j], true) {
                let name = model.joint_names().nth(j).unwrap_or_default();
                return Err(bad(key, format!("joint '{name}' is an output twice")));
            }
        }
        Ok(())
    }

    /// The dish's joint and its parent's, which must both be `joint.NAME`
    /// outputs (the capture points them; `robot.antenna_link` empty: no
    /// antenna).
    fn antenna_of(&self, cfg: &LaunchConfig, model: &Model) -> Result<Option<Antenna>, LayoutError> {
        let link = &cfg.robot.antenna_link;
        if link.is_empty() {
            return Ok(None);
        }
        let key = "robot.antenna_link";
        let dish = model.body_id(link).ok_or_else(|| bad(key, format!("no link '{link}' in the robot")))?;
        let parent = model.bodies[dish].parent.filter(|&p| p > 0);
        let (Some(parent), true) = (parent, dish > 0) else {
            return Err(bad(key, format!("'{link}' needs two joints from the base to point it")));
        };
        let row_of = |joint: usize| {
            self.entries.iter().find(|e| e.kind == Kind::Joint(joint)).map(|e| e.row).ok_or_else(|| {
                let name = &model.bodies[joint + 1].joint_name;
                bad(key, format!("'{link}' is pointed by joint '{name}', which {} does not list", self.key))
            })
        };
        let (az, el) = (parent - 1, dish - 1);
        Ok(Some(Antenna { joints: [(row_of(az)?, az), (row_of(el)?, el)] }))
    }

    /// The arms with `pose`: each one's end-effector and the first row of
    /// its attitude, in output-list order.
    pub fn posed_arms(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.entries.iter().filter_map(|e| match e.kind {
            Kind::Arm { end_effector, pose: true, .. } => Some((end_effector, e.row + 3)),
            _ => None,
        })
    }

    /// The rows whose errors are wrapped into (−π, π]: the base's Euler
    /// angles, then the end-effectors' (after release).
    pub fn angle_rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.attitude.clone().unwrap_or_default().chain(self.ee_attitude_rows.iter().copied())
    }

    /// The name of output `row`: `base.attitude[2]`, `joint.j7_mast_azimuth`.
    pub fn row_name(&self, row: usize) -> String {
        match self.entries.iter().find(|e| e.rows().contains(&row)) {
            Some(e) if e.rows().len() == 1 => e.name.clone(),
            Some(e) => format!("{}[{}]", e.name, row - e.row),
            None => format!("output {row}"),
        }
    }

    /// Each row's label and unit, and the figure's panels: consecutive
    /// entries of one kind share a panel, and when there are fewer than
    /// four the joints' panel is split in two (a 2 × 2 figure).
    pub fn labels(&self) -> OutputLabels {
        let capture = self.scenario == Scenario::Capture;
        let (mut names, mut units, mut panels) = (Vec::new(), Vec::new(), Vec::<(usize, usize, String)>::new());
        let mut ee_rows = Vec::new();
        for e in &self.entries {
            if let (Kind::Arm { end_effector, .. }, true) = (&e.kind, capture) {
                ee_rows.push((*end_effector, e.row));
            }
            let mut row = e.row;
            for (rows, unit, panel) in self.entry_labels(e, capture) {
                let end = row + rows.len();
                match panels.last_mut() {
                    Some(last) if last.2 == panel => last.1 = end,
                    _ => panels.push((row, end, panel.to_string())),
                }
                units.extend(rows.iter().map(|_| unit.to_string()));
                names.extend(rows);
                row = end;
            }
        }
        let splittable = |p: &(usize, usize, String)| p.2 == "joints" && p.1 - p.0 >= 2;
        if let Some(i) = panels.iter().position(splittable).filter(|_| panels.len() < 4) {
            let (a, b) = (panels[i].0, panels[i].1);
            let mid = a + (b - a).div_ceil(2);
            panels.splice(i..=i, [(a, mid, String::new()), (mid, b, String::new())]);
        }
        for p in panels.iter_mut().filter(|p| p.2.is_empty() || p.2 == "joints") {
            let first = names[p.0].trim_start_matches('θ');
            let last = names[p.1 - 1].trim_start_matches('θ');
            p.2 = format!("joints {first}-{last} (rad)");
        }
        ee_rows.sort();
        OutputLabels { names, units, panels, end_effector_rows: ee_rows.into_iter().map(|(_, row)| row).collect() }
    }

    /// One entry's row labels, unit and panel title: one part, two for a
    /// `pose` arm in capture (its position, then its attitude).
    fn entry_labels(&self, e: &Entry, capture: bool) -> Vec<(Vec<String>, &'static str, &'static str)> {
        let xyz = |p: &str| ["x", "y", "z"].map(|a| format!("{p} {a}")).to_vec();
        let rpy = |p: &str| ["roll", "pitch", "yaw"].map(|a| format!("{p} {a}")).to_vec();
        let theta = |js: &[usize]| js.iter().map(|j| format!("θ{}", j + 1)).collect::<Vec<_>>();
        let mut parts = vec![match &e.kind {
            Kind::BasePosition => (xyz("C0"), "m", "base position (m)"),
            Kind::BaseAttitude => (vec!["roll".into(), "pitch".into(), "yaw".into()], "rad", "base attitude (rad)"),
            Kind::BaseTargetOffset => (xyz("C0"), "m", "C0 relative to target (m)"),
            Kind::Arm { end_effector, .. } if capture => {
                (xyz(&format!("EE{}", end_effector + 1)), "m", "end-effector positions (m)")
            }
            Kind::Arm { joints, .. } => (theta(joints), "rad", "joints"),
            &Kind::Joint(j) if capture && self.is_antenna(j) => {
                let az = self.antenna.is_some_and(|a| a.joints[0].1 == j);
                (vec![if az { "ant az" } else { "ant el" }.into()], "rad", "antenna angles (rad)")
            }
            &Kind::Joint(j) => (theta(&[j]), "rad", "joints"),
        }];
        if let (&Kind::Arm { end_effector, pose: true, .. }, true) = (&e.kind, capture) {
            parts.push((rpy(&format!("EE{}", end_effector + 1)), "rad", "end-effector attitudes (rad)"));
        }
        parts
    }

    /// The configuration coordinate of output `row` (an index of `q_p`),
    /// for outputs that are one: the base position and attitude, joints
    /// (an arm's before release). `None` for the target-relative ones.
    pub fn coordinate(&self, row: usize) -> Option<usize> {
        let e = self.entries.iter().find(|e| e.rows().contains(&row))?;
        let i = row - e.row;
        match &e.kind {
            Kind::BasePosition => Some(i),
            Kind::BaseAttitude => Some(3 + i),
            Kind::BaseTargetOffset => None,
            Kind::Arm { joints, .. } => Some(6 + joints[i]),
            Kind::Joint(j) => Some(6 + j),
        }
    }

    /// The default prominent inputs of each output (0-based actuators):
    /// its own actuator group — base forces for the base position and the
    /// target offset, base moments for the attitude, an arm's joints for
    /// the arm, both pointing joints for an antenna joint, else the joint
    /// itself — then `couplings` (`[output, input]`, 1-based) appended.
    /// `prominent` (1-based), when not empty, replaces them all.
    pub fn prominent_inputs(&self, rpem: &msgs::config::Rpem) -> Vec<Vec<usize>> {
        if !rpem.prominent.is_empty() {
            return rpem.prominent.iter().map(|p| p.iter().map(|j| j - 1).collect()).collect();
        }
        let mut p = vec![Vec::new(); self.dof];
        for e in &self.entries {
            let group: Vec<usize> = match &e.kind {
                Kind::BasePosition | Kind::BaseTargetOffset => vec![0, 1, 2],
                Kind::BaseAttitude => vec![3, 4, 5],
                Kind::Arm { joints, .. } => joints.iter().map(|j| 6 + j).collect(),
                &Kind::Joint(j) => match self.antenna {
                    Some(a) if self.is_antenna(j) => a.joints.iter().map(|&(_, j)| 6 + j).collect(),
                    _ => vec![6 + j],
                },
            };
            e.rows().for_each(|r| p[r].clone_from(&group));
        }
        for &[output, input] in &rpem.couplings {
            p[output - 1].push(input - 1);
        }
        p
    }

    /// The robot's sizes (its id's, which `Layout::new` checked).
    pub fn dims(&self) -> msgs::Dims {
        self.robot.dims().expect("Layout::new builds the id from Dims")
    }

    /// Is `joint` one of the antenna's pointing joints?
    pub fn is_antenna(&self, joint: usize) -> bool {
        self.antenna.is_some_and(|a| a.joints.iter().any(|&(_, j)| j == joint))
    }
}

/// The id of `model` flown with `outputs`: its size, and a CRC-32 of its
/// kinematic tree (names, parents, joint placements and axes), the
/// end-effectors, the arms, the antenna and the output list. Inertias are
/// left out: the flight's model differs from the truth's by design.
pub fn robot_id(cfg: &LaunchConfig, model: &Model, outputs: &[OutputName], dims: msgs::Dims) -> RobotId {
    let mut h = crc32fast::Hasher::new();
    let mut text = |s: &str| {
        h.update(&(s.len() as u64).to_le_bytes());
        h.update(s.as_bytes());
    };
    for b in &model.bodies {
        text(&b.name);
        text(&b.joint_name);
        text(&b.parent.map_or("-".into(), |p| p.to_string()));
    }
    for e in &cfg.robot.end_effectors {
        text(&e.link);
    }
    for a in &cfg.robot.arms {
        text(&format!("{}>{}", a.joints.join(","), a.end_effector));
    }
    text(&cfg.robot.antenna_link);
    for o in outputs {
        text(&o.to_string());
    }
    let placements =
        model.bodies.iter().flat_map(|b| b.placement.rot.iter().chain(b.placement.trans.iter()).chain(b.axis.iter()));
    for x in placements.chain(cfg.robot.end_effectors.iter().flat_map(|e| e.point_m.iter())) {
        h.update(&x.to_bits().to_le_bytes());
    }
    RobotId::new(dims, h.finalize())
}

impl Entry {
    /// The joints this entry names (coordinate indices).
    pub fn joints(&self) -> impl Iterator<Item = usize> + '_ {
        let s: &[usize] = match &self.kind {
            Kind::Arm { joints, .. } => joints,
            Kind::Joint(j) => std::slice::from_ref(j),
            _ => &[],
        };
        s.iter().copied()
    }
}
