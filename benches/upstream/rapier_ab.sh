#!/usr/bin/env bash
# What a change to rapier's multibody would buy glovetwin, measured on this machine: rapier3d
# 0.36.1 with benches/upstream/rapier3d-0.36.1-multibody.patch against rapier as published.
#
#   benches/upstream/rapier_ab.sh [ROUNDS]      default 5; the patched build takes ~6 minutes
#
# Both builds' step bench (`cargo bench --bench step -- assist6`) run alternately, round by
# round, with MuJoCo's step of the same robot and scene (benches/mujoco_step.py) between them
# when Python's mujoco imports: one machine drifts by up to 1.5x within minutes here, so only
# interleaved figures compare. Then a 32-trial campaign (16 ball places, glove and direct) is
# run by both builds and compared with `campaign report --against`: the patch changes rounding
# (the sums run in another order), so bits differ, but no outcome may flip.
#
# The patched build runs in a copy of the repository's files (tracked, and untracked ones not
# ignored): the patch is given to cargo with --config, which rewrites that copy's Cargo.lock, so
# the repository's own lock stays untouched.
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-5}
version=0.36.1
patch_file=benches/upstream/rapier3d-$version-multibody.patch

fail() {
  echo "rapier_ab.sh: $*" >&2
  exit 1
}

src=$(ls -d "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/rapier3d-$version 2>/dev/null | head -1)
[ -n "$src" ] || fail "rapier3d $version is not in cargo's registry cache; run 'cargo build' first"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$src" "$work/rapier3d"
patch -s -d "$work/rapier3d" -p1 <"$patch_file" || fail "$patch_file does not apply to rapier3d $version"
mkdir "$work/repo"
git ls-files -z --cached --others --exclude-standard |
  while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done |
  tar --null -T - -cf - | tar -xf - -C "$work/repo"
patched=(--config "patch.crates-io.rapier3d.path=\"$work/rapier3d\"")
upstream_target=${CARGO_TARGET_DIR:-$PWD/target}
patched_target=${RAPIER_AB_TARGET:-$work/target}  # set it to keep the patched build between runs

echo "building both (the patched one from scratch) ..." >&2
cargo build --release --quiet
cargo bench --bench step --no-run --quiet
(cd "$work/repo" && CARGO_TARGET_DIR=$patched_target cargo build --release --quiet "${patched[@]}")
(cd "$work/repo" && CARGO_TARGET_DIR=$patched_target cargo bench --bench step --no-run --quiet "${patched[@]}")

mujoco=0
python3 -c "import mujoco" 2>/dev/null && mujoco=1
[ "$mujoco" = 1 ] || echo "(Python's mujoco does not import: MuJoCo's step is left out; pip install mujoco)" >&2
for r in $(seq "$rounds"); do
  echo "round $r"
  cargo bench --quiet --bench step -- assist6 2>/dev/null | grep '^step' | sed 's/^/  rapier 0.36.1:  /'
  (cd "$work/repo" && CARGO_TARGET_DIR=$patched_target cargo bench --quiet --bench step "${patched[@]}" -- assist6 2>/dev/null) |
    grep '^step' | sed 's/^/  with patch:    /'
  if [ "$mujoco" = 1 ]; then
    python3 benches/mujoco_step.py | sed 's/^/  MuJoCo:        /'
  fi
done

cat >"$work/spec.toml" <<'SPEC'
name = "rapier-ab"
seed = 11
places = 16
inputs = ["glove", "direct"]
SPEC
"$upstream_target/release/glovetwin" campaign plan "$work/spec.toml" --out "$work/manifest.jsonl" >/dev/null
for side in upstream patched; do
  bin=$upstream_target/release/glovetwin
  [ "$side" = patched ] && bin=$patched_target/release/glovetwin
  start=$(date +%s%N)
  "$bin" campaign run "$work/manifest.jsonl" --out "$work/results-$side" --jobs 1 >/dev/null 2>&1 ||
    fail "the $side build's campaign failed"
  echo "campaign of 32 trials on one core, $side: $((($(date +%s%N) - start) / 1000000)) ms"
done
"$upstream_target/release/glovetwin" campaign report "$work/results-patched" --against "$work/results-upstream" |
  sed -n '/Against the baseline/,$p'
