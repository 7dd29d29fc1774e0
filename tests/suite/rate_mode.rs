//! Rate mode through the whole glove path — the synthetic datasheet glove's sensors, the
//! estimator, the tremor canceller, the gesture detector and the mapping — and through the
//! real one: the emulator on a pseudo-terminal, `teleop`, its recording and the feedback line
//! the glove gets back.

use std::path::PathBuf;

use glovetwin::glove::SensorProfile;
use glovetwin::glove::synthetic::{HandMotion, Tremor};
use glovetwin::robot::Pose;
use glovetwin::session::GlovePath;
use glovetwin::session::InputRecord;
use glovetwin::session::{GloveSettings, SessionStart, motion_session};
use glovetwin::teleop::{ModeChangeCause, TeleopMode, TremorFilter};
use nalgebra::Vector3;

use crate::common::pty::{emulator, live_session, log_messages, tool_targets};

/// One control tick of the path: time, target position, mode and the velocity asked for.
struct Tick {
    t: f64,
    target: Vector3<f64>,
    mode: TeleopMode,
    velocity: Vector3<f64>,
}

/// The datasheet glove (its sensor errors, no calibration of its own) with a tremor and a
/// mode, its noise drawn from `seed`.
fn settings(seed: u64, tremor: Tremor, mode: TeleopMode) -> GloveSettings {
    let profile = SensorProfile::by_name("imu6-datasheet").unwrap();
    let mut glove = GloveSettings::new(profile, glovetwin::estimate::EstimatorKind::Full, seed);
    glove.tremor = tremor;
    glove.mapping.mode = mode;
    if tremor != Tremor::NONE {
        glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
    }
    glove
}

/// `motion` performed after the rest by `settings`' glove, mapped at 100 Hz from the home
/// tool pose at (0.4, 0, 0.2): every tick, and every mode change recorded.
fn run(motion: &str, settings: &GloveSettings) -> (Vec<Tick>, Vec<(f64, TeleopMode)>) {
    let motion = HandMotion::from_toml(motion, "test motion").unwrap();
    let session = motion_session(&motion, settings);
    let mut path = GlovePath::new(
        settings,
        &SessionStart::at_home(Pose::translation(0.4, 0.0, 0.2)),
    );
    let (mut ticks, mut changes, mut records) = (Vec::new(), Vec::new(), Vec::new());
    let mut next = 0;
    let end = session.samples.last().unwrap().t;
    for i in 0..=(end * 100.0) as usize {
        let t = i as f64 * 0.01;
        while next < session.samples.len() && session.samples[next].t <= t {
            path.consume(
                &session.samples[next],
                Some(&session.truth[next]),
                &mut records,
            );
            next += 1;
        }
        for r in records.drain(..) {
            if let InputRecord::Mode(change) = r {
                changes.push((change.t, change.mode));
                assert_eq!(change.cause == ModeChangeCause::Start, changes.len() == 1);
            }
        }
        let (out, _) = path.map(t, &mut records);
        ticks.push(Tick {
            t,
            target: out.base_from_tool.translation.vector,
            mode: out.mode,
            velocity: out.velocity,
        });
    }
    (ticks, changes)
}

/// The farthest the target got from where it was at `from` s, up to `to` s.
fn wander(ticks: &[Tick], from: f64, to: f64) -> f64 {
    let start = ticks.iter().find(|k| k.t >= from).unwrap().target;
    ticks
        .iter()
        .filter(|k| k.t >= from && k.t <= to)
        .map(|k| (k.target - start).norm())
        .fold(0.0, f64::max)
}

const STILL: &str = r#"
name = "still"
[[keyframe]]
t = 0.0
[[keyframe]]
t = 30.0
"#;

#[test]
fn in_rate_mode_a_still_hand_leaves_the_target_still_where_position_mode_drifts() {
    // 30 s of a still hand after the 3 s rest, from the first tick after it on.
    for (tremor, name) in [
        (Tremor::NONE, "steady"),
        (Tremor::ESSENTIAL, "essential"),
        (Tremor::PARKINSONIAN, "parkinsonian"),
    ] {
        let mut worst = (0.0f64, 0.0f64);
        for seed in 0..3 {
            let (rate, _) = run(STILL, &settings(seed, tremor, TeleopMode::Rate));
            let (position, _) = run(STILL, &settings(seed, tremor, TeleopMode::Position));
            let (r, p) = (wander(&rate, 3.5, 33.0), wander(&position, 3.5, 33.0));
            println!(
                "{name} hand, seed {seed}: target wandered {:.2} mm in rate mode, {:.1} mm in position mode",
                r * 1e3,
                p * 1e3
            );
            worst = (worst.0.max(r), worst.1.max(p));
        }
        assert!(
            worst.0 <= 0.002,
            "{name}: the target wandered {:.2} mm in rate mode",
            worst.0 * 1e3
        );
    }
}

const PITCH: &str = r#"
name = "pitch forward, hold, back"
[[keyframe]]
t = 0.0
[[keyframe]]
t = 1.0
[[keyframe]]
t = 1.5
pitch_deg = 15.0
[[keyframe]]
t = 3.5
pitch_deg = 15.0
[[keyframe]]
t = 4.0
[[keyframe]]
t = 7.0
"#;

#[test]
fn a_tilt_through_the_datasheet_glove_drives_the_tool_and_neutral_stops_it_within_0_2_s() {
    let motion = HandMotion::from_toml(PITCH, "pitch").unwrap();
    for seed in 0..3 {
        let glove = settings(seed, Tremor::NONE, TeleopMode::Rate);
        let rest = glove.rest;
        let (ticks, _) = run(PITCH, &glove);
        // What the law gives for the true tilt, integrated.
        let law = glove.mapping.rate;
        let mut wanted = 0.0;
        let mut neutral_at = f64::INFINITY;
        for k in ticks.windows(2) {
            let truth = motion.truth(k[0].t - rest);
            wanted += law.velocity(&truth.orientation).x * 0.01;
            let pitch = truth.orientation.scaled_axis().y.to_degrees();
            if k[0].t > rest + 3.5 && pitch < law.dead_band_deg && neutral_at.is_infinite() {
                neutral_at = k[0].t;
            }
        }
        let moved = ticks.last().unwrap().target - ticks[0].target;
        // Stopped: the first tick from which the target moves under 5 mm/s for good.
        let stopped_at = ticks
            .windows(2)
            .rposition(|k| (k[1].target - k[0].target).norm() / 0.01 >= 0.005)
            .map_or(0.0, |i| ticks[i + 1].t);
        println!(
            "seed {seed}: moved {:.1} mm forward ({:.1} mm sideways/up) where the true tilt asks {:.1} mm; stopped {:.0} ms after the hand came back within the dead band",
            moved.x * 1e3,
            moved.yz().norm() * 1e3,
            wanted * 1e3,
            (stopped_at - neutral_at) * 1e3
        );
        assert!(
            (moved.x - wanted).abs() <= 0.15 * wanted + 0.01,
            "moved {:.3} m where the tilt asks {wanted:.3}",
            moved.x
        );
        assert!(moved.yz().norm() < 0.01, "{moved}");
        assert!(
            stopped_at - neutral_at <= 0.2,
            "stopped {:.3} s after neutral",
            stopped_at - neutral_at
        );
        assert!(ticks.iter().all(|k| k.mode == TeleopMode::Rate));
        assert!(ticks.iter().any(|k| k.velocity.x > 0.05));
    }
}

/// Two clutch taps, a pitch forward in rate mode, two taps back, then a reach in position mode.
const SWITCH: &str = r#"
name = "switch to rate, tilt, switch back, reach"
[[keyframe]]
t = 0.0
[[keyframe]]
t = 1.0
[[keyframe]]
t = 1.1
clutch = true
[[keyframe]]
t = 1.2
clutch = true
[[keyframe]]
t = 1.3
[[keyframe]]
t = 1.4
clutch = true
[[keyframe]]
t = 1.5
clutch = true
[[keyframe]]
t = 1.6
[[keyframe]]
t = 2.5
[[keyframe]]
t = 3.0
pitch_deg = 15.0
[[keyframe]]
t = 4.0
pitch_deg = 15.0
[[keyframe]]
t = 4.5
[[keyframe]]
t = 5.5
[[keyframe]]
t = 5.6
clutch = true
[[keyframe]]
t = 5.7
clutch = true
[[keyframe]]
t = 5.8
[[keyframe]]
t = 5.9
clutch = true
[[keyframe]]
t = 6.0
clutch = true
[[keyframe]]
t = 6.1
[[keyframe]]
t = 7.0
[[keyframe]]
t = 8.0
position = [0.0, 0.1, 0.0]
[[keyframe]]
t = 9.0
position = [0.0, 0.1, 0.0]
"#;

#[test]
fn two_clutch_taps_switch_the_mode_with_the_tool_still() {
    let glove = settings(1, Tremor::NONE, TeleopMode::Position);
    let rest = glove.rest;
    let (ticks, changes) = run(SWITCH, &glove);
    let modes: Vec<_> = changes.iter().map(|c| c.1).collect();
    assert_eq!(
        modes,
        [TeleopMode::Position, TeleopMode::Rate, TeleopMode::Position],
        "{changes:?}"
    );
    // Each switch comes at its second tap's release, and the taps moved the tool nowhere.
    let (to_rate, to_position) = (changes[1].0 - rest, changes[2].0 - rest);
    assert!((1.45..1.65).contains(&to_rate), "{to_rate}");
    assert!((5.95..6.15).contains(&to_position), "{to_position}");
    assert!(wander(&ticks, rest + 0.5, rest + 2.5) < 0.002);
    // Rate mode: the pitch moved the tool forward (the hand itself stayed put).
    let at = |s: f64| ticks.iter().find(|k| k.t >= rest + s).unwrap().target;
    let forward = at(5.5) - at(2.5);
    assert!(forward.x > 0.05 && forward.yz().norm() < 0.01, "{forward}");
    assert!(wander(&ticks, rest + 6.2, rest + 6.9) < 0.002);
    // Back in position mode: the hand's 10 cm to the left moves the tool about that far.
    let left = at(8.9) - at(6.9);
    assert!((left.y - 0.1).abs() < 0.03, "{left}");
}

#[test]
fn over_the_pty_two_taps_switch_to_rate_mode_and_the_glove_feels_it() {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link: PathBuf = dir.path().join("glove");
    let rec = dir.path().join("switch.mcap");
    let motion = dir.path().join("switch.toml");
    std::fs::write(&motion, SWITCH).unwrap();
    let motion = motion.to_str().unwrap();
    let args = [
        "--motion",
        motion,
        "--delay",
        "1.5",
        "--profile",
        "imu6-datasheet",
    ];
    let mut emu = emulator(&args, &link);
    let o = crate::common::pty::bin()
        .args(["teleop", "--format", "raw", "--profile", "imu6-datasheet"])
        .arg("--port")
        .arg(&link)
        .args(["--duration", "15", "--json", "--quiet", "--record"])
        .arg(&rec)
        .output()
        .unwrap();
    let _ = emu.kill();
    let emu_out = emu.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let heard = String::from_utf8_lossy(&emu_out.stderr);
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let changes: Vec<glovetwin::teleop::ModeChange> = recording.json("/assist").unwrap();
    let modes: Vec<_> = changes.iter().map(|c| (c.mode, c.cause)).collect();
    assert_eq!(
        modes,
        [
            (TeleopMode::Position, ModeChangeCause::Start),
            (TeleopMode::Rate, ModeChangeCause::Gesture),
            (TeleopMode::Position, ModeChangeCause::Gesture),
        ],
        "{changes:?}"
    );
    // The glove was told, in order, and the log says it.
    let rate_at = heard.find("rate_mode").unwrap_or_else(|| panic!("{heard}"));
    let position_at = heard
        .find("position_mode")
        .unwrap_or_else(|| panic!("{heard}"));
    assert!(rate_at < position_at, "{heard}");
    let logs = log_messages(&recording);
    assert!(
        logs.iter().any(|l| l == "mode: rate (two clutch taps)"),
        "{logs:?}"
    );
    // Between the switches the pitch moved the tool forward; outside them it held still
    // while the hand did (the taps, and the rest after the pitch).
    let targets = tool_targets(&recording);
    let at = |t: f64| targets.iter().rfind(|p| p.0 <= t).unwrap().1;
    let (to_rate, to_position) = (changes[1].t, changes[2].t);
    let forward = at(to_position) - at(to_rate);
    assert!(forward.x > 0.05 && forward.yz().norm() < 0.01, "{forward}");
    let crept = targets
        .iter()
        .filter(|p| p.0 > to_rate - 0.7 && p.0 < to_rate + 0.8)
        .map(|p| (p.1 - at(to_rate)).norm())
        .fold(0.0, f64::max);
    assert!(crept < 0.003, "the taps moved the target {crept:.4} m");
    // The recorded /assist validates against its schema with an independent validator.
    let counts = crate::common::json_topics_validated(&rec);
    assert!(counts.contains("/assist 3"), "{counts}");
}
