//! Recordings to the formats other tools train on: [`lerobot`] writes a LeRobot v3.0 dataset
//! (parquet frames, metadata, one H.264 video per camera) from MCAP sessions.
//!
//! Downstream of every other stage: it reads recordings ([`crate::record`]) and renders them
//! ([`crate::session::frames`]); nothing imports it but the command line.

pub mod episode;
pub mod lerobot;
mod meta;
pub mod stats;
pub mod table;

use std::path::PathBuf;

/// Why an export failed; each names the file or directory concerned.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A recording that cannot be read.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    /// A recording that reads but cannot be exported as an episode.
    #[error("{path}: {message}")]
    Recording {
        /// The recording, as displayed.
        path: String,
        /// Why.
        message: String,
    },
    /// Rendering a camera's frames.
    #[error(transparent)]
    Frames(#[from] crate::session::frames::FramesError),
    /// The output directory: exists, or cannot be written, or a file in it.
    #[error("{path}: {message}")]
    Output {
        /// The directory or file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Options that cannot be exported (fps, cameras, size, no recordings).
    #[error("{0}")]
    Options(String),
}

impl ExportError {
    fn output(path: impl Into<PathBuf>, message: impl ToString) -> Self {
        Self::Output {
            path: path.into(),
            message: message.to_string(),
        }
    }
}
