//! Sensor profiles from TOML files: any IMU described by its datasheet's figures, so a user's
//! own glove needs no code.
//!
//! ```toml
//! name = "mpu6050"
//! source = "InvenSense MPU-6000/MPU-6050 Product Specification, rev. 3.4"
//! rate_hz = 200.0
//! bits = 16                    # word size of the counts; signed unless `signed = false`
//!
//! [gyro]
//! range_dps = 2000.0           # full scale, ± °/s
//! lsb_per_dps = 16.4           # counts per °/s
//! axes = ["+x", "+y", "+z"]    # the sensor channel (and sign) carrying body x, y, z
//! noise_dps_per_sqrt_hz = 0.005
//! offset_dps = 20.0            # zero-rate offset (1 σ of a part, or the datasheet's limit)
//!
//! [accel]
//! range_g = 8.0
//! lsb_per_g = 4096.0
//! axes = ["+x", "+y", "+z"]
//! noise_ug_per_sqrt_hz = 400.0
//! offset_mg = 50.0
//!
//! [flex]                        # optional: open-hand and fist readings per flex channel
//! open = [900.0, 1000.0]
//! closed = [3000.0, 2800.0]
//! ```
//!
//! Noise figures are spectral densities, as datasheets give them; the per-sample noise is that
//! times √(rate/2), the bandwidth of a part sampled at `rate_hz` with its filter at Nyquist.
//! They set the estimator's floors (it learns the glove's real noise at rest) and the synthetic
//! glove's errors. An axis entry is `"+x"`, `"-y"`, …; `"none"` for a missing axis (a gyro
//! with only z, as the 2010 glove's).

use std::path::Path;

use serde::Deserialize;

use super::{AxisCalibration, G, NoiseModel, SensorProfile};

/// Why a profile file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("profile {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Not TOML, or a field missing or of the wrong type.
    #[error("profile {path}: {source}")]
    Parse {
        /// The file.
        path: String,
        /// What the TOML reader said, with the line.
        #[source]
        source: toml::de::Error,
    },
    /// A value that cannot describe a sensor: a range or sensitivity not positive and finite,
    /// a rate outside 1–10 000 Hz, an axis named twice or not at all.
    #[error("profile {path}: {field} {problem}")]
    Invalid {
        /// The file.
        path: String,
        /// The field, as written in the file (`gyro.range_dps`).
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
}

/// The file as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    /// Where the figures come from (datasheet, revision): kept for people, not used.
    #[serde(default)]
    #[allow(dead_code)]
    source: Option<String>,
    rate_hz: f64,
    #[serde(default = "default_bits")]
    bits: u32,
    #[serde(default = "default_signed")]
    signed: bool,
    gyro: GyroFile,
    accel: AccelFile,
    #[serde(default)]
    flex: Option<FlexFile>,
}

fn default_bits() -> u32 {
    16
}

fn default_signed() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GyroFile {
    range_dps: f64,
    lsb_per_dps: f64,
    #[serde(default = "default_axes")]
    axes: [String; 3],
    #[serde(default)]
    noise_dps_per_sqrt_hz: f64,
    #[serde(default)]
    offset_dps: f64,
    /// Zero-rate level in counts (an analog part read by an ADC); 0 for a digital IMU.
    #[serde(default)]
    zero_counts: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AccelFile {
    range_g: f64,
    lsb_per_g: f64,
    #[serde(default = "default_axes")]
    axes: [String; 3],
    #[serde(default)]
    noise_ug_per_sqrt_hz: f64,
    #[serde(default)]
    offset_mg: f64,
    /// Sensitivity error (%, 1 σ).
    #[serde(default)]
    sensitivity_pct: f64,
    /// Zero-g level in counts (an analog part); 0 for a digital IMU.
    #[serde(default)]
    zero_counts: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FlexFile {
    open: Vec<f64>,
    closed: Vec<f64>,
}

fn default_axes() -> [String; 3] {
    ["+x", "+y", "+z"].map(String::from)
}

/// The datasheet profiles shipped in `assets/profiles/`, by name.
const SHIPPED: [(&str, &str); 4] = [
    (
        "mpu6050",
        include_str!("../../assets/profiles/mpu6050.toml"),
    ),
    ("bmi270", include_str!("../../assets/profiles/bmi270.toml")),
    (
        "lsm6dsox",
        include_str!("../../assets/profiles/lsm6dsox.toml"),
    ),
    (
        "icm42688",
        include_str!("../../assets/profiles/icm42688.toml"),
    ),
];

/// The shipped profile called `name`. Every shipped file parses (a unit test reads them all).
pub(super) fn shipped(name: &str) -> Option<SensorProfile> {
    let (_, text) = SHIPPED.iter().find(|(n, _)| *n == name)?;
    SensorProfile::from_toml(text, name).ok()
}

impl SensorProfile {
    /// Reads a profile file (see the module docs).
    pub fn load(path: &Path) -> Result<Self, ProfileError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Read {
            path: name.clone(),
            source,
        })?;
        Self::from_toml(&text, &name)
    }

    /// Parses a profile file's text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ProfileError> {
        let file: ProfileFile = toml::from_str(text).map_err(|source| ProfileError::Parse {
            path: origin.to_string(),
            source,
        })?;
        file.into_profile(origin)
    }
}

impl ProfileFile {
    fn into_profile(self, origin: &str) -> Result<SensorProfile, ProfileError> {
        let invalid = |field: &'static str, problem: String| ProfileError::Invalid {
            path: origin.to_string(),
            field,
            problem,
        };
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(invalid(
                    field,
                    format!("is {v}: it must be positive and finite"),
                ))
            }
        };
        let non_negative = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(invalid(field, format!("is {v}: it must be zero or more")))
            }
        };
        if self.name.trim().is_empty() {
            return Err(invalid("name", "is empty".into()));
        }
        let rate = positive("rate_hz", self.rate_hz)?;
        if !(1.0..=10_000.0).contains(&rate) {
            return Err(invalid(
                "rate_hz",
                format!("is {rate}: expected 1 to 10000 Hz"),
            ));
        }
        if !(2..=31).contains(&self.bits) {
            return Err(invalid(
                "bits",
                format!("is {}: expected 2 to 31", self.bits),
            ));
        }
        let deg = std::f64::consts::PI / 180.0;
        let gyro_range = positive("gyro.range_dps", self.gyro.range_dps)? * deg;
        let gyro_lsb = positive("gyro.lsb_per_dps", self.gyro.lsb_per_dps)? / deg;
        let accel_range = positive("accel.range_g", self.accel.range_g)? * G;
        let accel_lsb = positive("accel.lsb_per_g", self.accel.lsb_per_g)? / G;
        let gyro_zero = finite(&invalid, "gyro.zero_counts", self.gyro.zero_counts)?;
        let accel_zero = finite(&invalid, "accel.zero_counts", self.accel.zero_counts)?;
        let gyro = axes(&self.gyro.axes, gyro_zero, gyro_lsb, "gyro.axes", &invalid)?;
        let accel = axes(
            &self.accel.axes,
            accel_zero,
            accel_lsb,
            "accel.axes",
            &invalid,
        )?;
        if accel.iter().any(Option::is_none) {
            return Err(invalid(
                "accel.axes",
                "lacks an axis: the estimators need all three accelerometer axes".into(),
            ));
        }
        let (flex_open, flex_closed) = match self.flex {
            Some(f) => {
                if f.open.len() != f.closed.len()
                    || f.open.iter().chain(&f.closed).any(|v| !v.is_finite())
                {
                    return Err(invalid(
                        "flex",
                        "needs as many finite `closed` readings as `open` ones".into(),
                    ));
                }
                (f.open, f.closed)
            }
            None => (Vec::new(), Vec::new()),
        };
        let bandwidth = (rate / 2.0).sqrt();
        let noise = NoiseModel {
            gyro_noise: non_negative(
                "gyro.noise_dps_per_sqrt_hz",
                self.gyro.noise_dps_per_sqrt_hz,
            )? * deg
                * bandwidth,
            gyro_bias: non_negative("gyro.offset_dps", self.gyro.offset_dps)? * deg,
            gyro_bias_walk: 0.002 * deg,
            accel_noise: non_negative(
                "accel.noise_ug_per_sqrt_hz",
                self.accel.noise_ug_per_sqrt_hz,
            )? * 1e-6
                * G
                * bandwidth,
            accel_bias: non_negative("accel.offset_mg", self.accel.offset_mg)? * 1e-3 * G,
            accel_bias_walk: 0.0002,
            scale_error: non_negative("accel.sensitivity_pct", self.accel.sensitivity_pct)? / 100.0,
            flex_noise: 3.0,
            ..NoiseModel::NONE
        };
        Ok(SensorProfile {
            name: self.name,
            adc_bits: self.bits,
            signed: self.signed,
            vref: 0.0,
            gyro,
            accel,
            gyro_range,
            accel_range,
            flex_open,
            flex_closed,
            rate_hz: rate,
            calibration_reads: 0,
            calibration_hz: 0.0,
            noise,
        })
    }
}

fn finite(
    invalid: &impl Fn(&'static str, String) -> ProfileError,
    field: &'static str,
    v: f64,
) -> Result<f64, ProfileError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("is {v}")))
    }
}

/// The three body axes' calibrations from entries such as `"+x"`, `"-z"` or `"none"`.
fn axes(
    entries: &[String; 3],
    zero: f64,
    per_unit: f64,
    field: &'static str,
    invalid: &impl Fn(&'static str, String) -> ProfileError,
) -> Result<[Option<AxisCalibration>; 3], ProfileError> {
    let mut out = [None; 3];
    let mut used = [false; 3];
    for (body, entry) in entries.iter().enumerate() {
        let e = entry.trim();
        if e == "none" {
            continue;
        }
        let (sign, axis) = match e.as_bytes() {
            [b'+', a] => (1.0, *a),
            [b'-', a] => (-1.0, *a),
            _ => {
                return Err(invalid(
                    field,
                    format!("entry '{entry}': expected +x, -x, +y, -y, +z, -z or none"),
                ));
            }
        };
        let channel = match axis {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => {
                return Err(invalid(
                    field,
                    format!("entry '{entry}': the axis is x, y or z"),
                ));
            }
        };
        if std::mem::replace(&mut used[channel], true) {
            return Err(invalid(
                field,
                format!("names the sensor's {} axis twice", ["x", "y", "z"][channel]),
            ));
        }
        out[body] = Some(AxisCalibration {
            zero,
            per_unit,
            sign,
            channel,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MPU: &str = r#"
name = "test-part"
rate_hz = 200.0
[gyro]
range_dps = 2000.0
lsb_per_dps = 16.4
axes = ["-y", "+x", "+z"]
noise_dps_per_sqrt_hz = 0.005
offset_dps = 20.0
[accel]
range_g = 8.0
lsb_per_g = 4096.0
noise_ug_per_sqrt_hz = 400.0
offset_mg = 50.0
"#;

    #[test]
    fn a_file_gives_the_datasheet_figures_in_si() {
        let p = SensorProfile::from_toml(MPU, "mpu.toml").unwrap();
        assert_eq!(p.name, "test-part");
        let gx = p.gyro[0].unwrap();
        assert_eq!((gx.channel, gx.sign), (1, -1.0));
        assert!((gx.per_unit - 16.4 * 180.0 / std::f64::consts::PI).abs() < 1e-9);
        assert!((p.accel_range - 8.0 * G).abs() < 1e-12);
        // 400 µg/√Hz over 100 Hz: 4 mg = 0.039 m/s² per sample.
        assert!(
            (p.noise.accel_noise - 0.0392).abs() < 1e-3,
            "{}",
            p.noise.accel_noise
        );
        assert!((p.noise.gyro_bias.to_degrees() - 20.0).abs() < 1e-9);
        // The same figures as the built-in imu6 where they agree.
        let imu6 = SensorProfile::imu6();
        assert_eq!(
            p.accel[2].unwrap().per_unit,
            imu6.accel[2].unwrap().per_unit
        );
    }

    #[test]
    fn every_shipped_profile_parses_under_its_own_name() {
        for (name, text) in SHIPPED {
            let p = SensorProfile::from_toml(text, name).unwrap();
            assert_eq!(p.name, name);
            assert!(SensorProfile::NAMES.contains(&name));
            assert_eq!(SensorProfile::by_name(name), Some(p));
        }
    }

    #[test]
    fn a_profile_that_cannot_be_right_is_a_named_error() {
        let cases = [
            ("range_dps = 2000.0", "range_dps = 0.0", "gyro.range_dps"),
            ("lsb_per_g = 4096.0", "lsb_per_g = nan", "accel.lsb_per_g"),
            ("rate_hz = 200.0", "rate_hz = 0.5", "rate_hz"),
            (
                r#"axes = ["-y", "+x", "+z"]"#,
                r#"axes = ["-y", "+y", "+z"]"#,
                "gyro.axes",
            ),
            (
                r#"axes = ["-y", "+x", "+z"]"#,
                r#"axes = ["-y", "+w", "+z"]"#,
                "gyro.axes",
            ),
        ];
        for (from, to, field) in cases {
            let text = MPU.replace(from, to);
            let e = SensorProfile::from_toml(&text, "bad.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("bad.toml") && e.contains(field), "{to}: {e}");
        }
        // A missing accelerometer axis, a missing section, an unknown field.
        let no_axis = MPU.replace(
            "offset_mg = 50.0",
            "offset_mg = 50.0\naxes = [\"+x\", \"none\", \"+z\"]",
        );
        let e = SensorProfile::from_toml(&no_axis, "a.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("accel.axes"), "{e}");
        let no_gyro = MPU
            .split("[accel]")
            .nth(1)
            .map(|a| format!("name = \"x\"\nrate_hz = 100.0\n[accel]{a}"))
            .unwrap();
        let e = SensorProfile::from_toml(&no_gyro, "b.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.toml") && e.contains("gyro"), "{e}");
        let typo = MPU.replace("offset_dps", "ofset_dps");
        let e = SensorProfile::from_toml(&typo, "c.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ofset_dps"), "{e}");
    }
}
