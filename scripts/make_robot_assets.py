#!/usr/bin/env python3
"""Write goalgrasp's embedded robot descriptions.

Writes (paths relative to the repository root):

    assets/robots/panda_arm.urdf   one Franka Emika Panda, primitives only (no meshes)
    assets/robots/panda_arm.srdf   its disabled collision pairs, group "arm"
    assets/robots/bimanual.urdf    a fixed torso with two Pandas, links prefixed left_/right_
    assets/robots/bimanual.srdf    its disabled collision pairs, groups "left_arm"/"right_arm"

The URDFs are pure Python (no dependencies).  The SRDFs need Pinocchio + coal
(`pip install pin`): pairs of links are sampled over random configurations, as
the MoveIt setup assistant does, and a pair is disabled when it is adjacent,
in collision at the default (ready) state, always in collision, or never in
collision over all samples.

Usage (from the repository root):

    .venv-peers/bin/python scripts/make_robot_assets.py            # URDF + SRDF
    .venv-peers/bin/python scripts/make_robot_assets.py --no-srdf  # URDF only
    .venv-peers/bin/python scripts/make_robot_assets.py --samples 20000 --seed 7

Same arguments, same files (the sampler is seeded).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT_DIR = os.path.join(REPO, "assets", "robots")

PI = math.pi

# ---------------------------------------------------------------------------
# Published Panda parameters (Franka Control Interface documentation,
# "Robot and interface specifications": Denavit-Hartenberg parameters in
# Craig's modified convention, plus the joint-space limits).
#
#   T_{i-1,i} = RotX(alpha_i) * TransX(a_i) * RotZ(theta_i) * TransZ(d_i)
#
# Rows 1-7 are the joints, row 8 the flange (theta_8 = 0, fixed).
# ---------------------------------------------------------------------------
DH_A = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0]
DH_D = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0, 0.107]
DH_ALPHA = [0.0, -PI / 2, PI / 2, PI / 2, -PI / 2, PI / 2, PI / 2, 0.0]
Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
DQ_MAX = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
TAU_MAX = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
# Hand: flange -> hand is -pi/4 about z; the TCP is 0.1034 m along the hand z;
# the finger joints sit 0.0584 m along the hand z and open 0 .. 0.04 m each.
HAND_YAW = -PI / 4
TCP_Z = 0.1034
FINGER_Z = 0.0584
FINGER_MAX = 0.04
# Ready pose (franka_ros / MoveIt "ready"), used as the SRDF default state.
Q_READY = [0.0, -PI / 4, 0.0, -3 * PI / 4, 0.0, PI / 2, PI / 4]

# ---------------------------------------------------------------------------
# Collision primitives, in each link's frame.
# Capsules (segment endpoints p, q and radius r) are minimum-volume capsules
# around the Panda collision meshes of franka_description
# (example-robot-data/robots/panda_description/meshes/collision/linkN.stl),
# endpoints rounded to 1 mm, radius = enclosing radius + >= 3 mm rounded up to
# 5 mm.  scripts/check_robot_assets.py checks enclosure (--refit: redo the fit,
# needs scipy).
# A capsule is written as one <cylinder> plus two <sphere>s (urdfdom and
# Pinocchio cannot read <capsule>), as in example-robot-data's
# panda_collision.urdf.
# ---------------------------------------------------------------------------
CAPSULES = {
    "panda_link0": ((-0.059, 0.0, 0.030), (0.0, 0.0, 0.050), 0.110),
    "panda_link1": ((0.0, -0.054, 0.002), (0.0, 0.0, -0.141), 0.080),
    "panda_link2": ((0.0, 0.0, 0.054), (0.0, -0.144, -0.002), 0.080),
    "panda_link3": ((-0.010, -0.006, -0.090), (0.082, 0.042, 0.0), 0.075),
    "panda_link4": ((-0.079, 0.085, 0.001), (0.0, 0.002, 0.041), 0.075),
    "panda_link5": ((0.0, 0.064, 0.0), (0.0, 0.010, -0.237), 0.075),
    "panda_link6": ((0.020, 0.006, 0.017), (0.086, 0.008, -0.001), 0.080),
    "panda_link7": ((-0.011, -0.010, 0.072), (0.035, 0.033, 0.083), 0.055),
}
# Boxes: (center xyz, size xyz) in the link frame, around hand.stl / finger.stl.
HAND_BOX = ((0.0, -0.002, 0.020), (0.066, 0.210, 0.094))
LEFT_FINGER_BOX = ((0.0, 0.0134, 0.027), (0.022, 0.0272, 0.054))
RIGHT_FINGER_BOX = ((0.0, -0.0134, 0.027), (0.022, 0.0272, 0.054))

# Approximate link masses [kg] (order of magnitude of the published Panda
# dynamics; the kinematics does not use them).  Inertia tensors are those of
# a uniform solid cylinder/box filling the collision primitive.
MASSES = {
    "panda_link0": 0.63,
    "panda_link1": 4.97,
    "panda_link2": 0.65,
    "panda_link3": 3.23,
    "panda_link4": 3.59,
    "panda_link5": 1.23,
    "panda_link6": 1.67,
    "panda_link7": 0.74,
    "panda_hand": 0.73,
    "panda_leftfinger": 0.015,
    "panda_rightfinger": 0.015,
}
TINY_MASS = 1e-3  # frame-only links (link8, hand_tcp): loadable, negligible

# ---------------------------------------------------------------------------
# Bimanual robot: a fixed pedestal/torso "torso" (root, box collision) with two
# Pandas.  Arm base i is placed at MOUNT_XYZ[i] with orientation MOUNT_RPY[i]
# in the torso frame (= world).  The table top is expected at z ~ 0.75 m,
# x ~ 0.4 .. 0.9 m in front of the torso.
# ---------------------------------------------------------------------------
TORSO_BOX = ((-0.175, 0.0, 0.55), (0.35, 0.44, 1.10))  # center, size: x -0.35..0, |y| <= 0.22, z 0..1.1
MOUNT_XYZ = {"left": (0.0, 0.25, 1.0), "right": (0.0, -0.25, 1.0)}
# Each base is turned so that its z axis (joint 1) points forward and 30 deg
# outward, horizontal: rpy = (0, pi/2, +-pi/6), i.e. Rz(+-pi/6) Ry(pi/2); base x
# points down.  The two mounts are mirror images about the x-z plane.  Chosen by
# IK sampling (scripts/robot_asset_search.py --mounts) over table goals
# x 0.45..0.85, |y| <= 0.3, z 0.80: of the mounts tried (upright; forward;
# forward tilted +-45 deg; forward turned 20/30/40 deg in or out) this one
# reaches ~90 % of top-down and side grasps and gives the table-middle goal
# (0.6, 0, 0.8) a mean manipulability ~0.07-0.08 (the Panda at its own ready
# pose: 0.08).
MOUNT_RPY = {"left": (0.0, PI / 2, PI / 6), "right": (0.0, PI / 2, -PI / 6)}
# Default ("ready") state of each bimanual arm: a collision-free IK solution
# with the TCP at (0.65, +-0.35, 1.05) in the torso frame (0.3 m above the
# table), pointing down, >= 0.25 rad inside the limits, largest manipulability
# (0.076) of 1000 seeded IK solves: scripts/robot_asset_search.py --home
# --home-at 0.65 0.35 1.05; rounded to 1e-4 rad. The left arm's is the right's
# mirror image (q1, q3, q5 negated; q7 turned so that the tool has the yaw the
# search gave), on the right arm's branch. The search's own left solution
# (2.2356, 1.4478, 2.2581, -2.46, 0.5969, 1.6935, 0.0468) is the same tool pose
# with the shoulder flipped (q1 + pi, -q2, q3 + pi): from it nearly every reach
# and transport of the left arm swung round to the other branch (tool paths
# 7-16 times the straight distance).
BIMANUAL_READY = {
    "left": [-0.9065, -1.4471, -0.8835, -2.4599, 0.5975, 1.6931, 0.0462],
    "right": [0.9065, -1.4471, 0.8835, -2.4599, -0.5975, 1.6931, 1.5246],
}


# ---------------------------------------------------------------------------
# Small 3D helpers (no numpy needed for the URDF part)
# ---------------------------------------------------------------------------
def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def rpy_from_matrix(r):
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.atan2(-r[2][0], math.hypot(r[0][0], r[1][0]))
    if abs(math.cos(pitch)) < 1e-12:
        roll = 0.0
        yaw = math.atan2(-r[0][1], r[1][1])
    else:
        roll = math.atan2(r[2][1], r[2][2])
        yaw = math.atan2(r[1][0], r[0][0])
    return roll, pitch, yaw


def matrix_z_to(d):
    """A rotation whose z axis is the unit vector d (Rodrigues from z)."""
    n = math.sqrt(sum(x * x for x in d))
    d = [x / n for x in d]
    z = [0.0, 0.0, 1.0]
    c = d[2]
    if c > 1 - 1e-12:
        return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    if c < -1 + 1e-12:
        return [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    axis = [z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]]
    s = math.sqrt(sum(x * x for x in axis))
    k = [x / s for x in axis]
    kx = [[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]
    kk = matmul(kx, kx)
    return [[(1 if i == j else 0) + s * kx[i][j] + (1 - c) * kk[i][j] for j in range(3)] for i in range(3)]


def fmt(x: float) -> str:
    if abs(x) < 1e-12:
        return "0"
    if float(x).is_integer() and abs(x) < 1e6:
        return str(int(x))
    return repr(float(x))


def fmt_len(x: float) -> str:
    """Lengths derived from rounded inputs: print to 0.1 um."""
    x = round(x, 7)
    return fmt(x)


def vec(v, f=fmt):
    return " ".join(f(x) for x in v)


def dh_to_origin(a, d, alpha):
    """Modified DH row -> URDF joint origin (xyz, rpy) at theta = 0.

    RotX(alpha) TransX(a) TransZ(d) = Trans(a, -d sin(alpha), d cos(alpha)) RotX(alpha),
    and the joint then rotates about the child's z axis.
    """
    xyz = [a, -d * math.sin(alpha), d * math.cos(alpha)]
    xyz = [0.0 if abs(x) < 1e-12 else x for x in xyz]
    return xyz, [alpha, 0.0, 0.0]


# ---------------------------------------------------------------------------
# XML writers
# ---------------------------------------------------------------------------
@dataclass
class Inertial:
    mass: float
    com: tuple
    rpy: tuple
    diag: tuple  # principal moments in the rotated frame


def cylinder_inertia(m, r, h):
    ixx = m * (3 * r * r + h * h) / 12.0
    return (ixx, ixx, m * r * r / 2.0)


def box_inertia(m, s):
    x, y, z = s
    return (m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0)


def sig(x):
    return repr(float(f"{x:.6g}"))


def inertial_xml(i: Inertial, ind):
    p = ind
    return (
        f"{p}<inertial>\n"
        f'{p}  <origin xyz="{vec(i.com, fmt_len)}" rpy="{vec(i.rpy)}"/>\n'
        f'{p}  <mass value="{sig(i.mass)}"/>\n'
        f'{p}  <inertia ixx="{sig(i.diag[0])}" ixy="0" ixz="0" iyy="{sig(i.diag[1])}" iyz="0" izz="{sig(i.diag[2])}"/>\n'
        f"{p}</inertial>\n"
    )


def capsule_xml(p, q, r, ind):
    mid = [(a + b) / 2 for a, b in zip(p, q)]
    d = [b - a for a, b in zip(p, q)]
    length = math.sqrt(sum(x * x for x in d))
    rpy = rpy_from_matrix(matrix_z_to(d))
    out = (
        f"{ind}<collision>\n"
        f'{ind}  <origin xyz="{vec(mid, fmt_len)}" rpy="{vec(rpy)}"/>\n'
        f'{ind}  <geometry><cylinder radius="{fmt_len(r)}" length="{fmt_len(length)}"/></geometry>\n'
        f"{ind}</collision>\n"
    )
    for end in (p, q):
        out += (
            f"{ind}<collision>\n"
            f'{ind}  <origin xyz="{vec(end, fmt_len)}" rpy="0 0 0"/>\n'
            f'{ind}  <geometry><sphere radius="{fmt_len(r)}"/></geometry>\n'
            f"{ind}</collision>\n"
        )
    return out


def capsule_inertial(name):
    p, q, r = CAPSULES[name]
    mid = [(a + b) / 2 for a, b in zip(p, q)]
    d = [b - a for a, b in zip(p, q)]
    length = math.sqrt(sum(x * x for x in d))
    rpy = rpy_from_matrix(matrix_z_to(d))
    return Inertial(MASSES[name], mid, rpy, cylinder_inertia(MASSES[name], r, length + r))


def box_xml(center, size, ind):
    return (
        f"{ind}<collision>\n"
        f'{ind}  <origin xyz="{vec(center, fmt_len)}" rpy="0 0 0"/>\n'
        f'{ind}  <geometry><box size="{vec(size, fmt_len)}"/></geometry>\n'
        f"{ind}</collision>\n"
    )


def box_inertial(mass, center, size):
    return Inertial(mass, center, (0.0, 0.0, 0.0), box_inertia(mass, size))


def link_xml(name, body, ind="  "):
    if not body:
        return f'{ind}<link name="{name}"/>\n'
    return f'{ind}<link name="{name}">\n{body}{ind}</link>\n'


def joint_xml(name, jtype, parent, child, xyz, rpy, axis=None, limit=None, mimic=None, ind="  "):
    out = f'{ind}<joint name="{name}" type="{jtype}">\n'
    out += f'{ind}  <parent link="{parent}"/>\n{ind}  <child link="{child}"/>\n'
    out += f'{ind}  <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>\n'
    if axis is not None:
        out += f'{ind}  <axis xyz="{vec(axis)}"/>\n'
    if limit is not None:
        lo, hi, vel, eff = limit
        out += f'{ind}  <limit lower="{fmt(lo)}" upper="{fmt(hi)}" velocity="{fmt(vel)}" effort="{fmt(eff)}"/>\n'
    if mimic is not None:
        out += f'{ind}  <mimic joint="{mimic}"/>\n'
    out += f"{ind}</joint>\n"
    return out


def panda_xml(prefix=""):
    """Links and joints of one Panda (arm + hand), names prefixed."""
    n = lambda s: prefix + s  # noqa: E731
    ind = "    "
    out = ""
    # links 0..7
    for i in range(8):
        name = f"panda_link{i}"
        p, q, r = CAPSULES[name]
        body = capsule_xml(p, q, r, ind) + inertial_xml(capsule_inertial(name), ind)
        out += link_xml(n(name), body)
        if i < 7:
            xyz, rpy = dh_to_origin(DH_A[i], DH_D[i], DH_ALPHA[i])
            out += joint_xml(
                n(f"panda_joint{i + 1}"), "revolute", n(name), n(f"panda_link{i + 1}"), xyz, rpy,
                axis=(0, 0, 1), limit=(Q_MIN[i], Q_MAX[i], DQ_MAX[i], TAU_MAX[i]),
            )
    # flange
    tiny = Inertial(TINY_MASS, (0, 0, 0), (0, 0, 0), (1e-7, 1e-7, 1e-7))
    out += link_xml(n("panda_link8"), inertial_xml(tiny, ind))
    xyz, rpy = dh_to_origin(DH_A[7], DH_D[7], DH_ALPHA[7])
    out += joint_xml(n("panda_joint8"), "fixed", n("panda_link7"), n("panda_link8"), xyz, rpy)
    # hand
    body = box_xml(*HAND_BOX, ind) + inertial_xml(box_inertial(MASSES["panda_hand"], *HAND_BOX), ind)
    out += link_xml(n("panda_hand"), body)
    out += joint_xml(n("panda_hand_joint"), "fixed", n("panda_link8"), n("panda_hand"), (0, 0, 0), (0, 0, HAND_YAW))
    out += link_xml(n("panda_hand_tcp"), inertial_xml(tiny, ind))
    out += joint_xml(n("panda_hand_tcp_joint"), "fixed", n("panda_hand"), n("panda_hand_tcp"), (0, 0, TCP_Z), (0, 0, 0))
    # fingers
    for side, box, axis, jn in (
        ("left", LEFT_FINGER_BOX, (0, 1, 0), "panda_finger_joint1"),
        ("right", RIGHT_FINGER_BOX, (0, -1, 0), "panda_finger_joint2"),
    ):
        lname = f"panda_{side}finger"
        body = box_xml(*box, ind) + inertial_xml(box_inertial(MASSES[lname], *box), ind)
        out += link_xml(n(lname), body)
        out += joint_xml(
            n(jn), "prismatic", n("panda_hand"), n(lname), (0, 0, FINGER_Z), (0, 0, 0), axis=axis,
            limit=(0.0, FINGER_MAX, 0.2, 100.0),
            mimic=n("panda_finger_joint1") if jn.endswith("2") else None,
        )
    return out


HEADER = """<?xml version="1.0"?>
<!--
  {title}
  Written by goalgrasp's scripts/make_robot_assets.py (do not edit by hand;
  rerun the script).  No meshes: every collision shape is a primitive.

  Kinematics: Franka Emika Panda, from the PUBLISHED parameters in Franka's
  documentation (FCI "Robot and interface specifications"): modified (Craig)
  Denavit-Hartenberg table
      a     = [0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0]
      d     = [0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107]
      alpha = [0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2, 0]
  converted per joint to <origin xyz="a, -d sin(alpha), d cos(alpha)" rpy="alpha 0 0">
  (row 8 is the fixed flange, panda_link8); joint limits
      q_min = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
      q_max = [ 2.8973,  1.7628,  2.8973, -0.0698,  2.8973,  3.7525,  2.8973]
      dq_max = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61] rad/s,
      tau_max = [87, 87, 87, 87, 12, 12, 12] Nm.
  Hand: panda_hand = flange rotated -pi/4 about z; panda_hand_tcp 0.1034 m
  along the hand z; fingers prismatic 0 .. 0.04 m at 0.0584 m along the hand z.
  Pinocchio FK of this file equals the DH formula and example-robot-data's
  panda.urdf at panda_link8 / panda_hand / panda_hand_tcp.

  Collision: each arm link is one capsule written as <cylinder> + two
  <sphere>s at the segment ends, sized to enclose the franka_description
  collision mesh of that link (min-volume fit, radius + >= 3 mm margin);
  hand and fingers are boxes around their meshes.
  Inertials: approximate masses, inertia of a uniform solid filling the
  primitive (plausible, not identified; only so that dynamics libraries load).
{extra}-->
"""


def panda_urdf():
    out = HEADER.format(title="panda_arm.urdf: one Franka Emika Panda arm with hand (goalgrasp default robot).", extra="")
    out += '<robot name="panda_arm">\n'
    out += panda_xml("")
    out += "</robot>\n"
    return out


def bimanual_urdf():
    extra = (
        "\n  Bimanual: root link \"torso\" (fixed pedestal, box collision, base frame = world,\n"
        "  z up, x forward toward the table).  Two copies of the arm, names prefixed\n"
        "  left_ / right_, mounted by fixed joints left_mount / right_mount:\n"
    )
    for side in ("left", "right"):
        extra += f"      {side}_panda_link0 at xyz = ({vec(MOUNT_XYZ[side], lambda x: f'{x:g}')}) rpy = ({vec(MOUNT_RPY[side], lambda x: f'{x:.6g}')})\n"
    extra += (
        "  i.e. each base's z axis (joint 1) points forward and 30 deg outward, horizontal\n"
        "  (rpy = (0, pi/2, +-pi/6)); base x points down.  Torso box x -0.35..0,\n"
        "  |y| <= 0.22, z 0..1.1.  For a table top at z = 0.75 in front (x ~ 0.4 .. 0.9),\n"
        "  the table-middle goal (0.6, 0, 0.8), hand pointing down, is reachable by both\n"
        "  arms free of collisions, manipulability ~0.07-0.08 (scripts/robot_asset_search.py,\n"
        "  option middle).  Ready states: bimanual.srdf.\n"
    )
    out = HEADER.format(title="bimanual.urdf: two Franka Emika Panda arms on a fixed torso (goalgrasp).", extra=extra)
    out += '<robot name="bimanual_panda">\n'
    c, s = TORSO_BOX
    tb = box_xml(c, s, "    ") + inertial_xml(box_inertial(40.0, c, s), "    ")
    out += link_xml("torso", tb)
    for side in ("left", "right"):
        out += joint_xml(f"{side}_mount", "fixed", "torso", f"{side}_panda_link0", MOUNT_XYZ[side], MOUNT_RPY[side])
        out += panda_xml(f"{side}_")
    out += "</robot>\n"
    return out


# ---------------------------------------------------------------------------
# SRDF: disabled collision pairs by sampling (Pinocchio + coal)
# ---------------------------------------------------------------------------
def collision_matrix(urdf_path, default_q_by_joint, samples, seed, inherit=None):
    """Disabled link pairs of a URDF.

    inherit: optional function (link1, link2) -> reason or None; a pair it
    answers for (not None) takes that reason, or stays enabled for "" (used so
    that both bimanual arms get exactly the single arm's intra-arm decisions).
    """
    import numpy as np
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf_path)
    geom = pin.buildGeomFromUrdf(model, urdf_path, pin.GeometryType.COLLISION)
    # link of each geometry object = its parent frame (a BODY frame)
    glink = [model.frames[g.parentFrame].name for g in geom.geometryObjects]
    links = sorted(set(glink), key=glink.index)
    # every pair of geometries on different links (addAllCollisionPairs would
    # skip links that move with the same joint, e.g. panda_link7 / panda_hand)
    ng = len(glink)
    for i in range(ng):
        for j in range(i + 1, ng):
            if glink[i] != glink[j]:
                geom.addCollisionPair(pin.CollisionPair(i, j))
    gdata = pin.GeometryData(geom)
    data = model.createData()
    pairs = [(glink[cp.first], glink[cp.second]) for cp in geom.collisionPairs]
    keys = sorted({tuple(sorted(p, key=links.index)) for p in pairs}, key=lambda p: (links.index(p[0]), links.index(p[1])))
    kidx = {k: i for i, k in enumerate(keys)}
    pair_key = np.array([kidx[tuple(sorted(p, key=links.index))] for p in pairs])

    def hits(q):
        pin.updateGeometryPlacements(model, data, geom, gdata, q)
        pin.computeCollisions(geom, gdata, False)
        c = np.array([r.isCollision() for r in gdata.collisionResults], dtype=bool)
        out = np.zeros(len(keys), dtype=bool)
        np.logical_or.at(out, pair_key, c)
        return out

    # default state
    q0 = pin.neutral(model)
    for jname, v in default_q_by_joint.items():
        j = model.getJointId(jname)
        q0[model.joints[j].idx_q] = v
    default_hits = hits(q0)

    rng = np.random.default_rng(seed)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    hit = np.zeros((samples, len(keys)), dtype=bool)
    for s in range(samples):
        q = lo + (hi - lo) * rng.random(model.nq)
        hit[s] = hits(q)
    count = hit.sum(axis=0)

    # adjacency: parent/child in the link tree, skipping links without geometry
    geo_links = set(links)
    parent_of = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentFrame < len(model.frames):
            pf = model.frames[f.parentFrame]  # the joint frame of this body
            if pf.type in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT):
                # the body before that joint
                pb = model.frames[pf.parentFrame]
                parent_of[f.name] = pb.name if pb.type == pin.FrameType.BODY else None

    def geo_parent(name):
        p = parent_of.get(name)
        while p is not None and p not in geo_links:
            p = parent_of.get(p)
        return p

    adjacent = {tuple(sorted((l, geo_parent(l)), key=links.index)) for l in links if geo_parent(l) is not None}
    result = []
    for k in keys:
        i = kidx[k]
        inherited = inherit(*k) if inherit is not None else None
        if inherited is not None:
            if inherited:
                result.append((k[0], k[1], inherited))
            continue
        if k in adjacent:
            reason = "Adjacent"
        elif default_hits[i]:
            reason = "Default"
        elif count[i] == samples:
            reason = "Always"
        elif count[i] == 0:
            reason = "Never"
        else:
            continue
        result.append((k[0], k[1], reason))
    disabled = {(a, b) for a, b, _ in result}
    enabled = np.array([k not in disabled for k in keys])
    stats = dict(
        links=len(links), pairs=len(keys), disabled=len(result), samples=samples,
        self_collision_fraction=float(hit[:, enabled].any(axis=1).mean()),
        enabled_counts={f"{k[0]}|{k[1]}": int(count[kidx[k]]) for k in keys if k not in {(a, b) for a, b, _ in result}},
    )
    return result, stats


def srdf_text(robot, groups, default_states, disabled, stats, note=""):
    out = '<?xml version="1.0"?>\n'
    out += "<!--\n"
    out += "  Written by goalgrasp's scripts/make_robot_assets.py (do not edit by hand).\n"
    out += "  Disabled collision pairs computed like the MoveIt setup assistant: Pinocchio + coal\n"
    out += f"  on the URDF's primitives, {stats['samples']} random configurations uniform within the\n"
    out += "  joint limits (seeded).  Adjacent = parent/child links (links without geometry\n"
    out += "  skipped); Default = in collision at the ready state; Always / Never = in collision\n"
    out += "  in all / none of the samples.\n"
    out += note
    out += f"  {stats['links']} links with geometry, {stats['pairs']} link pairs, {stats['disabled']} disabled;\n"
    out += f"  {100 * stats['self_collision_fraction']:.1f}% of the samples have a self-collision among the enabled pairs.\n"
    out += "-->\n"
    out += f'<robot name="{robot}">\n'
    for name, hand, base, tip, joints in groups:
        out += f'  <group name="{name}">\n    <chain base_link="{base}" tip_link="{tip}"/>\n  </group>\n'
        out += f'  <group name="{hand}">\n'
        for j in joints:
            out += f'    <joint name="{j}"/>\n'
        out += "  </group>\n"
    for gname, values in default_states:
        out += f'  <group_state name="ready" group="{gname}">\n'
        for j, v in values.items():
            out += f'    <joint name="{j}" value="{fmt(round(v, 6))}"/>\n'
        out += "  </group_state>\n"
    for name, hand, base, tip, joints in groups:
        out += f'  <end_effector name="{hand}" parent_link="{tip}" group="{hand}" parent_group="{name}"/>\n'
    for a, b, reason in disabled:
        out += f'  <disable_collisions link1="{a}" link2="{b}" reason="{reason}"/>\n'
    out += "</robot>\n"
    return out


def ready(prefix, side=None):
    q = Q_READY if side is None or BIMANUAL_READY[side] is None else BIMANUAL_READY[side]
    return {f"{prefix}panda_joint{i + 1}": v for i, v in enumerate(q)}


def check_xml(text, name):
    """Strict XML (urdf-rs rejects what urdfdom tolerates, e.g. '--' inside a comment)."""
    import re
    import xml.etree.ElementTree as ET

    for body in re.findall(r"<!--(.*?)-->", text, flags=re.S):
        if "--" in body or body.endswith("-"):
            raise SystemExit(f"{name}: '--' inside an XML comment")
    ET.fromstring(text.split("?>", 1)[1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-srdf", action="store_true", help="write the URDFs only")
    ap.add_argument("--samples", type=int, default=20000, help="random configurations per robot for the SRDF")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default=OUT_DIR)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    paths = {}
    for name, text in (("panda_arm.urdf", panda_urdf()), ("bimanual.urdf", bimanual_urdf())):
        check_xml(text, name)
        p = os.path.join(args.out, name)
        with open(p, "w") as f:
            f.write(text)
        paths[name] = p
        print("wrote", os.path.relpath(p, REPO))
    if args.no_srdf:
        return 0
    finger_joints = ["panda_finger_joint1", "panda_finger_joint2"]
    # single arm
    dis_single, st = collision_matrix(paths["panda_arm.urdf"], ready(""), args.samples, args.seed)
    text = srdf_text("panda_arm", [("arm", "hand", "panda_link0", "panda_hand_tcp", finger_joints)], [("arm", ready(""))], dis_single, st)
    check_xml(text, "panda_arm.srdf")
    with open(os.path.join(args.out, "panda_arm.srdf"), "w") as f:
        f.write(text)
    print("wrote assets/robots/panda_arm.srdf:", {k: v for k, v in st.items() if k != "enabled_counts"})
    print("  enabled pairs (hits):", st["enabled_counts"])
    # bimanual
    dq = {**ready("left_", "left"), **ready("right_", "right")}
    single = {tuple(sorted((a, b))): r for a, b, r in dis_single}

    def inherit(a, b):
        # a pair inside one arm: the single arm's decision ("" = enabled)
        for side in ("left_", "right_"):
            if a.startswith(side) and b.startswith(side):
                return single.get(tuple(sorted((a[len(side):], b[len(side):]))), "")
        return None

    dis, st = collision_matrix(paths["bimanual.urdf"], dq, args.samples, args.seed, inherit)
    groups = [
        (f"{s}_arm", f"{s}_hand", f"{s}_panda_link0", f"{s}_panda_hand_tcp", [f"{s}_{j}" for j in finger_joints])
        for s in ("left", "right")
    ]
    note = (
        "  Pairs inside one arm are copied from panda_arm.srdf (same geometry, so both arms\n"
        "  get the same decisions); torso and left/right pairs are sampled here, with the\n"
        "  ready states below as the default state.\n"
    )
    states = [("left_arm", ready("left_", "left")), ("right_arm", ready("right_", "right"))]
    text = srdf_text("bimanual_panda", groups, states, dis, st, note)
    check_xml(text, "bimanual.srdf")
    with open(os.path.join(args.out, "bimanual.srdf"), "w") as f:
        f.write(text)
    print("wrote assets/robots/bimanual.srdf:", {k: v for k, v in st.items() if k != "enabled_counts"})
    print("  enabled pairs (hits):", st["enabled_counts"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
