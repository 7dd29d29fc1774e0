//! What drives the arm in a session: the [`Input`] trait the pipeline runs, one
//! implementation per source in a private module of its own — `scripted` (a scenario's
//! targets), `synthetic` (a synthetic glove performing it), `steering` and `reaching`
//! (synthetic gloves whose users watch the tool through [`ArmView`]: one steers in rate mode,
//! one reaches and corrects in position mode), `recorded` (a
//! recording's raw glove stream, for resim), [`live`] (a glove on a serial port, with its
//! calibration, status line and latency stamps) — the glove inputs sharing one [`GlovePath`]; and
//! [`SessionInput`], the plain-data choice of source that commands and tests hand to
//! [`super::run`].
//!
//! An input is built once the world exists ([`SessionStart`]): the scripted targets are
//! anchored on the ball *as the physics placed it* (rapier stores f32), which is what keeps a
//! re-run of a recording bit-exact.

use std::time::Instant;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::estimate::{EstimatorKind, GripEstimate, HandEstimate};
use crate::glove::synthetic::{HandLimits, HandTruth, MAX_AIM_M, Tremor};
use crate::glove::{RawSample, SensorCalibration, SensorProfile};
use crate::record::SensorCalibrationApplied;
use crate::robot::{GripperCommand, IkWeights, Pose};
use crate::scenario::{Scenario, ScriptedDriver};
use crate::serial::{Haptic, LinkRecord, SerialRecord};
use crate::teleop::{AssistState, Intervention, MappingConfig, ModeChange};
use crate::world::GraspEventKind;

mod glove_path;
pub mod live;
mod reaching;
mod recorded;
mod scripted;
mod steering;
mod synthetic;
mod watching;

pub use glove_path::GlovePath;
pub use steering::STEERING_TIME_FACTOR;
pub use synthetic::{glove_session, motion_session, worse_profile};

use super::description::InputDescription;
use super::pipeline::SessionError;
use super::report::GloveReport;
use live::StageTimes;
use live::{LiveCounters, LiveSettings, LiveStatus};

/// How the control ticks are keeping time, for a live input's status line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickTiming {
    /// This tick's work, from its start to its motor targets (µs).
    pub loop_us: f64,
    /// Control ticks so far that started more than a whole control period late.
    pub overruns: usize,
}

/// What an input saw on the way to a command, as plain data for the session to record: the
/// input records nothing itself (the pipeline writes every topic, in one place).
#[derive(Clone, Debug, PartialEq)]
pub enum InputRecord {
    /// A raw sensor sample (`/glove/raw`).
    GloveRaw(RawSample),
    /// The synthetic glove's true hand pose for that sample (`/glove/truth`).
    GloveTruth(HandTruth),
    /// The hand estimate (`/hand/estimate`).
    Hand(HandEstimate),
    /// The grip and whether the clutch gesture is held (`/grip`).
    Grip {
        /// Session time (s).
        t: f64,
        /// The grip detector's output.
        grip: GripEstimate,
        /// The clutch gesture is held.
        clutch: bool,
    },
    /// A line as it came over the link (`/glove/serial`).
    Serial(SerialRecord),
    /// The link's record in session time, as the edge stamped it (`/glove/link`).
    Link(LinkRecord),
    /// The teleop mapping's mode taking effect (`/assist`).
    Mode(ModeChange),
    /// What the grasp assist believed and did at a control tick (`/assist/goal`).
    Assist(AssistState),
    /// A sensor calibration the live glove fitted and applied (`/glove/calibration`).
    Calibration(SensorCalibrationApplied),
    /// A message for `/log`.
    Log {
        /// Session time (s).
        t: f64,
        /// Foxglove log level (2 info, 3 warning).
        level: i32,
        /// Who says it ("glove", "calibration").
        source: &'static str,
        /// What it says.
        text: String,
    },
}

/// What the input asks of the arm at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// The tool target in the arm's base frame.
    pub base_from_tool: Pose,
    /// Open or close the gripper.
    pub gripper: GripperCommand,
    /// How much each axis of the target matters to the IK.
    pub weights: IkWeights,
    /// What the input's own limits did to the target (workspace, clutch, stale glove, tool
    /// speed); the robot stage adds its own.
    pub interventions: Vec<Intervention>,
}

/// What the person at the glove sees of the arm as a control tick begins: the tool where the
/// measured joints hold it, and the ball. A user model that watches the arm acts on it; other inputs
/// ignore it.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmView {
    /// Session time (s).
    pub t: f64,
    /// The tool at the measured joints, in the base frame.
    pub base_from_tool: Pose,
    /// The ball's centre where the physics has it, in the base frame.
    pub ball: Vector3<f64>,
}

/// Where the session starts, for inputs to anchor their targets on.
#[derive(Clone, Debug)]
pub struct SessionStart {
    /// The arm's mount in the world.
    pub world_from_base: Pose,
    /// The tool at the robot's home joints, in the base frame.
    pub base_from_home_tool: Pose,
    /// Where a scenario is anchored: the ball as placed (or the session's `anchor`), at the
    /// ball's height.
    pub anchor: Vector3<f64>,
    /// The graspable objects' centres as the session starts, in the base frame (the ball
    /// first): the goals a grasp assist weighs.
    pub goals: Vec<Vector3<f64>>,
    /// The wall-clock instant session time 0 stands for (live inputs time arrivals by it).
    pub wall: Instant,
}

impl SessionStart {
    /// A start with the tool home at `base_from_home_tool`, the base at the world's origin and
    /// no objects: for driving a [`GlovePath`] on its own.
    pub fn at_home(base_from_home_tool: Pose) -> Self {
        Self {
            world_from_base: Pose::identity(),
            base_from_home_tool,
            anchor: base_from_home_tool.translation.vector,
            goals: Vec::new(),
            wall: Instant::now(),
        }
    }

    /// The scenario's targets, anchored for this session.
    pub fn driver(&self, scenario: &Scenario) -> ScriptedDriver {
        ScriptedDriver::new(
            scenario.clone(),
            self.anchor,
            self.world_from_base * self.base_from_home_tool,
        )
    }
}

/// An input, running. The pipeline asks it for a [`Command`] at every control tick (and, for
/// an input with [`LiveHooks`], before any physics step something new arrived by).
pub trait Input {
    /// What drives the arm, for the recording's description.
    fn describe(&self) -> InputDescription;

    /// A name for reports: the scenario's, or the kind of input.
    fn label(&self) -> String;

    /// When the session ends by itself (s of session time) with `tail` seconds added after
    /// the script; `None`: it runs until stopped.
    fn end(&self, tail: f64) -> Option<f64>;

    /// The command at session time `t`; what the input consumed on the way (glove samples,
    /// estimates, serial lines) is pushed onto `records` for the session to record.
    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command;

    /// What the arm looks like as the tick at `view.t` begins, before its [`Input::command`]:
    /// only a user who watches the arm (the steering and the reaching users) needs it.
    fn observe(&mut self, _view: &ArmView) {}

    /// The input's part of the session report.
    fn report(&self) -> InputReport {
        InputReport::default()
    }

    /// The hooks of an input that reacts to what arrives (a glove on a link, or a recording
    /// of one); `None` for an input that is only asked at ticks.
    fn live(&mut self) -> Option<&mut dyn LiveHooks> {
        None
    }
}

/// What a glove on a link does besides commanding: it reacts between ticks, is timed by the
/// wall clock when the link is live, and talks back. Every time it is given is session time.
pub trait LiveHooks {
    /// Whether the link is live, so the session runs against the wall clock; false for a
    /// recording of one (`replay --resim`), which runs as fast as it can.
    fn wall_clock(&self) -> bool;

    /// Whether something arrived by session time `t`: the session then commands before its
    /// next physics step, not only at the next tick. Looking counts: what arrives later is
    /// stamped later (see `serial::edge`), so a re-run commands at the same steps.
    fn news_by(&mut self, t: f64) -> bool;

    /// When the newest line taken by [`Input::command`] arrived on the host (latency only).
    fn last_arrival(&self) -> Option<Instant>;

    /// The stage times of a sample new since the last call, once (latency only).
    fn take_trace(&mut self) -> Option<StageTimes>;

    /// Make the user feel `pattern` on the glove, if it listens.
    fn feedback(&mut self, pattern: Haptic);

    /// Called every tick with the newest grasp event, the tick's timing and the interventions
    /// acting on it, to report a status line about 4 times a second.
    fn status(
        &mut self,
        t: f64,
        grasp: Option<GraspEventKind>,
        timing: TickTiming,
        interventions: &[Intervention],
    );
}

/// An input's part of the session report.
#[derive(Clone, Debug, Default)]
pub struct InputReport {
    /// How well a glove tracked the hand and the scripted targets.
    pub glove: Option<GloveReport>,
    /// What came over a live glove's link.
    pub live: Option<LiveCounters>,
    /// The last status of a live session.
    pub last_status: Option<LiveStatus>,
}

/// A glove and how its readings become tool targets.
#[derive(Clone, Debug)]
pub struct GloveSettings {
    /// The glove's sensors.
    pub profile: SensorProfile,
    /// Which estimator turns its readings into a hand pose.
    pub estimator: EstimatorKind,
    /// Seed of the sensor noise (synthetic gloves).
    pub noise_seed: u64,
    /// Sensor noise on (synthetic gloves).
    pub noise: bool,
    /// Hand pose → tool target.
    pub mapping: MappingConfig,
    /// Rest before the scenario starts, for calibration and bias estimation (s).
    pub rest: f64,
    /// The glove's own sensor calibration (`glove calibrate`), applied to every sample before
    /// the estimator; `None`: the readings as the profile converts them.
    pub calibration: Option<SensorCalibration>,
    /// How much worse than its profile a synthetic glove is, and how its samples reach the
    /// host (a campaign's glove conditions); nominal by default.
    pub conditions: GloveConditions,
    /// The tremor of the hand wearing a synthetic glove, from the end of the rest on; none by
    /// default.
    pub tremor: Tremor,
    /// Where the hand wearing a synthetic glove aims, relative to where the script says (m,
    /// world x and y): an imprecise user's endpoint error, the same at every waypoint but the
    /// arm's home; `[0, 0]` (the default) aims true. At most [`MAX_AIM_M`] each way.
    pub aim: [f64; 2],
    /// How far and how fast the hand wearing a synthetic glove goes against the script: a
    /// weak user's reduced range and speed; the script's own by default.
    pub limits: HandLimits,
    /// A synthetic glove in position mode is worn by a user who watches the tool and corrects
    /// (the reaching user) rather than one who performs the script blind. (In rate mode the
    /// user always watches.)
    pub closed_loop: bool,
}

/// A synthetic glove's departures from its profile, for robustness sweeps: its sensor errors
/// scaled, its samples delayed, some lost. The estimator is not told: it keeps the profile's
/// priors, as it would with a real glove worse than its datasheet.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GloveConditions {
    /// Every noise, bias, drift and scale error of the profile times this (1: as the profile
    /// says; 0: perfect sensors).
    pub error_scale: f64,
    /// Added latency (s): each sample reaches the estimator this long after it was read.
    pub latency: f64,
    /// Share of samples lost on the way (0 … 0.9), drawn per sample from the noise seed.
    pub sample_loss: f64,
}

impl Default for GloveConditions {
    fn default() -> Self {
        Self {
            error_scale: 1.0,
            latency: 0.0,
            sample_loss: 0.0,
        }
    }
}

/// Most a campaign scales a glove's errors by.
pub const MAX_ERROR_SCALE: f64 = 100.0;
/// Longest added latency (s).
pub const MAX_ADDED_LATENCY_S: f64 = 1.0;
/// Largest share of lost samples.
pub const MAX_SAMPLE_LOSS: f64 = 0.9;

impl GloveConditions {
    /// Whether these are the profile's own conditions.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field is finite and in its range.
    pub fn validate(&self) -> Result<(), SessionError> {
        let check = |value: f64, max: f64, field: &'static str| {
            if value.is_finite() && (0.0..=max).contains(&value) {
                Ok(())
            } else {
                Err(SessionError::GloveCondition { field, value, max })
            }
        };
        check(self.error_scale, MAX_ERROR_SCALE, "error_scale")?;
        check(self.latency, MAX_ADDED_LATENCY_S, "latency (s)")?;
        check(self.sample_loss, MAX_SAMPLE_LOSS, "sample_loss")
    }
}

/// Longest rest before a scenario (s), for the same reason as the scenario's own limit.
pub const MAX_REST_S: f64 = 3600.0;

impl GloveSettings {
    /// Checks the mapping and the rest before a session runs (the same checks for a command's
    /// flags and a recording's description).
    pub fn validate(&self) -> Result<(), SessionError> {
        self.mapping.validate()?;
        self.conditions.validate()?;
        self.tremor.check()?;
        if !self
            .aim
            .iter()
            .all(|a| a.is_finite() && a.abs() <= MAX_AIM_M)
        {
            return Err(SessionError::Aim { aim: self.aim });
        }
        if !self.limits.is_valid() {
            return Err(SessionError::HandLimits {
                reach: self.limits.reach,
                slowdown: self.limits.slowdown,
            });
        }
        if let Some(c) = &self.calibration {
            c.validate()?;
            c.check_profile(&self.profile.name)?;
        }
        if !(self.rest.is_finite() && (0.0..=MAX_REST_S).contains(&self.rest)) {
            return Err(SessionError::Rest {
                seconds: self.rest,
                max: MAX_REST_S,
            });
        }
        Ok(())
    }

    /// How long the hand takes over `script_s` seconds of the script (a slow hand longer).
    pub fn script_time(&self, script_s: f64) -> f64 {
        self.limits.slowdown * script_s
    }

    /// Whether a synthetic glove in these settings is worn by a user who steers in rate mode
    /// (watching the arm) rather than one who performs the script.
    pub fn steers(&self) -> bool {
        self.mapping.mode == crate::teleop::TeleopMode::Rate
    }

    /// How long the hand's part of a session takes for a script of `script_s` seconds: the
    /// script's time (slowed down) for a scripted hand, [`STEERING_TIME_FACTOR`] times that
    /// for a user who watches the arm (steering, or reaching with `closed_loop`), who takes
    /// what they need.
    pub fn hand_time(&self, script_s: f64) -> f64 {
        let t = self.script_time(script_s);
        if self.steers() || self.closed_loop {
            t * STEERING_TIME_FACTOR
        } else {
            t
        }
    }

    /// Where in the script the hand is at session time `t` (s): after its rest, slowed down.
    pub fn script_at(&self, t: f64) -> f64 {
        (t - self.rest) / self.limits.slowdown
    }

    /// A glove with the default mapping and 3 s of rest; `noise_seed` seeds its sensor noise.
    pub fn new(profile: SensorProfile, estimator: EstimatorKind, noise_seed: u64) -> Self {
        Self {
            profile,
            estimator,
            noise_seed,
            noise: true,
            mapping: MappingConfig::default(),
            rest: 3.0,
            calibration: None,
            conditions: GloveConditions::default(),
            tremor: Tremor::NONE,
            aim: [0.0; 2],
            limits: HandLimits::FULL,
            closed_loop: false,
        }
    }
}

/// What drives the arm, as plain data.
pub enum SessionInput {
    /// Tool targets straight from the scenario, no glove.
    Scripted(Scenario),
    /// A hand wearing a synthetic glove performs the scenario.
    SyntheticGlove {
        /// What the hand does.
        scenario: Scenario,
        /// The glove.
        glove: GloveSettings,
    },
    /// A recorded raw glove stream, replayed through the current pipeline (`replay --resim`).
    RecordedGlove {
        /// The scenario the recorded hand performed, if any: its targets score the re-run
        /// and its length ends it.
        scenario: Option<Scenario>,
        /// The glove as recorded (or overridden).
        glove: GloveSettings,
        /// The recorded samples.
        samples: Vec<RawSample>,
        /// A sensor calibration the recorded session fitted and applied part-way
        /// (`teleop --calibrate`): applied from its sample on, the arm held until then.
        calibrated_at: Option<Box<SensorCalibrationApplied>>,
    },
    /// A glove on a serial link, live: the session runs against the wall clock.
    Live(Box<LiveSettings>),
}

impl SessionInput {
    /// Checks the scenario and the glove settings: what `run` does before it opens the input,
    /// so a recorded description is held to the checks a command's flags are.
    pub fn validate(&self) -> Result<(), SessionError> {
        let scenario = match self {
            Self::Scripted(s) | Self::SyntheticGlove { scenario: s, .. } => Some(s),
            Self::RecordedGlove { scenario, .. } => scenario.as_ref(),
            Self::Live(_) => None,
        };
        if let Some(s) = scenario {
            s.validate(&s.name)?;
        }
        match self {
            Self::Scripted(_) => Ok(()),
            Self::SyntheticGlove { glove, .. } => glove.validate(),
            Self::RecordedGlove {
                glove,
                calibrated_at,
                ..
            } => {
                glove.validate()?;
                if let Some(applied) = calibrated_at {
                    applied.calibration.validate()?;
                    applied.calibration.check_profile(&glove.profile.name)?;
                    if !applied.t.is_finite() {
                        return Err(SessionError::CalibrationTime { t: applied.t });
                    }
                }
                Ok(())
            }
            Self::Live(live) => live.glove.validate(),
        }
    }

    /// Builds the running input for a session that starts at `start`.
    pub fn open(self, start: &SessionStart) -> Box<dyn Input> {
        match self {
            Self::Scripted(scenario) => {
                Box::new(scripted::ScriptedInput::new(start.driver(&scenario), start))
            }
            // Rate mode moves the tool by the hand's tilt, which no script can aim: its user
            // watches the arm.
            Self::SyntheticGlove { scenario, glove } if glove.steers() => {
                Box::new(steering::steering(glove, start.driver(&scenario), start))
            }
            Self::SyntheticGlove { scenario, glove } if glove.closed_loop => {
                Box::new(reaching::reaching(glove, start.driver(&scenario), start))
            }
            Self::SyntheticGlove { scenario, glove } => Box::new(
                synthetic::SyntheticGloveInput::new(glove, start.driver(&scenario), start),
            ),
            Self::RecordedGlove {
                scenario,
                glove,
                samples,
                calibrated_at,
            } => Box::new(recorded::RecordedGloveInput::new(
                glove,
                scenario.map(|s| start.driver(&s)),
                &samples,
                calibrated_at,
                start,
            )),
            Self::Live(settings) => Box::new(live::LiveGloveInput::new(*settings, start)),
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::*;
    use crate::glove::SensorCorrection;

    /// A recorded glove whose recording says a calibration was applied at `t`.
    fn recorded(calibration: SensorCalibration, t: f64) -> SessionInput {
        let glove = GloveSettings::new(SensorProfile::imu6_datasheet(), EstimatorKind::Full, 0);
        SessionInput::RecordedGlove {
            scenario: None,
            glove,
            samples: Vec::new(),
            calibrated_at: Some(Box::new(SensorCalibrationApplied { t, calibration })),
        }
    }

    #[test]
    fn a_recorded_mid_session_calibration_is_checked_like_a_file() {
        // A recording is untrusted: its /glove/calibration must pass what a --calibration file
        // passes, for the glove the recording describes.
        let sound = SensorCalibration::identity("imu6-datasheet");
        assert!(recorded(sound.clone(), 12.5).validate().is_ok());
        let other = SensorCalibration::identity("seed2010");
        let e = recorded(other, 12.5).validate().unwrap_err().to_string();
        assert!(e.contains("seed2010"), "{e}");
        let mut wild = sound.clone();
        wild.accel = SensorCorrection::new(Vector3::zeros(), Matrix3::identity() * 3.0);
        assert!(recorded(wild, 12.5).validate().is_err());
        let e = recorded(sound, f64::NAN)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("NaN"), "{e}");
    }
}
