//! The optional prediction end to end, as a user runs it: `demo --predict off|auto` through the
//! synthetic datasheet glove, then `eval` scores how far the arm's tool stayed from the true
//! hand. With the hand extrapolated by the mapping's measured lag the tool follows the hand
//! closer; a prediction with the wrong sign or the wrong lead would not.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glovetwin"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

/// `demo` with `args`, recorded to `dir/label.mcap`: its report and the recording's score.
fn demo(dir: &Path, label: &str, args: &[&str]) -> (serde_json::Value, serde_json::Value) {
    let recording = dir.join(format!("{label}.mcap"));
    let report = json(
        &bin()
            .args(["demo", "--json", "--record"])
            .arg(&recording)
            .args(args)
            .output()
            .unwrap(),
    );
    let score = json(
        &bin()
            .args(["eval", "--json"])
            .arg(&recording)
            .output()
            .unwrap(),
    );
    (report, score["sessions"][0].clone())
}

#[test]
fn predicting_the_hand_by_the_measured_lag_keeps_the_tool_closer_to_it() {
    let dir = tempfile::tempdir().unwrap();
    // The hold at rests leaves each motion's drift in the target as an offset from the hand
    // (docs/teleop.md, "Phantom motion"): not lag, so it is left out of what this measures.
    for seed in ["2", "9"] {
        let (off_report, off) = demo(
            dir.path(),
            &format!("off-{seed}"),
            &["--seed", seed, "--no-hold-at-rest"],
        );
        let (auto_report, auto) = demo(
            dir.path(),
            &format!("auto-{seed}"),
            &["--seed", seed, "--predict", "auto", "--no-hold-at-rest"],
        );
        let follow = |s: &serde_json::Value| s["follow_rms"].as_f64().unwrap();
        let target = |r: &serde_json::Value| r["glove"]["target_error_rms"].as_f64().unwrap();
        let lead = auto_report["glove"]["predict_lead_ms"].as_f64().unwrap();
        eprintln!(
            "seed {seed}: tool from the true hand {:.2} -> {:.2} mm RMS, target from the script {:.2} -> {:.2} mm, lead {lead:.1} ms",
            follow(&off) * 1e3,
            follow(&auto) * 1e3,
            target(&off_report) * 1e3,
            target(&auto_report) * 1e3
        );
        for r in [&off_report, &auto_report] {
            assert_eq!(r["grasp"]["success"], true, "seed {seed}: {r}");
        }
        assert!(off_report["glove"]["predict_lead_ms"].is_null());
        // The smoothing's 30 ms plus the estimate's age at 100 Hz ticks of a 200 Hz glove.
        assert!((30.0..40.0).contains(&lead), "lead {lead} ms");
        assert!(
            follow(&auto) < 0.9 * follow(&off),
            "seed {seed}: {auto} vs {off}"
        );
        assert!(target(&auto_report) < 0.9 * target(&off_report));
    }
    // A session without a hand has no hand to follow: not scored, never a zero.
    let (_, direct) = demo(dir.path(), "direct", &["--direct"]);
    assert!(direct["follow_rms"].is_null(), "{direct}");
}
