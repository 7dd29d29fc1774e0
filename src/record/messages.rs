//! glovetwin's own JSON messages: written by the recorder, read back by replay and evaluation.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::glove::{RawSample, SensorCalibration};

/// `/glove/raw`: the glove input exactly as received.
pub type GloveRaw = RawSample;

/// `/glove/calibration`: a sensor calibration fitted during the session, and the sample time it
/// was applied from (that sample included); `replay --resim` applies it there too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SensorCalibrationApplied {
    /// Sample time it took effect from (s of session time).
    pub t: f64,
    /// The calibration.
    pub calibration: SensorCalibration,
}

/// `/glove/truth`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HandTruthMsg {
    /// Sample time (s of session time).
    pub t: f64,
    /// True `start_from_hand` position (m), in the session's start frame.
    pub position: [f64; 3],
    /// Quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// True grip: 0 = open hand, 1 = fist.
    pub grip: f64,
}

/// `/hand/estimate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HandEstimateMsg {
    /// Sample time (s of session time).
    pub t: f64,
    /// Estimated `start_from_hand` position (m), in the session's start frame.
    pub position: [f64; 3],
    /// Estimated `start_from_hand` rotation, quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// Estimated hand velocity in the start frame (m/s).
    pub velocity: [f64; 3],
    /// The estimator judged the hand still at this sample.
    pub still: bool,
    /// A zero-velocity update was applied at this sample.
    pub zupt: bool,
    /// Calibration is done; before that the pose is the start pose.
    pub calibrated: bool,
    /// The estimator's own position uncertainty (m, 1σ), grown since the last rest; absent
    /// from estimators without an error model and from older recordings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_sigma: Option<f64>,
    /// Heading uncertainty (°, 1σ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_sigma_deg: Option<f64>,
    /// The position can be followed; false while a motion has gone on without a rest for so
    /// long that its uncertainty outgrew a reach (the position then holds). Older recordings
    /// have no such field and were always taken as reliable.
    #[serde(default = "reliable")]
    pub position_reliable: bool,
}

fn reliable() -> bool {
    true
}

/// `/grip`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GripMsg {
    /// Sample time (s of session time).
    pub t: f64,
    /// Smoothed mean grip: 0 = open hand, 1 = fist.
    pub value: f64,
    /// Unsmoothed grip of each flex channel (0 index, 1 thumb, …), on the same 0–1 scale.
    pub channels: Vec<f64>,
    /// The gripper decision (with hysteresis): true = close the gripper.
    pub closed: bool,
    /// The clutch gesture (thumb flexed, index straight) is made: the tool target holds still.
    pub clutch: bool,
}

/// `/ik`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct IkMsg {
    /// Control tick time (s of session time).
    pub t: f64,
    /// The solver reached the target; false: unreachable within the joint limits, and the
    /// closest joint vector found was commanded.
    pub converged: bool,
    /// Weighted position error left (m).
    pub position_error: f64,
    /// Weighted rotation error left (rad).
    pub rotation_error: f64,
    /// Solver iterations spent, the warm start and every restart together.
    pub iterations: usize,
    /// Random restarts tried after the warm start did not converge (0: it did).
    pub restarts: usize,
    /// Wall time of this control tick's glove → estimator → mapping → IK work (µs): the loop
    /// latency from the newest glove sample to the joint command.
    #[serde(default)]
    pub compute_us: f64,
    /// The arm's inverse condition number at its new targets (1 far from a singularity, 0 at
    /// one); absent from recordings before version 6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inverse_condition: Option<f64>,
}

/// `/latency`: one live glove sample's way through the stages, in µs of wall-clock time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LatencyMsg {
    /// Session time of the control tick whose physics first used the sample (s).
    pub t: f64,
    /// From the line's arrival on the host to the control loop parsing it (its wait in the
    /// link's queue, then the parse).
    pub queued_us: f64,
    /// Through the estimator (and the grip detector).
    pub estimate_us: f64,
    /// Through the teleop mapping and the input's limits to the tool target.
    pub map_us: f64,
    /// IK and the controller's limits, to joint targets.
    pub ik_us: f64,
    /// Setting the motor targets in the world.
    pub motors_us: f64,
    /// From the motor targets to the end of the first physics step that used them.
    pub physics_us: f64,
    /// From the line's arrival to the end of that physics step.
    pub total_us: f64,
    /// From the line's arrival to the tick's messages being written (absent when nothing
    /// records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded_us: Option<f64>,
    /// How late the control tick in which the sample's targets were first stepped had
    /// started against the wall clock; over one control period it overran (absent from
    /// recordings before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tick_late_us: Option<f64>,
}

/// `/joints`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct JointStateMsg {
    /// Control tick time (s of session time).
    pub t: f64,
    /// Joint names: arm joints, then finger joints, in config order; every other vector
    /// follows this order.
    pub names: Vec<String>,
    /// Measured joint positions (rad for revolute joints, m for prismatic ones).
    pub position: Vec<f64>,
    /// Measured joint velocities (rad/s or m/s); fingers have none recorded and read 0.
    pub velocity: Vec<f64>,
    /// Motor position targets.
    pub target: Vec<f64>,
    /// Estimated motor efforts (N·m or N): the PD motors' share, without the torque of the
    /// scene's gravity compensation.
    #[serde(default)]
    pub effort: Vec<f64>,
}

/// `/ball`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BallMsg {
    /// Control tick time (s of session time).
    pub t: f64,
    /// Ball centre in the world frame (m): the translation of `world_from_ball`.
    pub position: [f64; 3],
    /// The rotation of `world_from_ball`, quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// Linear velocity of the ball centre in the world frame (m/s).
    pub velocity: [f64; 3],
}

/// `/contacts`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ContactsMsg {
    /// Control tick time (s of session time).
    pub t: f64,
    /// Per finger (config order): it presses on the ball with more than
    /// [`crate::world::CONTACT_FORCE`].
    pub fingers: Vec<bool>,
    /// Normal force of each finger on the ball (N), from the last physics step's contact
    /// impulses.
    pub forces: Vec<f64>,
}
