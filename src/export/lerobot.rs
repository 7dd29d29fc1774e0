//! Recorded sessions as a LeRobot v3.0 dataset: one episode per recording.
//!
//! Each episode's frames are its control ticks sampled at the dataset's rate ([`episode`]);
//! each camera is rendered off-screen at exactly those times and appended to one H.264 video
//! per camera (`videos/observation.images.<camera>/chunk-000/file-000.mp4`), so episode `e`'s
//! frame `k` is the video's frame at `from_timestamp(e) + k / fps`. The videos have a key frame
//! every 2 frames and no B-frames, as LeRobot encodes its own: training samples frames at
//! random, and each then decodes from at most one frame before it. Everything is written into
//! a directory beside the output and renamed onto it when complete, so a failed export leaves
//! nothing half-written and an existing dataset is replaced only when asked.
//!
//! [`episode`]: super::episode

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::ExportError;
use super::episode::{self, EpisodeFrames};
use super::meta::{self, Dataset, Episode, VideoFeature};
use super::stats::ChannelHistogram;
use crate::analysis::frames::{self, CameraSpec};
use crate::record;
use crate::render::{Encoding, VideoWriter};
use crate::render::{Image, PRESETS, RenderSettings};

/// The task text of an episode when none is given.
pub const DEFAULT_TASK: &str = "reach for the ball, grasp it and lift it";

/// H.264 for dataset videos: LeRobot's key-frame spacing (2); CRF 23, x264's default quality.
pub const DATASET_ENCODING: Encoding = Encoding {
    crf: 23,
    key_frame_every: Some(2),
};

/// How to export.
#[derive(Clone, Debug)]
pub struct LeRobotOptions {
    /// Frames per second (LeRobot's `fps` is an integer).
    pub fps: u32,
    /// The task of every episode ([`DEFAULT_TASK`] when `None`).
    pub task: Option<String>,
    /// Camera presets, one video each ([`PRESETS`]); none: no videos.
    pub cameras: Vec<String>,
    /// Frame size and rendering quality.
    pub settings: RenderSettings,
    /// Replace an existing output directory.
    pub replace: bool,
}

impl Default for LeRobotOptions {
    fn default() -> Self {
        Self {
            fps: 30,
            task: None,
            cameras: vec![PRESETS[0].to_string()],
            settings: RenderSettings {
                width: 640,
                height: 480,
                ..Default::default()
            },
            replace: false,
        }
    }
}

/// What was exported.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReport {
    /// The dataset's directory.
    pub dir: String,
    /// Episodes (one per recording).
    pub episodes: usize,
    /// Frames over all episodes.
    pub frames: usize,
    /// Frames per second.
    pub fps: u32,
    /// Video feature keys.
    pub videos: Vec<String>,
    /// The adapter that rendered them (none without cameras).
    pub adapter: Option<String>,
    /// Episodes whose session held the ball.
    pub grasped: usize,
    /// Bytes written.
    pub bytes: u64,
    /// Wall-clock time (s).
    pub wall_s: f64,
}

/// A camera's video feature key: `observation.images.three_quarter` for `three-quarter`.
pub fn video_key(preset: &str) -> String {
    format!("observation.images.{}", preset.replace('-', "_"))
}

/// Exports `inputs` (one episode each, in order) as a dataset at `out`.
pub fn export_lerobot(
    inputs: &[PathBuf],
    out: &Path,
    o: &LeRobotOptions,
) -> Result<ExportReport, ExportError> {
    let started = std::time::Instant::now();
    check(inputs, out, o)?;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| ExportError::io(parent, e))?;
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned());
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.unwrap_or_default()))
        .suffix(".partial")
        .tempdir_in(parent)
        .map_err(|e| ExportError::io(parent, e))?;
    let (dataset, adapter) = build(inputs, tmp.path(), o)?;
    meta::write(tmp.path(), &dataset)?;
    let bytes = dir_bytes(tmp.path());
    move_into_place(tmp, out, o.replace)?;
    Ok(ExportReport {
        dir: out.display().to_string(),
        episodes: dataset.episodes.len(),
        frames: dataset.episodes.iter().map(|e| e.frames.len()).sum(),
        fps: o.fps,
        videos: dataset.videos.iter().map(|v| v.key.clone()).collect(),
        adapter,
        grasped: dataset
            .episodes
            .iter()
            .filter(|e| e.frames.grasp_success)
            .count(),
        bytes,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Everything that can be refused before any work: options, an existing output, an output
/// that holds an input.
fn check(inputs: &[PathBuf], out: &Path, o: &LeRobotOptions) -> Result<(), ExportError> {
    if inputs.is_empty() {
        return Err(ExportError::NoInputs);
    }
    if !(1..=1000).contains(&o.fps) {
        return Err(ExportError::Fps(o.fps));
    }
    if let Some(c) = o.cameras.iter().find(|c| !PRESETS.contains(&c.as_str())) {
        return Err(ExportError::UnknownCamera { name: c.clone() });
    }
    let mut keys: Vec<String> = o.cameras.iter().map(|c| video_key(c)).collect();
    keys.sort();
    if let Some(w) = keys.windows(2).find(|w| w[0] == w[1]) {
        return Err(ExportError::CameraTwice { key: w[0].clone() });
    }
    if !o.cameras.is_empty() {
        o.settings.validate().map_err(frames::FramesError::from)?;
        let (w, h) = (o.settings.width, o.settings.height);
        if w % 2 != 0 || h % 2 != 0 {
            return Err(ExportError::OddSize {
                width: w,
                height: h,
            });
        }
    }
    if let Some(task) = &o.task
        && (task.trim().is_empty() || task.len() > 1000)
    {
        return Err(ExportError::Task);
    }
    if std::fs::symlink_metadata(out).is_ok() {
        if !o.replace {
            return Err(ExportError::Exists {
                path: out.to_path_buf(),
            });
        }
        if let Some(i) = inputs.iter().find(|i| inside(i, out)) {
            return Err(ExportError::HoldsInput {
                path: out.to_path_buf(),
                input: i.clone(),
            });
        }
    }
    Ok(())
}

/// Whether `file` lies inside the directory `dir` (links followed).
fn inside(file: &Path, dir: &Path) -> bool {
    match (file.canonicalize(), dir.canonicalize()) {
        (Ok(f), Ok(d)) => f.starts_with(d),
        _ => false,
    }
}

/// One camera's video in the making.
struct CameraVideo {
    spec: CameraSpec,
    key: String,
    writer: VideoWriter,
    histogram: ChannelHistogram,
    frames: usize,
}

/// Reads, samples and renders every input, the videos into `root`; the dataset's
/// description and the adapter's name.
fn build(
    inputs: &[PathBuf],
    root: &Path,
    o: &LeRobotOptions,
) -> Result<(Dataset, Option<String>), ExportError> {
    let mut videos = open_videos(root, o)?;
    let task = o.task.clone().unwrap_or_else(|| DEFAULT_TASK.to_string());
    let mut episodes: Vec<Episode> = Vec::with_capacity(inputs.len());
    let (mut robot_type, mut adapter) = (String::new(), None);
    for path in inputs {
        let rec = record::read(path)?;
        if let Some(why) = &rec.truncated {
            tracing::warn!("{} is truncated ({why}): exporting what it holds", rec.path);
        }
        let frames = episode::sample(&rec, o.fps)?;
        same_joints(episodes.first().map(|e| &e.frames), &frames)?;
        if robot_type.is_empty() {
            robot_type = crate::analysis::recorded_description(&rec)
                .map(|d| d.robot.name)
                .unwrap_or_else(|_| "unknown".into());
        }
        for v in &mut videos {
            adapter = Some(render_episode(&rec, &frames, v, o.settings)?);
        }
        episodes.push(Episode {
            frames,
            task_index: 0,
        });
    }
    let mut features = Vec::new();
    for v in videos {
        v.writer.finish().map_err(frames::FramesError::from)?;
        features.push(VideoFeature {
            key: v.key,
            width: o.settings.width,
            height: o.settings.height,
            stats: v.histogram.stats(),
        });
    }
    let dataset = Dataset {
        fps: o.fps,
        robot_type,
        episodes,
        tasks: vec![task],
        videos: features,
    };
    Ok((dataset, adapter))
}

fn open_videos(root: &Path, o: &LeRobotOptions) -> Result<Vec<CameraVideo>, ExportError> {
    o.cameras
        .iter()
        .map(|preset| {
            let key = video_key(preset);
            let dir = root.join("videos").join(&key).join("chunk-000");
            std::fs::create_dir_all(&dir).map_err(|e| ExportError::io(&dir, e))?;
            let (w, h) = (o.settings.width, o.settings.height);
            let writer = VideoWriter::with_encoding(
                &dir.join("file-000.mp4"),
                w,
                h,
                f64::from(o.fps),
                &DATASET_ENCODING,
            )
            .map_err(frames::FramesError::from)?;
            Ok(CameraVideo {
                spec: CameraSpec {
                    preset: preset.clone(),
                    ..Default::default()
                },
                key,
                writer,
                histogram: ChannelHistogram::default(),
                frames: 0,
            })
        })
        .collect()
}

/// Renders one episode's frames into a camera's video; every 5th frame (every 4th pixel)
/// goes into the pixel statistics.
fn render_episode(
    rec: &record::Recording,
    frames: &EpisodeFrames,
    v: &mut CameraVideo,
    settings: RenderSettings,
) -> Result<String, ExportError> {
    let before = v.frames;
    let adapter = frames::render_at(rec, &v.spec, settings, &frames.times, |_, img: Image| {
        if (v.frames - before).is_multiple_of(5) {
            v.histogram.add(&img, 4);
        }
        v.frames += 1;
        v.writer.push(&img).map_err(frames::FramesError::from)
    })?;
    if v.frames - before != frames.len() {
        return Err(ExportError::Recording {
            path: rec.path.clone(),
            message: format!(
                "{} frames rendered for {} data frames",
                v.frames - before,
                frames.len()
            ),
        });
    }
    Ok(adapter)
}

/// Episodes of one dataset share their joints (LeRobot's features have one shape and names).
fn same_joints(first: Option<&EpisodeFrames>, next: &EpisodeFrames) -> Result<(), ExportError> {
    match first {
        Some(f) if f.joints != next.joints => Err(ExportError::Recording {
            path: next.source.clone(),
            message: format!(
                "its joints [{}] are not the first episode's [{}] ({}): one dataset holds one robot",
                next.joints.join(", "),
                f.joints.join(", "),
                f.source
            ),
        }),
        _ => Ok(()),
    }
}

fn dir_bytes(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() => dir_bytes(&e.path()),
            _ => e.metadata().map_or(0, |m| m.len()),
        })
        .sum()
}

/// Renames the finished `tmp` onto `out`; an existing `out` (only when `replace`) is moved
/// aside first and removed once the new one is in place.
fn move_into_place(tmp: tempfile::TempDir, out: &Path, replace: bool) -> Result<(), ExportError> {
    let fail = |e| ExportError::io(out, e);
    let old = if replace && std::fs::symlink_metadata(out).is_ok() {
        let aside = tmp.path().with_extension("old");
        std::fs::rename(out, &aside).map_err(fail)?;
        Some(aside)
    } else {
        None
    };
    let path = tmp.keep();
    if let Err(e) = std::fs::rename(&path, out) {
        if let Some(aside) = &old {
            let _ = std::fs::rename(aside, out);
        }
        let _ = std::fs::remove_dir_all(&path);
        return Err(fail(e));
    }
    if let Some(aside) = old {
        let removed = match std::fs::symlink_metadata(&aside) {
            Ok(m) if m.is_dir() => std::fs::remove_dir_all(&aside),
            _ => std::fs::remove_file(&aside),
        };
        removed.map_err(|e| ExportError::io(&aside, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_presets_become_feature_keys() {
        assert_eq!(
            video_key("three-quarter"),
            "observation.images.three_quarter"
        );
        assert_eq!(video_key("top"), "observation.images.top");
    }

    #[test]
    fn bad_options_are_refused_before_any_work() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("ds");
        let inputs = vec![PathBuf::from("a.mcap")];
        let refuse = |o: LeRobotOptions, inputs: &[PathBuf]| {
            export_lerobot(inputs, &out, &o).unwrap_err().to_string()
        };
        assert!(refuse(LeRobotOptions::default(), &[]).contains("no recordings"));
        let o = LeRobotOptions {
            fps: 0,
            ..Default::default()
        };
        assert!(refuse(o, &inputs).contains("fps 0"));
        let o = LeRobotOptions {
            cameras: vec!["fisheye".into()],
            ..Default::default()
        };
        assert!(refuse(o, &inputs).contains("unknown camera 'fisheye'"));
        let mut o = LeRobotOptions::default();
        o.settings.width = 641;
        assert!(refuse(o, &inputs).contains("even width"));
        std::fs::create_dir(&out).unwrap();
        let e = refuse(LeRobotOptions::default(), &inputs);
        assert!(e.contains("exists: refusing"), "{e}");
        assert!(!dir.path().read_dir().unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".partial")
        }));
    }

    #[test]
    fn a_forced_export_never_deletes_an_input_inside_the_output() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("ds");
        std::fs::create_dir(&out).unwrap();
        let input = out.join("session.mcap");
        std::fs::write(&input, b"x").unwrap();
        let o = LeRobotOptions {
            replace: true,
            ..Default::default()
        };
        let e = export_lerobot(std::slice::from_ref(&input), &out, &o)
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds the input"), "{e}");
        assert!(input.exists());
    }
}
