//! Replaying recordings: a summary, the recorded states, and re-simulation from the recorded
//! raw glove input through the current pipeline, compared bit for bit with the recording.

use std::path::Path;

use serde::Serialize;

use crate::estimate::EstimatorKind;
use crate::glove::RawSample;
use crate::record::{self, JointStateMsg, RecordError, Recording, SensorCalibrationApplied};
use crate::robot::{PackagePaths, Robot, Urdf};
use crate::world::{GraspEvent, GraspEventKind};

use crate::serial::{LinkRecord, LiveFeed};
use crate::session::{
    self, DescriptionError, GloveDescription, GloveSettings, GuidedCalibration, InputDescription,
    LiveSettings, MeshSource, RobotDescription, SessionDescription, SessionInput, SessionOptions,
    SessionReport,
};

/// Why a recording cannot be summarised, replayed or re-run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file could not be read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// Its session description is missing or wrong.
    #[error("{path}: {source}")]
    Description {
        /// The recording.
        path: String,
        /// What is wrong.
        #[source]
        source: DescriptionError,
    },
    /// It lacks something a re-run needs.
    #[error("{path}: {message}")]
    Recording {
        /// The recording.
        path: String,
        /// What is missing.
        message: String,
    },
    /// Its robot does not load.
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    /// Its scene does not build.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// Its session options are out of range.
    #[error(transparent)]
    Session(#[from] crate::session::SessionError),
    /// The re-run would be recorded over its own input.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
}

/// What `info` says of a recording.
#[derive(Clone, Debug, Serialize)]
pub struct RecordingSummary {
    /// From the first to the last message (s).
    pub duration: f64,
    /// The robot's name, or why it is unknown.
    pub robot: String,
    /// What drove the arm (`direct`, `synthetic`, `recorded`, `live`), or `unknown`.
    pub input: String,
    /// The session description's layout version (absent without one).
    pub description_version: Option<u32>,
    /// Why reading stopped early, if it did.
    pub truncated: Option<String>,
    /// A `held` event was recorded.
    pub grasp_success: bool,
    /// Grasp events.
    pub events: usize,
    /// `dropped` events.
    pub drops: usize,
    /// Topics.
    pub topics: usize,
    /// Messages.
    pub messages: usize,
}

/// The recording's session description (either layout).
pub fn recorded_description(rec: &Recording) -> Result<SessionDescription, ReplayError> {
    SessionDescription::from_metadata(&rec.session()).map_err(|source| ReplayError::Description {
        path: rec.path.clone(),
        source,
    })
}

/// The summary `info` prints; a recording without a description still gets one.
pub fn summarise(rec: &Recording) -> Result<RecordingSummary, ReplayError> {
    let described = recorded_description(rec);
    let events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    Ok(RecordingSummary {
        duration: rec.duration(),
        robot: match &described {
            Ok(d) => d.robot.name.clone(),
            Err(e) => format!("unknown ({e})"),
        },
        input: described
            .as_ref()
            .map_or_else(|_| "unknown".into(), |d| d.input.kind().to_string()),
        description_version: described.as_ref().ok().map(|d| d.version),
        truncated: rec.truncated.clone(),
        grasp_success: events.iter().any(|e| e.kind == GraspEventKind::Held),
        events: events.len(),
        drops: events
            .iter()
            .filter(|e| e.kind == GraspEventKind::Dropped)
            .count(),
        topics: rec.topics.len(),
        messages: rec.messages.len(),
    })
}

/// The recorded states, twice a second: joints, ball and the events as they happened.
pub fn playback(rec: &Recording) -> Result<Vec<String>, ReplayError> {
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS)?;
    let ball: Vec<record::BallMsg> = rec.json(record::topics_names::BALL)?;
    let events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    let mut out = Vec::new();
    let mut next = 0.0;
    let mut e = 0;
    for (j, b) in joints.iter().zip(&ball) {
        while e < events.len() && events[e].t <= j.t {
            out.push(format!("{:8.3} s  event {:?}", events[e].t, events[e].kind).to_lowercase());
            e += 1;
        }
        if j.t + 1e-9 >= next {
            let q: Vec<String> = j.position.iter().map(|v| format!("{v:+.3}")).collect();
            out.push(format!(
                "{:8.3} s  ball ({:.3}, {:.3}, {:.3})  joints [{}]",
                j.t,
                b.position[0],
                b.position[1],
                b.position[2],
                q.join(" ")
            ));
            next = j.t + 0.5;
        }
    }
    Ok(out)
}

/// A re-run compared with its recording.
#[derive(Clone, Debug, Serialize)]
pub struct ResimOutcome {
    /// The re-run's report.
    pub report: SessionReport,
    /// The estimator asked for instead of the recorded one.
    pub estimator: Option<String>,
    /// Joint states compared.
    pub compared: usize,
    /// Joint states that differ in any bit (and any missing on one side).
    pub differing: usize,
    /// Joint states in the recording.
    pub recorded_states: usize,
    /// The grasp events are the same.
    pub same_events: bool,
    /// By how much the re-run differs, per quantity.
    pub differences: ResimDifferences,
}

/// The largest difference between a re-run and its recording, per quantity: how far apart two
/// runs that are not bit for bit the same are (0 throughout for identical ones).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ResimDifferences {
    /// Largest difference of a measured joint position (rad, or m for a prismatic joint) over
    /// the joint states both runs have, tick by tick.
    pub joint_position: f64,
    /// Largest difference of a measured joint velocity (rad/s or m/s).
    pub joint_velocity: f64,
    /// Largest distance between the ball centres at the same tick (m).
    pub ball_position: f64,
    /// Largest difference of a grasp event's time (s), events matched in order.
    pub event_time: f64,
    /// Joint states one run has and the other does not.
    pub missing_states: usize,
    /// Grasp events in the recording and in the re-run.
    pub events: [usize; 2],
    /// The matched grasp events are of the same kinds, and as many.
    pub same_event_kinds: bool,
}

impl ResimDifferences {
    /// Compares a recording's joint states, ball states and grasp events with a re-run's.
    pub fn between(
        old: (&[JointStateMsg], &[record::BallMsg], &[GraspEvent]),
        new: (&[JointStateMsg], &[record::BallMsg], &[GraspEvent]),
    ) -> Self {
        let largest = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let mut d = Self {
            missing_states: old.0.len().abs_diff(new.0.len()),
            events: [old.2.len(), new.2.len()],
            same_event_kinds: old.2.len() == new.2.len(),
            ..Self::default()
        };
        for (a, b) in old.0.iter().zip(new.0) {
            d.joint_position = d.joint_position.max(largest(&a.position, &b.position));
            d.joint_velocity = d.joint_velocity.max(largest(&a.velocity, &b.velocity));
        }
        for (a, b) in old.1.iter().zip(new.1) {
            let apart = (0..3)
                .map(|k| (a.position[k] - b.position[k]).powi(2))
                .sum::<f64>();
            d.ball_position = d.ball_position.max(apart.sqrt());
        }
        for (a, b) in old.2.iter().zip(new.2) {
            d.event_time = d.event_time.max((a.t - b.t).abs());
            d.same_event_kinds &= a.kind == b.kind;
        }
        d
    }
}

impl ResimOutcome {
    /// Every recorded state and event came out the same, bit for bit.
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.compared == self.recorded_states && self.same_events
    }
}

/// The robot of a recording: its attached URDF with the recorded config.
pub fn recorded_robot(rec: &Recording) -> Result<Robot, ReplayError> {
    Ok(robot_of(rec, &recorded_description(rec)?.robot)?.0)
}

/// Where the robot's meshes come from when this recording is replayed: the original files, or
/// the recording's own copies where those are gone.
pub fn recorded_mesh_source(rec: &Recording) -> Result<MeshSource, ReplayError> {
    Ok(robot_of(rec, &recorded_description(rec)?.robot)?.1)
}

/// The recorded robot, its meshes from the original files where they all still are, else from
/// the recording's attachments.
fn robot_of(rec: &Recording, robot: &RobotDescription) -> Result<(Robot, MeshSource), ReplayError> {
    let urdf_text = rec
        .attachments
        .iter()
        .find(|a| a.0 == "robot.urdf")
        .map(|a| String::from_utf8_lossy(&a.2).into_owned())
        .ok_or_else(|| ReplayError::Recording {
            path: rec.path.clone(),
            message: "no robot.urdf attachment".into(),
        })?;
    let origin = &robot.urdf_origin;
    let base_dir = Path::new(origin)
        .parent()
        .filter(|d| d.is_dir())
        .unwrap_or(Path::new("."));
    let packages = PackagePaths {
        packages: robot.config.packages.clone(),
        roots: Vec::new(),
    }
    .with_env();
    let label = format!("{} (robot.urdf attached to {})", origin, rec.path);
    let (urdf, source) = match Urdf::from_str(&urdf_text, &label, base_dir, &packages) {
        Ok(urdf) => (urdf, MeshSource::OriginalFiles),
        Err(missing @ crate::robot::RobotError::MissingMesh { .. }) => {
            let extracted = session::extract_meshes(&urdf_text, &rec.attachments).map_err(|e| {
                ReplayError::Recording {
                    path: rec.path.clone(),
                    message: format!("cannot extract the attached meshes: {e}"),
                }
            })?;
            let Some(x) = extracted else {
                return Err(missing.into());
            };
            let mut urdf = Urdf::from_str(&urdf_text, &label, &x.base_dir, &x.packages)?;
            urdf.extracted_meshes = Some(x.dir);
            (urdf, MeshSource::Attachments)
        }
        Err(e) => return Err(e.into()),
    };
    let robot = Robot::new(
        urdf,
        robot.config.clone(),
        "robot config (recording metadata)",
    )?;
    Ok((robot, source))
}

/// The scene config of a recording.
pub fn recorded_scene(rec: &Recording) -> Result<crate::world::SceneConfig, ReplayError> {
    Ok(recorded_description(rec)?.scene)
}

/// A recorded session rebuilt: its robot, options and input.
pub struct Rebuilt {
    /// The robot, from the attached URDF and the recorded config.
    pub robot: Robot,
    /// The recorded options.
    pub options: SessionOptions,
    /// The recorded input: the script, or the recorded glove stream.
    pub input: SessionInput,
    /// The description it was rebuilt from (after any overrides).
    pub description: SessionDescription,
}

/// The session's robot, options and input, rebuilt from the recording; `estimator` replaces
/// the recorded one, `params` override recorded parameters
/// ([`SessionDescription::with_params`]).
pub fn rebuild(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
    params: &[(String, String)],
) -> Result<Rebuilt, ReplayError> {
    let recorded = recorded_description(rec)?;
    let d = if params.is_empty() {
        recorded
    } else {
        recorded
            .with_params(params)
            .map_err(|source| ReplayError::Description {
                path: rec.path.clone(),
                source,
            })?
    };
    let (robot, _) = robot_of(rec, &d.robot)?;
    let mut options = SessionOptions {
        kind: d.session.clone(),
        scene: d.scene.clone(),
        anchor: d.anchor,
        control_hz: d.control_hz,
        tail: d.tail,
        ik: d.ik,
        ..SessionOptions::default()
    };
    let input = match &d.input {
        InputDescription::Direct { scenario } => SessionInput::Scripted(scenario.clone()),
        InputDescription::Glove(g) => {
            let profile = g.sensor_profile().ok_or_else(|| ReplayError::Recording {
                path: rec.path.clone(),
                message: format!("unknown sensor profile '{}'", g.profile),
            })?;
            let mut glove = GloveSettings::new(profile, estimator.unwrap_or(g.estimator), 0);
            glove.mapping = g.mapping.clone();
            glove.rest = g.rest;
            glove.calibration = g.calibration.as_deref().cloned();
            glove.conditions = g.conditions;
            glove.tremor = g.tremor.as_deref().copied().unwrap_or_default();
            glove.aim = g.aim.unwrap_or_default();
            glove.limits = g.limits.unwrap_or_default();
            glove.closed_loop = g.closed_loop;
            if let Some((input, end)) = live_link(rec, g, &glove, d.control_hz)? {
                options.duration = Some(end);
                input
            } else {
                let samples: Vec<RawSample> = rec.json(record::topics_names::GLOVE_RAW)?;
                if samples.is_empty() {
                    return Err(ReplayError::Recording {
                        path: rec.path.clone(),
                        message: "no /glove/raw messages to re-run from".into(),
                    });
                }
                let calibrated_at = rec
                    .json::<SensorCalibrationApplied>(record::topics_names::GLOVE_CALIBRATION)?
                    .into_iter()
                    .next()
                    .map(Box::new);
                SessionInput::RecordedGlove {
                    scenario: g.scenario.clone(),
                    glove,
                    samples,
                    calibrated_at,
                }
            }
        }
    };
    Ok(Rebuilt {
        robot,
        options,
        input,
        description: d,
    })
}

/// A live session's link as recorded (`/glove/link`), to re-run through the live input as it
/// ran, and the session time the session ended at; `None` for a recording without it (not
/// live, or made before the link was recorded).
fn live_link(
    rec: &Recording,
    g: &GloveDescription,
    glove: &GloveSettings,
    control_hz: f64,
) -> Result<Option<(SessionInput, f64)>, ReplayError> {
    let (Some(live), Some(format)) = (&g.live, g.format) else {
        return Ok(None);
    };
    let missing = |message: &str| ReplayError::Recording {
        path: rec.path.clone(),
        message: message.into(),
    };
    let records: Vec<LinkRecord> = rec.json(record::topics_names::GLOVE_LINK)?;
    if records.iter().any(|r| !r.t.is_finite()) {
        return Err(missing("a /glove/link record has no finite time"));
    }
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS)?;
    let last_tick = joints
        .last()
        .map(|j| j.t)
        .filter(|t| t.is_finite())
        .ok_or_else(|| missing("no /joints messages: nothing tells where the session ended"))?;
    let settings = LiveSettings {
        glove: glove.clone(),
        format,
        feed: LiveFeed::recorded(records, format, glove.profile.clone()),
        stale_after: live.stale_after,
        max_tool_speed: live.max_tool_speed,
        max_tool_turn_rate: live.max_tool_turn_rate,
        status: None,
        grip_calibration: live.grip_calibration,
        sensor_calibration: live
            .sensor_calibration
            .then_some(GuidedCalibration { save_to: None }),
        feedback: None,
    };
    // The last tick ran at `last_tick`; half a period on, the re-run stops after it too.
    let end = last_tick + 0.5 / control_hz;
    Ok(Some((SessionInput::Live(Box::new(settings)), end)))
}

/// Re-runs a recorded session and compares its joint trajectory and grasp events with the
/// recording's.
///
/// `estimator` replaces the recorded estimator and `params` override recorded parameters
/// (see [`rebuild`]); `out` keeps the re-run's recording.
pub fn resim(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
    params: &[(String, String)],
    out: Option<&Path>,
) -> Result<ResimOutcome, ReplayError> {
    if let Some(out) = out {
        crate::files::ensure_not_input(out, &[Path::new(&rec.path)])?;
    }
    let Rebuilt {
        robot,
        mut options,
        input,
        ..
    } = rebuild(rec, estimator, params)?;
    let scratch = tempfile::Builder::new()
        .suffix(".mcap")
        .tempfile()
        .map_err(|source| RecordError::Io {
            path: "a temporary file".into(),
            source,
        })?;
    let target = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| scratch.path().to_path_buf());
    options.record = Some(target.clone());
    options.note("resim_of", rec.path.clone());
    let report = session::run(robot, &options, input)?;
    let again = record::read(&target)?;
    let old: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS)?;
    let new: Vec<JointStateMsg> = again.json(record::topics_names::JOINTS)?;
    let compared = old.len().min(new.len());
    let differing = old
        .iter()
        .zip(&new)
        .filter(|(a, b)| {
            a.t.to_bits() != b.t.to_bits()
                || !bits_equal(&a.position, &b.position)
                || !bits_equal(&a.velocity, &b.velocity)
        })
        .count()
        + old.len().abs_diff(new.len());
    let old_events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    let new_events: Vec<GraspEvent> = again.json(record::topics_names::GRASP)?;
    let old_ball: Vec<record::BallMsg> = rec.json(record::topics_names::BALL)?;
    let new_ball: Vec<record::BallMsg> = again.json(record::topics_names::BALL)?;
    let differences = ResimDifferences::between(
        (&old, &old_ball, &old_events),
        (&new, &new_ball, &new_events),
    );
    Ok(ResimOutcome {
        report,
        estimator: estimator.map(|e| e.name().to_string()),
        compared,
        differing,
        recorded_states: old.len(),
        same_events: old_events == new_events,
        differences,
    })
}

fn bits_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
