//! Recordings to the formats other tools train on: [`export_lerobot`] writes a LeRobot v3.0 dataset
//! (parquet frames, metadata, one H.264 video per camera) from MCAP sessions.
//!
//! Downstream of every other stage: it reads recordings ([`crate::record`]) and renders them
//! ([`crate::analysis::frames`]); nothing imports it but the command line.

mod episode;
mod lerobot;
mod meta;
mod stats;
mod table;
pub use episode::{EpisodeFrames, MAX_EPISODE_FRAMES, TOOL_TARGET_NAMES, frame_grid, sample};
pub use lerobot::{
    DATASET_ENCODING, DEFAULT_TASK, ExportReport, LeRobotOptions, export_lerobot, video_key,
};
pub use stats::{ChannelHistogram, QUANTILES, Stats};
pub use table::{Column, Table};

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
    Frames(#[from] crate::analysis::frames::FramesError),
    /// The output directory exists, and replacing it was not asked.
    #[error(
        "{path}: exists: refusing to replace it (give --force to replace it, or choose another directory)"
    )]
    Exists {
        /// The output directory.
        path: PathBuf,
    },
    /// The output directory holds one of the inputs, which replacing it would delete.
    #[error(
        "{path}: holds the input {}: replacing it would delete that recording",
        .input.display()
    )]
    HoldsInput {
        /// The output directory.
        path: PathBuf,
        /// The input inside it.
        input: PathBuf,
    },
    /// A directory of the output that cannot be made, moved or removed.
    #[error("{path}: {source}")]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A dataset file that cannot be written.
    #[error("{path}: {source}")]
    WriteFile {
        /// The file.
        path: PathBuf,
        /// Why.
        source: DatasetWriteError,
    },
    /// No recordings given.
    #[error("no recordings to export")]
    NoInputs,
    /// A frame rate outside 1..=1000.
    #[error("fps {0} must be in 1..=1000")]
    Fps(u32),
    /// A camera that is not a preset.
    #[error(
        "unknown camera '{name}' (known: {})",
        crate::render::PRESETS.join(", ")
    )]
    UnknownCamera {
        /// The name given.
        name: String,
    },
    /// Two cameras that make the same video.
    #[error("a camera is given twice ({key})")]
    CameraTwice {
        /// The video's feature key.
        key: String,
    },
    /// An odd video size, which H.264 in yuv420p cannot encode.
    #[error("size {width}x{height}: H.264 in yuv420p needs an even width and height")]
    OddSize {
        /// Width asked (pixels).
        width: u32,
        /// Height asked (pixels).
        height: u32,
    },
    /// A task text that is blank or over 1000 bytes.
    #[error("the task must be 1 to 1000 bytes of text")]
    Task,
}

/// Why one file of a dataset could not be written ([`ExportError::WriteFile`] names it).
#[derive(Debug, thiserror::Error)]
pub enum DatasetWriteError {
    /// Creating, writing or syncing it.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Encoding a parquet table.
    #[error(transparent)]
    Parquet(#[from] parquet::errors::ParquetError),
    /// Encoding a JSON file.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl ExportError {
    fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
