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

use super::RobotError;
use super::model::{Joint, JointKind, JointLimits, Link, Mimic, Pose, RobotModel};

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

    /// Reads and validates a URDF file; meshes resolve relative to its directory.
    pub fn from_file(path: &Path, packages: &PackagePaths) -> Result<Self, RobotError> {
        let xml = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base_dir = path.parent().unwrap_or(Path::new("."));
        Self::from_str(&xml, &path.display().to_string(), base_dir, packages)
    }

    /// Parses and validates URDF text. `origin` names it in messages; relative mesh paths
    /// resolve against `base_dir`.
    pub fn from_str(
        xml: &str,
        origin: &str,
        base_dir: &Path,
        packages: &PackagePaths,
    ) -> Result<Self, RobotError> {
        precheck_xml(xml, origin)?;
        let mut description = urdf_rs::read_from_string(xml).map_err(|e| RobotError::Urdf {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        let model = build_model(&description, origin)?;
        resolve_meshes(&mut description, origin, base_dir, packages)?;
        Ok(Self {
            origin: origin.to_string(),
            source: xml.to_string(),
            model,
            description,
        })
    }
}

const URDF_JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Well-formedness and joint types, checked on the raw XML so the message can carry a line
/// number and the joint's name (urdf-rs's serde errors name neither).
fn precheck_xml(xml: &str, origin: &str) -> Result<(), RobotError> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| RobotError::Xml {
        origin: origin.to_string(),
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(RobotError::Urdf {
            origin: origin.to_string(),
            message: format!(
                "the root element is <{}>, expected <robot>",
                root.tag_name().name()
            ),
        });
    }
    for joint in root.children().filter(|n| n.has_tag_name("joint")) {
        let name = joint.attribute("name").unwrap_or("<unnamed>");
        let kind = joint.attribute("type").unwrap_or("");
        if !URDF_JOINT_TYPES.contains(&kind) {
            let pos = doc.text_pos_at(joint.range().start);
            return Err(RobotError::UnknownJointType {
                origin: format!("{origin}:{}", pos.row),
                joint: name.to_string(),
                kind: kind.to_string(),
            });
        }
    }
    Ok(())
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
            return Err(self.bad(element, "geometry size is negative".into()));
        }
        Ok(())
    }

    fn bad(&self, element: &str, message: String) -> RobotError {
        RobotError::BadValue {
            origin: self.origin.to_string(),
            element: element.to_string(),
            message,
        }
    }
}

fn build_model(robot: &urdf_rs::Robot, origin: &str) -> Result<RobotModel, RobotError> {
    let check = Checker { origin };
    let mut link_ids: HashMap<&str, usize> = HashMap::new();
    for (i, link) in robot.links.iter().enumerate() {
        if link_ids.insert(link.name.as_str(), i).is_some() {
            return Err(RobotError::Duplicate {
                origin: origin.to_string(),
                what: "link",
                name: link.name.clone(),
            });
        }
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
                format!("mass {} is negative", inertial.mass.value),
            ));
        }
        for v in &link.visual {
            check.pose(&format!("{element} <visual>"), &v.origin)?;
            check.geometry(&format!("{element} <visual>"), &v.geometry)?;
        }
        for c in &link.collision {
            check.pose(&format!("{element} <collision>"), &c.origin)?;
            check.geometry(&format!("{element} <collision>"), &c.geometry)?;
        }
    }
    if robot.links.is_empty() {
        return Err(RobotError::Urdf {
            origin: origin.to_string(),
            message: "the robot has no links".into(),
        });
    }

    let mut links: Vec<Link> = robot
        .links
        .iter()
        .map(|l| Link {
            name: l.name.clone(),
            parent_joint: None,
            child_joints: Vec::new(),
            is_frame: l.visual.is_empty() && l.collision.is_empty() && l.inertial.mass.value == 0.0,
        })
        .collect();
    let mut joint_ids: HashMap<&str, usize> = HashMap::new();
    let mut joints = Vec::with_capacity(robot.joints.len());
    for (index, j) in robot.joints.iter().enumerate() {
        if joint_ids.insert(j.name.as_str(), index).is_some() {
            return Err(RobotError::Duplicate {
                origin: origin.to_string(),
                what: "joint",
                name: j.name.clone(),
            });
        }
        let element = format!("joint '{}'", j.name);
        let kind = match &j.joint_type {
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
        };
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

        check.pose(&element, &j.origin)?;
        check.finite(&element, "axis", &j.axis.xyz.0)?;
        let limit = &j.limit;
        let (lower, upper) = match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => {
                check.finite(&element, "limit lower/upper", &[limit.lower, limit.upper])?;
                (limit.lower, limit.upper)
            }
        };
        check.finite(
            &element,
            "limit effort/velocity",
            &[limit.effort, limit.velocity],
        )?;
        if kind.is_movable() && lower > upper {
            return Err(check.bad(
                &element,
                format!("limit lower {lower} is above upper {upper}"),
            ));
        }
        if limit.effort < 0.0 || limit.velocity < 0.0 {
            return Err(check.bad(&element, "negative effort or velocity limit".into()));
        }
        let axis = Vector3::from(j.axis.xyz.0);
        let axis = match Unit::try_new(axis, 1e-9) {
            Some(axis) => axis,
            None if !kind.is_movable() => Vector3::x_axis(),
            None => return Err(check.bad(&element, "axis is the zero vector".into())),
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent_link,
            child_link,
            parent_from_joint: pose_from_urdf(&j.origin),
            axis,
            limits: JointLimits {
                lower,
                upper,
                effort: limit.effort,
                velocity: limit.velocity,
            },
            mimic: None,
            dof: None,
        });
    }

    for (index, j) in robot.joints.iter().enumerate() {
        let Some(m) = &j.mimic else { continue };
        let bad = |problem| RobotError::BadMimic {
            origin: origin.to_string(),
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

    let mut dofs = Vec::new();
    for (index, joint) in joints.iter_mut().enumerate() {
        if joint.kind.is_movable() && joint.mimic.is_none() {
            joint.dof = Some(dofs.len());
            dofs.push(index);
        }
    }
    Ok(RobotModel {
        name: robot.name.clone(),
        links,
        joints,
        root,
        dofs,
    })
}

/// Candidate paths for a mesh filename, most specific first.
fn mesh_candidates(filename: &str, base_dir: &Path, packages: &PackagePaths) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
        let mut out = Vec::new();
        if let Some(dir) = packages.packages.get(package) {
            out.push(dir.join(relative));
        }
        out.extend(
            packages
                .roots
                .iter()
                .map(|r| r.join(package).join(relative)),
        );
        // A URDF inside its own package (PKG/urdf/robot.urdf) finds PKG by walking up.
        out.extend(
            base_dir
                .ancestors()
                .filter(|a| a.file_name().is_some_and(|n| n == package))
                .map(|a| a.join(relative)),
        );
        out
    } else if let Some(path) = filename.strip_prefix("file://") {
        vec![PathBuf::from(path)]
    } else {
        vec![base_dir.join(filename)]
    }
}

fn resolve_meshes(
    robot: &mut urdf_rs::Robot,
    origin: &str,
    base_dir: &Path,
    packages: &PackagePaths,
) -> Result<(), RobotError> {
    for link in &mut robot.links {
        let geometries = link
            .visual
            .iter_mut()
            .map(|v| &mut v.geometry)
            .chain(link.collision.iter_mut().map(|c| &mut c.geometry));
        for geometry in geometries {
            let urdf_rs::Geometry::Mesh { filename, .. } = geometry else {
                continue;
            };
            let candidates = mesh_candidates(filename, base_dir, packages);
            let Some(found) = candidates.iter().find(|p| p.is_file()) else {
                return Err(RobotError::MissingMesh {
                    origin: origin.to_string(),
                    link: link.name.clone(),
                    filename: filename.clone(),
                    tried: if candidates.is_empty() {
                        "no package path (add one with --package-path or the config's [packages])"
                            .into()
                    } else {
                        candidates
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                });
            };
            let found = std::path::absolute(found).unwrap_or_else(|_| found.clone());
            check_mesh_loads(&found, origin, &link.name)?;
            *filename = found.display().to_string();
        }
    }
    Ok(())
}

/// rapier3d-urdf drops meshes it cannot load without an error; load each once here so a bad
/// mesh is reported instead of silently missing from the world.
fn check_mesh_loads(path: &Path, origin: &str, link: &str) -> Result<(), RobotError> {
    let fail = |message: String| RobotError::MeshLoad {
        origin: origin.to_string(),
        link: link.to_string(),
        path: path.to_path_buf(),
        message,
    };
    let shapes = rapier3d_meshloader::load_from_path(
        path,
        &rapier3d::geometry::MeshConverter::TriMesh,
        rapier3d::math::Vector::splat(1.0),
    )
    .map_err(|e| fail(e.to_string()))?;
    if shapes.is_empty() {
        return Err(fail("the file holds no mesh".into()));
    }
    for shape in shapes {
        shape.map_err(|e| fail(e.to_string()))?;
    }
    Ok(())
}
