"""The physics study of docs/sim: YCB objects seen, planned and replayed in MuJoCo.

For every shared YCB object that fits the Franka hand (its smallest extent no
wider than the hand's 8 cm opening), at several start poses on the demo table
and from several camera views, the object is rendered by the virtual depth
camera (:func:`goalgrasp.sim.virtual_cloud`, seeded noise), planned by the
pipeline twice — with the holding check (the scene's default
``min_holding_margin`` 1.5) and without it (0) — and each plan is replayed
with the object's real mesh (:func:`goalgrasp.sim.replay`).

Each case is run at the object's real YCB mass and, to give the holding check
grasps to reject, at a heavy mass (``--heavy``, default 8x): the check and the
replay always use the same mass, friction and grip force (the hand's).

Usage (from the repository root, with the wheel and mujoco installed)::

    python py/examples/sim_study.py --out docs/sim/results.json

It prints the summary table that docs/sim/README.md quotes.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import pathlib
import sys
import tempfile
import time
from typing import Any

import numpy as np

import goalgrasp
from goalgrasp import sim

REPO = pathlib.Path(__file__).resolve().parents[2]
MESHES = REPO.parent / "shared" / "data" / "meshes" / "ycb"
DEMO_TOML = (REPO / "assets" / "scenes" / "demo.toml").read_text()
TABLE_TOP = 0.75

# Published YCB masses (Calli et al. 2015, table of objects), kg.
YCB_MASS = {
    "003_cracker_box": 0.411,
    "005_tomato_soup_can": 0.349,
    "006_mustard_bottle": 0.603,
    "011_banana": 0.066,
    "025_mug": 0.118,
}
STARTS = [(0.55, -0.30), (0.50, 0.22)]
YAWS = [0.4, 1.9]
# Camera views: the demo's camera, and the same camera turned about the
# vertical through the table's middle by these angles (rad).
VIEWS = [0.0, -0.6]
# The virtual camera's image: the Kinect v1's depth resolution (its 58° field
# of view is virtual_cloud's default).
RESOLUTION = (640, 480)


def camera_pose(turn: float) -> np.ndarray:
    base = goalgrasp.Scene.demo().camera_pose
    c, s = math.cos(turn), math.sin(turn)
    rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    pivot = np.eye(4)
    pivot[:3, 3] = [0.7, 0.0, 0.0]
    out: np.ndarray = pivot @ rz @ np.linalg.inv(pivot) @ base
    return out


def rpy_of(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.asin(-max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def resting_pose(vertices: np.ndarray, xy: tuple[float, float], yaw: float) -> list[float]:
    """Where the mesh's frame goes for the mesh to stand on the table, its
    bounding box centred at ``xy`` and turned by ``yaw`` (YCB frames are not centred)."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    c = 0.5 * (lo + hi)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return [xy[0] - (cy * c[0] - sy * c[1]), xy[1] - (sy * c[0] + cy * c[1]), TABLE_TOP - float(lo[2])]


HAND = 'hand = "embedded:franka_hand"'


def scene_text(xyz: list[float], yaw: float, cam: np.ndarray, options: str, hand: str = HAND) -> str:
    text = DEMO_TOML.replace(HAND, hand).replace(
        "start = { xyz = [0.55, -0.3, 0.83], rpy = [0.0, 0.0, 0.4] }",
        f"start = {{ xyz = [{xyz[0]}, {xyz[1]}, {xyz[2]}], rpy = [0.0, 0.0, {yaw}] }}",
    )
    roll, pitch, cyaw = rpy_of(cam[:3, :3])
    text = text.replace(
        "pose = { xyz = [1.5, 0.0, 1.45], rpy = [-2.2184, 0.0, 1.6839] }",
        f"pose = {{ xyz = [{cam[0, 3]}, {cam[1, 3]}, {cam[2, 3]}], rpy = [{roll}, {pitch}, {cyaw}] }}",
    )
    return text.replace("[options]\n", f"[options]\n{options}\n")


def fits_hand(stl: pathlib.Path, aperture: float) -> bool:
    v, _ = sim.read_stl(stl)
    return float((v.max(axis=0) - v.min(axis=0)).min()) <= aperture


def held(r: sim.ReplayResult) -> bool:
    """The replay's verdict on the grasp: lifted, carried and set down without slipping."""
    return r.lifted and not r.slipped and not r.dropped


def run_case(
    stl: pathlib.Path,
    xy: tuple[float, float],
    yaw: float,
    turn: float,
    mass: float,
    seed: int,
    hand: str,
    resolution: tuple[int, int] = RESOLUTION,
    extra: str = "",
) -> dict[str, Any]:
    cam = camera_pose(turn)
    row: dict[str, Any] = {
        "object": stl.stem,
        "start_xy": list(xy),
        "yaw": yaw,
        "view": turn,
        "mass": mass,
        "seed": seed,
        "resolution": list(resolution),
    }
    cloud = None
    xyz = resting_pose(sim.read_stl(stl)[0], xy, yaw)
    for label, margin in (("check", 1.5), ("nocheck", 0.0)):
        scene = goalgrasp.Scene.from_toml_string(
            scene_text(xyz, yaw, cam, f"mass = {mass}\nmin_holding_margin = {margin}{extra}", hand), REPO / "assets" / "scenes"
        )
        start = scene.object_start
        assert start is not None
        if cloud is None:
            cloud = sim.virtual_cloud(scene, stl, start, seed=seed, width=resolution[0], height=resolution[1])
        out: dict[str, Any] = {}
        try:
            plan = goalgrasp.Pipeline(scene).plan(cloud, seed=seed)
        except goalgrasp.GoalgraspError as e:
            # whole: its rejection counts say which check ended it
            out["plan_error"] = " ".join(str(e).split())
            row[label] = out
            continue
        out["holding_margin"] = plan.holding_margin
        out["grasp_rank"] = plan.grasp_rank
        out["arm"] = plan.arm
        out["grasp_pose"] = plan.grasp_pose.round(6).tolist()
        carried = plan.carried_holding
        out["carried_margin"] = None if carried is None else carried["margin"]
        out["slowed_by"] = None if carried is None else carried["slowed_by"]
        r = sim.replay(scene, plan, object_mesh=stl)
        out.update(
            placed=r.placed,
            held=held(r),
            lifted=r.lifted,
            slipped=r.slipped,
            dropped=r.dropped,
            knocked_over=r.knocked_over,
            position_error_m=r.position_error,
            rotation_error_deg=math.degrees(r.rotation_error),
            yaw_error_deg=math.degrees(r.yaw_error),
            slip_m=r.slip_distance,
        )
        row[label] = out
    return row


def summarize(rows: list[dict[str, Any]], min_margin: float) -> str:
    lines = []
    for mass_label in ("real", "heavy"):
        sel = [r for r in rows if r["mass_label"] == mass_label]
        for label in ("check", "nocheck"):
            planned = [r[label] for r in sel if "plan_error" not in r[label]]
            placed = [p["position_error_m"] * 1e3 for p in planned if p["placed"]]
            spread = (
                f"; placed {min(placed):.1f}-{max(placed):.1f} mm off the goal, median {float(np.median(placed)):.1f} mm"
                if placed
                else ""
            )
            lines.append(
                f"{mass_label:5s} mass, {'with' if label == 'check' else 'without'} the holding check: "
                f"{len(sel)} cases, {len(planned)} planned, {len(placed)} placed within 2 cm / 10 deg "
                f"({100.0 * len(placed) / max(len(planned), 1):.1f} % of plans){spread}"
            )
    # Agreement over the distinct grasps replayed (a plan's grasp, with the check's verdict on it).
    grasps: dict[str, tuple[bool, bool]] = {}
    for r in rows:
        for label in ("check", "nocheck"):
            p = r[label]
            if "plan_error" in p or p["holding_margin"] is None:
                continue
            key = json.dumps([r["object"], r["start_xy"], r["yaw"], r["view"], r["mass"], p["arm"], p["grasp_pose"]])
            grasps[key] = (p["holding_margin"] >= min_margin, p["held"])
    agree = sum(1 for c, h in grasps.values() if c == h)
    rejected_held = sum(1 for c, h in grasps.values() if not c and h)
    kept_slipped = sum(1 for c, h in grasps.values() if c and not h)
    lines.append(
        f"holding check vs replay: {len(grasps)} distinct grasps, agree on {agree} "
        f"({100.0 * agree / max(len(grasps), 1):.1f} %); rejected but held in the replay: {rejected_held}; "
        f"kept but slipped or dropped: {kept_slipped}"
    )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=pathlib.Path, help="write every case as JSON here")
    ap.add_argument("--heavy", type=float, default=8.0, help="mass factor of the heavy runs (default 8)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the clouds' noise and of the planner")
    ap.add_argument(
        "--resolution",
        default=f"{RESOLUTION[0]}x{RESOLUTION[1]}",
        help="the virtual camera's image, WIDTHxHEIGHT (default: the Kinect's 640x480)",
    )
    ap.add_argument(
        "--no-seen-check",
        action="store_true",
        help="plan without the open fingers' check against the seen points (seen_min_points = 0)",
    )
    ap.add_argument("--quick", action="store_true", help="one start, one yaw, one view (a smoke run)")
    ap.add_argument(
        "--grip-force",
        type=float,
        help="the Franka hand rated at this force per finger (N) for both the check and the replay (default: its 70)",
    )
    a = ap.parse_args()
    try:
        width, height = (int(x) for x in a.resolution.lower().split("x"))
    except ValueError:
        ap.error(f"--resolution {a.resolution!r}: want WIDTHxHEIGHT, e.g. 640x480")
    if width < 1 or height < 1:
        ap.error(f"--resolution {a.resolution!r}: both sides must be at least 1 pixel")
    hand = HAND
    if a.grip_force is not None:
        # A copy of the hand file with another rating, so the check and the replay share it.
        text = (REPO / "assets" / "hands" / "franka_hand.toml").read_text()
        rated = "\n".join(
            f"max_grip_force = {a.grip_force}" if ln.startswith("max_grip_force") else ln for ln in text.splitlines()
        )
        path = pathlib.Path(tempfile.mkdtemp()) / "franka_hand.toml"
        path.write_text(rated + "\n")
        hand = f'hand = "{path}"'
    hand_aperture = goalgrasp.Scene.demo().hand["max_aperture"]
    objects = [p for p in sorted(MESHES.glob("*.stl")) if fits_hand(p, hand_aperture)]
    skipped = [p.stem for p in sorted(MESHES.glob("*.stl")) if p not in objects]
    print(f"objects that fit the hand ({hand_aperture * 100:.0f} cm): {[p.stem for p in objects]}; left out: {skipped}")
    starts, yaws, views = (STARTS[:1], YAWS[:1], VIEWS[:1]) if a.quick else (STARTS, YAWS, VIEWS)
    rows = []
    t0 = time.time()
    for stl, xy, yaw, turn in itertools.product(objects, starts, yaws, views):
        for mass_label, factor in (("real", 1.0), ("heavy", a.heavy)):
            row = run_case(
                stl,
                xy,
                yaw,
                turn,
                YCB_MASS[stl.stem] * factor,
                a.seed,
                hand,
                (width, height),
                "\nseen_min_points = 0" if a.no_seen_check else "",
            )
            row["mass_label"] = mass_label
            rows.append(row)
            if a.out:
                # Written after every case, so that a cut run still has its cases.
                a.out.write_text(json.dumps({"summary": [], "cases": rows}, indent=1) + "\n")
            c, n = row["check"], row["nocheck"]
            print(
                f"[{time.time() - t0:6.0f} s] {stl.stem:20s} start {xy} yaw {yaw} view {turn:+.1f} {mass_label:5s}: "
                f"check {c.get('plan_error', '')[:120] or ('placed' if c['placed'] else 'failed')} "
                f"(margin {c.get('holding_margin')}), "
                f"no check {n.get('plan_error', '')[:120] or ('placed' if n['placed'] else 'failed')} "
                f"(margin {n.get('holding_margin')}, held {n.get('held')})",
                flush=True,
            )
    summary = summarize(rows, 1.5)
    print(summary)
    if a.out:
        a.out.write_text(json.dumps({"summary": summary.splitlines(), "cases": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
