#!/usr/bin/env bash
# Regenerate everything under assets/robots/ and the Pinocchio/coal fixtures in
# tests/fixtures/, then run the checks. Deterministic: same inputs, same files.
#
#   scripts/regenerate_robot_assets.sh
#
# Needs ../shared/data/robots/example-robot-data (checks, Panda/UR5 fixtures) and
# the peers venv (created by scripts/setup_peers_venv.sh if missing).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY="$(scripts/setup_peers_venv.sh)"
"$PY" scripts/make_robot_assets.py            # URDFs + SRDFs (20000 samples each, ~20 s)
"$PY" scripts/check_robot_assets.py           # FK == DH == example-robot-data, enclosure, mesh comparison
"$PY" scripts/make_pinocchio_fixtures.py      # tests/fixtures/pinocchio_*.json
"$PY" scripts/make_collision_fixtures.py      # tests/fixtures/coal_self_collision_*.json
git status --short assets/robots tests/fixtures
