//! Singularities: how near the arm is to losing a direction of tool motion, and what the
//! controller does about it.
//!
//! **The measure** is the inverse condition number ι = σ_min / σ_max of the Jacobian rows the
//! target constrains (a yaw-free grasp drops the row of the tool's own axis), expressed in the
//! tool frame, the rotation rows multiplied by [`ROTATION_LENGTH`] so both kinds of row are in
//! metres per radian. ι is 1 for an arm that moves the tool equally well every way and 0 at a
//! singularity, where some tool motion needs infinite joint speed. It does not depend on the
//! arm's size (the manipulability √det(JJᵀ) does, which makes one threshold wrong for the
//! next robot); MoveIt Servo thresholds the condition number 1/ι the same way.
//!
//! **What the controller does** below [`SingularityConfig::slow_below`]:
//! - the tick's joint goal is one damped-least-squares step from the arm's current targets
//!   with a damping that grows as ι falls (λ² = λ_max²·(1 − (ι/ι_slow)²), Chiaverini's
//!   varying factor), instead of the converged IK answer: a converged answer near a wrist
//!   singularity may be on the other branch (the wrist flipped), a damped step never is;
//! - a step that lowers ι is slowed in proportion to how much room is left above
//!   [`SingularityConfig::hold_below`] — the same velocity damper the clearance guard uses on
//!   distance — so ι approaches the hold level exponentially and stops there; a step that
//!   raises ι (away from the singularity) is never slowed, so the user can always back out;
//! - the slow-down is weighted by how much of the step goes along the joint direction being
//!   lost ([`losing_direction`]): passing straight through a singularity needs no joint to
//!   spin and is not held (the scripted grasps of balls near assist6's base pitch its wrist
//!   through ι = 0.0001 and grasp; held there, they missed the ball), passing just beside one
//!   does, and is.

use nalgebra::{DMatrix, DVector, Matrix3};

use super::ik::weight_rows;
use super::kinematics::Chain;
use super::model::Pose;
use crate::teleop::IkWeights;

/// The length (m) the Jacobian's rotation rows are multiplied by: a tool turn of 1 rad counts
/// like a tool-point motion of this much. 0.2 m is about the hand-to-fingertip length of the
/// shipped grippers: turning the tool 1 rad moves its fingertips about that far.
pub const ROTATION_LENGTH: f64 = 0.2;

/// The damping (m) of the damped-least-squares step at ι = 0.
pub const MAX_DAMPING: f64 = 0.05;

/// When the controller slows and holds near a singularity (TOML `[safety]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularityConfig {
    /// Below this ι the goal is a damped step and steps that lower ι slow down (0: off).
    pub slow_below: f64,
    /// A step never takes ι below this (when it started above it).
    pub hold_below: f64,
    /// How fast ι may fall at the slow-down level (1/s); nearer the hold level, proportionally
    /// slower.
    pub fall_rate: f64,
}

/// How near the arm is to a singularity at joints `q`, for a target weighted by `weights`
/// (see the module's doc); 0 when no row is constrained.
pub fn inverse_condition(chain: &Chain, q: &[f64], weights: &IkWeights) -> f64 {
    let mut jacobian = DMatrix::zeros(6, chain.dof());
    let base_from_tool = chain.forward_with_jacobian(q, &mut jacobian);
    let rows = constrained_rows(&jacobian, &base_from_tool, weights);
    if rows.nrows() == 0 || rows.ncols() == 0 {
        return 0.0;
    }
    let singular = rows.singular_values();
    let max = singular.max();
    // A chain with fewer joints than constrained rows has σ_min = 0 by rank: the smallest of
    // min(rows, cols) values is then not the rank-deficient one, so count it as 0.
    if max <= 0.0 || rows.ncols() < rows.nrows() {
        return 0.0;
    }
    singular.min() / max
}

/// The joint-space direction the arm is losing at joints `q` (the right singular vector of
/// the smallest singular value of the constrained rows, unit length), or `None` when the
/// rows do not decompose. Far from a singularity it is just the stiffest direction; near one
/// it is the motion that needs unbounded joint speed — at a spherical wrist, its two roll
/// joints turning against each other.
pub fn losing_direction(chain: &Chain, q: &[f64], weights: &IkWeights) -> Option<DVector<f64>> {
    let mut jacobian = DMatrix::zeros(6, chain.dof());
    let base_from_tool = chain.forward_with_jacobian(q, &mut jacobian);
    let rows = constrained_rows(&jacobian, &base_from_tool, weights);
    if rows.nrows() == 0 || rows.ncols() < rows.nrows() {
        return None;
    }
    let svd = rows.svd(false, true);
    let v_t = svd.v_t?;
    let (i, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    Some(v_t.row(i).transpose())
}

/// The Jacobian rows (tool frame, rotation rows times [`ROTATION_LENGTH`]) whose weight is
/// not zero, each times its weight.
fn constrained_rows(jacobian: &DMatrix<f64>, base_from_tool: &Pose, w: &IkWeights) -> DMatrix<f64> {
    let tool_from_base: Matrix3<f64> = base_from_tool
        .rotation
        .inverse()
        .to_rotation_matrix()
        .into();
    let in_tool = {
        let mut j = jacobian.clone();
        let lin = tool_from_base * jacobian.fixed_rows::<3>(0);
        let ang = tool_from_base * jacobian.fixed_rows::<3>(3) * ROTATION_LENGTH;
        j.fixed_rows_mut::<3>(0).copy_from(&lin);
        j.fixed_rows_mut::<3>(3).copy_from(&ang);
        j
    };
    let weights = weight_rows(w);
    let kept: Vec<usize> = (0..6).filter(|&r| weights[r] != 0.0).collect();
    DMatrix::from_fn(kept.len(), jacobian.ncols(), |r, c| {
        in_tool[(kept[r], c)] * weights[kept[r]]
    })
}

impl SingularityConfig {
    /// Whether the singularity handling runs.
    pub fn enabled(&self) -> bool {
        self.slow_below > 0.0
    }

    /// The damping (m) of the goal's damped-least-squares step at ι `iota`: 0 at and above
    /// `slow_below`, [`MAX_DAMPING`] at 0.
    pub fn damping(&self, iota: f64) -> f64 {
        if !self.enabled() || iota >= self.slow_below {
            return 0.0;
        }
        let r = (iota / self.slow_below).clamp(0.0, 1.0);
        MAX_DAMPING * (1.0 - r * r).sqrt()
    }

    /// The share (0–1) of a step from ι `before` to ι `after`, over `dt` seconds, that the
    /// damper lets through, when the whole step goes into the direction being lost.
    pub fn scale(&self, before: f64, after: f64, dt: f64) -> f64 {
        if !self.enabled() || after >= before || after >= self.slow_below {
            return 1.0;
        }
        let room = (before - self.hold_below) / (self.slow_below - self.hold_below);
        let allowed = self.fall_rate * dt * room.clamp(0.0, 1.0);
        (allowed / (before - after)).clamp(0.0, 1.0)
    }

    /// The share (0–1) of the joint step `step` the damper lets through from ι `before` to
    /// `after`: only the part of the step along the direction being lost (`losing`, unit
    /// length) is dangerous, so the damper's cut is weighted by that part's share. A wrist
    /// that pitches straight through its singularity (the scripted top-down grasps of balls
    /// near assist6's base do, at ι 0.0001) moves across that direction and is not slowed; a
    /// target that passes just beside it asks the two rolls to spin against each other, along
    /// it, and is.
    pub fn directed_scale(
        &self,
        before: f64,
        after: f64,
        dt: f64,
        step: &[f64],
        losing: Option<&DVector<f64>>,
    ) -> f64 {
        let cut = 1.0 - self.scale(before, after, dt);
        if cut <= 0.0 {
            return 1.0;
        }
        let norm = step.iter().map(|v| v * v).sum::<f64>().sqrt();
        let along = match losing {
            Some(v) if norm > 0.0 && v.len() == step.len() => {
                (v.iter().zip(step).map(|(a, b)| a * b).sum::<f64>() / norm).abs()
            }
            // Without a direction, count the whole step as dangerous.
            _ => 1.0,
        };
        1.0 - cut * along.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    const CONFIG: SingularityConfig = SingularityConfig {
        slow_below: 0.05,
        hold_below: 0.02,
        fall_rate: 0.3,
    };

    #[test]
    fn a_stretched_arm_is_singular_and_a_bent_one_is_not() {
        let robot = Robot::default_arm().unwrap();
        let chain = &robot.chain;
        let home = inverse_condition(chain, &robot.config.home, &IkWeights::POSITION_ONLY);
        let zeros = vec![0.0; chain.dof()];
        let straight = inverse_condition(chain, &zeros, &IkWeights::POSITION_ONLY);
        assert!(home > 0.1, "home pose ι {home}");
        assert!(straight < 1e-6, "all-zero (straight up) pose ι {straight}");
    }

    #[test]
    fn steps_that_go_nearer_slow_and_hold_and_steps_away_do_not() {
        assert_eq!(CONFIG.scale(0.04, 0.05, 0.01), 1.0, "away");
        assert_eq!(CONFIG.scale(0.3, 0.2, 0.01), 1.0, "far from it");
        let near = CONFIG.scale(0.04, 0.03, 0.01);
        let nearer = CONFIG.scale(0.03, 0.02, 0.01);
        assert!(near < 1.0 && nearer < near, "{near} {nearer}");
        assert_eq!(CONFIG.scale(0.02, 0.015, 0.01), 0.0, "at the hold level");
        // ι under the damper: it falls towards the hold level and never below.
        let mut iota = 0.05;
        for _ in 0..1000 {
            let wanted = iota - 0.01;
            iota -= (iota - wanted) * CONFIG.scale(iota, wanted, 0.01);
            assert!(iota >= CONFIG.hold_below - 1e-12);
        }
        assert!(iota - CONFIG.hold_below < 1e-3);
    }

    #[test]
    fn only_the_part_of_a_step_along_the_lost_direction_is_slowed() {
        let losing = DVector::from_vec(vec![0.0, 1.0]);
        let full = CONFIG.scale(0.03, 0.02, 0.01);
        assert!(full < 0.5);
        let along = CONFIG.directed_scale(0.03, 0.02, 0.01, &[0.0, 0.2], Some(&losing));
        let across = CONFIG.directed_scale(0.03, 0.02, 0.01, &[0.2, 0.0], Some(&losing));
        let half = CONFIG.directed_scale(0.03, 0.02, 0.01, &[0.1, 0.1], Some(&losing));
        assert!((along - full).abs() < 1e-12, "{along} {full}");
        assert!((across - 1.0).abs() < 1e-12, "{across}");
        assert!(half > full && half < 1.0, "{half}");
        let unknown = CONFIG.directed_scale(0.03, 0.02, 0.01, &[0.1, 0.1], None);
        assert!((unknown - full).abs() < 1e-12, "{unknown} {full}");
    }

    #[test]
    fn the_damping_grows_as_the_arm_nears_the_singularity() {
        assert_eq!(CONFIG.damping(0.06), 0.0);
        assert!(CONFIG.damping(0.04) < CONFIG.damping(0.01));
        assert!((CONFIG.damping(0.0) - MAX_DAMPING).abs() < 1e-12);
    }
}
