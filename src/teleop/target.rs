//! What the teleop stage hands the robot stage besides the tool pose: how much each axis of
//! the target matters, and the gripper command. Plain data, defined here (upstream of the
//! robot) so that scripts and the glove mapping name their targets without importing the arm.

/// Per-axis weights of the pose error, expressed in the target's frame: a position-only target
/// has zero rotation weights; a top-down grasp that does not care about yaw has a zero weight
/// on the rotation about the tool's z axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IkWeights {
    /// Weights of the x, y, z position errors, in the target frame.
    pub position: [f64; 3],
    /// Weights of the rotation errors about the target frame's x, y, z axes.
    pub rotation: [f64; 3],
}

impl IkWeights {
    /// Position and orientation both matter.
    pub const FULL: Self = Self {
        position: [1.0; 3],
        rotation: [1.0; 3],
    };
    /// Only the position matters.
    pub const POSITION_ONLY: Self = Self {
        position: [1.0; 3],
        rotation: [0.0; 3],
    };
}

impl Default for IkWeights {
    fn default() -> Self {
        Self::FULL
    }
}

/// The gripper command of one control tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GripperCommand {
    /// Fingers apart.
    Open,
    /// Fingers together (on the ball: pressing with the motors' effort).
    Closed,
}
