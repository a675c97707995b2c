#!/usr/bin/env python3
"""Pinocchio + coal peer of the collision query of `crates/kinematics/benches/sampler.rs`.

Reads the configs.json the Rust bench writes (robot URDF/SRDF paths, obstacles as
box size + 4x4 pose, 5000 seeded random q, and our free/colliding verdict and first
contact per q), builds the same robot and scene in Pinocchio + coal, and

* times `updateGeometryPlacements + computeCollisions(stop at first collision)` per
  configuration (median over batches of the whole list; also on the free-only subset,
  where no early exit is possible), from Python;
* checks agreement of the free/colliding verdicts with ours, and explains every
  disagreement (coal's smallest distance over the enabled pairs and the pairs involved),
  on the random q and on near-contact q (a free and a colliding q bisected until they
  are 1e-5 rad apart, both ends; there coal's distance shows how close to contact they are).

Collision pairs are those our CollisionWorld tests: every pair of robot geometries on
different joints (links rigidly fixed together are skipped, e.g. hand and fingers),
minus URDF-adjacent links and the SRDF's disable_collisions pairs; plus every robot
geometry not fixed to the base against every obstacle (coal.Box).

Two robot geometry variants (both timed, both checked):
  urdf     - the URDF's shapes as Pinocchio loads them: each link is a cylinder + two
             end spheres (3 coal geometries);
  capsule  - the same after our loader's rule: a cylinder with two same-radius spheres
             at its ends (within 1e-6 m) becomes one coal.Capsule; what does not fit the
             rule (panda_hand and the second shape of panda_link7: their cylinders are
             turned by 1.57, not pi/2, so their ends miss the spheres by more than 1e-6 m,
             6e-5 m for the hand) stays as it is.

With --cpp, the same query also runs in a C++ loop (no Python in it): the script writes
each variant's geometry (shape, size, parent joint, placement), pairs and q list to a
text file, and a small C++ program, compiled once with the system g++ -O3 against the
pip package's headers and linked with its libpinocchio_collision/libcoal (the code the
Python bindings run), rebuilds the reduced model from the URDF, the GeometryModel from
the file, and times pinocchio::updateGeometryPlacements + computeCollisions(.., true).

Usage (after the Rust bench wrote target/bench/collision/configs.json):
    .venv-peers/bin/python scripts/peer_collision_pinocchio.py \
        [--configs target/bench/collision/configs.json] [--batches 7] [--cpp] [--json OUT.json]
"""

import argparse
import hashlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import sysconfig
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


CPP = r"""
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/collision/collision.hpp>
#include <coal/shape/geometric_shapes.h>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

// argv: urdf scene.txt batches. scene.txt: joint names (count, names), geometries
// (count; per line: parent_joint type a b c  R00..R22 t0 t1 t2; type 0 sphere(r) 1 capsule(r, full length)
// 2 cylinder(r, full length) 3 box(x, y, z)), pairs (count; i j), configurations (count; q...).
int main(int argc, char** argv) {
  if (argc < 4) { std::cerr << "usage: urdf scene batches\n"; return 2; }
  pinocchio::Model full, model;
  pinocchio::urdf::buildModel(argv[1], full);
  std::ifstream in(argv[2]);
  int batches = std::stoi(argv[3]);
  size_t nj; in >> nj;
  std::vector<std::string> names(nj);
  for (auto& n : names) in >> n;
  std::vector<pinocchio::JointIndex> lock;
  for (pinocchio::JointIndex j = 1; j < (pinocchio::JointIndex)full.njoints; ++j)
    if (std::find(names.begin(), names.end(), full.names[j]) == names.end()) lock.push_back(j);
  pinocchio::buildReducedModel(full, lock, pinocchio::neutral(full), model);
  for (size_t k = 0; k < nj; ++k)
    if (model.names[k + 1] != names[k]) { std::cerr << "joint order differs\n"; return 1; }
  pinocchio::GeometryModel gm;
  size_t ng; in >> ng;
  for (size_t g = 0; g < ng; ++g) {
    size_t joint; int type; double a, b, c; Eigen::Matrix3d R; Eigen::Vector3d t;
    in >> joint >> type >> a >> b >> c;
    for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) in >> R(i, j);
    in >> t[0] >> t[1] >> t[2];
    std::shared_ptr<coal::CollisionGeometry> shape;
    if (type == 0) shape = std::make_shared<coal::Sphere>(a);
    else if (type == 1) shape = std::make_shared<coal::Capsule>(a, b);
    else if (type == 2) shape = std::make_shared<coal::Cylinder>(a, b);
    else shape = std::make_shared<coal::Box>(a, b, c);
    gm.addGeometryObject(pinocchio::GeometryObject("g" + std::to_string(g), joint, 0, pinocchio::SE3(R, t), shape));
  }
  size_t np; in >> np;
  for (size_t p = 0; p < np; ++p) { size_t i, j; in >> i >> j; gm.addCollisionPair(pinocchio::CollisionPair(i, j)); }
  size_t nq; in >> nq;
  std::vector<Eigen::VectorXd> qs(nq, Eigen::VectorXd(model.nq));
  for (auto& q : qs) for (int i = 0; i < model.nq; ++i) in >> q[i];
  if (!in) { std::cerr << "bad scene file\n"; return 1; }
  pinocchio::Data data(model);
  pinocchio::GeometryData gd(gm);
  std::vector<Eigen::VectorXd> free_qs;
  size_t ncoll = 0;
  for (auto& q : qs) {
    pinocchio::updateGeometryPlacements(model, data, gm, gd, q);
    if (pinocchio::computeCollisions(gm, gd, true)) ++ncoll; else free_qs.push_back(q);
  }
  auto per_call = [&](const std::vector<Eigen::VectorXd>& set) {
    std::vector<double> per;
    size_t hits = 0;
    for (int b = 0; b < batches; ++b) {
      auto t0 = std::chrono::steady_clock::now();
      for (auto& q : set) {
        pinocchio::updateGeometryPlacements(model, data, gm, gd, q);
        hits += pinocchio::computeCollisions(gm, gd, true);
      }
      per.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / set.size());
    }
    std::sort(per.begin(), per.end());
    if (hits == 42424242) std::cout << "";  // keep the result alive
    return std::vector<double>{per[per.size() / 2], per.front(), per.back()};
  };
  auto all = per_call(qs);
  auto fr = per_call(free_qs);
  std::cout << "colliding " << ncoll << " free " << free_qs.size() << "\n";
  std::cout << "all " << all[0] << " " << all[1] << " " << all[2] << "\n";
  std::cout << "free " << fr[0] << " " << fr[1] << " " << fr[2] << "\n";
  return 0;
}
"""


def cpp_exe(cache):
    """Compile CPP once (cached by the hash of the source and the compile line); the path or None."""
    cxx = shutil.which("g++") or shutil.which("c++")
    prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    inc, lib = os.path.join(prefix, "include"), os.path.join(prefix, "lib")
    need = [os.path.join(inc, d) for d in ("eigen3", "urdfdom_headers", "coal", "pinocchio")]
    if not cxx or not all(os.path.isdir(d) for d in need):
        print("C++ peer skipped: no g++ or missing headers (pip install cmeel-eigen cmeel-urdfdom-headers)")
        return None
    defs = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
            "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
            "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "-DPINOCCHIO_WITH_COLLISION", "-DPINOCCHIO_WITH_HPP_FCL",
            "-DCOAL_BACKWARD_COMPATIBILITY_WITH_HPP_FCL", "-DCOAL_HAS_OCTOMAP", "-DCOAL_HAVE_OCTOMAP",
            "-DOCTOMAP_MAJOR_VERSION=1", "-DOCTOMAP_MINOR_VERSION=10", "-DOCTOMAP_PATCH_VERSION=0",
            "-DPINOCCHIO_WITH_URDFDOM", "-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
            "-DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0", "-DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"]
    libs = [f"-L{lib}", f"-Wl,-rpath,{lib}", "-lpinocchio_collision", "-lpinocchio_parsers", "-lpinocchio_default",
            "-lcoal", "-loctomap", "-lurdfdom_model", "-lboost_filesystem", "-lboost_serialization"]
    flags = ["-std=c++17", "-O3", "-DNDEBUG", *defs, f"-I{inc}", f"-I{os.path.join(inc, 'eigen3')}",
             f"-I{os.path.join(inc, 'urdfdom_headers')}"]
    key = hashlib.sha256((CPP + " ".join(flags + libs)).encode()).hexdigest()[:16]
    os.makedirs(cache, exist_ok=True)
    exe = os.path.join(cache, f"peer_collision_{key}")
    if os.access(exe, os.X_OK):
        return exe
    src = exe + ".cpp"
    with open(src, "w") as f:
        f.write(CPP)
    t0 = time.time()
    r = subprocess.run([cxx, *flags, src, "-o", exe + ".tmp", *libs], capture_output=True, text=True)
    if r.returncode:
        print(r.stderr[-4000:])
        print("C++ peer skipped: compile failed")
        return None
    os.replace(exe + ".tmp", exe)
    print(f"C++ peer compiled in {time.time() - t0:.0f} s ({os.path.basename(cxx)} -O3 -DNDEBUG, generic x86-64)")
    return exe


def write_scene(path, cfg, gm):
    """The GeometryModel, its pairs and the q list as the C++ program reads them."""
    lines = [str(len(cfg["joint_names"])), " ".join(cfg["joint_names"]), str(gm.ngeoms)]
    for g in gm.geometryObjects:
        s = g.geometry
        if isinstance(s, coal.Sphere):
            t, a = 0, (s.radius, 0, 0)
        elif isinstance(s, coal.Capsule):
            t, a = 1, (s.radius, 2 * s.halfLength, 0)
        elif isinstance(s, coal.Cylinder):
            t, a = 2, (s.radius, 2 * s.halfLength, 0)
        elif isinstance(s, coal.Box):
            t, a = 3, tuple(2 * s.halfSide)
        else:
            raise ValueError(f"unsupported shape {type(s).__name__}")
        R, p = g.placement.rotation, g.placement.translation
        lines.append(" ".join([str(g.parentJoint), str(t)] + [repr(float(x)) for x in (*a, *R.reshape(-1), *p)]))
    lines.append(str(len(gm.collisionPairs)))
    lines += [f"{cp.first} {cp.second}" for cp in gm.collisionPairs]
    lines.append(str(len(cfg["q"])))
    lines += [" ".join(repr(float(x)) for x in q) for q in cfg["q"]]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def run_cpp(exe, cfg, gm, variant, batches, workdir):
    scene = os.path.join(workdir, f"peer_scene_{variant}.txt")
    write_scene(scene, cfg, gm)
    r = subprocess.run([exe, cfg["urdf"], scene, str(batches)], capture_output=True, text=True)
    if r.returncode:
        print(r.stderr[-2000:])
        return None
    out = {}
    for line in r.stdout.splitlines():
        k, *v = line.split()
        out[k] = v
    med = lambda v: {"median": float(v[0]), "min": float(v[1]), "max": float(v[2])}
    return {"free": int(out["colliding"][2]), "us_all": med(out["all"]), "us_free_only": med(out["free"])}


def time_per_call(fn, qs, batches):
    per = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for q in qs:
            fn(q)
        per.append((time.perf_counter() - t0) / len(qs))
    return statistics.median(per), min(per), max(per)


def run_variant(cfg, variant, batches, exe=None, workdir="."):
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
    # near-contact configurations (bisected to 1e-5 rad of our boundary)
    bq = [np.array(q) for q in cfg.get("boundary_q", [])]
    bours = cfg.get("boundary_free", [])
    bcoal, bdist = [], []
    for q in bq:
        bcoal.append(not query(q))
        pin.updateGeometryPlacements(model, data, gm, gd, q)
        pin.computeDistances(gm, gd)
        bdist.append(min(float(dr.min_distance) for dr in gd.distanceResults))
    bdis = [{"index": k, "ours_free": o, "coal_free": c, "coal_min_distance": dd}
            for k, (o, c, dd) in enumerate(zip(bours, bcoal, bdist)) if o != c]
    side = lambda want: [dd for o, dd in zip(bours, bdist) if o == want]
    boundary = {
        "configs": len(bq), "agree": len(bq) - len(bdis), "disagreements": bdis,
        "coal_distance_ours_free": {"median": statistics.median(side(True)), "min": min(side(True)), "max": max(side(True))}
        if side(True) else None,
        "coal_distance_ours_colliding": {"median": statistics.median(side(False)), "min": min(side(False)),
                                         "max": max(side(False))} if side(False) else None,
    }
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
    cpp = run_cpp(exe, cfg, gm, variant, 2 * batches + 1, workdir) if exe else None
    return {
        "boundary": boundary,
        "cpp": cpp,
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
    ap.add_argument("--cpp", action="store_true", help="also time the query in a C++ loop (compiled once, cached)")
    ap.add_argument("--cpp-cache", default=os.path.join(REPO, "target", "bench", "collision", "peer_cpp"))
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    with open(args.configs) as f:
        cfg = json.load(f)
    print("python", sys.version.split()[0], "pinocchio", pin.__version__, "coal", getattr(coal, "__version__", "?"))
    print(f"{cfg['urdf']}\n{cfg['srdf']}\nobstacles: " + ", ".join(o["name"] for o in cfg["obstacles"]))
    exe = cpp_exe(args.cpp_cache) if args.cpp else None
    workdir = os.path.dirname(os.path.abspath(args.json or args.configs))
    results = []
    for v in args.variants:
        r = run_variant(cfg, v, args.batches, exe, workdir)
        results.append(r)
        print(f"\n== {v}: {r['robot_geometries']} robot geometries, {r['self_pairs']} self pairs, {r['pairs']} pairs in all "
              f"(ours: {cfg['self_body_pairs']} self body pairs)")
        print(f"  updateGeometryPlacements + computeCollisions(stop at first), {r['configs']} q: "
              f"median {r['us_all']['median']:.2f} us/q (batches {r['us_all']['min']:.2f}-{r['us_all']['max']:.2f}); "
              f"free only ({r['coal_free']} q): {r['us_free_only']['median']:.2f} us; "
              f"FK + two binding calls on an empty scene: {r['us_fk_and_call_floor']:.2f} us")
        if r["cpp"]:
            c = r["cpp"]
            print(f"  C++ loop: median {c['us_all']['median']:.2f} us/q (batches {c['us_all']['min']:.2f}-{c['us_all']['max']:.2f}); "
                  f"free only: {c['us_free_only']['median']:.2f} us; C++ free count {c['free']} (Python {r['coal_free']})")
        print(f"  verdicts: coal free {r['coal_free']}, ours free {r['ours_free']}, agree {r['agree']}/{r['configs']} "
              f"({100 * r['agree_share']:.2f}%)")
        b = r["boundary"]
        if b["configs"]:
            fmt = lambda x: "n/a" if x is None else (f"median {x['median'] * 1e3:.4f} mm, range {x['min'] * 1e3:.4f} to "
                                                     f"{x['max'] * 1e3:.4f} mm")
            print(f"  near-contact q (bisected to 1e-5 rad): agree {b['agree']}/{b['configs']}; coal min distance where ours "
                  f"is free: {fmt(b['coal_distance_ours_free'])}; where ours collides: {fmt(b['coal_distance_ours_colliding'])}")
            for d in b["disagreements"][:10]:
                print(f"    boundary q#{d['index']}: ours {'free' if d['ours_free'] else 'hit'}, coal "
                      f"{'free' if d['coal_free'] else 'hit'}, coal min distance {d['coal_min_distance'] * 1e3:.5f} mm")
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
