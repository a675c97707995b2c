#!/usr/bin/env bash
# Issue 4: the IK sampler (m_g) against its targets and the collision query against
# Pinocchio + coal, in one session: our criterion bench `sampler`, then the peer
# script on the very configurations the bench wrote, back to back, RUNS times; then
# a Markdown summary.
#
#   scripts/bench_collision.sh                 # 2 runs
#   scripts/bench_collision.sh --runs 1
#   scripts/bench_collision.sh --summary-only --runs 2   # only rebuild summary.md
#   VENV=/path/to/venv OUT=/tmp/x scripts/bench_collision.sh
#
# Ours: `cargo bench -p goalgrasp-kinematics --bench sampler -- --noplot` (built once
# up front, the binary run directly in each run). Peer:
# `.venv-peers/bin/python scripts/peer_collision_pinocchio.py --configs RUN/configs.json --cpp`
# (Python-called and a C++ loop, compiled once before the first run's timing).
# Output: target/bench/collision/run<k>/ (logs, criterion estimates, configs.json,
# sampler_stats.json, peer.json), target/bench/collision/summary.md.
# Targets: one m_g (100 solutions asked, one thread) < 2 ms; 500 poses on two
# threads < 500 ms. The paper's m_g took ~2 s per grasp pose.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${VENV:-$ROOT/.venv-peers}"
OUT="${OUT:-$ROOT/target/bench/collision}"
RUNS=2
SUMMARY_ONLY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) RUNS="$2"; shift ;;
    --summary-only) SUMMARY_ONLY=1 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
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
mkdir -p "$OUT"
write_environment "$OUT/environment.txt" 'pin|libpinocchio|coal|numpy'

EXE="$(cargo bench -p goalgrasp-kinematics --bench sampler --no-run --message-format=json |
  "$PY" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "sampler" and m.get("executable"):
        print(m["executable"])' | tail -1)"
[ -x "$EXE" ] || { echo "error: no sampler bench executable" >&2; exit 1; }
# compile the C++ peer once, outside any timed part (cached in target/bench/collision/peer_cpp)
"$PY" -c 'import sys; sys.path.insert(0, sys.argv[1]); import peer_collision_pinocchio as p; sys.exit(p.cpp_exe(sys.argv[2]) is None)' \
  "$ROOT/scripts" "$OUT/peer_cpp" || echo "warning: no C++ peer; the summary has the Python-called peer only" >&2
export CRITERION_HOME="$ROOT/target/criterion"
crit() { (cd "$ROOT/crates/kinematics" && "$@"); } # cargo bench runs benches from the package dir

for k in $(seq 1 "$RUNS"); do
  RUN="$OUT/run$k"
  rm -rf "$RUN"
  mkdir -p "$RUN/criterion"
  echo "######## run $k of $RUNS"
  { date -u +"%Y-%m-%dT%H:%M:%SZ"; uptime; } > "$RUN/load_start.txt"
  step "bench sampler (cargo bench -p goalgrasp-kinematics --bench sampler -- --noplot)" "$RUN/sampler_bench.txt" \
    env BENCH_COLLISION_OUT="$RUN" bash -c 'cd "$0/crates/kinematics" && exec "$1" --bench --noplot' "$ROOT" "$EXE"
  for g in mg_sampler collision_scene; do
    for d in "$ROOT/target/criterion/$g"/*/; do
      [ -f "$d/new/estimates.json" ] && cp "$d/new/estimates.json" "$RUN/criterion/${g}__$(basename "$d").json"
    done
  done
  step "peer (scripts/peer_collision_pinocchio.py)" "$RUN/peer.txt" \
    "$PY" "$ROOT/scripts/peer_collision_pinocchio.py" --configs "$RUN/configs.json" --cpp --cpp-cache "$OUT/peer_cpp" --json "$RUN/peer.json"
  uptime > "$RUN/load_end.txt"
done
fi

"$PY" - "$OUT" "$RUNS" <<'PY'
import json, os, sys

out, runs = sys.argv[1], int(sys.argv[2])

def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None

def read(path):
    try:
        with open(path) as f:
            return f.read().strip()
    except OSError:
        return "?"

def crit(run, group, name):
    e = load(os.path.join(run, "criterion", f"{group}__{name}.json"))
    return e["median"]["point_estimate"] if e else None

rows = []
for k in range(1, runs + 1):
    run = os.path.join(out, f"run{k}")
    peer = load(os.path.join(run, "peer.json")) or {"results": []}
    pv = {r["variant"]: r for r in peer["results"]}
    load_line = read(os.path.join(run, "load_start.txt")).splitlines()
    rows.append({
        "run": k,
        "when": load_line[0] if load_line else "?",
        "load": load_line[-1].split("load average:")[-1].strip() if load_line else "?",
        "single_ns": crit(run, "mg_sampler", "situated_manipulability_1thread"),
        "full_ns": crit(run, "mg_sampler", "situated_manipulability_1thread_full100"),
        "batch_ns": crit(run, "mg_sampler", "situated_manipulability_batch500_2threads"),
        "free_ns": crit(run, "collision_scene", "is_free_random"),
        "free_only_ns": crit(run, "collision_scene", "is_free_free_only"),
        "check_ns": crit(run, "collision_scene", "check_random"),
        "stats": load(os.path.join(run, "sampler_stats.json")),
        "peer": pv,
    })

def f(x, fmt):
    return "n/a" if x is None else fmt.format(x)

def div(a, b):
    return a / b if a is not None and b else None

def rng(vals, fmt):
    vals = [v for v in vals if v is not None]
    if not vals:
        return "n/a"
    lo, hi = min(vals), max(vals)
    return fmt.format(lo) if len(vals) == 1 or fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}–{fmt.format(hi)}"

def peer_us(r, variant, key):
    p = r["peer"].get(variant)
    return p[key]["median"] if p else None

L = []
P = L.append
P("# Collision world and IK sampler (issue 4): benchmark summary")
P("")
P(f"{runs} run(s); in each, our criterion bench `sampler` then the Pinocchio + coal peer on the same "
  "configurations, back to back. Shared 2-core machine: compare ratios within a run. Load average "
  "(1, 5, 15 min) at the start of each run: " + "; ".join(f"run {r['run']}: {r['load']}" for r in rows) + ".")
P("")
P("Robot: example-robot-data `panda_collision.urdf` (capsules written as cylinder + 2 spheres; fingers at 0) "
  "with `panda.srdf`, chain panda_link0 → panda_hand_tcp. Scene: table 0.6 × 1.2 × 0.1 m (top at z = 0) and "
  "three boxes standing on it (one turned 0.5 rad), `CollisionWorld::add_obstacle`.")
P("")
P("## IK sampler against its targets")
P("")
P("| run | one m_g, 1 thread (ms) | ours / target 2 ms | paper ~2 s / ours | one m_g, all 100 found (ms) | ours / target 2 ms | 500 poses, 2 threads (ms) | ours / target 500 ms | per pose (ms) |")
P("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    s, b, fu = r["single_ns"], r["batch_ns"], r["full_ns"]
    P(f"| {r['run']} | {f(s and s / 1e6, '{:.3f}')} | {f(div(s, 2e6), '{:.2f}')} | {f(div(2e9, s), '{:,.0f}×')} | "
      f"{f(fu and fu / 1e6, '{:.3f}')} | {f(div(fu, 2e6), '{:.2f}')} | "
      f"{f(b and b / 1e6, '{:.1f}')} | {f(div(b, 500e6), '{:.2f}')} | {f(b and b / 1e6 / 500, '{:.3f}')} |")
st = next((r["stats"] for r in rows if r["stats"]), None)
if st:
    sg, bt = st["single"], st["batch"]
    P("")
    P(f"One m_g: `situated_manipulability(pose, &SamplerOptions::default(), 0)` (100 solutions asked) for the hand "
      f"pointing down at (0.55, 0, 0.25) m, 0.25 m above the table, inside `rayon::ThreadPoolBuilder::new().num_threads(1)`: "
      f"{sg['solutions']} collision-free solutions found ({sg['attempts']} IK solves, {sg['in_collision']} rejected for collision), "
      f"m_g = {sg['m_g']:.4f}. Fewer than 100 because the free joint (q7) is feasible over only part of its range "
      "for a fixed hand pose: the strata outside it have no solution.")
    fl = st.get("full")
    if fl:
        t = [row[3] for row in fl["pose"][:3]]
        P(f"All 100 found: the first pose of the batch grid whose set is full, ({t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}) m: "
          f"{fl['solutions']} solutions ({fl['attempts']} IK solves, {fl['in_collision']} rejected for collision), "
          f"m_g = {fl['m_g']:.4f}; the same call, one thread.")
    P(f"Batch: `situated_manipulability_batch` over {bt['poses']} poses (x 0.30–0.95, y −0.55–0.55, z 0.05–0.65 m; "
      f"hand down and tilted 30°) in a 2-thread pool: {bt['with_solutions']} poses with solutions "
      f"({bt['full']} with all 100), {bt['solutions']} solutions in all; the rest are out of reach or inside a box.")
P("")
P("## Collision query per configuration, one thread (ours / peer)")
P("")
cs = (st or {}).get("collision", {"configs": "?", "free": "?"})
P(f"{cs['configs']} seeded random configurations (uniform within the limits; {cs['free']} free), the same list on both sides. Ours: "
  "criterion median per `is_free` call (FK + placement + all pair tests, stopping at the first contact). Peer: "
  "`pinocchio::updateGeometryPlacements(model, data, gm, gd, q)` (FK included) + `computeCollisions(gm, gd, true)` "
  "(stop at the first collision) in a C++ loop (g++ -O3, linked with the pip package's libpinocchio_collision and "
  "libcoal: the code the Python bindings run), median of 15 passes over the list. Peer `capsule`: the URDF's "
  "cylinder + 2 end spheres fused into one coal capsule by our loader's rule, so the same bodies and pairs as ours; "
  "peer `urdf`: the shapes as Pinocchio loads them (3 coal geometries per link, 252 self pairs as in the OMPL peer). "
  "Free-only: the free configurations, where no query can stop early.")
P("")
P("| run | ours is_free (µs) | coal capsule C++ (µs) | ratio ours/peer | coal urdf C++ (µs) | ratio | ours free-only (µs) | coal capsule C++ free-only (µs) | ratio | ours check() (µs) |")
P("|---|---|---|---|---|---|---|---|---|---|")
def cpp_us(r, variant, key):
    p = r["peer"].get(variant)
    return p["cpp"][key]["median"] if p and p.get("cpp") else None
us = lambda x: x and x / 1e3
for r in rows:
    o, fo = us(r["free_ns"]), us(r["free_only_ns"])
    cc, cu, ccf = cpp_us(r, "capsule", "us_all"), cpp_us(r, "urdf", "us_all"), cpp_us(r, "capsule", "us_free_only")
    P(f"| {r['run']} | {f(o, '{:.2f}')} | {f(cc, '{:.1f}')} | {f(div(o, cc), '{:.3f}')} | {f(cu, '{:.1f}')} | "
      f"{f(div(o, cu), '{:.3f}')} | {f(fo, '{:.2f}')} | {f(ccf, '{:.1f}')} | {f(div(fo, ccf), '{:.3f}')} | {f(us(r['check_ns']), '{:.2f}')} |")
P(f"| range | {rng([us(r['free_ns']) for r in rows], '{:.2f}')} | {rng([cpp_us(r, 'capsule', 'us_all') for r in rows], '{:.1f}')} | "
  f"{rng([div(us(r['free_ns']), cpp_us(r, 'capsule', 'us_all')) for r in rows], '{:.3f}')} | "
  f"{rng([cpp_us(r, 'urdf', 'us_all') for r in rows], '{:.1f}')} | "
  f"{rng([div(us(r['free_ns']), cpp_us(r, 'urdf', 'us_all')) for r in rows], '{:.3f}')} | "
  f"{rng([us(r['free_only_ns']) for r in rows], '{:.2f}')} | {rng([cpp_us(r, 'capsule', 'us_free_only') for r in rows], '{:.1f}')} | "
  f"{rng([div(us(r['free_only_ns']), cpp_us(r, 'capsule', 'us_free_only')) for r in rows], '{:.3f}')} | "
  f"{rng([us(r['check_ns']) for r in rows], '{:.2f}')} |")
P("")
P("The same two calls from Python (as the OMPL peer's validity callback makes them), median of 7 passes; 'floor': "
  "the two calls on an empty GeometryModel (FK + binding overhead):")
P("")
P("| run | coal capsule Python (µs) | ratio ours/peer | coal urdf Python (µs) | ratio | floor (µs) |")
P("|---|---|---|---|---|---|")
for r in rows:
    o = us(r["free_ns"])
    pc, pu = peer_us(r, "capsule", "us_all"), peer_us(r, "urdf", "us_all")
    floor = r["peer"].get("capsule", {}).get("us_fk_and_call_floor")
    P(f"| {r['run']} | {f(pc, '{:.1f}')} | {f(div(o, pc), '{:.3f}')} | {f(pu, '{:.1f}')} | {f(div(o, pu), '{:.3f}')} | {f(floor, '{:.2f}')} |")
P("")
P("## Agreement of the verdicts (free / in collision)")
P("")
P("| run | variant | robot geometries | self pairs (ours: body pairs) | pairs in all | random q: coal free / ours free | random q: agree | near-contact q: agree |")
P("|---|---|---|---|---|---|---|---|")
cfg = load(os.path.join(out, "run1", "configs.json")) or {}
for r in rows:
    for v, p in r["peer"].items():
        b = p.get("boundary") or {"configs": 0, "agree": 0}
        bt = f"{b['agree']}/{b['configs']} ({100 * b['agree'] / b['configs']:.1f}%)" if b["configs"] else "n/a"
        P(f"| {r['run']} | {v} | {p['robot_geometries']} | {p['self_pairs']} ({cfg.get('self_body_pairs', '?')}) | {p['pairs']} | "
          f"{p['coal_free']} / {p['ours_free']} | {p['agree']}/{p['configs']} ({100 * p['agree_share']:.2f}%) | {bt} |")
P("")
P("Near-contact q: a free and a colliding random q (in list order) bisected along their joint-space segment with our "
  "`is_free` until the ends are 1e-5 rad apart; both ends are kept (half free, half colliding by our verdict), so these "
  "sit within micrometres of a contact, where two exact checkers can only differ by their tolerances.")
P("")
dis = [(r["run"], v, d) for r in rows for v, p in r["peer"].items() for d in p["disagreements"]]
if dis:
    P("Disagreements on the random q (coal's smallest distance over the enabled pairs at that q):")
    P("")
    for run, v, d in dis[:20]:
        P(f"- run {run}, {v}, q#{d['index']}: ours {'free' if d['ours_free'] else 'in collision (' + ' vs '.join(d['ours_contact']) + ')'}, "
          f"coal {'free' if d['coal_free'] else 'in collision'}; coal min distance {d['coal_min_distance'] * 1e3:.3f} mm")
else:
    P("Random q: no disagreement. Both sides describe the same solids: a fused capsule is exactly the union of the URDF's "
      "cylinder and its two end spheres (where the rule does not fuse, for panda_hand and the second shape of "
      "panda_link7, whose cylinders are turned by 1.57 rather than π/2 so their ends miss the spheres by more than the rule's 1e-6 m (6e-5 m for the hand), both "
      "sides keep the cylinder and the spheres); boxes are boxes on both sides.")
P("")
for r in rows[:1]:
    for v, p in r["peer"].items():
        b = p.get("boundary")
        if not b or not b["configs"]:
            continue
        ds = b["disagreements"]
        fr, co = b.get("coal_distance_ours_free"), b.get("coal_distance_ours_colliding")
        line = (f"Near-contact, {v} (run {r['run']}): coal's computeDistances where ours says free: "
                f"{fr['min'] * 1e6:.2f} to {fr['max'] * 1e6:.2f} µm; where ours says colliding: {co['min'] * 1e6:.2f} to "
                f"{co['max'] * 1e6:.2f} µm. ") if fr and co else f"Near-contact, {v}: "
        if ds:
            a = sum(1 for d in ds if not d["ours_free"] and d["coal_free"])
            ours_side = sum(1 for d in ds if (d["coal_min_distance"] <= 0) != d["ours_free"])
            other = [abs(d["coal_min_distance"]) for d in ds if (d["coal_min_distance"] <= 0) == d["ours_free"]]
            line += (f"{len(ds)} disagreements, {a} of them 'ours in collision, coal free' and {len(ds) - a} the other way; "
                     f"coal's own signed distance there is {min(d['coal_min_distance'] for d in ds) * 1e6:.2f} to "
                     f"{max(d['coal_min_distance'] for d in ds) * 1e6:.2f} µm, and its sign agrees with our verdict in "
                     f"{ours_side} of {len(ds)} (coal's collide() and computeDistances() differ there within coal's "
                     "tolerances)" + (f"; the others are {max(other) * 1e6:.2f} µm or less from contact." if other else "."))
        else:
            line += "no disagreement."
        P("- " + line)
P("")
P("Raw output: `run<k>/` (`sampler_bench.txt`, `criterion/*.json`, `sampler_stats.json`, `configs.json`, "
  "`peer.txt`, `peer.json`, `peer_scene_*.txt` (the C++ peer's input), `load_*.txt`), `environment.txt`.")
text = "\n".join(L) + "\n"
with open(os.path.join(out, "summary.md"), "w") as fh:
    fh.write(text)
print(text)
PY
echo "summary: ${OUT#"$ROOT"/}/summary.md"
exit "$FAILED"
