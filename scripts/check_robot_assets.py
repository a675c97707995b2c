#!/usr/bin/env python3
"""Check goalgrasp's robot assets against the published Panda parameters and example-robot-data.

1. FK of assets/robots/panda_arm.urdf (Pinocchio) == the modified-DH formula of
   Franka's documentation at panda_link8, and == example-robot-data's panda.urdf
   at panda_link8, panda_hand and panda_hand_tcp, over random q within limits.
2. The bimanual arms have the same chain as the single arm (relative to their bases).
3. Each capsule / box encloses the franka_description collision mesh of its
   link (prints mesh bounds, the capsule, and the worst vertex margin).
4. Self-collision of random configurations with the SRDF applied, our primitives vs
   the real meshes (example-robot-data panda.urdf + panda.srdf).

Run from the repository root:  .venv-peers/bin/python scripts/check_robot_assets.py [--refit]
--refit also redoes the minimum-volume capsule fit behind make_robot_assets.CAPSULES
(Nelder-Mead from 4 PCA starts, needs scipy) and prints it.
CHECK_SAMPLES=N sets the number of random configurations of check 4 (default 2000).
Exit status 1 if a check fails.
"""

import math
import os
import struct
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import make_robot_assets as mra  # noqa: E402

ERD = os.path.normpath(os.path.join(REPO, "..", "shared", "data", "robots", "example-robot-data", "robots"))
ERD_PANDA = os.path.join(ERD, "panda_description", "urdf", "panda.urdf")
MESHES = os.path.join(ERD, "panda_description", "meshes", "collision")
OURS = os.path.join(REPO, "assets", "robots", "panda_arm.urdf")
BIMANUAL = os.path.join(REPO, "assets", "robots", "bimanual.urdf")

failed = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failed.append(what)


def dh_fk(q):
    """Modified DH (Craig): T = prod RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    T = np.eye(4)
    for i in range(8):
        a, d, al = mra.DH_A[i], mra.DH_D[i], mra.DH_ALPHA[i]
        th = q[i] if i < 7 else 0.0
        ca, sa, ct, st = math.cos(al), math.sin(al), math.cos(th), math.sin(th)
        A = np.array([
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0, 0, 0, 1],
        ])
        T = T @ A
    return T


def arm_model(path, prefix=""):
    full = pin.buildModelFromUrdf(path)
    lock = [full.getJointId(prefix + n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    if prefix:
        other = "right_" if prefix == "left_" else "left_"
        lock += [j for j in range(1, full.njoints) if full.names[j].startswith(other)]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


def placements(model, q, frames, base):
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    ob = d.oMf[model.getFrameId(base)]
    return {f: (ob.inverse() * d.oMf[model.getFrameId(f)]).homogeneous for f in frames}


def read_stl(p):
    b = open(p, "rb").read()
    if b[:5] == b"solid" and b"facet" in b[:300]:
        v = [list(map(float, l.split()[1:4])) for l in b.decode().splitlines() if l.strip().startswith("vertex")]
        return np.unique(np.array(v), axis=0)
    n = struct.unpack("<I", b[80:84])[0]
    a = np.frombuffer(b[84:84 + n * 50], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    return np.unique(a["v"].reshape(-1, 3).astype(float), axis=0)


def seg_dist(P, a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    ab = b - a
    t = np.clip(((P - a) @ ab) / max(ab @ ab, 1e-12), 0, 1)
    return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)


def link_pairs_in_collision(path, package_dirs, qs):
    model = pin.buildModelFromUrdf(path)
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION, package_dirs=package_dirs)
    gl = [model.frames[g.parentFrame].name for g in geom.geometryObjects]
    for i in range(len(gl)):
        for j in range(i + 1, len(gl)):
            if gl[i] != gl[j]:
                geom.addCollisionPair(pin.CollisionPair(i, j))
    data, gdata = model.createData(), pin.GeometryData(geom)
    out = []
    for q in qs:
        pin.updateGeometryPlacements(model, data, geom, gdata, q)
        pin.computeCollisions(geom, gdata, False)
        out.append({tuple(sorted((gl[cp.first], gl[cp.second]))) for cp, r in zip(geom.collisionPairs, gdata.collisionResults) if r.isCollision()})
    return out


def mesh_comparison(ours_full, n):
    """Self-collision of our primitives vs the real collision meshes (example-robot-data panda.urdf)."""
    import xml.etree.ElementTree as ET

    rng = np.random.default_rng(1)
    lo, hi = ours_full.lowerPositionLimit, ours_full.upperPositionLimit
    qs = [lo + (hi - lo) * rng.random(ours_full.nq) for _ in range(n)]
    a = link_pairs_in_collision(OURS, [], qs)
    b = link_pairs_in_collision(ERD_PANDA, [os.path.join(ERD, "..", "..")], qs)
    srdf = ET.parse(os.path.join(REPO, "assets", "robots", "panda_arm.srdf")).getroot()
    dis = {tuple(sorted((e.get("link1"), e.get("link2")))) for e in srdf.iter("disable_collisions")}
    srdf_erd = ET.parse(os.path.join(ERD, "panda_description", "srdf", "panda.srdf")).getroot()
    dis_erd = {tuple(sorted((e.get("link1"), e.get("link2")))) for e in srdf_erd.iter("disable_collisions")}
    ca = sum(bool(s - dis) for s in a)
    cb = sum(bool(s - dis_erd) for s in b)
    missed = sum(bool((sb - dis_erd) and not (sa - dis)) for sa, sb in zip(a, b))
    print(f"\nself-collision over {n} random q (SRDF applied): ours (primitives) {100 * ca / n:.1f} %, "
          f"example-robot-data meshes + panda.srdf {100 * cb / n:.1f} %; mesh collisions our model misses: {missed}")
    check(missed == 0, "every self-collision of the real meshes is also one of the primitives")
    pairs = sorted({p for s in a + b for p in s if p not in dis})
    print("  enabled pair                         ours   meshes")
    for p in pairs:
        print(f"  {p[0] + ' - ' + p[1]:36s} {sum(p in s for s in a):5d}  {sum(p in s for s in b):5d}")


def refit():
    from scipy.optimize import minimize

    print("\nminimum-volume capsules around the collision meshes (link frame):")
    for i in range(8):
        P = read_stl(os.path.join(MESHES, f"link{i}.stl"))
        c = P.mean(0)
        ax = np.linalg.svd(P - c, full_matrices=False)[2][0]
        pr = (P - c) @ ax

        def vol(x):
            r = seg_dist(P, x[:3], x[3:]).max()
            return math.pi * r * r * np.linalg.norm(x[3:] - x[:3]) + 4 / 3 * math.pi * r**3

        best = min(
            (minimize(vol, np.r_[c + ax * pr.min() * f, c + ax * pr.max() * f], method="Nelder-Mead",
                      options=dict(maxiter=20000, xatol=1e-6, fatol=1e-9)) for f in (0.3, 0.5, 0.7, 0.9)),
            key=lambda r: r.fun,
        )
        a, b = best.x[:3], best.x[3:]
        print(f"  panda_link{i}: p {np.round(a, 4)} q {np.round(b, 4)} r {seg_dist(P, a, b).max():.4f}")


def main():
    rng = np.random.default_rng(0)
    ours = arm_model(OURS)
    erd = arm_model(ERD_PANDA)
    check(ours.nq == 7 and erd.nq == 7, f"7 arm joints (ours {ours.nq}, erd {erd.nq})")
    check(list(ours.names)[1:] == [f"panda_joint{i}" for i in range(1, 8)], "joint names panda_joint1..7 in order")
    check(np.allclose(ours.lowerPositionLimit, mra.Q_MIN) and np.allclose(ours.upperPositionLimit, mra.Q_MAX), "position limits")
    check(np.allclose(ours.velocityLimit, mra.DQ_MAX), "velocity limits")
    frames = ["panda_link8", "panda_hand", "panda_hand_tcp"]
    err_dh = err_erd = 0.0
    for _ in range(2000):
        q = ours.lowerPositionLimit + (ours.upperPositionLimit - ours.lowerPositionLimit) * rng.random(7)
        a = placements(ours, q, frames, "panda_link0")
        b = placements(erd, q, frames, "panda_link0")
        err_dh = max(err_dh, np.abs(a["panda_link8"] - dh_fk(q)).max())
        err_erd = max(err_erd, max(np.abs(a[f] - b[f]).max() for f in frames))
    check(err_dh < 1e-12, f"FK(panda_arm.urdf) == modified DH at panda_link8: max |dT| = {err_dh:.2e}")
    check(err_erd < 1e-12, f"FK(panda_arm.urdf) == example-robot-data panda.urdf at link8/hand/tcp: max |dT| = {err_erd:.2e}")
    qr = np.array(mra.Q_READY)
    print("  TCP at ready (ours):\n", np.round(placements(ours, qr, ["panda_hand_tcp"], "panda_link0")["panda_hand_tcp"], 6))

    # bimanual arms == single arm relative to their bases
    if os.path.exists(BIMANUAL):
        for side in ("left", "right"):
            m = arm_model(BIMANUAL, side + "_")
            err = 0.0
            for _ in range(200):
                q = m.lowerPositionLimit + (m.upperPositionLimit - m.lowerPositionLimit) * rng.random(7)
                a = placements(m, q, [side + "_panda_hand_tcp"], side + "_panda_link0")[side + "_panda_hand_tcp"]
                b = placements(ours, q, ["panda_hand_tcp"], "panda_link0")["panda_hand_tcp"]
                err = max(err, np.abs(a - b).max())
            check(m.nq == 7 and err < 1e-12, f"bimanual {side} arm chain == panda_arm.urdf (7 joints, max |dT| = {err:.1e})")
            t = placements(m, np.array(mra.BIMANUAL_READY[side]), [side + "_panda_hand_tcp"], "torso")[side + "_panda_hand_tcp"]
            print(f"  {side} TCP at the bimanual ready state, torso frame: {np.round(t[:3, 3], 4)}, z axis {np.round(t[:3, 2], 3)}")

    # enclosure of the collision meshes
    print("\nlink       mesh min                  mesh max                 primitive                                   worst margin")
    for i in range(8):
        name = f"panda_link{i}"
        P = read_stl(os.path.join(MESHES, f"link{i}.stl"))
        p, q, r = mra.CAPSULES[name]
        margin = r - seg_dist(P, p, q).max()
        print(f"{name:11s}{np.round(P.min(0), 3)!s:26s}{np.round(P.max(0), 3)!s:25s}capsule {p}-{q} r={r}  {margin * 1000:6.1f} mm")
        check(margin >= 0, f"{name} capsule encloses link{i}.stl")
    for name, mesh, (c, s), mirror in (
        ("panda_hand", "hand.stl", mra.HAND_BOX, False),
        ("panda_leftfinger", "finger.stl", mra.LEFT_FINGER_BOX, False),
        ("panda_rightfinger", "finger.stl", mra.RIGHT_FINGER_BOX, True),
    ):
        P = read_stl(os.path.join(MESHES, mesh))
        if mirror:  # franka_description rotates the right finger mesh by pi about z
            P = P * np.array([-1, -1, 1])
        lo, hi = np.array(c) - np.array(s) / 2, np.array(c) + np.array(s) / 2
        margin = min((P - lo).min(), (hi - P).min())
        print(f"{name:11s}{np.round(P.min(0), 3)!s:26s}{np.round(P.max(0), 3)!s:25s}box {np.round(lo, 4)}..{np.round(hi, 4)}  {margin * 1000:6.1f} mm")
        check(margin >= -1e-9, f"{name} box encloses {mesh}")

    mesh_comparison(ours_full=pin.buildModelFromUrdf(OURS), n=int(os.environ.get("CHECK_SAMPLES", "2000")))

    if failed:
        print("\nFAILED:", *failed, sep="\n  ")
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    if "--refit" in sys.argv[1:]:
        refit()
    sys.exit(main())
