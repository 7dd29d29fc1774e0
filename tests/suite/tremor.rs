//! A tremor through the whole glove path, as a user runs it: `demo --tremor` shakes the
//! synthetic hand (its gyro and accelerometer read the shake), the estimator, the canceller
//! (`--tremor-filter`) and the mapping make the tool target, and the recording's `/tool/target`
//! is measured for what is left of the tremor in its band; and a tremor user through the real
//! serial path, the emulator on a pseudo-terminal and `teleop` on the other end.

use std::f64::consts::PI;
use std::path::Path;

use crate::common::pty::{bin, emulator, json, live_session, outcome, tool_targets};

/// `demo` with `args`, recorded to `dir/label.mcap`: its report and the tool targets.
fn demo(
    dir: &Path,
    label: &str,
    args: &[&str],
) -> (serde_json::Value, Vec<(f64, nalgebra::Vector3<f64>)>) {
    let recording = dir.join(format!("{label}.mcap"));
    let out = bin()
        .args(["demo", "--json", "--record"])
        .arg(&recording)
        .args(args)
        .output()
        .unwrap();
    let rec = glovetwin::record::read(&recording).unwrap_or_else(|e| panic!("{e}"));
    (json(&out), tool_targets(&rec))
}

/// Power of the targets' motion between `lo` and `hi` Hz over `from`…`to` s (a Hann-windowed
/// periodogram of each axis, summed; the targets are at the 100 Hz control rate).
fn band_power(
    targets: &[(f64, nalgebra::Vector3<f64>)],
    span: (f64, f64),
    band: (f64, f64),
) -> f64 {
    let part: Vec<_> = targets
        .iter()
        .filter(|(t, _)| *t >= span.0 && *t < span.1)
        .collect();
    let n = part.len();
    let dt = (part[n - 1].0 - part[0].0) / (n - 1) as f64;
    let mean = part.iter().fold(nalgebra::Vector3::zeros(), |m, p| m + p.1) / n as f64;
    let hann = |i: usize| 0.5 - 0.5 * (2.0 * PI * i as f64 / (n - 1) as f64).cos();
    let df = 1.0 / (n as f64 * dt);
    let mut power = 0.0;
    let mut k = (band.0 / df).ceil() as usize;
    while k as f64 * df <= band.1 {
        let w = 2.0 * PI * k as f64 / n as f64;
        for axis in 0..3 {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, p) in part.iter().enumerate() {
                let x = (p.1[axis] - mean[axis]) * hann(i);
                re += x * (w * i as f64).cos();
                im -= x * (w * i as f64).sin();
            }
            power += re * re + im * im;
        }
        k += 1;
    }
    power
}

#[test]
fn the_canceller_takes_20_db_of_tremor_out_of_the_tool_target() {
    let dir = tempfile::tempdir().unwrap();
    // The default scenario starts after a 3 s rest; the tremor sets in then. Measured from
    // 4 s (the canceller locks on within about half a second) to the end of the reach.
    let span = (4.0, 9.0);
    let band = (4.0, 12.0);
    let (_, calm) = demo(dir.path(), "calm", &[]);
    for tremor in ["essential", "parkinsonian"] {
        let (_, shaking) = demo(dir.path(), tremor, &["--tremor", tremor]);
        let (filtered_report, filtered) = demo(
            dir.path(),
            &format!("{tremor}-filtered"),
            &["--tremor", tremor, "--tremor-filter"],
        );
        let [calm_p, shaking_p, filtered_p] =
            [&calm, &shaking, &filtered].map(|t| band_power(t, span, band));
        let less = 10.0 * (shaking_p / filtered_p).log10();
        eprintln!(
            "{tremor}: tool target 4–12 Hz power {:.1} dB less with the canceller ({:.1} dB over a calm hand's; without it {:.1} dB over)",
            less,
            10.0 * (filtered_p / calm_p).log10(),
            10.0 * (shaking_p / calm_p).log10(),
        );
        assert!(less >= 20.0, "{tremor}: only {less:.1} dB less tremor");
        assert_eq!(filtered_report["world_sane"], true);
    }
}

/// Seconds of `report`'s safety episodes of `kind` (0 where there were none).
fn held_for(report: &serde_json::Value, kind: &str) -> f64 {
    report["safety"][kind]["seconds"].as_f64().unwrap_or(0.0)
}

#[test]
fn a_tremor_user_in_position_mode_grasps_where_the_position_used_to_be_lost() {
    // The estimator found no rest under the tremor, so the motion that began with it never
    // ended: its σ passed the limit at 7.3 s and the target held to the end (9.7 s of
    // `position_unreliable`, no grasp). Now the holds under the tremor end each motion.
    let dir = tempfile::tempdir().unwrap();
    for tremor in ["essential", "parkinsonian"] {
        let (report, _) = demo(dir.path(), tremor, &["--tremor", tremor, "--tremor-filter"]);
        assert_eq!(report["grasp"]["success"], true, "{tremor}: {report}");
        let unreliable = held_for(&report, "position_unreliable");
        assert!(
            unreliable < 1.0,
            "{tremor}: held {unreliable:.2} s: {report}"
        );
        let rec = glovetwin::record::read(&dir.path().join(format!("{tremor}.mcap"))).unwrap();
        let estimates: Vec<serde_json::Value> = rec.json("/hand/estimate").unwrap();
        // The tremor sets in at 3 s; the hand pauses over the ball and while it grips, and
        // each pause's hold ends the motion before it: the position σ falls back. (A hold is
        // no rest to teleop, so the estimate never says `still` after the tremor sets in.)
        let sigma = |e: &serde_json::Value| e["position_sigma"].as_f64().unwrap();
        let after: Vec<&serde_json::Value> = estimates
            .iter()
            .filter(|e| e["t"].as_f64().unwrap() > 4.0)
            .collect();
        let ends = after
            .windows(2)
            .filter(|w| sigma(w[1]) < 0.5 * sigma(w[0]))
            .count();
        assert!(
            ends >= 3,
            "{tremor}: only {ends} holds ended a motion after 4 s"
        );
    }
}

#[test]
fn a_tremor_user_on_a_serial_port_grasps_the_ball_beside_two_others_with_the_assist() {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    let others = glovetwin::world::balls_beside(&glovetwin::world::SceneConfig::default(), 2);
    let rows: Vec<String> = others.iter().map(|[x, y]| format!("[{x}, {y}]")).collect();
    std::fs::write(&scene, format!("other_balls = [{}]\n", rows.join(", "))).unwrap();
    let link = dir.path().join("glove");
    let mut emu = emulator(
        &["--format", "raw", "--delay", "1.5", "--tremor", "essential"],
        &link,
    );
    let o = bin()
        .args(["teleop", "--format", "raw", "--port"])
        .arg(&link)
        .args(["--duration", "20.5", "--json", "--quiet", "--no-foxglove"])
        .args(["--no-record", "--tremor-filter", "--assist", "1", "--scene"])
        .arg(&scene)
        .output()
        .unwrap();
    let r = outcome(&o, &mut emu);
    assert_eq!(r["grasp"]["success"], true, "no grasp: {r}");
    assert_eq!(r["glove"]["assist_goal_at_grip"], 0, "{r}");
    let unreliable = held_for(&r, "position_unreliable");
    assert!(unreliable < 1.0, "held {unreliable:.2} s: {r}");
}
