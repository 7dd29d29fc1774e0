//! Live teleop latency: a synthetic raw glove played at 115200 baud onto a real pseudo-terminal,
//! read back by the link reader, through estimator → mapping → IK → motor targets, in real
//! time. Reports, idle and with a busy thread on each core, the latency from a line's arrival
//! on the host to the motor targets it led to (p50, p99) and how late control ticks start.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::serial;
use glovetwin::serial::{LinkOptions, read_link};
use glovetwin::serial::{LiveFeed, WireFormat};
use glovetwin::session::{
    GloveSettings, LiveSettings, LiveTiming, SessionInput, SessionOptions, glove_session,
};
use serialport::SerialPort;

/// A live session, recorded to a scratch file: its timing, and each stage's latency (p50, p99
/// µs) from the recording's `/latency`.
fn session(load: bool) -> (LiveTiming, Vec<(String, [f64; 2])>) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let recording = dir.path().join("teleop.mcap");
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let options = SessionOptions {
        duration: Some(17.5),
        record: Some(recording.clone()),
        ..SessionOptions::default()
    };
    let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));
    let glove = GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, 1);
    let played = glove_session(&robot, &options.scene, &scenario, None, &glove);
    let lines = serial::raw_lines(&played, 115_200);
    let (mut master, slave) = serialport::TTYPort::pair().unwrap_or_else(|e| panic!("{e}"));
    let path = slave.name().unwrap_or_default();
    drop(slave);
    master
        .set_timeout(Duration::from_millis(10))
        .unwrap_or_else(|e| panic!("{e}"));
    let (tx, rx) = mpsc::channel();
    let stop = Arc::new(AtomicBool::new(false));
    let reader_stop = stop.clone();
    let link = LinkOptions {
        path,
        baud: 115_200,
        max_line: 256,
        max_backoff: Duration::from_millis(100),
        trust_first_line: true,
    };
    let reader = std::thread::spawn(move || read_link(link, reader_stop, tx));
    let hogs: Vec<_> = (0..if load { 2 } else { 0 })
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                    std::hint::black_box(x);
                }
            })
        })
        .collect();
    let player = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        serial::play_lines(&lines, &mut master, 115_200, Instant::now(), &|| false)
    });
    let feed = LiveFeed::new(rx, WireFormat::Raw, SensorProfile::imu6(), Instant::now());
    let input = SessionInput::Live(Box::new(LiveSettings {
        glove,
        format: WireFormat::Raw,
        feed,
        stale_after: 0.5,
        max_tool_speed: 0.5,
        max_tool_turn_rate: 120f64.to_radians(),
        status: None,
        grip_calibration: None,
        sensor_calibration: None,
        feedback: None,
    }));
    let report = glovetwin::session::run(robot, &options, input).unwrap_or_else(|e| panic!("{e}"));
    stop.store(true, Ordering::Relaxed);
    let _ = player.join();
    let _ = reader.join();
    for h in hogs {
        let _ = h.join();
    }
    assert!(report.grasp.success, "live session did not grasp");
    let rec = glovetwin::record::read(&recording).unwrap_or_else(|e| panic!("{e}"));
    let score = glovetwin::analysis::score_recording(&rec).unwrap_or_else(|e| panic!("{e}"));
    (report.live_timing.unwrap_or_default(), score.latency_stages)
}

fn main() {
    for load in [false, true] {
        let (t, stages) = session(load);
        println!(
            "teleop {}: line arrival → motor targets p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs ({} updates); control ticks late p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
            if load {
                "with a busy thread per core"
            } else {
                "idle"
            },
            t.latency_p50_us,
            t.latency_p99_us,
            t.latency_max_us,
            t.updates,
            t.tick_late_p50_us,
            t.tick_late_p99_us,
            t.tick_late_max_us
        );
        let stages: Vec<String> = stages
            .iter()
            .map(|(k, p)| format!("{k} {:.0} / {:.0}", p[0], p[1]))
            .collect();
        println!("  per stage, p50 / p99 µs: {}", stages.join(", "));
    }
}
