//! The glove stage: what the glove's sensors read, in ADC counts as received and in SI units,
//! and the sensor profiles that convert one into the other.
//!
//! Body frame of the hand (the IMU on the back of the hand): x forward along the fingers, y to
//! the left, z up out of the back of the hand; at rest, palm down, it is aligned with the world
//! (Z up), so the accelerometer reads +1 g on z.

mod csv;
mod profile;
pub mod synthetic;

pub use csv::{CsvError, RawStream, read_raw_csv, read_raw_stream, write_raw_csv};
pub use profile::{AxisCalibration, NoiseModel, SensorProfile};

use nalgebra::Vector3;

/// Where a raw read was taken: the firmware's calibration burst at power-up (hand at rest), or
/// the running loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Calibration,
    Run,
}

/// One read of the glove exactly as received: ADC (or digital IMU) counts per channel.
/// Channels a profile lacks (the 2010 glove's x/y gyro) read 0 and are ignored.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RawSample {
    /// Sample time (s since the session started).
    pub t: f64,
    /// The device's own millisecond clock, where it sends one (the 2010 firmware's `millis()`).
    #[serde(default)]
    pub clock_ms: Option<u32>,
    pub phase: Phase,
    pub gyro: [i32; 3],
    pub accel: [i32; 3],
    pub flex: Vec<i32>,
}

/// One sample in SI units: body-frame angular rate (rad/s), specific force (m/s², gravity
/// included: +9.81 on z at rest), flex readings (counts: flex sensors have no SI unit), and the
/// raw read it came from, since the 2010 estimator works on counts.
#[derive(Clone, Debug, PartialEq)]
pub struct GloveSample {
    pub t: f64,
    pub gyro: Vector3<f64>,
    pub accel: Vector3<f64>,
    /// Which gyro axes the glove has.
    pub gyro_axes: [bool; 3],
    pub flex: Vec<f64>,
    pub raw: RawSample,
}

/// Standard gravity (m/s²).
pub const G: f64 = 9.80665;
