//! The grasp point from the fingers, for a config that names no tool link: the mid-point of
//! the finger pads' collision shapes with the gripper closed, in the frame of the link the
//! fingers hang from (the palm), whose axes the tool frame keeps.
//!
//! A pad's centre is its collision shape's origin for a box, cylinder, capsule or sphere, and
//! the centre of its bounding box for a mesh (whose origin is wherever its file put it: a
//! Panda finger's is at the finger's root, 5 cm from its pad). A user whose palm's z does not
//! point out of the palm turns the frame with `tool_offset.rpy`.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_urdf::urdf_rs;

use super::config::{OriginConfig, RobotConfig};
use super::model::Pose;
use super::{ConfigProblem, RobotError, ToolPointProblem, Urdf};

/// The tool point found from the fingers, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct DerivedTool {
    /// The link the fingers hang from: the tool link.
    pub link: String,
    /// The pads' mid-point in that link's frame (m): the tool offset.
    pub offset: [f64; 3],
    /// How it was found, for `robot check`.
    pub how: String,
}

/// Fills `config`'s `tool_link` and `tool_offset` from its fingers when it names no tool link
/// (and has fingers); returns what was derived.
pub fn fill_tool_point(
    urdf: &Urdf,
    config: &mut RobotConfig,
    origin: &str,
) -> Result<Option<DerivedTool>, RobotError> {
    if !config.tool_link.is_empty() || config.finger_joints.is_empty() {
        return Ok(None);
    }
    let derived = tool_point_from_fingers(urdf, config, origin)?;
    config.tool_link = derived.link.clone();
    config.tool_offset = Some(OriginConfig {
        xyz: derived.offset,
        rpy: config.tool_offset.as_ref().map_or([0.0; 3], |o| o.rpy),
    });
    Ok(Some(derived))
}

/// The pads' mid-point with the gripper closed, in the frame of the link the fingers hang from.
pub fn tool_point_from_fingers(
    urdf: &Urdf,
    config: &RobotConfig,
    origin: &str,
) -> Result<DerivedTool, RobotError> {
    let model = &urdf.model;
    let err = |problem: ToolPointProblem| RobotError::Config {
        origin: origin.to_string(),
        problem: ConfigProblem::ToolPoint { problem },
    };
    let joints: Vec<usize> = config
        .finger_joints
        .iter()
        .map(|n| {
            model
                .joint_index(n)
                .ok_or_else(|| err(ToolPointProblem::NoFinger { name: n.clone() }))
        })
        .collect::<Result<_, _>>()?;
    let palm = model.joints[joints[0]].parent_link;
    if joints.iter().any(|&j| model.joints[j].parent_link != palm) {
        return Err(err(ToolPointProblem::Palms));
    }
    // Every finger joint at its closed value, the rest at zero; mimic joints follow.
    let mut q = vec![0.0; model.dofs.len()];
    for (&j, &v) in joints.iter().zip(&config.gripper.closed) {
        if let Some(dof) = model.joints[j].dof {
            q[dof] = v;
        }
    }
    let poses = model.link_poses(&q)?;
    let palm_from_root = poses[palm].inverse();
    // The fingers: the children of the palm that move (the finger joints and their mimics),
    // each with the collision shapes of its whole subtree (a four-bar's pad hangs from a
    // knuckle).
    let mut centres = Vec::new();
    let mut shapes = 0;
    for &j in &model.links[palm].child_joints {
        if !model.joints[j].kind.is_movable() {
            continue;
        }
        let pads: Vec<Vector3<f64>> = model
            .subtree(model.joints[j].child_link)
            .into_iter()
            .filter_map(|l| {
                let name = &model.links[l].name;
                let described = urdf.description.links.iter().find(|d| &d.name == name)?;
                Some((l, described))
            })
            .flat_map(|(l, described)| {
                described
                    .collision
                    .iter()
                    .filter_map(shape_centre)
                    .map(move |c| (l, c))
            })
            .map(|(l, centre_in_link)| {
                (palm_from_root * poses[l] * Point3::from(centre_in_link)).coords
            })
            .collect();
        if !pads.is_empty() {
            shapes += pads.len();
            centres.push(pads.iter().sum::<Vector3<f64>>() / pads.len() as f64);
        }
    }
    if centres.len() < 2 {
        return Err(err(ToolPointProblem::Pads {
            fingers: centres.len(),
            palm: model.links[palm].name.clone(),
        }));
    }
    let mid = centres.iter().sum::<Vector3<f64>>() / centres.len() as f64;
    Ok(DerivedTool {
        link: model.links[palm].name.clone(),
        offset: [mid.x, mid.y, mid.z],
        how: format!(
            "the mid-point of {} fingers' pads ({shapes} collision shapes) with the gripper closed, in '{}'",
            centres.len(),
            model.links[palm].name
        ),
    })
}

/// A collision shape's centre in its link's frame: the origin of a primitive, the bounding-box
/// centre of a mesh (`None` when the mesh cannot be read again).
fn shape_centre(c: &urdf_rs::Collision) -> Option<Vector3<f64>> {
    let link_from_shape = Pose::from_parts(
        Translation3::new(c.origin.xyz[0], c.origin.xyz[1], c.origin.xyz[2]),
        UnitQuaternion::from_euler_angles(c.origin.rpy[0], c.origin.rpy[1], c.origin.rpy[2]),
    );
    let centre_in_shape = match &c.geometry {
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or([1.0; 3], |s| s.0);
            let loader = rapier3d_meshloader::mesh_loader::Loader::default();
            let scene = loader.load(filename).ok()?;
            let vertices = scene.meshes.iter().flat_map(|m| m.vertices.iter());
            let (mut lo, mut hi) = (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            );
            for v in vertices {
                let p = Vector3::new(
                    v[0] as f64 * scale[0],
                    v[1] as f64 * scale[1],
                    v[2] as f64 * scale[2],
                );
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
            lo.iter().all(|v| v.is_finite()).then(|| (lo + hi) / 2.0)?
        }
        _ => Vector3::zeros(),
    };
    Some((link_from_shape * Point3::from(centre_in_shape)).coords)
}
