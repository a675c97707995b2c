#!/usr/bin/env python3
"""Reference durations from the `toppra` PyPI package for crates/trajectory.

Writes crates/trajectory/tests/fixtures/toppra.json, read by
crates/trajectory/tests/toppra_agreement.rs: ~20 seeded random Panda waypoint sets (2-40
waypoints within the joint limits; random walks, dense near-collinear runs such as straight
Cartesian approach / lift moves give, sharp turns, consecutive duplicates), each timed by
toppra on the SAME path and limits as the Rust crate uses:

- path: toppra.SplineInterpolator(ss, waypoints, bc_type="clamped") with ss the cumulative
  joint-space chord length (consecutive waypoints closer than 1e-9 rad merged, as in Rust);
- limits: JointVelocityConstraint (the URDF's <limit velocity=...> of the 7 revolute joints of
  assets/robots/panda_arm.urdf, parsed here) and JointAccelerationConstraint (franka's
  15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2, or a uniform value), both times the case's
  velocity_scale / acceleration_scale;
- grid: the crate's default grid, so the gridpoints are the same: each spline segment of
  length h split uniformly into max(8, ceil(100 * h / L), ceil(h / 0.02)) intervals, then the
  first and the last interval halved 6 times towards the path's ends;
- toppra.algorithm.TOPPRA(..., parametrizer="ParametrizeConstAccel"), rest to rest.

It also records toppra's duration on its own default grid (propose_gridpoints), and the worst
|qd|/v, |qdd|/a of toppra's own output sampled every 10 ms, for information.

Install (worked with Python 3.11.7; toppra 0.6.10 ships a cp311 manylinux wheel):

    python3 -m venv /work/target-timing/venv
    /work/target-timing/venv/bin/pip install toppra numpy

Run from the repository root:

    /work/target-timing/venv/bin/python scripts/make_toppra_fixtures.py
"""

import json
import math
import platform
import sys
import xml.etree.ElementTree as ET
from importlib.metadata import version
from pathlib import Path

import numpy as np
import toppra as ta

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "assets" / "robots" / "panda_arm.urdf"
OUT = ROOT / "crates" / "trajectory" / "tests" / "fixtures" / "toppra.json"

PANDA_ACC = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
PER_SEGMENT = 8  # TimingOptions::gridpoints_per_segment default
MIN_GRIDPOINTS = 100  # TimingOptions::min_gridpoints default
MAX_GRID_STEP = 0.02  # TimingOptions::max_grid_step default
END_GRADING = 6  # grid::END_GRADING
DUPLICATE = 1e-9  # spline::DUPLICATE_DISTANCE
SAMPLE = 0.01


def panda_limits():
    """Velocity and position limits of the revolute joints, in URDF order."""
    root = ET.parse(URDF).getroot()
    vel, lo, hi = [], [], []
    for j in root.findall("joint"):
        if j.get("type") != "revolute":
            continue
        lim = j.find("limit")
        vel.append(float(lim.get("velocity")))
        lo.append(float(lim.get("lower")))
        hi.append(float(lim.get("upper")))
    assert len(vel) == 7, vel
    return np.array(vel), np.array(lo), np.array(hi)


def chord(waypoints):
    """Merged waypoints and their cumulative chord lengths (as the Rust spline does)."""
    pts = [waypoints[0]]
    ss = [0.0]
    for w in waypoints[1:]:
        d = float(np.linalg.norm(w - pts[-1]))
        if d > DUPLICATE:
            pts.append(w)
            ss.append(ss[-1] + d)
    return np.array(ss), np.array(pts)


def rust_grid(ss):
    total = ss[-1]
    grid = [0.0]
    for a, b in zip(ss[:-1], ss[1:]):
        n = max(
            PER_SEGMENT,
            math.ceil(MIN_GRIDPOINTS * (b - a) / total),
            math.ceil((b - a) / MAX_GRID_STEP),
            1,
        )
        grid.extend(a + (b - a) * i / n for i in range(1, n))
        grid.append(b)
    if len(grid) == 2:
        grid.insert(1, 0.5 * (grid[0] + grid[1]))
    s0, s1, e0, e1 = grid[0], grid[1], grid[-2], grid[-1]
    head = [s0 + (s1 - s0) / 2**k for k in range(END_GRADING, 0, -1)]
    tail = [e1 - (e1 - e0) / 2**k for k in range(1, END_GRADING + 1)]
    return np.array([s0] + head + grid[1:-1] + tail + [e1])


class Gen:
    def __init__(self, seed, lo, hi):
        self.rng = np.random.default_rng(seed)
        margin = 0.1
        self.lo, self.hi = lo + margin, hi - margin

    def clip(self, q):
        return np.clip(q, self.lo, self.hi)

    def start(self):
        return self.rng.uniform(self.lo, self.hi)

    def random_walk(self, n, step):
        q = self.start()
        out = [q]
        while len(out) < n:
            q = self.clip(q + self.rng.uniform(-step, step, 7))
            out.append(q)
        return out

    def dense_runs(self, n):
        """Sparse free moves alternating with dense near-collinear runs (0.01-0.03 rad)."""
        q = self.start()
        out = [q]
        while len(out) < n:
            if self.rng.random() < 0.4:
                q = self.clip(q + self.rng.uniform(-0.6, 0.6, 7))
                out.append(q)
            else:
                d = self.rng.normal(size=7)
                d /= np.linalg.norm(d)
                spacing = self.rng.uniform(0.01, 0.03)
                for _ in range(int(self.rng.integers(5, 15))):
                    if len(out) >= n:
                        break
                    q = self.clip(q + spacing * d + self.rng.normal(scale=2e-4, size=7))
                    out.append(q)
        return out

    def sharp_turns(self, n):
        """A zigzag: each leg turns by 100-175 degrees from the previous one."""
        q = self.start()
        out = [q]
        d = self.rng.normal(size=7)
        d /= np.linalg.norm(d)
        while len(out) < n:
            # New direction at a large angle to d.
            angle = math.radians(self.rng.uniform(100, 175))
            p = self.rng.normal(size=7)
            p -= p.dot(d) * d
            p /= np.linalg.norm(p)
            d = math.cos(angle) * d + math.sin(angle) * p
            q = self.clip(q + self.rng.uniform(0.2, 0.7) * d)
            out.append(q)
        return out

    def with_duplicates(self, n):
        out = self.random_walk(n, 0.4)
        dup = []
        for i, q in enumerate(out):
            dup.append(q)
            if i % 4 == 1:
                dup.append(q.copy())
        return dup


def case_waypoints(i, gen):
    rng = gen.rng
    kind = ["random_walk", "dense_runs", "sharp_turns", "dense_runs", "duplicates"][i % 5]
    if i == 0:
        return "two_waypoints", gen.random_walk(2, 1.0)
    if kind == "random_walk":
        return kind, gen.random_walk(int(rng.integers(3, 41)), 0.5)
    if kind == "dense_runs":
        return kind, gen.dense_runs(int(rng.integers(15, 41)))
    if kind == "sharp_turns":
        return kind, gen.sharp_turns(int(rng.integers(4, 25)))
    return kind, gen.with_duplicates(int(rng.integers(3, 25)))


def run_toppra(ss, pts, vel, acc, gridpoints):
    path = ta.SplineInterpolator(ss, pts, bc_type="clamped")
    pc = ta.constraint.JointVelocityConstraint(np.stack([-vel, vel], axis=1))
    pa = ta.constraint.JointAccelerationConstraint(np.stack([-acc, acc], axis=1))
    inst = ta.algorithm.TOPPRA(
        [pc, pa], path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel"
    )
    traj = inst.compute_trajectory(0, 0)
    assert traj is not None, "toppra failed"
    n = len(inst.problem_data.gridpoints)
    t = np.linspace(0, traj.duration, int(math.ceil(traj.duration / SAMPLE)) + 1)
    worst = max(
        float(np.max(np.abs(traj(t, 1)) / vel)), float(np.max(np.abs(traj(t, 2)) / acc))
    )
    return float(traj.duration), n, worst


def main():
    vel, lo, hi = panda_limits()
    cases = []
    for i in range(20):
        gen = Gen(1000 + i, lo, hi)
        kind, wps = case_waypoints(i, gen)
        wps = [np.asarray(w, dtype=float) for w in wps]
        vscale = [1.0, 1.0, 0.5, 1.0, 0.8, 1.0, 0.3, 1.0, 1.0, 0.6][i % 10]
        ascale = [1.0, 0.5, 1.0, 1.0, 0.4, 1.0, 1.0, 0.25, 1.0, 0.7][i % 10]
        uniform = 10.0 if i % 7 == 3 else None
        acc = np.full(7, uniform) if uniform is not None else np.array(PANDA_ACC)
        ss, pts = chord(wps)
        grid = rust_grid(ss)
        d, n, worst = run_toppra(ss, pts, vel * vscale, acc * ascale, grid)
        d_default, n_default, _ = run_toppra(ss, pts, vel * vscale, acc * ascale, None)
        cases.append(
            {
                "name": f"{i:02}_{kind}",
                "seed": 1000 + i,
                "waypoints": [w.tolist() for w in wps],
                "velocity_scale": vscale,
                "acceleration_scale": ascale,
                "acceleration": uniform if uniform is not None else PANDA_ACC,
                "gridpoints": n,
                "toppra_duration": d,
                "toppra_default_grid_gridpoints": n_default,
                "toppra_default_grid_duration": d_default,
                "toppra_worst_sample_ratio": worst,
            }
        )
        print(
            f"{cases[-1]['name']:>18}: {len(wps):2} waypoints, {n:4} gridpoints, "
            f"toppra {d:.4f} s (default grid {n_default}: {d_default:.4f} s), "
            f"toppra's worst sample ratio {worst:.4f}",
            file=sys.stderr,
        )
    out = {
        "generator": "scripts/make_toppra_fixtures.py",
        "toppra_version": version("toppra"),
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "robot": "assets/robots/panda_arm.urdf (revolute joints)",
        "velocity_limits": vel.tolist(),
        "position_lower": lo.tolist(),
        "position_upper": hi.tolist(),
        "gridpoints_per_segment": PER_SEGMENT,
        "min_gridpoints": MIN_GRIDPOINTS,
        "max_grid_step": MAX_GRID_STEP,
        "end_grading": END_GRADING,
        "cases": cases,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)} ({len(cases)} cases)", file=sys.stderr)


if __name__ == "__main__":
    main()
