//! Reading a URDF: parse with urdf-rs, then check everything the physics and kinematics rely
//! on, so a broken file is reported by name instead of panicking deep inside a loader.
//!
//! rapier3d-urdf indexes links by name without checking they exist, and skips meshes it cannot
//! load with only a log line; both are caught here first. Mesh filenames are resolved
//! (relative to the URDF, `package://` against a search path, `file://`) and rewritten to
//! absolute paths, because rapier3d-urdf only joins them to one directory.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_urdf::urdf_rs;

use super::model::{Joint, JointKind, JointLimits, Link, Mimic, Pose, RobotModel};
use super::{RobotError, UrdfProblem, ValueProblem};
pub use meshes::Visuals;
use meshes::resolve_meshes;

mod limits;
mod meshes;
pub use limits::{MAX_LINKS, MAX_MESH_BYTES, MAX_URDF_BYTES, MAX_XML_DEPTH, XmlLimitError};

/// Where `package://NAME/...` mesh URIs are looked up.
#[derive(Clone, Debug, Default)]
pub struct PackagePaths {
    /// Explicit `NAME → directory` entries (from a robot config).
    pub packages: HashMap<String, PathBuf>,
    /// Directories that contain package folders, like ROS_PACKAGE_PATH.
    pub roots: Vec<PathBuf>,
}

impl PackagePaths {
    /// Adds the directories of `GLOVETWIN_PACKAGE_PATH` (or `ROS_PACKAGE_PATH`), `:`-separated.
    pub fn with_env(mut self) -> Self {
        for var in ["GLOVETWIN_PACKAGE_PATH", "ROS_PACKAGE_PATH"] {
            if let Some(value) = std::env::var_os(var) {
                self.roots.extend(std::env::split_paths(&value));
            }
        }
        self
    }
}

/// A validated URDF: the kinematic model and the urdf-rs description (mesh paths absolute),
/// from which the physics stage builds its bodies.
#[derive(Clone, Debug)]
pub struct Urdf {
    /// Where it came from (a path, or a name for an embedded URDF), for messages.
    pub origin: String,
    /// The URDF text as read (recordings attach it).
    pub source: String,
    /// The validated kinematic tree (f64), for forward and inverse kinematics.
    pub model: RobotModel,
    /// The urdf-rs description with mesh filenames rewritten to absolute paths; the physics
    /// builds its bodies from it.
    pub description: urdf_rs::Robot,
    /// What was left out on the way (visuals whose mesh is missing, where they may be).
    pub warnings: Vec<String>,
    /// The folder the mesh paths point into when the meshes were extracted from a recording:
    /// kept alive as long as this URDF, since the physics and the renderer read them by path.
    pub extracted_meshes: Option<std::sync::Arc<tempfile::TempDir>>,
}

impl Urdf {
    /// A visual's colour (RGBA, sRGB): its own material's, or the robot-level material it
    /// names; `None` when the URDF gives none.
    pub fn visual_color(&self, visual: &urdf_rs::Visual) -> Option<[f64; 4]> {
        let m = visual.material.as_ref()?;
        m.color.as_ref().map(|c| c.rgba.0).or_else(|| {
            self.description
                .materials
                .iter()
                .find(|n| n.name == m.name)
                .and_then(|n| n.color.as_ref().map(|c| c.rgba.0))
        })
    }

    /// Reads and validates a URDF file; meshes resolve relative to its directory, and every
    /// one must be found.
    pub fn from_file(path: &Path, packages: &PackagePaths) -> Result<Self, RobotError> {
        Self::from_file_with(path, packages, Visuals::Required)
    }

    /// [`Urdf::from_file`], with missing visual meshes allowed or not.
    pub fn from_file_with(
        path: &Path,
        packages: &PackagePaths,
        visuals: Visuals,
    ) -> Result<Self, RobotError> {
        let xml = Self::read_text(path)?;
        let base_dir = path.parent().unwrap_or(Path::new("."));
        Self::from_str_with(
            &xml,
            &path.display().to_string(),
            base_dir,
            packages,
            visuals,
        )
    }

    /// A URDF file's text, held to [`limits::MAX_URDF_BYTES`].
    pub fn read_text(path: &Path) -> Result<String, RobotError> {
        let io = |source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > limits::MAX_URDF_BYTES {
            return Err(RobotError::Urdf {
                origin: path.display().to_string(),
                problem: UrdfProblem::TooBig {
                    size,
                    limit: limits::MAX_URDF_BYTES,
                },
            });
        }
        std::fs::read_to_string(path).map_err(io)
    }

    /// Parses and validates URDF text. `origin` names it in messages; relative mesh paths
    /// resolve against `base_dir`, and every mesh must be found.
    pub fn from_str(
        xml: &str,
        origin: &str,
        base_dir: &Path,
        packages: &PackagePaths,
    ) -> Result<Self, RobotError> {
        Self::from_str_with(xml, origin, base_dir, packages, Visuals::Required)
    }

    /// [`Urdf::from_str`], with missing visual meshes allowed or not.
    pub fn from_str_with(
        xml: &str,
        origin: &str,
        base_dir: &Path,
        packages: &PackagePaths,
        visuals: Visuals,
    ) -> Result<Self, RobotError> {
        limits::precheck_xml(xml, origin)?;
        let mut description = urdf_rs::read_from_string(xml).map_err(|e| RobotError::Urdf {
            origin: origin.to_string(),
            problem: UrdfProblem::Parse(e),
        })?;
        let model = build_model(&description, origin)?;
        let warnings = resolve_meshes(&mut description, origin, base_dir, packages, visuals)?;
        Ok(Self {
            origin: origin.to_string(),
            source: xml.to_string(),
            model,
            description,
            warnings,
            extracted_meshes: None,
        })
    }
}

fn pose_from_urdf(pose: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    // URDF rpy are fixed-axis angles: R = Rz(yaw) * Ry(pitch) * Rx(roll), which is exactly
    // nalgebra's `from_euler_angles(roll, pitch, yaw)`.
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn finite(&self, element: &str, field: &'static str, values: &[f64]) -> Result<(), RobotError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(&value) => Err(RobotError::NonFinite {
                origin: self.origin.to_string(),
                element: element.to_string(),
                field,
                value,
            }),
            None => Ok(()),
        }
    }

    fn pose(&self, element: &str, pose: &urdf_rs::Pose) -> Result<(), RobotError> {
        self.finite(element, "origin xyz", &pose.xyz.0)?;
        self.finite(element, "origin rpy", &pose.rpy.0)
    }

    fn geometry(&self, element: &str, geometry: &urdf_rs::Geometry) -> Result<(), RobotError> {
        let dims: Vec<f64> = match geometry {
            urdf_rs::Geometry::Box { size } => size.0.to_vec(),
            urdf_rs::Geometry::Cylinder { radius, length }
            | urdf_rs::Geometry::Capsule { radius, length } => vec![*radius, *length],
            urdf_rs::Geometry::Sphere { radius } => vec![*radius],
            urdf_rs::Geometry::Mesh { scale, .. } => {
                scale.map(|s| s.0.to_vec()).unwrap_or_default()
            }
        };
        self.finite(element, "geometry size", &dims)?;
        if dims.iter().any(|&d| d < 0.0) {
            return Err(self.bad(element, ValueProblem::NegativeSize));
        }
        Ok(())
    }

    fn bad(&self, element: &str, problem: ValueProblem) -> RobotError {
        RobotError::BadValue {
            origin: self.origin.to_string(),
            element: element.to_string(),
            problem,
        }
    }
}

/// The kinematic model of a parsed URDF, checking links, joints, mimics and the tree's shape.
fn build_model(robot: &urdf_rs::Robot, origin: &str) -> Result<RobotModel, RobotError> {
    let check = Checker { origin };
    let link_ids = index_links(robot, &check)?;
    let mut links = new_links(robot);
    let (joint_ids, mut joints) = build_joints(robot, &check, &link_ids, &mut links)?;
    resolve_mimics(robot, &check, &joint_ids, &mut joints)?;
    let root = single_root(&links, origin)?;
    check_reachable(&links, &joints, root, origin)?;
    let dofs = assign_dofs(&mut joints);
    Ok(RobotModel {
        name: robot.name.clone(),
        links,
        joints,
        root,
        dofs,
    })
}

/// Link name → index (for the joints' lookups); rejects duplicates, bad values and no links.
fn index_links<'r>(
    robot: &'r urdf_rs::Robot,
    check: &Checker,
) -> Result<HashMap<&'r str, usize>, RobotError> {
    let origin = check.origin;
    let mut link_ids: HashMap<&str, usize> = HashMap::new();
    for (i, link) in robot.links.iter().enumerate() {
        if link_ids.insert(link.name.as_str(), i).is_some() {
            return Err(RobotError::Duplicate {
                origin: origin.to_string(),
                what: "link",
                name: link.name.clone(),
            });
        }
        check_link(check, link)?;
    }
    if robot.links.is_empty() {
        return Err(RobotError::Urdf {
            origin: origin.to_string(),
            problem: UrdfProblem::NoLinks,
        });
    }
    Ok(link_ids)
}

/// Checks a link's inertial, visual and collision values: finite, no negative mass or size.
fn check_link(check: &Checker, link: &urdf_rs::Link) -> Result<(), RobotError> {
    let element = format!("link '{}'", link.name);
    let inertial = &link.inertial;
    check.pose(&format!("{element} <inertial>"), &inertial.origin)?;
    check.finite(&element, "mass", &[inertial.mass.value])?;
    let i = &inertial.inertia;
    check.finite(
        &element,
        "inertia",
        &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    )?;
    if inertial.mass.value < 0.0 {
        return Err(check.bad(
            &element,
            ValueProblem::NegativeMass {
                mass: inertial.mass.value,
            },
        ));
    }
    // A negative principal moment made the world blow up ("world UNSTABLE") a few ticks in.
    if let Some((axis, v)) = [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)]
        .into_iter()
        .find(|&(_, v)| v < 0.0)
    {
        return Err(check.bad(&element, ValueProblem::NegativeInertia { axis, value: v }));
    }
    for v in &link.visual {
        check.pose(&format!("{element} <visual>"), &v.origin)?;
        check.geometry(&format!("{element} <visual>"), &v.geometry)?;
    }
    for c in &link.collision {
        check.pose(&format!("{element} <collision>"), &c.origin)?;
        check.geometry(&format!("{element} <collision>"), &c.geometry)?;
    }
    Ok(())
}

/// The model's links in URDF order, unconnected: `build_joints` fills in parents and children.
fn new_links(robot: &urdf_rs::Robot) -> Vec<Link> {
    robot
        .links
        .iter()
        .map(|l| Link {
            name: l.name.clone(),
            parent_joint: None,
            child_joints: Vec::new(),
            is_frame: l.visual.is_empty() && l.collision.is_empty() && l.inertial.mass.value == 0.0,
        })
        .collect()
}

/// Joint name → index and the checked joints (no mimic or dof yet), connected into `links`.
fn build_joints<'r>(
    robot: &'r urdf_rs::Robot,
    check: &Checker,
    link_ids: &HashMap<&str, usize>,
    links: &mut [Link],
) -> Result<(HashMap<&'r str, usize>, Vec<Joint>), RobotError> {
    let mut joint_ids: HashMap<&str, usize> = HashMap::new();
    let mut joints = Vec::with_capacity(robot.joints.len());
    for (index, j) in robot.joints.iter().enumerate() {
        if joint_ids.insert(j.name.as_str(), index).is_some() {
            return Err(RobotError::Duplicate {
                origin: check.origin.to_string(),
                what: "joint",
                name: j.name.clone(),
            });
        }
        let element = format!("joint '{}'", j.name);
        let kind = joint_kind(j, check.origin)?;
        let (parent_link, child_link) = connect_joint(robot, index, check.origin, link_ids, links)?;

        check.pose(&element, &j.origin)?;
        check.finite(&element, "axis", &j.axis.xyz.0)?;
        let limits = joint_limits(check, &element, j, kind)?;
        let axis = joint_axis(check, &element, j, kind)?;
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent_link,
            child_link,
            parent_from_joint: pose_from_urdf(&j.origin),
            axis,
            limits,
            mimic: None,
            dof: None,
        });
    }
    Ok((joint_ids, joints))
}

/// The model's kind of a URDF joint; floating, planar and spherical are unsupported.
fn joint_kind(j: &urdf_rs::Joint, origin: &str) -> Result<JointKind, RobotError> {
    Ok(match &j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        other => {
            return Err(RobotError::UnsupportedJointType {
                origin: origin.to_string(),
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    })
}

/// Records joint `index` in its parent and child links; a link may have only one parent.
fn connect_joint(
    robot: &urdf_rs::Robot,
    index: usize,
    origin: &str,
    link_ids: &HashMap<&str, usize>,
    links: &mut [Link],
) -> Result<(usize, usize), RobotError> {
    let j = &robot.joints[index];
    let find = |role: &'static str, name: &str| {
        link_ids
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::MissingLink {
                origin: origin.to_string(),
                joint: j.name.clone(),
                role,
                link: name.to_string(),
            })
    };
    let parent_link = find("parent", &j.parent.link)?;
    let child_link = find("child", &j.child.link)?;
    if let Some(previous) = links[child_link].parent_joint {
        return Err(RobotError::MultipleParents {
            origin: origin.to_string(),
            link: j.child.link.clone(),
            first: robot.joints[previous].name.clone(),
            second: j.name.clone(),
        });
    }
    links[child_link].parent_joint = Some(index);
    links[parent_link].child_joints.push(index);
    Ok((parent_link, child_link))
}

/// A joint's checked limits (finite, ordered, non-negative); continuous joints get ±∞.
fn joint_limits(
    check: &Checker,
    element: &str,
    j: &urdf_rs::Joint,
    kind: JointKind,
) -> Result<JointLimits, RobotError> {
    let limit = &j.limit;
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => {
            check.finite(element, "limit lower/upper", &[limit.lower, limit.upper])?;
            (limit.lower, limit.upper)
        }
    };
    check.finite(
        element,
        "limit effort/velocity",
        &[limit.effort, limit.velocity],
    )?;
    if kind.is_movable() && lower > upper {
        return Err(check.bad(element, ValueProblem::LimitOrder { lower, upper }));
    }
    if limit.effort < 0.0 || limit.velocity < 0.0 {
        return Err(check.bad(element, ValueProblem::NegativeLimit));
    }
    Ok(JointLimits {
        lower,
        upper,
        effort: limit.effort,
        velocity: limit.velocity,
    })
}

/// A joint's unit axis; zero is an error when movable, and x when fixed (where it is unused).
fn joint_axis(
    check: &Checker,
    element: &str,
    j: &urdf_rs::Joint,
    kind: JointKind,
) -> Result<Unit<Vector3<f64>>, RobotError> {
    let axis = Vector3::from(j.axis.xyz.0);
    let axis = match Unit::try_new(axis, 1e-9) {
        Some(axis) => axis,
        None if !kind.is_movable() => Vector3::x_axis(),
        None => return Err(check.bad(element, ValueProblem::ZeroAxis)),
    };
    Ok(axis)
}

/// Sets each `<mimic>` joint's leader: an existing, other, movable joint that mimics none.
fn resolve_mimics(
    robot: &urdf_rs::Robot,
    check: &Checker,
    joint_ids: &HashMap<&str, usize>,
    joints: &mut [Joint],
) -> Result<(), RobotError> {
    for (index, j) in robot.joints.iter().enumerate() {
        let Some(m) = &j.mimic else { continue };
        let bad = |problem| RobotError::BadMimic {
            origin: check.origin.to_string(),
            joint: j.name.clone(),
            leader: m.joint.clone(),
            problem,
        };
        let leader = *joint_ids
            .get(m.joint.as_str())
            .ok_or_else(|| bad("does not exist"))?;
        if leader == index {
            return Err(bad("is itself"));
        }
        if !joints[leader].kind.is_movable() {
            return Err(bad("is a fixed joint"));
        }
        if robot.joints[leader].mimic.is_some() {
            return Err(bad("mimics another joint itself"));
        }
        let multiplier = m.multiplier.unwrap_or(1.0);
        let offset = m.offset.unwrap_or(0.0);
        check.finite(
            &format!("joint '{}' <mimic>", j.name),
            "multiplier/offset",
            &[multiplier, offset],
        )?;
        joints[index].mimic = Some(Mimic {
            leader,
            multiplier,
            offset,
        });
    }
    Ok(())
}

/// The one link without a parent joint: none means a cycle, several a forest (both errors).
fn single_root(links: &[Link], origin: &str) -> Result<usize, RobotError> {
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| links[l].parent_joint.is_none())
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => {
            return Err(RobotError::Cycle {
                origin: origin.to_string(),
                link: links[0].name.clone(),
            });
        }
        many => {
            return Err(RobotError::Roots {
                origin: origin.to_string(),
                count: many.len(),
                names: many
                    .iter()
                    .map(|&l| links[l].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    };
    Ok(root)
}

/// Rejects a cycle: a link the root cannot reach.
fn check_reachable(
    links: &[Link],
    joints: &[Joint],
    root: usize,
    origin: &str,
) -> Result<(), RobotError> {
    // Every link has at most one parent and there is one root, so any link the root cannot
    // reach sits on a cycle.
    let mut reached = vec![false; links.len()];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        reached[l] = true;
        stack.extend(links[l].child_joints.iter().map(|&j| joints[j].child_link));
    }
    if let Some(l) = reached.iter().position(|r| !r) {
        return Err(RobotError::Cycle {
            origin: origin.to_string(),
            link: links[l].name.clone(),
        });
    }
    Ok(())
}

/// Numbers the independent joints (movable, not mimic) in URDF order: the robot's dof vector.
fn assign_dofs(joints: &mut [Joint]) -> Vec<usize> {
    let mut dofs = Vec::new();
    for (index, joint) in joints.iter_mut().enumerate() {
        if joint.kind.is_movable() && joint.mimic.is_none() {
            joint.dof = Some(dofs.len());
            dofs.push(index);
        }
    }
    dofs
}
