//! From a tool pose target to joint targets: IK warm-started from the previous solution, then a
//! slew limit so no joint target moves faster than the URDF velocity limit allows.
//!
//! Why the previous solution and not the measured joints: with a free tool axis (a yaw-free
//! top-down grasp) the arm is redundant, and seeding from joints that lag their targets lets
//! each tick land somewhere else along the redundant direction; the targets then wander and the
//! arm chases them. The previous solution keeps consecutive answers on one branch. When the arm
//! is held back (blocked, or the target jumped), the seed falls back to the measured joints.

pub use crate::teleop::GripperCommand;

use super::guard::{Guard, GuardStep};
use super::ik::{IkOptions, IkSolution, IkSolver, IkWeights};
use super::{Pose, Robot};

/// The joint targets of one control tick, after the slew limit, and the IK answer behind them.
#[derive(Clone, Debug)]
pub struct ControlOutput {
    /// Arm joint position targets (rad or m), in `arm_joints` order, slewed towards the IK solution.
    pub arm: Vec<f64>,
    /// Finger joint position targets (rad or m), in `finger_joints` order, slewed towards the
    /// commanded gripper position.
    pub fingers: Vec<f64>,
    /// This tick's IK solution for the tool target; its `q` is where `arm` is heading.
    pub ik: IkSolution,
    /// What the clearance guard did to this tick's step (with a guard only).
    pub guard: Option<GuardStep>,
}

/// Turns tool pose targets and gripper commands into joint targets each tick: IK warm-started
/// from its previous solution, then each joint slewed at most at its URDF velocity limit.
pub struct ArmController {
    solver: IkSolver,
    arm_target: Vec<f64>,
    last_solution: Vec<f64>,
    finger_target: Vec<f64>,
    arm_speed: Vec<f64>,
    finger_speed: Vec<f64>,
    open: Vec<f64>,
    closed: Vec<f64>,
    guard: Option<Guard>,
}

impl ArmController {
    /// A controller for `robot`, starting at the config's home pose with the gripper open; joints
    /// without a positive URDF velocity limit are not slewed.
    pub fn new(robot: &Robot, options: IkOptions) -> Self {
        let model = robot.model();
        let speed = |name: &String| {
            model
                .joint_index(name)
                .map(|j| model.joints[j].limits.velocity)
                .filter(|v| *v > 0.0)
                .unwrap_or(f64::INFINITY)
        };
        Self {
            solver: IkSolver::new(robot.chain.clone(), options),
            arm_target: robot.config.home.clone(),
            last_solution: robot.config.home.clone(),
            finger_target: robot.config.gripper.open.clone(),
            arm_speed: robot.config.arm_joints.iter().map(speed).collect(),
            finger_speed: robot.config.finger_joints.iter().map(speed).collect(),
            open: robot.config.gripper.open.clone(),
            closed: robot.config.gripper.closed.clone(),
            guard: None,
        }
    }

    /// The controller with `guard` scaling each step of the arm's targets by clearance.
    pub fn with_guard(mut self, guard: Guard) -> Self {
        self.guard = Some(guard);
        self
    }

    /// The clearance guard, when there is one.
    pub fn guard(&self) -> Option<&Guard> {
        self.guard.as_ref()
    }

    /// The IK solver; its chain gives `base_from_tool` for measured arm joints.
    pub fn solver(&self) -> &IkSolver {
        &self.solver
    }

    /// One control tick of length `dt`: the joint targets that move the tool towards
    /// `base_from_tool` from the measured joints `q_measured`.
    pub fn update(
        &mut self,
        base_from_tool: &Pose,
        weights: &IkWeights,
        gripper: GripperCommand,
        q_measured: &[f64],
        dt: f64,
    ) -> ControlOutput {
        let far = self
            .last_solution
            .iter()
            .zip(q_measured)
            .any(|(a, b)| (a - b).abs() > SEED_FALLBACK);
        let seed = if far || q_measured.len() != self.last_solution.len() {
            q_measured
        } else {
            &self.last_solution
        };
        let ik = self.solver.solve(base_from_tool, weights, seed);
        self.last_solution.clone_from(&ik.q);
        let before = [self.arm_target.as_slice(), &self.finger_target].concat();
        slew(&mut self.arm_target, &ik.q, &self.arm_speed, dt);
        let goal = match gripper {
            GripperCommand::Open => &self.open,
            GripperCommand::Closed => &self.closed,
        };
        slew(&mut self.finger_target, goal, &self.finger_speed, dt);
        let guard = self.guard.as_ref().map(|g| {
            let after = [self.arm_target.as_slice(), &self.finger_target].concat();
            // The guard's queries fail only on a joint vector of the wrong length, which the
            // controller never makes; hold the arm if one ever does.
            let (q, step) = g.step(&before, &after, dt).unwrap_or_else(|e| {
                tracing::error!("clearance guard: {e}; holding the arm");
                let held = GuardStep {
                    scale: 0.0,
                    limited_by: None,
                };
                (before.clone(), held)
            });
            let n = self.arm_target.len();
            self.arm_target.copy_from_slice(&q[..n]);
            self.finger_target.copy_from_slice(&q[n..]);
            step
        });
        ControlOutput {
            arm: self.arm_target.clone(),
            fingers: self.finger_target.clone(),
            ik,
            guard,
        }
    }
}

/// How far (rad or m) the measured joints may be from the previous solution before IK seeds
/// from the measured joints instead.
const SEED_FALLBACK: f64 = 0.5;

/// Moves `current` towards `goal`, each joint by at most `speed × dt`.
fn slew(current: &mut [f64], goal: &[f64], speed: &[f64], dt: f64) {
    for ((c, &g), &s) in current.iter_mut().zip(goal).zip(speed) {
        let step = s * dt;
        *c += (g - *c).clamp(-step, step);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn slew_limits_each_joint() {
        let mut c = vec![0.0, 0.0];
        super::slew(&mut c, &[1.0, -0.001], &[0.5, 0.5], 0.01);
        assert_eq!(c, vec![0.005, -0.001]);
    }
}
