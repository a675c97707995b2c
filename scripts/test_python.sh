#!/usr/bin/env bash
# Builds the goalgrasp wheel, installs it into a fresh virtual environment and
# tests the installed wheel: pytest (py/tests), mypy.stubtest on the stubs and
# mypy --strict on the tests (which type-check against the installed stubs).
# Called by scripts/test.sh; needs python3 (with venv) and network access to PyPI.
#
# Environment:
#   PYTHON         interpreter to build for (default: python3)
#   WHEEL_PROFILE  cargo profile of the wheel (default: release)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
PYTHON=${PYTHON:-python3}
PROFILE=${WHEEL_PROFILE:-release}
TARGET_DIR=$(cargo metadata --format-version 1 --no-deps | "$PYTHON" -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
VENV="$TARGET_DIR/py-venv"
WHEELS="$TARGET_DIR/wheels"

echo "== venv $VENV"
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
VPY="$VENV/bin/python"
"$VPY" -m pip install --quiet --upgrade pip
# mcap + mcap-ros2-support: the ROS 2 reader the MCAP test reads our file back with;
# mujoco: the physics replay (goalgrasp.sim, the wheel's `sim` extra), pinned.
"$VPY" -m pip install --quiet "maturin>=1.9.4,<2" numpy pytest mypy "mcap==1.6.0" "mcap-ros2-support==0.6.0" "mujoco==4.2.0"

echo "== maturin build ($PROFILE)"
rm -f "$WHEELS"/goalgrasp-*.whl
start=$(date +%s)
if [ "$PROFILE" = release ]; then
  "$VENV/bin/maturin" build --release -m py/Cargo.toml -o "$WHEELS" -i "$VPY"
else
  "$VENV/bin/maturin" build --profile "$PROFILE" -m py/Cargo.toml -o "$WHEELS" -i "$VPY"
fi
echo "wheel built in $(( $(date +%s) - start )) s"
shopt -s nullglob
wheels=("$WHEELS"/goalgrasp-*.whl)
if [ "${#wheels[@]}" -ne 1 ]; then
  echo "error: expected one wheel in $WHEELS, found ${#wheels[@]}" >&2
  exit 1
fi
"$VPY" -m pip install --quiet --force-reinstall --no-deps "${wheels[0]}"

# Test from outside the source tree so that `import goalgrasp` is the installed wheel.
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
"$VPY" - <<'PY'
import pathlib, goalgrasp
p = pathlib.Path(goalgrasp.__file__).resolve()
assert "site-packages" in p.parts, f"goalgrasp imported from {p}, not from the installed wheel"
print(f"goalgrasp {goalgrasp.__version__} from {p.parent}")
PY

# The MCAP test runs the CLI (the test-profile binary `cargo test` builds).
export GOALGRASP_BIN="${GOALGRASP_BIN:-$TARGET_DIR/debug/goalgrasp}"
[ -x "$GOALGRASP_BIN" ] || (cd "$ROOT" && cargo build --profile test -p goalgrasp-app --bin goalgrasp)

echo "== pytest"
status=0
"$VPY" -m pytest -c "$ROOT/py/pyproject.toml" --rootdir "$ROOT/py" -p no:cacheprovider "$ROOT/py/tests" || status=$?
if [ "$status" -eq 5 ]; then
  echo "error: pytest collected no tests" >&2
  exit 1
elif [ "$status" -ne 0 ]; then
  exit "$status"
fi

# `goalgrasp sim` runs the replay in Python: its test needs the wheel installed, so it
# runs here with this venv's interpreter (under `cargo test` alone it skips).
echo "== goalgrasp sim (the CLI) on the installed wheel"
(cd "$ROOT" && GOALGRASP_PYTHON="$VPY" cargo test -p goalgrasp-app --test sim_cli)

echo "== stubtest"
"$VPY" -m mypy.stubtest goalgrasp --mypy-config-file "$ROOT/py/stubtest.ini"
echo "== mypy --strict on the tests (the installed stubs in use)"
"$VPY" -m mypy --config-file "$ROOT/py/stubtest.ini" "$ROOT/py/tests"
echo "python: all passed"
