//! Rendering a session to pictures: the options `replay` and `demo` share.

use std::path::PathBuf;

use clap::Args;

use glovetwin::analysis::frames::{CameraSpec, FramesOptions, FramesReport, OverlayFlags};
use glovetwin::render::RenderSettings;

use super::common::{parse_size, parse_vec3};

/// Where and how to render frames.
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    /// Write numbered PNG frames (frame_000000.png, …) into this directory (frames of an
    /// earlier run there are replaced).
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// Encode a video (e.g. out.mp4) through ffmpeg.
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Write one image of evenly spaced frames with their time stamps.
    #[arg(long, value_name = "FILE")]
    pub contact_sheet: Option<PathBuf>,
    /// Frames on the contact sheet.
    #[arg(long, default_value_t = 12)]
    pub sheet_frames: usize,
    /// Frames per second of session time.
    #[arg(long, allow_negative_numbers = true, default_value_t = 30.0)]
    pub fps: f64,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Camera preset: three-quarter, front, side, top.
    #[arg(long, default_value = "three-quarter")]
    pub camera: String,
    /// Camera position x,y,z (m, world frame), overriding the preset's.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<[f64; 3]>,
    /// Point the camera looks at x,y,z (m), overriding the preset's.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<[f64; 3]>,
    /// Vertical field of view (degrees).
    #[arg(long, allow_negative_numbers = true)]
    pub fov: Option<f64>,
    /// Start of the rendered span (s of session time).
    #[arg(long, allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// End of the rendered span (s).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Overlays: target (end-effector target), hand (hand pose in the arm's space), trail
    /// (the ball's path); comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub overlay: Vec<OverlayArg>,
    /// Anti-aliasing: fxaa (a post pass: fast on CPU drivers), msaa (4 samples per pixel:
    /// smoother edges, about 1.6x the time on llvmpipe) or off.
    #[arg(long, value_enum, default_value_t = AaArg::Fxaa)]
    pub aa: AaArg,
    /// No shadow map.
    #[arg(long)]
    pub no_shadows: bool,
}

/// Anti-aliasing choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AaArg {
    /// A post pass.
    Fxaa,
    /// 4 samples per pixel.
    Msaa,
    /// None.
    Off,
}

/// What can be drawn over the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OverlayArg {
    /// The end-effector target.
    Target,
    /// The hand pose in the arm's space.
    Hand,
    /// The ball's path.
    Trail,
}

impl RenderArgs {
    /// Whether any picture output was asked for.
    /// The single-file outputs (video, contact sheet), which `--force` guards; frames in
    /// `--frames DIR` replace the numbered frames of an earlier run there, as documented.
    pub fn files(&self) -> impl Iterator<Item = &std::path::Path> {
        [&self.video, &self.contact_sheet]
            .into_iter()
            .flatten()
            .map(PathBuf::as_path)
    }

    pub fn wanted(&self) -> bool {
        self.frames.is_some() || self.video.is_some() || self.contact_sheet.is_some()
    }

    /// The library's options; `images_into` adds the frames to a copy of the recording.
    pub fn options(&self, images_into: Option<PathBuf>) -> FramesOptions {
        let has = |o: OverlayArg| self.overlay.contains(&o);
        FramesOptions {
            fps: self.fps,
            settings: RenderSettings {
                width: self.size.0,
                height: self.size.1,
                msaa: if self.aa == AaArg::Msaa { 4 } else { 1 },
                fxaa: self.aa == AaArg::Fxaa,
                shadows: !self.no_shadows,
                ..Default::default()
            },
            camera: CameraSpec {
                preset: self.camera.clone(),
                eye: self.eye,
                target: self.look_at,
                fov_y_deg: self.fov,
            },
            from: self.from,
            to: self.to,
            overlays: OverlayFlags {
                target: has(OverlayArg::Target),
                hand: has(OverlayArg::Hand),
                trail: has(OverlayArg::Trail),
            },
            frames_dir: self.frames.clone(),
            video: self.video.clone(),
            contact_sheet: self.contact_sheet.clone(),
            sheet_frames: self.sheet_frames,
            images_into,
            progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        }
    }
}

/// What was rendered, on standard error.
pub fn print_frames(r: &FramesReport) {
    eprintln!(
        "rendered {} frames ({}x{}, {:.3}–{:.3} s at {} fps) on {}: {:.1} frames/s, {} triangles",
        r.frames, r.width, r.height, r.from, r.to, r.fps, r.adapter, r.frames_per_s, r.triangles
    );
    for (what, path) in [
        ("frames", &r.frames_dir),
        ("video", &r.video),
        ("contact sheet", &r.contact_sheet),
        ("images in", &r.images_into),
    ] {
        if let Some(p) = path {
            eprintln!("  {what}: {p}");
        }
    }
}
