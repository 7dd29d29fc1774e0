//! Off-screen rendering with wgpu: the arm, gripper, table and ball of a session drawn from its
//! states, headless, on a GPU or on Mesa's CPU drivers (lavapipe through Vulkan, llvmpipe
//! through GL/EGL).
//!
//! The flow: [`SceneModel`] (built once from the robot and the scene config) + a
//! [`FrameState`] per frame (link and ball poses, overlays) + a [`Camera`] →
//! [`Renderer::submit`] → [`Image`]s, read back through a ring of staging buffers.

pub mod camera;
pub mod font;
pub mod gpu;
pub mod image;
mod instances;
pub mod mesh;
mod pipelines;
mod readback;
pub mod renderer;
pub mod scene_model;
mod targets;
pub mod video;

pub use camera::{Camera, PRESETS, Workspace};
pub use gpu::Gpu;
pub use image::{Image, contact_sheet};
pub use renderer::{RenderSettings, Renderer, TOWARDS_LIGHT};
pub use scene_model::{FrameState, Group, Overlays, SceneModel};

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
    /// A GPU operation failed: waiting for the device, or mapping a frame for readback.
    #[error("GPU: {0}")]
    Gpu(String),
    /// A camera that cannot make an image: an unknown preset, or values [`Camera::validate`] rejects.
    #[error("camera: {0}")]
    Camera(String),
    /// Render settings out of range, or beyond what this adapter supports (image size, MSAA).
    #[error("render settings: {0}")]
    Settings(String),
    /// A URDF mesh file could not be loaded, or holds no triangles.
    #[error("mesh {path}: {message}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A frame state or call order the renderer cannot use: link poses that cannot be computed,
    /// a readback with no frame in flight, an empty contact sheet.
    #[error("frame state: {0}")]
    State(String),
    /// Encoding or decoding a PNG, or drawing a contact sheet's labels, failed.
    #[error("encoding: {0}")]
    Encode(String),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// ffmpeg could not be started, stopped taking frames or failed; the message has its output.
    #[error("video: {0}")]
    Video(String),
}
