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
pub mod scene;
mod targets;
pub mod video;

pub use camera::{Camera, PRESETS, Workspace};
pub use gpu::Gpu;
pub use image::{Image, contact_sheet};
pub use renderer::{RenderSettings, Renderer};
pub use scene::{FrameState, Group, Overlays, SceneModel};

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no graphics adapter for {backends} ({tried}): {hint}", hint = gpu::INSTALL_HINT)]
    NoAdapter { backends: String, tried: String },
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("camera: {0}")]
    Camera(String),
    #[error("render settings: {0}")]
    Settings(String),
    #[error("mesh {path}: {message}")]
    Mesh { path: PathBuf, message: String },
    #[error("frame state: {0}")]
    State(String),
    #[error("encoding: {0}")]
    Encode(String),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("video: {0}")]
    Video(String),
}
