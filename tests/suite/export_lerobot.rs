//! `glovetwin export lerobot` as a user runs it, the dataset read back by other people's code
//! (tests/tools/check_lerobot.py: pyarrow, pandas, Hugging Face `datasets` with the features
//! LeRobot derives from info.json, PyAV, Python's mcap), and the ways an export must refuse or
//! fail without leaving anything behind. LeRobot's own `LeRobotDataset` is the ignored test at
//! the end: the `lerobot` package brings torch (8.3 GB installed), past the CI budget.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn glovetwin(args: &[&str], env: &[(&str, &str)]) -> Output {
    let env: Vec<_> = env.iter().map(|&(k, v)| (k, OsStr::new(v))).collect();
    crate::common::glovetwin_with(args, &env)
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Two sessions of the same arm: a synthetic-glove demo and a direct one.
fn recordings(dir: &Path) -> [PathBuf; 2] {
    let a = dir.join("glove.mcap");
    let b = dir.join("direct.mcap");
    ok(&glovetwin(
        &["demo", "--seed", "2", "--record", a.to_str().unwrap()],
        &[],
    ));
    ok(&glovetwin(
        &["demo", "--direct", "--record", b.to_str().unwrap()],
        &[],
    ));
    [a, b]
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Fails when `dir` holds what an interrupted or failed export would leave.
fn assert_no_leftovers(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial") || n.ends_with(".old"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_dataset_with_videos_that_independent_readers_accept() {
    let dir = tempfile::tempdir().unwrap();
    let [a, b] = recordings(dir.path());
    let ds = dir.path().join("dataset");
    let out = ok(&glovetwin(
        &[
            "export",
            "lerobot",
            s(&a),
            s(&b),
            "--out",
            s(&ds),
            "--camera",
            "three-quarter,front",
            "--size",
            "320x240",
            "--json",
        ],
        &[],
    ));
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["episodes"], 2);
    assert_eq!(report["grasped"], 2, "both demos hold the ball: {report}");
    let frames = report["frames"].as_u64().unwrap();
    assert!(
        frames > 2 * 30 * 10,
        "{frames} frames for two demos of ~17 s"
    );
    // The direct episode's front camera, rendered to PNGs by `replay` at the same rate: the
    // video's frames at that episode's timestamps must be these pictures.
    let pngs = dir.path().join("frames");
    ok(&glovetwin(
        &[
            "replay",
            s(&b),
            "--frames",
            s(&pngs),
            "--fps",
            "30",
            "--size",
            "320x240",
            "--camera",
            "front",
        ],
        &[],
    ));
    let check = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/check_lerobot.py"))
        .args([s(&ds), s(&a), s(&b), "--frames-dir"])
        .arg(format!("1:front:{}", s(&pngs)))
        .output()
        .unwrap();
    let measured: serde_json::Value = serde_json::from_str(&ok(&check)).unwrap();
    assert_eq!(measured["frames"].as_u64(), Some(frames));
    assert_eq!(measured["videos"], 2);
    assert_eq!(measured["stats_checked"], 8, "{measured}");
    assert!(measured["state_error"].as_f64().unwrap() < 1e-5);
    assert!(measured["png_moving_frames_timed"].as_u64().unwrap() >= 3);
    assert_no_leftovers(dir.path());
}

#[test]
fn an_existing_dataset_is_replaced_only_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let [a, b] = recordings(dir.path());
    let ds = dir.path().join("dataset");
    let export = |extra: &[&str]| {
        let mut args = vec!["export", "lerobot", s(&a), "--out", s(&ds), "--no-video"];
        args.extend_from_slice(extra);
        glovetwin(&args, &[])
    };
    ok(&export(&[]));
    let info = ds.join("meta/info.json");
    let first = std::fs::read_to_string(&info).unwrap();
    let again = export(&[]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr(&again).contains("exists: refusing"),
        "{}",
        stderr(&again)
    );
    assert_eq!(std::fs::read_to_string(&info).unwrap(), first);
    // --force replaces it whole: two episodes now, nothing of the old one left beside it.
    let forced = glovetwin(
        &[
            "export",
            "lerobot",
            s(&a),
            s(&b),
            "--out",
            s(&ds),
            "--no-video",
            "--force",
        ],
        &[],
    );
    ok(&forced);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&info).unwrap()).unwrap();
    assert_eq!(info["total_episodes"], 2);
    assert!(info["video_path"].is_null());
    assert_no_leftovers(dir.path());
}

#[test]
fn bad_inputs_and_a_missing_ffmpeg_leave_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let [a, _] = recordings(dir.path());
    let ds = dir.path().join("dataset");
    let junk = dir.path().join("notes.mcap");
    std::fs::write(&junk, b"not a recording").unwrap();
    let o = glovetwin(
        &[
            "export",
            "lerobot",
            s(&a),
            s(&junk),
            "--out",
            s(&ds),
            "--no-video",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("notes.mcap") && stderr(&o).contains("not an MCAP file"),
        "{}",
        stderr(&o)
    );
    let missing = glovetwin(
        &["export", "lerobot", s(&a), "--out", s(&ds)],
        &[("GLOVETWIN_FFMPEG", "/nonexistent/ffmpeg")],
    );
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        stderr(&missing).contains("needs ffmpeg"),
        "{}",
        stderr(&missing)
    );
    let odd = glovetwin(
        &[
            "export",
            "lerobot",
            s(&a),
            "--out",
            s(&ds),
            "--size",
            "321x240",
        ],
        &[],
    );
    assert!(stderr(&odd).contains("even width"), "{}", stderr(&odd));
    assert!(!ds.exists());
    assert_no_leftovers(dir.path());
    // Without videos it needs no ffmpeg at all.
    ok(&glovetwin(
        &["export", "lerobot", s(&a), "--out", s(&ds), "--no-video"],
        &[("GLOVETWIN_FFMPEG", "/nonexistent/ffmpeg")],
    ));
    assert!(ds.join("data/chunk-000/file-000.parquet").is_file());
}

/// LeRobot's `LeRobotDataset` on an exported directory. Needs a Python with the `lerobot`
/// package (`pip install lerobot`: 3.5 min and 8.3 GB here with torch), named by
/// `GLOVETWIN_LEROBOT_PYTHON`; run with `cargo test --test suite export_lerobot:: -- --ignored`.
#[test]
#[ignore = "needs lerobot (torch, 8.3 GB): GLOVETWIN_LEROBOT_PYTHON=/path/to/python cargo test --test suite export_lerobot:: -- --ignored"]
fn lerobots_own_reader_loads_the_dataset() {
    let python = std::env::var("GLOVETWIN_LEROBOT_PYTHON").unwrap_or_else(|_| {
        panic!("set GLOVETWIN_LEROBOT_PYTHON to a Python that has the lerobot package")
    });
    let dir = tempfile::tempdir().unwrap();
    let [a, b] = recordings(dir.path());
    let ds = dir.path().join("dataset");
    ok(&glovetwin(
        &[
            "export",
            "lerobot",
            s(&a),
            s(&b),
            "--out",
            s(&ds),
            "--camera",
            "top,side",
            "--size",
            "320x240",
        ],
        &[],
    ));
    let load = Command::new(python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/lerobot_load.py"))
        .arg(&ds)
        .output()
        .unwrap();
    let loaded: serde_json::Value = serde_json::from_str(&ok(&load)).unwrap();
    assert_eq!(loaded["episodes"], 2);
    assert_eq!(loaded["cameras"].as_array().unwrap().len(), 2);
}
