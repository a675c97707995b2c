#!/usr/bin/env bash
# Kinematics against its peers, in one run: the Pinocchio (Python and C++) and
# TRAC-IK peer scripts of ../shared/peers, then our criterion FK bench and the
# ik_stats example, back to back, RUNS times; then a table of ratios.
#
#   scripts/bench_kinematics.sh                # 2 runs (peers then ours, twice)
#   scripts/bench_kinematics.sh --runs 1
#   scripts/bench_kinematics.sh --ik-bench     # also the criterion IK bench
#   scripts/bench_kinematics.sh --ours-only    # skip the peer scripts
#   scripts/bench_kinematics.sh --summary-only --runs 2   # only rebuild summary.md from run1..run2
#   VENV=/path/to/venv PEERS=/path/to/peers OUT=/tmp/x scripts/bench_kinematics.sh
#
# Our parts are built once up front (cargo build --release --example ik_stats,
# cargo bench --no-run) and the binaries run directly in every run, which is
# what `cargo bench -p goalgrasp-kinematics --bench fk -- --noplot` and
# `cargo run --release -p goalgrasp-kinematics --example ik_stats` execute.
#
# Output: target/bench/kinematics/run<k>/ (raw logs, criterion estimates,
# ik_stats JSON), target/bench/kinematics/summary.md (table, spread over runs).
# Targets: our FK+Jacobian / Pinocchio C++ FK+frame placement+Jacobian <= 1.0;
# TRAC-IK median / our IK median >= 15. Needs the peers venv (scripts/setup_peers_venv.sh)
# plus cmeel-eigen and cmeel-urdfdom-headers (installed here when missing).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PEERS="${PEERS:-$ROOT/../shared/peers}"
VENV="${VENV:-$ROOT/.venv-peers}"
OUT="${OUT:-$ROOT/target/bench/kinematics}"
RUNS=2
IK_BENCH=0
PEER_RUNS=1
SUMMARY_ONLY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) RUNS="$2"; shift ;;
    --ik-bench) IK_BENCH=1 ;;
    --ours-only) PEER_RUNS=0 ;;
    --summary-only) SUMMARY_ONLY=1 ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
    *) echo "error: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
case "$RUNS" in ''|*[!0-9]*|0) echo "error: --runs wants a positive integer" >&2; exit 2 ;; esac

PY="$(VENV="$VENV" "$ROOT/scripts/setup_peers_venv.sh")"
# shellcheck source=scripts/bench_common.sh
. "$ROOT/scripts/bench_common.sh"
FAILED=0
if [ "$SUMMARY_ONLY" = 0 ]; then
"$PY" - <<'PY' || "$VENV/bin/pip" install cmeel-eigen cmeel-urdfdom-headers >&2
import os, sys, sysconfig
inc = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix", "include")
sys.exit(0 if all(os.path.isdir(os.path.join(inc, d)) for d in ("eigen3", "urdfdom_headers")) else 1)
PY

mkdir -p "$OUT"
write_environment "$OUT/environment.txt" 'pin|libpinocchio|eigenpy|numpy|example-robot-data|pytracik|cmeel-eigen|cmeel-urdfdom-headers'

peer() { (cd "$PEERS" && "$PY" "$1.py"); }

# Build once, then run the same binaries in every run: no compile (and no wait
# for the shared target dir's lock) inside a timed part, and no rebuild from a
# colleague's edit between runs.
bench_exe() { # bench_exe NAME: build the criterion bench, print its executable
  cargo bench -p goalgrasp-kinematics --bench "$1" --no-run --message-format=json |
    "$PY" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == sys.argv[1] and m.get("executable"):
        print(m["executable"])' "$1" | tail -1
}
cargo build --release -p goalgrasp-kinematics --example ik_stats
IK_STATS="$ROOT/target/release/examples/ik_stats"
FK_EXE="$(bench_exe fk)"
[ -x "$FK_EXE" ] || { echo "error: no fk bench executable" >&2; exit 1; }
if [ "$IK_BENCH" = 1 ]; then
  IK_EXE="$(bench_exe ik)"
  [ -x "$IK_EXE" ] || { echo "error: no ik bench executable" >&2; exit 1; }
fi
export CRITERION_HOME="$ROOT/target/criterion"
crit() { (cd "$ROOT/crates/kinematics" && "$@"); } # cargo bench runs benches from the package dir

for k in $(seq 1 "$RUNS"); do
  RUN="$OUT/run$k"
  rm -rf "$RUN"
  mkdir -p "$RUN"
  echo "######## run $k of $RUNS"
  cut -d' ' -f1-3 /proc/loadavg > "$RUN/load_start.txt"
  if [ "$PEER_RUNS" = 1 ]; then
    step bench_pinocchio "$RUN/bench_pinocchio.txt" peer bench_pinocchio
    step bench_pinocchio_cpp "$RUN/bench_pinocchio_cpp.txt" peer bench_pinocchio_cpp
    step bench_tracik "$RUN/bench_tracik.txt" peer bench_tracik
  fi
  step "bench fk (cargo bench -p goalgrasp-kinematics --bench fk -- --noplot)" "$RUN/fk_bench.txt" \
    crit "$FK_EXE" --bench --noplot
  mkdir -p "$RUN/criterion"
  for d in "$ROOT"/target/criterion/panda/*/; do
    n="$(basename "$d")"
    [ -f "$d/new/estimates.json" ] && cp "$d/new/estimates.json" "$RUN/criterion/$n.json"
  done
  if [ "$IK_BENCH" = 1 ]; then
    step "bench ik (cargo bench -p goalgrasp-kinematics --bench ik -- --noplot)" "$RUN/ik_bench.txt" \
      crit "$IK_EXE" --bench --noplot
    for n in ik_mid_seed ik_into_mid_seed; do
      f="$ROOT/target/criterion/panda/$n/new/estimates.json"
      [ -f "$f" ] && cp "$f" "$RUN/criterion/$n.json"
    done
  fi
  step "ik_stats, mid-range init (cargo run --release -p goalgrasp-kinematics --example ik_stats)" \
    "$RUN/ik_stats_mid.txt" "$IK_STATS" --json "$RUN/ik_stats_mid.json"
  step "ik_stats, random init (... --example ik_stats -- --init random)" \
    "$RUN/ik_stats_random.txt" "$IK_STATS" --init random --json "$RUN/ik_stats_random.json"
  cut -d' ' -f1-3 /proc/loadavg > "$RUN/load_end.txt"
done
fi

"$PY" - "$OUT" "$RUNS" <<'PY'
import json, os, re, sys

out, runs = sys.argv[1], int(sys.argv[2])

def read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return None

def crit(run, name, stat="median"):
    t = read(os.path.join(run, "criterion", name + ".json"))
    return json.loads(t)[stat]["point_estimate"] if t else None

def cpp(run, label):
    """Medians (ns) of a row of bench_pinocchio_cpp.txt, one per build variant."""
    t = read(os.path.join(run, "bench_pinocchio_cpp.txt")) or ""
    return [float(m) for m in re.findall(re.escape(label) + r"\s+([\d.]+) ns", t)]

def pyrow(run, label):
    t = read(os.path.join(run, "bench_pinocchio.txt")) or ""
    m = re.search(re.escape(label) + r"\s+([\d.]+) us", t)
    return float(m.group(1)) * 1e3 if m else None

def tracik(run, label):
    t = read(os.path.join(run, "bench_tracik.txt")) or ""
    m = re.search(re.escape("TRAC-IK " + label) + r": success (\d+)/(\d+).*?\n\s+all calls : median ([\d.]+) ms, mean ([\d.]+) ms", t)
    if not m:
        return None
    return {"rate": int(m.group(1)) / int(m.group(2)), "median_us": float(m.group(3)) * 1e3, "mean_us": float(m.group(4)) * 1e3}

def ours_ik(run, init):
    t = read(os.path.join(run, f"ik_stats_{init}.json"))
    return json.loads(t) if t else None

def ratio(a, b):
    return a / b if a is not None and b else None

rows = []  # one dict per run
for k in range(1, runs + 1):
    run = os.path.join(out, f"run{k}")
    r = {"run": k, "load": (read(os.path.join(run, "load_start.txt")) or "?").strip()}
    r["fk"] = crit(run, "fk_unchecked")
    r["fkj"] = crit(run, "fk_jacobian_unchecked")
    r["fkj_checked"] = crit(run, "fk_jacobian_checked")
    r["fkjm"] = crit(run, "fk_jacobian_manipulability_unchecked")
    pin_fkj = cpp(run, "FK + updateFramePlacement + computeFrameJacobian")
    pin_cfj = cpp(run, "computeFrameJacobian (6x7, LOCAL_WORLD_ALIGNED)")
    pin_fk = cpp(run, "forwardKinematics + updateFramePlacement")
    pin_m = cpp(run, "computeFrameJacobian + sqrt(det(J J^T)) (Eigen 6x6 det)")
    # the faster of the two C++ builds (header-only, shipped .so): the harder bar for us
    r["pin_fkj"] = min(pin_fkj) if pin_fkj else None
    r["pin_fkj_all"] = pin_fkj
    r["pin_cfj"] = min(pin_cfj) if pin_cfj else None
    r["pin_fk"] = min(pin_fk) if pin_fk else None
    r["pin_m"] = min(pin_m) if pin_m else None
    r["pin_py_fkj"] = pyrow(run, "FK + updateFramePlacement + computeFrameJacobian")
    r["tk_mid"] = tracik(run, "Speed, seed=mid-range timeout=5 ms")
    r["tk_rand"] = tracik(run, "Speed, seed=random timeout=5 ms")
    r["ik_mid"] = ours_ik(run, "mid")
    r["ik_rand"] = ours_ik(run, "random")
    r["fk_ratio"] = ratio(r["fkj"], r["pin_fkj"])
    r["fk_ratio_cfj"] = ratio(r["fkj"], r["pin_cfj"])
    r["ik_ratio"] = ratio(r["tk_mid"] and r["tk_mid"]["median_us"], r["ik_mid"] and r["ik_mid"]["median_us"])
    r["ik_ratio_rand"] = ratio(r["tk_rand"] and r["tk_rand"]["median_us"], r["ik_rand"] and r["ik_rand"]["median_us"])
    r["ik_ratio_mean"] = ratio(r["tk_mid"] and r["tk_mid"]["mean_us"], r["ik_mid"] and r["ik_mid"]["mean_us"])
    rows.append(r)

def f(x, fmt="{:.0f}"):
    return "n/a" if x is None else fmt.format(x)

def spread(key, fmt="{:.0f}", get=None):
    vals = [get(r) if get else r[key] for r in rows]
    vals = [v for v in vals if v is not None]
    if not vals:
        return "n/a"
    lo, hi = min(vals), max(vals)
    s = fmt.format(lo) if len(vals) == 1 else f"{fmt.format(lo)} – {fmt.format(hi)}"
    if len(vals) > 1 and lo > 0:
        s += f" (spread {100 * (hi - lo) / lo:.0f}%)"
    return s

g = lambda *ks: (lambda r: None if r[ks[0]] is None else r[ks[0]][ks[1]])
lines = []
P = lines.append
P("# Kinematics benchmark: goalgrasp-kinematics vs Pinocchio and TRAC-IK")
P("")
P(f"Panda (example-robot-data `panda.urdf`), chain panda_link0 → panda_hand_tcp, 7 DOF. {runs} run(s), "
  "each: peer scripts, then our criterion FK bench and `ik_stats`, back to back. Shared 2-core machine: "
  "compare ranges. Load average at the start of each run: " + ", ".join(r["load"] for r in rows) + ".")
P("")
P("## Headline ratios (targets: FK+J ratio ≤ 1.0, IK speed-up ≥ 15×)")
P("")
P("| run | ours FK+J (ns) | Pinocchio C++ FK+frame+J (ns) | ratio (≤ 1.0) | TRAC-IK median (µs) / solved | ours IK median (µs) / solved | TRAC-IK / ours (≥ 15×) |")
P("|---|---|---|---|---|---|---|")
for r in rows:
    tk, ik = r["tk_mid"], r["ik_mid"]
    P(f"| {r['run']} | {f(r['fkj'])} | {f(r['pin_fkj'])} | {f(r['fk_ratio'], '{:.2f}')} | "
      f"{f(tk and tk['median_us'])} / {f(tk and 100 * tk['rate'], '{:.1f}%')} | "
      f"{f(ik and ik['median_us'], '{:.2f}')} / {f(ik and 100 * ik['solve_rate'], '{:.2f}%')} | {f(r['ik_ratio'], '{:.0f}×')} |")
P(f"| range | {spread('fkj')} | {spread('pin_fkj')} | {spread('fk_ratio', '{:.2f}')} | {spread(None, '{:.0f}', g('tk_mid', 'median_us'))} | "
  f"{spread(None, '{:.2f}', g('ik_mid', 'median_us'))} | {spread('ik_ratio', '{:.0f}×')} |")
P("")
P("Ours: criterion median per call of `fk_unchecked` + `jacobian_from_fk` over a fixed batch of 2000 random q "
  "(`panda/fk_jacobian/unchecked`). Pinocchio: median of 21 batches × 20000 random q, the faster of its two "
  "C++ builds (header-only / shipped libpinocchio_default.so). Both built for generic x86-64 (no -march=native). "
  "IK: TRAC-IK Speed, 5 ms timeout, eps 1e-5, mid-range seed, 1000 FK-generated poses (pytracik, wall time of "
  "the call from Python); ours `Model::ik` with `IkOptions::default()` (1e-5 m / 1e-4 rad), mid-range initial guess, "
  "10,000 FK-generated poses, every solution re-checked by FK and limits.")
P("")
P("## All measured rows (range over runs)")
P("")
P("| quantity | ours | peer | ratio ours/peer |")
P("|---|---|---|---|")
P(f"| FK (ns) | {spread('fk')} (`fk_unchecked`, tool pose) | {spread('pin_fk')} (C++ FK + updateFramePlacement) | "
  f"{spread(None, '{:.2f}', lambda r: ratio(r['fk'], r['pin_fk']))} |")
P(f"| FK + Jacobian (ns) | {spread('fkj')} | {spread('pin_fkj')} (C++ FK + frame + computeFrameJacobian) | {spread('fk_ratio', '{:.2f}')} |")
P(f"| FK + Jacobian, one pass (ns) | {spread('fkj')} | {spread('pin_cfj')} (C++ computeFrameJacobian alone, which also runs FK) | {spread('fk_ratio_cfj', '{:.2f}')} |")
P(f"| FK + Jacobian, checked API (ns) | {spread('fkj_checked')} (`Model::jacobian`) | {spread('pin_py_fkj')} (Python FK + frame + J) | "
  f"{spread(None, '{:.2f}', lambda r: ratio(r['fkj_checked'], r['pin_py_fkj']))} |")
P(f"| FK + J + manipulability (ns) | {spread('fkjm')} | {spread('pin_m')} (C++ computeFrameJacobian + sqrt det) | "
  f"{spread(None, '{:.2f}', lambda r: ratio(r['fkjm'], r['pin_m']))} |")
for init, tkk, ikk, rk in (("mid-range", "tk_mid", "ik_mid", "ik_ratio"), ("random", "tk_rand", "ik_rand", "ik_ratio_rand")):
    P(f"| IK median (µs), {init} seed | {spread(None, '{:.2f}', g(ikk, 'median_us'))} | {spread(None, '{:.0f}', g(tkk, 'median_us'))} | "
      f"speed-up {spread(rk, '{:.0f}×')} |")
    P(f"| IK mean (µs), {init} seed | {spread(None, '{:.1f}', g(ikk, 'mean_us'))} | {spread(None, '{:.0f}', g(tkk, 'mean_us'))} | "
      f"speed-up {spread(None, '{:.0f}×', lambda r: ratio(r[tkk] and r[tkk]['mean_us'], r[ikk] and r[ikk]['mean_us']))} |")
    P(f"| IK solved, {init} seed | {spread(None, '{:.2%}', g(ikk, 'solve_rate'))} | {spread(None, '{:.1%}', g(tkk, 'rate'))} | |")
    P(f"| IK p99 / max (µs), {init} seed, ours | {spread(None, '{:.0f}', g(ikk, 'p99_us'))} / {spread(None, '{:.0f}', g(ikk, 'max_us'))} | | |")
bad = sum((r[k] or {}).get("failed_checks", 0) for r in rows for k in ("ik_mid", "ik_rand"))
P("")
P(f"Failed FK/limit checks of our IK solutions over all runs: {bad}.")
P("")
P("Raw output: `run<k>/` (peer logs, `fk_bench.txt`, `criterion/*.json`, `ik_stats_*.txt|json`), `environment.txt`.")
text = "\n".join(lines) + "\n"
with open(os.path.join(out, "summary.md"), "w") as fh:
    fh.write(text)
print(text)
PY
echo "summary: ${OUT#"$ROOT"/}/summary.md"
exit "$FAILED"
