#!/usr/bin/env python3
"""Pinocchio + coal peer of the collision query of `crates/kinematics/benches/sampler.rs`.

Reads the configs.json the Rust bench writes (robot URDF/SRDF paths, obstacles as
box size + 4x4 pose, 5000 seeded random q, and our free/colliding verdict and first
contact per q), builds the same robot and scene in Pinocchio + coal, and

* times `updateGeometryPlacements + computeCollisions(stop at first collision)` per
  configuration (median over batches of the whole list; also on the free-only subset,
  where no early exit is possible), from Python;
* checks agreement of the free/colliding verdicts with ours, and explains every
  disagreement (coal's smallest distance over the enabled pairs and the pairs involved).

Collision pairs are those our CollisionWorld tests: every pair of robot geometries on
different joints (links rigidly fixed together are skipped, e.g. hand and fingers),
minus URDF-adjacent links and the SRDF's disable_collisions pairs; plus every robot
geometry not fixed to the base against every obstacle (coal.Box).

Two robot geometry variants (both timed, both checked):
  urdf     - the URDF's shapes as Pinocchio loads them: each link is a cylinder + two
             end spheres (3 coal geometries);
  capsule  - the same after our loader's rule: a cylinder with two same-radius spheres
             at its ends (within 1e-6 m) becomes one coal.Capsule; what does not fit the
             rule (panda_hand: its cylinder is rotated by 1.57, not pi/2, so its ends
             miss the spheres by 6e-5 m) stays as it is.

Usage (after the Rust bench wrote target/bench/collision/configs.json):
    .venv-peers/bin/python scripts/peer_collision_pinocchio.py \
        [--configs target/bench/collision/configs.json] [--batches 7] [--json OUT.json]
"""

import argparse
import json
import os
import statistics
import sys
import time
import xml.etree.ElementTree as ET

import coal
import numpy as np
import pinocchio as pin

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def urdf_parents(urdf):
    """link -> parent link, from the URDF's joints."""
    root = ET.parse(urdf).getroot()
    return {j.find("child").get("link"): j.find("parent").get("link") for j in root.iter("joint")}


def srdf_disabled(srdf):
    root = ET.parse(srdf).getroot()
    return {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}


def fuse_capsules(gm):
    """A new GeometryModel where cylinder + 2 end spheres of the same radius are one capsule."""
    out = pin.GeometryModel()
    objs = list(gm.geometryObjects)
    used = [False] * len(objs)
    by_frame = {}
    for i, g in enumerate(objs):
        by_frame.setdefault(g.parentFrame, []).append(i)
    fused = []
    for idx in by_frame.values():
        for ci in idx:
            c = objs[ci]
            if not isinstance(c.geometry, coal.Cylinder):
                continue
            r, hl = c.geometry.radius, c.geometry.halfLength
            axis = c.placement.rotation[:, 2]
            ends = [c.placement.translation + axis * hl, c.placement.translation - axis * hl]
            found = []
            for e in ends:
                hit = next((si for si in idx if not used[si] and si != ci and isinstance(objs[si].geometry, coal.Sphere)
                            and abs(objs[si].geometry.radius - r) < 1e-9
                            and np.linalg.norm(objs[si].placement.translation - e) < 1e-6), None)
                found.append(hit)
            if None not in found and found[0] != found[1]:
                used[ci] = used[found[0]] = used[found[1]] = True
                fused.append(pin.GeometryObject(c.name + "_capsule", c.parentJoint, c.parentFrame,
                                                c.placement, coal.Capsule(r, 2 * hl)))
    for g in fused:
        out.addGeometryObject(g)
    for i, g in enumerate(objs):
        if not used[i]:
            out.addGeometryObject(pin.GeometryObject(g.name, g.parentJoint, g.parentFrame, g.placement, g.geometry))
    return out


def build(cfg, variant):
    full = pin.buildModelFromUrdf(cfg["urdf"])
    gfull = pin.buildGeomFromUrdf(full, cfg["urdf"], pin.COLLISION, package_dirs=[cfg["package_dir"]])
    names = cfg["joint_names"]
    lock = [j for j in range(1, full.njoints) if full.names[j] not in names]
    model, gm = pin.buildReducedModel(full, gfull, lock, pin.neutral(full))
    assert [model.names[j] for j in range(1, model.njoints)] == names, "joint order differs"
    if variant == "capsule":
        gm = fuse_capsules(gm)
    link = [model.frames[g.parentFrame].name for g in gm.geometryObjects]
    parents = urdf_parents(cfg["urdf"])
    disabled = srdf_disabled(cfg["srdf"])
    nrobot = gm.ngeoms
    self_pairs = 0
    for i in range(nrobot):
        for j in range(i + 1, nrobot):
            gi, gj = gm.geometryObjects[i], gm.geometryObjects[j]
            a, b = link[i], link[j]
            if gi.parentJoint == gj.parentJoint or parents.get(a) == b or parents.get(b) == a:
                continue
            if frozenset((a, b)) in disabled:
                continue
            gm.addCollisionPair(pin.CollisionPair(i, j))
            self_pairs += 1
    for ob in cfg["obstacles"]:
        pose = np.array(ob["pose"])
        go = pin.GeometryObject(ob["name"], 0, 0, pin.SE3(pose[:3, :3], pose[:3, 3]), coal.Box(*ob["size"]))
        oid = gm.addGeometryObject(go)
        link.append(ob["name"])
        for i in range(nrobot):
            if gm.geometryObjects[i].parentJoint != 0:  # fixed to the base: never moves
                gm.addCollisionPair(pin.CollisionPair(i, oid))
    return model, gm, link, self_pairs


def time_per_call(fn, qs, batches):
    per = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for q in qs:
            fn(q)
        per.append((time.perf_counter() - t0) / len(qs))
    return statistics.median(per), min(per), max(per)


def run_variant(cfg, variant, batches):
    model, gm, link, self_pairs = build(cfg, variant)
    data, gd = model.createData(), pin.GeometryData(gm)
    qs = [np.array(q) for q in cfg["q"]]
    ours_free = cfg["free"]

    def query(q):
        pin.updateGeometryPlacements(model, data, gm, gd, q)
        return pin.computeCollisions(gm, gd, True)

    coal_free = [not query(q) for q in qs]
    agree = sum(a == b for a, b in zip(coal_free, ours_free))
    disagreements = []
    for k, (a, b) in enumerate(zip(coal_free, ours_free)):
        if a == b:
            continue
        pin.updateGeometryPlacements(model, data, gm, gd, qs[k])
        pin.computeCollisions(gm, gd, False)
        pin.computeDistances(gm, gd)
        pairs = [(link[cp.first], link[cp.second], float(dr.min_distance))
                 for cp, cr, dr in zip(gm.collisionPairs, gd.collisionResults, gd.distanceResults)
                 if cr.isCollision() or dr.min_distance < 0.005]
        dmin = min(float(dr.min_distance) for dr in gd.distanceResults)
        disagreements.append({"index": k, "ours_free": b, "coal_free": a, "ours_contact": cfg["contact"][k],
                              "coal_min_distance": dmin, "coal_close_pairs": sorted(set(pairs))})
    free_qs = [q for q, f in zip(qs, coal_free) if f]
    all_t = time_per_call(query, qs, batches)
    free_t = time_per_call(query, free_qs, batches)

    # floor: the two binding calls on an empty scene (no geometry, no pair)
    gm0 = pin.GeometryModel()
    gd0 = pin.GeometryData(gm0)

    def empty(q):
        pin.updateGeometryPlacements(model, data, gm0, gd0, q)
        return pin.computeCollisions(gm0, gd0, True)

    floor = time_per_call(empty, qs, max(3, batches // 2))
    return {
        "variant": variant,
        "robot_geometries": gm.ngeoms - len(cfg["obstacles"]),
        "self_pairs": self_pairs,
        "pairs": len(gm.collisionPairs),
        "configs": len(qs),
        "coal_free": sum(coal_free),
        "ours_free": sum(ours_free),
        "agree": agree,
        "agree_share": agree / len(qs),
        "disagreements": disagreements,
        "us_all": {"median": all_t[0] * 1e6, "min": all_t[1] * 1e6, "max": all_t[2] * 1e6},
        "us_free_only": {"median": free_t[0] * 1e6, "min": free_t[1] * 1e6, "max": free_t[2] * 1e6},
        "us_fk_and_call_floor": floor[0] * 1e6,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configs", default=os.path.join(REPO, "target", "bench", "collision", "configs.json"))
    ap.add_argument("--batches", type=int, default=7)
    ap.add_argument("--variants", nargs="+", default=["urdf", "capsule"], choices=["urdf", "capsule"])
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    with open(args.configs) as f:
        cfg = json.load(f)
    print("python", sys.version.split()[0], "pinocchio", pin.__version__, "coal", getattr(coal, "__version__", "?"))
    print(f"{cfg['urdf']}\n{cfg['srdf']}\nobstacles: " + ", ".join(o["name"] for o in cfg["obstacles"]))
    results = []
    for v in args.variants:
        r = run_variant(cfg, v, args.batches)
        results.append(r)
        print(f"\n== {v}: {r['robot_geometries']} robot geometries, {r['self_pairs']} self pairs, {r['pairs']} pairs in all "
              f"(ours: {cfg['self_body_pairs']} self body pairs)")
        print(f"  updateGeometryPlacements + computeCollisions(stop at first), {r['configs']} q: "
              f"median {r['us_all']['median']:.2f} us/q (batches {r['us_all']['min']:.2f}-{r['us_all']['max']:.2f}); "
              f"free only ({r['coal_free']} q): {r['us_free_only']['median']:.2f} us; "
              f"FK + two binding calls on an empty scene: {r['us_fk_and_call_floor']:.2f} us")
        print(f"  verdicts: coal free {r['coal_free']}, ours free {r['ours_free']}, agree {r['agree']}/{r['configs']} "
              f"({100 * r['agree_share']:.2f}%)")
        for d in r["disagreements"][:10]:
            print(f"    q#{d['index']}: ours {'free' if d['ours_free'] else 'hit ' + ' vs '.join(d['ours_contact'])}, "
                  f"coal {'free' if d['coal_free'] else 'hit'}; coal min distance {d['coal_min_distance'] * 1e3:.3f} mm; "
                  f"close pairs {d['coal_close_pairs'][:4]}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"pinocchio": pin.__version__, "coal": getattr(coal, "__version__", "?"),
                       "python": sys.version.split()[0], "results": results}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
