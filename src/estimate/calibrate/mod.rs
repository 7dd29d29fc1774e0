//! The glove's own calibration, fitted from a recording of the six-face procedure
//! ([`crate::glove::six_face_motion`]): accelerometer offset, scale and cross-axis from the faces,
//! gyro offset from the holds, gyro scale and cross-axis from the turns between them.
//!
//! - Holds: runs where both sensors are quiet (standard deviation over a 0.3 s window under
//!   half the estimator's stillness thresholds, rate under 2 °/s plus the gyro threshold).
//! - Accelerometer (the six-position method): on faces ±j, the j reading is `±g·A_jj + b_j`, so
//!   `b_j` is their mean and the j-th column of `A` is their difference over 2g; the correction
//!   is `A⁻¹`. Offsets and scales come from the on-axis readings only, which a face set down
//!   off square by ε changes by 1 − cos ε (1.5e-4 at 1°): they hold on a glove. The cross-axis
//!   terms take each face as square: a face 1° off reads as 1.7 % of cross-axis, the size of
//!   the errors they correct, so they are only as good as the faces are flat.
//! - Gyro: see the `gyro` module. It uses the gravity directions the corrected accelerometer gives, so
//!   it inherits the faces' flatness the same way.
//!
//! Gravity is taken as standard (9.80665 m/s²); local gravity differs by up to 0.3 %, which
//! scales the accelerometer by as much and changes no angle.

mod gyro;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::FullOptions;
use crate::glove::synthetic::{SyntheticOptions, generate};
use crate::glove::{Face, MIN_FACE_HOLD_S, ProcedureOptions, six_face_motion};
use crate::glove::{
    G, GloveSample, SensorCalibration, SensorCalibrationError, SensorCorrection, SensorProfile,
};

/// How much of each end of a hold gives the zero-rate offset next to a turn (s).
pub const EDGE_RATE_S: f64 = 1.0;

/// Window over which a sample's quietness is judged (s).
const QUIET_WINDOW_S: f64 = 0.3;
/// Quiet runs shorter than this are not holds at all (s): a pause in the middle of a turn.
const MIN_HOLD_S: f64 = 0.5;
/// A hold is not on a face when gravity reads further than this from every body axis (°).
pub const MAX_OFF_FACE_DEG: f64 = 20.0;
/// A hold whose gravity direction moved by more than this between its first and last third
/// was not still (°), unless the sensor's noise explains it.
pub const MAX_HOLD_DRIFT_DEG: f64 = 0.5;

/// What is wrong with a hold, for the fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum HoldProblem {
    /// Shorter than [`MIN_FACE_HOLD_S`]: not used for the faces.
    TooShort,
    /// The glove moved while it seemed still: gravity turned by this much (°).
    Moved(f64),
    /// Not resting on a face: gravity this far from the nearest axis (°).
    OffFace(f64),
    /// Another hold on the same face, squarer on it, was used.
    Repeated,
}

impl std::fmt::Display for HoldProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooShort => write!(f, "too short (under {MIN_FACE_HOLD_S} s)"),
            Self::Moved(d) => write!(f, "moved while still ({d:.2}°)"),
            Self::OffFace(d) => write!(f, "not on a face ({d:.1}° off)"),
            Self::Repeated => write!(f, "face repeated; the squarest hold on it is used"),
        }
    }
}

/// One hold found in the recording.
#[derive(Clone, Debug, Serialize)]
pub struct Hold {
    /// Start and end (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// The face it rests on (the nearest one).
    pub face: Face,
    /// How far gravity reads from that face's axis (°): how square the hold sits on it.
    pub off_face_deg: f64,
    /// Mean specific force (m/s², as measured).
    pub mean_accel: [f64; 3],
    /// Mean rate (rad/s, as measured).
    pub mean_gyro: [f64; 3],
    /// Mean rate over its first and last [`EDGE_RATE_S`] (rad/s): the zero-rate offset just
    /// after and just before a turn, which the bias's walk and warm-up have moved from the
    /// hold's mean.
    #[serde(skip)]
    edge_gyro: [Vector3<f64>; 2],
    /// Why the faces' fit does not use it, if it does not.
    pub problem: Option<HoldProblem>,
    #[serde(skip)]
    first: usize,
    #[serde(skip)]
    last: usize,
}

impl Hold {
    fn accel(&self) -> Vector3<f64> {
        Vector3::from(self.mean_accel)
    }
    fn gyro(&self) -> Vector3<f64> {
        Vector3::from(self.mean_gyro)
    }
}

/// A fitted calibration and how well it fits.
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationFit {
    /// The corrections.
    pub calibration: SensorCalibration,
    /// Every hold found, with what the fit made of it.
    pub holds: Vec<Hold>,
    /// Largest | |corrected force| − g | over the faces used (mg).
    pub accel_residual_mg: f64,
    /// Turns between holds the gyro fit used.
    pub turns: usize,
    /// Whether gyro scale and cross-axis were fitted (a glove without x/y gyros: offset only).
    pub gyro_matrix_fitted: bool,
    /// RMS error of the gravity direction predicted across the turns, before and after the gyro
    /// correction (°).
    pub turn_error_before_deg: f64,
    /// After.
    pub turn_error_after_deg: f64,
}

/// Why no calibration could be fitted.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The profile has no three-axis accelerometer.
    #[error(
        "the six-face calibration needs a three-axis accelerometer; profile '{profile}' has none"
    )]
    NoAccelerometer {
        /// The profile's name.
        profile: String,
    },
    /// Faces without a usable hold.
    #[error("no usable hold on face(s) {}: rest the glove on each of its six faces for at least {MIN_FACE_HOLD_S} s", list(.missing))]
    MissingFaces {
        /// The faces missing.
        missing: Vec<Face>,
        /// Every hold found.
        holds: Vec<Hold>,
    },
    /// The fit gave values no glove has.
    #[error("the fit is implausible (is this a recording of the six-face procedure?): {source}{}", suspect_text(.holds, *.suspect))]
    Implausible {
        /// What was implausible.
        #[source]
        source: SensorCalibrationError,
        /// Every hold found, with what the fit made of each.
        holds: Vec<Hold>,
        /// The used hold that sat least square on its face (index into `holds`): the likeliest
        /// to have broken the fit.
        suspect: Option<usize>,
    },
}

fn suspect_text(holds: &[Hold], suspect: Option<usize>) -> String {
    suspect.and_then(|i| holds.get(i)).map_or(String::new(), |h| {
        format!(
            "; the hold least square on its face is {:.2}–{:.2} s on {} ({:.1}° off it): set the glove down flat on that face and record again",
            h.start,
            h.end,
            h.face.name(),
            h.off_face_deg
        )
    })
}

fn list(faces: &[Face]) -> String {
    faces
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Fits a calibration for `profile` from the samples of a six-face procedure (SI, as the
/// profile converts them).
pub fn fit(samples: &[GloveSample], profile: &SensorProfile) -> Result<CalibrationFit, FitError> {
    if profile.accel.iter().any(Option::is_none) {
        return Err(FitError::NoAccelerometer {
            profile: profile.name.clone(),
        });
    }
    let mut holds = find_holds(samples, &FullOptions::for_profile(profile));
    let faces = pick_faces(&mut holds);
    let missing: Vec<Face> = Face::ALL
        .into_iter()
        .filter(|f| faces[face_index(*f)].is_none())
        .collect();
    if !missing.is_empty() {
        return Err(FitError::MissingFaces { missing, holds });
    }
    let on = |f: Face| {
        faces[face_index(f)]
            .map(|i| holds[i].accel())
            .unwrap_or_default()
    };
    let (accel, accel_residual_mg) = fit_accel(&on);
    let full_gyro = profile.gyro.iter().all(Option::is_some);
    let usable: Vec<&Hold> = holds
        .iter()
        .filter(|h| !matches!(h.problem, Some(HoldProblem::Moved(_))))
        .collect();
    let gyro_offset = weighted_rate(&usable);
    let turns: Vec<gyro::Turn> = usable
        .windows(2)
        .map(|w| gyro::Turn {
            samples: &samples[w[0].last..=w[1].first],
            bias: (w[0].edge_gyro[1] + w[1].edge_gyro[0]) * 0.5,
            up_before: accel.apply(&w[0].accel()).normalize(),
            up_after: accel.apply(&w[1].accel()).normalize(),
        })
        .collect();
    let before = gyro::rms_error_deg(&turns, &Matrix3::identity());
    let matrix = if full_gyro {
        gyro::fit_matrix(&turns)
    } else {
        Matrix3::identity()
    };
    let calibration = SensorCalibration {
        profile: profile.name.clone(),
        accel,
        gyro: SensorCorrection::new(gyro_offset, matrix),
    };
    if let Err(source) = calibration.validate() {
        let suspect = faces
            .iter()
            .flatten()
            .copied()
            .max_by(|&a, &b| holds[a].off_face_deg.total_cmp(&holds[b].off_face_deg));
        return Err(FitError::Implausible {
            source,
            holds,
            suspect,
        });
    }
    Ok(CalibrationFit {
        calibration,
        accel_residual_mg,
        turns: turns.len(),
        gyro_matrix_fitted: full_gyro,
        turn_error_before_deg: before,
        turn_error_after_deg: gyro::rms_error_deg(&turns, &matrix),
        holds,
    })
}

/// A synthetic glove's own calibration: it performs the six-face procedure (the same seed is
/// the same glove, errors and all) and the fit is made from that, as a user would at a desk.
pub fn fit_synthetic(
    profile: &SensorProfile,
    options: SyntheticOptions,
) -> Result<CalibrationFit, FitError> {
    let session = generate(
        &six_face_motion(ProcedureOptions::default()),
        profile,
        options,
    );
    fit(&session.samples, profile)
}

fn face_index(f: Face) -> usize {
    let (axis, sign) = f.axis();
    axis * 2 + usize::from(sign < 0.0)
}

/// The six-position method (see the module docs), and the largest magnitude residual (mg).
fn fit_accel(on: &dyn Fn(Face) -> Vector3<f64>) -> (SensorCorrection, f64) {
    let mut offset = Vector3::zeros();
    let mut a = Matrix3::zeros();
    for j in 0..3 {
        let plus = on(Face::ALL[j * 2]);
        let minus = on(Face::ALL[j * 2 + 1]);
        offset[j] = (plus[j] + minus[j]) / 2.0;
        a.set_column(j, &((plus - minus) / (2.0 * G)));
    }
    let matrix = a.try_inverse().unwrap_or_else(Matrix3::identity);
    let correction = SensorCorrection::new(offset, matrix);
    let residual = Face::ALL
        .iter()
        .map(|&f| (correction.apply(&on(f)).norm() - G).abs() / G * 1000.0)
        .fold(0.0, f64::max);
    (correction, residual)
}

/// Duration-weighted mean rate of the holds.
fn weighted_rate(holds: &[&Hold]) -> Vector3<f64> {
    let total: f64 = holds.iter().map(|h| h.end - h.start).sum();
    if total <= 0.0 {
        return Vector3::zeros();
    }
    holds
        .iter()
        .map(|h| h.gyro() * (h.end - h.start))
        .sum::<Vector3<f64>>()
        / total
}

/// The squarest sound hold on each face (indices into `holds`, by [`face_index`]); marks the
/// others `Repeated`. Squarest, not longest: the start rest is often the longest hold and
/// often not set down at all (a glove held at 15° read as its `+z` face and broke the fit),
/// while every sound hold is already long enough to average the noise out.
fn pick_faces(holds: &mut [Hold]) -> [Option<usize>; 6] {
    let mut best: [Option<usize>; 6] = [None; 6];
    for (i, h) in holds.iter().enumerate() {
        if h.problem.is_some() {
            continue;
        }
        let slot = &mut best[face_index(h.face)];
        let squarer = slot.is_none_or(|b| h.off_face_deg < holds[b].off_face_deg);
        if squarer {
            *slot = Some(i);
        }
    }
    for (i, h) in holds.iter_mut().enumerate() {
        if h.problem.is_none() && !best.contains(&Some(i)) {
            h.problem = Some(HoldProblem::Repeated);
        }
    }
    best
}

/// Per-sample quietness over a centred window, from running sums (O(n)): the spread of each
/// sensor (the root of its covariance's trace) and the mean rate.
fn quiet_samples(samples: &[GloveSample], o: &FullOptions) -> Vec<bool> {
    let n = samples.len();
    // Running sums of accel (3), |accel|², gyro (3), |gyro|².
    let mut sums = vec![[0.0f64; 8]; n + 1];
    for (i, s) in samples.iter().enumerate() {
        let mut next = sums[i];
        for k in 0..3 {
            next[k] += s.accel[k];
            next[4 + k] += s.gyro[k];
        }
        next[3] += s.accel.norm_squared();
        next[7] += s.gyro.norm_squared();
        sums[i + 1] = next;
    }
    let (mut lo, mut hi) = (0, 0);
    (0..n)
        .map(|i| {
            let t = samples[i].t;
            // Out-of-order times must not make the window empty.
            hi = hi.max(i + 1);
            while hi < n && samples[hi].t <= t + QUIET_WINDOW_S / 2.0 {
                hi += 1;
            }
            while samples[lo].t < t - QUIET_WINDOW_S / 2.0 {
                lo += 1;
            }
            let k = (hi - lo) as f64;
            let d: [f64; 8] = std::array::from_fn(|c| (sums[hi][c] - sums[lo][c]) / k);
            k >= 3.0 && quiet(&d, o)
        })
        .collect()
}

/// Whether a window is quiet, from its means of accel (3), |accel|², gyro (3), |gyro|²: each
/// sensor's spread (the root of its covariance's trace) under half the estimator's stillness
/// threshold, and the mean rate under 2 °/s plus the gyro threshold (an uncalibrated gyro's
/// offset reads as a rate).
fn quiet(d: &[f64; 8], o: &FullOptions) -> bool {
    let spread = |m: &[f64], m2: f64| (m2 - m.iter().map(|x| x * x).sum::<f64>()).max(0.0).sqrt();
    let rate = d[4..7].iter().map(|x| x * x).sum::<f64>().sqrt();
    spread(&d[0..3], d[3]) < o.still_accel / 2.0
        && spread(&d[4..7], d[7]) < o.still_gyro / 2.0
        && rate < 2f64.to_radians() + o.still_gyro
}

/// The face a run of samples rests on, if it is quiet (by the same test as the holds) and
/// within [`MAX_OFF_FACE_DEG`] of a face.
pub fn resting_face<'a>(
    samples: impl IntoIterator<Item = &'a GloveSample>,
    o: &FullOptions,
) -> Option<Face> {
    let (mut d, mut n) = ([0.0f64; 8], 0usize);
    for s in samples {
        for k in 0..3 {
            d[k] += s.accel[k];
            d[4 + k] += s.gyro[k];
        }
        d[3] += s.accel.norm_squared();
        d[7] += s.gyro.norm_squared();
        n += 1;
    }
    if n < 3 {
        return None;
    }
    let d = d.map(|x| x / n as f64);
    let (face, off) = Face::nearest(&Vector3::new(d[0], d[1], d[2]));
    (quiet(&d, o) && off.to_degrees() <= MAX_OFF_FACE_DEG).then_some(face)
}

/// The holds in the recording: quiet runs of at least [`MIN_HOLD_S`], each judged.
fn find_holds(samples: &[GloveSample], o: &FullOptions) -> Vec<Hold> {
    let quiet = quiet_samples(samples, o);
    let mut holds = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if !quiet[i] {
            i += 1;
            continue;
        }
        let first = i;
        while i < samples.len() && quiet[i] {
            i += 1;
        }
        let last = i - 1;
        if samples[last].t - samples[first].t >= MIN_HOLD_S {
            holds.push(judge_hold(samples, first, last, o));
        }
    }
    holds
}

fn judge_hold(samples: &[GloveSample], first: usize, last: usize, o: &FullOptions) -> Hold {
    let run = &samples[first..=last];
    let mean = |r: &[GloveSample], f: fn(&GloveSample) -> Vector3<f64>| {
        r.iter().map(f).sum::<Vector3<f64>>() / r.len().max(1) as f64
    };
    let accel = mean(run, |s| s.accel);
    let third = (run.len() / 3).max(1);
    let early = mean(&run[..third], |s| s.accel);
    let late = mean(&run[run.len() - third..], |s| s.accel);
    let drift = early.angle(&late).to_degrees();
    // What noise alone moves a third's mean direction by, four times over.
    let noise = (4.0 * o.still_accel / G / (third as f64).sqrt()).to_degrees();
    let (face, off) = Face::nearest(&accel);
    let off = off.to_degrees();
    let (start, end) = (samples[first].t, samples[last].t);
    let problem = if drift > MAX_HOLD_DRIFT_DEG.max(noise) {
        Some(HoldProblem::Moved(drift))
    } else if off > MAX_OFF_FACE_DEG {
        Some(HoldProblem::OffFace(off))
    } else if end - start < MIN_FACE_HOLD_S {
        Some(HoldProblem::TooShort)
    } else {
        None
    };
    let edge = run
        .iter()
        .take_while(|s| s.t - start <= EDGE_RATE_S)
        .count()
        .max(1);
    Hold {
        start,
        end,
        face,
        off_face_deg: off,
        mean_accel: accel.into(),
        mean_gyro: mean(run, |s| s.gyro).into(),
        edge_gyro: [
            mean(&run[..edge], |s| s.gyro),
            mean(&run[run.len() - edge..], |s| s.gyro),
        ],
        problem,
        first,
        last,
    }
}

#[cfg(test)]
mod tests;
