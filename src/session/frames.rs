//! Recorded sessions as pictures: the recorded states interpolated to frame times, rendered
//! off-screen, and written as numbered PNGs, a video, a contact sheet and/or images inside a
//! copy of the recording.
//!
//! Rendering and output overlap: the renderer keeps a few frames in flight, PNG encoding runs
//! on worker threads behind a bounded queue, and ffmpeg encodes in its own process.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use prost::Message;
use serde::Serialize;

use crate::record::{self, HandEstimateMsg, RecordError, Recording};
use crate::render::{
    self, Camera, FrameState, Gpu, Image, Overlays, RenderError, RenderSettings, Renderer,
    SceneModel, contact_sheet, video::VideoWriter,
};
use crate::robot::Pose;
use crate::session::replay::{self, ReplayError};

#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Replay(#[from] ReplayError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },
    #[error("{0}")]
    Options(String),
}

/// An encoded frame and its session time (s).
pub type TimedPng = (f64, Vec<u8>);

/// Which overlays to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct OverlayFlags {
    pub target: bool,
    pub hand: bool,
    pub trail: bool,
}

/// A camera by preset name with optional overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    pub preset: String,
    pub eye: Option<[f64; 3]>,
    pub target: Option<[f64; 3]>,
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
    pub fps: f64,
    pub settings: RenderSettings,
    pub camera: CameraSpec,
    /// Session time range (s); the recording's by default.
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub overlays: OverlayFlags,
    /// Numbered PNGs (`frame_000000.png`, …).
    pub frames_dir: Option<PathBuf>,
    /// A video through ffmpeg.
    pub video: Option<PathBuf>,
    /// One image of `sheet_frames` evenly spaced frames.
    pub contact_sheet: Option<PathBuf>,
    pub sheet_frames: usize,
    /// A copy of the recording with every frame on `/camera/image`.
    pub images_into: Option<PathBuf>,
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

#[derive(Clone, Debug, Serialize)]
pub struct FramesReport {
    pub frames: usize,
    pub from: f64,
    pub to: f64,
    pub fps: f64,
    pub width: u32,
    pub height: u32,
    pub adapter: String,
    pub triangles: usize,
    pub wall_s: f64,
    /// Frames rendered and written per wall second.
    pub frames_per_s: f64,
    pub frames_dir: Option<String>,
    pub video: Option<String>,
    pub contact_sheet: Option<String>,
    pub images_into: Option<String>,
}

struct Tick {
    t: f64,
    world_from_link: Vec<Option<Pose>>,
    world_from_ball: Option<Pose>,
}

/// The recorded states of a session, ready to be sampled at any time.
pub struct Timeline {
    ticks: Vec<Tick>,
    targets: Vec<(f64, Pose)>,
    hands: Vec<(f64, Pose)>,
    trail: Vec<(f64, [f64; 3])>,
}

fn lerp_pose(a: &Pose, b: &Pose, s: f64) -> Pose {
    let p = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Pose::from_parts(Translation3::from(p), r)
}

fn fox_pose(p: &foxglove::messages::Pose) -> Option<Pose> {
    let t = p.position.as_ref()?;
    let q = p.orientation.as_ref()?;
    if ![q.x, q.y, q.z, q.w].iter().all(|v| v.is_finite()) {
        return None;
    }
    let rotation = UnitQuaternion::try_new(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z), 1e-12)?;
    let pose = Pose::from_parts(Translation3::new(t.x, t.y, t.z), rotation);
    pose.translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        .then_some(pose)
}

/// Index of the last sample at or before `t` and the fraction towards the next.
fn bracket<T>(samples: &[T], time: impl Fn(&T) -> f64, t: f64) -> Option<(usize, usize, f64)> {
    if samples.is_empty() {
        return None;
    }
    let i = samples.partition_point(|s| time(s) <= t);
    if i == 0 {
        return Some((0, 0, 0.0));
    }
    if i == samples.len() {
        return Some((i - 1, i - 1, 0.0));
    }
    let (t0, t1) = (time(&samples[i - 1]), time(&samples[i]));
    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    Some((i - 1, i, s.clamp(0.0, 1.0)))
}

fn sample_pose(samples: &[(f64, Pose)], t: f64) -> Option<Pose> {
    let (a, b, s) = bracket(samples, |x| x.0, t)?;
    Some(lerp_pose(&samples[a].1, &samples[b].1, s))
}

impl Timeline {
    /// Reads `/tf` (every link and the ball, per control tick), `/tool/target` and
    /// `/hand/estimate` of a recording.
    pub fn new(
        rec: &Recording,
        model: &SceneModel,
        world_from_base: &Pose,
        translation_scale: f64,
    ) -> Result<Self, FramesError> {
        let mut ticks = Vec::new();
        let mut targets = Vec::new();
        let mut hand_msgs = Vec::new();
        for (topic, log_time, data) in &rec.messages {
            let t = *log_time as f64 * 1e-9;
            match topic.as_str() {
                record::topics_names::TF => {
                    let Ok(msg) = foxglove::messages::FrameTransforms::decode(data.as_slice())
                    else {
                        continue;
                    };
                    let mut tick = Tick {
                        t,
                        world_from_link: vec![None; model.links.len()],
                        world_from_ball: None,
                    };
                    for tf in &msg.transforms {
                        let pose = fox_pose(&foxglove::messages::Pose {
                            position: tf.translation,
                            orientation: tf.rotation,
                        });
                        if tf.child_frame_id == "ball" {
                            tick.world_from_ball = pose;
                        } else if let Some(i) =
                            model.links.iter().position(|l| *l == tf.child_frame_id)
                        {
                            tick.world_from_link[i] = pose;
                        }
                    }
                    ticks.push(tick);
                }
                record::topics_names::TOOL_TARGET => {
                    if let Some(p) = foxglove::messages::PoseInFrame::decode(data.as_slice())
                        .ok()
                        .and_then(|m| m.pose)
                        .and_then(|p| fox_pose(&p))
                    {
                        targets.push((t, world_from_base * p));
                    }
                }
                record::topics_names::HAND_ESTIMATE => {
                    if let Ok(m) = serde_json::from_slice::<HandEstimateMsg>(data) {
                        hand_msgs.push(m);
                    }
                }
                _ => {}
            }
        }
        if ticks.is_empty() {
            return Err(FramesError::Options(format!(
                "{}: no /tf messages: nothing to draw",
                rec.path
            )));
        }
        targets.sort_by(|a, b| a.0.total_cmp(&b.0));
        ticks.sort_by(|a, b| a.t.total_cmp(&b.t));
        // The hand in the arm's space: the first tool target moved by the scaled hand
        // displacement and turned by the hand's rotation since its first calibrated estimate
        // (the teleop mapping without its workspace clamp, smoothing and clutch).
        let mut hands = Vec::new();
        if let Some((_, world_from_tool0)) = targets.first() {
            let first = hand_msgs.iter().find(|m| m.calibrated);
            if let Some(h0) = first {
                let p0 = Vector3::from(h0.position);
                let q = |o: [f64; 4]| {
                    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        o[3], o[0], o[1], o[2],
                    ))
                };
                let q0 = q(h0.orientation);
                let base_from_world = world_from_base.inverse();
                let base_from_tool0 = base_from_world * world_from_tool0;
                for m in hand_msgs.iter().filter(|m| m.calibrated && m.t >= h0.t) {
                    let d = (Vector3::from(m.position) - p0) * translation_scale;
                    let r = q(m.orientation) * q0.inverse() * base_from_tool0.rotation;
                    let base_from_hand = Pose::from_parts(
                        Translation3::from(base_from_tool0.translation.vector + d),
                        r,
                    );
                    if base_from_hand
                        .translation
                        .vector
                        .iter()
                        .all(|v| v.is_finite())
                    {
                        hands.push((m.t, world_from_base * base_from_hand));
                    }
                }
            }
        }
        // The ball's path, one point every 5 mm.
        let mut trail: Vec<(f64, [f64; 3])> = Vec::new();
        for tick in &ticks {
            if let Some(b) = tick.world_from_ball {
                let p: [f64; 3] = b.translation.vector.into();
                let far = trail
                    .last()
                    .is_none_or(|(_, q)| (Vector3::from(p) - Vector3::from(*q)).norm() >= 0.005);
                if far {
                    trail.push((tick.t, p));
                }
            }
        }
        Ok(Self {
            ticks,
            targets,
            hands,
            trail,
        })
    }

    /// First and last recorded state (s).
    pub fn span(&self) -> (f64, f64) {
        (
            self.ticks.first().map_or(0.0, |t| t.t),
            self.ticks.last().map_or(0.0, |t| t.t),
        )
    }

    /// The state at `t`, interpolated between the recorded ticks around it (held before the
    /// first and after the last).
    pub fn state_at(&self, t: f64, overlays: OverlayFlags) -> FrameState {
        let Some((a, b, s)) = bracket(&self.ticks, |x| x.t, t) else {
            return FrameState::default();
        };
        let (ta, tb) = (&self.ticks[a], &self.ticks[b]);
        let pair = |x: &Option<Pose>, y: &Option<Pose>| match (x, y) {
            (Some(x), Some(y)) => Some(lerp_pose(x, y, s)),
            (x, y) => x.or(*y),
        };
        FrameState {
            t,
            world_from_link: ta
                .world_from_link
                .iter()
                .zip(&tb.world_from_link)
                .map(|(x, y)| pair(x, y))
                .collect(),
            world_from_ball: pair(&ta.world_from_ball, &tb.world_from_ball),
            overlays: Overlays {
                world_from_target: overlays
                    .target
                    .then(|| sample_pose(&self.targets, t))
                    .flatten(),
                world_from_hand: overlays.hand.then(|| sample_pose(&self.hands, t)).flatten(),
                ball_trail: if overlays.trail {
                    self.trail
                        .iter()
                        .take_while(|(tt, _)| *tt <= t)
                        .map(|p| p.1)
                        .collect()
                } else {
                    Vec::new()
                },
            },
        }
    }
}

/// Frame times: `from + k / fps` for k = 0 … ⌊(to − from)·fps⌋ − 1, so a span of D seconds
/// gives exactly ⌊fps·D⌋ frames.
pub fn frame_times(from: f64, to: f64, fps: f64) -> Vec<f64> {
    let n = ((to - from) * fps + 1e-6).floor().max(0.0) as usize;
    (0..n).map(|k| from + k as f64 / fps).collect()
}

fn output_dir(dir: &Path) -> Result<(), FramesError> {
    let fail = |e: std::io::Error| FramesError::Output {
        path: dir.to_path_buf(),
        message: format!("cannot write frames here: {e}"),
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".glovetwin-write-probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

fn output_file(path: &Path) -> Result<(), FramesError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| FramesError::Output {
            path: path.to_path_buf(),
            message: format!("cannot create its directory: {e}"),
        })?;
    }
    Ok(())
}

/// Renders a recording. Frames go to every output asked for; at least one is needed.
pub fn render_recording(
    rec: &Recording,
    options: &FramesOptions,
) -> Result<FramesReport, FramesError> {
    let robot = replay::recorded_robot(rec)?;
    let scene = replay::recorded_scene(rec)?;
    let scale = rec
        .session()
        .get("mapping")
        .and_then(|m| serde_json::from_str::<crate::teleop::MappingConfig>(m).ok())
        .map_or(1.0, |m| m.translation_scale);
    let model = SceneModel::new(&robot, &scene)?;
    let timeline = Timeline::new(rec, &model, &scene.world_from_base(), scale)?;
    let (report, pngs) = render_timeline(&timeline, model, options)?;
    if let Some(out) = &options.images_into {
        // Written beside the target and moved over it, so `out` may be the recording itself.
        let tmp = out.with_extension("mcap.partial");
        record::rewrite_with_images(rec, &tmp, &pngs)?;
        std::fs::rename(&tmp, out).map_err(|e| FramesError::Output {
            path: out.clone(),
            message: format!("moving {} into place: {e}", tmp.display()),
        })?;
    }
    Ok(report)
}

/// Renders a timeline (see [`render_recording`]); also returns the encoded PNGs (session time,
/// bytes) when `images_into` asks for them.
pub fn render_timeline(
    timeline: &Timeline,
    model: SceneModel,
    options: &FramesOptions,
) -> Result<(FramesReport, Vec<TimedPng>), FramesError> {
    let o = options;
    if o.frames_dir.is_none()
        && o.video.is_none()
        && o.contact_sheet.is_none()
        && o.images_into.is_none()
    {
        return Err(FramesError::Options(
            "nothing to write: give --frames DIR, --video FILE, --contact-sheet FILE or --images"
                .into(),
        ));
    }
    if !(o.fps.is_finite() && o.fps > 0.0 && o.fps <= 1000.0) {
        return Err(FramesError::Options(format!(
            "fps {} must be in (0, 1000]",
            o.fps
        )));
    }
    o.settings.validate()?;
    let (first, last) = timeline.span();
    let from = o.from.unwrap_or(first).max(first);
    let to = o.to.unwrap_or(last).min(last);
    if to.partial_cmp(&from) != Some(std::cmp::Ordering::Greater) {
        return Err(FramesError::Options(format!(
            "empty time range {from:.3}..{to:.3} s (the recording spans {first:.3}..{last:.3} s)"
        )));
    }
    let camera = o.camera.resolve(&model.workspace)?;
    if let Some(dir) = &o.frames_dir {
        output_dir(dir)?;
    }
    for f in [&o.video, &o.contact_sheet, &o.images_into]
        .into_iter()
        .flatten()
    {
        output_file(f)?;
    }
    let times = frame_times(from, to, o.fps);
    let triangles = model.triangles();
    let mut renderer = Renderer::new(Gpu::new()?, model, o.settings)?;
    tracing::info!("rendering {} frames on {}", times.len(), renderer.adapter());
    let (w, h) = (renderer.settings().width, renderer.settings().height);
    let mut video = match &o.video {
        Some(p) => Some(VideoWriter::create(p, w, h, o.fps)?),
        None => None,
    };
    let sheet_every = (times.len() / o.sheet_frames.max(1)).max(1);
    let progress = if o.progress {
        indicatif::ProgressBar::new(times.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress.set_message("rendering");
    let started = std::time::Instant::now();
    let mut sheet: Vec<(f64, Image)> = Vec::new();
    let keep_png = o.images_into.is_some();
    let encode = o.frames_dir.is_some() || keep_png;
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(1, 8);
    let (job_tx, job_rx) = mpsc::sync_channel::<(usize, f64, Image)>(2 * workers);
    let job_rx = Arc::new(Mutex::new(job_rx));
    let (done_tx, done_rx) = mpsc::channel::<Result<(usize, f64, Option<Vec<u8>>), FramesError>>();
    let result = std::thread::scope(|scope| -> Result<Vec<(usize, f64, Vec<u8>)>, FramesError> {
        if encode {
            for _ in 0..workers {
                let (rx, tx) = (Arc::clone(&job_rx), done_tx.clone());
                let dir = o.frames_dir.clone();
                scope.spawn(move || {
                    loop {
                        let job = match rx.lock() {
                            Ok(guard) => guard.recv(),
                            Err(_) => return,
                        };
                        let Ok((k, t, img)) = job else { return };
                        let out = img.encode_png().map_err(FramesError::from).and_then(|png| {
                            if let Some(dir) = &dir {
                                let path = dir.join(format!("frame_{k:06}.png"));
                                std::fs::write(&path, &png).map_err(|e| FramesError::Output {
                                    path,
                                    message: e.to_string(),
                                })?;
                            }
                            Ok((k, t, keep_png.then_some(png)))
                        });
                        if tx.send(out).is_err() {
                            return;
                        }
                    }
                });
            }
        }
        drop(done_tx);
        let mut delivered = 0usize;
        let mut deliver = |t: f64, img: Image| -> Result<(), FramesError> {
            let k = delivered;
            delivered += 1;
            if let Some(v) = video.as_mut() {
                v.push(&img)?;
            }
            if o.contact_sheet.is_some()
                && k.is_multiple_of(sheet_every)
                && sheet.len() < o.sheet_frames
            {
                sheet.push((t, img.downscale((img.width / 480).max(1))));
            }
            if encode {
                job_tx.send((k, t, img)).map_err(|_| {
                    FramesError::Options("the PNG writers stopped (see the error before)".into())
                })?;
            }
            progress.inc(1);
            Ok(())
        };
        let run = (|| {
            for &t in &times {
                let state = timeline.state_at(t, o.overlays);
                if let Some((tf, img)) = renderer.submit(&state, &camera)? {
                    deliver(tf, img)?;
                }
            }
            for (tf, img) in renderer.finish()? {
                deliver(tf, img)?;
            }
            Ok::<(), FramesError>(())
        })();
        drop(job_tx);
        let mut pngs = Vec::new();
        let mut first_error = run.err();
        for r in done_rx {
            match r {
                Ok((k, t, Some(png))) => pngs.push((k, t, png)),
                Ok(_) => {}
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(pngs),
        }
    });
    progress.finish_and_clear();
    let mut pngs = result?;
    if let Some(v) = video.take() {
        v.finish()?;
    }
    if let Some(path) = &o.contact_sheet {
        contact_sheet(&sheet, 1920)?.save_png(path)?;
    }
    let wall_s = started.elapsed().as_secs_f64();
    pngs.sort_by_key(|p| p.0);
    let report = FramesReport {
        frames: times.len(),
        from,
        to,
        fps: o.fps,
        width: w,
        height: h,
        adapter: renderer.adapter(),
        triangles,
        wall_s,
        frames_per_s: times.len() as f64 / wall_s.max(1e-9),
        frames_dir: o.frames_dir.as_ref().map(|p| p.display().to_string()),
        video: o.video.as_ref().map(|p| p.display().to_string()),
        contact_sheet: o.contact_sheet.as_ref().map(|p| p.display().to_string()),
        images_into: o.images_into.as_ref().map(|p| p.display().to_string()),
    };
    Ok((
        report,
        pngs.into_iter().map(|(_, t, png)| (t, png)).collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_give_floor_of_fps_times_span() {
        assert_eq!(frame_times(0.0, 7.0, 30.0).len(), 210);
        assert_eq!(frame_times(1.0, 2.5, 20.0).len(), 30);
        assert_eq!(frame_times(0.0, 6.99, 30.0).len(), 209);
        let t = frame_times(2.0, 3.0, 4.0);
        assert_eq!(t, vec![2.0, 2.25, 2.5, 2.75]);
        assert!(frame_times(3.0, 3.0, 30.0).is_empty());
    }

    #[test]
    fn poses_interpolate_between_ticks_and_hold_outside() {
        let a = (0.0, Pose::translation(0.0, 0.0, 0.0));
        let b = (
            1.0,
            Pose::from_parts(
                Translation3::new(1.0, 2.0, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0),
            ),
        );
        let samples = [a, b];
        let mid = sample_pose(&samples, 0.25).unwrap();
        assert!((mid.translation.vector - Vector3::new(0.25, 0.5, 0.0)).norm() < 1e-12);
        assert!((mid.rotation.angle() - 0.25).abs() < 1e-12);
        assert_eq!(sample_pose(&samples, -1.0).unwrap(), a.1);
        assert_eq!(sample_pose(&samples, 5.0).unwrap(), b.1);
        assert!(sample_pose(&[], 0.0).is_none());
    }

    #[test]
    fn a_recording_without_tf_has_nothing_to_draw() {
        let robot = crate::robot::Robot::default_arm().unwrap();
        let scene = crate::world::SceneConfig::default();
        let model = SceneModel::new(&robot, &scene).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("empty.mcap");
        crate::record::Recorder::create(&path, &crate::record::SessionMetadata::new(), &[])
            .unwrap()
            .finish()
            .unwrap();
        let rec = crate::record::read(&path).unwrap();
        let err = Timeline::new(&rec, &model, &Pose::identity(), 1.0)
            .err()
            .unwrap();
        assert!(err.to_string().contains("no /tf messages"), "{err}");
    }
}
