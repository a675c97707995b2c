#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (and, once the wheel
# exists, the Python tests on the installed wheel). CI runs exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."
# A clean clone gains nothing from incremental caches (2+ GiB of disk); set
# CARGO_INCREMENTAL=1 to keep them on a working copy.
export CARGO_INCREMENTAL=${CARGO_INCREMENTAL:-0}

# Toolchain components: present on this machine's image; add them only if missing.
for c in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$c" || rustup component add "$c"
done

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace
if [ -f py/pyproject.toml ]; then
  echo "== python wheel + pytest"
  bash scripts/test_python.sh
fi
# The Ray example (issue 7): the study as independent tasks on a local 2-worker
# cluster gives the same rows as one process. Uses the test-profile CLI built above.
echo "== ray study example"
TARGET_DIR=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
[ -x "$TARGET_DIR/debug/goalgrasp" ] || cargo build --profile test -p goalgrasp-app --bin goalgrasp
RAY_VENV="$TARGET_DIR/ray-venv"
[ -x "$RAY_VENV/bin/python" ] || python3 -m venv "$RAY_VENV"
"$RAY_VENV/bin/python" -m pip install --quiet --upgrade pip
"$RAY_VENV/bin/python" -m pip install --quiet "ray==2.60.0" pytest
GOALGRASP_BIN="$TARGET_DIR/debug/goalgrasp" "$RAY_VENV/bin/python" -m pytest -p no:cacheprovider examples/test_ray_study.py
# Fuzzing smoke run (issue 8): the readers' libFuzzer targets for FUZZ_SECONDS (60) from
# the seed corpora, without a sanitizer; cargo-fuzz is installed if missing. FUZZ_SECONDS=0
# skips it. The 10-minute runs and the ASan run are in docs/robustness.md.
if [ "${FUZZ_SECONDS:-60}" != 0 ]; then
  echo "== fuzz smoke (${FUZZ_SECONDS:-60} s per target)"
  df -h . | tail -1
  command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz --version 0.13.2
  # urdf is left out: libFuzzer aborts on any panic, even one caught, and RustyXML under
  # urdf-rs panics on unbound namespace prefixes (caught in kinematics::urdf, an error for
  # users; crates/kinematics/tests/bad_input.rs). Run it with `scripts/fuzz.sh 600 urdf`.
  FUZZ_SANITIZER=none FUZZ_SEED=${FUZZ_SEED:-1} bash scripts/fuzz.sh "${FUZZ_SECONDS:-60}" cloud_ply cloud_pcd cloud_npy cloud_mcap scene hand stdin scene_options
fi
