//! The recording stage: every session to an MCAP file that other tools can open.
//!
//! Chunked and zstd-compressed, with a summary and message index at the end. Foxglove's
//! well-known schemas (protobuf) where they fit, so the 3D panel shows the arm, the ball and the
//! targets without plugins; glovetwin's own JSON messages (with JSON Schemas) for the rest.
//! Log time is session time (ns); messages carry their sample time where they have one.
//! The writer closes its chunk every second of session time, so a session killed mid-way loses
//! at most that second: [`read`] reads a truncated file up to its last complete chunk, and
//! [`recover`] rewrites it as a well-formed file.

mod assist;
mod bounds;
mod foxglove;
mod messages;
mod read;
mod safety;
mod topics;
mod write;

mod live_view;

pub use live_view::LiveServer;
pub use messages::*;
pub use read::{
    MAX_RECORDING_BYTES, Recording, TopicInfo, read, read_bytes, recover, rewrite_with_images,
};
pub use safety::{MarkerState, SafetyEdge, SafetyMsg};
pub use topics::{OPTIONAL_TOPICS, TOPICS, Topic};
/// Topic names, for readers.
pub mod topics_names {
    pub use super::topics::{
        ASSIST, ASSIST_GOAL, ASSIST_GOAL_MARKER, BALL, BALL_POSE, CAMERA_IMAGE, CONTACTS,
        GLOVE_CALIBRATION, GLOVE_LINK, GLOVE_RAW, GLOVE_SERIAL, GLOVE_TRUTH, GRASP, GRIP,
        HAND_ESTIMATE, HAND_POSE, IK, JOINTS, LATENCY, LOG, SAFETY, SCENE, TF, TOOL_TARGET,
        TOOL_TARGET_MARKER,
    };
}
pub use bounds::{
    Damage, MAX_CHUNK_BYTES, MAX_COMPRESSION_RATIO, RATIO_FREE_BYTES, Sound, sound_records,
};
pub use foxglove::{pose_from_foxglove, pose_to_foxglove, quat_from_xyzw, quat_to_xyzw};
pub use write::{Recorder, SessionMetadata, other_ball_frame};

/// Why writing, reading, recovering or streaming a recording failed; the message names the file
/// (or what was being encoded) so the user knows which one to look at.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file or its directory could not be created, written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file, as given (displayed).
        path: String,
        /// What the operating system reported.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic or its header does not parse: it is not a
    /// recording at all (a merely truncated recording still reads, with `truncated` set).
    #[error("{path}: not an MCAP file ({message})")]
    NotMcap {
        /// The file, as given (or the name passed to [`read_bytes`]).
        path: String,
        /// What is wrong with its start.
        message: String,
    },
    /// The MCAP writer failed, or a recorded JSON message does not decode as the type asked for
    /// (the message then names the topic and the message's index on it).
    #[error("{path}: {message}")]
    Mcap {
        /// The file, as given (`(live only)` for a stream-only recorder).
        path: String,
        /// The MCAP library's or the JSON decoder's error.
        message: String,
    },
    /// A message could not be encoded or had no known topic, or the live view could not start:
    /// a bug, or a `--foxglove` address that cannot be served on, rather than a bad file.
    #[error("encoding a {what} message: {message}")]
    Encode {
        /// What was being done: `json`, `protobuf`, `unknown topic` or `foxglove server`.
        what: &'static str,
        /// The encoder's error, the unknown topic's name, or why the server could not bind.
        message: String,
    },
    /// An output that would overwrite an input, or a whole-file output that could not be
    /// put in place.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
}
