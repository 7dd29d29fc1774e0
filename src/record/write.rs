//! Writing a session to MCAP.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use foxglove::Encode;
use foxglove::messages::{FrameTransform, FrameTransforms, Log, PoseInFrame, Timestamp};
use schemars::JsonSchema;
use serde::Serialize;

use super::RecordError;
use super::foxglove::{pose_to_foxglove, quat_to_xyzw};
use super::messages::{
    BallMsg, ContactsMsg, GripMsg, HandEstimateMsg, HandTruthMsg, IkMsg, JointStateMsg, LatencyMsg,
    SensorCalibrationApplied,
};
use super::topics::{self, Topic};
use crate::estimate::{GripEstimate, HandEstimate};
use crate::glove::RawSample;
use crate::glove::synthetic::HandTruth;
use crate::robot::{IkSolution, Pose};
use crate::serial::{LinkRecord, SerialRecord};
use crate::world::GraspEvent;

/// What the `glovetwin.session` metadata record holds: version, git hash, command line and every
/// parameter a replay needs.
#[derive(Clone, Debug, Default)]
pub struct SessionMetadata {
    /// Key → value, both text (numbers and JSON are written as strings), in key order.
    pub entries: BTreeMap<String, String>,
}

impl SessionMetadata {
    /// Metadata holding only `glovetwin_version` and `git_hash` (`unknown` when built without
    /// `GLOVETWIN_GIT_HASH`); add the session's parameters with [`SessionMetadata::set`].
    pub fn new() -> Self {
        let mut entries = BTreeMap::new();
        entries.insert("glovetwin_version".into(), env!("CARGO_PKG_VERSION").into());
        entries.insert(
            "git_hash".into(),
            option_env!("GLOVETWIN_GIT_HASH")
                .unwrap_or("unknown")
                .into(),
        );
        Self { entries }
    }

    /// Sets `key` (replacing any earlier value); chainable.
    pub fn set(&mut self, key: &str, value: impl Into<String>) -> &mut Self {
        self.entries.insert(key.to_string(), value.into());
        self
    }
}

/// Session time (s) → MCAP nanoseconds (negative and non-finite times clamp to 0).
fn nanos(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}

pub(super) fn stamp(t: f64) -> Option<Timestamp> {
    let ns = nanos(t);
    Timestamp::new_checked(
        u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
        (ns % 1_000_000_000) as u32,
    )
}

/// Where the MCAP bytes go: a file, or nowhere (a session only streamed live).
enum Out {
    File(BufWriter<File>),
    Discard(u64),
}

impl std::io::Write for Out {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Out::File(f) => f.write(buf),
            Out::Discard(pos) => {
                *pos += buf.len() as u64;
                Ok(buf.len())
            }
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Out::File(f) => f.flush(),
            Out::Discard(_) => Ok(()),
        }
    }
}

impl std::io::Seek for Out {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        match self {
            Out::File(f) => f.seek(to),
            Out::Discard(pos) => {
                if let std::io::SeekFrom::Current(0) = to {
                    Ok(*pos)
                } else {
                    Err(std::io::Error::other("a discarded recording cannot seek"))
                }
            }
        }
    }
}

/// A channel's topic, message encoding and schema (name, encoding, data), for the live view.
type ChannelMeta = (String, String, Option<(String, String, Vec<u8>)>);

/// Writes one session. Dropping it without [`Recorder::finish`] leaves a file whose complete
/// chunks [`super::read`] still reads.
pub struct Recorder {
    path: String,
    writer: mcap::Writer<Out>,
    /// Mirrors every message to a Foxglove live view.
    live: Option<std::sync::Arc<super::LiveServer>>,
    /// Per channel id: topic, message encoding, schema (name, encoding, data).
    meta: HashMap<u16, ChannelMeta>,
    channels: HashMap<&'static str, u16>,
    raw_channels: HashMap<String, u16>,
    sequence: u32,
    last_flush: u64,
}

/// Close a chunk at least this often (ns of session time): what a crash can lose.
const FLUSH_EVERY: u64 = 1_000_000_000;

impl Recorder {
    /// Creates `path` (and its directory) and writes the session metadata and attachments.
    pub fn create(
        path: &Path,
        metadata: &SessionMetadata,
        attachments: &[(String, String, Vec<u8>)],
    ) -> Result<Self, RecordError> {
        let shown = path.display().to_string();
        let io = |source| RecordError::Io {
            path: shown.clone(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = Out::File(BufWriter::new(File::create(path).map_err(io)?));
        let mcap_err = |e: mcap::McapError| RecordError::Mcap {
            path: shown.clone(),
            message: e.to_string(),
        };
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("glovetwin ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(file).map_err(mcap_err)?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "glovetwin.session".into(),
                metadata: metadata.entries.clone(),
            })
            .map_err(mcap_err)?;
        for (name, media_type, data) in attachments {
            writer
                .attach(&mcap::Attachment {
                    log_time: 0,
                    create_time: 0,
                    name: name.clone(),
                    media_type: media_type.clone(),
                    data: std::borrow::Cow::Borrowed(data),
                })
                .map_err(mcap_err)?;
        }
        Ok(Self {
            path: shown,
            writer,
            live: None,
            meta: HashMap::new(),
            channels: HashMap::new(),
            raw_channels: HashMap::new(),
            sequence: 0,
            last_flush: 0,
        })
    }

    /// A recorder that keeps nothing and only streams to `live`.
    pub fn stream_only(live: std::sync::Arc<super::LiveServer>) -> Result<Self, RecordError> {
        let writer = mcap::WriteOptions::new()
            .compression(None)
            .use_chunks(false)
            .emit_summary_records(false)
            .emit_message_indexes(false)
            .create(Out::Discard(0))
            .map_err(|e| RecordError::Mcap {
                path: "(live only)".into(),
                message: e.to_string(),
            })?;
        Ok(Self {
            path: "(live only)".into(),
            writer,
            live: Some(live),
            meta: HashMap::new(),
            channels: HashMap::new(),
            raw_channels: HashMap::new(),
            sequence: 0,
            last_flush: 0,
        })
    }

    /// Also streams everything written to `live`.
    pub fn with_live(mut self, live: std::sync::Arc<super::LiveServer>) -> Self {
        self.live = Some(live);
        self
    }

    fn mcap_err(&self, e: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn channel(
        &mut self,
        topic: &'static str,
        schema: Option<foxglove::Schema>,
    ) -> Result<u16, RecordError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let info: &Topic = topics::find(topic).ok_or_else(|| RecordError::Encode {
            what: "unknown topic",
            message: topic.into(),
        })?;
        let (name, encoding, data) = match schema {
            Some(s) => (s.name, s.encoding, s.data.into_owned()),
            None => (String::new(), String::new(), Vec::new()),
        };
        let schema_id = self
            .writer
            .add_schema(&name, &encoding, &data)
            .map_err(|e| self.mcap_err(e))?;
        let id = self
            .writer
            .add_channel(schema_id, topic, info.encoding, &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))?;
        self.channels.insert(topic, id);
        self.meta.insert(
            id,
            (
                topic.to_string(),
                info.encoding.to_string(),
                Some((name, encoding, data)),
            ),
        );
        Ok(id)
    }

    fn write_bytes(&mut self, channel_id: u16, t: f64, data: &[u8]) -> Result<(), RecordError> {
        self.write_at(channel_id, nanos(t), data)
    }

    fn write_at(&mut self, channel_id: u16, log_time: u64, data: &[u8]) -> Result<(), RecordError> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.mcap_err(e))?;
        if let (Some(live), Some((topic, encoding, schema))) =
            (&self.live, self.meta.get(&channel_id))
        {
            let schema = schema
                .as_ref()
                .map(|(n, e, d)| (n.as_str(), e.as_str(), d.as_slice()));
            live.publish(topic, encoding, schema, log_time, data);
        }
        if log_time >= self.last_flush + FLUSH_EVERY {
            self.writer.flush().map_err(|e| self.mcap_err(e))?;
            self.last_flush = log_time;
        }
        Ok(())
    }

    pub(super) fn json<T: Serialize + JsonSchema>(
        &mut self,
        topic: &'static str,
        t: f64,
        value: &T,
    ) -> Result<(), RecordError> {
        let id = match self.channels.get(topic) {
            Some(&id) => id,
            None => {
                let schema = json_schema::<T>(topic)?;
                self.channel(topic, Some(schema))?
            }
        };
        let data = serde_json::to_vec(value).map_err(|e| RecordError::Encode {
            what: "json",
            message: e.to_string(),
        })?;
        self.write_bytes(id, t, &data)
    }

    pub(super) fn proto<T: Encode>(
        &mut self,
        topic: &'static str,
        t: f64,
        value: &T,
    ) -> Result<(), RecordError> {
        let id = self.channel(topic, T::get_schema())?;
        let mut data = Vec::new();
        value.encode(&mut data).map_err(|e| RecordError::Encode {
            what: "protobuf",
            message: e.to_string(),
        })?;
        self.write_bytes(id, t, &data)
    }

    /// The glove input exactly as received, on `/glove/raw` at its sample time.
    pub fn glove_raw(&mut self, raw: &RawSample) -> Result<(), RecordError> {
        self.json(topics::GLOVE_RAW, raw.t, raw)
    }

    /// A synthetic glove's true hand pose (`start_from_hand`) and grip, on `/glove/truth`.
    pub fn glove_truth(&mut self, truth: &HandTruth) -> Result<(), RecordError> {
        let p = truth.position;
        self.json(
            topics::GLOVE_TRUTH,
            truth.t,
            &HandTruthMsg {
                t: truth.t,
                position: [p.x, p.y, p.z],
                orientation: quat_to_xyzw(&truth.orientation),
                grip: truth.grip,
            },
        )
    }

    /// An estimate on `/hand/estimate` (JSON) and, for the 3D panel, as a pose in frame
    /// `hand_start` on `/hand/pose`; both at the estimate's sample time.
    pub fn hand(&mut self, e: &HandEstimate) -> Result<(), RecordError> {
        let (p, v) = (e.position, e.velocity);
        self.json(
            topics::HAND_ESTIMATE,
            e.t,
            &HandEstimateMsg {
                t: e.t,
                position: [p.x, p.y, p.z],
                orientation: quat_to_xyzw(&e.orientation),
                velocity: [v.x, v.y, v.z],
                still: e.still,
                zupt: e.zupt,
                calibrated: e.calibrated,
                position_sigma: e.position_sigma,
                heading_sigma_deg: e.heading_sigma.map(f64::to_degrees),
                position_reliable: e.position_reliable,
            },
        )?;
        let pose = Pose::from_parts(nalgebra::Translation3::from(e.position), e.orientation);
        self.proto(
            topics::HAND_POSE,
            e.t,
            &PoseInFrame {
                timestamp: stamp(e.t),
                frame_id: HAND_START_FRAME.into(),
                pose: Some(pose_to_foxglove(&pose)),
            },
        )
    }

    /// The grip estimate and the clutch gesture at `t` (s of session time) on `/grip`.
    pub fn grip(&mut self, t: f64, g: &GripEstimate, clutch: bool) -> Result<(), RecordError> {
        self.json(
            topics::GRIP,
            t,
            &GripMsg {
                t,
                value: g.value,
                channels: g.channels.clone(),
                closed: g.closed,
                clutch,
            },
        )
    }

    /// One control tick's end-effector target (`base_from_tool`, in the frame of the robot's
    /// base link `base_frame`) on `/tool/target` and the IK result with the arm's inverse
    /// condition number and the tick's compute time (µs) on `/ik`.
    pub fn tool_target(
        &mut self,
        t: f64,
        base_frame: &str,
        base_from_tool: &Pose,
        ik: &IkSolution,
        inverse_condition: f64,
        compute_us: f64,
    ) -> Result<(), RecordError> {
        self.proto(
            topics::TOOL_TARGET,
            t,
            &PoseInFrame {
                timestamp: stamp(t),
                frame_id: base_frame.into(),
                pose: Some(pose_to_foxglove(base_from_tool)),
            },
        )?;
        self.json(
            topics::IK,
            t,
            &IkMsg {
                t,
                converged: ik.converged(),
                position_error: ik.position_error,
                rotation_error: ik.rotation_error,
                iterations: ik.iterations,
                restarts: ik.restarts,
                compute_us,
                inverse_condition: Some(inverse_condition),
            },
        )
    }

    /// One live glove sample's stage latencies on `/latency`.
    pub fn latency(&mut self, msg: &LatencyMsg) -> Result<(), RecordError> {
        self.json(topics::LATENCY, msg.t, msg)
    }

    /// The arm and finger joint state on `/joints`, at the message's own `t`.
    pub fn joints(&mut self, msg: &JointStateMsg) -> Result<(), RecordError> {
        self.json(topics::JOINTS, msg.t, msg)
    }

    /// World → each link, world → ball, world → each other ball (`ball_1`, `ball_2`, …),
    /// world → `hand_start` (the frame `/hand/pose` is in).
    pub fn tf(
        &mut self,
        t: f64,
        links: &[(String, Pose)],
        world_from_ball: &Pose,
        ball_velocity: [f64; 3],
        world_from_other_balls: &[Pose],
        world_from_hand_start: &Pose,
    ) -> Result<(), RecordError> {
        let transform = |child: &str, p: &Pose| {
            let fp = pose_to_foxglove(p);
            FrameTransform {
                timestamp: stamp(t),
                parent_frame_id: "world".into(),
                child_frame_id: child.into(),
                translation: fp.position,
                rotation: fp.orientation,
            }
        };
        let mut transforms: Vec<FrameTransform> =
            links.iter().map(|(name, p)| transform(name, p)).collect();
        transforms.push(transform("ball", world_from_ball));
        for (i, p) in world_from_other_balls.iter().enumerate() {
            transforms.push(transform(&other_ball_frame(i), p));
        }
        transforms.push(transform(HAND_START_FRAME, world_from_hand_start));
        self.proto(topics::TF, t, &FrameTransforms { transforms })?;
        let b = world_from_ball.translation.vector;
        self.json(
            topics::BALL,
            t,
            &BallMsg {
                t,
                position: [b.x, b.y, b.z],
                orientation: quat_to_xyzw(&world_from_ball.rotation),
                velocity: ball_velocity,
            },
        )?;
        self.proto(
            topics::BALL_POSE,
            t,
            &PoseInFrame {
                timestamp: stamp(t),
                frame_id: "world".into(),
                pose: Some(pose_to_foxglove(world_from_ball)),
            },
        )
    }

    /// Per-finger contact flags and normal forces on the ball (N) at `t` on `/contacts`.
    pub fn contacts(
        &mut self,
        t: f64,
        fingers: &[bool],
        forces: &[f64],
    ) -> Result<(), RecordError> {
        self.json(
            topics::CONTACTS,
            t,
            &ContactsMsg {
                t,
                fingers: fingers.to_vec(),
                forces: forces.to_vec(),
            },
        )
    }

    /// A grasp event on `/grasp`, and the same as an info line (level 2) on `/log`.
    pub fn grasp_event(&mut self, e: &GraspEvent) -> Result<(), RecordError> {
        self.json(topics::GRASP, e.t, e)?;
        let text = format!(
            "{:?} at {:.3} s, ball {:+.3} m above its rest",
            e.kind, e.t, e.lift
        )
        .to_lowercase();
        self.log(e.t, 2, "grasp", &text)
    }

    /// A glove link's record in session time (`/glove/link`).
    pub fn link_record(&mut self, record: &LinkRecord) -> Result<(), RecordError> {
        self.json(topics::GLOVE_LINK, record.t, record)
    }

    /// A line from a live glove's serial port (`/glove/serial`).
    pub fn serial_line(&mut self, t: f64, line: &SerialRecord) -> Result<(), RecordError> {
        self.json(topics::GLOVE_SERIAL, t, line)
    }

    /// A sensor calibration fitted during the session, from sample time `t` on
    /// (`/glove/calibration`).
    pub fn glove_calibration(
        &mut self,
        applied: &SensorCalibrationApplied,
    ) -> Result<(), RecordError> {
        self.json(topics::GLOVE_CALIBRATION, applied.t, applied)
    }

    /// A line on `/log` (warnings are level 3).
    pub fn log(&mut self, t: f64, level: i32, name: &str, text: &str) -> Result<(), RecordError> {
        self.proto(
            topics::LOG,
            t,
            &Log {
                timestamp: stamp(t),
                level,
                message: text.into(),
                name: name.into(),
                file: String::new(),
                line: 0,
            },
        )
    }

    /// Writes an already-encoded message (for `recover`), adding its channel on first use.
    pub fn raw(
        &mut self,
        topic: &str,
        message_encoding: &str,
        schema: Option<(String, String, Vec<u8>)>,
        log_time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let id = match self.raw_channels.get(topic) {
            Some(&id) => id,
            None => {
                let schema_id = match &schema {
                    Some((name, encoding, bytes)) => self
                        .writer
                        .add_schema(name, encoding, bytes)
                        .map_err(|e| self.mcap_err(e))?,
                    None => 0,
                };
                let id = self
                    .writer
                    .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
                    .map_err(|e| self.mcap_err(e))?;
                self.raw_channels.insert(topic.to_string(), id);
                self.meta.insert(
                    id,
                    (
                        topic.to_string(),
                        message_encoding.to_string(),
                        schema.clone(),
                    ),
                );
                id
            }
        };
        self.write_at(id, log_time, data)
    }

    /// The scene's geometry, once: each entity is locked to its frame, so the `/tf` transforms
    /// move it.
    pub fn scene(
        &mut self,
        t: f64,
        entities: Vec<foxglove::messages::SceneEntity>,
    ) -> Result<(), RecordError> {
        let entities = entities
            .into_iter()
            .map(|e| foxglove::messages::SceneEntity {
                timestamp: stamp(t),
                frame_locked: true,
                ..e
            })
            .collect();
        self.proto(
            topics::SCENE,
            t,
            &foxglove::messages::SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
        )
    }

    /// A rendered frame (PNG) on `/camera/image`.
    pub fn image(&mut self, t: f64, frame_id: &str, png: Vec<u8>) -> Result<(), RecordError> {
        self.proto(
            topics::CAMERA_IMAGE,
            t,
            &foxglove::messages::CompressedImage {
                timestamp: stamp(t),
                frame_id: frame_id.into(),
                data: png.into(),
                format: "png".into(),
            },
        )
    }

    /// Writes the summary and the index, and closes the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        Ok(())
    }
}

/// The frame `/hand/pose` is in: the hand's start frame (gravity-aligned, facing the way the
/// arm's base faces), drawn at the home tool point, where the hand's start maps to.
pub const HAND_START_FRAME: &str = "hand_start";

/// The frame of the scene's `i`-th other ball (from 0): `ball_1`, `ball_2`, …; the ball
/// itself is `ball`.
pub fn other_ball_frame(i: usize) -> String {
    format!("ball_{}", i + 1)
}

/// The JSON Schema of a JSON topic's messages, from the message type (fields, types, their doc
/// comments as descriptions), titled with the topic's schema name and described as the topic
/// table describes it: Foxglove shows the field names from it.
fn json_schema<T: JsonSchema>(topic: &'static str) -> Result<foxglove::Schema, RecordError> {
    let info: &Topic = topics::find(topic).ok_or_else(|| RecordError::Encode {
        what: "unknown topic",
        message: topic.into(),
    })?;
    let mut schema = schemars::schema_for!(T);
    schema.insert("title".into(), info.schema.into());
    schema.insert("description".into(), info.what.into());
    let data = serde_json::to_vec(&schema).map_err(|e| RecordError::Encode {
        what: "json schema",
        message: e.to_string(),
    })?;
    Ok(foxglove::Schema::new(info.schema, "jsonschema", data))
}
