//! One trial of a campaign as plain data (a manifest line), and what it gave (a result line).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::analysis;
use crate::analysis::ReplayError;
use crate::estimate::EstimatorKind;
use crate::estimate::calibrate::{self, FitError};
use crate::glove::synthetic::{SyntheticOptions, UserModel};
use crate::glove::{ProfileError, SensorProfile};
use crate::record::{self, RecordError};
use crate::robot::{Robot, RobotError};
use crate::scenario::{Scenario, ScenarioError};
use crate::session::{
    self, GloveConditions, GloveSettings, SessionError, SessionInput, SessionOptions,
    SessionReport, worse_profile,
};
use crate::teleop::{TeleopMode, TremorFilter};
use crate::world::{SceneConfig, WorldError};

/// The embedded default arm's name in a spec.
pub const DEFAULT_ROBOT: &str = "assist6";

/// What drives the arm in a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrialInput {
    /// The scenario's tool targets, no glove.
    Direct,
    /// A hand wearing a synthetic glove performs the scenario.
    Glove,
    /// A recorded session's input re-run (counterfactual replay): its glove samples or script,
    /// against this trial's physics.
    Recording,
}

/// A synthetic glove's settings in a trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GloveTrial {
    /// Sensor profile: a name, or a profile file (`NAME.toml`, a path as given).
    pub profile: String,
    /// Estimator.
    pub estimator: EstimatorKind,
    /// Seed of the sensor errors and noise.
    pub noise_seed: u64,
    /// The glove first performs its six-face calibration and applies it (as `demo` does).
    pub calibrated: bool,
    /// Error scale, added latency and sample loss.
    pub conditions: GloveConditions,
    /// Who wears the glove.
    #[serde(default, skip_serializing_if = "is_healthy")]
    pub user: UserModel,
    /// How the hand drives the tool (rate: the steering user).
    #[serde(default, skip_serializing_if = "is_position")]
    pub mode: TeleopMode,
    /// Position mode: the user watches the tool and corrects (the reaching user).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub closed_loop: bool,
    /// An imprecise user's aim, as drawn at plan time (m, world x and y).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aim: Option<[f64; 2]>,
    /// Grasp assist authority (0 off).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub assist: f64,
    /// The mapping's translation scale (tool displacement per hand displacement), where the
    /// trial sets one: a weak user's gain; `None` keeps the mapping's default (1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

fn is_healthy(u: &UserModel) -> bool {
    *u == UserModel::Healthy
}

fn is_position(m: &TeleopMode) -> bool {
    *m == TeleopMode::Position
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// One trial: everything that makes it what it is, so that any node runs the same session.
/// Unset scene values keep the default scene's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trial {
    /// Unique in its manifest; results are matched by it.
    pub id: String,
    /// `assist6` (the embedded arm) or a URDF path (its config beside it, `NAME.toml`).
    pub robot: String,
    /// What drives the arm.
    pub input: TrialInput,
    /// The recording whose input is re-run (`input = "recording"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recording: Option<PathBuf>,
    /// Ball place on the table (world x, y, m); the scene's default place when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball: Option<[f64; 2]>,
    /// Ball radius (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_radius: Option<f64>,
    /// Ball mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_mass: Option<f64>,
    /// Ball friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_friction: Option<f64>,
    /// Table friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_friction: Option<f64>,
    /// How many other balls lie beside the ball ([`crate::world::balls_beside`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub other_balls: Option<usize>,
    /// The synthetic glove (`input = "glove"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub glove: Option<GloveTrial>,
}

impl Trial {
    /// A trial of `robot` driven by `input`, every scene value the default scene's.
    pub fn new(id: impl Into<String>, robot: impl Into<String>, input: TrialInput) -> Self {
        Self {
            id: id.into(),
            robot: robot.into(),
            input,
            recording: None,
            ball: None,
            ball_radius: None,
            ball_mass: None,
            ball_friction: None,
            table_friction: None,
            other_balls: None,
            glove: None,
        }
    }
}

/// Why a trial could not run (the text of its result's `error`).
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// Its robot does not load.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// Its scene values are not ones the physics can run with.
    #[error(transparent)]
    Scene(#[from] WorldError),
    /// The default scenario does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Its glove settings, or the session itself, cannot run.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A glove trial without its `glove` table.
    #[error("a glove trial needs its glove")]
    NoGlove,
    /// A recording trial without its `recording`.
    #[error("a recording trial needs its recording")]
    NoRecording,
    /// Its recording cannot be read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// Its recording's session cannot be rebuilt.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// Its sensor profile file cannot be used.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// A sensor profile name that is none of the built-in ones.
    #[error("unknown sensor profile '{name}'")]
    UnknownProfile {
        /// The name given.
        name: String,
    },
    /// The glove's own six-face calibration cannot be fitted.
    #[error("the glove's six-face calibration: {0}")]
    Calibration(#[source] FitError),
}

/// What a trial gave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The trial's id.
    pub id: String,
    /// The trial itself, so a result file is self-contained.
    pub trial: Trial,
    /// Grasped, lifted and held without a drop, in a sane world (`demo`'s exit 0).
    pub success: bool,
    /// Why the trial could not run (bad robot, recording, parameter); `success` is false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// When the ball was first held (s of session time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_to_grasp: Option<f64>,
    /// Highest lift while grasped (m).
    pub max_lift: f64,
    /// Longest hold (s).
    pub max_hold: f64,
    /// Drops.
    pub drops: usize,
    /// Slip of the ball in the fingers (m).
    pub max_slip: f64,
    /// Every body finite and bounded throughout.
    pub world_sane: bool,
    /// The grasp assist's likeliest goal when the gripper first closed (0: the ball); `None`
    /// without the assist, without a grip, or with no goal likelier than the rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assist_goal_at_grip: Option<usize>,
    /// The glove's tool target's path length (m): what the hand asked the arm to travel;
    /// `None` without a glove.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_path: Option<f64>,
    /// The part of that path the true hand does not explain (m): phantom motion, as `eval`
    /// measures it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phantom_path: Option<f64>,
    /// How many times the safety layer stepped in (episodes of every kind).
    #[serde(default)]
    pub interventions: usize,
    /// Session time simulated (s).
    pub sim_time: f64,
    /// Wall time of the whole trial, set-up included (s).
    pub wall_time: f64,
    /// CRC-32 of the final arm joints, the ball's end and the grasp events' times, bit for
    /// bit: equal digests are the same outcome to the last bit.
    pub digest: String,
}

/// Runs `trial` without recording it. Never panics on a bad trial: what stops it is the
/// result's `error`.
pub fn run_trial(trial: &Trial) -> TrialResult {
    let started = Instant::now();
    let outcome = session_of(trial)
        .and_then(|(robot, options, input)| Ok(session::run(robot, &options, input)?));
    let wall_time = started.elapsed().as_secs_f64();
    match outcome {
        Ok(report) => result_of(trial, &report, wall_time),
        Err(error) => TrialResult {
            id: trial.id.clone(),
            trial: trial.clone(),
            success: false,
            error: Some(error.to_string()),
            time_to_grasp: None,
            max_lift: 0.0,
            max_hold: 0.0,
            drops: 0,
            max_slip: 0.0,
            world_sane: false,
            assist_goal_at_grip: None,
            target_path: None,
            phantom_path: None,
            interventions: 0,
            sim_time: 0.0,
            wall_time,
            digest: String::new(),
        },
    }
}

fn result_of(trial: &Trial, r: &SessionReport, wall_time: f64) -> TrialResult {
    let g = &r.grasp;
    let mut crc = crc32fast::Hasher::new();
    for v in r.final_arm_q.iter().chain(&r.ball_end) {
        crc.update(&v.to_bits().to_le_bytes());
    }
    for e in &g.events {
        crc.update(&e.t.to_bits().to_le_bytes());
    }
    TrialResult {
        id: trial.id.clone(),
        trial: trial.clone(),
        success: g.success && g.drops == 0 && r.world_sane,
        error: None,
        time_to_grasp: g
            .events
            .iter()
            .find(|e| e.kind == crate::world::GraspEventKind::Held)
            .map(|e| e.t),
        max_lift: g.max_lift,
        max_hold: g.max_hold,
        drops: g.drops,
        max_slip: r.max_slip,
        world_sane: r.world_sane,
        assist_goal_at_grip: r.glove.as_ref().and_then(|g| g.assist_goal_at_grip),
        target_path: r.glove.as_ref().map(|g| g.target_path),
        phantom_path: r.glove.as_ref().and_then(|g| g.phantom_path),
        interventions: r.safety.values().map(|k| k.episodes).sum(),
        sim_time: r.sim_time,
        wall_time,
        digest: format!("{:08x}", crc.finalize()),
    }
}

/// The trial's robot, options and input.
fn session_of(trial: &Trial) -> Result<(Robot, SessionOptions, SessionInput), TrialError> {
    if trial.input == TrialInput::Recording {
        return recorded_session(trial);
    }
    let robot = load_robot(&trial.robot)?;
    let mut options = SessionOptions::default();
    perturb(&mut options.scene, trial);
    if let Some(xy) = trial.ball {
        options.scene.ball.position = xy;
    }
    if let Some(n) = trial.other_balls {
        options.scene.other_balls = crate::world::balls_beside(&options.scene, n);
    }
    options.scene.validate()?;
    let scenario = Scenario::default_scenario()?;
    let input = match (&trial.input, &trial.glove) {
        (TrialInput::Direct, _) => SessionInput::Scripted(scenario),
        (TrialInput::Glove, Some(g)) => SessionInput::SyntheticGlove {
            scenario,
            glove: glove_settings(g)?,
        },
        _ => return Err(TrialError::NoGlove),
    };
    Ok((robot, options, input))
}

/// The scene values the trial sets.
fn perturb(scene: &mut SceneConfig, trial: &Trial) {
    let set = |slot: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *slot = v;
        }
    };
    set(&mut scene.ball.radius, trial.ball_radius);
    set(&mut scene.ball.mass, trial.ball_mass);
    set(&mut scene.ball.friction, trial.ball_friction);
    set(&mut scene.table.friction, trial.table_friction);
}

/// A recorded session rebuilt with the trial's physics as parameter overrides.
fn recorded_session(trial: &Trial) -> Result<(Robot, SessionOptions, SessionInput), TrialError> {
    let path = trial.recording.as_deref().ok_or(TrialError::NoRecording)?;
    let rec = record::read(path)?;
    let mut params = Vec::new();
    for (key, value) in [
        ("scene.ball.radius", trial.ball_radius),
        ("scene.ball.mass", trial.ball_mass),
        ("scene.ball.friction", trial.ball_friction),
        ("scene.table.friction", trial.table_friction),
    ] {
        if let Some(v) = value {
            params.push((key.to_string(), format!("{v:?}")));
        }
    }
    let rebuilt = analysis::rebuild(&rec, None, &params)?;
    let mut options = rebuilt.options;
    options.record = None;
    Ok((rebuilt.robot, options, rebuilt.input))
}

/// `assist6`; a robot config (`.toml`) that names its URDF, as `demo --config` takes (what a
/// user writes for a description in someone else's package); or a URDF with its config
/// `NAME.toml` beside it.
pub fn load_robot(name: &str) -> Result<Robot, RobotError> {
    if name == DEFAULT_ROBOT {
        return Robot::default_arm();
    }
    let path = Path::new(name);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
    {
        return Robot::load(None, Some(path), &[]);
    }
    Robot::load(Some(path), Some(&path.with_extension("toml")), &[])
}

/// The synthetic glove of a trial: calibrated by its own six-face procedure, performed by the
/// same (worse) glove, when asked.
fn glove_settings(g: &GloveTrial) -> Result<GloveSettings, TrialError> {
    let profile = if g.profile.ends_with(".toml") {
        SensorProfile::load(Path::new(&g.profile))?
    } else {
        SensorProfile::by_name(&g.profile).ok_or_else(|| TrialError::UnknownProfile {
            name: g.profile.clone(),
        })?
    };
    let mut glove = GloveSettings::new(profile, g.estimator, g.noise_seed);
    glove.conditions = g.conditions;
    glove.tremor = g.user.tremor();
    if glove.tremor.is_active() {
        glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
    }
    glove.aim = g.aim.unwrap_or_default();
    glove.limits = g.user.limits();
    glove.mapping.assist.authority = g.assist;
    glove.mapping.mode = g.mode;
    glove.closed_loop = g.closed_loop;
    if let Some(scale) = g.scale {
        glove.mapping.translation_scale = scale;
    }
    glove.validate()?;
    if g.calibrated {
        let options = SyntheticOptions {
            seed: g.noise_seed,
            noise: true,
            quantise: true,
        };
        let fit = calibrate::fit_synthetic(&worse_profile(&glove), options)
            .map_err(TrialError::Calibration)?;
        let mut calibration = fit.calibration;
        // Fitted on the worse glove, it is still this profile's calibration.
        calibration.profile = glove.profile.name.clone();
        glove.calibration = Some(calibration);
    }
    Ok(glove)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(input: TrialInput) -> Trial {
        Trial::new("t", DEFAULT_ROBOT, input)
    }

    #[test]
    fn a_direct_trial_grasps_and_gives_the_same_bits_twice() {
        let t = trial(TrialInput::Direct);
        let (a, b) = (run_trial(&t), run_trial(&t));
        assert!(a.success && a.error.is_none(), "{a:?}");
        assert_eq!(a.digest, b.digest);
        assert_eq!(a.digest.len(), 8);
    }

    #[test]
    fn a_glove_trial_takes_a_profile_file_and_names_a_missing_one() {
        let glove = |profile: &str| GloveTrial {
            profile: profile.into(),
            estimator: EstimatorKind::Full,
            noise_seed: 1,
            calibrated: false,
            conditions: GloveConditions::default(),
            user: Default::default(),
            mode: Default::default(),
            closed_loop: false,
            aim: None,
            scale: None,
            assist: 0.0,
        };
        let g = glove_settings(&glove("assets/profiles/mpu6050.toml")).unwrap();
        assert_eq!(g.profile, SensorProfile::by_name("mpu6050").unwrap());
        let e = glove_settings(&glove("/nonexistent/glove.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/glove.toml"), "{e}");
    }

    #[test]
    fn a_slow_weak_user_gets_their_limits_and_the_trial_its_gain_and_mode() {
        let g = GloveTrial {
            profile: "imu6".into(),
            estimator: EstimatorKind::Full,
            noise_seed: 1,
            calibrated: false,
            conditions: GloveConditions::default(),
            user: UserModel::SlowWeak,
            mode: TeleopMode::Rate,
            closed_loop: false,
            aim: None,
            scale: Some(1.4),
            assist: 0.5,
        };
        let glove = glove_settings(&g).unwrap();
        assert_eq!(glove.limits, crate::glove::synthetic::HandLimits::SLOW_WEAK);
        assert!(glove.steers() && glove.mapping.mode == TeleopMode::Rate);
        assert_eq!(glove.mapping.translation_scale, 1.4);
        assert_eq!(glove.mapping.assist.authority, 0.5);
        let healthy = glove_settings(&GloveTrial {
            user: UserModel::Healthy,
            scale: None,
            ..g.clone()
        })
        .unwrap();
        assert!(healthy.limits.is_full());
        assert_eq!(healthy.mapping.translation_scale, 1.0);
        // A gain the mapping refuses is the trial's error.
        let bad = GloveTrial {
            scale: Some(f64::NAN),
            ..g
        };
        assert!(glove_settings(&bad).is_err());
    }

    #[test]
    fn a_bad_trial_is_an_error_in_its_result_not_a_panic() {
        let mut t = trial(TrialInput::Direct);
        t.robot = "/nonexistent/arm.urdf".into();
        let r = run_trial(&t);
        assert!(
            !r.success
                && r.error
                    .as_deref()
                    .is_some_and(|e| e.contains("/nonexistent/arm.")),
            "{r:?}"
        );
        let mut t = trial(TrialInput::Direct);
        t.ball_friction = Some(-1.0);
        assert!(run_trial(&t).error.is_some());
        let t = trial(TrialInput::Glove);
        assert!(run_trial(&t).error.is_some_and(|e| e.contains("glove")));
        let t = trial(TrialInput::Recording);
        assert!(run_trial(&t).error.is_some_and(|e| e.contains("recording")));
    }
}
