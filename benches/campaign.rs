//! Campaign throughput: the standard grasp trial (the demo's reach-grasp-lift through the
//! calibrated datasheet glove, the ball at a drawn place), its time on one core, and a shard of
//! such trials run on one core and on two (trials per second and the scaling).

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)]

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use glovetwin::campaign::{self, CampaignSpec, Shard, Trial};

const SPEC: &str = r#"
name = "throughput"
seed = 11
places = 16
inputs = ["glove", "direct"]
"#;

fn trials() -> Vec<Trial> {
    let spec = CampaignSpec::from_toml(SPEC, "bench").unwrap();
    campaign::plan(&spec, Path::new(".")).unwrap()
}

/// Trials per second over `trials` on `jobs` threads (a fresh results directory).
fn shard_rate(trials: &[Trial], jobs: usize) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let t0 = Instant::now();
    let s = campaign::run_shard(trials, Shard::ALL, dir.path(), jobs, &stop, &|_| {}).unwrap();
    assert_eq!(s.ran, trials.len());
    trials.len() as f64 / t0.elapsed().as_secs_f64()
}

fn main() {
    let all = trials();
    let (glove, direct): (Vec<Trial>, Vec<Trial>) = all
        .into_iter()
        .partition(|t| t.input == campaign::TrialInput::Glove);
    for (name, set) in [("glove", &glove), ("direct", &direct)] {
        let mut times: Vec<f64> = set
            .iter()
            .map(|t| {
                let r = campaign::run_trial(t);
                assert!(r.error.is_none(), "{r:?}");
                r.wall_time
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        let sim = 16.99; // s of session time per trial (rest, reach, grasp, lift, tail)
        println!(
            "{name} trial on one core: median {:.3} s ({:.2} trials/s, {:.0}x real time) over {} trials",
            median,
            1.0 / median,
            sim / median,
            times.len()
        );
        let one = shard_rate(set, 1);
        let two = shard_rate(set, 2);
        println!(
            "{name} shard of {}: 1 core {one:.2} trials/s, 2 cores {two:.2} trials/s (x{:.2}); 1000 trials on 2 cores in {:.1} min",
            set.len(),
            two / one,
            1000.0 / two / 60.0
        );
    }
}
