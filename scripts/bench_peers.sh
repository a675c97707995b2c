#!/usr/bin/env bash
# Run the peer baselines (Pinocchio FK/Jacobian, TRAC-IK, optionally OMPL) from
# ../shared/peers and keep their output under target/peers/.
#
#   scripts/bench_peers.sh            # pinocchio + tracik (+ ompl if installed)
#   scripts/bench_peers.sh --ompl     # also install ompl into the venv if missing
#   VENV=/path/to/venv scripts/bench_peers.sh
#
# Creates the venv (.venv-peers at the repository root) with the pip lines of
# ../shared/peers/README.md when it is missing (scripts/setup_peers_venv.sh). Timings vary by ~40% from run
# to run on the shared 2-core machine; compare ranges, not single numbers.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PEERS="${PEERS:-$ROOT/../shared/peers}"
VENV="${VENV:-$ROOT/.venv-peers}"
OUT="$ROOT/target/peers"
WANT_OMPL=0
for a in "$@"; do
  case "$a" in
    --ompl) WANT_OMPL=1 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "error: unknown argument $a" >&2; exit 2 ;;
  esac
done

if [ "$WANT_OMPL" = 1 ]; then
  PY="$(VENV="$VENV" "$ROOT/scripts/setup_peers_venv.sh" --ompl)"
else
  PY="$(VENV="$VENV" "$ROOT/scripts/setup_peers_venv.sh")"
fi
have() { "$PY" -c "import $1" >/dev/null 2>&1; }

mkdir -p "$OUT"
{
  date -u +"%Y-%m-%dT%H:%M:%SZ"
  uname -srm
  "$PY" --version
  "$PY" -m pip list 2>/dev/null | grep -Ei '^(pin|libpinocchio|coal|eigenpy|numpy|example-robot-data|pytracik|ompl) '
} > "$OUT/environment.txt"

run() {
  local name="$1"
  echo "== $name  ->  target/peers/$name.txt"
  local t0=$SECONDS
  if (cd "$PEERS" && "$PY" "$name.py") > "$OUT/$name.txt" 2>&1; then
    echo "   ok ($((SECONDS - t0)) s)"
  else
    echo "   FAILED ($((SECONDS - t0)) s), see target/peers/$name.txt" >&2
    FAILED=1
  fi
}
FAILED=0
run bench_pinocchio
run bench_tracik
if have ompl; then run bench_ompl; else echo "== bench_ompl skipped (ompl not installed; use --ompl)"; fi
cat "$OUT/environment.txt"
exit "$FAILED"
