//! glovetwin's own JSON messages: written by the recorder, read back by replay and evaluation.

use serde::{Deserialize, Serialize};

use crate::glove::RawSample;

/// `/glove/raw`: the glove input exactly as received.
pub type GloveRaw = RawSample;

/// `/glove/truth`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandTruthMsg {
    pub t: f64,
    pub position: [f64; 3],
    /// Quaternion x, y, z, w.
    pub orientation: [f64; 4],
    pub grip: f64,
}

/// `/hand/estimate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandEstimateMsg {
    pub t: f64,
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    pub velocity: [f64; 3],
    pub still: bool,
    pub zupt: bool,
    pub calibrated: bool,
}

/// `/grip`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripMsg {
    pub t: f64,
    pub value: f64,
    pub channels: Vec<f64>,
    pub closed: bool,
    pub clutch: bool,
}

/// `/ik`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkMsg {
    pub t: f64,
    pub converged: bool,
    pub position_error: f64,
    pub rotation_error: f64,
    pub iterations: usize,
    pub restarts: usize,
    /// Wall time of this control tick's glove → estimator → mapping → IK work (µs): the loop
    /// latency from the newest glove sample to the joint command.
    #[serde(default)]
    pub compute_us: f64,
}

/// `/joints`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointStateMsg {
    pub t: f64,
    pub names: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    /// Motor position targets.
    pub target: Vec<f64>,
    /// Estimated motor efforts (N·m or N).
    #[serde(default)]
    pub effort: Vec<f64>,
}

/// `/ball`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallMsg {
    pub t: f64,
    pub position: [f64; 3],
    pub orientation: [f64; 4],
    pub velocity: [f64; 3],
}

/// `/contacts`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactsMsg {
    pub t: f64,
    pub fingers: Vec<bool>,
    pub forces: Vec<f64>,
}
