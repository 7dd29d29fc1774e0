//! A glove's own sensor calibration: the corrections `glovetwin glove calibrate` fits from the
//! six-face procedure, saved as TOML (`glove.toml`) and applied to every sample after the
//! profile's counts → SI conversion.
//!
//! Each sensor is corrected as `corrected = matrix · (measured − offset)`: `offset` removes the
//! zero-g / zero-rate offset, `matrix` undoes scale and cross-axis errors together (its diagonal
//! is 1/scale, its off-diagonal terms the cross-axis coupling). A datasheet part is off by up
//! to ±20 mg, ±0.5 °/s, ±0.5 % and ±2 % there; what a file may hold is bounded well beyond
//! that ([`MAX_SCALE_ERROR`], [`MAX_CROSS_AXIS`], …), so that a wrong or crafted file is
//! refused instead of bending every pose.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::{G, GloveSample};

/// Largest scale correction a calibration may hold (fraction): 20 %, forty times a datasheet's
/// sensitivity tolerance.
pub const MAX_SCALE_ERROR: f64 = 0.2;
/// Largest cross-axis term (fraction): 10 %, five times a datasheet's ±2 %.
pub const MAX_CROSS_AXIS: f64 = 0.1;
/// Largest accelerometer offset (m/s²): 0.2 g, ten times a datasheet's ±20 mg.
pub const MAX_ACCEL_OFFSET: f64 = 0.2 * G;
/// Largest gyro offset (rad/s): 10 °/s, twenty times a datasheet's ±0.5 °/s.
pub const MAX_GYRO_OFFSET: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The correction of one three-axis sensor: `corrected = matrix · (measured − offset)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorCorrection {
    /// Offset removed first (m/s² or rad/s), body axes x, y, z.
    pub offset: [f64; 3],
    /// Rows of the 3 × 3 correction matrix.
    pub matrix: [[f64; 3]; 3],
}

impl SensorCorrection {
    /// No correction.
    pub const IDENTITY: Self = Self {
        offset: [0.0; 3],
        matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// From an offset and a matrix.
    pub fn new(offset: Vector3<f64>, matrix: Matrix3<f64>) -> Self {
        Self {
            offset: offset.into(),
            matrix: std::array::from_fn(|r| std::array::from_fn(|c| matrix[(r, c)])),
        }
    }

    /// The offset as a vector.
    pub fn offset(&self) -> Vector3<f64> {
        Vector3::from(self.offset)
    }

    /// The matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.matrix[r][c])
    }

    /// `matrix · (measured − offset)`.
    pub fn apply(&self, measured: &Vector3<f64>) -> Vector3<f64> {
        self.matrix() * (measured - self.offset())
    }

    fn check(&self, sensor: &'static str, max_offset: f64) -> Result<(), SensorCalibrationError> {
        let bad = |what: String, value: f64| SensorCalibrationError::Implausible {
            sensor,
            what,
            value,
        };
        for (i, &o) in self.offset.iter().enumerate() {
            if !(o.is_finite() && o.abs() <= max_offset) {
                return Err(bad(format!("offset[{i}] (limit ±{max_offset:.3})"), o));
            }
        }
        for (r, row) in self.matrix.iter().enumerate() {
            for (c, &m) in row.iter().enumerate() {
                let (dev, limit) = if r == c {
                    (m - 1.0, MAX_SCALE_ERROR)
                } else {
                    (m, MAX_CROSS_AXIS)
                };
                if !(m.is_finite() && dev.abs() <= limit) {
                    let what = format!("matrix[{r}][{c}] (limit {} ± {limit})", u8::from(r == c));
                    return Err(bad(what, m));
                }
            }
        }
        Ok(())
    }
}

/// What one glove's sensors need, fitted for one sensor profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorCalibration {
    /// The sensor profile the fit was made through: a calibration only means something on the
    /// counts → SI conversion it was fitted on.
    pub profile: String,
    /// Accelerometer correction (offset in m/s²).
    pub accel: SensorCorrection,
    /// Gyro correction (offset in rad/s); on a glove without x/y gyros only z is corrected.
    pub gyro: SensorCorrection,
}

/// A calibration file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SensorCalibrationError {
    /// The file could not be read.
    #[error("cannot read calibration {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not a calibration (TOML syntax, missing or unknown fields, wrong types).
    #[error("calibration {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside what any glove of its kind needs.
    #[error("{sensor} {what} is {value}: no glove is that far off; refusing the calibration")]
    Implausible {
        /// `accel` or `gyro`.
        sensor: &'static str,
        /// Which value, with its limit.
        what: String,
        /// The value found.
        value: f64,
    },
    /// Fitted for another sensor profile.
    #[error("the calibration was fitted for profile '{fitted}', the glove reads as '{glove}'")]
    WrongProfile {
        /// The profile named in the file.
        fitted: String,
        /// The glove's profile.
        glove: String,
    },
}

impl SensorCalibration {
    /// No correction, for `profile`.
    pub fn identity(profile: &str) -> Self {
        Self {
            profile: profile.into(),
            accel: SensorCorrection::IDENTITY,
            gyro: SensorCorrection::IDENTITY,
        }
    }

    /// Refuses values no glove needs (see the module docs).
    pub fn validate(&self) -> Result<(), SensorCalibrationError> {
        self.accel.check("accel", MAX_ACCEL_OFFSET)?;
        self.gyro.check("gyro", MAX_GYRO_OFFSET)
    }

    /// Refuses a calibration fitted through another profile than `profile`.
    pub fn check_profile(&self, profile: &str) -> Result<(), SensorCalibrationError> {
        if self.profile != profile {
            return Err(SensorCalibrationError::WrongProfile {
                fitted: self.profile.clone(),
                glove: profile.into(),
            });
        }
        Ok(())
    }

    /// Parses and validates a calibration's TOML; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SensorCalibrationError> {
        let c: Self = toml::from_str(text).map_err(|e| SensorCalibrationError::Parse {
            path: origin.into(),
            message: e.message().to_string(),
        })?;
        c.validate()?;
        Ok(c)
    }

    /// Reads a calibration file (bounded like every TOML input).
    pub fn load(path: &Path) -> Result<Self, SensorCalibrationError> {
        let origin = path.display().to_string();
        let text = crate::lines::read_text(path, crate::lines::MAX_TOML_BYTES).map_err(|e| {
            SensorCalibrationError::Read {
                path: origin.clone(),
                source: e,
            }
        })?;
        Self::from_toml(&text, &origin)
    }

    /// The calibration as TOML, after a comment header (`notes`, one per line).
    pub fn to_toml(&self, notes: &[String]) -> String {
        let mut s = String::from(
            "# glovetwin glove calibration: corrected = matrix · (measured − offset)\n",
        );
        for n in notes {
            s.push_str(&format!("# {n}\n"));
        }
        // Serialising plain numbers, strings and arrays cannot fail.
        s.push_str(&toml::to_string(self).unwrap_or_default());
        s
    }

    /// The sample with its readings corrected; gyro axes the glove lacks stay 0.
    pub fn apply(&self, s: &GloveSample) -> GloveSample {
        let mut out = s.clone();
        out.accel = self.accel.apply(&s.accel);
        let gyro = self.gyro.apply(&s.gyro);
        out.gyro = Vector3::from_fn(|i, _| if s.gyro_axes[i] { gyro[i] } else { 0.0 });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_toml_and_refuses_wild_values() {
        let mut c = SensorCalibration::identity("imu6");
        c.accel.offset = [0.1, -0.2, 0.05];
        c.gyro.matrix[0][1] = 0.01;
        let text = c.to_toml(&["a note".into()]);
        assert_eq!(SensorCalibration::from_toml(&text, "t").unwrap(), c);
        c.accel.matrix[2][2] = 1.5;
        let e = SensorCalibration::from_toml(&c.to_toml(&[]), "t").unwrap_err();
        assert!(e.to_string().contains("matrix[2][2]"), "{e}");
        c.accel.matrix[2][2] = f64::NAN;
        assert!(c.validate().is_err());
        let e = SensorCalibration::from_toml("profile = 'imu6'\nextra = 1\n", "t").unwrap_err();
        assert!(matches!(e, SensorCalibrationError::Parse { .. }), "{e}");
        assert!(c.check_profile("seed2010").is_err());
    }

    #[test]
    fn apply_corrects_offset_then_matrix_and_keeps_missing_axes_zero() {
        let mut c = SensorCalibration::identity("seed2010");
        c.accel.offset = [0.0, 0.0, 0.5];
        c.accel.matrix[2][2] = 0.5;
        c.gyro.offset = [0.1, 0.1, 0.1];
        let profile = super::super::SensorProfile::seed2010();
        let raw = super::super::RawSample {
            t: 0.0,
            clock_ms: None,
            phase: super::super::Phase::Run,
            gyro: [0; 3],
            accel: [0; 3],
            flex: vec![],
        };
        let mut s = profile.to_si(&raw);
        s.accel = Vector3::new(0.0, 0.0, 2.5);
        s.gyro = Vector3::new(0.0, 0.0, 0.3);
        let out = c.apply(&s);
        assert!((out.accel.z - 1.0).abs() < 1e-12);
        assert_eq!(out.gyro.x, 0.0);
        assert!((out.gyro.z - 0.2).abs() < 1e-12);
    }
}
