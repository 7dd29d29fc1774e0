//! The files of a LeRobot v3.0 dataset other than its videos: the frames
//! (`data/chunk-000/file-000.parquet`), `meta/info.json`, `meta/stats.json`,
//! `meta/tasks.parquet` and `meta/episodes/chunk-000/file-000.parquet`, laid out as LeRobot's
//! `LeRobotDatasetMetadata` and `LeRobotDataset` read them.
//!
//! Every episode goes into one data file and one episodes file (LeRobot rolls over to a new
//! file at 100 MB; a 17 s episode at 30 fps is about 57 kB of parquet, so a new file would
//! start after some 1 700 episodes: not split yet, and LeRobot reads a larger file as well).

use std::io::Write;
use std::path::Path;

use serde_json::{Value, json};

use super::episode::{EpisodeFrames, TOOL_TARGET_NAMES};
use super::stats::Stats;
use super::table::{Column, Table};
use super::{DatasetWriteError, ExportError};

/// LeRobot's dataset layout version this writes.
pub const CODEBASE_VERSION: &str = "v3.0";
/// Where the frames go (LeRobot's default `data_path`, chunk 0, file 0).
pub const DATA_FILE: &str = "data/chunk-000/file-000.parquet";
/// The episodes' metadata.
pub const EPISODES_FILE: &str = "meta/episodes/chunk-000/file-000.parquet";
/// LeRobot's `data_path` template.
const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
/// LeRobot's `video_path` template.
const VIDEO_PATH: &str = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4";

/// One episode and the task it performs.
pub struct Episode {
    /// Its frames.
    pub frames: EpisodeFrames,
    /// Index into [`Dataset::tasks`].
    pub task_index: usize,
}

/// One camera's video: every episode's frames in order, in one file.
pub struct VideoFeature {
    /// The feature key, `observation.images.<camera>`.
    pub key: String,
    /// Frame size (pixels).
    pub width: u32,
    /// Frame size (pixels).
    pub height: u32,
    /// Pixel statistics over the frames sampled.
    pub stats: Stats,
}

/// What the metadata describes.
pub struct Dataset {
    /// Frames per second.
    pub fps: u32,
    /// The robot's name.
    pub robot_type: String,
    /// Episodes, in episode-index order.
    pub episodes: Vec<Episode>,
    /// Task texts, by task index.
    pub tasks: Vec<String>,
    /// One per camera.
    pub videos: Vec<VideoFeature>,
}

impl Dataset {
    fn joints(&self) -> &[String] {
        self.episodes.first().map_or(&[], |e| &e.frames.joints)
    }

    fn total_frames(&self) -> usize {
        self.episodes.iter().map(|e| e.frames.len()).sum()
    }
}

/// Writes every file but the videos into `root`.
pub fn write(root: &Path, d: &Dataset) -> Result<(), ExportError> {
    write_table(root, DATA_FILE, &data_table(d))?;
    write_table(root, EPISODES_FILE, &episodes_table(d))?;
    write_table(root, "meta/tasks.parquet", &tasks_table(&d.tasks))?;
    write_json(root, "meta/info.json", &info(d))?;
    write_json(root, "meta/stats.json", &stats(d))
}

fn write_file(
    root: &Path,
    relative: &str,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), DatasetWriteError>,
) -> Result<(), ExportError> {
    let path = root.join(relative);
    write_synced(&path, write).map_err(|source| ExportError::WriteFile { path, source })
}

/// Creates `path` (and its directory), has `write` fill it, and syncs it to disk.
fn write_synced(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), DatasetWriteError>,
) -> Result<(), DatasetWriteError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    write(&mut w)?;
    let file = w
        .into_inner()
        .map_err(std::io::IntoInnerError::into_error)?;
    file.sync_all()?;
    Ok(())
}

fn write_table(root: &Path, relative: &str, table: &Table) -> Result<(), ExportError> {
    write_file(root, relative, |w| Ok(table.write(w)?))
}

fn write_json(root: &Path, relative: &str, value: &Value) -> Result<(), ExportError> {
    write_file(root, relative, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        Ok(w.write_all(b"\n")?)
    })
}

/// The frame columns of some episodes, in row order: the features and LeRobot's five index
/// columns. Built once for the data file and once per episode for its statistics, so the
/// statistics are of exactly the values written.
struct FrameColumns {
    width: usize,
    state: Vec<f32>,
    action: Vec<f32>,
    tool_target: Vec<f32>,
    timestamp: Vec<f32>,
    frame_index: Vec<i64>,
    episode_index: Vec<i64>,
    index: Vec<i64>,
    task_index: Vec<i64>,
}

impl FrameColumns {
    /// `episodes`: episode index, the episode, and its first row in the whole dataset.
    fn of<'a>(episodes: impl Iterator<Item = (usize, &'a Episode, usize)>, fps: u32) -> Self {
        let mut c = Self {
            width: 0,
            state: Vec::new(),
            action: Vec::new(),
            tool_target: Vec::new(),
            timestamp: Vec::new(),
            frame_index: Vec::new(),
            episode_index: Vec::new(),
            index: Vec::new(),
            task_index: Vec::new(),
        };
        for (e, ep, start) in episodes {
            let f = &ep.frames;
            c.width = f.joints.len();
            c.state.extend(&f.state);
            c.action.extend(&f.action);
            c.tool_target.extend(&f.tool_target);
            for k in 0..f.len() {
                c.timestamp.push((k as f64 / f64::from(fps)) as f32);
                c.frame_index.push(k as i64);
                c.episode_index.push(e as i64);
                c.index.push((start + k) as i64);
                c.task_index.push(ep.task_index as i64);
            }
        }
        c
    }

    /// As the data file's table.
    fn into_table(self) -> Table {
        let rows = |width: usize, values: Vec<f32>| Column::F32Rows { width, values };
        Table::new()
            .column("observation.state", rows(self.width, self.state))
            .column("action", rows(self.width, self.action))
            .column(
                "action.tool_target",
                rows(TOOL_TARGET_NAMES.len(), self.tool_target),
            )
            .column("timestamp", Column::F32(self.timestamp))
            .column("frame_index", Column::I64(self.frame_index))
            .column("episode_index", Column::I64(self.episode_index))
            .column("index", Column::I64(self.index))
            .column("task_index", Column::I64(self.task_index))
    }

    /// Every column's statistics, by feature.
    fn stats(&self) -> Vec<(&'static str, Stats)> {
        let ints = |v: &[i64]| Stats::of_scalars(v.iter().map(|&x| x as f64));
        vec![
            ("observation.state", Stats::of_rows(&self.state, self.width)),
            ("action", Stats::of_rows(&self.action, self.width)),
            (
                "action.tool_target",
                Stats::of_rows(&self.tool_target, TOOL_TARGET_NAMES.len()),
            ),
            ("timestamp", Stats::of_rows(&self.timestamp, 1)),
            ("frame_index", ints(&self.frame_index)),
            ("episode_index", ints(&self.episode_index)),
            ("index", ints(&self.index)),
            ("task_index", ints(&self.task_index)),
        ]
    }
}

/// The columns of every episode (`None`) or of one.
fn columns(d: &Dataset, only: Option<usize>) -> FrameColumns {
    let starts = starts(d);
    let episodes = d
        .episodes
        .iter()
        .enumerate()
        .filter(|(e, _)| only.is_none_or(|o| o == *e))
        .map(|(e, ep)| (e, ep, starts[e]));
    FrameColumns::of(episodes, d.fps)
}

/// Every frame: the features, then LeRobot's five index columns.
fn data_table(d: &Dataset) -> Table {
    columns(d, None).into_table()
}

fn starts(d: &Dataset) -> Vec<usize> {
    let mut first = 0;
    d.episodes
        .iter()
        .map(|e| {
            let s = first;
            first += e.frames.len();
            s
        })
        .collect()
}

/// One row per episode: its length, tasks, where its frames and video spans are, its
/// statistics, and glovetwin's own columns (source recording, grasp outcome).
fn episodes_table(d: &Dataset) -> Table {
    let n = d.episodes.len();
    let starts = starts(d);
    let lengths: Vec<i64> = d.episodes.iter().map(|e| e.frames.len() as i64).collect();
    let zeros = || Column::I64(vec![0; n]);
    let mut t = Table::new()
        .column("episode_index", Column::I64((0..n as i64).collect()))
        .column(
            "tasks",
            Column::StrLists(
                d.episodes
                    .iter()
                    .map(|e| vec![d.tasks[e.task_index].clone()])
                    .collect(),
            ),
        )
        .column("length", Column::I64(lengths.clone()))
        .column("data/chunk_index", zeros())
        .column("data/file_index", zeros())
        .column(
            "dataset_from_index",
            Column::I64(starts.iter().map(|&s| s as i64).collect()),
        )
        .column(
            "dataset_to_index",
            Column::I64(
                starts
                    .iter()
                    .zip(&lengths)
                    .map(|(&s, l)| s as i64 + l)
                    .collect(),
            ),
        );
    let fps = f64::from(d.fps);
    for v in &d.videos {
        let from: Vec<f64> = starts.iter().map(|&s| s as f64 / fps).collect();
        let to: Vec<f64> = from
            .iter()
            .zip(&lengths)
            .map(|(f, &l)| f + l as f64 / fps)
            .collect();
        t = t
            .column(&format!("videos/{}/chunk_index", v.key), zeros())
            .column(&format!("videos/{}/file_index", v.key), zeros())
            .column(
                &format!("videos/{}/from_timestamp", v.key),
                Column::F64(from),
            )
            .column(&format!("videos/{}/to_timestamp", v.key), Column::F64(to));
    }
    t = t
        .column("meta/episodes/chunk_index", zeros())
        .column("meta/episodes/file_index", zeros());
    let per_episode: Vec<Vec<(&str, Stats)>> =
        (0..n).map(|e| columns(d, Some(e)).stats()).collect();
    if let Some(first) = per_episode.first() {
        for (f, (feature, stats)) in first.iter().enumerate() {
            for (s, (key, _)) in stats.entries().iter().enumerate() {
                let name = format!("stats/{feature}/{key}");
                let column = if *key == "count" {
                    Column::I64Lists(
                        per_episode
                            .iter()
                            .map(|e| vec![e[f].1.count as i64])
                            .collect(),
                    )
                } else {
                    Column::F64Lists(
                        per_episode
                            .iter()
                            .map(|e| e[f].1.entries()[s].1.clone())
                            .collect(),
                    )
                };
                t = t.column(&name, column);
            }
        }
    }
    t.column(
        "glovetwin/source",
        Column::Str(d.episodes.iter().map(|e| e.frames.source.clone()).collect()),
    )
    .column(
        "glovetwin/grasp_success",
        Column::Bool(d.episodes.iter().map(|e| e.frames.grasp_success).collect()),
    )
}

/// `meta/tasks.parquet`: as pandas writes LeRobot's task frame, the task text as the index
/// (pandas' footer metadata says so) and `task_index` as the column.
fn tasks_table(tasks: &[String]) -> Table {
    let pandas = json!({
        "index_columns": ["task"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
                            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
             "numpy_type": "int64", "metadata": null},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
             "numpy_type": "object", "metadata": null}
        ],
        "creator": {"library": "glovetwin", "version": env!("CARGO_PKG_VERSION")},
        "pandas_version": "2.2.3"
    });
    Table::new()
        .column("task_index", Column::I64((0..tasks.len() as i64).collect()))
        .column("task", Column::Str(tasks.to_vec()))
        .metadata("pandas", pandas.to_string())
}

/// `meta/info.json`.
fn info(d: &Dataset) -> Value {
    let scalar = |dtype: &str| json!({"dtype": dtype, "shape": [1], "names": null});
    let mut features = serde_json::Map::new();
    let joints = d.joints();
    features.insert(
        "observation.state".into(),
        json!({"dtype": "float32", "shape": [joints.len()], "names": joints}),
    );
    features.insert(
        "action".into(),
        json!({"dtype": "float32", "shape": [joints.len()], "names": joints}),
    );
    features.insert(
        "action.tool_target".into(),
        json!({"dtype": "float32", "shape": [TOOL_TARGET_NAMES.len()], "names": TOOL_TARGET_NAMES}),
    );
    for v in &d.videos {
        features.insert(
            v.key.clone(),
            json!({
                "dtype": "video",
                "shape": [v.height, v.width, 3],
                "names": ["height", "width", "channels"],
                "info": {
                    "video.height": v.height, "video.width": v.width, "video.codec": "h264",
                    "video.pix_fmt": "yuv420p", "video.is_depth_map": false,
                    "video.fps": d.fps, "video.channels": 3, "has_audio": false
                }
            }),
        );
    }
    features.insert("timestamp".into(), scalar("float32"));
    for k in ["frame_index", "episode_index", "index", "task_index"] {
        features.insert(k.into(), scalar("int64"));
    }
    json!({
        "codebase_version": CODEBASE_VERSION,
        "robot_type": d.robot_type,
        "total_episodes": d.episodes.len(),
        "total_frames": d.total_frames(),
        "total_tasks": d.tasks.len(),
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": d.fps,
        "splits": {"train": format!("0:{}", d.episodes.len())},
        "data_path": DATA_PATH,
        "video_path": if d.videos.is_empty() { Value::Null } else { json!(VIDEO_PATH) },
        "features": features,
    })
}

/// `meta/stats.json`: every feature over all frames (images over the frames sampled).
fn stats(d: &Dataset) -> Value {
    let mut m = serde_json::Map::new();
    for (feature, s) in columns(d, None).stats() {
        m.insert(feature.into(), s.to_json());
    }
    for v in &d.videos {
        m.insert(v.key.clone(), v.stats.to_image_json());
    }
    Value::Object(m)
}
