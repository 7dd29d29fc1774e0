//! Estimator accuracy on synthetic sessions with known truth: reaches of 10–30 cm, wrist turns,
//! tilts of 10–30°, a minute of rest and a minute of motion, read through each sensor profile
//! and estimated by each estimator, side by side.

use nalgebra::Vector3;
use serde::Serialize;

use crate::estimate::{EstimatorKind, FullOptions, HandEstimate, estimate_offline};
use crate::glove::SensorProfile;
use crate::glove::synthetic::{
    HandKeyframe, HandMotion, SyntheticOptions, SyntheticSession, generate,
};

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
pub struct SessionScore {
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
}

fn kf(t: f64, position: [f64; 3], yaw: f64, pitch: f64, roll: f64, label: &str) -> HandKeyframe {
    HandKeyframe {
        t,
        position,
        yaw_deg: yaw,
        pitch_deg: pitch,
        roll_deg: roll,
        grip: 0.0,
        label: label.into(),
    }
}

/// Keyframes labelled `hold` mark the end of a motion: endpoint errors are read there.
fn builder(rest: f64) -> (Vec<HandKeyframe>, f64) {
    (
        vec![
            kf(0.0, [0.0; 3], 0.0, 0.0, 0.0, "start"),
            kf(rest, [0.0; 3], 0.0, 0.0, 0.0, "rest"),
        ],
        rest,
    )
}

/// Where a motion goes: position (m) and yaw, pitch, roll (°).
type Target = ([f64; 3], f64, f64, f64);

fn motion_to(
    k: &mut Vec<HandKeyframe>,
    t: &mut f64,
    move_s: f64,
    hold_s: f64,
    (p, yaw, pitch, roll): Target,
) {
    *t += move_s;
    k.push(kf(*t, p, yaw, pitch, roll, "move"));
    *t += hold_s;
    k.push(kf(*t, p, yaw, pitch, roll, "hold"));
}

/// The evaluation set.
pub fn sessions() -> Vec<HandMotion> {
    let mut out = Vec::new();
    for d in [0.10, 0.20, 0.30] {
        let (mut k, mut t) = builder(3.0);
        motion_to(&mut k, &mut t, 1.2, 2.0, ([d, 0.0, 0.0], 0.0, 0.0, 0.0));
        motion_to(&mut k, &mut t, 1.2, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
        out.push(HandMotion {
            name: format!("reach-{:.0}cm", d * 100.0),
            keyframes: k,
        });
    }
    let (mut k, mut t) = builder(3.0);
    motion_to(
        &mut k,
        &mut t,
        1.5,
        2.0,
        ([0.15, 0.12, 0.10], 0.0, 0.0, 0.0),
    );
    motion_to(&mut k, &mut t, 1.5, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
    out.push(HandMotion {
        name: "reach-diagonal".into(),
        keyframes: k,
    });
    let (mut k, mut t) = builder(3.0);
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 45.0, 0.0, 0.0));
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], -45.0, 0.0, 0.0));
    motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
    out.push(HandMotion {
        name: "wrist-turns".into(),
        keyframes: k,
    });
    for tilt in [10.0, 20.0, 30.0] {
        let (mut k, mut t) = builder(3.0);
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, tilt, 0.0));
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, tilt));
        motion_to(&mut k, &mut t, 1.0, 2.0, ([0.0; 3], 0.0, 0.0, 0.0));
        out.push(HandMotion {
            name: format!("tilt-{tilt:.0}deg"),
            keyframes: k,
        });
    }
    let (mut k, mut t) = builder(3.0);
    t += 60.0;
    k.push(kf(t, [0.0; 3], 0.0, 0.0, 0.0, "hold"));
    out.push(HandMotion {
        name: "rest-60s".into(),
        keyframes: k,
    });
    // A minute of mixed motion: reaches, turns and tilts, with short pauses.
    let (mut k, mut t) = builder(3.0);
    let moves: [Target; 12] = [
        ([0.20, 0.0, 0.05], 30.0, 0.0, 0.0),
        ([0.10, 0.15, 0.10], -20.0, 15.0, 0.0),
        ([0.25, -0.10, 0.0], 0.0, 0.0, 20.0),
        ([0.0, 0.0, 0.15], 60.0, -10.0, 10.0),
        ([0.15, 0.20, 0.05], 0.0, 25.0, 0.0),
        ([0.30, 0.0, 0.10], -45.0, 0.0, -15.0),
        ([0.05, -0.2, 0.0], 10.0, 10.0, 10.0),
        ([0.2, 0.1, 0.2], 0.0, 0.0, 0.0),
        ([0.1, 0.0, 0.0], 90.0, 0.0, 0.0),
        ([0.25, 0.15, 0.05], 20.0, -20.0, 0.0),
        ([0.15, -0.1, 0.1], -30.0, 0.0, 25.0),
        ([0.0, 0.0, 0.0], 0.0, 0.0, 0.0),
    ];
    for target in moves {
        motion_to(&mut k, &mut t, 3.0, 2.0, target);
    }
    out.push(HandMotion {
        name: "motion-60s".into(),
        keyframes: k,
    });
    out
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
) -> SessionScore {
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
    SessionScore {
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

/// The whole table: every session × profile × estimator (and `full` offline).
pub fn evaluate(seed: u64, noise: bool) -> Vec<SessionScore> {
    let mut out = Vec::new();
    for profile in [
        SensorProfile::seed2010(),
        SensorProfile::imu6(),
        SensorProfile::imu6_datasheet(),
    ] {
        for (i, motion) in sessions().iter().enumerate() {
            let session = generate(
                motion,
                &profile,
                SyntheticOptions {
                    seed: seed.wrapping_add(i as u64),
                    noise,
                    quantise: true,
                },
            );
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

/// Scores summed up per profile × estimator × mode, as the README's table shows them.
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
}

/// The per-session scores summed up per profile × estimator × mode.
pub fn summarise(scores: &[SessionScore]) -> Vec<Summary> {
    let mut keys: Vec<(String, String, Mode)> = Vec::new();
    for s in scores {
        let key = (s.profile.clone(), s.estimator.clone(), s.mode);
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.into_iter()
        .map(|(profile, estimator, mode)| {
            let rows: Vec<&SessionScore> = scores
                .iter()
                .filter(|s| s.profile == profile && s.estimator == estimator && s.mode == mode)
                .collect();
            let reaches: Vec<&&SessionScore> = rows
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
            }
        })
        .collect()
}

/// A Markdown table of the summaries.
pub fn markdown(summaries: &[Summary]) -> String {
    let mut s = String::from(
        "| profile | estimator | mode | orientation RMS (°) | orientation max (°) | reach endpoint mean / max (cm) | drift at rest (cm/min) | drift in motion (cm/min) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in summaries {
        s.push_str(&format!(
            "| {} | {} | {:?} | {:.2} | {:.2} | {:.2} / {:.2} | {:.2} | {:.2} |\n",
            r.profile,
            r.estimator,
            r.mode,
            r.orientation_rms_deg,
            r.orientation_max_deg,
            r.reach_endpoint_mean_cm,
            r.reach_endpoint_max_cm,
            r.rest_drift_cm_per_min,
            r.motion_drift_cm_per_min
        ));
    }
    s
}

/// The position error vector helper for tests.
pub fn position_error(e: &HandEstimate, truth: &Vector3<f64>) -> f64 {
    (e.position - truth).norm()
}
