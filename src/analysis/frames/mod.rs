//! Recorded sessions as pictures: the recorded states interpolated to frame times, rendered
//! off-screen, and written as numbered PNGs, a video, a contact sheet and/or images inside a
//! copy of the recording.
//!
//! Rendering and output overlap: the renderer keeps a few frames in flight, PNG encoding runs
//! on worker threads behind a bounded queue, and ffmpeg encodes in its own process.
//!
//! `timeline` samples the recorded states at frame times; the sinks the frames go to live in
//! `sinks`; this module checks the options, plans which frames to render and runs the loop.
//! With a contact sheet as the only output, only the sheet's frames are rendered.

mod sinks;
mod timeline;

use std::path::PathBuf;

use nalgebra::Vector3;
use serde::Serialize;

use crate::analysis::replay::{self, ReplayError};
use crate::record::{RecordError, Recording};
use crate::render::{self, Camera, Gpu, Image, RenderError, RenderSettings, Renderer, SceneModel};

use sinks::{FrameSinks, PngWriters};
pub use timeline::{Timeline, frame_times};

/// Why a recording could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    /// The renderer (adapter, settings, camera, encoding, ffmpeg).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Rebuilding the recorded robot or scene.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// Reading the recording or writing its copy with images.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A frame's PNG that cannot be written.
    #[error("{path}: {source}")]
    WriteFrame {
        /// The PNG file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The frames directory cannot be made or written in.
    #[error("{path}: cannot write frames here: {source}")]
    FramesDir {
        /// The directory.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// An output file's directory cannot be made.
    #[error("{path}: cannot create its directory: {source}")]
    OutputDir {
        /// The output file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The copy of the recording with images cannot be moved over its place.
    #[error("{path}: moving {} into place: {source}", .from.display())]
    MoveIntoPlace {
        /// The output recording.
        path: PathBuf,
        /// The finished copy beside it.
        from: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// No output asked for.
    #[error("nothing to write: give --frames DIR, --video FILE, --contact-sheet FILE or --images")]
    NothingToWrite,
    /// A frame rate outside (0, 1000].
    #[error("fps {0} must be in (0, 1000]")]
    Fps(f64),
    /// A time range with nothing in it, after clamping to the recording.
    #[error("empty time range {from:.3}..{to:.3} s (the recording spans {first:.3}..{last:.3} s)")]
    EmptyRange {
        /// Start asked, clamped (s).
        from: f64,
        /// End asked, clamped (s).
        to: f64,
        /// The recording's first time (s).
        first: f64,
        /// The recording's last time (s).
        last: f64,
    },
    /// A recording with no `/tf` messages: no poses to draw.
    #[error("{recording}: no /tf messages: nothing to draw")]
    NoTf {
        /// The recording, as displayed.
        recording: String,
    },
    /// The PNG writer threads stopped taking frames (their error is reported first).
    #[error("the PNG writers stopped (see the error before)")]
    WritersStopped,
}

/// An encoded frame and its session time (s).
pub type TimedPng = (f64, Vec<u8>);

/// Which overlays to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct OverlayFlags {
    /// The tool target's axes.
    pub target: bool,
    /// The hand's axes, mapped into the arm's space.
    pub hand: bool,
    /// The ball's path so far.
    pub trail: bool,
}

/// A camera by preset name with optional overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    /// One of [`render::PRESETS`].
    pub preset: String,
    /// The eye (world, m) instead of the preset's.
    pub eye: Option<[f64; 3]>,
    /// The point looked at (world, m) instead of the preset's.
    pub target: Option<[f64; 3]>,
    /// The vertical field of view (degrees) instead of the preset's.
    pub fov_y_deg: Option<f64>,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            preset: render::PRESETS[0].to_string(),
            eye: None,
            target: None,
            fov_y_deg: None,
        }
    }
}

impl CameraSpec {
    /// The camera for a scene's `workspace`: the preset with the overrides applied (near and
    /// far planes refitted when the eye or target moved), validated.
    pub fn resolve(&self, workspace: &render::Workspace) -> Result<Camera, RenderError> {
        let mut c = Camera::preset(&self.preset, workspace)?;
        if let Some(eye) = self.eye {
            c.eye = eye;
        }
        if let Some(target) = self.target {
            c.target = target;
        }
        if let Some(fov) = self.fov_y_deg {
            c.fov_y_deg = fov;
        }
        if self.eye.is_some() || self.target.is_some() {
            let d = (Vector3::from(c.eye) - Vector3::from(c.target)).norm();
            c.near = (0.02 * d).max(0.005);
            c.far = (d * 4.0).max(c.far);
        }
        c.validate()?;
        Ok(c)
    }
}

/// What to render and where to put it.
#[derive(Clone, Debug)]
pub struct FramesOptions {
    /// Frames per second of session time, in (0, 1000].
    pub fps: f64,
    /// Image size and quality.
    pub settings: RenderSettings,
    /// Where the camera is.
    pub camera: CameraSpec,
    /// Session time range (s); the recording's by default.
    pub from: Option<f64>,
    /// End of the session time range (s); the recording's by default.
    pub to: Option<f64>,
    /// Which overlays to draw.
    pub overlays: OverlayFlags,
    /// Numbered PNGs (`frame_000000.png`, …).
    pub frames_dir: Option<PathBuf>,
    /// A video through ffmpeg.
    pub video: Option<PathBuf>,
    /// One image of `sheet_frames` evenly spaced frames. When it is the only output, only
    /// those frames are rendered; otherwise they are picked from the frames rendered.
    pub contact_sheet: Option<PathBuf>,
    /// Frames on the contact sheet.
    pub sheet_frames: usize,
    /// A copy of the recording with every frame on `/camera/image`.
    pub images_into: Option<PathBuf>,
    /// A progress bar on stderr.
    pub progress: bool,
}

impl Default for FramesOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            settings: RenderSettings::default(),
            camera: CameraSpec::default(),
            from: None,
            to: None,
            overlays: OverlayFlags::default(),
            frames_dir: None,
            video: None,
            contact_sheet: None,
            sheet_frames: 12,
            images_into: None,
            progress: false,
        }
    }
}

/// What a run rendered and wrote.
#[derive(Clone, Debug, Serialize)]
pub struct FramesReport {
    /// Frames rendered (only the contact sheet's when it is the only output).
    pub frames: usize,
    /// Session time range rendered (s).
    pub from: f64,
    /// End of the session time range rendered (s).
    pub to: f64,
    /// Frames per second of session time asked for.
    pub fps: f64,
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// The graphics adapter, as [`Renderer::adapter`] names it.
    pub adapter: String,
    /// Triangles in the scene.
    pub triangles: usize,
    /// Wall time of rendering and writing (s).
    pub wall_s: f64,
    /// Frames rendered and written per wall second.
    pub frames_per_s: f64,
    /// The frames directory, if written.
    pub frames_dir: Option<String>,
    /// The video, if written.
    pub video: Option<String>,
    /// The contact sheet, if written.
    pub contact_sheet: Option<String>,
    /// The copy of the recording with images, if written.
    pub images_into: Option<String>,
}

/// Renders a recording. Frames go to every output asked for; at least one is needed.
pub fn render_recording(
    rec: &Recording,
    options: &FramesOptions,
) -> Result<FramesReport, FramesError> {
    let (timeline, model) = recorded_timeline(rec)?;
    let (report, pngs) = render_timeline(&timeline, model, options)?;
    if let Some(out) = &options.images_into {
        sinks::images_into_copy(rec, out, &pngs)?;
    }
    Ok(report)
}

/// The recorded states of `rec` and the scene model to draw them with.
fn recorded_timeline(rec: &Recording) -> Result<(Timeline, SceneModel), FramesError> {
    let robot = replay::recorded_robot(rec)?;
    let scene = replay::recorded_scene(rec)?;
    let scale = rec
        .session()
        .get("mapping")
        .and_then(|m| serde_json::from_str::<crate::teleop::MappingConfig>(m).ok())
        .map_or(1.0, |m| m.translation_scale);
    let model = SceneModel::new(&robot, &scene)?;
    let timeline = Timeline::new(rec, &model, &scene.world_from_base(), scale)?;
    Ok((timeline, model))
}

/// Renders `rec` at exactly `times` (s of session time, states held outside the recorded
/// span) through `camera`, handing each frame to `deliver` in order; returns the adapter's
/// name. For callers that put frames somewhere [`FramesOptions`] has no output for (the
/// LeRobot export appends every episode to one video per camera).
pub fn render_at(
    rec: &Recording,
    camera: &CameraSpec,
    settings: RenderSettings,
    times: &[f64],
    deliver: impl FnMut(f64, Image) -> Result<(), FramesError>,
) -> Result<String, FramesError> {
    let (timeline, model) = recorded_timeline(rec)?;
    settings.validate()?;
    let camera = camera.resolve(&model.workspace)?;
    let mut renderer = Renderer::new(Gpu::new()?, model, settings)?;
    let overlays = OverlayFlags::default();
    render_frames(&mut renderer, &timeline, times, &camera, overlays, deliver)?;
    Ok(renderer.adapter())
}

/// Renders a timeline (see [`render_recording`]); also returns the encoded PNGs (session time,
/// bytes) when `images_into` asks for them.
pub fn render_timeline(
    timeline: &Timeline,
    model: SceneModel,
    options: &FramesOptions,
) -> Result<(FramesReport, Vec<TimedPng>), FramesError> {
    let o = options;
    let (from, to) = checked_range(timeline, o)?;
    let camera = o.camera.resolve(&model.workspace)?;
    prepare_outputs(o)?;
    let plan = Plan::new(frame_times(from, to, o.fps), o);
    let triangles = model.triangles();
    let mut renderer = Renderer::new(Gpu::new()?, model, o.settings)?;
    tracing::info!(
        "rendering {} frames on {}",
        plan.times.len(),
        renderer.adapter()
    );
    let size = (renderer.settings().width, renderer.settings().height);
    let mut outputs = FrameSinks::open(o, plan.times.len(), plan.sheet, size)?;
    let started = std::time::Instant::now();
    let pngs = std::thread::scope(|scope| {
        let writers = PngWriters::start(scope, o);
        let run = render_frames(
            &mut renderer,
            timeline,
            &plan.times,
            &camera,
            o.overlays,
            |t, img| outputs.deliver(t, img, writers.as_ref()),
        );
        PngWriters::finish(writers, run)
    });
    let pngs = outputs.finish(pngs)?;
    let wall_s = started.elapsed().as_secs_f64();
    let frames = plan.times.len();
    let path = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
    let report = FramesReport {
        frames,
        from,
        to,
        fps: o.fps,
        width: size.0,
        height: size.1,
        adapter: renderer.adapter(),
        triangles,
        wall_s,
        frames_per_s: frames as f64 / wall_s.max(1e-9),
        frames_dir: path(&o.frames_dir),
        video: path(&o.video),
        contact_sheet: path(&o.contact_sheet),
        images_into: path(&o.images_into),
    };
    Ok((report, pngs))
}

/// Checks the options against the timeline; the session time range to render.
fn checked_range(timeline: &Timeline, o: &FramesOptions) -> Result<(f64, f64), FramesError> {
    if o.frames_dir.is_none()
        && o.video.is_none()
        && o.contact_sheet.is_none()
        && o.images_into.is_none()
    {
        return Err(FramesError::NothingToWrite);
    }
    if !(o.fps.is_finite() && o.fps > 0.0 && o.fps <= 1000.0) {
        return Err(FramesError::Fps(o.fps));
    }
    o.settings.validate()?;
    let (first, last) = timeline.span();
    let from = o.from.unwrap_or(first).max(first);
    let to = o.to.unwrap_or(last).min(last);
    if to.partial_cmp(&from) != Some(std::cmp::Ordering::Greater) {
        return Err(FramesError::EmptyRange {
            from,
            to,
            first,
            last,
        });
    }
    Ok((from, to))
}

/// Makes the output directories (and checks the frames directory can be written).
fn prepare_outputs(o: &FramesOptions) -> Result<(), FramesError> {
    if let Some(dir) = &o.frames_dir {
        sinks::output_dir(dir)?;
    }
    for f in [&o.video, &o.contact_sheet, &o.images_into]
        .into_iter()
        .flatten()
    {
        sinks::output_file(f)?;
    }
    Ok(())
}

/// The frames to render and, among them, the contact sheet's.
#[derive(Debug, PartialEq)]
struct Plan {
    /// Session times (s) of the frames to render.
    times: Vec<f64>,
    /// Indices into `times` of the contact sheet's frames.
    sheet: Vec<usize>,
}

impl Plan {
    /// Every frame at `times` (the `fps` grid), the sheet's picked from them; or, when the
    /// contact sheet is the only output, only the frames the sheet tiles (the same ones).
    fn new(times: Vec<f64>, o: &FramesOptions) -> Self {
        let sheet = sinks::sheet_picks(times.len(), o.sheet_frames);
        let sheet_only = o.contact_sheet.is_some()
            && o.frames_dir.is_none()
            && o.video.is_none()
            && o.images_into.is_none();
        if sheet_only {
            Self {
                times: sheet.iter().map(|&k| times[k]).collect(),
                sheet: (0..sheet.len()).collect(),
            }
        } else {
            Self { times, sheet }
        }
    }
}

/// Renders the frames at `times` in order, handing each to `deliver` as it comes back.
fn render_frames(
    renderer: &mut Renderer,
    timeline: &Timeline,
    times: &[f64],
    camera: &Camera,
    overlays: OverlayFlags,
    mut deliver: impl FnMut(f64, Image) -> Result<(), FramesError>,
) -> Result<(), FramesError> {
    for &t in times {
        let state = timeline.state_at(t, overlays);
        if let Some((tf, img)) = renderer.submit(&state, camera)? {
            deliver(tf, img)?;
        }
    }
    for (tf, img) in renderer.finish()? {
        deliver(tf, img)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet_options() -> FramesOptions {
        FramesOptions {
            contact_sheet: Some("sheet.png".into()),
            sheet_frames: 6,
            ..Default::default()
        }
    }

    #[test]
    fn a_contact_sheet_alone_renders_only_its_frames() {
        let times = frame_times(0.0, 7.0, 30.0);
        let plan = Plan::new(times.clone(), &sheet_options());
        assert_eq!(plan.times.len(), 6);
        assert_eq!(plan.sheet, vec![0, 1, 2, 3, 4, 5]);
        // The same frames a sheet picks when every frame is rendered.
        let with_frames = FramesOptions {
            frames_dir: Some("frames".into()),
            ..sheet_options()
        };
        let all = Plan::new(times.clone(), &with_frames);
        assert_eq!(all.times, times);
        let picked: Vec<f64> = all.sheet.iter().map(|&k| all.times[k]).collect();
        assert_eq!(plan.times, picked);
        assert_eq!(plan.times[1], 35.0 / 30.0);
    }

    #[test]
    fn any_other_output_renders_every_frame() {
        let times = frame_times(0.0, 2.0, 10.0);
        for o in [
            FramesOptions {
                video: Some("v.mp4".into()),
                ..sheet_options()
            },
            FramesOptions {
                images_into: Some("r.mcap".into()),
                ..sheet_options()
            },
            FramesOptions {
                frames_dir: Some("frames".into()),
                contact_sheet: None,
                ..sheet_options()
            },
        ] {
            assert_eq!(Plan::new(times.clone(), &o).times.len(), 20, "{o:?}");
        }
        // Fewer frames than the sheet holds: all of them, on the sheet too.
        let short = Plan::new(frame_times(0.0, 0.4, 10.0), &sheet_options());
        assert_eq!(short.times.len(), 4);
    }
}
