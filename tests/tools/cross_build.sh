#!/usr/bin/env bash
# Does a campaign trial give the same bits from two differently built binaries? Builds
# glovetwin twice — release for the generic x86-64 target, and release with
# `-C target-cpu=native` (this CPU's AVX2/FMA instructions allowed) — runs the same manifest
# with both, and compares every trial's digest (final joints, ball, grasp event times, bit for
# bit) with `campaign report --against`. Exit 0 when no trial differs.
#
#   tests/tools/cross_build.sh [WORKDIR]     (two full builds: about 10 minutes on 2 cores)
#
# Measured on this machine: as shipped (rapier3d's enhanced-determinism on) all 108 trials give
# the same bits from both builds; before it was on, none did (the same outcomes: glam's and
# wide's SIMD paths follow the build's CPU features). EXTRA_FEATURES adds features to both
# builds.
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/glovetwin-cross-build}
mkdir -p "$work"
features=()
if [ -n "${EXTRA_FEATURES:-}" ]; then
  features=(--features "$EXTRA_FEATURES")
fi
CARGO_TARGET_DIR="$work/generic" cargo build --release --quiet "${features[@]}"
RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR="$work/native" cargo build --release --quiet "${features[@]}"
cat > "$work/spec.toml" <<'SPEC'
name = "cross-build"
seed = 21
places = 6
inputs = ["direct", "glove"]
[scene]
ball_mass = [0.05, 0.8]
[glove]
noise_seeds = 2
latency = [0.0, 0.03]
sample_loss = [0.0, 0.1]
SPEC
generic="$work/generic/release/glovetwin"
native="$work/native/release/glovetwin"
rm -rf "$work/results-generic" "$work/results-native"
"$generic" campaign plan "$work/spec.toml" --out "$work/manifest.jsonl" --force
"$generic" campaign run "$work/manifest.jsonl" --out "$work/results-generic" --quiet
"$native" campaign run "$work/manifest.jsonl" --out "$work/results-native" --quiet
"$generic" campaign report "$work/results-native" --against "$work/results-generic" --json \
  > "$work/report.json"
python3 - "$work/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
f = r["flips"]
n = r["overall"]["trials"]
print(f"{f['compared']} of {n} trials compared: {len(f['now_failing'])} now failing, "
      f"{len(f['now_succeeding'])} now succeeding, {f['other_bits']} with other bits")
sys.exit(0 if f["compared"] == n and not f["now_failing"] and not f["now_succeeding"]
         and f["other_bits"] == 0 else 1)
PY
