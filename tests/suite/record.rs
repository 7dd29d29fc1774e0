//! Recordings: round trip, an independent reader, crash safety, determinism of re-simulation,
//! bad files, and a committed recording that must keep replaying.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use glovetwin::analysis;
use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::synthetic::{SyntheticOptions, generate};
use glovetwin::glove::{RawSample, SensorProfile};
use glovetwin::record::{self, JointStateMsg, topics_names as topic};
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{
    GloveSettings, SessionInput, SessionOptions, SessionReport, glove_session,
};
use glovetwin::session::{InputDescription, SessionDescription};
use glovetwin::world::GraspEvent;

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenario() -> Scenario {
    Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"))
}

fn glove(seed: u64) -> GloveSettings {
    GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, seed)
}

/// A synthetic-glove demo with noise seed `seed`, recorded at `path`.
fn record_glove_session(path: &Path, seed: u64) -> SessionReport {
    let options = SessionOptions {
        record: Some(path.to_path_buf()),
        ..SessionOptions::default()
    };
    let input = SessionInput::SyntheticGlove {
        scenario: scenario(),
        glove: glove(seed),
    };
    glovetwin::session::run(robot(), &options, input).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a Python script with `path` as its argument (Python's `mcap` is the independent
/// reader; scripts/test installs it).
fn python(script: &str, path: &Path) -> std::process::Output {
    Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"))
}

fn robot() -> Robot {
    Robot::default_arm().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_topic_round_trips_with_its_values() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("s.mcap");
    let report = record_glove_session(&path, 3);
    assert!(report.grasp.success);
    assert_eq!(
        report.recording.as_deref(),
        Some(path.to_string_lossy().as_ref())
    );
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(rec.truncated.is_none(), "{:?}", rec.truncated);
    for t in record::TOPICS {
        let info = rec
            .topics
            .get(t.name)
            .unwrap_or_else(|| panic!("topic {} missing", t.name));
        assert_eq!(info.schema, t.schema, "{}", t.name);
        assert!(info.count > 0);
    }
    // The glove input is what the synthetic glove produced: the rest (calibration) part
    // sample for sample (the motion's anchor is the ball as the physics stores it, in f32,
    // where `glove_session` anchors on the scene's f64 place), every sample's time.
    let raw: Vec<RawSample> = rec.json(topic::GLOVE_RAW).unwrap_or_else(|e| panic!("{e}"));
    let options = SessionOptions::default();
    let generated = glove_session(&robot(), &options.scene, &scenario(), None, &glove(3));
    assert_eq!(raw.len(), generated.samples.len());
    let rest = generated.samples.iter().filter(|s| s.t < 2.9).count();
    assert!(rest > 500);
    for (r, g) in raw.iter().zip(&generated.samples) {
        assert_eq!(r.t.to_bits(), g.raw.t.to_bits());
    }
    assert!(
        raw.iter()
            .zip(&generated.samples)
            .take(rest)
            .all(|(r, g)| *r == g.raw)
    );
    let events: Vec<GraspEvent> = rec.json(topic::GRASP).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(events, report.grasp.events);
    let joints: Vec<JointStateMsg> = rec.json(topic::JOINTS).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(joints.len(), report.control_ticks);
    assert_eq!(joints[0].names.len(), 8);
    assert!(
        joints
            .iter()
            .all(|j| j.effort.len() == 8 && j.effort.iter().all(|e| e.is_finite()))
    );
    // While the ball is held the fingers squeeze at close to their 20 N effort limit, and the
    // shoulder carries the arm's weight.
    let held = report
        .grasp
        .events
        .iter()
        .find(|e| e.kind == glovetwin::world::GraspEventKind::Held)
        .map(|e| e.t)
        .unwrap_or(f64::MAX);
    let j = joints
        .iter()
        .find(|j| j.t > held + 0.5)
        .unwrap_or_else(|| panic!("no state after the grasp"));
    assert!(
        j.effort[6] < -10.0 && j.effort[6] >= -20.0,
        "finger effort {}",
        j.effort[6]
    );
    // The arm's own weight is compensated: the shoulder's motor holds the ball's (80 g, about
    // 0.45 m out: 0.35 N·m), not the arm's (over 2 N·m uncompensated).
    assert!(
        j.effort[1].abs() > 0.1 && j.effort[1].abs() < 1.0,
        "shoulder effort {}",
        j.effort[1]
    );
    // The scene: every link with visuals, the table and the ball, locked to their frames.
    {
        use prost::Message;
        let data = rec
            .messages
            .iter()
            .find(|m| m.0 == topic::SCENE)
            .map(|m| m.2.clone())
            .unwrap_or_default();
        let scene = foxglove::messages::SceneUpdate::decode(data.as_slice())
            .unwrap_or_else(|e| panic!("{e}"));
        let ids: Vec<&str> = scene.entities.iter().map(|e| e.id.as_str()).collect();
        for id in [
            "table",
            "ball",
            "link/upper_arm_link",
            "link/finger_left_link",
            "link/base_link",
        ] {
            assert!(ids.contains(&id), "{id} missing from {ids:?}");
        }
        let arm = scene
            .entities
            .iter()
            .find(|e| e.id == "link/upper_arm_link")
            .unwrap_or_else(|| panic!("arm"));
        assert_eq!(arm.frame_id, "upper_arm_link");
        assert!(arm.frame_locked && arm.cylinders.len() == 1);
        // The frames the entities hang on are all in /tf.
        let tf = rec
            .messages
            .iter()
            .find(|m| m.0 == topic::TF)
            .map(|m| m.2.clone())
            .unwrap_or_default();
        let tf = foxglove::messages::FrameTransforms::decode(tf.as_slice())
            .unwrap_or_else(|e| panic!("{e}"));
        for e in scene.entities.iter().filter(|e| e.frame_id != "world") {
            assert!(
                tf.transforms.iter().any(|t| t.child_frame_id == e.frame_id),
                "no transform to {}",
                e.frame_id
            );
        }
        // So are the frames every pose message names (Foxglove draws nothing in a frame it
        // cannot place): the hand's start frame, the robot's base link.
        for topic_name in [topic::HAND_POSE, topic::TOOL_TARGET, topic::BALL_POSE] {
            let data = rec
                .messages
                .iter()
                .find(|m| m.0 == topic_name)
                .map(|m| m.2.clone())
                .unwrap_or_else(|| panic!("no {topic_name}"));
            let pose = foxglove::messages::PoseInFrame::decode(data.as_slice())
                .unwrap_or_else(|e| panic!("{e}"));
            assert!(
                pose.frame_id == "world"
                    || tf
                        .transforms
                        .iter()
                        .any(|t| t.child_frame_id == pose.frame_id),
                "{topic_name} is in frame '{}', which /tf does not place",
                pose.frame_id
            );
        }
    }
    // The typed session description and the URDF attachment make the file self-contained.
    let session = rec.session();
    for key in ["glovetwin_version", "git_hash", "version", "description"] {
        assert!(session.contains_key(key), "metadata '{key}' missing");
    }
    let d = SessionDescription::from_metadata(&session).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.version, glovetwin::session::DESCRIPTION_VERSION);
    assert_eq!(d.robot.name, "assist6");
    assert_eq!(d.scene.physics_hz, options.scene.physics_hz);
    let InputDescription::Glove(g) = &d.input else {
        panic!("recorded as {:?}", d.input)
    };
    assert_eq!(
        (g.profile.as_str(), g.estimator),
        ("imu6", EstimatorKind::Full)
    );
    assert_eq!(
        g.scenario.as_ref().map(|s| s.name.as_str()),
        Some(scenario().name.as_str())
    );
    assert!(
        rec.attachments
            .iter()
            .any(|a| a.0 == "robot.urdf" && a.2.starts_with(b"<?xml"))
    );
}

#[test]
fn the_raw_glove_topic_is_the_stream_as_received() {
    // The synthetic glove for the demo, generated again outside the session, matches sample by
    // sample: nothing is lost or altered on the way to the file.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("s.mcap");
    record_glove_session(&path, 8);
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let raw: Vec<RawSample> = rec.json(topic::GLOVE_RAW).unwrap_or_else(|e| panic!("{e}"));
    let truth: Vec<record::HandTruthMsg> = rec
        .json(topic::GLOVE_TRUTH)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(raw.len(), truth.len());
    assert!(
        raw.windows(2).all(|w| w[1].t > w[0].t),
        "samples in time order"
    );
    let rates: Vec<f64> = raw.windows(2).map(|w| w[1].t - w[0].t).collect();
    assert!(
        rates.iter().all(|dt| (dt - 0.005).abs() < 1e-9),
        "200 Hz, no gaps"
    );
    // And a bare regeneration of a glove stream is deterministic, so the comparison is fair.
    let m = glovetwin::estimate::evaluation::accuracy::sessions().remove(0);
    let a = generate(
        &m,
        &SensorProfile::imu6(),
        SyntheticOptions {
            seed: 8,
            ..Default::default()
        },
    );
    let b = generate(
        &m,
        &SensorProfile::imu6(),
        SyntheticOptions {
            seed: 8,
            ..Default::default()
        },
    );
    assert_eq!(a.samples, b.samples);
}

#[test]
fn an_independent_reader_lists_the_topics_and_schemas() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("s.mcap");
    record_glove_session(&path, 1);
    let script = r#"
import sys
try:
    from mcap.reader import make_reader
except ImportError:
    print("Python's mcap package is missing: pip install mcap (.ci/run installs it)", file=sys.stderr)
    sys.exit(3)
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    for c in summary.channels.values():
        print(c.topic, summary.schemas[c.schema_id].name, c.message_encoding, summary.statistics.channel_message_counts[c.id])
    n = sum(1 for _ in reader.iter_messages(topics=["/joints"]))
    print("read /joints", n)
"#;
    let out = python(script, &path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "python mcap reader failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for t in record::TOPICS {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("{} {} {}", t.name, t.schema, t.encoding))),
            "{} not listed:\n{stdout}",
            t.name
        );
    }
    assert!(stdout.contains("read /joints 1700"), "{stdout}");
}

#[test]
fn every_json_message_is_valid_against_its_topics_schema_by_an_independent_validator() {
    // Foxglove knows a JSON topic's field names only from its JSON Schema: each must describe
    // its fields (properties, types, required), and every message must validate against it —
    // checked by Python's `jsonschema` (draft 2020-12), not by the code that wrote both.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("s.mcap");
    record_glove_session(&path, 1);
    let stdout = common::json_topics_validated(&path);
    for t in record::TOPICS.iter().filter(|t| t.encoding == "json") {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("{} ", t.name))),
            "{} not validated:\n{stdout}",
            t.name
        );
    }
}

#[test]
fn a_session_killed_mid_way_is_recovered_up_to_its_last_second() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("killed.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["demo", "--pace", "1", "--record"])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    let started = Instant::now();
    std::thread::sleep(Duration::from_millis(4500));
    child.kill().unwrap_or_else(|e| panic!("{e}")); // SIGKILL
    let _ = child.wait();
    let elapsed = started.elapsed().as_secs_f64();
    let rec = record::read(&path).unwrap_or_else(|e| panic!("reading the killed file: {e}"));
    assert!(
        rec.truncated.is_some(),
        "a killed session cannot have finished its file"
    );
    let last = rec.messages.iter().map(|m| m.1).max().unwrap_or(0) as f64 * 1e-9;
    // Paced at real time, the session had reached about `elapsed` s (less its start-up); all but
    // the last second must be there.
    assert!(
        last > elapsed - 2.0,
        "only {last:.2} s of {elapsed:.2} s survived"
    );
    let fixed = dir.path().join("recovered.mcap");
    let recovered = record::recover(&path, &fixed).unwrap_or_else(|e| panic!("{e}"));
    let again = record::read(&fixed).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        again.truncated.is_none(),
        "the recovered file is well-formed: {:?}",
        again.truncated
    );
    assert_eq!(again.messages.len(), recovered.messages.len());
    assert_eq!(
        again.topics.keys().collect::<Vec<_>>(),
        rec.topics.keys().collect::<Vec<_>>()
    );
    assert!(again.session().contains_key("recovery_reason"));
}

#[test]
fn resim_reproduces_the_session_bit_for_bit_twice() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("s.mcap");
    let original = record_glove_session(&path, 6);
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2 {
        let out = analysis::resim(&rec, None, &[], None).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            out.identical(),
            "{} of {} joint states differ; events same: {}",
            out.differing,
            out.compared,
            out.same_events
        );
        assert_eq!(out.differences.joint_position, 0.0);
        assert_eq!(out.differences.ball_position, 0.0);
        assert_eq!(out.report.grasp.events, original.grasp.events);
        assert_eq!(out.report.final_arm_q, original.final_arm_q);
    }
    // Another estimator on the same raw input: the seed estimator misses.
    let seed = analysis::resim(&rec, Some(EstimatorKind::Seed), &[], None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!seed.report.grasp.success);
    assert!(!seed.identical());
}

#[test]
fn bad_files_get_clear_errors_and_no_panic() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let random: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    let p = dir.path().join("random.mcap");
    std::fs::write(&p, &random).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(
        record::read(&p),
        Err(record::RecordError::NotMcap { .. })
    ));
    // A truncated header.
    let good = manifest().join("tests/fixtures/recordings/quick-grasp.mcap");
    let bytes = std::fs::read(&good).unwrap_or_else(|e| panic!("{e}"));
    for cut in [4, 9, 40, 200, bytes.len() / 2, bytes.len() - 3] {
        let r = record::read_bytes(&bytes[..cut], "cut.mcap");
        if let Ok(rec) = r {
            assert!(
                rec.truncated.is_some(),
                "cut at {cut} must be reported as truncated"
            );
        }
    }
    // Every prefix of the first 2 KiB and random single-byte damage: never a panic.
    for cut in 0..2048.min(bytes.len()) {
        let _ = record::read_bytes(&bytes[..cut], "prefix.mcap");
    }
    let mut damaged = bytes.clone();
    for i in (100..damaged.len()).step_by(997) {
        damaged[i] ^= 0x5a;
    }
    let _ = record::read_bytes(&damaged, "damaged.mcap");
    // A recording of another tool: readable, but not a glovetwin session.
    let other = dir.path().join("other.mcap");
    {
        let f = std::fs::File::create(&other).unwrap_or_else(|e| panic!("{e}"));
        let mut w = mcap::Writer::new(std::io::BufWriter::new(f)).unwrap_or_else(|e| panic!("{e}"));
        let ch = w
            .add_channel(0, "/chatter", "json", &Default::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 1,
            log_time: 5,
            publish_time: 5,
        };
        w.write_to_known_channel(&header, b"{\"hello\":1}")
            .unwrap_or_else(|e| panic!("{e}"));
        w.finish().unwrap_or_else(|e| panic!("{e}"));
    }
    let rec = record::read(&other).unwrap_or_else(|e| panic!("{e}"));
    let summary = analysis::summarise(&rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(summary.robot.contains("unknown"));
    let err = analysis::resim(&rec, None, &[], None)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("not a glovetwin session recording"), "{err}");
}

#[test]
fn the_committed_recording_still_reads_and_replays_to_the_same_outcome() {
    // tests/fixtures/recordings/quick-grasp.mcap was recorded with
    //   glovetwin demo --direct --scenario tests/fixtures/recordings/quick-grasp.toml --record …
    // A change that can no longer read it, or that changes its grasp outcome, fails here.
    let path: PathBuf = manifest().join("tests/fixtures/recordings/quick-grasp.mcap");
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(rec.truncated.is_none());
    let summary = analysis::summarise(&rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(summary.grasp_success);
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rerun = dir.path().join("rerun.mcap");
    let out = analysis::resim(&rec, None, &[], Some(&rerun)).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.report.grasp.success,
        "the committed session no longer grasps"
    );
    // Its old (version 1) description still rebuilds the same run: every joint state, to
    // within 1e-5 rad (6e-8, f32's rounding, measured; not bit for bit: it was recorded before the physics was built with
    // rapier's enhanced-determinism, whose libm math rounds otherwise; a session recorded by
    // this build re-runs bit for bit, see `resim_reproduces_the_session_bit_for_bit_twice`).
    assert_eq!(summary.description_version, Some(1));
    assert_eq!(out.compared, out.recorded_states);
    let joints = |r: &record::Recording| -> Vec<JointStateMsg> {
        r.json(topic::JOINTS).unwrap_or_else(|e| panic!("{e}"))
    };
    let again = record::read(&rerun).unwrap_or_else(|e| panic!("{e}"));
    let worst = joints(&rec)
        .iter()
        .zip(joints(&again))
        .flat_map(|(a, b)| {
            a.position
                .iter()
                .zip(b.position)
                .map(|(x, y)| (x - y).abs())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    println!("worst joint difference from the committed run: {worst:e} rad");
    assert!(worst < 1e-5, "joints {worst} rad from the committed run");
    // What `replay --resim` reports as the largest difference is that same figure.
    let d = &out.differences;
    assert_eq!(d.joint_position, worst);
    assert!(
        d.same_event_kinds && d.event_time < 1e-9 && d.missing_states == 0,
        "{d:?}"
    );
    assert!(d.ball_position < 1e-5, "{d:?}");
    let kinds = |e: &[GraspEvent]| e.iter().map(|x| x.kind).collect::<Vec<_>>();
    let recorded: Vec<GraspEvent> = rec.json(topic::GRASP).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(kinds(&out.report.grasp.events), kinds(&recorded));
    assert!(!analysis::playback(&rec).unwrap_or_default().is_empty());
}

#[test]
fn eval_scores_recordings_in_parallel_and_reports_unreadable_ones() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let good = dir.path().join("good.mcap");
    let report = record_glove_session(&good, 2);
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap_or_else(|e| panic!("{e}"));
    let committed = manifest().join("tests/fixtures/recordings/quick-grasp.mcap");
    let scores = glovetwin::analysis::score_files(&[good.clone(), junk, committed]);
    assert_eq!(scores.len(), 3);
    let s = scores[0].as_ref().unwrap_or_else(|e| panic!("{e}"));
    assert!(s.grasp_success);
    assert!(
        (s.time_to_grasp.unwrap_or(0.0) - report.grasp.time_to_grasp.unwrap_or(-1.0)).abs() < 1e-9
    );
    assert!(
        (s.hold_time - report.grasp.max_hold).abs() < 0.02,
        "{} vs {}",
        s.hold_time,
        report.grasp.max_hold
    );
    assert!(s.lift_height > 0.1);
    assert!(s.tracking_rms.is_some_and(|r| r > 0.0) && s.tracking_max.is_some_and(|m| m < 0.02));
    let glove = report
        .glove
        .as_ref()
        .unwrap_or_else(|| panic!("glove report"));
    assert!((s.hand_error_rms.unwrap_or(0.0) - glove.hand_position_rms).abs() < 1e-3);
    assert!((s.glove_rate.unwrap_or(0.0) - 200.0).abs() < 0.1);
    assert_eq!(s.glove_gaps, Some(0));
    assert_eq!(s.joint_limit_hits, Some(0));
    // The measured arm moved, and no joint came near its speed limit (which would be a hit).
    assert!(
        s.joint_speed_ratio_max
            .is_some_and(|r| r > 0.05 && r < 0.98)
            && s.velocity_limit_hits == Some(0),
        "{:?}",
        s.joint_speed_ratio_max
    );
    assert!(scores[1].is_err());
    let direct = scores[2].as_ref().unwrap_or_else(|e| panic!("{e}"));
    assert!(direct.grasp_success && direct.hand_error_rms.is_none());
    let agg = glovetwin::analysis::aggregate_scores(&scores);
    assert_eq!((agg.sessions, agg.failed_to_read), (2, 1));
    assert!((agg.grasp_success_rate - 1.0).abs() < 1e-12);
    assert!(glovetwin::analysis::scores_markdown(&scores, &agg).contains("| good.mcap | yes |"));
}

#[test]
fn ctrl_c_finishes_the_recording_properly() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("interrupted.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["demo", "--pace", "1", "--record"])
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(2500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap_or_else(|e| panic!("kill: {e}"));
    assert!(status.success());
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("interrupted at"), "{stderr}");
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        rec.truncated.is_none(),
        "Ctrl-C must leave a finished file: {:?}",
        rec.truncated
    );
    assert!(
        rec.duration() > 1.0 && rec.duration() < 10.0,
        "{}",
        rec.duration()
    );
}

#[test]
fn eval_plots_are_real_pngs() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = record::read(&manifest().join("tests/fixtures/recordings/quick-grasp.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    let paths =
        glovetwin::analysis::plot_session(&rec, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(paths.len(), 2);
    for p in paths {
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is not a PNG",
            p.display()
        );
        let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        assert_eq!((width, height), (960, 640));
        // A white canvas compresses to almost nothing; drawn lines do not.
        assert!(
            bytes.len() > 20_000,
            "{} looks empty ({} bytes)",
            p.display(),
            bytes.len()
        );
    }
}

#[test]
fn resim_takes_parameter_overrides() {
    let rec = record::read(&manifest().join("tests/fixtures/recordings/quick-grasp.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    // A slipperier ball: still grasped, but not the same trajectory.
    let params = [("scene.ball.friction".to_string(), "0.3".to_string())];
    let out = analysis::resim(&rec, None, &params, None).unwrap_or_else(|e| panic!("{e}"));
    assert!(out.differing > 0, "a changed parameter must change the run");
    assert!(!out.identical());
    // By how much is reported, not only that it did.
    let d = &out.differences;
    assert!(d.joint_position > 0.0 && d.ball_position > 0.0, "{d:?}");
    let bad = [("scene.ball.colour".to_string(), "red".to_string())];
    let err = analysis::resim(&rec, None, &bad, None)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("no 'colour'"), "{err}");
    let unknown = [("warp".to_string(), "9".to_string())];
    assert!(analysis::resim(&rec, None, &unknown, None).is_err());
}

/// (start, end) of the top-level records with `opcode`, up to the data-end record.
fn top_level(bytes: &[u8], opcode: u8) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap_or([0; 8]));
        let end = pos + 9 + len as usize;
        if bytes[pos] == opcode {
            out.push((pos, end));
        }
        if bytes[pos] == 0x0f {
            break;
        }
        pos = end;
    }
    out
}

#[test]
fn single_bit_flips_never_abort_a_reader() {
    // One flipped bit in a chunk's declared size used to abort every recording command with
    // a multi-exabyte allocation inside the MCAP reader; now the file reads up to the damage.
    let bytes = std::fs::read(manifest().join("tests/fixtures/recordings/quick-grasp.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    let chunks = top_level(&bytes, 0x06);
    // Every flip is read without aborting. In the chunks (the data), nearly all are noticed —
    // a bad chunk CRC, a bad length, a broken record — not taken as data; flips in the summary
    // after them change nothing that is read.
    let (mut noticed, mut in_chunks) = (0, 0);
    for k in 0..400 {
        let at = 8 + (bytes.len() - 8) * k / 400;
        for bit in [6u8, 7] {
            let mut flipped = bytes.clone();
            flipped[at] ^= 1 << bit;
            let read = record::read_bytes(&flipped, "flipped.mcap");
            if !chunks
                .iter()
                .any(|&(start, end)| (start..end).contains(&at))
            {
                continue;
            }
            in_chunks += 1;
            if !matches!(read, Ok(rec) if rec.truncated.is_none()) {
                noticed += 1;
            }
        }
    }
    assert!(in_chunks > 200, "{in_chunks}");
    assert!(
        noticed * 100 >= in_chunks * 95,
        "only {noticed} of {in_chunks} flips in chunks noticed"
    );
    // A chunk that claims 6.9 EB uncompressed: a clear reason, the chunks before it kept.
    let whole = record::read_bytes(&bytes, "whole.mcap")
        .unwrap_or_else(|e| panic!("{e}"))
        .messages
        .len();
    let at = chunks[chunks.len() / 2].0;
    let mut bomb = bytes.clone();
    bomb[at + 25..at + 33].copy_from_slice(&6_876_556_179_756_643_192u64.to_le_bytes());
    let rec = record::read_bytes(&bomb, "bomb.mcap").unwrap_or_else(|e| panic!("{e}"));
    let why = rec.truncated.clone().unwrap_or_default();
    assert!(why.contains("limit"), "{why}");
    assert!(!rec.messages.is_empty() && rec.messages.len() < whole);
}

/// Python's independent reader, chunk by chunk through the file's chunk index, skipping the
/// chunks it cannot read (a bad CRC, an unknown compression): how many messages it gets.
fn python_messages_by_chunk(path: &Path) -> usize {
    let script = r#"
import io, sys
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Message
from mcap.exceptions import EndOfFile
data = open(sys.argv[1], "rb").read()
summary = make_reader(io.BytesIO(data)).get_summary()
n = 0
for ci in summary.chunk_indexes:
    blob = data[ci.chunk_start_offset : ci.chunk_start_offset + ci.chunk_length]
    k = 0
    try:
        for r in StreamReader(io.BytesIO(blob), skip_magic=True, validate_crcs=True).records:
            k += isinstance(r, Message)
    except EndOfFile:
        n += k
    except Exception:
        pass
print(n)
"#;
    let out = python(script, path);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .unwrap_or(usize::MAX)
}

#[test]
fn a_damaged_chunk_is_skipped_and_every_chunk_after_it_is_kept() {
    // One chunk damaged in the middle of the committed recording: the reader once kept only
    // what came before it (701 of 4,908 messages), read a bad CRC as data, and `recover`
    // wrote a fresh CRC over it.
    let bytes = std::fs::read(manifest().join("tests/fixtures/recordings/quick-grasp.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    let whole = record::read_bytes(&bytes, "whole.mcap")
        .unwrap_or_else(|e| panic!("{e}"))
        .messages
        .len();
    let chunks = top_level(&bytes, 0x06);
    let (at, _) = chunks[chunks.len() / 2];
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    /// A damage's name, how it is done to the chunk at an offset, and what the reason says.
    type Damage = (&'static str, fn(&mut Vec<u8>, usize), &'static str);
    let damages: [Damage; 3] = [
        (
            "compression",
            |b, at| b[at + 9 + 32] = b'Z',
            "unknown compression",
        ),
        ("crc", |b, at| b[at + 9 + 24] ^= 0x40, "CRC"),
        (
            "length",
            |b, at| b[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes()),
            "past the end",
        ),
    ];
    for (name, damage, why) in damages {
        let mut damaged = bytes.clone();
        damage(&mut damaged, at);
        let path = dir.path().join(format!("{name}.mcap"));
        std::fs::write(&path, &damaged).unwrap_or_else(|e| panic!("{e}"));
        let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let truncated = rec.truncated.clone().unwrap_or_default();
        assert!(
            truncated.contains("skipped") && truncated.contains(why),
            "{name}: {truncated}"
        );
        assert_eq!(rec.damage.len(), 1, "{name}: {:?}", rec.damage);
        assert_eq!(rec.damage[0].offset as usize, at, "{name}");
        let kept = rec.messages.len();
        let per_chunk = whole / chunks.len();
        assert!(
            kept < whole && kept + 2 * per_chunk >= whole,
            "{name}: kept {kept} of {whole}"
        );
        let python = python_messages_by_chunk(&path);
        eprintln!("{name}: glovetwin keeps {kept}, Python's indexed reader {python}, of {whole}");
        assert!(
            kept >= python.min(whole),
            "{name}: glovetwin {kept} < python {python}"
        );
        // info names the damaged chunk and its time span.
        let info = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
            .args(["info", "--json"])
            .arg(&path)
            .output()
            .unwrap_or_else(|e| panic!("{e}"));
        let json: serde_json::Value =
            serde_json::from_slice(&info.stdout).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(json["damage"][0]["offset"], at as u64, "{name}: {json}");
        // recover writes what was read, says what was skipped, and the copy reads clean; a
        // bad CRC is never re-certified: the chunk is gone from the copy, not rewritten.
        let fixed = dir.path().join(format!("{name}-fixed.mcap"));
        let recovered = record::recover(&path, &fixed).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(recovered.messages.len(), kept);
        let again = record::read(&fixed).unwrap_or_else(|e| panic!("{e}"));
        assert!(again.truncated.is_none(), "{:?}", again.truncated);
        assert_eq!(again.messages.len(), kept);
        assert!(
            again
                .session()
                .get("recovery_reason")
                .is_some_and(|r| r.contains("skipped") && r.contains(why)),
            "{name}"
        );
    }
}

#[test]
fn resim_holds_a_recording_to_the_checks_a_command_is_held_to() {
    let rec = record::read(&manifest().join("tests/fixtures/recordings/quick-grasp.mcap"))
        .unwrap_or_else(|e| panic!("{e}"));
    // These once panicked in f64::clamp or ran without end.
    for (key, value, needle) in [
        ("mapping.workspace_min", "[0.9,0.9,0.9]", "workspace"),
        ("tail", "1e300", "tail"),
        ("scene.physics_hz", "0", "physics_hz"),
        ("control_hz", "1e9", "control rate"),
    ] {
        let params = [(key.to_string(), value.to_string())];
        let err = analysis::resim(&rec, None, &params, None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains(needle), "{key}={value}: {err}");
    }
    // An empty scenario, or one that lasts a billion seconds, is refused before it runs.
    let mut empty = scenario();
    empty.waypoints.clear();
    let mut endless = scenario();
    if let Some(w) = endless.waypoints.last_mut() {
        w.t = 1e9;
    }
    for s in [empty, endless] {
        let err = glovetwin::session::run(
            robot(),
            &SessionOptions::default(),
            SessionInput::Scripted(s),
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(err.contains("scenario"), "{err}");
    }
}
