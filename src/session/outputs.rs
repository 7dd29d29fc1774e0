//! Where a session goes: an MCAP recording, a live Foxglove view, both (one recorder mirrors
//! every message to the view) or neither. A recording that fails stops; the session goes on
//! and the failure is in the report.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::record::{
    JointStateMsg, LatencyMsg, LiveServer, MarkerState, RecordError, Recorder, SafetyMsg,
};
use crate::robot::{IkSolution, Pose, Robot};
use crate::world::{GraspEvent, SceneConfig};

use super::attached;
use super::description::SessionDescription;
use super::input::InputRecord;

/// What one control tick did, as plain data for the outputs: the tool target and what the IK
/// made of it, the arm, the ball and the fingers after the tick's command.
#[derive(Clone, Debug)]
pub struct TickRecord {
    /// Session time (s).
    pub t: f64,
    /// The frame the target is in (the robot's base link).
    pub base_frame: String,
    /// The tool target in the base frame.
    pub base_from_tool: Pose,
    /// What the IK made of it.
    pub ik: IkSolution,
    /// The arm's inverse condition number at its new targets.
    pub inverse_condition: f64,
    /// The tick's work up to its motor targets (µs).
    pub compute_us: f64,
    /// The target marker's colour: what the safety layer is doing.
    pub marker: MarkerState,
    /// The joints: measured, targets, efforts.
    pub joints: JointStateMsg,
    /// Every arm link in the world.
    pub links: Vec<(String, Pose)>,
    /// The ball.
    pub world_from_ball: Pose,
    /// The ball's velocity (m/s).
    pub ball_velocity: [f64; 3],
    /// The scene's other balls, in order (frames `ball_1`, `ball_2`, …).
    pub world_from_other_balls: Vec<Pose>,
    /// The hand's start frame in the world.
    pub world_from_hand_start: Pose,
    /// Which fingers touch the ball.
    pub finger_contacts: Vec<bool>,
    /// Each finger's normal force on the ball (N).
    pub finger_forces: Vec<f64>,
}

/// What the pipeline records besides its input's records.
#[derive(Clone, Debug)]
pub enum SessionRecord {
    /// A control tick (`/tool/target`, `/tool/target/marker`, `/ik`, `/joints`, `/tf`,
    /// `/ball`, `/ball/pose`, `/contacts`).
    Tick(Box<TickRecord>),
    /// An intervention starting or ending (`/safety`, `/log`).
    Safety(SafetyMsg),
    /// A live sample's way through the stages (`/latency`).
    Latency(LatencyMsg),
    /// A grasp event (`/grasp`, `/log`).
    Grasp(GraspEvent),
}

/// The session's recorder, if any, and what went wrong with it.
pub struct SessionOutputs {
    recorder: Option<Recorder>,
    /// Where the recording goes (`None`: only streamed, or nothing).
    path: Option<PathBuf>,
    live_view: Option<Arc<LiveServer>>,
    /// Why recording stopped, if it did.
    error: Option<String>,
    /// The robot's base link: the frame the assist's marker is drawn in.
    base_frame: String,
    /// Next session time the live view re-sends its latched topics (the scene), for clients
    /// that connect late.
    next_latch: f64,
}

impl SessionOutputs {
    /// Nothing recorded, nothing streamed.
    pub fn none() -> Self {
        Self {
            recorder: None,
            path: None,
            live_view: None,
            error: None,
            base_frame: String::new(),
            next_latch: 1.0,
        }
    }

    /// Opens the recording at `path` (with the session's description, its URDF and meshes
    /// attached) and/or the live view, and writes the scene. A recording that cannot be
    /// created is reported, not fatal.
    pub fn open(
        path: Option<&Path>,
        live_view: Option<Arc<LiveServer>>,
        description: &SessionDescription,
        robot: &Robot,
        scene: &SceneConfig,
    ) -> Self {
        let mut out = Self::none();
        out.path = path.map(Path::to_path_buf);
        out.live_view = live_view.clone();
        out.base_frame = robot.config.base_link.clone();
        let created = match (path, live_view) {
            (Some(path), live) => {
                let attachments = attachments(robot);
                Some(
                    Recorder::create(path, &description.to_metadata(), &attachments).map(|r| {
                        match live {
                            Some(l) => r.with_live(l),
                            None => r,
                        }
                    }),
                )
            }
            (None, Some(live)) => Some(Recorder::stream_only(live)),
            (None, None) => None,
        };
        let with_scene = created.map(|r| {
            r.and_then(|mut r| {
                r.scene(0.0, super::scene_geometry::entities(robot, scene))?;
                Ok(r)
            })
        });
        match with_scene {
            Some(Ok(r)) => out.recorder = Some(r),
            Some(Err(e)) => {
                tracing::warn!("not recording: {e}");
                if out.path.is_some() {
                    out.error = Some(e.to_string());
                }
            }
            None => {}
        }
        out
    }

    /// Whether anything is being recorded or streamed.
    pub fn is_active(&self) -> bool {
        self.recorder.is_some()
    }

    /// Records through the recorder unless it already failed; a failure stops the recording
    /// (the session goes on) and is kept for the report.
    fn record(&mut self, f: impl FnOnce(&mut Recorder) -> Result<(), RecordError>) {
        if let Some(r) = self.recorder.as_mut()
            && let Err(e) = f(r)
        {
            tracing::warn!("recording stopped: {e}");
            self.error = Some(e.to_string());
            self.recorder = None;
        }
    }

    /// Writes what the input saw on the way to its command, in order: the one place the
    /// inputs' topics are written.
    pub fn input_records(&mut self, records: &[InputRecord]) {
        if records.is_empty() {
            return;
        }
        let base_frame = self.base_frame.clone();
        let base_frame = base_frame.as_str();
        self.record(|r| {
            records.iter().try_for_each(|record| match record {
                InputRecord::GloveRaw(raw) => r.glove_raw(raw),
                InputRecord::GloveTruth(truth) => r.glove_truth(truth),
                InputRecord::Hand(hand) => r.hand(hand),
                InputRecord::Grip { t, grip, clutch } => r.grip(*t, grip, *clutch),
                InputRecord::Serial(line) => r.serial_line(line.t, line),
                InputRecord::Link(record) => r.link_record(record),
                InputRecord::Calibration(applied) => r.glove_calibration(applied),
                InputRecord::Mode(change) => r.mode_change(change),
                InputRecord::Assist(state) => r.assist(state, base_frame),
                InputRecord::Log {
                    t,
                    level,
                    source,
                    text,
                } => r.log(*t, *level, source, text),
            })
        });
    }

    /// Writes what the pipeline did, in order: with [`SessionOutputs::input_records`], the one
    /// place the session's topics are written.
    pub fn session_records(&mut self, records: impl IntoIterator<Item = SessionRecord>) {
        let mut records = records.into_iter().peekable();
        if records.peek().is_none() {
            return;
        }
        self.record(|r| {
            records.try_for_each(|record| match record {
                SessionRecord::Tick(tick) => write_tick(r, &tick),
                SessionRecord::Safety(m) => r.safety(&m),
                SessionRecord::Latency(m) => r.latency(&m),
                SessionRecord::Grasp(e) => r.grasp_event(&e),
            })
        });
    }

    /// Once a second of session time, the live view re-sends its latched topics.
    pub fn tick(&mut self, t: f64) {
        if t >= self.next_latch
            && let Some(live) = &self.live_view
        {
            live.republish_latched((t * 1e9) as u64);
            self.next_latch = t + 1.0;
        }
    }

    /// Finishes the recording: where it is, and why recording failed if it did.
    pub fn finish(mut self) -> (Option<String>, Option<String>) {
        let recording = match (self.recorder.take(), &self.path) {
            (Some(r), Some(path)) => match r.finish() {
                Ok(()) => Some(path.display().to_string()),
                Err(e) => {
                    self.error = Some(e.to_string());
                    None
                }
            },
            // Only streamed, or failed earlier: nothing to finish.
            _ => None,
        };
        (recording, self.error)
    }
}

fn write_tick(r: &mut Recorder, tick: &TickRecord) -> Result<(), RecordError> {
    let t = tick.t;
    r.tool_target(
        t,
        &tick.base_frame,
        &tick.base_from_tool,
        &tick.ik,
        tick.inverse_condition,
        tick.compute_us,
    )?;
    r.target_marker(t, &tick.base_frame, &tick.base_from_tool, tick.marker)?;
    r.joints(&tick.joints)?;
    r.tf(
        t,
        &tick.links,
        &tick.world_from_ball,
        tick.ball_velocity,
        &tick.world_from_other_balls,
        &tick.world_from_hand_start,
    )?;
    r.contacts(t, &tick.finger_contacts, &tick.finger_forces)
}

/// The robot's URDF and mesh files, so the recording is self-contained; meshes are named
/// relative to the robot, never by a path of this machine ([`super::attached`]).
fn attachments(robot: &Robot) -> Vec<(String, String, Vec<u8>)> {
    let mut out = vec![(
        "robot.urdf".to_string(),
        "application/xml".to_string(),
        robot.urdf.source.clone().into_bytes(),
    )];
    // The filenames as the URDF writes them, beside the paths they resolved to (same order).
    let resolved = attached::mesh_filenames(&robot.urdf.description);
    let written = rapier3d_urdf::urdf_rs::read_from_string(&robot.urdf.source)
        .map(|r| attached::mesh_filenames(&r))
        .ok()
        .filter(|w| w.len() == resolved.len())
        .unwrap_or_else(|| resolved.clone());
    for (name, filename) in attached::attachment_names(&written)
        .into_iter()
        .zip(&resolved)
    {
        if !out.iter().any(|a| a.0 == name)
            && let Ok(bytes) = std::fs::read(filename)
        {
            out.push((name, media_type(filename).into(), bytes));
        }
    }
    out
}

fn media_type(filename: &str) -> &'static str {
    let extension = Path::new(filename)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_lowercase);
    match extension.as_deref() {
        Some("stl") => "model/stl",
        Some("obj") => "model/obj",
        Some("dae") => "model/vnd.collada+xml",
        _ => "application/octet-stream",
    }
}
