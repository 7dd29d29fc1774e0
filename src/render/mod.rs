//! Off-screen rendering with wgpu: the arm, gripper, table and ball of a session drawn from its
//! states, headless, on a GPU or on Mesa's CPU drivers (lavapipe through Vulkan, llvmpipe
//! through GL/EGL).
//!
//! The flow: [`SceneModel`] (built once from the robot and the scene config) + a
//! [`FrameState`] per frame (link and ball poses, overlays) + a [`Camera`] →
//! [`Renderer::submit`] → [`Image`]s, read back through a ring of staging buffers.

mod camera;
mod font;
mod gpu;
mod image;
mod instances;
mod mesh;
mod pipelines;
mod readback;
mod renderer;
mod scene_model;
mod targets;
mod video;

pub use camera::{Camera, PRESETS, Workspace};
pub use font::{FAMILY, register_font};
pub use gpu::Gpu;
pub use image::{Image, contact_sheet};
pub use mesh::{MAX_MESH_TRIANGLES, Mesh};
pub use renderer::{RenderSettings, Renderer, TOWARDS_LIGHT};
pub use scene_model::{
    Anchor, BALL_COLOR, BOX, CYLINDER, DEFAULT_LINK_COLOR, FrameState, Group, OTHER_BALL_COLOR,
    Overlays, Part, QUAD, SPHERE, SceneModel, TABLE_COLOR,
};
pub use video::{Encoding, VideoWriter};

use std::path::PathBuf;

/// Why rendering, or writing what it made, failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter of the allowed backends could open a device: the message says what to install.
    #[error("no graphics adapter for {backends} ({tried}): {hint}", hint = gpu::INSTALL_HINT)]
    NoAdapter {
        /// The backends searched (`WGPU_BACKEND`, or Vulkan and GL).
        backends: String,
        /// Each adapter tried and why its device did not open, or `none found`.
        tried: String,
    },
    /// Mapping a frame's staging buffer for reading failed.
    #[error("GPU: mapping the frame: {0}")]
    MapFrame(#[source] wgpu::MapRangeError),
    /// The GPU reported the frame's readback failed.
    #[error("GPU: reading the frame back: {0}")]
    ReadFrame(#[source] wgpu::BufferAsyncError),
    /// Waiting for the device failed.
    #[error("GPU: waiting for the frame: {0}")]
    Poll(#[source] wgpu::PollError),
    /// The readback's answer never came: the device dropped it.
    #[error("GPU: the frame's readback was dropped")]
    ReadbackDropped,
    /// A camera preset that does not exist.
    #[error("camera: unknown camera '{name}' (known: {})", PRESETS.join(", "))]
    UnknownCamera {
        /// The name asked for.
        name: String,
    },
    /// Camera values [`Camera::validate`] rejects.
    #[error("camera: {0}")]
    Camera(CameraProblem),
    /// An image size outside 1×1 … 8192×8192.
    #[error("render settings: image size {width}x{height} must be between 1x1 and 8192x8192")]
    ImageSize {
        /// Width asked (pixels).
        width: u32,
        /// Height asked (pixels).
        height: u32,
    },
    /// An image size beyond what this adapter's textures hold.
    #[error("render settings: image size {width}x{height} exceeds this adapter's {max}")]
    AdapterSize {
        /// Width asked (pixels).
        width: u32,
        /// Height asked (pixels).
        height: u32,
        /// The adapter's largest 2D texture side (pixels).
        max: u32,
    },
    /// A sample count other than 1 or 4.
    #[error("render settings: msaa {0} must be 1 or 4")]
    Msaa(u32),
    /// A shadow-map size outside 64 … 8192.
    #[error("render settings: shadow map size {0} must be in 64..=8192")]
    ShadowSize(u32),
    /// A URDF mesh file could not be read by the mesh loader.
    #[error("mesh {path}: {source}")]
    MeshRead {
        /// The mesh file.
        path: PathBuf,
        /// The loader's reason.
        source: std::io::Error,
    },
    /// A URDF mesh file that holds no triangles.
    #[error("mesh {path}: the file holds no triangles")]
    MeshEmpty {
        /// The mesh file.
        path: PathBuf,
    },
    /// Link poses that cannot be computed from a frame's joint values.
    #[error("frame state: {0}")]
    Poses(#[source] crate::robot::RobotError),
    /// A readback asked for with no frame in flight.
    #[error("frame state: no frame in flight")]
    NoFrameInFlight,
    /// A readback slot read that was not in flight.
    #[error("frame state: readback slot was not in flight")]
    SlotNotInFlight,
    /// A frame rendered synchronously that did not come back.
    #[error("frame state: the frame did not come back")]
    FrameLost,
    /// A contact sheet of no frames.
    #[error("frame state: a contact sheet needs at least one frame")]
    EmptySheet,
    /// Encoding a PNG failed.
    #[error("encoding: {0}")]
    PngEncode(#[source] png::EncodingError),
    /// Decoding a PNG failed.
    #[error("encoding: PNG: {0}")]
    PngDecode(#[source] png::DecodingError),
    /// A PNG that is not 8-bit RGB or RGBA.
    #[error("encoding: PNG: unsupported colour type {:?}", (.colour, .depth))]
    PngFormat {
        /// Its colour type.
        colour: png::ColorType,
        /// Its bit depth.
        depth: png::BitDepth,
    },
    /// Drawing a contact sheet's labels failed (plotters' error).
    #[error("encoding: {0}")]
    Label(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// ffmpeg is not where it was looked for.
    #[error(
        "video: '{}' not found: writing a video needs ffmpeg (apt-get install ffmpeg, or set GLOVETWIN_FFMPEG to its path)",
        .program.display()
    )]
    FfmpegMissing {
        /// The program run (`ffmpeg`, or `GLOVETWIN_FFMPEG`).
        program: PathBuf,
    },
    /// ffmpeg could not be started.
    #[error("video: starting '{}': {source}", .program.display())]
    FfmpegStart {
        /// The program run.
        program: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A frame whose size is not the video's.
    #[error("video: frame of {}x{} in a {}x{} video", .frame.0, .frame.1, .video.0, .video.1)]
    FrameSize {
        /// The frame's width and height (pixels).
        frame: (u32, u32),
        /// The video's.
        video: (u32, u32),
    },
    /// A frame pushed after the video was finished.
    #[error("video: the video is already finished")]
    VideoFinished,
    /// ffmpeg stopped reading frames (its reason comes from [`video::VideoWriter::finish`]).
    #[error("video: ffmpeg stopped taking frames for {} ({source})", .path.display())]
    FfmpegStopped {
        /// The video file.
        path: PathBuf,
        /// The pipe's error.
        source: std::io::Error,
    },
    /// Waiting for ffmpeg to exit failed.
    #[error("video: waiting for ffmpeg: {0}")]
    FfmpegWait(#[source] std::io::Error),
    /// ffmpeg exited with an error.
    #[error("video: ffmpeg failed writing {} ({status}): {}", .path.display(), .stderr.trim())]
    FfmpegFailed {
        /// The video file.
        path: PathBuf,
        /// Its exit status.
        status: std::process::ExitStatus,
        /// What it wrote to its error output.
        stderr: String,
    },
}

/// What [`Camera::validate`] rejects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CameraProblem {
    /// A NaN or infinite value.
    #[error("camera values must be finite")]
    NotFinite,
    /// The eye at the target.
    #[error("camera eye and target must differ")]
    EyeAtTarget,
    /// A field of view outside (0, 179)°.
    #[error("camera field of view must be in (0, 179) degrees")]
    FieldOfView,
    /// Near and far planes out of order.
    #[error("camera near and far planes need 0 < near < far")]
    Planes,
}
