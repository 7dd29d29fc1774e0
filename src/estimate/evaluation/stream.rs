//! `glove estimate`: a logged raw glove stream → hand poses per sample, with either estimator,
//! live (causal) or offline (whole stream), and a comparison against a truth file.

use std::io::{BufRead, Write};

use nalgebra::Vector3;
use serde::Serialize;

use super::accuracy::Mode;
use crate::estimate::seed_firmware::format_line;
use crate::estimate::{
    Estimator, EstimatorKind, FullEstimator, FullOptions, GripCalibration, GripEstimator,
    HandEstimate, SeedEstimator, estimate_offline,
};
use crate::glove::{Phase, RawSample, SensorCalibration, SensorProfile};

/// One output row.
#[derive(Clone, Debug, Serialize)]
pub struct PoseRow {
    /// The hand estimate after this sample.
    pub estimate: HandEstimate,
    /// The grip (0 open – 1 closed).
    pub grip: f64,
    /// The 2010 firmware's printed line for this sample (`seed` only).
    pub serial: Option<String>,
}

/// Estimates every loop sample of a raw stream (calibration reads feed the estimator but get no
/// row), each sample corrected by the glove's own `calibration` where there is one (the seed
/// estimator works on counts and does not see it).
pub fn estimate_stream(
    raw: &[RawSample],
    profile: &SensorProfile,
    calibration: Option<&SensorCalibration>,
    kind: EstimatorKind,
    mode: Mode,
) -> Vec<PoseRow> {
    let samples: Vec<_> = raw
        .iter()
        .map(|r| {
            let s = profile.to_si(r);
            calibration.map(|c| c.apply(&s)).unwrap_or(s)
        })
        .collect();
    let mut grip = GripEstimator::new(GripCalibration {
        open: profile.flex_open.clone(),
        closed: profile.flex_closed.clone(),
    });
    let estimates: Vec<(HandEstimate, Option<String>)> = match (kind, mode) {
        (EstimatorKind::Full, Mode::Offline) => {
            estimate_offline(&samples, FullOptions::for_profile(profile))
                .into_iter()
                .map(|e| (e, None))
                .collect()
        }
        (EstimatorKind::Full, Mode::Live) => {
            let mut e = FullEstimator::new(FullOptions::for_profile(profile));
            samples.iter().map(|s| (e.update(s), None)).collect()
        }
        (EstimatorKind::Seed, _) => {
            let mut e = SeedEstimator::new(profile);
            samples
                .iter()
                .map(|s| {
                    let est = e.update(s);
                    let line = if s.raw.phase == Phase::Run && est.calibrated {
                        e.last_output().map(format_line)
                    } else {
                        None
                    };
                    (est, line)
                })
                .collect()
        }
    };
    samples
        .iter()
        .zip(estimates)
        .filter(|(s, _)| s.raw.phase == Phase::Run)
        .map(|(s, (estimate, serial))| PoseRow {
            grip: grip.update(s.t, &s.flex).value,
            estimate,
            serial,
        })
        .collect()
}

/// How many samples of a stream read at the end of a sensor's range, where the estimate
/// cannot be right.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Saturation {
    /// Samples with a gyro axis at its full scale.
    pub gyro: usize,
    /// Samples with an accelerometer axis at its full scale.
    pub accel: usize,
}

/// Counts the saturated samples of `raw` (see [`SensorProfile::saturated`]).
pub fn saturation(raw: &[RawSample], profile: &SensorProfile) -> Saturation {
    raw.iter().fold(Saturation::default(), |mut n, r| {
        let (g, a) = profile.saturated(r);
        n.gyro += usize::from(g);
        n.accel += usize::from(a);
        n
    })
}

/// Writes the rows as CSV: time, position (m), orientation (quaternion xyzw and yaw/pitch/roll,
/// rad), velocity (m/s), grip, still flag.
pub fn write_poses(mut w: impl Write, rows: &[PoseRow]) -> std::io::Result<()> {
    writeln!(
        w,
        "t,x,y,z,qx,qy,qz,qw,yaw,pitch,roll,vx,vy,vz,grip,still,position_sigma,position_reliable"
    )?;
    for r in rows {
        let e = &r.estimate;
        let q = e.orientation.coords;
        let (roll, pitch, yaw) = e.orientation.euler_angles();
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.t,
            e.position.x,
            e.position.y,
            e.position.z,
            q.x,
            q.y,
            q.z,
            q.w,
            yaw,
            pitch,
            roll,
            e.velocity.x,
            e.velocity.y,
            e.velocity.z,
            r.grip,
            u8::from(e.still),
            e.position_sigma.map_or(String::new(), |v| v.to_string()),
            u8::from(e.position_reliable)
        )?;
    }
    Ok(())
}

/// One row of a truth file (the fixture's `.truth.csv`).
#[derive(Clone, Debug)]
pub struct TruthRow {
    /// Time (s).
    pub t: f64,
    /// True hand position (m).
    pub position: Vector3<f64>,
    /// True yaw (°).
    pub yaw_deg: f64,
}

/// What is wrong with a truth file.
#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// The file could not be read.
    #[error("{origin}: {source}")]
    Io {
        /// The file.
        origin: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A row has too few fields.
    #[error("{origin}:{line}: {fields} fields, expected at least 6")]
    Fields {
        /// The file.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// Fields found.
        fields: usize,
    },
    /// A field is not a number.
    #[error("{origin}:{line}: field {field} '{text}': {source}")]
    Number {
        /// The file.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The field as written.
        text: String,
        /// Why it is not a number.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A field parses but is not finite (`inf`, `NaN`), or a line is not text.
    #[error("{origin}:{line}: {message}")]
    Bad {
        /// The file.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file holds no data rows: there is nothing to compare against.
    #[error("{origin}: no truth rows (expected t_s,segment,x_m,y_m,z_m,yaw_deg after a header)")]
    Empty {
        /// The file.
        origin: String,
    },
}

/// Longest truth line accepted (bytes).
const MAX_TRUTH_LINE: usize = 4096;

/// Reads `t_s,segment,x_m,y_m,z_m,yaw_deg,...` rows; the first line is a header.
pub fn read_truth(reader: impl BufRead, origin: &str) -> Result<Vec<TruthRow>, TruthError> {
    let mut out = Vec::new();
    for (i, line) in crate::lines::bounded_lines(reader, MAX_TRUTH_LINE).enumerate() {
        let line = line.map_err(|source| match source.kind() {
            std::io::ErrorKind::InvalidData => TruthError::Bad {
                origin: origin.to_string(),
                line: i + 1,
                message: source.to_string(),
            },
            _ => TruthError::Io {
                origin: origin.to_string(),
                source,
            },
        })?;
        let line = line.trim();
        if i == 0 || line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 6 {
            return Err(TruthError::Fields {
                origin: origin.to_string(),
                line: i + 1,
                fields: f.len(),
            });
        }
        let num = |k: usize| {
            let v = f[k]
                .trim()
                .parse::<f64>()
                .map_err(|source| TruthError::Number {
                    origin: origin.to_string(),
                    line: i + 1,
                    field: k + 1,
                    text: f[k].to_string(),
                    source,
                })?;
            if !v.is_finite() {
                return Err(TruthError::Bad {
                    origin: origin.to_string(),
                    line: i + 1,
                    message: format!("field {} is {v}: every value must be finite", k + 1),
                });
            }
            Ok(v)
        };
        out.push(TruthRow {
            t: num(0)?,
            position: Vector3::new(num(2)?, num(3)?, num(4)?),
            yaw_deg: num(5)?,
        });
    }
    if out.is_empty() {
        return Err(TruthError::Empty {
            origin: origin.to_string(),
        });
    }
    Ok(out)
}

/// Estimates against a truth file.
#[derive(Clone, Debug, Serialize)]
pub struct TruthComparison {
    /// Truth rows compared (each with the estimate nearest in time).
    pub rows: usize,
    /// Position error, RMS (cm).
    pub position_rms_cm: f64,
    /// Largest position error (cm).
    pub position_max_cm: f64,
    /// Position error at the last truth row (cm).
    pub final_position_error_cm: f64,
    /// Yaw error, RMS (°).
    pub yaw_rms_deg: f64,
    /// Largest step of the estimate between two of its rows beyond the truth's over the same
    /// interval (cm): what a teleop target would lunge by.
    pub max_step_cm: f64,
}

/// Compares estimates with truth rows, each truth row matched to the estimate nearest in time.
pub fn compare_truth(rows: &[PoseRow], truth: &[TruthRow]) -> TruthComparison {
    // Estimates by time, searched per truth row: O((n + m) log n). A scan per row took 13.5 s
    // for 50,000 rows and over a minute for 200,000.
    let mut by_time: Vec<(f64, usize)> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (r.estimate.t, i))
        .collect();
    by_time.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest = |t: f64| -> Option<&PoseRow> {
        let k = by_time.partition_point(|&(rt, _)| rt < t);
        let candidates = [k.checked_sub(1), Some(k)];
        let best = candidates
            .into_iter()
            .flatten()
            .filter_map(|k| by_time.get(k))
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))?;
        Some(&rows[best.1])
    };
    let (mut sq, mut max, mut yaw_sq, mut n, mut last) = (0.0, 0.0f64, 0.0, 0usize, 0.0);
    for t in truth {
        let Some(r) = nearest(t.t) else {
            continue;
        };
        let e = (r.estimate.position - t.position).norm() * 100.0;
        let yaw = r.estimate.orientation.euler_angles().2.to_degrees();
        let dyaw = (yaw - t.yaw_deg + 180.0).rem_euclid(360.0) - 180.0;
        sq += e * e;
        yaw_sq += dyaw * dyaw;
        max = max.max(e);
        last = e;
        n += 1;
    }
    let n_f = n.max(1) as f64;
    TruthComparison {
        rows: n,
        position_rms_cm: (sq / n_f).sqrt(),
        position_max_cm: max,
        final_position_error_cm: last,
        yaw_rms_deg: (yaw_sq / n_f).sqrt(),
        max_step_cm: max_step_cm(rows, &by_time, truth),
    }
}

/// Largest step between consecutive calibrated estimates (in time order) beyond the truth's,
/// each estimate matched to the truth row nearest in time (cm).
fn max_step_cm(rows: &[PoseRow], by_time: &[(f64, usize)], truth: &[TruthRow]) -> f64 {
    let mut sorted: Vec<&TruthRow> = truth.iter().collect();
    sorted.sort_by(|a, b| a.t.total_cmp(&b.t));
    let nearest = |t: f64| -> Option<Vector3<f64>> {
        let k = sorted.partition_point(|r| r.t < t);
        [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter_map(|k| sorted.get(k))
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .map(|r| r.position)
    };
    by_time
        .windows(2)
        .filter_map(|pair| {
            let (a, b) = (&rows[pair[0].1].estimate, &rows[pair[1].1].estimate);
            if !a.calibrated {
                return None;
            }
            let truth_step = nearest(b.t)? - nearest(a.t)?;
            Some(((b.position - a.position) - truth_step).norm() * 100.0)
        })
        .fold(0.0, f64::max)
}
