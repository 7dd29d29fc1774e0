//! The inertial-estimate stage: glove samples → hand pose (orientation + position relative to
//! where the session started) and grip.
//!
//! Two estimators behind one interface, chosen by name: `seed`, the 2010 firmware reproduced
//! as the baseline, and `full`, a 3D strapdown filter with tilt correction, gyro-bias
//! estimation and zero-velocity updates. Both run live (causal, sample by sample); `full` also
//! has an offline mode that may use the whole stream.

pub mod calibrate;
pub mod evaluation;
mod full;
mod grip;
mod offline;
mod offline_vqf;
mod seed;
pub mod seed_firmware;
mod seed_glove;
mod zupt;

pub use full::{FullEstimator, FullOptions};
pub use grip::{GripCalibration, GripCalibrationError, GripEstimate, GripEstimator};
pub use offline::estimate_offline;
pub use seed::SeedEstimator;
pub use seed_glove::{printed_lines, wire_lines};

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::glove::{GloveSample, SensorProfile};

/// The hand as an estimator sees it, in the session's start frame (gravity-aligned, yaw of the
/// hand at the start, origin where the hand started).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandEstimate {
    /// Time of the sample this was estimated at (s).
    pub t: f64,
    /// `start_from_hand` position (m).
    pub position: Vector3<f64>,
    /// `start_from_hand` rotation.
    #[serde(serialize_with = "serialize_quat")]
    pub orientation: UnitQuaternion<f64>,
    /// Velocity in the start frame (m/s).
    pub velocity: Vector3<f64>,
    /// The hand is judged still (no motion).
    pub still: bool,
    /// A zero-velocity update was applied at this sample.
    pub zupt: bool,
    /// Calibration is done; before that the pose is the start pose.
    pub calibrated: bool,
    /// The estimator's own position uncertainty (m, 1σ), grown since the last rest; `None`
    /// from estimators without an error model (the 2010 firmware).
    pub position_sigma: Option<f64>,
    /// Heading uncertainty (rad, 1σ), growing since the start.
    pub heading_sigma: Option<f64>,
    /// The position can be followed: false while a motion has gone on so long without a rest
    /// that its uncertainty outgrew a reach (the position then holds where it was, and the next
    /// rest re-anchors it there). Estimators without an error model always say true.
    pub position_reliable: bool,
}

fn serialize_quat<S: serde::Serializer>(q: &UnitQuaternion<f64>, s: S) -> Result<S::Ok, S::Error> {
    let c = q.coords;
    serde::Serialize::serialize(&[c.x, c.y, c.z, c.w], s)
}

impl HandEstimate {
    /// The start pose at time `t`: identity, at the origin, still, not yet calibrated; what
    /// estimators report while they calibrate.
    pub fn at_start(t: f64) -> Self {
        Self {
            t,
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            still: true,
            zupt: false,
            calibrated: false,
            position_sigma: None,
            heading_sigma: None,
            position_reliable: true,
        }
    }
}

/// One estimator, fed one sample at a time.
pub trait Estimator: Send {
    /// The estimator's name, as [`EstimatorKind::name`] gives it.
    fn name(&self) -> &'static str;
    /// Takes the next sample (in time order) and returns the hand at its time.
    fn update(&mut self, sample: &GloveSample) -> HandEstimate;
}

/// Which estimator turns glove samples into a hand pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorKind {
    /// The 2010 firmware, faithfully: planar, dead bands, gravity leaks in under tilt.
    Seed,
    /// 3D strapdown with tilt correction, gyro-bias estimation and ZUPT.
    Full,
}

/// A name that is not an estimator's.
#[derive(Debug, thiserror::Error)]
#[error("unknown estimator '{0}' (known: seed, full)")]
pub struct UnknownEstimator(pub String);

impl std::str::FromStr for EstimatorKind {
    type Err = UnknownEstimator;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "seed" => Ok(Self::Seed),
            "full" => Ok(Self::Full),
            _ => Err(UnknownEstimator(s.to_string())),
        }
    }
}

impl EstimatorKind {
    /// The names [`EstimatorKind::name`] gives, in declaration order.
    pub const NAMES: &'static [&'static str] = &["seed", "full"];

    /// A fresh estimator of this kind for `profile`.
    pub fn build(self, profile: &SensorProfile) -> Box<dyn Estimator> {
        match self {
            Self::Seed => Box::new(SeedEstimator::new(profile)),
            Self::Full => Box::new(FullEstimator::new(FullOptions::for_profile(profile))),
        }
    }

    /// The estimator's name, as on the command line and in recordings.
    pub fn name(self) -> &'static str {
        match self {
            Self::Seed => "seed",
            Self::Full => "full",
        }
    }
}
