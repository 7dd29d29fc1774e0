//! Entry points for fuzzing. Each takes arbitrary bytes, drives one path that untrusted input
//! takes through glovetwin the way a command does, and must return: no panic, no hang, no
//! allocation beyond the named limits (a wrong *result* is for the other tests to find).
//!
//! `tests/suite/fuzz.rs` runs every target under proptest on each test run — bounded, stable Rust,
//! inputs mutated from the fixtures — and `fuzz/` runs the same functions under cargo-fuzz
//! (libFuzzer, nightly) for as long as one likes; docs/untrusted-input.md says how.

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::analysis;
use crate::estimate::EstimatorKind;
use crate::estimate::evaluation::accuracy::Mode;
use crate::estimate::evaluation::{estimate_stream, read_truth};
use crate::glove::SensorProfile;
use crate::record;
use crate::robot::{PackagePaths, RobotConfig, Urdf};
use crate::scenario::Scenario;
use crate::serial::{LineFramer, LiveFeed, WireFormat};
use crate::world::SceneConfig;

/// Most samples a fuzzed glove stream is estimated over: the parse is the target; the filter
/// over a long stream only makes each case slow.
const MAX_ESTIMATED_SAMPLES: usize = 2_000;

/// A recording as `info`, `replay` and `replay --resim` read it: the bounded reader, the
/// summary, the playback and the session description rebuilt and validated as resim does
/// before it runs (the run itself is the physics, not a parser).
pub fn recording(data: &[u8]) {
    let Ok(rec) = record::read_bytes(data, "fuzz.mcap") else {
        return;
    };
    let _ = analysis::summarise(&rec);
    let _ = analysis::playback(&rec);
    if let Ok(rebuilt) = analysis::rebuild(&rec, None, &[]) {
        let _ = rebuilt.options.validate();
        let _ = rebuilt.input.validate();
    }
}

/// A URDF as `robot check` and every session load it (meshes resolve nowhere).
pub fn urdf(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = Urdf::from_str(
            text,
            "fuzz.urdf",
            Path::new("/nonexistent"),
            &PackagePaths::default(),
        );
    }
}

/// A mesh file (`extension`: `stl`, `obj` or `dae`) as a URDF's visual and collision use it.
pub fn mesh(extension: &str, data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else {
        return;
    };
    let name = format!("mesh.{extension}");
    if std::fs::write(dir.path().join(&name), data).is_err() {
        return;
    }
    let urdf = format!(
        r#"<robot name="fuzz"><link name="base"><visual><geometry><mesh filename="{name}"/></geometry></visual></link></robot>"#
    );
    let _ = Urdf::from_str(&urdf, "fuzz.urdf", dir.path(), &PackagePaths::default());
}

/// A raw glove log as `glove estimate` and `glove calibrate` read it, then estimated and
/// fitted as a six-face procedure (up to a bound).
pub fn glove_csv(data: &[u8]) {
    let Ok(stream) = crate::glove::read_raw_stream(data, "fuzz.csv") else {
        return;
    };
    let profile = stream
        .profile
        .as_deref()
        .and_then(SensorProfile::by_name)
        .unwrap_or_else(SensorProfile::imu6);
    let samples = &stream.samples[..stream.samples.len().min(MAX_ESTIMATED_SAMPLES)];
    let _ = estimate_stream(samples, &profile, None, EstimatorKind::Full, Mode::Live);
    let si: Vec<_> = samples.iter().map(|r| profile.to_si(r)).collect();
    let _ = crate::estimate::calibrate::fit(&si, &profile);
}

/// A truth file as `glove estimate --truth` reads it.
pub fn truth_csv(data: &[u8]) {
    let _ = read_truth(data, "fuzz.truth.csv");
}

/// Bytes from a serial port, framed into lines and fed to the live feed in both wire formats
/// (parse, range checks, device clock, sequence numbers).
pub fn serial(data: &[u8]) {
    let mut framer = LineFramer::new(crate::serial::MAX_LINE);
    let mut frames = Vec::new();
    framer.push(data, &mut frames);
    for format in [WireFormat::Raw, WireFormat::Seed] {
        let (tx, rx) = mpsc::channel();
        let start = Instant::now();
        let profile = match format {
            WireFormat::Raw => SensorProfile::imu6(),
            WireFormat::Seed => SensorProfile::seed2010(),
        };
        let mut feed = LiveFeed::new(rx, format, profile, start);
        let _ = tx.send(crate::serial::LinkEvent::Connected { at: start });
        for (k, frame) in frames.iter().enumerate() {
            let at = start + Duration::from_millis(k as u64 * 5);
            let event = match frame {
                crate::serial::Frame::Line(text) => crate::serial::LinkEvent::Line {
                    at,
                    text: text.clone(),
                },
                crate::serial::Frame::Bad(why) => crate::serial::LinkEvent::Bad {
                    at,
                    why: why.clone(),
                },
            };
            let _ = tx.send(event);
        }
        drop(tx);
        let _ = feed.poll();
    }
}

/// A scenario, a scene, a robot config and a glove calibration as the commands load them
/// (TOML), each validated; the config against the default arm.
pub fn settings(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = Scenario::from_toml(text, "fuzz.toml");
    if let Ok(c) = crate::glove::SensorCalibration::from_toml(text, "fuzz.toml") {
        let _ = c.check_profile("imu6");
    }
    if let Ok(scene) = toml::from_str::<SceneConfig>(text) {
        let _ = scene.validate();
    }
    if let (Ok(config), Ok(arm)) = (
        RobotConfig::from_toml(text, "fuzz.toml"),
        crate::robot::Robot::default_arm(),
    ) {
        let _ = config.validate(arm.model(), "fuzz.toml");
    }
}
