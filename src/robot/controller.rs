//! From a tool pose target to joint targets, each tick:
//! 1. IK warm-started from the previous solution — or, near a singularity, one damped
//!    least-squares step from the arm's targets (see [`super::singularity`]);
//! 2. the arm's targets step towards that goal inside soft position limits, the URDF velocity
//!    limits and an acceleration limit ([`super::motion_limits`]); the fingers slew at their
//!    velocity limits;
//! 3. the step is scaled down where it goes nearer a singularity, then where it goes nearer
//!    the table, the person or the arm's own links (the clearance [`Guard`]).
//!
//! Each limit that cut the step says so ([`Intervention`]), for the status line and `/safety`.
//!
//! Why the previous solution and not the measured joints: with a free tool axis (a yaw-free
//! top-down grasp) the arm is redundant, and seeding from joints that lag their targets lets
//! each tick land somewhere else along the redundant direction; the targets then wander and the
//! arm chases them. The previous solution keeps consecutive answers on one branch. When the arm
//! is held back (blocked, or the target jumped), the seed falls back to the measured joints.

pub use crate::teleop::GripperCommand;

use super::guard::{Guard, GuardStep};
use super::ik::{IkOptions, IkSolution, IkSolver, IkWeights};
use super::motion_limits::{MotionLimiter, MotionLimitsConfig};
use super::singularity::{self, SingularityConfig};
use super::{Pose, Robot};
use crate::teleop::{Intervention, InterventionKind, NOTICEABLE};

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
    /// The inverse condition number at the new arm targets, for this tick's target weights
    /// (1 far from a singularity, 0 at one; see `singularity`).
    pub inverse_condition: f64,
    /// Every limit that cut this tick's step noticeably.
    pub interventions: Vec<Intervention>,
}

/// Turns tool pose targets and gripper commands into joint targets each tick: IK warm-started
/// from its previous solution, then each joint slewed at most at its URDF velocity limit.
pub struct ArmController {
    solver: IkSolver,
    arm_target: Vec<f64>,
    last_solution: Vec<f64>,
    finger_target: Vec<f64>,
    finger_speed: Vec<f64>,
    open: Vec<f64>,
    closed: Vec<f64>,
    guard: Option<Guard>,
    limiter: MotionLimiter,
    singularity: SingularityConfig,
    /// The inverse condition number at the current arm targets, for these weights.
    last_iota: Option<(IkWeights, f64)>,
}

impl ArmController {
    /// A controller for `robot`, starting at the config's home pose with the gripper open; joints
    /// without a positive URDF velocity limit are not slewed. Only the URDF velocity limits
    /// apply until [`Self::with_limits`] adds margins, acceleration and singularity limits.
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
            finger_speed: robot.config.finger_joints.iter().map(speed).collect(),
            open: robot.config.gripper.open.clone(),
            closed: robot.config.gripper.closed.clone(),
            guard: None,
            limiter: MotionLimiter::new(robot, MotionLimitsConfig::VELOCITY_ONLY),
            singularity: SingularityConfig {
                slow_below: 0.0,
                hold_below: 0.0,
                fall_rate: 0.0,
            },
            last_iota: None,
        }
    }

    /// The controller with soft joint margins and acceleration limits (`limits`) and the
    /// slow-down near singularities (`singularity`).
    pub fn with_limits(
        mut self,
        robot: &Robot,
        limits: MotionLimitsConfig,
        singularity: SingularityConfig,
    ) -> Self {
        self.limiter = MotionLimiter::new(robot, limits);
        self.singularity = singularity;
        self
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
        // Where the last tick ended, for the same weights, its value is already known.
        let iota_before = match self.last_iota.take() {
            Some((w, iota)) if w == *weights => iota,
            _ => singularity::inverse_condition(self.solver.chain(), &self.arm_target, weights),
        };
        let damping = self.singularity.damping(iota_before);
        let goal = if damping > 0.0 {
            self.solver
                .damped_step(base_from_tool, weights, &self.arm_target, damping)
        } else {
            ik.q.clone()
        };
        self.last_solution.clone_from(&goal);
        let mut why = Vec::new();
        let before = [self.arm_target.as_slice(), &self.finger_target].concat();
        let scale = self.singularity_scale(iota_before, &goal, weights, dt);
        self.limiter
            .step(&mut self.arm_target, &goal, dt, scale, &mut why);
        let finger_goal = match gripper {
            GripperCommand::Open => &self.open,
            GripperCommand::Closed => &self.closed,
        };
        slew(&mut self.finger_target, finger_goal, &self.finger_speed, dt);
        let mut inverse_condition =
            singularity::inverse_condition(self.solver.chain(), &self.arm_target, weights);
        if scale < NOTICEABLE {
            why.push(Intervention::new(
                InterventionKind::Singularity,
                scale,
                format!(
                    "near a singularity: inverse condition {:.3} (slows below {:.3}, holds at {:.3})",
                    inverse_condition, self.singularity.slow_below, self.singularity.hold_below
                ),
            ));
        }
        let guard = self.guard_step(&before, dt, &mut why);
        if guard.as_ref().is_some_and(|g| g.scale < 1.0) {
            inverse_condition =
                singularity::inverse_condition(self.solver.chain(), &self.arm_target, weights);
        }
        let n = self.arm_target.len();
        self.limiter.taken(&before[..n], &self.arm_target, dt);
        self.last_iota = Some((*weights, inverse_condition));
        ControlOutput {
            arm: self.arm_target.clone(),
            fingers: self.finger_target.clone(),
            ik,
            guard,
            inverse_condition,
            interventions: why,
        }
    }

    /// The share of its speed the arm's step towards `goal` may take where it lowers the
    /// inverse condition number (from `iota_before`), judged on the step at full speed.
    fn singularity_scale(
        &self,
        iota_before: f64,
        goal: &[f64],
        weights: &IkWeights,
        dt: f64,
    ) -> f64 {
        if !self.singularity.enabled() || iota_before >= 2.0 * self.singularity.slow_below {
            return 1.0;
        }
        let chain = self.solver.chain();
        let full = self.limiter.preview(&self.arm_target, goal, dt);
        let iota_after = singularity::inverse_condition(chain, &full, weights);
        let step: Vec<f64> = full
            .iter()
            .zip(&self.arm_target)
            .map(|(a, b)| a - b)
            .collect();
        let losing = singularity::losing_direction(chain, &self.arm_target, weights);
        self.singularity
            .directed_scale(iota_before, iota_after, dt, &step, losing.as_ref())
    }

    /// The clearance guard on the step from `before` (arm and fingers), when there is one.
    fn guard_step(
        &mut self,
        before: &[f64],
        dt: f64,
        why: &mut Vec<Intervention>,
    ) -> Option<GuardStep> {
        let g = self.guard.as_mut()?;
        let after = [self.arm_target.as_slice(), &self.finger_target].concat();
        // The guard's queries fail only on a joint vector of the wrong length, which the
        // controller never makes; hold the arm if one ever does.
        let (q, step) = g.step(before, &after, dt).unwrap_or_else(|e| {
            tracing::error!("clearance guard: {e}; holding the arm");
            let held = GuardStep {
                scale: 0.0,
                limited_by: None,
            };
            (before.to_vec(), held)
        });
        let n = self.arm_target.len();
        self.arm_target.copy_from_slice(&q[..n]);
        self.finger_target.copy_from_slice(&q[n..]);
        if step.scale < NOTICEABLE {
            let cause = match &step.limited_by {
                Some((a, b, d)) => format!("{a} near {b}: {:.1} cm apart", d * 100.0),
                None => "clearance query failed: holding".into(),
            };
            why.push(Intervention::new(
                InterventionKind::Collision,
                step.scale,
                cause,
            ));
        }
        Some(step)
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
