//! The glove's own calibration as a user runs it: a synthetic glove performs the six-face
//! procedure, `glove calibrate` fits it, and `glove estimate`, `demo` and `teleop` apply it.

use std::path::{Path, PathBuf};
use std::process::Output;

fn glovetwin(args: &[&str]) -> Output {
    let recordings = std::env::temp_dir().join("glovetwin-calibration-tests");
    crate::common::glovetwin_with(args, &[("GLOVETWIN_RECORDINGS", recordings.as_os_str())])
}

fn ok(o: &Output) -> (String, String) {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        o.status.success(),
        "exit {:?}\n{out}\n{err}",
        o.status.code()
    );
    (out, err)
}

fn failed(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "expected an error\n{out}\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    format!("{out}{err}")
}

fn p(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Writes a synthetic glove's stream of `motion` (seed 4) to `out`, with its truth.
fn synthesize(dir: &Path, motion: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let raw = p(dir, &format!("{motion}.csv"));
    let truth = p(dir, &format!("{motion}.truth.csv"));
    let mut args = vec![
        "glove",
        "synthesize",
        motion,
        "--seed",
        "4",
        "--out",
        s(&raw),
        "--truth",
        s(&truth),
    ];
    args.extend_from_slice(extra);
    ok(&glovetwin(&args));
    (raw, truth)
}

/// `glove estimate … --truth` and its reported position RMS and yaw RMS.
fn estimate_errors(raw: &Path, truth: &Path, extra: &[&str]) -> (f64, f64) {
    let mut args = vec!["glove", "estimate", s(raw), "--truth", s(truth)];
    args.extend_from_slice(extra);
    let (_, err) = ok(&glovetwin(&args));
    let number_after = |key: &str| -> f64 {
        let rest = &err[err.find(key).unwrap_or_else(|| panic!("{key} in {err}")) + key.len()..];
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap();
        rest[..end].parse().unwrap()
    };
    (number_after("position RMS "), number_after("yaw RMS "))
}

#[test]
fn a_glove_calibrated_at_the_desk_estimates_better_than_as_shipped() {
    let dir = tempfile::tempdir().unwrap();
    let (procedure, _) = synthesize(dir.path(), "six-face", &[]);
    let cal = p(dir.path(), "glove.toml");
    let (out, _) = ok(&glovetwin(&[
        "glove",
        "calibrate",
        s(&procedure),
        "--out",
        s(&cal),
    ]));
    assert_eq!(
        out.lines().filter(|l| l.ends_with("  used")).count(),
        6,
        "{out}"
    );
    for needle in ["accelerometer: offset", "gyro: offset", "turns", "wrote"] {
        assert!(out.contains(needle), "'{needle}' missing:\n{out}");
    }
    let text = std::fs::read_to_string(&cal).unwrap();
    assert!(text.contains("profile = \"imu6-datasheet\""), "{text}");

    // The same glove (seed) on a tilting session: the orientation the calibration gives is
    // better, as is the position that leaked gravity spoils.
    let (raw, truth) = synthesize(dir.path(), "tilt-20deg", &[]);
    let (pos_raw, _) = estimate_errors(&raw, &truth, &[]);
    let (pos_cal, _) = estimate_errors(&raw, &truth, &["--calibration", s(&cal)]);
    assert!(
        pos_cal < 0.5 * pos_raw,
        "position RMS {pos_cal} cm calibrated vs {pos_raw} cm as shipped"
    );

    // The demo and a recording's re-run apply the file.
    let rec = p(dir.path(), "demo.mcap");
    ok(&glovetwin(&[
        "demo",
        "--calibration",
        s(&cal),
        "--noise-seed",
        "4",
        "--record",
        s(&rec),
    ]));
    let (out, _) = ok(&glovetwin(&["replay", s(&rec), "--resim"]));
    assert!(
        out.contains(" 0 differ") && out.contains("identical"),
        "{out}"
    );
}

#[test]
fn a_recording_without_every_face_is_refused_naming_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, _) = synthesize(dir.path(), "tilt-30deg", &[]);
    let cal = p(dir.path(), "glove.toml");
    let text = failed(&glovetwin(&[
        "glove",
        "calibrate",
        s(&raw),
        "--out",
        s(&cal),
    ]));
    // The tilt session rests palm down only (its tilts are 30° off every face).
    assert!(
        text.contains("no usable hold on face(s) +x, -x, +y, -y, -z"),
        "{text}"
    );
    assert!(text.contains("holds found"), "{text}");
    assert!(!cal.exists(), "nothing is written on a failed fit");
}

#[test]
fn calibration_files_are_checked_and_outputs_are_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let (procedure, truth) = synthesize(dir.path(), "six-face", &[]);
    let cal = p(dir.path(), "glove.toml");
    std::fs::write(&cal, "keep me").unwrap();
    let text = failed(&glovetwin(&[
        "glove",
        "calibrate",
        s(&procedure),
        "--out",
        s(&cal),
    ]));
    assert!(text.contains("--force"), "{text}");
    assert_eq!(std::fs::read_to_string(&cal).unwrap(), "keep me");
    let text = failed(&glovetwin(&[
        "glove",
        "calibrate",
        s(&procedure),
        "--out",
        s(&procedure),
        "--force",
    ]));
    assert!(text.contains("is the input"), "{text}");
    ok(&glovetwin(&[
        "glove",
        "calibrate",
        s(&procedure),
        "--out",
        s(&cal),
        "--force",
    ]));

    // A file fitted for another profile, one bent beyond any glove, one that is not a
    // calibration: each a clear error.
    let good = std::fs::read_to_string(&cal).unwrap();
    let first = good.find("matrix = [[").unwrap() + "matrix = [[".len();
    let comma = first + good[first..].find(',').unwrap();
    let bent = format!("{}1.9{}", &good[..first], &good[comma..]);
    let cases = [
        (
            "other.toml",
            good.replace("imu6-datasheet", "imu6"),
            "fitted for profile 'imu6'",
        ),
        ("bent.toml", bent, "refusing the calibration"),
        ("junk.toml", "profile = 3\n".to_string(), "calibration"),
    ];
    for (name, body, needle) in cases {
        let path = p(dir.path(), name);
        std::fs::write(&path, body).unwrap();
        let text = failed(&glovetwin(&[
            "glove",
            "estimate",
            s(&procedure),
            "--truth",
            s(&truth),
            "--calibration",
            s(&path),
        ]));
        assert!(
            text.contains(needle),
            "{name}: '{needle}' missing from\n{text}"
        );
    }
}
