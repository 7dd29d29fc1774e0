//! The robot's kinematic tree as plain data (f64, nalgebra), built from a validated URDF.
//!
//! This is the robot as the kinematics sees it: links, joints, origins, axes, limits and mimic
//! relations. The physics stage builds its bodies from the same URDF, so both agree by
//! construction; the kinematics here stays in f64 so that FK can be compared with other URDF
//! tools to 1e-6 m.

use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};

pub use crate::geometry::Pose;

/// The joint types glovetwin can drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about the axis within `[lower, upper]` (rad).
    Revolute,
    /// Rotation about the axis without position limits (rad); its limits are ±∞.
    Continuous,
    /// Translation along the axis within `[lower, upper]` (m).
    Prismatic,
    /// No motion: the child is rigidly attached; never part of a joint vector.
    Fixed,
}

impl JointKind {
    /// Whether the joint has a degree of freedom (every kind but [`JointKind::Fixed`]).
    pub fn is_movable(self) -> bool {
        self != JointKind::Fixed
    }
}

/// Joint limits as the URDF gives them (rad or m, N·m or N, rad/s or m/s).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct JointLimits {
    /// Lower position limit (rad or m); −∞ for a continuous joint.
    pub lower: f64,
    /// Upper position limit (rad or m); +∞ for a continuous joint.
    pub upper: f64,
    /// Maximum effort (N·m or N); caps the motor force in the physics (0: unspecified, a
    /// default cap is used).
    pub effort: f64,
    /// Maximum speed (rad/s or m/s); the controller slews targets no faster (0: unlimited).
    pub velocity: f64,
}

impl JointLimits {
    /// Continuous joints have no position limits; everything else is bounded.
    pub fn is_bounded(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }

    /// `q` clamped into `[lower, upper]`; unchanged for an unbounded (continuous) joint.
    pub fn clamp(&self, q: f64) -> f64 {
        if self.is_bounded() {
            q.clamp(self.lower, self.upper)
        } else {
            q
        }
    }
}

/// `value = multiplier * leader + offset`, as in URDF's `<mimic>`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Mimic {
    /// Index of the leading joint in [`RobotModel::joints`].
    pub leader: usize,
    /// Scale applied to the leader's value (URDF default 1).
    pub multiplier: f64,
    /// Added after scaling, in the follower's units (rad or m; URDF default 0).
    pub offset: f64,
}

/// A link of the kinematic tree (a rigid body or a pure frame) and its place in the tree.
#[derive(Clone, Debug)]
pub struct Link {
    /// The URDF link name, unique in the robot; configs name links by it.
    pub name: String,
    /// The joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
    /// Joints whose parent this link is (indices into [`RobotModel::joints`]), in URDF order.
    pub child_joints: Vec<usize>,
    /// No mass and no geometry: a named frame (a tool centre point, a sensor mount).
    pub is_frame: bool,
}

/// A joint of the kinematic tree: what it connects, where, how it moves and within which
/// limits.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The URDF joint name, unique in the robot; configs name joints by it.
    pub name: String,
    /// How the child moves relative to the parent.
    pub kind: JointKind,
    /// Index of the parent link in [`RobotModel::links`].
    pub parent_link: usize,
    /// Index of the child link in [`RobotModel::links`]; a link is the child of at most one joint.
    pub child_link: usize,
    /// The joint frame at zero joint value, in the parent link's frame (URDF `<origin>`).
    pub parent_from_joint: Pose,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Position, effort and velocity limits as the URDF gives them.
    pub limits: JointLimits,
    /// `Some` when this joint follows another (URDF `<mimic>`); such a joint has no `dof`.
    pub mimic: Option<Mimic>,
    /// Index into the robot's independent joint vector (movable, not mimic); `None` otherwise.
    pub dof: Option<usize>,
}

impl Joint {
    /// `joint_from_child` for joint value `q`: the motion the joint adds on top of its origin.
    pub fn motion(&self, q: f64) -> Pose {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Pose::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Pose::identity(),
        }
    }

    /// `parent_from_child` for joint value `q`.
    pub fn parent_from_child(&self, q: f64) -> Pose {
        self.parent_from_joint * self.motion(q)
    }
}

/// A validated kinematic tree. Joints are kept in URDF order; `dofs` lists the independent
/// (movable, non-mimic) joints in that order, which is the order joint vectors use.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// The URDF `<robot name>`.
    pub name: String,
    /// Every link, in URDF order; [`Joint::parent_link`] and [`Joint::child_link`] index into it.
    pub links: Vec<Link>,
    /// Every joint (fixed and mimic ones included), in URDF order; links index into it.
    pub joints: Vec<Joint>,
    /// Index in `links` of the root, the one link that is no joint's child.
    pub root: usize,
    /// Indices in `joints` of the independent joints, in joint-vector order: `dofs[k]` is the
    /// joint whose `dof` is `Some(k)`.
    pub dofs: Vec<usize>,
}

impl RobotModel {
    /// Index in `links` of the link called `name`, if there is one.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index in `joints` of the joint called `name`, if there is one.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Names of the independent joints, in joint-vector order.
    pub fn dof_names(&self) -> Vec<&str> {
        self.dofs
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// The value of every joint (mimic ones included) for an independent joint vector.
    pub fn joint_values(&self, q: &[f64]) -> Result<Vec<f64>, super::RobotError> {
        if q.len() != self.dofs.len() {
            return Err(super::RobotError::JointCount {
                expected: self.dofs.len(),
                got: q.len(),
            });
        }
        let mut values = vec![0.0; self.joints.len()];
        for (joint, value) in self.joints.iter().zip(values.iter_mut()) {
            if let Some(dof) = joint.dof {
                *value = q[dof];
            }
        }
        for (i, joint) in self.joints.iter().enumerate() {
            if let Some(m) = joint.mimic {
                // Validation guarantees a mimic's leader is an independent joint.
                values[i] = m.multiplier * values[m.leader] + m.offset;
            }
        }
        Ok(values)
    }

    /// `root_from_link` for every link, for an independent joint vector.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Pose>, super::RobotError> {
        let values = self.joint_values(q)?;
        let mut poses = vec![Pose::identity(); self.links.len()];
        // Depth-first from the root: parents are placed before their children.
        let mut stack = vec![self.root];
        while let Some(link) = stack.pop() {
            for &j in &self.links[link].child_joints {
                let joint = &self.joints[j];
                poses[joint.child_link] = poses[link] * joint.parent_from_child(values[j]);
                stack.push(joint.child_link);
            }
        }
        Ok(poses)
    }

    /// `link` and every link below it, `link` first, each before its children.
    pub fn subtree(&self, link: usize) -> Vec<usize> {
        let mut out = vec![link];
        let mut i = 0;
        while i < out.len() {
            let children = self.links[out[i]].child_joints.iter();
            out.extend(children.map(|&j| self.joints[j].child_link));
            i += 1;
        }
        out
    }

    /// `root_from_link` of one link.
    pub fn link_pose(&self, link: &str, q: &[f64]) -> Result<Pose, super::RobotError> {
        let index = self
            .link_index(link)
            .ok_or_else(|| super::RobotError::UnknownLink {
                name: link.to_string(),
            })?;
        Ok(self.link_poses(q)?[index])
    }

    /// Joints from `ancestor` down to `descendant`, in order, or `None` if `descendant` is not
    /// below `ancestor`.
    pub fn chain_joints(&self, ancestor: usize, descendant: usize) -> Option<Vec<usize>> {
        let mut joints = Vec::new();
        let mut link = descendant;
        while link != ancestor {
            let j = self.links[link].parent_joint?;
            joints.push(j);
            link = self.joints[j].parent_link;
        }
        joints.reverse();
        Some(joints)
    }

    /// The leaf at the end of the longest chain from the root: the tool frame when no config
    /// names one. Between equally deep leaves a pure frame wins (a gripper's `tcp` beside its
    /// finger links), then the later one in URDF order, where tool frames usually come.
    pub fn deepest_leaf(&self) -> usize {
        let mut best = (0usize, false, self.root);
        let mut stack = vec![(self.root, 0usize)];
        while let Some((link, depth)) = stack.pop() {
            let candidate = (depth, self.links[link].is_frame, link);
            if self.links[link].child_joints.is_empty() && candidate > best {
                best = candidate;
            }
            for &j in &self.links[link].child_joints {
                stack.push((self.joints[j].child_link, depth + 1));
            }
        }
        best.2
    }
}
