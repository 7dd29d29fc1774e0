//! Calibrating through a live session over a real pseudo-terminal: the flex sensors' open and
//! fist learnt after the rest, and the six-face sensor calibration that `teleop --calibrate`
//! guides on its status line, saves, and then drives the arm with.

use glovetwin::serial;
use std::sync::mpsc;
use std::time::Instant;

use glovetwin::serial::LinkEvent;
use glovetwin::serial::TimedLine;
use glovetwin::serial::WireFormat;

use crate::common::pty::{bin, emulator, live_session, log_messages, outcome};

/// Raw lines of a hand that rests open until `fist_at`, then holds a fist until `end`, read by a
/// glove whose flex sensors span 300 (open) … 700 (fist) counts.
fn glove_300_700() -> glovetwin::glove::SensorProfile {
    let mut profile = glovetwin::glove::SensorProfile::imu6();
    profile.flex_open = vec![300.0, 300.0];
    profile.flex_closed = vec![700.0, 700.0];
    profile
}

/// When the estimator, resting, reports itself calibrated (the grip calibration starts then).
fn calibrated_at() -> f64 {
    use glovetwin::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};
    let profile = glove_300_700();
    let motion = HandMotion {
        name: "rest".into(),
        keyframes: vec![
            HandKeyframe::at_start(0.0, "rest"),
            HandKeyframe::at_start(6.0, "rest"),
        ],
    };
    let options = SyntheticOptions {
        seed: 2,
        noise: true,
        quantise: true,
    };
    let session = generate(&motion, &profile, options);
    let mut estimator = glovetwin::estimate::EstimatorKind::Full.build(&profile);
    session
        .samples
        .iter()
        .map(|s| estimator.update(s))
        .find(|e| e.calibrated)
        .map(|e| e.t)
        .unwrap()
}

fn open_then_fist(fist_at: f64, end: f64) -> Vec<TimedLine> {
    use glovetwin::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};
    let profile = glove_300_700();
    let mut closing = HandKeyframe::at_start(fist_at, "close");
    closing.grip = 0.0;
    let mut fist = HandKeyframe::at_start(fist_at + 0.3, "fist");
    fist.grip = 1.0;
    let mut hold = HandKeyframe::at_start(end, "hold");
    hold.grip = 1.0;
    let motion = HandMotion {
        name: "grip calibration".into(),
        keyframes: vec![HandKeyframe::at_start(0.0, "rest"), closing, fist, hold],
    };
    let session = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 2,
            noise: true,
            quantise: true,
        },
    );
    serial::raw_lines(&session, 115_200)
}

/// Runs a live session over `lines` (all delivered at once: samples are timed by the device
/// clock) with stored flex values that are wrong for this glove; returns the last /grip.
fn last_grip(lines: &[TimedLine], calibrate: Option<f64>) -> serde_json::Value {
    use glovetwin::serial::LiveFeed;
    use glovetwin::session::{GloveSettings, LiveSettings, SessionInput, SessionOptions};
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("grip.mcap");
    let (tx, rx) = mpsc::channel();
    let now = Instant::now();
    tx.send(LinkEvent::Connected { at: now }).unwrap();
    for l in lines {
        tx.send(LinkEvent::Line {
            at: now,
            text: l.text.trim_end().to_string(),
        })
        .unwrap();
    }
    let mut stored = glovetwin::glove::SensorProfile::imu6();
    stored.flex_open = vec![600.0, 600.0];
    stored.flex_closed = vec![900.0, 900.0];
    let glove = GloveSettings::new(stored.clone(), glovetwin::estimate::EstimatorKind::Full, 0);
    let input = SessionInput::Live(Box::new(LiveSettings {
        glove,
        format: WireFormat::Raw,
        feed: LiveFeed::new(rx, WireFormat::Raw, stored, now),
        stale_after: 0.5,
        max_tool_speed: 0.5,
        max_tool_turn_rate: 120f64.to_radians(),
        status: None,
        grip_calibration: calibrate,
        sensor_calibration: None,
        feedback: None,
    }));
    let options = SessionOptions {
        duration: Some(0.3),
        record: Some(rec.clone()),
        ..SessionOptions::default()
    };
    let robot = glovetwin::robot::Robot::default_arm().unwrap();
    glovetwin::session::run(robot, &options, input).unwrap_or_else(|e| panic!("{e}"));
    let r = glovetwin::record::read(&rec).unwrap();
    let grips: Vec<serde_json::Value> = r.json("/grip").unwrap();
    grips.last().cloned().unwrap()
}

#[test]
fn grip_calibration_learns_the_gloves_open_and_fist() {
    // With the stored values (600 … 900) this glove's fist (700) reads a third closed: the
    // gripper never closes. Calibrated (open, then fist, 1.5 s each, after the rest), it does.
    // The hand follows the prompts: open for the first 1.5 s after calibration, then a fist.
    let fist_at = calibrated_at() + 1.5 + 0.05;
    let lines = open_then_fist(fist_at, fist_at + 4.0);
    let stored = last_grip(&lines, None);
    assert_eq!(stored["closed"], false, "{stored}");
    assert!(stored["value"].as_f64().unwrap() < 0.5, "{stored}");
    let calibrated = last_grip(&lines, Some(1.5));
    assert_eq!(calibrated["closed"], true, "{calibrated}");
    assert!(calibrated["value"].as_f64().unwrap() > 0.9, "{calibrated}");
}

#[test]
fn teleop_guides_the_six_face_calibration_saves_it_and_grasps_with_it() {
    // A datasheet-grade glove performs the six-face procedure, then the scenario; teleop
    // --calibrate collects the procedure while the arm waits, fits and saves it, waits for the
    // glove to rest palm down, and goes on with the calibration applied.
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("glove");
    let rec = dir.path().join("session.mcap");
    let cal = dir.path().join("glove.toml");
    let glove = [
        "--format",
        "raw",
        "--profile",
        "imu6-datasheet",
        "--seed",
        "3",
    ];
    let mut emu_args = vec!["--delay", "1.5", "--six-face"];
    emu_args.extend_from_slice(&glove);
    let mut emu = emulator(&emu_args, &link);
    let o = bin()
        .arg("teleop")
        .args(glove.iter().take(4))
        .arg("--port")
        .arg(&link)
        .arg("--calibrate")
        .arg(&cal)
        .args([
            "--duration",
            "50",
            "--json",
            "--quiet",
            "--foxglove",
            "127.0.0.1:0",
        ])
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap();
    let r = outcome(&o, &mut emu);
    assert_eq!(r["grasp"]["success"], true, "no grasp: {r}");
    let c = glovetwin::glove::SensorCalibration::load(&cal).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.profile, "imu6-datasheet");
    // The fit corrected something: an uncalibrated datasheet part is off by tens of mg.
    assert!(c.accel.offset().norm() > 0.02, "{c:?}");
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let logs = log_messages(&recording);
    assert!(
        logs.iter()
            .any(|l| l.starts_with("sensor calibration applied")),
        "{logs:?}"
    );
    // The recording carries the calibration and the sample it took effect at…
    let applied: Vec<glovetwin::record::SensorCalibrationApplied> = recording
        .json(glovetwin::record::topics_names::GLOVE_CALIBRATION)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(applied.len(), 1, "{applied:?}");
    assert_eq!(
        applied[0].calibration, c,
        "the recorded calibration is the saved one"
    );
    // …and its re-run applies it there, bit for bit (the procedure re-fitted from the recorded
    // link, nothing saved): calibrated, the ball grasped again.
    crate::teleop::assert_rerun_is_identical(&rec);
    let resim = bin()
        .args(["replay", "--resim", "--json"])
        .arg(&rec)
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&resim.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&resim.stderr)));
    assert_eq!(report["report"]["glove"]["calibrated"], true, "{report}");
    assert_eq!(report["report"]["grasp"]["success"], true, "{report}");
}
