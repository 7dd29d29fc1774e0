//! Campaigns through the binary, as a user runs them: a spec planned into a manifest, its two
//! shards run (one killed mid-way with SIGKILL and rerun), the results aggregated, and a
//! second run of the same manifest giving the same bits per trial.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Direct and glove trials with a light ball and one too heavy for the grip, two places each.
const SPEC: &str = r#"
name = "mass"
seed = 5
places = 2
inputs = ["direct", "glove"]
[scene]
ball_mass = [0.1, 4.0]
"#;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glovetwin"))
}

fn ok(out: Output) -> String {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The results in `dir`, by id: (success, digest), and the number of result lines.
fn results(dir: &Path) -> (BTreeMap<String, (bool, String)>, usize) {
    let (mut by_id, mut lines) = (BTreeMap::new(), 0);
    for f in std::fs::read_dir(dir).unwrap() {
        let text = std::fs::read_to_string(f.unwrap().path()).unwrap();
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let Ok(r) = serde_json::from_str::<serde_json::Value>(line) else {
                continue;
            };
            lines += 1;
            let id = r["id"].as_str().unwrap().to_string();
            by_id.insert(
                id,
                (
                    r["success"].as_bool().unwrap(),
                    r["digest"].as_str().unwrap().to_string(),
                ),
            );
        }
    }
    (by_id, lines)
}

#[test]
fn a_campaign_plans_runs_in_shards_survives_a_kill_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let manifest = common::campaign::plan(d, SPEC);
    assert_eq!(
        std::fs::read_to_string(&manifest).unwrap().lines().count(),
        8
    );
    // An existing manifest is not replaced without --force.
    let again = bin()
        .args(["campaign", "plan"])
        .arg(d.join("spec.toml"))
        .arg("--out")
        .arg(&manifest)
        .output()
        .unwrap();
    assert!(!again.status.success());

    // Shard 0 of 2, one trial at a time, killed once its first result is written.
    let out = d.join("results");
    let mut run0 = bin()
        .args([
            "campaign", "run", "--shard", "0/2", "--jobs", "1", "--quiet", "--out",
        ])
        .arg(&out)
        .arg(&manifest)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let file0 = out.join("results-0-of-2.jsonl");
    let start = Instant::now();
    while std::fs::read_to_string(&file0).map_or(0, |t| t.lines().count()) < 1 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no result written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    run0.kill().unwrap();
    run0.wait().unwrap();
    let before = std::fs::read_to_string(&file0).unwrap();
    let kept: Vec<&str> = before.lines().filter(|l| l.ends_with('}')).collect();
    assert!(
        !kept.is_empty() && kept.len() < 4,
        "{} results before the kill",
        kept.len()
    );
    // The rerun skips what was written and finishes the shard.
    let summary: serde_json::Value = serde_json::from_str(&ok(bin()
        .args([
            "campaign", "run", "--shard", "0/2", "--json", "--quiet", "--out",
        ])
        .arg(&out)
        .arg(&manifest)
        .output()
        .unwrap()))
    .unwrap();
    assert_eq!(summary["in_shard"], 4);
    assert_eq!(
        summary["already_done"].as_u64().unwrap() as usize,
        kept.len()
    );
    assert_eq!(summary["ran"].as_u64().unwrap() as usize, 4 - kept.len());
    let after = std::fs::read_to_string(&file0).unwrap();
    for line in &kept {
        assert!(
            after.contains(line),
            "a result written before the kill was lost"
        );
    }
    // Shard 1 takes its index from the environment, as a Kubernetes Indexed Job gives it.
    ok(bin()
        .args(["campaign", "run", "--shards", "2", "--quiet", "--out"])
        .arg(&out)
        .arg(&manifest)
        .env("JOB_COMPLETION_INDEX", "1")
        .output()
        .unwrap());
    let (first, lines) = results(&out);
    assert_eq!((first.len(), lines), (8, 8), "every trial once");

    // The same manifest run again, whole, two at a time: the same bits per trial.
    let out2 = d.join("again");
    ok(bin()
        .args(["campaign", "run", "--quiet", "--out"])
        .arg(&out2)
        .arg(&manifest)
        .output()
        .unwrap());
    let (second, _) = results(&out2);
    assert_eq!(first, second, "a trial gave other bits on a second run");

    // The report: the light ball is grasped everywhere, the heavy one nowhere.
    let report: serde_json::Value = serde_json::from_str(&ok(bin()
        .args(["campaign", "report", "--json"])
        .arg(&out)
        .output()
        .unwrap()))
    .unwrap();
    assert_eq!(report["overall"]["trials"], 8);
    assert_eq!(report["overall"]["succeeded"], 4, "{report}");
    let mass = report["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "ball_mass")
        .unwrap_or_else(|| panic!("{report}"));
    assert_eq!(mass["values"][0]["rate"]["rate"], 1.0);
    assert_eq!(mass["values"][1]["rate"]["rate"], 0.0);
    assert_eq!(mass["holds_over"], serde_json::json!([0.1, 0.1]));
    let low = mass["values"][0]["rate"]["ci95"][0].as_f64().unwrap();
    assert!(
        (low - 0.510).abs() < 1e-3,
        "4 of 4 has a 95 % Wilson low of 0.510, not {low}"
    );

    // Against a baseline where one grasp had failed: that trial flips, nothing else.
    let base = d.join("baseline");
    std::fs::create_dir(&base).unwrap();
    let text = std::fs::read_to_string(&file0).unwrap();
    let flipped_id = text
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .find(|r| r["success"] == true)
        .map(|r| r["id"].as_str().unwrap().to_string())
        .unwrap();
    let crafted: String = text
        .lines()
        .map(|l| {
            if l.contains(&format!("\"id\":\"{flipped_id}\"")) {
                l.replace("\"success\":true", "\"success\":false")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(base.join("results.jsonl"), crafted).unwrap();
    let vs: serde_json::Value = serde_json::from_str(&ok(bin()
        .args(["campaign", "report", "--json", "--against"])
        .arg(&base)
        .arg(&out)
        .output()
        .unwrap()))
    .unwrap();
    assert_eq!(vs["flips"]["compared"], 4);
    assert_eq!(
        vs["flips"]["now_succeeding"],
        serde_json::json!([flipped_id])
    );
    assert_eq!(vs["flips"]["now_failing"], serde_json::json!([]));
}

#[test]
fn bad_campaign_input_gets_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let manifest = d.join("m.jsonl");
    std::fs::write(
        &manifest,
        "{\"id\":\"a\",\"robot\":\"assist6\",\"input\":\"direct\"}\nnot json\n",
    )
    .unwrap();
    let out = bin()
        .args(["campaign", "run", "--out"])
        .arg(d.join("r"))
        .arg(&manifest)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("m.jsonl:2"), "{err}");
    assert!(
        !d.join("r").exists(),
        "a refused manifest created its results directory"
    );
    for shard in ["2/2", "x"] {
        let out = bin()
            .args(["campaign", "run", "--shard", shard, "--out"])
            .arg(d.join("r"))
            .arg(&manifest)
            .output()
            .unwrap();
        assert!(!out.status.success());
    }
    let out = bin()
        .args(["campaign", "run", "--shards", "2", "--out"])
        .arg(d.join("r"))
        .arg(&manifest)
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("JOB_COMPLETION_INDEX"));
    std::fs::write(
        d.join("s.toml"),
        "name = \"x\"\n[scene]\nball_mass = [-1.0]\n",
    )
    .unwrap();
    let out = bin()
        .args(["campaign", "plan"])
        .arg(d.join("s.toml"))
        .arg("--out")
        .arg(d.join("p.jsonl"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("ball_mass"));
    assert!(!d.join("p.jsonl").exists());
}

/// A spec's robot may be a robot config that names its URDF (as `demo --config` takes one),
/// and a recorded session's trials carry the name of the robot it ran, so the report names it.
#[test]
fn a_robot_config_is_a_robot_and_recorded_trials_name_theirs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The config lives outside the robot's folder, naming its URDF by path, as a user's
    // config for someone else's package would.
    let config = std::fs::read_to_string(root.join("robots/assist6/assist6.toml"))
        .unwrap()
        .replacen(
            "urdf = \"assist6.urdf\"",
            &format!(
                "urdf = {:?}",
                root.join("robots/assist6/assist6.urdf")
                    .display()
                    .to_string()
            ),
            1,
        );
    assert!(config.contains("robots/assist6/assist6.urdf"));
    std::fs::write(d.join("my-arm.toml"), config).unwrap();
    let fixture = root.join("tests/fixtures/recordings/quick-grasp.mcap");
    let spec = format!(
        "name = \"foreign\"\nseed = 2\nplaces = 1\ninputs = [\"direct\"]\n\
         robots = [\"my-arm.toml\"]\nrecordings = [{:?}]\n",
        fixture.display().to_string()
    );
    let manifest = common::campaign::plan(d, &spec);
    let trials: Vec<serde_json::Value> = std::fs::read_to_string(&manifest)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(trials.len(), 2, "{trials:?}");
    let robots: Vec<&str> = trials
        .iter()
        .map(|t| t["robot"].as_str().unwrap())
        .collect();
    assert!(robots[0].ends_with("my-arm.toml"), "{robots:?}");
    assert_eq!(robots[1], "assist6", "the recorded session's robot");
    let out = d.join("results");
    ok(bin()
        .args(["campaign", "run", "--quiet", "--out"])
        .arg(&out)
        .arg(&manifest)
        .output()
        .unwrap());
    let (results, _) = results(&out);
    assert_eq!(results.len(), 2);
    assert!(results.values().all(|(success, _)| *success), "{results:?}");
    let report = ok(bin()
        .args(["campaign", "report"])
        .arg(&out)
        .output()
        .unwrap());
    assert!(
        !report.contains("| |"),
        "a trial without its robot:\n{report}"
    );
    assert!(report.contains("assist6"), "{report}");
}
