//! `seed`: the 2010 firmware as an [`Estimator`]. The algorithm itself, in f32 as on the AVR, is
//! in [`super::seed_firmware`]; this adapts glove samples to it.
//!
//! The firmware works on 10-bit counts of the 2010 board. A stream from that board is passed
//! through as received; a stream from another profile is first expressed as the counts the 2010
//! board would have read for the same motion (its gyro z and accelerometer, quantised and
//! clipped), so the baseline can run on any glove's data. Calibration uses the stream's
//! calibration burst, or the first 500 samples if it has none (the hand must rest then).
//! The output is planar: yaw from the single gyro, x/y/z from the projected accelerometer.

use nalgebra::{UnitQuaternion, Vector3};

use super::seed_firmware::{SeedFirmware, SeedOptions, SeedOutput, SeedRaw};
use super::{Estimator, HandEstimate};
use crate::glove::{GloveSample, Phase, SensorProfile};

/// Reads the firmware averages at start-up.
pub const CALIBRATION_READS: usize = 500;

/// The 2010 firmware (`seed`) as an [`Estimator`]: planar, on the 2010 board's counts, with
/// the firmware's f32 arithmetic and quirks.
pub struct SeedEstimator {
    firmware: SeedFirmware,
    native: bool,
    seed_profile: SensorProfile,
    calibration: Vec<SeedRaw>,
    burst_seen: bool,
    calibrated: bool,
    last: Option<SeedOutput>,
}

impl SeedEstimator {
    /// For a stream read through `profile`; the firmware quirks as printed (the projection
    /// matrix starts at zero).
    pub fn new(profile: &SensorProfile) -> Self {
        Self::with_options(
            profile,
            SeedOptions {
                zero_matrix_start: true,
            },
        )
    }

    /// As [`SeedEstimator::new`], with the firmware quirks chosen by `options`.
    pub fn with_options(profile: &SensorProfile, options: SeedOptions) -> Self {
        Self {
            firmware: SeedFirmware::new(options),
            native: profile.name == "seed2010",
            seed_profile: SensorProfile::seed2010(),
            calibration: Vec::new(),
            burst_seen: false,
            calibrated: false,
            last: None,
        }
    }

    fn to_seed_raw(&self, s: &GloveSample) -> SeedRaw {
        let millis = s.raw.clock_ms.unwrap_or((s.t.max(0.0) * 1000.0) as u32);
        let clamp = |c: i32| c.clamp(0, 1023) as u16;
        let (gyro, accel) = if self.native {
            (s.raw.gyro, s.raw.accel)
        } else {
            self.seed_profile.quantise(&s.gyro, &s.accel)
        };
        let flex = |i: usize| s.raw.flex.get(i).copied().map(clamp).unwrap_or(0);
        SeedRaw {
            millis,
            gyro_z: clamp(gyro[2]),
            ax: clamp(accel[0]),
            ay: clamp(accel[1]),
            az: clamp(accel[2]),
            flex_index: flex(0),
            flex_thumb: flex(1),
        }
    }

    fn finish_calibration(&mut self) {
        if !self.calibrated && !self.calibration.is_empty() {
            // Only an empty set fails, and it is not empty here.
            self.calibrated = self.firmware.calibrate(&self.calibration).is_ok();
        }
    }
}

impl SeedEstimator {
    /// The firmware's own output for the last loop pass (what it would have printed).
    pub fn last_output(&self) -> Option<&SeedOutput> {
        self.last.as_ref()
    }
}

impl Estimator for SeedEstimator {
    fn name(&self) -> &'static str {
        "seed"
    }

    fn update(&mut self, s: &GloveSample) -> HandEstimate {
        let raw = self.to_seed_raw(s);
        if !self.calibrated {
            let burst = s.raw.phase == Phase::Calibration;
            if burst {
                self.burst_seen = true;
                self.calibration.push(raw);
                return HandEstimate::at_start(s.t);
            }
            if !self.burst_seen {
                // No power-up burst in this stream: the first reads of the loop, at rest.
                self.calibration.push(raw);
                if self.calibration.len() >= CALIBRATION_READS {
                    self.finish_calibration();
                }
                return HandEstimate::at_start(s.t);
            }
            self.finish_calibration();
        }
        let out = self.firmware.step(&raw);
        self.last = Some(out);
        let p = out.position_cm.map(|c| c as f64 / 100.0);
        HandEstimate {
            t: s.t,
            position: Vector3::new(p[0], p[1], p[2]),
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), out.angle as f64),
            velocity: Vector3::new(
                out.velocity[0] as f64,
                out.velocity[1] as f64,
                out.velocity[2] as f64,
            ),
            still: out.still_count.iter().all(|&c| c >= 5) && out.rate == 0.0,
            zupt: false,
            calibrated: true,
            position_sigma: None,
            heading_sigma: None,
            position_reliable: true,
        }
    }
}
