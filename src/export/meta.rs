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

use super::ExportError;
use super::episode::{EpisodeFrames, TOOL_TARGET_NAMES};
use super::stats::Stats;
use super::table::{Column, Table};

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
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), String>,
) -> Result<(), ExportError> {
    let path = root.join(relative);
    let fail = |e: String| ExportError::output(&path, e);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
    }
    let file = std::fs::File::create(&path).map_err(|e| fail(e.to_string()))?;
    let mut w = std::io::BufWriter::new(file);
    write(&mut w).map_err(fail)?;
    let file = w.into_inner().map_err(|e| fail(e.to_string()))?;
    file.sync_all().map_err(|e| fail(e.to_string()))
}

fn write_table(root: &Path, relative: &str, table: &Table) -> Result<(), ExportError> {
    write_file(root, relative, |w| {
        table.write(w).map_err(|e| e.to_string())
    })
}

fn write_json(root: &Path, relative: &str, value: &Value) -> Result<(), ExportError> {
    write_file(root, relative, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(|e| e.to_string())?;
        w.write_all(b"\n").map_err(|e| e.to_string())
    })
}

/// Every frame: the features, then LeRobot's five index columns.
fn data_table(d: &Dataset) -> Table {
    let w = d.joints().len();
    let cat = |f: fn(&EpisodeFrames) -> &Vec<f32>| -> Vec<f32> {
        d.episodes
            .iter()
            .flat_map(|e| f(&e.frames).iter().copied())
            .collect()
    };
    let per_frame = |f: &dyn Fn(usize, &Episode, usize) -> i64| -> Vec<i64> {
        let mut v = Vec::with_capacity(d.total_frames());
        for (e, ep) in d.episodes.iter().enumerate() {
            v.extend((0..ep.frames.len()).map(|k| f(e, ep, k)));
        }
        v
    };
    let starts = starts(d);
    let fps = d.fps;
    let timestamps = per_frame(&|_, _, k| k as i64)
        .into_iter()
        .map(|k| (k as f64 / f64::from(fps)) as f32)
        .collect();
    Table::new()
        .column(
            "observation.state",
            Column::F32Rows {
                width: w,
                values: cat(|f| &f.state),
            },
        )
        .column(
            "action",
            Column::F32Rows {
                width: w,
                values: cat(|f| &f.action),
            },
        )
        .column(
            "action.tool_target",
            Column::F32Rows {
                width: TOOL_TARGET_NAMES.len(),
                values: cat(|f| &f.tool_target),
            },
        )
        .column("timestamp", Column::F32(timestamps))
        .column("frame_index", Column::I64(per_frame(&|_, _, k| k as i64)))
        .column("episode_index", Column::I64(per_frame(&|e, _, _| e as i64)))
        .column(
            "index",
            Column::I64(per_frame(&|e, _, k| (starts[e] + k) as i64)),
        )
        .column(
            "task_index",
            Column::I64(per_frame(&|_, ep, _| ep.task_index as i64)),
        )
}

/// The statistics of one episode's (or all episodes') vector and index features.
fn frame_stats<'a>(
    episodes: impl Iterator<Item = (usize, &'a Episode)> + Clone,
    starts: &[usize],
    fps: u32,
) -> Vec<(&'static str, Stats)> {
    let rows = |f: fn(&EpisodeFrames) -> &Vec<f32>, width: usize| {
        let v: Vec<f32> = episodes
            .clone()
            .flat_map(|(_, e)| f(&e.frames).iter().copied())
            .collect();
        Stats::of_rows(&v, width)
    };
    let scalars = |f: &dyn Fn(usize, &Episode, usize) -> f64| {
        let mut v = Vec::new();
        for (i, e) in episodes.clone() {
            v.extend((0..e.frames.len()).map(|k| f(i, e, k)));
        }
        Stats::of_scalars(v.into_iter())
    };
    let w = episodes
        .clone()
        .next()
        .map_or(0, |(_, e)| e.frames.joints.len());
    vec![
        ("observation.state", rows(|f| &f.state, w)),
        ("action", rows(|f| &f.action, w)),
        ("action.tool_target", rows(|f| &f.tool_target, 7)),
        ("timestamp", scalars(&|_, _, k| k as f64 / f64::from(fps))),
        ("frame_index", scalars(&|_, _, k| k as f64)),
        ("episode_index", scalars(&|i, _, _| i as f64)),
        ("index", scalars(&|i, _, k| (starts[i] + k) as f64)),
        ("task_index", scalars(&|_, e, _| e.task_index as f64)),
    ]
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
    let per_episode: Vec<Vec<(&str, Stats)>> = d
        .episodes
        .iter()
        .enumerate()
        .map(|(i, e)| frame_stats(std::iter::once((i, e)), &starts, d.fps))
        .collect();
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
    let starts = starts(d);
    let mut m = serde_json::Map::new();
    for (feature, s) in frame_stats(d.episodes.iter().enumerate(), &starts, d.fps) {
        m.insert(feature.into(), s.to_json());
    }
    for v in &d.videos {
        m.insert(v.key.clone(), v.stats.to_image_json());
    }
    Value::Object(m)
}
