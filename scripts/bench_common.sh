# Shared by the bench_*.sh runners (sourced, not run): the machine record and the
# logged, timed step. Needs ROOT (the repository) and PY (the peers' python) set.

# write_environment FILE PIP_PATTERN: when, where, which toolchain and commit, and
# the peer packages whose names match the extended regex PIP_PATTERN.
write_environment() {
  local file="$1" pattern="$2"
  {
    date -u +"%Y-%m-%dT%H:%M:%SZ"
    uname -srm
    nproc
    grep -m1 'model name' /proc/cpuinfo || true
    rustc --version
    git -C "$ROOT" rev-parse --short HEAD
    "$PY" --version
    "$PY" -m pip list 2>/dev/null | grep -Ei "^($pattern) " || true
  } > "$file"
}

# step NAME LOGFILE CMD...: run, log, say how long and the load; a failure sets
# FAILED=1 and the runner goes on.
step() {
  local name="$1" log="$2"; shift 2
  local t0=$SECONDS
  echo "== $name  ->  ${log#"$ROOT"/}   (load $(cut -d' ' -f1-3 /proc/loadavg))"
  if "$@" > "$log" 2>&1; then
    echo "   ok ($((SECONDS - t0)) s)"
  else
    echo "   FAILED ($((SECONDS - t0)) s), see ${log#"$ROOT"/}" >&2
    FAILED=1
  fi
}
