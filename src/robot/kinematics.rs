//! The serial chain from the base link to the tool frame, flattened for fast forward kinematics
//! and Jacobians (the inner loop of IK).

use nalgebra::{DMatrix, Unit, Vector3};

use super::config::RobotConfig;
use super::model::{JointKind, JointLimits, Pose, RobotModel};
use super::{ConfigProblem, RobotError};

#[derive(Clone, Debug)]
struct Segment {
    /// From the previous joint's moving frame (or the base) to this joint's frame at zero.
    prev_from_joint: Pose,
    kind: JointKind,
    axis: Unit<Vector3<f64>>,
}

/// The arm's chain: `base_from_tool(q)` for the arm joint vector `q` (config `arm_joints` order).
#[derive(Clone, Debug)]
pub struct Chain {
    segments: Vec<Segment>,
    /// From the last joint's moving frame to the tool frame (fixed joints and tool offset).
    last_from_tool: Pose,
    /// The chain's movable joints, base to tool: the order of its joint vector (the config's
    /// `arm_joints`).
    pub names: Vec<String>,
    /// URDF limits of those joints, in the same order.
    pub limits: Vec<JointLimits>,
}

impl Chain {
    /// The chain from `base_link` to `tool_link` (+ tool offset) of a validated config.
    pub fn from_config(model: &RobotModel, config: &RobotConfig) -> Result<Self, RobotError> {
        let base = model
            .link_index(&config.base_link)
            .ok_or_else(|| RobotError::UnknownLink {
                name: config.base_link.clone(),
            })?;
        let tool = model
            .link_index(&config.tool_link)
            .ok_or_else(|| RobotError::UnknownLink {
                name: config.tool_link.clone(),
            })?;
        Self::between(model, base, tool, config.tool_offset())
    }

    /// The chain between two links; movable joints on it become the chain's joint vector.
    pub fn between(
        model: &RobotModel,
        base: usize,
        tool: usize,
        tool_offset: Pose,
    ) -> Result<Self, RobotError> {
        let joints = model
            .chain_joints(base, tool)
            .ok_or_else(|| RobotError::Config {
                origin: model.name.clone(),
                problem: ConfigProblem::ChainNotBelow {
                    tool: model.links[tool].name.clone(),
                    base: model.links[base].name.clone(),
                },
            })?;
        let mut segments = Vec::new();
        let mut names = Vec::new();
        let mut limits = Vec::new();
        let mut pending = Pose::identity();
        for j in joints {
            let joint = &model.joints[j];
            pending *= joint.parent_from_joint;
            if joint.kind.is_movable() {
                segments.push(Segment {
                    prev_from_joint: pending,
                    kind: joint.kind,
                    axis: joint.axis,
                });
                names.push(joint.name.clone());
                limits.push(joint.limits);
                pending = Pose::identity();
            }
        }
        Ok(Self {
            segments,
            last_from_tool: pending * tool_offset,
            names,
            limits,
        })
    }

    /// Number of movable joints on the chain: the length of its joint vector.
    pub fn dof(&self) -> usize {
        self.segments.len()
    }

    fn motion(segment: &Segment, q: f64) -> Pose {
        match segment.kind {
            JointKind::Revolute | JointKind::Continuous => {
                Pose::rotation(segment.axis.into_inner() * q)
            }
            JointKind::Prismatic => {
                Pose::translation(segment.axis.x * q, segment.axis.y * q, segment.axis.z * q)
            }
            JointKind::Fixed => Pose::identity(),
        }
    }

    /// `base_from_tool` for joint vector `q` (length [`Self::dof`]).
    pub fn forward(&self, q: &[f64]) -> Pose {
        let mut base_from = Pose::identity();
        for (segment, &qi) in self.segments.iter().zip(q) {
            base_from = base_from * segment.prev_from_joint * Self::motion(segment, qi);
        }
        base_from * self.last_from_tool
    }

    /// `base_from_tool` and the geometric Jacobian (6 × dof, rows: linear then angular velocity
    /// of the tool point, in the base frame).
    pub fn forward_with_jacobian(&self, q: &[f64], jacobian: &mut DMatrix<f64>) -> Pose {
        let n = self.dof();
        if jacobian.shape() != (6, n) {
            *jacobian = DMatrix::zeros(6, n);
        }
        let mut axes = [(Vector3::zeros(), Vector3::zeros()); 16];
        let mut large = Vec::new();
        let use_large = n > axes.len();
        if use_large {
            large.resize(n, (Vector3::zeros(), Vector3::zeros()));
        }
        let mut base_from = Pose::identity();
        for (i, (segment, &qi)) in self.segments.iter().zip(q).enumerate() {
            let base_from_joint = base_from * segment.prev_from_joint;
            let axis = base_from_joint.rotation * segment.axis.into_inner();
            let origin = base_from_joint.translation.vector;
            if use_large {
                large[i] = (axis, origin);
            } else {
                axes[i] = (axis, origin);
            }
            base_from = base_from_joint * Self::motion(segment, qi);
        }
        let base_from_tool = base_from * self.last_from_tool;
        let tool = base_from_tool.translation.vector;
        for (i, segment) in self.segments.iter().enumerate() {
            let (axis, origin) = if use_large { large[i] } else { axes[i] };
            let (linear, angular) = match segment.kind {
                JointKind::Prismatic => (axis, Vector3::zeros()),
                _ => (axis.cross(&(tool - origin)), axis),
            };
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
            jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&angular);
        }
        base_from_tool
    }

    /// Clamps a joint vector into the joint limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (qi, limits) in q.iter_mut().zip(&self.limits) {
            *qi = limits.clamp(*qi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    #[test]
    fn jacobian_matches_finite_differences() {
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        let chain = &robot.chain;
        let q = [0.3, -0.5, 1.1, 0.7, -0.4, 1.9];
        let mut j = DMatrix::zeros(6, chain.dof());
        let pose = chain.forward_with_jacobian(&q, &mut j);
        let h = 1e-6;
        for c in 0..chain.dof() {
            let mut qh = q;
            qh[c] += h;
            let ph = chain.forward(&qh);
            let dp = (ph.translation.vector - pose.translation.vector) / h;
            let dr = (ph.rotation * pose.rotation.inverse()).scaled_axis() / h;
            for r in 0..3 {
                assert!((j[(r, c)] - dp[r]).abs() < 1e-5, "linear ({r}, {c})");
                assert!((j[(r + 3, c)] - dr[r]).abs() < 1e-5, "angular ({r}, {c})");
            }
        }
    }
}
