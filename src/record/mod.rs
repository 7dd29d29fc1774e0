//! The recording stage: every session to an MCAP file that other tools can open.
//!
//! Chunked and zstd-compressed, with a summary and message index at the end. Foxglove's
//! well-known schemas (protobuf) where they fit, so the 3D panel shows the arm, the ball and the
//! targets without plugins; glovetwin's own JSON messages (with JSON Schemas) for the rest.
//! Log time is session time (ns); messages carry their sample time where they have one.
//! The writer closes its chunk every second of session time, so a session killed mid-way loses
//! at most that second: [`read`] reads a truncated file up to its last complete chunk, and
//! [`recover`] rewrites it as a well-formed file.

pub mod foxglove;
mod messages;
mod read;
mod topics;
mod write;

pub mod live_view;

pub use live_view::LiveServer;
pub use messages::*;
pub use read::{Recording, TopicInfo, read, read_bytes, recover, rewrite_with_images};
pub use topics::{OPTIONAL_TOPICS, TOPICS, Topic};
/// Topic names, for readers.
pub mod topics_names {
    pub use super::topics::{
        BALL, BALL_POSE, CAMERA_IMAGE, CONTACTS, GLOVE_RAW, GLOVE_SERIAL, GLOVE_TRUTH, GRASP, GRIP,
        HAND_ESTIMATE, HAND_POSE, IK, JOINTS, LOG, SCENE, TF, TOOL_TARGET,
    };
}
pub use write::{Recorder, SessionMetadata};

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not an MCAP file ({message})")]
    NotMcap { path: String, message: String },
    #[error("{path}: {message}")]
    Mcap { path: String, message: String },
    #[error("encoding a {what} message: {message}")]
    Encode { what: &'static str, message: String },
}
