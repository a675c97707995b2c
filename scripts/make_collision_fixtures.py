#!/usr/bin/env python3
"""Reference self-collision results from Pinocchio + coal for the Rust collision tests.

Writes tests/fixtures/coal_self_collision_panda_arm.json and
tests/fixtures/coal_self_collision_bimanual.json:

    {"urdf": ..., "srdf": ..., "joint_names": [...], "fixed_joints": {name: value},
     "samples": [{"q": [...], "in_collision": bool, "pairs": [[link1, link2], ...],
                  "min_distance": float or null}, ...]}

* Geometry: the URDF's primitives (capsules as cylinder + 2 spheres, boxes), every
  pair of links not disabled in the SRDF ("enabled pairs").
* q: the arm joints (panda_arm: panda_joint1..7; bimanual: left_panda_joint1..7 then
  right_panda_joint1..7), uniform within the limits, seeded; the finger joints are
  fixed at 0 (closed), as listed in "fixed_joints".
* pairs: the enabled link pairs in collision (coal computeCollisions), sorted.
* min_distance: smallest distance over the enabled pairs when none collides
  (coal computeDistances), else null.  Coal's GJK is accurate to ~1e-6 m here.

Usage, from the repository root:
    .venv-peers/bin/python scripts/make_collision_fixtures.py [--samples 500] [--seed 4242]
"""

import argparse
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

ROBOTS = [
    ("coal_self_collision_panda_arm.json", "assets/robots/panda_arm.urdf", "assets/robots/panda_arm.srdf"),
    ("coal_self_collision_bimanual.json", "assets/robots/bimanual.urdf", "assets/robots/bimanual.srdf"),
]


def build(urdf, srdf):
    model = pin.buildModelFromUrdf(os.path.join(REPO, urdf))
    geom = pin.buildGeomFromUrdf(model, os.path.join(REPO, urdf), pin.GeometryType.COLLISION)
    glink = [model.frames[g.parentFrame].name for g in geom.geometryObjects]
    root = ET.parse(os.path.join(REPO, srdf)).getroot()
    disabled = {tuple(sorted((e.get("link1"), e.get("link2")))) for e in root.iter("disable_collisions")}
    for i in range(len(glink)):
        for j in range(i + 1, len(glink)):
            if glink[i] != glink[j] and tuple(sorted((glink[i], glink[j]))) not in disabled:
                geom.addCollisionPair(pin.CollisionPair(i, j))
    return model, geom, glink


def main(argv=None):
    ap = argparse.ArgumentParser(description="coal self-collision fixtures")
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--out", default=os.path.join(REPO, "tests", "fixtures"))
    args = ap.parse_args(argv)
    for k, (fname, urdf, srdf) in enumerate(ROBOTS):
        model, geom, glink = build(urdf, srdf)
        data, gdata = model.createData(), pin.GeometryData(geom)
        arm = [j for j in range(1, model.njoints) if "finger" not in model.names[j]]
        fingers = [j for j in range(1, model.njoints) if "finger" in model.names[j]]
        names = [model.names[j] for j in arm]
        rng = np.random.default_rng(args.seed + k)
        samples, ncoll = [], 0
        for _ in range(args.samples):
            q = pin.neutral(model)  # fingers 0
            for j in arm:
                i = model.joints[j].idx_q
                lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
                q[i] = lo + (hi - lo) * rng.random()
            pin.updateGeometryPlacements(model, data, geom, gdata, q)
            pin.computeCollisions(geom, gdata, False)
            pairs = sorted({
                tuple(sorted((glink[cp.first], glink[cp.second])))
                for cp, r in zip(geom.collisionPairs, gdata.collisionResults) if r.isCollision()
            })
            dmin = None
            if not pairs:
                pin.computeDistances(geom, gdata)
                dmin = float(min(r.min_distance for r in gdata.distanceResults))
            ncoll += bool(pairs)
            samples.append({
                "q": [float(q[model.joints[j].idx_q]) for j in arm],
                "in_collision": bool(pairs),
                "pairs": [list(p) for p in pairs],
                "min_distance": dmin,
            })
        doc = {
            "urdf": urdf, "srdf": srdf, "joint_names": names,
            "fixed_joints": {model.names[j]: 0.0 for j in fingers},
            "samples": samples,
        }
        out = os.path.join(args.out, fname)
        with open(out, "w") as f:
            json.dump(doc, f, separators=(",", ":"))
            f.write("\n")
        print(f"{fname}: {len(names)} joints, {len(geom.collisionPairs)} enabled geometry pairs, "
              f"{ncoll}/{args.samples} samples in collision, {os.path.getsize(out) / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
