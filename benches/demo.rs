//! The whole `demo`, as a user runs it: the release binary as a process, set-up (robot, scene,
//! ball placement, world) and the session loop together, in three forms: scripted (`--direct`)
//! and through the synthetic glove, without a recording, and scripted with its recording (the
//! default). Rounds interleave the three, so a machine's drift (up to 1.5× within minutes
//! here) falls on all of them alike; each figure is the median (and the least) over the rounds.
//! The loop's own wall time and real-time factor come from the run's `--json` report; the
//! process time less the loop is the set-up and exit. Beside `cargo bench --bench step` (the
//! physics step alone) it shows where a slip of the main job comes from.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message

use std::process::Command;
use std::time::Instant;

const ROUNDS: usize = 9;

/// One run: process wall time, the loop's wall time (s) and its real-time factor.
fn run(args: &[&str]) -> [f64; 3] {
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["demo", "--json"])
        .args(args)
        .output()
        .unwrap();
    let process = t0.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "demo {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let field = |name: &str| report[name].as_f64().unwrap();
    [process, field("wall_time"), field("real_time_factor")]
}

fn median_and_least(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0])
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("demo.mcap");
    let recording = recording.to_str().unwrap().to_string();
    let forms: [(&str, Vec<&str>); 3] = [
        ("direct, no recording", vec!["--direct", "--no-record"]),
        ("glove, no recording", vec!["--no-record"]),
        (
            "direct, recorded",
            vec!["--direct", "--force", "--record", &recording],
        ),
    ];
    let mut runs: Vec<Vec<[f64; 3]>> = vec![Vec::new(); forms.len()];
    for _ in 0..ROUNDS {
        for (i, (_, args)) in forms.iter().enumerate() {
            runs[i].push(run(args));
        }
    }
    for ((name, _), r) in forms.iter().zip(runs) {
        let col = |k: usize| median_and_least(r.iter().map(|x| x[k]).collect());
        let (process, process_min) = col(0);
        let (looped, loop_min) = col(1);
        let setup = median_and_least(r.iter().map(|x| x[0] - x[1]).collect());
        let (rtf, _) = col(2);
        println!(
            "demo {name}: process {:.3} s (least {:.3}), loop {:.3} s (least {:.3}), set-up and exit {:.3} s; {rtf:.1}x real time at the median ({ROUNDS} rounds)",
            process, process_min, looped, loop_min, setup.0
        );
    }
}
