//! What the campaign tests share: a spec planned into a manifest by the binary.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Writes `spec` (TOML) into `dir` and plans it with `glovetwin campaign plan`; returns the
/// manifest, `dir/manifest.jsonl`.
pub fn plan(dir: &Path, spec: &str) -> PathBuf {
    std::fs::write(dir.join("spec.toml"), spec).unwrap();
    let manifest = dir.join("manifest.jsonl");
    let o = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["campaign", "plan"])
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(&manifest)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    manifest
}

/// A spec of `places` direct trials (ball places drawn with `seed`) named `name`.
pub fn direct_spec(name: &str, seed: u64, places: usize) -> String {
    format!("name = \"{name}\"\nseed = {seed}\nplaces = {places}\ninputs = [\"direct\"]\n")
}
