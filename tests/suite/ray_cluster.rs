//! A campaign beyond one process tree, on a real Ray cluster: a head node and a worker node
//! started with `ray start` on this machine (Python's `ray`, which `scripts/test` installs),
//! `scripts/ray_campaign.py` running the manifest's shards as Ray tasks on both. The worker
//! node is killed (SIGKILL, every process of it) while a shard runs there and after that shard
//! has written results: Ray reruns the shard on the head, the rerun skips what the dead node
//! wrote, and at the end every trial has exactly one result.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SHARDS: usize = 4;
const TRIALS: usize = 80;

/// `python3 -m ray.scripts.scripts ARGS` with the cluster's token: the `ray` command, without
/// depending on where pip put its script.
fn ray(token: &str) -> Command {
    let mut c = Command::new("python3");
    c.args(["-m", "ray.scripts.scripts"])
        .env("RAY_AUTH_TOKEN", token)
        .env("RAY_USAGE_STATS_ENABLED", "0");
    c
}

/// Stops the cluster however the test ends.
struct Cluster {
    token: String,
    worker: Child,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self.worker.kill();
        let _ = self.worker.wait();
        let _ = ray(&self.token).args(["stop", "--force"]).output();
    }
}

/// Every process descended from `pid` (from /proc).
fn descendants(pid: u32) -> BTreeSet<u32> {
    let mut parent_of = BTreeMap::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid …: the command may hold spaces, so split after its ')'.
        let Some(after) = stat.rfind(')').map(|i| &stat[i + 1..]) else {
            continue;
        };
        if let Some(ppid) = after
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse::<u32>().ok())
        {
            parent_of.insert(p, ppid);
        }
    }
    let mut out = BTreeSet::new();
    let mut frontier = vec![pid];
    while let Some(p) = frontier.pop() {
        for (&child, &parent) in &parent_of {
            if parent == p && out.insert(child) {
                frontier.push(child);
            }
        }
    }
    out
}

/// The attempts the driver's tasks logged: (shard, node, pid), in order.
fn attempts(out: &Path) -> Vec<(usize, String, u32)> {
    std::fs::read_to_string(out.join("attempts.log"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            Some((
                f.next()?.parse().ok()?,
                f.next()?.to_string(),
                f.next()?.parse().ok()?,
            ))
        })
        .collect()
}

/// Result lines per shard file: the ids of the lines that parse, and how many do not.
fn results(out: &Path) -> (Vec<String>, usize) {
    let (mut ids, mut bad) = (Vec::new(), 0);
    for f in std::fs::read_dir(out).unwrap().flatten() {
        if f.path().extension().is_none_or(|x| x != "jsonl") {
            continue;
        }
        for line in std::fs::read_to_string(f.path()).unwrap().lines() {
            match serde_json::from_str::<serde_json::Value>(line) {
                Ok(r) => ids.push(r["id"].as_str().unwrap().to_string()),
                Err(_) if line.trim().is_empty() => {}
                Err(_) => bad += 1,
            }
        }
    }
    (ids, bad)
}

fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_ray_cluster_runs_the_shards_and_a_killed_worker_loses_nothing() {
    let have_ray = Command::new("python3").args(["-c", "import ray"]).output();
    assert!(
        have_ray.is_ok_and(|o| o.status.success()),
        "Python's ray is missing: scripts/test installs it (python3 -m pip install 'ray==2.61.0')"
    );
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let manifest = common::campaign::plan(d, &common::campaign::direct_spec("ray", 2, TRIALS));

    // The cluster: a head (one CPU) and a worker node (one CPU), on a free port, token auth.
    let token = format!(
        "{:032x}{:032x}",
        rand::random::<u128>(),
        rand::random::<u128>()
    );
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let address = format!("127.0.0.1:{port}");
    let temp = d.join("ray");
    let head = ray(&token)
        .args([
            "start",
            "--head",
            "--port",
            &port.to_string(),
            "--num-cpus",
            "1",
        ])
        .args(["--include-dashboard", "false", "--disable-usage-stats"])
        .args(["--object-store-memory", "100000000", "--temp-dir"])
        .arg(&temp)
        .output()
        .unwrap();
    let worker = ray(&token)
        .args(["start", "--address", &address, "--num-cpus", "1"])
        .args(["--object-store-memory", "100000000", "--block"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let cluster = Cluster {
        token: token.clone(),
        worker,
    };
    assert!(
        head.status.success(),
        "ray start --head: {}",
        String::from_utf8_lossy(&head.stderr)
    );
    wait_for("the worker node", Duration::from_secs(60), || {
        let s = ray(&token)
            .args(["status", "--address", &address])
            .output()
            .unwrap();
        String::from_utf8_lossy(&s.stdout).matches(" node_").count() >= 2
    });

    let out = d.join("results");
    let summary = d.join("summary.json");
    let mut driver = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/ray_campaign.py"))
        .arg(&manifest)
        .args([
            "--out",
            out.to_str().unwrap(),
            "--shards",
            &SHARDS.to_string(),
        ])
        .args([
            "--address",
            &address,
            "--binary",
            env!("CARGO_BIN_EXE_glovetwin"),
        ])
        .arg("--summary")
        .arg(&summary)
        .env("RAY_AUTH_TOKEN", &token)
        .env("RAY_USAGE_STATS_ENABLED", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

    // Which shard runs on the worker node: the one whose task's process is one of its own.
    let worker_pid = cluster.worker.id();
    let mut on_worker = None;
    wait_for(
        "a shard on the worker node",
        Duration::from_secs(120),
        || {
            let tree = descendants(worker_pid);
            on_worker = attempts(&out).into_iter().find(|a| tree.contains(&a.2));
            on_worker.is_some()
        },
    );
    let (shard, dead_node, _) = on_worker.unwrap();
    let file = out.join(format!("results-{shard}-of-{SHARDS}.jsonl"));
    wait_for(
        "the worker's first result",
        Duration::from_secs(120),
        || std::fs::read_to_string(&file).is_ok_and(|t| t.lines().count() >= 1),
    );
    // The node dies: every process of it at once, as when its machine goes.
    let tree = descendants(worker_pid);
    for pid in tree.iter().chain([&worker_pid]) {
        let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
    }
    let written: Vec<String> = std::fs::read_to_string(&file)
        .unwrap()
        .lines()
        .filter(|l| serde_json::from_str::<serde_json::Value>(l).is_ok())
        .map(str::to_string)
        .collect();
    assert!(
        !written.is_empty() && written.len() < TRIALS / SHARDS,
        "{} of the shard's results were written before the kill",
        written.len()
    );

    let status = wait_with_timeout(&mut driver, Duration::from_secs(300));
    let mut log = String::new();
    use std::io::Read;
    let _ = driver.stdout.take().unwrap().read_to_string(&mut log);
    let mut err = String::new();
    let _ = driver.stderr.take().unwrap().read_to_string(&mut err);
    eprintln!("driver:\n{log}");
    assert!(status.success(), "the driver failed:\n{log}\n{err}");

    // Every trial exactly once; what the dead node wrote is still there.
    let (ids, bad) = results(&out);
    let unique: BTreeSet<&String> = ids.iter().collect();
    assert_eq!(unique.len(), TRIALS, "trials with a result");
    assert_eq!(ids.len(), TRIALS, "a trial counted twice");
    assert!(
        bad <= 1,
        "{bad} unreadable lines (at most the one the kill cut)"
    );
    let after = std::fs::read_to_string(&file).unwrap();
    for line in &written {
        assert!(
            after.contains(line.as_str()),
            "a result the dead node wrote was lost"
        );
    }
    // The shard was rerun elsewhere, and that rerun skipped what the dead node had done.
    let tries: Vec<(usize, String, u32)> = attempts(&out)
        .into_iter()
        .filter(|a| a.0 == shard)
        .collect();
    assert!(
        tries.len() >= 2,
        "shard {shard} was tried {} times",
        tries.len()
    );
    assert!(
        tries.last().unwrap().1 != dead_node,
        "the rerun was on the dead node"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let rerun = s["finished"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["shard"] == shard)
        .unwrap();
    assert!(
        rerun["summary"]["already_done"].as_u64().unwrap() as usize >= written.len(),
        "{rerun}"
    );
    assert_ne!(rerun["node"], dead_node);
    // And the campaign's report counts each trial once.
    let report = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["campaign", "report", "--json"])
        .arg(&out)
        .output()
        .unwrap();
    let r: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    assert_eq!(r["overall"]["trials"], TRIALS);
    drop(cluster);
}

fn wait_with_timeout(child: &mut Child, timeout: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("the driver did not finish in {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
