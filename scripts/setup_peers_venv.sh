#!/usr/bin/env bash
# Create/complete the peers venv (default .venv-peers at the repository root,
# git-ignored) with the pip lines of ../shared/peers/README.md.
#
#   scripts/setup_peers_venv.sh          # pin, numpy, example-robot-data, pytracik
#   scripts/setup_peers_venv.sh --ompl   # also ompl
#   VENV=/path scripts/setup_peers_venv.sh
#
# Packages already importable are not reinstalled. Prints the venv's python path last.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${VENV:-$ROOT/.venv-peers}"
WANT_OMPL=0
for a in "$@"; do
  case "$a" in
    --ompl) WANT_OMPL=1 ;;
    *) echo "error: unknown argument $a" >&2; exit 2 ;;
  esac
done
PY="$VENV/bin/python"
if [ ! -x "$PY" ]; then
  echo "== creating $VENV" >&2
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --upgrade pip >&2
fi
have() { "$PY" -c "import $1" >/dev/null 2>&1; }
have pinocchio || "$VENV/bin/pip" install pin >&2
have numpy || "$VENV/bin/pip" install numpy >&2
# example-robot-data ships no Python module: look for its URDFs
"$PY" - <<'PY' || "$VENV/bin/pip" install example-robot-data >&2
import os, sys, sysconfig
p = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots")
sys.exit(0 if os.path.isdir(p) else 1)
PY
have pytracik || "$VENV/bin/pip" install pytracik >&2
if [ "$WANT_OMPL" = 1 ]; then have ompl || "$VENV/bin/pip" install ompl >&2; fi
echo "$PY"
