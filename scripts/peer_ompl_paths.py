"""OMPL's path quality on birrt's own Panda problems: RRTConnect + simplifySolution().

The problems come from the Rust bench (the same start and goal joint vectors birrt solves):

    BIRRT_PROBLEMS_JSON=/tmp/panda_problems.json \
        cargo bench -p goalgrasp-birrt --bench panda
    /work/venv-ompl/bin/python scripts/peer_ompl_paths.py /tmp/panda_problems.json

The robot, scene and validity callback are those of the peer benchmark
(`bench_ompl.py` in the peers folder, imported from there: pinocchio + coal on
example-robot-data's capsule Panda, table + wall, SRDF self pairs), the state
space is its 7-D RealVectorStateSpace with the URDF limits, the validity
resolution is the JSON's (birrt's default, 0.01 of the extent), RRTConnect keeps
its default range. If the JSON carries birrt's results (`birrt_length`, `birrt_ms`), they are summarised
over the same problems OMPL could take and set against the targets of issue 17. Per
problem: the joint-space length of the simplified path (the
sum of the Euclidean joint distances between its states, what birrt's `Plan::length`
measures), the solve time (`getLastPlanComputationTime`) and the simplify time
(`getLastSimplificationTime`); then medians (the upper middle for an even count) and p90 (the element at index
floor(0.9 n) of the sorted list, as the Rust bench computes it).

Needs a venv with `pin example-robot-data ompl` (see the peers README). The peers
folder is `$GOALGRASP_PEERS` or `--peers`, default /work/shared/peers.
"""
import argparse
import json
import math
import os
import sys


def median(xs):
    # The upper middle for an even count, as the Rust bench computes it.
    return sorted(xs)[len(xs) // 2]


def pct(xs, f):
    s = sorted(xs)
    return s[min(len(s) - 1, int(f * len(s)))]


def joint_length(path):
    states = [[path.getState(k)[i] for i in range(7)] for k in range(path.getStateCount())]
    return sum(math.dist(a, b) for a, b in zip(states, states[1:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("problems", help="JSON written by the panda bench (BIRRT_PROBLEMS_JSON)")
    ap.add_argument("--peers", default=os.environ.get("GOALGRASP_PEERS", "/work/shared/peers"))
    ap.add_argument("--time-limit", type=float, default=10.0, help="solve limit per problem (s)")
    ap.add_argument("--seed", type=int, default=42, help="OMPL's RNG seed (bench_ompl.py's)")
    ap.add_argument("--quiet", action="store_true", help="no per-problem lines")
    args = ap.parse_args()

    sys.path.insert(0, args.peers)
    from bench_ompl import Checker  # the peer's robot, scene and validity callback
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    with open(args.problems) as f:
        spec = json.load(f)
    res = float(spec["resolution"])
    problems = spec["problems"]

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(args.seed)
    chk = Checker()
    lo, hi = chk.model.lowerPositionLimit, chk.model.upperPositionLimit
    space = ob.RealVectorStateSpace(7)
    b = ob.RealVectorBounds(7)
    for i in range(7):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(chk.valid_state)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(res)
    planner = og.RRTConnect(si)
    ss.setPlanner(planner)
    ss.setup()
    print(f"OMPL RRTConnect range {planner.getRange():.3f} rad, validity resolution {res} x extent "
          f"{space.getMaximumExtent():.2f} rad; {len(problems)} problems from {args.problems}")

    import numpy as np

    lengths, raw, solve, simp, total, skipped, failed = [], [], [], [], [], 0, 0
    ours_len, ours_ms = [], []  # birrt's results on the problems OMPL solved
    for k, p in enumerate(problems):
        qs, qg = np.array(p["start"], dtype=float), np.array(p["goal"], dtype=float)
        # The peer's capsule model is not birrt's: a start or goal it finds in collision is skipped.
        if not (chk.valid_q(qs) and chk.valid_q(qg)):
            skipped += 1
            if not args.quiet:
                print(f"  {k:3d}: start or goal in collision in the peer's model, skipped")
            continue
        ss.clear()
        s, g = space.allocState(), space.allocState()
        for i in range(7):
            s[i] = float(qs[i])
            g[i] = float(qg[i])
        ss.setStartAndGoalStates(s, g)
        ss.solve(args.time_limit)
        if not ss.haveExactSolutionPath():
            failed += 1
            print(f"  {k:3d}: not solved")
            continue
        t_solve = ss.getLastPlanComputationTime()
        raw_len = joint_length(ss.getSolutionPath())
        ss.simplifySolution()
        t_simp = ss.getLastSimplificationTime()
        length = joint_length(ss.getSolutionPath())
        lengths.append(length)
        raw.append(raw_len)
        solve.append(t_solve * 1e3)
        simp.append(t_simp * 1e3)
        total.append((t_solve + t_simp) * 1e3)
        if "birrt_length" in p:
            ours_len.append(float(p["birrt_length"]))
            ours_ms.append(float(p["birrt_ms"]))
        if not args.quiet:
            print(f"  {k:3d}: length {length:.3f} rad (raw {raw_len:.3f}), solve {t_solve * 1e3:.2f} ms, "
                  f"simplify {t_simp * 1e3:.2f} ms")

    print(f"solved {len(lengths)}/{len(problems)} ({skipped} skipped: invalid in the peer's model, "
          f"{failed} not solved)")
    if not lengths:
        return 1
    print(f"joint path length (simplified): median {median(lengths):.3f} rad, p90 {pct(lengths, 0.9):.3f} "
          f"(raw median {median(raw):.3f})")
    print(f"solve: median {median(solve):.2f} ms, p90 {pct(solve, 0.9):.2f}; "
          f"simplify: median {median(simp):.2f} ms, p90 {pct(simp, 0.9):.2f}; "
          f"solve + simplify: median {median(total):.2f} ms, p90 {pct(total, 0.9):.2f}")
    if len(ours_len) == len(lengths):
        lm, lp, tm = median(ours_len), pct(ours_len, 0.9), median(ours_ms)
        print(f"birrt on the same {len(ours_len)} problems (from the JSON): joint path length median {lm:.3f} rad, "
              f"p90 {lp:.3f}; search + smoothing median {tm:.2f} ms")
        print(f"targets: median {lm:.3f} <= {median(lengths):.3f}: {lm <= median(lengths)}; "
              f"p90 {lp:.3f} <= 1.1 x {pct(lengths, 0.9):.3f} = {1.1 * pct(lengths, 0.9):.3f}: "
              f"{lp <= 1.1 * pct(lengths, 0.9)}; time {tm:.2f} <= {median(total):.2f} / 5 = "
              f"{median(total) / 5:.2f} ms: {tm <= median(total) / 5}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
