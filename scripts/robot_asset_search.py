#!/usr/bin/env python3
"""How the bimanual mounts and ready poses in make_robot_assets.py were chosen.

    --mounts   IK-reachability / manipulability of candidate arm-base orientations
               over table goals (x 0.45..0.85, |y| <= 0.3, z 0.80; top-down with 4 yaws,
               and side grasps along +x), for the left arm at (0, 0.25, 1.0).
    --middle   both arms at the table-middle goal (0.6, 0, 0.80), top-down, 3 yaws:
               IK solutions free of self/torso/table collisions and their manipulability
    --home     a ready pose per bimanual arm: damped-least-squares IK (seeded restarts)
               for the TCP at (0.65, +-0.35, 1.05) pointing down (--home-at X Y Z); keeps solutions at
               least 0.25 rad inside the limits and free of collisions (pairs not disabled
               in panda_arm.srdf, torso included), and prints the one with the
               largest manipulability.

Run from the repository root:  .venv-peers/bin/python scripts/robot_asset_search.py --mounts --home
Needs assets/robots/bimanual.urdf and panda_arm.srdf (scripts/make_robot_assets.py).
"""

import argparse
import math
import os
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import make_robot_assets as mra  # noqa: E402

PANDA = os.path.join(REPO, "assets", "robots", "panda_arm.urdf")
BIMANUAL = os.path.join(REPO, "assets", "robots", "bimanual.urdf")


def reduced(path, keep_prefix=None):
    full = pin.buildModelFromUrdf(path)
    lock = [j for j in range(1, full.njoints)
            if "finger" in full.names[j] or (keep_prefix and not full.names[j].startswith(keep_prefix))]
    return full, pin.buildReducedModel(full, lock, pin.neutral(full))


def dls_ik(model, data, fid, T, rng, tries, iters=200, q0=None):
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for t in range(tries):
        q = lo + (hi - lo) * rng.random(model.nq) if q0 is None or t else q0.copy()
        for _ in range(iters):
            pin.framesForwardKinematics(model, data, q)
            err = pin.log6(data.oMf[fid].actInv(T)).vector
            if np.linalg.norm(err[:3]) < 1e-5 and np.linalg.norm(err[3:]) < 1e-4:
                return q
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err), lo, hi)
    return None


def manip(model, data, fid, q):
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    return math.sqrt(max(np.linalg.det(J @ J.T), 0.0))


def mounts():
    _, arm = reduced(PANDA)
    data = arm.createData()
    fid = arm.getFrameId("panda_hand_tcp")
    goals = []
    for x in np.arange(0.45, 0.86, 0.1):
        for y in np.arange(-0.3, 0.31, 0.1):
            for yaw in (0, math.pi / 4, math.pi / 2, -math.pi / 4):
                goals.append(("top", pin.SE3(pin.utils.rpyToMatrix(math.pi, 0, yaw), np.array([x, y, 0.80]))))
            r = pin.utils.rpyToMatrix(0, math.pi / 2, 0) @ pin.utils.rpyToMatrix(0, 0, math.pi / 2)
            goals.append(("side", pin.SE3(r, np.array([x, y, 0.82]))))
    middle = pin.SE3(pin.utils.rpyToMatrix(math.pi, 0, 0), np.array([0.6, 0, 0.8]))
    cands = {
        "upright": (0, 0, 0), "forward": (0, math.pi / 2, 0),
        "forward_down45": (0, 3 * math.pi / 4, 0), "forward_up45": (0, math.pi / 4, 0),
        "forward_in20": (0, math.pi / 2, -0.35), "forward_out20": (0, math.pi / 2, 0.35),
        "forward_out30 (chosen)": (0, math.pi / 2, math.pi / 6), "forward_out40": (0, math.pi / 2, 0.7),
    }
    print("mount (left arm at (0, 0.25, 1.0))   top-down   side    median m   middle-goal mean m (40 IK)")
    for name, rpy in cands.items():
        M = pin.SE3(pin.utils.rpyToMatrix(*rpy), np.array([0, 0.25, 1.0]))
        rng = np.random.default_rng(1)
        ok = {"top": [0, 0], "side": [0, 0]}
        ms = []
        for kind, T in goals:
            q = dls_ik(arm, data, fid, M.actInv(T), rng, tries=15, iters=150)
            ok[kind][1] += 1
            if q is not None:
                ok[kind][0] += 1
                ms.append(manip(arm, data, fid, q))
        mm = [manip(arm, data, fid, q) for q in (dls_ik(arm, data, fid, M.actInv(middle), rng, 1) for _ in range(40)) if q is not None]
        print(f"{name:36s} {ok['top'][0]:3d}/{ok['top'][1]}   {ok['side'][0]:2d}/{ok['side'][1]}   {np.median(ms):.4f}     {np.mean(mm) if mm else 0:.4f}", flush=True)


HOME = (0.65, 0.35, 1.05)


def home():
    full = pin.buildModelFromUrdf(BIMANUAL)
    geom = pin.buildGeomFromUrdf(full, BIMANUAL, pin.GeometryType.COLLISION)
    glink = [full.frames[g.parentFrame].name for g in geom.geometryObjects]
    for i in range(len(glink)):
        for j in range(i + 1, len(glink)):
            if glink[i] != glink[j]:
                geom.addCollisionPair(pin.CollisionPair(i, j))
    parent = {}
    for f in full.frames:
        if f.type == pin.FrameType.BODY:
            j = full.frames[f.parentFrame]
            parent[f.name] = full.frames[j.parentFrame].name if j.name != "universe" else None
    geolinks = set(glink)

    def gp(n):
        p = parent.get(n)
        while p is not None and p not in geolinks:
            p = parent.get(p)
        return p

    for k in reversed(range(len(geom.collisionPairs))):
        a, b = glink[geom.collisionPairs[k].first], glink[geom.collisionPairs[k].second]
        if a == b or gp(a) == b or gp(b) == a:
            geom.removeCollisionPair(geom.collisionPairs[k])
    import xml.etree.ElementTree as ET

    srdf = ET.parse(os.path.join(REPO, "assets", "robots", "panda_arm.srdf")).getroot()
    arm_disabled = {tuple(sorted((e.get("link1"), e.get("link2")))) for e in srdf.iter("disable_collisions")}
    gdata = pin.GeometryData(geom)
    fdata = full.createData()
    result = {}
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        _, arm = reduced(BIMANUAL, side + "_")
        data = arm.createData()
        fid = arm.getFrameId(side + "_panda_hand_tcp")
        T = pin.SE3(pin.utils.rpyToMatrix(math.pi, 0, 0), np.array([HOME[0], sgn * HOME[1], HOME[2]]))
        rng = np.random.default_rng(3)
        lo, hi = arm.lowerPositionLimit, arm.upperPositionLimit
        best = None
        for _ in range(1000):
            q = dls_ik(arm, data, fid, T, rng, tries=1)
            if q is None or np.any(q < lo + 0.25) or np.any(q > hi - 0.25):
                continue
            q = np.round(q, 4)
            qf = pin.neutral(full)
            for i in range(7):
                qf[full.joints[full.getJointId(f"{side}_panda_joint{i + 1}")].idx_q] = q[i]
            other = "right" if side == "left" else "left"
            for i, v in enumerate(mra.Q_READY):  # other arm somewhere harmless for this check
                qf[full.joints[full.getJointId(f"{other}_panda_joint{i + 1}")].idx_q] = v
            pin.updateGeometryPlacements(full, fdata, geom, gdata, qf)
            pin.computeCollisions(geom, gdata, False)
            hits = [(glink[geom.collisionPairs[k].first], glink[geom.collisionPairs[k].second])
                    for k, r in enumerate(gdata.collisionResults) if r.isCollision()]
            strip = lambda n: n.split("_", 1)[1]  # noqa: E731
            if any(
                (a.startswith(side) and b.startswith(side) and tuple(sorted((strip(a), strip(b)))) not in arm_disabled)
                or ("torso" in (a, b) and (a + b).count(side))
                for a, b in hits
            ):
                continue
            m = manip(arm, data, fid, q)
            if best is None or m > best[0]:
                best = (m, q)
        if best is None:
            print(side, "no solution")
            continue
        m, q = best
        pin.framesForwardKinematics(arm, data, q)
        print(f"{side}: q = {[float(v) for v in q]}  m = {m:.4f}  tcp = {np.round(data.oMf[fid].translation, 4)}")
        result[side] = q
    return result


def middle(n=200):
    """Both arms at the table-middle goal: collision-free IK solutions (self, torso, table) and their m."""
    import coal
    import xml.etree.ElementTree as ET

    full = pin.buildModelFromUrdf(BIMANUAL)
    geom = pin.buildGeomFromUrdf(full, BIMANUAL, pin.GeometryType.COLLISION)
    table = pin.GeometryObject("table", 0, 0, pin.SE3(np.eye(3), np.array([0.65, 0.0, 0.725])), coal.Box(0.6, 1.2, 0.05))
    it = geom.addGeometryObject(table)
    glink = [full.frames[g.parentFrame].name for g in geom.geometryObjects[:-1]] + ["table"]
    srdf = ET.parse(os.path.join(REPO, "assets", "robots", "bimanual.srdf")).getroot()
    dis = {tuple(sorted((e.get("link1"), e.get("link2")))) for e in srdf.iter("disable_collisions")}
    for i in range(len(glink)):
        for j in range(i + 1, len(glink)):
            a, b = glink[i], glink[j]
            if a != b and tuple(sorted((a, b))) not in dis and not ("table" in (a, b) and "torso" in (a, b)):
                geom.addCollisionPair(pin.CollisionPair(i, j))
    gdata, fdata = pin.GeometryData(geom), full.createData()
    print(f"table-middle goal: TCP at (0.6, 0, 0.80) pointing down, yaw 0 / pi/4 / pi/2; table top z = 0.75, x 0.35..0.95")
    for side in ("left", "right"):
        _, arm = reduced(BIMANUAL, side + "_")
        data = arm.createData()
        fid = arm.getFrameId(side + "_panda_hand_tcp")
        other = "right" if side == "left" else "left"
        rng = np.random.default_rng(5)
        for yaw in (0.0, math.pi / 4, math.pi / 2):
            T = pin.SE3(pin.utils.rpyToMatrix(math.pi, 0, yaw), np.array([0.6, 0.0, 0.80]))
            sols, free, ms = 0, 0, []
            for _ in range(n):
                q = dls_ik(arm, data, fid, T, rng, tries=1)
                if q is None:
                    continue
                sols += 1
                qf = pin.neutral(full)
                for i in range(7):
                    qf[full.joints[full.getJointId(f"{side}_panda_joint{i + 1}")].idx_q] = q[i]
                    qf[full.joints[full.getJointId(f"{other}_panda_joint{i + 1}")].idx_q] = mra.BIMANUAL_READY[other][i]
                pin.updateGeometryPlacements(full, fdata, geom, gdata, qf)
                if not pin.computeCollisions(geom, gdata, True):
                    free += 1
                    ms.append(manip(arm, data, fid, q))
            print(f"  {side:5s} yaw {yaw:.3f}: {sols}/{n} IK runs converged, {free} collision-free, "
                  f"m mean {np.mean(ms) if ms else 0:.4f} max {max(ms) if ms else 0:.4f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--mounts", action="store_true")
    ap.add_argument("--home", action="store_true")
    ap.add_argument("--middle", action="store_true")
    ap.add_argument("--home-at", type=float, nargs=3, default=HOME, help="left TCP position (right: y mirrored)")
    a = ap.parse_args()
    HOME = tuple(a.home_at)
    if a.mounts:
        mounts()
    if a.home:
        home()
    if a.middle:
        middle()
