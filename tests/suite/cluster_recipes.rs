//! The cluster recipes in `assets/cluster/` do what they say: the Slurm job array script passes
//! `bash -n` and, run as each array task would be (SLURM_ARRAY_TASK_ID 0 … N−1), finishes the
//! manifest with every trial once; the Kubernetes Indexed Job parses as YAML (PyYAML, an
//! independent parser) into a batch/v1 Indexed Job whose `--shards` equals its completions,
//! and its container command, run once per completion index, does the same.

use crate::common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn recipe(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/cluster")
        .join(name)
}

/// A manifest of `n` direct trials in `dir`.
fn manifest(dir: &Path, n: usize) -> PathBuf {
    common::campaign::plan(dir, &common::campaign::direct_spec("recipe", 9, n))
}

/// The ids with a result in `dir`, and how many result lines there are.
fn finished(dir: &Path) -> (BTreeSet<String>, usize) {
    let (mut ids, mut lines) = (BTreeSet::new(), 0);
    for f in std::fs::read_dir(dir).unwrap().flatten() {
        for line in std::fs::read_to_string(f.path()).unwrap().lines() {
            let r: serde_json::Value = serde_json::from_str(line).unwrap();
            ids.insert(r["id"].as_str().unwrap().to_string());
            lines += 1;
        }
    }
    (ids, lines)
}

#[test]
fn the_slurm_array_script_runs_every_shard_once() {
    let script = recipe("slurm-campaign.sbatch");
    let text = std::fs::read_to_string(&script).unwrap();
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        syntax.status.success(),
        "{}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    let last: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array=0-"))
        .expect("an #SBATCH --array=0-N line")
        .trim()
        .parse()
        .unwrap();
    let shards: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("SHARDS="))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(shards, last + 1, "--shards must equal the array's size");
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), shards + 3);
    let results = dir.path().join("results");
    for task in 0..shards {
        let o = Command::new("bash")
            .arg(&script)
            .env("GLOVETWIN", env!("CARGO_BIN_EXE_glovetwin"))
            .env("MANIFEST", &m)
            .env("RESULTS", &results)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "task {task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (ids, lines) = finished(&results);
    assert_eq!((ids.len(), lines), (shards + 3, shards + 3));
}

#[test]
fn the_kubernetes_indexed_job_parses_and_its_pods_run_every_shard_once() {
    let job = recipe("k8s-campaign-job.yaml");
    let parsed = Command::new("python3")
        .args([
            "-c",
            "import json, sys\ntry:\n    import yaml\nexcept ImportError:\n    sys.exit('PyYAML is missing: it comes with ray, which scripts/test installs')\nprint(json.dumps(yaml.safe_load(open(sys.argv[1]))))",
        ])
        .arg(&job)
        .output()
        .unwrap();
    assert!(
        parsed.status.success(),
        "{}",
        String::from_utf8_lossy(&parsed.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&parsed.stdout).unwrap();
    assert_eq!(j["apiVersion"], "batch/v1");
    assert_eq!(j["kind"], "Job");
    let spec = &j["spec"];
    assert_eq!(spec["completionMode"], "Indexed");
    assert_eq!(spec["template"]["spec"]["restartPolicy"], "Never");
    let completions = spec["completions"].as_u64().unwrap() as usize;
    let container = &spec["template"]["spec"]["containers"][0];
    let command: Vec<String> = container["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            v.as_str()
                .expect("command arguments are strings")
                .to_string()
        })
        .collect();
    let shards_at = command.iter().position(|a| a == "--shards").unwrap();
    assert_eq!(
        command[shards_at + 1].parse::<usize>().unwrap(),
        completions
    );
    let mount = container["volumeMounts"][0]["mountPath"].as_str().unwrap();
    assert_eq!(command[0], "glovetwin");
    // The pods, here: the volume is a directory, the image's binary this build's.
    let dir = tempfile::tempdir().unwrap();
    manifest(dir.path(), completions + 2);
    let local = |a: &String| a.replace(mount, dir.path().to_str().unwrap());
    for index in 0..completions {
        let o = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
            .args(command[1..].iter().map(local))
            .env("JOB_COMPLETION_INDEX", index.to_string())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "index {index}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let out = command.iter().position(|a| a == "--out").unwrap();
    let (ids, lines) = finished(Path::new(&local(&command[out + 1])));
    assert_eq!((ids.len(), lines), (completions + 2, completions + 2));
}
