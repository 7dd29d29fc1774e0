//! Estimator accuracy on synthetic sessions with known truth (the evaluation set is in
//! [`sessions`]), read through each glove — the sensor profiles, and the datasheet part after
//! its own calibration — and estimated by each estimator, side by side.

use nalgebra::Vector3;
use serde::Serialize;

use crate::estimate::{EstimatorKind, FullOptions, HandEstimate, calibrate, estimate_offline};
use crate::glove::SensorProfile;
use crate::glove::synthetic::{HandMotion, SyntheticOptions, SyntheticSession, generate};

mod sessions;

pub use sessions::sessions;

/// How the estimates were made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Mode {
    /// Sample by sample, as in live teleoperation.
    Live,
    /// With the whole stream (the `full` estimator's offline correction).
    Offline,
}

/// A name that is not a [`Mode`]'s.
#[derive(Debug, thiserror::Error)]
#[error("unknown mode '{0}' (known: live, offline)")]
pub struct UnknownMode(pub String);

impl Mode {
    /// The modes' names on the command line.
    pub const NAMES: &'static [&'static str] = &["live", "offline"];
}

impl std::str::FromStr for Mode {
    type Err = UnknownMode;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "live" => Ok(Self::Live),
            "offline" => Ok(Self::Offline),
            _ => Err(UnknownMode(s.to_string())),
        }
    }
}

/// How one estimator did on one synthetic session of the evaluation set.
#[derive(Clone, Debug, Serialize)]
pub struct EstimatorScore {
    /// The session's name (`reach 20 cm`, `turn +45°`, `rest 60 s`, …).
    pub session: String,
    /// Sensor profile of the synthetic glove.
    pub profile: String,
    /// Estimator.
    pub estimator: String,
    /// Causal or with the whole stream.
    pub mode: Mode,
    /// Orientation error against the truth, RMS over calibrated samples (°).
    pub orientation_rms_deg: f64,
    /// Largest orientation error (°).
    pub orientation_max_deg: f64,
    /// Position error at the end of each reach or hold (cm): mean and max.
    pub endpoint_mean_cm: f64,
    /// Largest endpoint error (cm).
    pub endpoint_max_cm: f64,
    /// Position error at the end of the session (cm) and per minute of session (cm/min).
    pub final_error_cm: f64,
    /// Final error per minute of session (cm/min).
    pub drift_cm_per_min: f64,
    /// Pauses of the motion (holds of 0.3 s or more after a move)…
    pub pauses: usize,
    /// …and how many of them the estimator reported still at some sample.
    pub pauses_found: usize,
    /// Largest step of the estimate between two samples beyond the true hand's step (cm).
    pub max_step_cm: f64,
}

/// Runs one estimator over a generated session.
pub fn run_estimator(
    session: &SyntheticSession,
    kind: EstimatorKind,
    mode: Mode,
) -> Vec<HandEstimate> {
    match (kind, mode) {
        (EstimatorKind::Full, Mode::Offline) => {
            estimate_offline(&session.samples, FullOptions::for_profile(&session.profile))
        }
        _ => {
            let mut e = kind.build(&session.profile);
            session.samples.iter().map(|s| e.update(s)).collect()
        }
    }
}

/// Scores estimates against the session's truth.
pub fn score(
    motion: &HandMotion,
    session: &SyntheticSession,
    estimates: &[HandEstimate],
    estimator: &str,
    mode: Mode,
) -> EstimatorScore {
    let mut sq = 0.0;
    let mut n = 0usize;
    let mut max_deg = 0.0f64;
    for (e, truth) in estimates.iter().zip(&session.truth) {
        if !e.calibrated || truth.t < session.motion_start {
            continue;
        }
        let err = e.orientation.angle_to(&truth.orientation).to_degrees();
        sq += err * err;
        n += 1;
        max_deg = max_deg.max(err);
    }
    let at = |t: f64| -> Option<usize> { session.truth.iter().position(|x| x.t >= t) };
    let mut endpoints = Vec::new();
    for k in motion.keyframes.iter().filter(|k| k.label == "hold") {
        if let Some(i) =
            at(session.motion_start + k.t - 1e-9).or(Some(session.truth.len().saturating_sub(1)))
        {
            let i = i.min(estimates.len().saturating_sub(1));
            endpoints.push((estimates[i].position - session.truth[i].position).norm() * 100.0);
        }
    }
    let last = estimates.len().saturating_sub(1);
    let final_error = estimates
        .last()
        .map(|e| (e.position - session.truth[last].position).norm() * 100.0)
        .unwrap_or(0.0);
    let minutes = (motion.duration() / 60.0).max(1e-9);
    let (pauses, pauses_found) = pause_recall(motion, session, estimates);
    EstimatorScore {
        pauses,
        pauses_found,
        max_step_cm: max_step_cm(session, estimates),
        session: motion.name.clone(),
        profile: session.profile.name.clone(),
        estimator: estimator.into(),
        mode,
        orientation_rms_deg: if n > 0 { (sq / n as f64).sqrt() } else { 0.0 },
        orientation_max_deg: max_deg,
        endpoint_mean_cm: if endpoints.is_empty() {
            0.0
        } else {
            endpoints.iter().sum::<f64>() / endpoints.len() as f64
        },
        endpoint_max_cm: endpoints.iter().copied().fold(0.0, f64::max),
        final_error_cm: final_error,
        drift_cm_per_min: final_error / minutes,
    }
}

/// The label of the datasheet glove after its own six-face calibration.
pub const CALIBRATED: &str = "imu6-datasheet, calibrated";

/// The glove of each row: a profile, as shipped or after the glove's own calibration.
fn conditions() -> [(SensorProfile, bool); 4] {
    [
        (SensorProfile::seed2010(), false),
        (SensorProfile::imu6(), false),
        (SensorProfile::imu6_datasheet(), false),
        (SensorProfile::imu6_datasheet(), true),
    ]
}

/// The session with the glove's own calibration applied: the same glove (same seed) performs
/// the six-face procedure first. A failed fit leaves the samples as they were and says so in
/// the profile's name.
fn calibrated(mut session: SyntheticSession, options: SyntheticOptions) -> SyntheticSession {
    match calibrate::fit_synthetic(&session.profile, options) {
        Ok(fit) => {
            for s in &mut session.samples {
                *s = fit.calibration.apply(s);
            }
            session.profile.name = CALIBRATED.into();
        }
        Err(e) => session.profile.name = format!("{CALIBRATED} (fit failed: {e})"),
    }
    session
}

/// Holds after a move (0.3 s or more), and how many of them the estimates call still.
fn pause_recall(
    motion: &HandMotion,
    session: &SyntheticSession,
    estimates: &[HandEstimate],
) -> (usize, usize) {
    let (mut pauses, mut found) = (0, 0);
    for pair in motion.keyframes.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if b.label != "hold" || b.t - a.t < 0.3 - 1e-9 {
            continue;
        }
        let (from, to) = (session.motion_start + a.t, session.motion_start + b.t);
        pauses += 1;
        let still = estimates
            .iter()
            .zip(&session.truth)
            .any(|(e, t)| t.t >= from && t.t <= to && e.still);
        found += usize::from(still);
    }
    (pauses, found)
}

/// Largest step of the estimate between two samples beyond the truth's (cm).
fn max_step_cm(session: &SyntheticSession, estimates: &[HandEstimate]) -> f64 {
    let n = estimates.len().min(session.truth.len());
    (1..n)
        .filter(|&i| estimates[i - 1].calibrated)
        .map(|i| {
            let estimated = estimates[i].position - estimates[i - 1].position;
            let truth = session.truth[i].position - session.truth[i - 1].position;
            (estimated - truth).norm() * 100.0
        })
        .fold(0.0, f64::max)
}

/// The whole table: every session × glove × estimator (and `full` offline).
pub fn evaluate(seed: u64, noise: bool) -> Vec<EstimatorScore> {
    let mut out = Vec::new();
    for (profile, calibrate) in conditions() {
        for (i, motion) in sessions().iter().enumerate() {
            let options = SyntheticOptions {
                seed: seed.wrapping_add(i as u64),
                noise,
                quantise: true,
            };
            let mut session = generate(motion, &profile, options);
            if calibrate {
                session = calibrated(session, options);
            }
            for (kind, mode) in [
                (EstimatorKind::Seed, Mode::Live),
                (EstimatorKind::Full, Mode::Live),
                (EstimatorKind::Full, Mode::Offline),
            ] {
                let estimates = run_estimator(&session, kind, mode);
                out.push(score(motion, &session, &estimates, kind.name(), mode));
            }
        }
    }
    out
}

/// Scores summed up per profile × estimator × mode, as the accuracy table of docs/glove.md shows
/// them.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Sensor profile.
    pub profile: String,
    /// Estimator.
    pub estimator: String,
    /// Causal or with the whole stream.
    pub mode: Mode,
    /// Orientation error, RMS over every session's samples (°).
    pub orientation_rms_deg: f64,
    /// Largest orientation error of any session (°).
    pub orientation_max_deg: f64,
    /// Mean and max endpoint error over the reach sessions (cm).
    pub reach_endpoint_mean_cm: f64,
    /// Largest reach endpoint error (cm).
    pub reach_endpoint_max_cm: f64,
    /// Drift of the 60 s rest session (cm/min).
    pub rest_drift_cm_per_min: f64,
    /// Drift of the 60 s mixed-motion session (cm/min).
    pub motion_drift_cm_per_min: f64,
    /// Share of the pauses (0.3 s or more) the estimator reported still.
    pub pause_recall: f64,
    /// Largest step between two samples beyond the true hand's, over every session (cm).
    pub max_step_cm: f64,
}

/// The per-session scores summed up per profile × estimator × mode.
pub fn summarise(scores: &[EstimatorScore]) -> Vec<Summary> {
    let mut keys: Vec<(String, String, Mode)> = Vec::new();
    for s in scores {
        let key = (s.profile.clone(), s.estimator.clone(), s.mode);
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.into_iter()
        .map(|(profile, estimator, mode)| {
            let rows: Vec<&EstimatorScore> = scores
                .iter()
                .filter(|s| s.profile == profile && s.estimator == estimator && s.mode == mode)
                .collect();
            let reaches: Vec<&&EstimatorScore> = rows
                .iter()
                .filter(|s| s.session.starts_with("reach"))
                .collect();
            let rms = (rows
                .iter()
                .map(|s| s.orientation_rms_deg.powi(2))
                .sum::<f64>()
                / rows.len().max(1) as f64)
                .sqrt();
            let find = |name: &str| {
                rows.iter()
                    .find(|s| s.session == name)
                    .map(|s| s.drift_cm_per_min)
                    .unwrap_or(f64::NAN)
            };
            Summary {
                profile,
                estimator,
                mode,
                orientation_rms_deg: rms,
                orientation_max_deg: rows
                    .iter()
                    .map(|s| s.orientation_max_deg)
                    .fold(0.0, f64::max),
                reach_endpoint_mean_cm: reaches.iter().map(|s| s.endpoint_mean_cm).sum::<f64>()
                    / reaches.len().max(1) as f64,
                reach_endpoint_max_cm: reaches
                    .iter()
                    .map(|s| s.endpoint_max_cm)
                    .fold(0.0, f64::max),
                rest_drift_cm_per_min: find("rest-60s"),
                motion_drift_cm_per_min: find("motion-60s"),
                pause_recall: rows.iter().map(|s| s.pauses_found).sum::<usize>() as f64
                    / rows.iter().map(|s| s.pauses).sum::<usize>().max(1) as f64,
                max_step_cm: rows.iter().map(|s| s.max_step_cm).fold(0.0, f64::max),
            }
        })
        .collect()
}

/// A Markdown table of the summaries.
pub fn markdown(summaries: &[Summary]) -> String {
    let mut s = String::from(
        "| glove | estimator | mode | orientation RMS (°) | orientation max (°) | reach endpoint mean / max (cm) | drift at rest (cm/min) | drift in motion (cm/min) | pauses found | largest step (cm) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in summaries {
        s.push_str(&format!(
            "| {} | {} | {:?} | {:.2} | {:.2} | {:.2} / {:.2} | {:.2} | {:.2} | {:.0} % | {:.2} |\n",
            r.profile,
            r.estimator,
            r.mode,
            r.orientation_rms_deg,
            r.orientation_max_deg,
            r.reach_endpoint_mean_cm,
            r.reach_endpoint_max_cm,
            r.rest_drift_cm_per_min,
            r.motion_drift_cm_per_min,
            r.pause_recall * 100.0,
            r.max_step_cm
        ));
    }
    s
}

/// The position error vector helper for tests.
pub fn position_error(e: &HandEstimate, truth: &Vector3<f64>) -> f64 {
    (e.position - truth).norm()
}
