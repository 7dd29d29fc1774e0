//! Taking over without a jump, through the real pty path: a glove unplugged mid-reach and
//! plugged back in, and a clutch held while the hand moves 20 cm, then released. Each time the
//! tool target starts from where the arm was and follows the hand's motion from then on.

use std::path::PathBuf;
use std::time::Duration;

use glovetwin::serial::SeedLine;
use glovetwin::serial::TimedLine;
use glovetwin::serial::WireFormat;

use crate::common::pty::{
    demo_glove, emulator, live_session, plug, send, spawn_teleop, tool_targets, wait_for_reader,
};

#[test]
fn a_glove_unplugged_mid_reach_takes_over_where_the_arm_was_without_a_step() {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link: PathBuf = dir.path().join("glove");
    let rec = dir.path().join("replug.mcap");
    // A glove printing its absolute pose (the seed format with the true pose): after the
    // outage its first line is wherever the hand went meanwhile.
    let lines = glovetwin::estimate::wire_lines(
        &demo_glove(glovetwin::glove::SensorProfile::seed2010()),
        WireFormat::Seed,
        9600,
        glovetwin::serial::SeedSource::Truth,
    );
    let (cut, back) = (4.0, 5.2);
    let before: Vec<TimedLine> = lines.iter().filter(|l| l.t < cut).cloned().collect();
    let after: Vec<TimedLine> = lines
        .iter()
        .filter(|l| l.t >= back && l.t < back + 2.5)
        .cloned()
        .collect();
    let at = |l: &TimedLine| {
        let p = SeedLine::parse(l.text.trim_end()).unwrap().position_cm;
        nalgebra::Vector3::from(p) / 100.0
    };
    let moved = (at(&after[0]) - at(before.last().unwrap())).norm();
    assert!(
        moved > 0.05,
        "the hand moved only {moved:.3} m in the outage"
    );
    let teleop = spawn_teleop("seed", &link, 9.0, &rec);
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    send(&mut port, &before);
    std::thread::sleep(Duration::from_millis(150));
    drop(port);
    std::thread::sleep(Duration::from_millis(900));
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    send(&mut port, &after);
    let o = teleop.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    // The takeover: the end of the stale-glove hold.
    let safety: Vec<glovetwin::record::SafetyMsg> = recording.json("/safety").unwrap();
    let targets = tool_targets(&recording);
    let last_target = targets.last().unwrap().0;
    // (The glove falls silent again at the end, until the session ends: not a takeover.)
    let returned = safety
        .iter()
        .filter(|m| {
            m.kind == glovetwin::teleop::InterventionKind::StaleGlove
                && m.edge == glovetwin::record::SafetyEdge::End
                && m.duration > 0.5
                && m.t < last_target - 1.0
        })
        .map(|m| m.t)
        .next_back()
        .unwrap_or_else(|| panic!("no stale-glove hold ended: {safety:?}"));
    let held = targets.iter().rfind(|t| t.0 <= returned).unwrap().1;
    // In the first 0.15 s back the target stays within 1 cm of where the arm was held
    // (without the takeover it heads for the hand's new place, over 5 cm away, at 0.5 m/s),
    // and no tick steps it more than the ramped-in speed limit allows.
    let next: Vec<_> = targets
        .iter()
        .filter(|t| t.0 > returned && t.0 < returned + 0.15)
        .collect();
    assert!(next.len() > 5, "{} targets after the return", next.len());
    let drift = next.iter().map(|t| (t.1 - held).norm()).fold(0.0, f64::max);
    assert!(
        drift < 0.01,
        "the target moved {drift:.3} m right after the glove came back"
    );
    // From then on the tool follows the hand's motion since the return, not the hand's
    // place: the outage's motion is never made up for.
    let hands: Vec<glovetwin::record::HandEstimateMsg> = recording.json("/hand/estimate").unwrap();
    let hand_at = |t: f64| {
        let h = hands.iter().rfind(|h| h.t <= t).unwrap();
        nalgebra::Vector3::from(h.position)
    };
    // (The hold's end is its last tick: the first estimate after it is the glove's return.)
    let hand0 = nalgebra::Vector3::from(hands.iter().find(|h| h.t > returned).unwrap().position);
    let late: Vec<f64> = targets
        .iter()
        .filter(|t| t.0 > returned + 0.7 && t.0 < returned + 1.2)
        .map(|t| ((t.1 - held) - (hand_at(t.0) - hand0)).norm())
        .collect();
    assert!(late.len() > 20, "{} targets", late.len());
    let off = late.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "takeover: hand moved {moved:.3} m in the outage; target drift in 0.15 s {drift:.4} m; off the hand's motion {off:.4} m"
    );
    assert!(
        off < 0.02,
        "the target is {off:.3} m off the hand's motion since the return"
    );
    let steps = fastest(&targets, returned);
    assert!(steps <= 0.5 * 1.1, "a target step at {steps:.3} m/s");
    // The outage and the takeover re-run from the recorded link bit for bit.
    crate::teleop::assert_rerun_is_identical(&rec);
}

/// The fastest the tool target moved from `from` (s) on, over 50 ms (five ticks): a jump at
/// a takeover shows as a tick far over the speed limit. (Over single ticks the figure is
/// noisier: a command between ticks moves the target by up to a step's worth more, and one
/// tick on a loaded machine read 0.59 m/s against a 0.5 m/s limit.)
fn fastest(targets: &[(f64, nalgebra::Vector3<f64>)], from: f64) -> f64 {
    targets
        .windows(6)
        .filter(|w| w[0].0 >= from)
        .map(|w| (w[5].1 - w[0].1).norm() / (w[5].0 - w[0].0).max(1e-3))
        .fold(0.0, f64::max)
}

/// A hand that moves 10 cm out, makes the clutch gesture, moves 20 cm back while holding it,
/// lets go, and moves 10 cm sideways: the motion a user makes to re-centre a hand at the edge
/// of their reach.
const CLUTCH: &str = r#"
name = "clutch-and-recentre"
[[keyframe]]
t = 0.0
label = "start"
[[keyframe]]
t = 1.0
position = [0.10, 0.0, 0.0]
label = "out"
[[keyframe]]
t = 1.5
position = [0.10, 0.0, 0.0]
clutch = true
label = "clutch"
[[keyframe]]
t = 2.7
position = [-0.10, 0.0, 0.0]
clutch = true
label = "back"
[[keyframe]]
t = 3.2
position = [-0.10, 0.0, 0.0]
label = "release"
[[keyframe]]
t = 4.2
position = [-0.10, 0.10, 0.0]
label = "sideways"
[[keyframe]]
t = 5.5
position = [-0.10, 0.10, 0.0]
label = "still"
"#;

#[test]
fn a_clutch_held_over_20_cm_of_hand_motion_holds_the_target_and_resumes_without_a_step() {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link: PathBuf = dir.path().join("glove");
    let rec = dir.path().join("clutch.mcap");
    let motion = dir.path().join("clutch.toml");
    std::fs::write(&motion, CLUTCH).unwrap();
    let motion = motion.to_str().unwrap();
    let mut emu = emulator(&["--motion", motion, "--delay", "1.5"], &link);
    let o = spawn_teleop("raw", &link, 11.5, &rec)
        .wait_with_output()
        .unwrap();
    let _ = emu.kill();
    let _ = emu.wait();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let safety: Vec<glovetwin::record::SafetyMsg> = recording.json("/safety").unwrap();
    let clutch = |edge| {
        safety
            .iter()
            .find(|m| m.kind == glovetwin::teleop::InterventionKind::Clutch && m.edge == edge)
            .map(|m| m.t)
            .unwrap_or_else(|| panic!("no clutch {edge:?} on /safety: {safety:?}"))
    };
    let (engaged, released) = (
        clutch(glovetwin::record::SafetyEdge::Start),
        clutch(glovetwin::record::SafetyEdge::End),
    );
    let hands: Vec<glovetwin::record::HandEstimateMsg> = recording.json("/hand/estimate").unwrap();
    let hand_at = |t: f64| {
        let h = hands.iter().rfind(|h| h.t <= t).unwrap();
        nalgebra::Vector3::from(h.position)
    };
    let targets = tool_targets(&recording);
    let target_at = |t: f64| targets.iter().rfind(|p| p.0 <= t).unwrap().1;
    // Held: the hand went back 20 cm, the target did not follow.
    let hand_moved = (hand_at(released) - hand_at(engaged)).norm();
    let held = target_at(engaged);
    let crept = targets
        .iter()
        .filter(|p| p.0 >= engaged && p.0 <= released)
        .map(|p| (p.1 - held).norm())
        .fold(0.0, f64::max);
    // Released: the target resumes from where it was held, and follows the hand's motion since
    // the release (without the re-centring it would head 20 cm back, to the hand's place).
    let resumed: Vec<f64> = targets
        .iter()
        .filter(|p| p.0 > released && p.0 < released + 0.15)
        .map(|p| (p.1 - held).norm())
        .collect();
    let hand0 = hand_at(released);
    let late: Vec<f64> = targets
        .iter()
        .filter(|p| p.0 > released + 1.5 && p.0 < released + 2.5)
        .map(|p| ((p.1 - held) - (hand_at(p.0) - hand0)).norm())
        .collect();
    let off = late.iter().copied().fold(0.0, f64::max);
    let followed = (target_at(released + 2.5) - held).norm();
    let fastest = fastest(&targets, 0.0);
    eprintln!(
        "clutch {engaged:.2}..{released:.2} s: hand moved {hand_moved:.3} m, target crept {crept:.4} m; \
         off the hand's motion after it {off:.4} m, followed {followed:.3} m; fastest target {fastest:.3} m/s"
    );
    assert!(
        released - engaged > 0.8 && hand_moved > 0.15,
        "the clutch held {:.2} s over {hand_moved:.3} m",
        released - engaged
    );
    assert!(
        crept < 0.005,
        "the target moved {crept:.4} m while clutched"
    );
    assert!(
        resumed.len() > 5,
        "{} targets after the release",
        resumed.len()
    );
    let jump = resumed.iter().copied().fold(0.0, f64::max);
    assert!(
        jump < 0.01,
        "the target moved {jump:.3} m right after the release"
    );
    assert!(late.len() > 20, "{} targets", late.len());
    assert!(
        off < 0.03 && followed > 0.05,
        "after the release the target is {off:.3} m off the hand's motion (followed {followed:.3} m)"
    );
    assert!(fastest <= 0.5 * 1.1, "a target step at {fastest:.3} m/s");
}
