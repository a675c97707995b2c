#!/usr/bin/env python3
"""Reference FK / Jacobian / manipulability fixtures from Pinocchio for the Rust tests.

Writes tests/fixtures/pinocchio_{panda,ur5,embedded,bimanual_left}.json, each

    {"urdf": path from the repository root, "base": link, "tip": link,
     "joint_names": the chain's movable joints, base -> tip,
     "samples": [{"q": [...], "pose": 4x4 row-major, "jacobian": 6xn row-major,
                  "manipulability": x}, ...]}

Conventions (those of goalgrasp's kinematics crate):
  * q: the chain's movable joints in order base -> tip; every other joint of the
    URDF (fingers, the other arm) is locked at 0 and is not part of q;
    q is drawn uniformly within the URDF limits (numpy default_rng(seed)).
  * pose: homogeneous transform of the TIP LINK's origin in the BASE LINK's frame.
  * jacobian: 6 x n geometric Jacobian of the tip origin, expressed in the base
    frame, rows [vx, vy, vz, wx, wy, wz] (linear first): Pinocchio's
    LOCAL_WORLD_ALIGNED frame Jacobian with both 3-row blocks rotated by
    R_world_base^T (identity when the base is the root).
  * manipulability: sqrt(det(J J^T)).
Floats are written with Python's repr (shortest round-trip, <= 17 digits).

Usage, from the repository root:
    .venv-peers/bin/python scripts/make_pinocchio_fixtures.py [--samples 1000] [--seed 20261212]

Self-checks (the script exits 1 if one fails): the Jacobian against central
finite differences of the pose, and manipulability 0.080165 at
q_ready = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] for the example-robot-data Panda.
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import pinocchio as pin

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ERD = "../shared/data/robots/example-robot-data/robots"

ROBOTS = [
    # file name, urdf (relative to the repo root), base, tip
    ("pinocchio_panda.json", f"{ERD}/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp"),
    # ROS-Industrial's standard tool flange frame tool0 (ee_link is the legacy
    # frame: same origin, axes rotated)
    ("pinocchio_ur5.json", f"{ERD}/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    ("pinocchio_embedded.json", "assets/robots/panda_arm.urdf", "panda_link0", "panda_hand_tcp"),
    ("pinocchio_bimanual_left.json", "assets/robots/bimanual.urdf", "torso", "left_panda_hand_tcp"),
]
Q_READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


def chain_model(urdf, base, tip):
    """Reduced model whose joints are exactly the movable joints on the base -> tip path."""
    full = pin.buildModelFromUrdf(urdf)
    fb, ft = full.getFrameId(base), full.getFrameId(tip)
    if fb >= len(full.frames) or ft >= len(full.frames):
        raise SystemExit(f"{urdf}: no frame {base} or {tip}")

    def ancestors(frame_id):
        j = full.frames[frame_id].parentJoint
        out = []
        while j > 0:
            out.append(j)
            j = full.parents[j]
        return out

    up_tip, up_base = ancestors(ft), ancestors(fb)
    if not set(up_base) <= set(up_tip):
        raise SystemExit(f"{urdf}: {base} is not an ancestor of {tip}")
    chain = sorted(set(up_tip) - set(up_base))
    lock = [j for j in range(1, full.njoints) if j not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    names = [model.names[j] for j in range(1, model.njoints)]
    assert names == [full.names[j] for j in chain], (names, chain)
    for j in range(1, model.njoints):
        if model.joints[j].nq != 1:
            raise SystemExit(f"{urdf}: joint {model.names[j]} is not 1-DOF")
    return model, names


def kinematics(model, data, q, fb, ft):
    pin.framesForwardKinematics(model, data, q)
    ob, ot = data.oMf[fb], data.oMf[ft]
    pose = (ob.inverse() * ot).homogeneous
    Jw = pin.computeFrameJacobian(model, data, q, ft, pin.LOCAL_WORLD_ALIGNED)
    Rt = ob.rotation.T
    J = np.vstack([Rt @ Jw[:3], Rt @ Jw[3:]])
    m = math.sqrt(max(np.linalg.det(J @ J.T), 0.0))
    return pose, J, m


def fd_jacobian(model, data, q, fb, ft, h=1e-6):
    n = len(q)
    J = np.zeros((6, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        Tp, _, _ = kinematics(model, data, q + dq, fb, ft)
        Tm, _, _ = kinematics(model, data, q - dq, fb, ft)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ ((Tp[:3, :3] + Tm[:3, :3]) / 2).T
        J[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
    return J


def nested(a):
    return [[float(x) for x in row] for row in a]


def main(argv=None):
    ap = argparse.ArgumentParser(description="Pinocchio reference fixtures")
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20261212)
    ap.add_argument("--out", default=os.path.join(REPO, "tests", "fixtures"))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    ok = True
    for k, (fname, urdf, base, tip) in enumerate(ROBOTS):
        path = os.path.normpath(os.path.join(REPO, urdf))
        model, names = chain_model(path, base, tip)
        data = model.createData()
        fb, ft = model.getFrameId(base), model.getFrameId(tip)
        lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        rng = np.random.default_rng(args.seed + k)
        samples = []
        fd_err = 0.0
        for s in range(args.samples):
            q = lo + (hi - lo) * rng.random(model.nq)
            pose, J, m = kinematics(model, data, q, fb, ft)
            if s < 50:
                fd_err = max(fd_err, np.abs(fd_jacobian(model, data, q, fb, ft) - J).max())
            samples.append({"q": [float(x) for x in q], "pose": nested(pose), "jacobian": nested(J), "manipulability": float(m)})
        doc = {"urdf": urdf, "base": base, "tip": tip, "joint_names": names, "samples": samples}
        out = os.path.join(args.out, fname)
        with open(out, "w") as f:
            json.dump(doc, f, separators=(",", ":"))
            f.write("\n")
        ms = np.array([s["manipulability"] for s in samples])
        print(f"{fname}: {urdf} {base} -> {tip}, {len(names)} joints {names}")
        print(f"    limits lo {np.round(lo, 4).tolist()} hi {np.round(hi, 4).tolist()}")
        print(f"    {len(samples)} samples, {os.path.getsize(out) / 1e6:.2f} MB, manipulability median {np.median(ms):.4f} max {ms.max():.4f}, "
              f"|J - finite differences| max {fd_err:.1e} (50 samples)")
        if fd_err > 1e-6:
            print("    FAIL: Jacobian does not match finite differences")
            ok = False
        if len(names) == 7 and "panda" in tip:
            _, _, m = kinematics(model, data, np.array(Q_READY), fb, ft)
            print(f"    manipulability at q_ready: {m:.6f}")
            if fname == "pinocchio_panda.json" and abs(m - 0.080165) > 5e-7:
                print("    FAIL: expected 0.080165 (peers/README.md)")
                ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
