//! What a session reports: the grasp, the IK and tracking figures, the physics' health, the
//! glove's tracking and, for a live glove, its link and latency.

use nalgebra::Vector3;
use serde::Serialize;

use crate::robot::{ControlOutput, Pose};
use crate::world::GraspSummary;

use super::input::live::{LiveCounters, LiveTiming};

/// The outcome of one session.
#[derive(Clone, Debug, Serialize)]
pub struct SessionReport {
    /// The robot's name.
    pub robot: String,
    /// The scenario's name, or the kind of input.
    pub scenario: String,
    /// Where the ball started and ended (m, world frame).
    pub ball_start: [f64; 3],
    /// Where the ball ended (m, world frame).
    pub ball_end: [f64; 3],
    /// Grasp events and figures.
    pub grasp: GraspSummary,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Wall-clock time (s).
    pub wall_time: f64,
    /// Simulated per wall-clock second.
    pub real_time_factor: f64,
    /// Physics steps taken.
    pub physics_steps: u64,
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Control rate (Hz).
    pub control_hz: f64,
    /// Control ticks whose target the IK could not reach.
    pub ik_unreachable_ticks: usize,
    /// Control ticks.
    pub control_ticks: usize,
    /// Largest tool position error left by the IK (m), i.e. how far the closest reachable pose
    /// was from the target.
    pub max_ik_position_error: f64,
    /// Largest distance between the target and the achieved tool position (m).
    pub max_tracking_error: f64,
    /// When that largest tracking error happened (s).
    pub max_tracking_error_at: f64,
    /// Largest displacement of the ball in the tool frame while grasped and lifted, from where
    /// it sat when the lift began (m): how far it slipped in the fingers.
    pub max_slip: f64,
    /// Deepest finger-ball overlap seen (m).
    pub max_penetration: f64,
    /// Mean normal force each finger pressed on the ball with while the gripper was closed
    /// and every finger touched it (N); none if that never happened. What the grasp's friction
    /// works with: it holds a ball of mass m while `fingers · μ · grip_force ≥ m · g`.
    pub grip_force: Option<f64>,
    /// Largest distance of a mimic joint from `multiplier · leader + offset` while the gripper
    /// was closed on the ball (m or rad; 0 for a robot without mimic joints).
    pub max_mimic_error: f64,
    /// The robot has no gripper: the session reached for the ball without grasping (no grasp
    /// is expected, and none counts as a failure).
    pub reach_only: bool,
    /// Every body stayed finite, bounded and slower than the explosion limits.
    pub world_sane: bool,
    /// Arm joints at the end (config order).
    pub final_arm_q: Vec<f64>,
    /// Present when a glove drove the arm.
    pub glove: Option<GloveReport>,
    /// Present for a live glove: what came over its link.
    pub live: Option<LiveCounters>,
    /// Present for a live glove: input-to-command latency and tick lateness.
    pub live_timing: Option<LiveTiming>,
    /// The safety layer's interventions per kind (`collision`, `speed_limit`, …): how many,
    /// for how long, how hard; kinds that never acted are absent.
    pub safety: std::collections::BTreeMap<String, super::safety::KindTotals>,
    /// The session was stopped early (Ctrl-C).
    pub interrupted: bool,
    /// Where the session was recorded.
    pub recording: Option<String>,
    /// Why recording stopped, if it failed.
    pub recording_error: Option<String>,
}

/// How well the glove path tracked the hand and the scripted targets.
#[derive(Clone, Debug, Serialize)]
pub struct GloveReport {
    /// Sensor profile.
    pub profile: String,
    /// Estimator.
    pub estimator: String,
    /// The glove's own sensor calibration was applied.
    pub calibrated: bool,
    /// Samples the glove provided.
    pub samples: usize,
    /// Estimated vs true hand position (m), over the scenario (0 without a truth).
    pub hand_position_rms: f64,
    /// Largest hand position error (m).
    pub hand_position_max: f64,
    /// Estimated vs true hand orientation (°).
    pub hand_orientation_rms_deg: f64,
    /// Largest hand orientation error (°).
    pub hand_orientation_max_deg: f64,
    /// Tool target from the glove vs the scripted tool target (m); `None` without a script.
    pub target_error_rms: Option<f64>,
    /// Largest such error (m).
    pub target_error_max: Option<f64>,
    /// Ticks whose target the workspace clamped.
    pub clamped_ticks: usize,
    /// The mean lead the mapping extrapolated the hand by (ms), over the ticks it did;
    /// `None` with prediction off.
    pub predict_lead_ms: Option<f64>,
    /// The grasp assist's likeliest goal when the gripper first closed (0: the ball, then the
    /// scene's other objects in order); `None` without the assist, before a grip, or with no
    /// goal likelier than the rest.
    pub assist_goal_at_grip: Option<usize>,
    /// How far the assist had drawn the target toward that goal then (0–1); `None` without
    /// the assist or before a grip.
    pub assist_blend_at_grip: Option<f64>,
    /// The tool target's path length over the session (m): what the glove asked the arm to
    /// travel, before the safety layer.
    pub target_path: f64,
    /// The part of that path the true hand does not explain (m): phantom motion, measured as
    /// `eval` measures it (`Σ |Δtarget − scale·Δhand|` over the ticks); `None` without a
    /// truth (a real glove). A tremor the canceller takes out counts in it.
    pub phantom_path: Option<f64>,
}

/// The control figures gathered tick by tick.
#[derive(Clone, Debug, Default)]
pub struct ControlFigures {
    /// Control ticks.
    pub ticks: usize,
    /// Ticks the IK could not reach.
    pub unreachable: usize,
    /// Largest IK position error (m).
    pub max_ik_error: f64,
    /// Largest target-to-achieved distance (m), and when.
    pub max_tracking: f64,
    /// When the largest tracking error happened (s).
    pub max_tracking_at: f64,
}

impl ControlFigures {
    /// One tick: what the IK did, and where the tool was against its target.
    pub fn observe(&mut self, t: f64, out: &ControlOutput, achieved: &Pose, target: &Pose) {
        self.ticks += 1;
        if !out.ik.converged() {
            self.unreachable += 1;
        }
        self.max_ik_error = self.max_ik_error.max(out.ik.position_error);
        let tracking = (achieved.translation.vector - target.translation.vector).norm();
        if tracking > self.max_tracking {
            self.max_tracking = tracking;
            self.max_tracking_at = t;
        }
    }
}

/// The ball's slip in the fingers: its place in the tool frame, tracked from the start of
/// each lift.
#[derive(Clone, Debug, Default)]
pub struct SlipMeter {
    lifted_ball_in_tool: Option<Vector3<f64>>,
    /// Largest slip seen (m).
    pub max_slip: f64,
}

impl SlipMeter {
    /// After a tick: where the ball sits in the tool frame, and whether it is lifted.
    pub fn observe(&mut self, ball_in_tool: Vector3<f64>, lifted: bool) {
        match (lifted, self.lifted_ball_in_tool) {
            (true, None) => self.lifted_ball_in_tool = Some(ball_in_tool),
            (true, Some(start)) => self.max_slip = self.max_slip.max((ball_in_tool - start).norm()),
            (false, _) => self.lifted_ball_in_tool = None,
        }
    }
}

/// The grip: the mean normal force per finger over the control ticks with the gripper closed
/// and every finger on the ball.
#[derive(Clone, Debug, Default)]
pub struct GripMeter {
    sum: f64,
    ticks: usize,
}

impl GripMeter {
    /// After a tick: each finger's normal force on the ball (N), and whether the gripper is
    /// closed.
    pub fn observe(&mut self, finger_forces: &[f64], closed: bool) {
        if closed && !finger_forces.is_empty() && finger_forces.iter().all(|&f| f > 0.0) {
            self.sum += finger_forces.iter().sum::<f64>() / finger_forces.len() as f64;
            self.ticks += 1;
        }
    }

    /// The mean per-finger force (N), if any tick gripped.
    pub fn mean(&self) -> Option<f64> {
        (self.ticks > 0).then(|| self.sum / self.ticks as f64)
    }
}
