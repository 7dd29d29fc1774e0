//! Replaying recordings: a summary, the recorded states, and re-simulation from the recorded
//! raw glove input through the current pipeline, compared bit for bit with the recording.

use std::path::Path;

use serde::Serialize;

use crate::estimate::EstimatorKind;
use crate::glove::{RawSample, SensorProfile};
use crate::record::{self, JointStateMsg, RecordError, Recording};
use crate::robot::{PackagePaths, Robot, RobotConfig, Urdf};
use crate::scenario::Scenario;
use crate::session::demo::{self, DemoInput, DemoOptions, DemoReport, GloveInput, RecordedInput};
use crate::world::{GraspEvent, GraspEventKind};

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("{path}: {message}")]
    Recording { path: String, message: String },
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
}

#[derive(Clone, Debug, Serialize)]
pub struct RecordingSummary {
    pub duration: f64,
    pub robot: String,
    pub input: String,
    pub truncated: Option<String>,
    pub grasp_success: bool,
    pub events: usize,
    pub drops: usize,
    pub topics: usize,
    pub messages: usize,
}

pub fn summarise(rec: &Recording) -> Result<RecordingSummary, ReplayError> {
    let session = rec.session();
    let events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    Ok(RecordingSummary {
        duration: rec.duration(),
        robot: session
            .get("robot")
            .cloned()
            .unwrap_or_else(|| "unknown (no glovetwin.session metadata)".into()),
        input: session
            .get("input")
            .cloned()
            .unwrap_or_else(|| "unknown".into()),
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

#[derive(Clone, Debug, Serialize)]
pub struct ResimOutcome {
    pub report: DemoReport,
    pub estimator: Option<String>,
    /// Joint states compared, and how many differ in any bit.
    pub compared: usize,
    pub differing: usize,
    pub recorded_states: usize,
    pub same_events: bool,
}

impl ResimOutcome {
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.compared == self.recorded_states && self.same_events
    }
}

fn field<T: serde::de::DeserializeOwned>(
    rec: &Recording,
    key: &str,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<T, ReplayError> {
    let session = rec.session();
    let text = session.get(key).ok_or_else(|| ReplayError::Recording {
        path: rec.path.clone(),
        message: format!("no '{key}' in the session metadata: not a glovetwin demo recording"),
    })?;
    parse(text).map_err(|message| ReplayError::Recording {
        path: rec.path.clone(),
        message: format!("session metadata '{key}': {message}"),
    })
}

fn json<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, String> {
    serde_json::from_str(s).map_err(|e| e.to_string())
}

/// The robot of a recording: its attached URDF with the recorded config.
pub fn recorded_robot(rec: &Recording) -> Result<Robot, ReplayError> {
    let config: RobotConfig = field(rec, "robot_config", |s| {
        toml::from_str(s).map_err(|e| e.to_string())
    })?;
    let origin: String = field(rec, "robot_urdf_origin", |s| Ok(s.to_string()))?;
    let urdf_text = rec
        .attachments
        .iter()
        .find(|a| a.0 == "robot.urdf")
        .map(|a| String::from_utf8_lossy(&a.2).into_owned())
        .ok_or_else(|| ReplayError::Recording {
            path: rec.path.clone(),
            message: "no robot.urdf attachment".into(),
        })?;
    let base_dir = Path::new(&origin)
        .parent()
        .filter(|d| d.is_dir())
        .unwrap_or(Path::new("."));
    let packages = PackagePaths {
        packages: config.packages.clone(),
        roots: Vec::new(),
    }
    .with_env();
    let urdf = Urdf::from_str(
        &urdf_text,
        &format!("{} (robot.urdf attached to {})", origin, rec.path),
        base_dir,
        &packages,
    )?;
    let robot = Robot::new(urdf, config, "robot_config (recording metadata)")?;
    Ok(robot)
}

/// The scene config of a recording.
pub fn recorded_scene(rec: &Recording) -> Result<crate::world::SceneConfig, ReplayError> {
    field(rec, "scene", |s| {
        toml::from_str(s).map_err(|e| e.to_string())
    })
}

/// The session's options and robot, rebuilt from the recording.
pub fn rebuild(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
) -> Result<(Robot, DemoOptions), ReplayError> {
    rebuild_with(rec, estimator, &[])
}

/// Applies `key=value` overrides to the recorded parameters: `mapping.<field>` (the teleop
/// mapping), `rest`, `control_hz`, `tail`, and `scene.<field>` / `scene.<table|ball>.<field>`.
fn apply_params(
    rec: &Recording,
    session: &mut std::collections::BTreeMap<String, String>,
    params: &[(String, String)],
) -> Result<(), ReplayError> {
    let bad = |m: String| ReplayError::Recording {
        path: rec.path.clone(),
        message: m,
    };
    for (key, value) in params {
        let (group, field) = key.split_once('.').unwrap_or((key.as_str(), ""));
        match group {
            "rest" | "control_hz" | "tail" if field.is_empty() => {
                value
                    .parse::<f64>()
                    .map_err(|e| bad(format!("--param {key}={value}: {e}")))?;
                session.insert(group.to_string(), value.clone());
            }
            "mapping" | "scene" if !field.is_empty() => {
                let text = session.get(group).cloned().unwrap_or_default();
                let mut doc: serde_json::Value = if group == "mapping" {
                    serde_json::from_str(&text)
                        .map_err(|e| bad(format!("recorded {group}: {e}")))?
                } else {
                    let t: toml::Value =
                        toml::from_str(&text).map_err(|e| bad(format!("recorded {group}: {e}")))?;
                    serde_json::to_value(t).map_err(|e| bad(e.to_string()))?
                };
                let mut slot = &mut doc;
                for part in field.split('.') {
                    slot = slot.get_mut(part).ok_or_else(|| {
                        bad(format!("--param {key}: no field '{part}' in {group}"))
                    })?;
                }
                *slot = serde_json::from_str(value)
                    .unwrap_or_else(|_| serde_json::Value::String(value.clone()));
                let text = if group == "mapping" {
                    doc.to_string()
                } else {
                    let t: toml::Value =
                        serde_json::from_value(doc).map_err(|e| bad(e.to_string()))?;
                    toml::to_string(&t).map_err(|e| bad(e.to_string()))?
                };
                session.insert(group.to_string(), text);
            }
            _ => {
                return Err(bad(format!(
                    "--param {key}: unknown parameter (mapping.*, scene.*, rest, control_hz, tail)"
                )));
            }
        }
    }
    Ok(())
}

/// [`rebuild`] with `key=value` parameter overrides.
pub fn rebuild_with(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
    params: &[(String, String)],
) -> Result<(Robot, DemoOptions), ReplayError> {
    let patched;
    let rec = if params.is_empty() {
        rec
    } else {
        let mut copy = rec.clone();
        let mut session = copy.session();
        apply_params(rec, &mut session, params)?;
        copy.metadata.insert("glovetwin.session".into(), session);
        patched = copy;
        &patched
    };
    let scenario: Scenario = field(rec, "scenario", json)?;
    let mut options = DemoOptions::new(scenario);
    options.scene = recorded_scene(rec)?;
    options.control_hz = field(rec, "control_hz", |s| {
        s.parse::<f64>().map_err(|e| e.to_string())
    })?;
    options.tail = field(rec, "tail", |s| s.parse::<f64>().map_err(|e| e.to_string()))?;
    options.anchor = field(rec, "anchor", json)?;
    let robot = recorded_robot(rec)?;
    let input: String = field(rec, "input", |s| Ok(s.to_string()))?;
    if input != "direct" {
        let profile_name: String = field(rec, "profile", |s| Ok(s.to_string()))?;
        let profile =
            SensorProfile::by_name(&profile_name).ok_or_else(|| ReplayError::Recording {
                path: rec.path.clone(),
                message: format!("unknown sensor profile '{profile_name}'"),
            })?;
        let recorded_estimator: String = field(rec, "estimator", |s| Ok(s.to_string()))?;
        let kind = match estimator {
            Some(k) => k,
            None if recorded_estimator == "seed" => EstimatorKind::Seed,
            None => EstimatorKind::Full,
        };
        let mut glove = GloveInput::new(profile, kind, 0);
        glove.mapping = field(rec, "mapping", json)?;
        glove.rest = field(rec, "rest", |s| s.parse::<f64>().map_err(|e| e.to_string()))?;
        let samples: Vec<RawSample> = rec.json(record::topics_names::GLOVE_RAW)?;
        if samples.is_empty() {
            return Err(ReplayError::Recording {
                path: rec.path.clone(),
                message: "no /glove/raw messages to re-run from".into(),
            });
        }
        options.input = DemoInput::Recorded(Box::new(RecordedInput { glove, samples }));
    }
    Ok((robot, options))
}

/// Re-runs a recorded session and compares its joint trajectory and grasp events with the
/// recording's.
pub fn resim(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
    out: Option<&Path>,
) -> Result<ResimOutcome, ReplayError> {
    resim_with(rec, estimator, &[], out)
}

/// [`resim`] with `key=value` parameter overrides (see [`rebuild_with`]).
pub fn resim_with(
    rec: &Recording,
    estimator: Option<EstimatorKind>,
    params: &[(String, String)],
    out: Option<&Path>,
) -> Result<ResimOutcome, ReplayError> {
    let (robot, mut options) = rebuild_with(rec, estimator, params)?;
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
    options.metadata.set("resim_of", rec.path.clone());
    let report = demo::run(robot, &options)?;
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
    Ok(ResimOutcome {
        report,
        estimator: estimator.map(|e| e.name().to_string()),
        compared,
        differing,
        recorded_states: old.len(),
        same_events: old_events == new_events,
    })
}

fn bits_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
