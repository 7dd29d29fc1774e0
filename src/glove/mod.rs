//! The glove stage: what the glove's sensors read, in ADC counts as received and in SI units,
//! and the sensor profiles that convert one into the other.
//!
//! Body frame of the hand (the IMU on the back of the hand): x forward along the fingers, y to
//! the left, z up out of the back of the hand; at rest, palm down, it is aligned with the world
//! (Z up), so the accelerometer reads +1 g on z.

mod calibration;
mod csv;
mod procedure;
mod profile;
mod profile_file;
pub mod synthetic;

pub use calibration::{SensorCalibration, SensorCalibrationError, SensorCorrection};
pub use csv::{CsvError, RawStream, read_raw_csv, read_raw_stream, write_raw_csv};
pub use procedure::{Face, MIN_FACE_HOLD_S, ProcedureOptions, six_face_motion};
pub use profile::{AxisCalibration, NoiseModel, SensorProfile};
pub use profile_file::ProfileError;

use nalgebra::Vector3;

/// Where a raw read was taken: the firmware's calibration burst at power-up (hand at rest), or
/// the running loop.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// A read of the power-up calibration burst, hand at rest: estimators learn zero levels from it.
    Calibration,
    /// A read of the running loop.
    Run,
}

/// One read of the glove exactly as received: ADC (or digital IMU) counts per channel.
/// Channels a profile lacks (the 2010 glove's x/y gyro) read 0 and are ignored.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct RawSample {
    /// Sample time (s since the session started).
    pub t: f64,
    /// The device's own millisecond clock, where it sends one (the 2010 firmware's `millis()`).
    #[serde(default)]
    pub clock_ms: Option<u32>,
    /// Whether the read belongs to the calibration burst or to the running loop.
    pub phase: Phase,
    /// Gyro counts per sensor channel (the profile's `channel` maps them onto body axes); 0 on
    /// channels the glove lacks.
    pub gyro: [i32; 3],
    /// Accelerometer counts per sensor channel.
    pub accel: [i32; 3],
    /// Flex-sensor counts, one per channel (the 2010 glove: index, thumb).
    pub flex: Vec<i32>,
}

/// One sample in SI units: body-frame angular rate (rad/s), specific force (m/s², gravity
/// included: +9.81 on z at rest), flex readings (counts: flex sensors have no SI unit), and the
/// raw read it came from, since the 2010 estimator works on counts.
#[derive(Clone, Debug, PartialEq)]
pub struct GloveSample {
    /// Sample time (s since the session started), as in [`RawSample::t`].
    pub t: f64,
    /// Body-frame angular rate (rad/s); 0 on the axes the glove has no gyro for.
    pub gyro: Vector3<f64>,
    /// Body-frame specific force (m/s²), gravity included.
    pub accel: Vector3<f64>,
    /// Which gyro axes the glove has.
    pub gyro_axes: [bool; 3],
    /// Flex readings (counts, as `f64`), one per channel.
    pub flex: Vec<f64>,
    /// The raw read this sample was converted from.
    pub raw: RawSample,
}

/// Standard gravity (m/s²).
pub const G: f64 = 9.80665;
