//! Sensor profiles: how counts become SI units, what each sensor's range and noise are.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{G, GloveSample, RawSample};

/// One body axis of a sensor: `value = sign × (counts[channel] − zero) / per_unit`. `channel`
/// and `sign` map a sensor mounted another way round onto the hand's body axes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisCalibration {
    /// The reading (counts, fractional) of a zero value: zero rate, zero g.
    pub zero: f64,
    /// Counts per SI unit (per rad/s, per m/s²).
    pub per_unit: f64,
    /// +1, or −1 for a sensor axis that points against its body axis.
    pub sign: f64,
    /// Which of the sensor's three raw channels carries this body axis.
    pub channel: usize,
}

impl AxisCalibration {
    /// Counts → SI (rad/s or m/s²) on this body axis.
    pub fn to_si(&self, counts: i32) -> f64 {
        self.sign * (counts as f64 - self.zero) / self.per_unit
    }

    /// SI → counts, neither clipped nor quantised (see [`SensorProfile::quantise`] for what the
    /// converter actually gives).
    pub fn to_counts(&self, value: f64) -> f64 {
        self.zero + self.sign * value * self.per_unit
    }

    /// An analog sensor read by an ADC: zero level and sensitivity in volts.
    pub fn analog(adc_bits: u32, vref: f64, zero_volts: f64, volts_per_unit: f64) -> Self {
        let counts_per_volt = (1u64 << adc_bits) as f64 / vref;
        Self {
            zero: zero_volts * counts_per_volt,
            per_unit: volts_per_unit * counts_per_volt,
            sign: 1.0,
            channel: 0,
        }
    }
}

/// White noise, biases and scale errors of a sensor set, per axis (1 σ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// White noise of each sample (rad/s).
    pub gyro_noise: f64,
    /// Turn-on bias (rad/s), constant over a session.
    pub gyro_bias: f64,
    /// Bias random walk (rad/s per √s).
    pub gyro_bias_walk: f64,
    /// White noise of each accelerometer sample (m/s²).
    pub accel_noise: f64,
    /// Residual accelerometer bias after the user's calibration (m/s²).
    pub accel_bias: f64,
    /// Accelerometer bias random walk (m/s² per √s).
    pub accel_bias_walk: f64,
    /// Scale-factor error (fraction).
    pub scale_error: f64,
    /// Flex-sensor noise (counts).
    pub flex_noise: f64,
    /// Cross-axis sensitivity (fraction, σ of each off-diagonal term), gyro and accelerometer.
    #[serde(default)]
    pub cross_axis: f64,
    /// Gyro-bias change over the warm-up (rad/s), reached with a 60 s time constant.
    #[serde(default)]
    pub gyro_warmup: f64,
    /// Sample-time jitter (s): each read lands up to ± this off its nominal time.
    #[serde(default)]
    pub time_jitter: f64,
}

impl NoiseModel {
    /// A perfect sensor set: no noise, bias or scale error (synthetic streams with noise off).
    pub const NONE: Self = Self {
        gyro_noise: 0.0,
        gyro_bias: 0.0,
        gyro_bias_walk: 0.0,
        accel_noise: 0.0,
        accel_bias: 0.0,
        accel_bias_walk: 0.0,
        scale_error: 0.0,
        flex_noise: 0.0,
        cross_axis: 0.0,
        gyro_warmup: 0.0,
        time_jitter: 0.0,
    };

    /// Every term times `k`: a glove `k` times worse (or better) than this one.
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            gyro_noise: self.gyro_noise * k,
            gyro_bias: self.gyro_bias * k,
            gyro_bias_walk: self.gyro_bias_walk * k,
            accel_noise: self.accel_noise * k,
            accel_bias: self.accel_bias * k,
            accel_bias_walk: self.accel_bias_walk * k,
            scale_error: self.scale_error * k,
            flex_noise: self.flex_noise * k,
            cross_axis: self.cross_axis * k,
            gyro_warmup: self.gyro_warmup * k,
            time_jitter: self.time_jitter * k,
        }
    }
}

/// A glove's sensors: how to read them and how they misbehave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorProfile {
    /// The profile's name, as [`SensorProfile::by_name`] takes it and raw files record it.
    pub name: String,
    /// Converter resolution and full scale (a digital IMU: its word size, counts are signed).
    pub adc_bits: u32,
    /// Counts are signed (a digital IMU, centred on 0) rather than 0 … 2^bits − 1 (an ADC).
    pub signed: bool,
    /// ADC reference voltage (V): full scale; 0 for a digital IMU.
    pub vref: f64,
    /// `None` for an axis the glove lacks.
    pub gyro: [Option<AxisCalibration>; 3],
    /// Accelerometer calibration per body axis (x, y, z); `None` for an axis the glove lacks.
    pub accel: [Option<AxisCalibration>; 3],
    /// Sensor output range (rad/s, m/s²): readings clip there.
    pub gyro_range: f64,
    /// Accelerometer range (m/s²): specific force clips at ± this.
    pub accel_range: f64,
    /// Flex readings (counts) with the hand open and in a fist, per channel.
    pub flex_open: Vec<f64>,
    /// Flex readings (counts) with the hand in a fist, per channel.
    pub flex_closed: Vec<f64>,
    /// Loop sample rate (Hz).
    pub rate_hz: f64,
    /// Calibration burst at power-up: this many reads at `calibration_hz` (0: none).
    pub calibration_reads: usize,
    /// Read rate of the calibration burst (Hz).
    pub calibration_hz: f64,
    /// How the sensors err: applied by the synthetic glove, not undone by [`SensorProfile::to_si`].
    pub noise: NoiseModel,
}

impl SensorProfile {
    /// The 2010 glove: LISY300AL yaw gyro (3.3 mV per °/s, ±300 °/s, zero rate at Vs/2) and
    /// ADXL335 accelerometer (0.33 V/g, zero-g at Vs/2, clipping at ±3.6 g), both at Vs = 3.3 V,
    /// read by the Arduino's 10-bit ADC at 5 V; two flex sensors (index, thumb). About 15
    /// loop passes per second (printing at 9600 baud paces the loop), after a 500-read
    /// calibration burst at ~2.2 kHz in `setup()`.
    pub fn seed2010() -> Self {
        let gyro = AxisCalibration::analog(10, 5.0, 1.65, 0.0033 * 180.0 / std::f64::consts::PI);
        let accel = AxisCalibration::analog(10, 5.0, 1.65, 0.33 / G);
        Self {
            name: "seed2010".into(),
            adc_bits: 10,
            signed: false,
            vref: 5.0,
            gyro: [None, None, Some(AxisCalibration { channel: 2, ..gyro })],
            accel: [0, 1, 2].map(|channel| Some(AxisCalibration { channel, ..accel })),
            gyro_range: 300f64.to_radians(),
            accel_range: 3.6 * G,
            // The display program's ranges (index 0…750, thumb 250…655) span more than a real
            // hand gives; these are the fixture's open and closed readings.
            flex_open: vec![330.0, 280.0],
            flex_closed: vec![700.0, 600.0],
            rate_hz: 15.74,
            calibration_reads: 500,
            calibration_hz: 2212.0,
            noise: NoiseModel {
                gyro_noise: 0.3f64.to_radians(),
                gyro_bias: 2f64.to_radians(),
                gyro_bias_walk: 0.02f64.to_radians(),
                accel_noise: 0.03,
                accel_bias: 0.05,
                accel_bias_walk: 0.001,
                scale_error: 0.02,
                flex_noise: 1.0,
                cross_axis: 0.0,
                gyro_warmup: 0.0,
                time_jitter: 0.0,
            },
        }
    }

    /// A modern 6-axis IMU glove (ICM-42688-class: 16-bit, ±2000 °/s at 16.4 LSB/(°/s),
    /// ±8 g at 4096 LSB/g) sampled at 200 Hz, with two 12-bit flex channels. Noise as
    /// datasheets give it, accelerometer bias after a six-position calibration.
    pub fn imu6() -> Self {
        let gyro = AxisCalibration {
            zero: 0.0,
            per_unit: 16.4 * 180.0 / std::f64::consts::PI,
            sign: 1.0,
            channel: 0,
        };
        let accel = AxisCalibration {
            zero: 0.0,
            per_unit: 4096.0 / G,
            sign: 1.0,
            channel: 0,
        };
        Self {
            name: "imu6".into(),
            adc_bits: 16,
            signed: true,
            vref: 0.0,
            gyro: [0, 1, 2].map(|channel| Some(AxisCalibration { channel, ..gyro })),
            accel: [0, 1, 2].map(|channel| Some(AxisCalibration { channel, ..accel })),
            gyro_range: 2000f64.to_radians(),
            accel_range: 8.0 * G,
            flex_open: vec![900.0, 1000.0],
            flex_closed: vec![3000.0, 2800.0],
            rate_hz: 200.0,
            calibration_reads: 0,
            calibration_hz: 0.0,
            noise: NoiseModel {
                gyro_noise: 0.05f64.to_radians(),
                gyro_bias: 0.5f64.to_radians(),
                gyro_bias_walk: 0.002f64.to_radians(),
                accel_noise: 0.007,
                accel_bias: 0.005,
                accel_bias_walk: 0.0002,
                scale_error: 0.003,
                flex_noise: 3.0,
                cross_axis: 0.0,
                gyro_warmup: 0.0,
                time_jitter: 0.0,
            },
        }
    }

    /// `imu6` as a datasheet specifies the part, uncalibrated (ICM-42688-class; each error's
    /// σ is half its datasheet limit, so 95 % of gloves fall within it): gyro zero-rate offset
    /// ±0.5 °/s, sensitivity ±0.5 %, cross-axis ±2 %, accelerometer zero-g offset ±20 mg,
    /// noise 2.8 mdps/√Hz and 70 µg/√Hz over a 100 Hz bandwidth, a gyro-bias warm-up of
    /// 0.05 °/s (5 °C at 0.01 °/s per °C), sample-time jitter ±0.3 ms.
    pub fn imu6_datasheet() -> Self {
        let mut p = Self::imu6();
        p.name = "imu6-datasheet".into();
        p.noise = NoiseModel {
            gyro_noise: (0.0028f64 * 10.0).to_radians(),
            gyro_bias: 0.25f64.to_radians(),
            gyro_bias_walk: 0.002f64.to_radians(),
            accel_noise: 70e-6 * 10.0 * G,
            accel_bias: 0.010 * G,
            accel_bias_walk: 0.0002,
            scale_error: 0.0025,
            flex_noise: 3.0,
            cross_axis: 0.01,
            gyro_warmup: 0.05f64.to_radians(),
            time_jitter: 0.0003,
        };
        p
    }

    /// What an SI-unit stream is read through (glovetwin's raw format with SI columns): counts
    /// of 10⁻⁶ rad/s and 10⁻⁶ m/s² on the body axes, ±1000 of each. The part behind it is not
    /// known: its noise figures are a datasheet-grade MEMS part's (`imu6-datasheet`'s), which
    /// only set floors, since the estimator learns the glove's own noise at rest.
    pub fn si() -> Self {
        let axis = AxisCalibration {
            zero: 0.0,
            per_unit: super::csv::SI_COUNTS_PER_UNIT,
            sign: 1.0,
            channel: 0,
        };
        let axes = [0, 1, 2].map(|channel| Some(AxisCalibration { channel, ..axis }));
        Self {
            name: "si".into(),
            adc_bits: 31,
            gyro: axes,
            accel: axes,
            gyro_range: super::csv::SI_LIMIT,
            accel_range: super::csv::SI_LIMIT,
            noise: Self::imu6_datasheet().noise,
            ..Self::imu6()
        }
    }

    /// The profile called `name` (`seed2010`, alias `seed`, `imu6`, `imu6-datasheet`, `si`, or
    /// one of the datasheet profiles in `assets/profiles/`); `None` for any other.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "seed2010" | "seed" => Some(Self::seed2010()),
            "imu6" => Some(Self::imu6()),
            "imu6-datasheet" => Some(Self::imu6_datasheet()),
            "si" => Some(Self::si()),
            _ => super::profile_file::shipped(name),
        }
    }

    /// The names [`SensorProfile::by_name`] knows (the `seed` alias aside): the three built
    /// in, then the datasheet profiles shipped in `assets/profiles/`.
    pub const NAMES: [&str; 8] = [
        "seed2010",
        "imu6",
        "imu6-datasheet",
        "si",
        "mpu6050",
        "bmi270",
        "lsm6dsox",
        "icm42688",
    ];

    /// Which sensors of `raw` read at the end of their range (gyro, accelerometer): the
    /// converter's limit or the part's full scale, where the true value may be anywhere beyond.
    pub fn saturated(&self, raw: &RawSample) -> (bool, bool) {
        let (lo, hi) = self.count_range();
        let clipped = |cals: &[Option<AxisCalibration>; 3], counts: &[i32; 3], range: f64| {
            cals.iter().flatten().any(|cal| {
                let c = counts[cal.channel.min(2)];
                // Full scale in counts, either sign; within a count of it (or past it) is at it.
                let (a, b) = (cal.to_counts(range), cal.to_counts(-range));
                let c = c as f64;
                c <= lo as f64 || c >= hi as f64 || c >= a.max(b) - 1.0 || c <= a.min(b) + 1.0
            })
        };
        (
            clipped(&self.gyro, &raw.gyro, self.gyro_range),
            clipped(&self.accel, &raw.accel, self.accel_range),
        )
    }

    /// Which body axes (x, y, z) have a gyro: the 2010 glove has only z.
    pub fn gyro_axes(&self) -> [bool; 3] {
        self.gyro.map(|a| a.is_some())
    }

    /// The count range of the converter.
    pub fn count_range(&self) -> (i32, i32) {
        if self.signed {
            (-(1 << (self.adc_bits - 1)), (1 << (self.adc_bits - 1)) - 1)
        } else {
            (0, (1 << self.adc_bits) - 1)
        }
    }

    /// Counts → SI.
    pub fn to_si(&self, raw: &RawSample) -> GloveSample {
        let read = |cal: &Option<AxisCalibration>, counts: &[i32; 3]| {
            cal.map(|a| a.to_si(counts[a.channel.min(2)]))
                .unwrap_or(0.0)
        };
        let g = |i: usize| read(&self.gyro[i], &raw.gyro);
        let a = |i: usize| read(&self.accel[i], &raw.accel);
        GloveSample {
            t: raw.t,
            gyro: Vector3::new(g(0), g(1), g(2)),
            accel: Vector3::new(a(0), a(1), a(2)),
            gyro_axes: self.gyro_axes(),
            flex: raw.flex.iter().map(|&c| c as f64).collect(),
            raw: raw.clone(),
        }
    }

    /// SI → counts, as the sensor and converter would produce them: range clipping, then
    /// quantisation to whole counts (an ADC truncates; a digital IMU rounds), then the
    /// converter's own limits.
    pub fn quantise(&self, gyro: &Vector3<f64>, accel: &Vector3<f64>) -> ([i32; 3], [i32; 3]) {
        let (lo, hi) = self.count_range();
        let q = |cal: &AxisCalibration, v: f64, range: f64| -> i32 {
            let c = cal.to_counts(v.clamp(-range, range));
            let c = if self.signed { c.round() } else { c.floor() };
            (c as i64).clamp(lo as i64, hi as i64) as i32
        };
        let mut gyro_counts = [0; 3];
        let mut accel_counts = [0; 3];
        for i in 0..3 {
            if let Some(cal) = &self.gyro[i] {
                gyro_counts[cal.channel.min(2)] = q(cal, gyro[i], self.gyro_range);
            }
            if let Some(cal) = &self.accel[i] {
                accel_counts[cal.channel.min(2)] = q(cal, accel[i], self.accel_range);
            }
        }
        (gyro_counts, accel_counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_profile_matches_the_2010_hardware_figures() {
        let p = SensorProfile::seed2010();
        let gz = p.gyro[2].unwrap_or_else(|| panic!("z gyro"));
        // Zero rate at Vs/2 = 1.65 V → 337.9 counts; 3.3 mV per °/s → 0.676 counts per °/s.
        assert!((gz.zero - 337.92).abs() < 0.01);
        assert!((gz.per_unit * 1f64.to_radians() - 0.6758).abs() < 1e-3);
        // At rest the accelerometer's z reads +1 g: 337.9 + 67.6 = 405.5, truncated by the ADC
        // to 405, and the zero levels to 337, as the fixture shows.
        let (gyro, accel) = p.quantise(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G));
        assert_eq!(accel, [337, 337, 405]);
        assert_eq!(gyro[2], 337);
        assert!(p.gyro[0].is_none() && p.gyro[1].is_none());
        // ±3.6 g clipping.
        let (_, clipped) = p.quantise(&Vector3::zeros(), &Vector3::new(100.0, -100.0, 0.0));
        assert_eq!(clipped[0], (337.92f64 + 3.6 * 67.58).floor() as i32);
    }

    #[test]
    fn axis_mapping_puts_a_rotated_sensor_on_the_body_axes() {
        // The IMU mounted turned 90° about z: body x is its −y, body y its x.
        let mut p = SensorProfile::imu6();
        for cals in [&mut p.gyro, &mut p.accel] {
            let base = cals[0].unwrap_or_else(|| panic!("axis"));
            cals[0] = Some(AxisCalibration {
                channel: 1,
                sign: -1.0,
                ..base
            });
            cals[1] = Some(AxisCalibration {
                channel: 0,
                sign: 1.0,
                ..base
            });
        }
        let (g, a) = p.quantise(&Vector3::new(1.0, 0.0, 0.0), &Vector3::new(0.0, 2.0, 9.0));
        assert!(
            g[1] < 0 && g[0] == 0,
            "body x rate reads on the sensor's −y: {g:?}"
        );
        assert!(
            a[0] > 0 && a[1] == 0,
            "body y force reads on the sensor's x: {a:?}"
        );
        let s = p.to_si(&RawSample {
            t: 0.0,
            clock_ms: None,
            phase: super::super::Phase::Run,
            gyro: g,
            accel: a,
            flex: vec![],
        });
        assert!((s.gyro - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-2);
        assert!((s.accel - Vector3::new(0.0, 2.0, 9.0)).norm() < 1e-2);
    }

    #[test]
    fn counts_and_si_round_trip_within_one_count() {
        for p in [SensorProfile::seed2010(), SensorProfile::imu6()] {
            let gyro = Vector3::new(0.3, -1.2, 2.0);
            let accel = Vector3::new(1.0, -3.0, 9.0);
            let (g, a) = p.quantise(&gyro, &accel);
            let raw = RawSample {
                t: 0.0,
                clock_ms: None,
                phase: super::super::Phase::Run,
                gyro: g,
                accel: a,
                flex: vec![0, 0],
            };
            let s = p.to_si(&raw);
            for i in 0..3 {
                if let Some(cal) = p.gyro[i] {
                    assert!(
                        (s.gyro[i] - gyro[i]).abs() <= 1.0 / cal.per_unit + 1e-12,
                        "{} gyro {i}",
                        p.name
                    );
                }
                let cal = p.accel[i].unwrap_or_else(|| panic!("accel axis"));
                assert!(
                    (s.accel[i] - accel[i]).abs() <= 1.0 / cal.per_unit + 1e-12,
                    "{} accel {i}",
                    p.name
                );
            }
        }
    }
}
