"""Physics replay of a plan in MuJoCo: does the planned pick-and-place work?

:func:`replay` builds the scene's robot from its URDF (an embedded robot's too),
the table and the obstacles as static boxes, and the object as a free body (a
given watertight mesh, e.g. a YCB STL, or the fitted superquadric's mesh);
plays the plan's timed trajectory with position control of the arm joints,
closes the hand with a force limit per finger, opens it at the goal and says
what happened (:class:`ReplayResult`).

Needs the ``sim`` extra (``pip install 'goalgrasp[sim]'``: MuJoCo from PyPI).
The command line ``python -m goalgrasp.sim PLAN.json --scene S.toml [--mesh M.stl] --json``
is what ``goalgrasp sim`` runs.

Modelling choices (each one stated, since they decide the verdicts):

- The arm joints follow the trajectory through stiff position servos, the
  robot's links compensated for gravity (as Franka's controller does), so what
  is tested is the grasp, not a torque controller.
- The hand's finger joints (prismatic, each moving its finger by an equal share
  of the opening, as the Franka hand's two jaws do) are position servos aimed
  past the contact width while the plan holds the hand closed, their force
  clipped at ``grip_force`` newtons each: the hand squeezes with that force.
- Every contact has the scene's friction ``mu`` and torsional friction (soft
  fingers, elliptic cones), the holding check's contact model.
- The object's mass is the scene's ``mass`` option, else the fitted
  superquadric's volume times the scene's ``density``: the mass the holding
  check assumed, so check and replay judge the same load.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pathlib
import struct
import sys
from collections.abc import Mapping, Sequence
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from ._goalgrasp import GoalgraspError, Plan, Scene, Superquadric

__all__ = [
    "MeshError",
    "PlanMismatchError",
    "ReplayResult",
    "SimError",
    "SimUnavailableError",
    "check_watertight",
    "read_stl",
    "replay",
    "virtual_cloud",
]

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_PathLike = Union[str, "os.PathLike[str]"]
MeshInput = Union[_PathLike, tuple[npt.ArrayLike, npt.ArrayLike]]
"""A mesh: an STL file, or ``(vertices (V, 3), triangles (T, 3))`` arrays."""

PLACE_TOLERANCE_M = 0.02
"""How far (m) the object's centre may end from where the plan puts it and still count as placed."""
PLACE_TOLERANCE_RAD = math.radians(10.0)
"""How far (rad, the whole rotation) the object may end turned from its planned goal pose."""
SLIP_TOLERANCE_M = 0.01
"""Relative motion (m) of the object in the hand between the grasp and the release that counts as a slip."""
SLIP_TOLERANCE_RAD = math.radians(5.0)
"""Relative rotation (rad) of the object in the hand that counts as a slip."""
KNOCKED_OVER_RAD = math.radians(30.0)
"""Tilt (rad) of the object's planned up axis at the end that counts as knocked over."""

_TIMESTEP = 0.002
_SETTLE_S = 0.5
_GRASP_DWELL_S = 0.3
# Contact time constant (s) and damping ratio: 2.5 time steps, as stiff as MuJoCo keeps stable.
_SOLREF = [0.005, 1.0]
_ARM_KP = 3000.0
_ARM_KV = 120.0
_ARMATURE = 0.1
_FINGER_KP = 2000.0
_FINGER_KV = 40.0
_FINGER_ARMATURE = 0.1
# Aimed this far past the contact width while closed: 2000 N/m × 0.05 m = 100 N,
# above any rated grip force, so the force limit and not the aim decides the squeeze.
_SQUEEZE_M = 0.05

# Collision classes: the robot touches the world and the object but not itself
# (its self-collisions are the planner's business, and its capsules overlap at joints).
_ROBOT_TYPE, _ROBOT_AFFINITY = 2, 1
_WORLD_TYPE, _WORLD_AFFINITY = 1, 3


class SimError(GoalgraspError):
    """The replay could not run: bad input (see the subclasses) or a model MuJoCo refuses."""


class SimUnavailableError(SimError):
    """MuJoCo is not installed: ``pip install 'goalgrasp[sim]'``."""


class MeshError(SimError):
    """The object's mesh is unreadable, empty, or not watertight (closed and consistently oriented)."""


class PlanMismatchError(SimError):
    """The plan does not belong to the scene: another arm or robot, joints or a
    start that differ, a malformed or truncated plan JSON."""


@dataclasses.dataclass(frozen=True)
class ReplayResult:
    """What happened in the replay.

    Poses are 4x4 world-frame transforms of the object's frame (the mesh's own
    frame for a given mesh, the superquadric's frame otherwise).
    """

    placed: bool
    """The object ended within 2 cm (its centre) and 10° (its whole rotation) of
    where the plan puts it, released and upright: the pick-and-place worked."""
    final_pose: _F64
    """The object's pose at the end (after the retreat and a settling pause)."""
    goal_pose: _F64
    """Where the plan puts the object: its start pose moved as the plan moves the fitted object."""
    position_error: float
    """Distance (m) of the object's centre from its planned goal position."""
    rotation_error: float
    """Angle (rad) of the rotation between the final and the planned orientation."""
    yaw_error: float
    """Signed rotation (rad) about the vertical between the final and the planned orientation."""
    tilt: float
    """Angle (rad) between the object's planned and final up axes."""
    lifted: bool
    """The hand had the object off the table after the lift."""
    slipped: bool
    """The object moved in the hand by more than 1 cm or 5° between the grasp and the
    release, or was never lifted (the hand went up without it)."""
    slip_distance: float
    """The object's motion (m) in the hand frame from the grasp (the hand closed and
    settled) to the end of the lowering."""
    slip_angle: float
    """The object's rotation (rad) in the hand frame over the same span."""
    dropped: bool
    """The object was lifted but had left the fingers before the hand opened at the goal."""
    knocked_over: bool
    """The object ended tilted more than 30° from its planned orientation."""
    mass: float
    """The object's mass (kg) in the replay."""
    grip_force: float
    """The force limit (N) of each finger."""
    holding_margin: float | None
    """The plan's holding margin (None if the check did not run)."""
    object_source: str
    """``"mesh"`` (the given mesh) or ``"superquadric"`` (the fit's mesh)."""
    arm: str
    """The arm that executed the plan."""
    duration: float
    """Simulated time (s), settling included."""

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-ready values (poses as nested lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


@dataclasses.dataclass(frozen=True)
class _PlanData:
    """The parts of a plan the replay needs, from a :class:`Plan` or its JSON alike."""

    arm: str
    joint_names: list[str]
    t: _F64
    q: _F64
    gripper: _F64
    phases: dict[str, tuple[float, float]]
    object_start: _F64
    object_goal: _F64
    superquadric: Superquadric
    width: float
    opening: float
    holding_margin: float | None


def _mujoco() -> Any:
    try:
        import mujoco  # type: ignore[import-untyped,unused-ignore]
    except ImportError as e:
        raise SimUnavailableError(
            "the physics replay needs MuJoCo: pip install 'goalgrasp[sim]' (or pip install mujoco)"
        ) from e
    return mujoco


# ---------------------------------------------------------------- meshes


def read_stl(path: _PathLike) -> tuple[_F64, _I64]:
    """Reads a binary or ASCII STL as ``(vertices (V, 3), triangles (T, 3))``.

    Corners that coincide exactly are merged into one vertex, so the triangles
    share vertices and :func:`check_watertight` can see the mesh's edges.

    Raises:
        MeshError: a missing or unreadable file, a malformed or empty STL.
    """
    p = pathlib.Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise MeshError(f"{p}: cannot read the mesh: {e.strerror or e}") from e
    corners: _F64
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
    else:
        n = -1
    if n >= 0 and len(data) == 84 + 50 * n:
        rec = np.dtype([("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
        corners = np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].reshape(-1, 3).astype(np.float64)
    else:
        text = data.decode("ascii", errors="replace")
        if not text.lstrip().startswith("solid"):
            raise MeshError(f"{p}: not an STL file (neither binary of the right size nor ASCII 'solid')")
        rows = [ln.split()[1:4] for ln in text.splitlines() if ln.strip().startswith("vertex")]
        try:
            corners = np.array(rows, dtype=np.float64).reshape(-1, 3)
        except ValueError as e:
            raise MeshError(f"{p}: malformed ASCII STL vertex: {e}") from e
        if len(corners) % 3:
            raise MeshError(f"{p}: malformed ASCII STL ({len(corners)} vertices, not whole triangles)")
    if len(corners) == 0:
        raise MeshError(f"{p}: the STL has no triangles")
    if not np.isfinite(corners).all():
        raise MeshError(f"{p}: the STL has non-finite vertices")
    vertices, inverse = np.unique(corners, axis=0, return_inverse=True)
    return vertices, inverse.reshape(-1, 3).astype(np.int64)


def check_watertight(vertices: npt.ArrayLike, triangles: npt.ArrayLike, what: str = "mesh") -> tuple[_F64, _I64]:
    """Checks that a triangle mesh encloses a volume; returns it with its
    degenerate triangles (two corners the same) dropped.

    Watertight here means closed and consistently oriented: every directed
    edge ``a → b`` is matched by as many triangles with the edge ``b → a``, so
    there is no hole and no flipped face, and the enclosed volume (whose sign
    says the orientation) is positive. An edge shared by four triangles (two
    sheets touching, as decimation leaves) is allowed: the volume is still
    well defined, which is what the replay's mass properties need.

    Raises:
        MeshError: arrays of the wrong shape, indices out of range, a hole or
            a flipped face (with how many edges are unmatched), a volume <= 0.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.isfinite(v).all():
        raise MeshError(f"{what}: vertices must be a finite (V, 3) array with V >= 4, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) < 4 or not np.issubdtype(f.dtype, np.integer):
        raise MeshError(f"{what}: triangles must be an integer (T, 3) array with T >= 4, got shape {f.shape}")
    f = f.astype(np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"{what}: a triangle index is out of range 0..{len(v) - 1}")
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    key = edges[:, 0] * len(v) + edges[:, 1]
    rkey = edges[:, 1] * len(v) + edges[:, 0]
    uk, ck = np.unique(key, return_counts=True)
    ur, cr = np.unique(rkey, return_counts=True)
    if len(uk) != len(ur) or not (np.array_equal(uk, ur) and np.array_equal(ck, cr)):
        forward = dict(zip(uk.tolist(), ck.tolist()))
        backward = dict(zip(ur.tolist(), cr.tolist()))
        unmatched = sum(abs(forward.get(k, 0) - backward.get(k, 0)) for k in set(forward) | set(backward))
        raise MeshError(
            f"{what} is not watertight: {unmatched // 2} edges have no matching opposite edge "
            "(a hole or a flipped face); the replay needs a closed mesh for the object's volume and inertia"
        )
    p = v[f]
    volume = float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)
    if not volume > 0.0:
        raise MeshError(f"{what}: enclosed volume {volume:.3g} m³ is not positive (faces turned inward?)")
    return v, f


def _mesh_volume_centroid(v: _F64, f: _I64) -> tuple[float, _F64]:
    p = v[f]
    six_v = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))
    vol = float(six_v.sum() / 6.0)
    centroid: _F64 = (six_v[:, None] * p.sum(axis=1)).sum(axis=0) / (24.0 * vol)
    return vol, centroid


# ---------------------------------------------------------------- plans


def _pose(a: Any, what: str) -> _F64:
    m = np.asarray(a, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise PlanMismatchError(f"the plan's {what} is not a finite 4x4 pose")
    return m


def _plan_from_json(doc: Mapping[str, Any]) -> _PlanData:
    try:
        traj = doc["trajectory"]
        if traj is None:
            raise PlanMismatchError("the plan JSON has no trajectory (a failed plan?)")
        ts, qs, gs = [], [], []
        phases: dict[str, tuple[float, float]] = {}
        for ph in traj["phases"]:
            t = np.asarray(ph["t"], dtype=np.float64)
            ts.append(t)
            qs.append(np.asarray(ph["q"], dtype=np.float64).reshape(len(t), -1))
            gs.append(np.asarray(ph["gripper_m"], dtype=np.float64).reshape(len(t)))
            phases[str(ph["phase"])] = (float(t[0]), float(t[-1]))
        sq = doc["superquadric"]
        superquadric = Superquadric(sq["scale"], sq["epsilon"], sq["pose"])
        grasp = doc["grasp"] or {}
        margin = grasp.get("holding_margin")
        return _PlanData(
            arm=str(doc["arm"]),
            joint_names=[str(n) for n in traj["joint_names"]],
            t=np.concatenate(ts),
            q=np.concatenate(qs),
            gripper=np.concatenate(gs),
            phases=phases,
            object_start=_pose(sq["pose"], "superquadric pose"),
            object_goal=_pose(doc["object_goal"], "object_goal"),
            superquadric=superquadric,
            width=float(doc["gripper"]["closed_m"]),
            opening=float(doc["gripper"]["open_m"]),
            holding_margin=None if margin is None else float(margin),
        )
    except PlanMismatchError:
        raise
    except (KeyError, TypeError, IndexError, ValueError) as e:
        raise PlanMismatchError(f"not a goalgrasp plan JSON (plan --json, demo's plan.json): {type(e).__name__}: {e}") from e


def _plan_data(plan: Plan | Mapping[str, Any] | _PathLike) -> _PlanData:
    if isinstance(plan, Plan):
        t, q, _, _ = plan.trajectory()
        return _PlanData(
            arm=plan.arm,
            joint_names=list(plan.joint_names),
            t=t,
            q=q,
            gripper=plan.gripper(),
            phases={p["phase"]: (p["start_s"], p["start_s"] + p["duration_s"]) for p in plan.phases},
            object_start=plan.object_start,
            object_goal=plan.object_goal,
            superquadric=plan.superquadric,
            width=plan.width,
            opening=plan.opening,
            holding_margin=plan.holding_margin,
        )
    if isinstance(plan, Mapping):
        return _plan_from_json(plan)
    p = pathlib.Path(plan)
    try:
        doc = json.loads(p.read_text())
    except OSError as e:
        raise PlanMismatchError(f"{p}: cannot read the plan: {e.strerror or e}") from e
    except json.JSONDecodeError as e:
        raise PlanMismatchError(f"{p}: not JSON: {e}") from e
    if not isinstance(doc, dict):
        raise PlanMismatchError(f"{p}: not a goalgrasp plan JSON (not an object)")
    if "error" in doc and "trajectory" not in doc:
        raise PlanMismatchError(f"{p}: the plan failed: {doc['error']}")
    return _plan_from_json(doc)


def _check_plan(scene: Scene, plan: _PlanData) -> None:
    if plan.arm not in scene.arms:
        raise PlanMismatchError(f"the plan's arm `{plan.arm}` is not an arm of the scene (have: {', '.join(scene.arms)})")
    robot = scene.robot(plan.arm)
    if plan.joint_names != robot.joint_names:
        raise PlanMismatchError(
            f"the plan's joints {plan.joint_names} are not the scene's arm `{plan.arm}` joints {robot.joint_names}"
        )
    k, dof = plan.q.shape
    if dof != robot.dof or k < 2 or len(plan.t) != k or len(plan.gripper) != k:
        raise PlanMismatchError(f"the plan's trajectory has {k} samples of {dof} joints; the arm has {robot.dof}")
    if not (np.isfinite(plan.t).all() and np.isfinite(plan.q).all() and np.isfinite(plan.gripper).all()):
        raise PlanMismatchError("the plan's trajectory has non-finite values")
    if np.any(np.diff(plan.t) < 0):
        raise PlanMismatchError("the plan's sample times go backwards")
    tol = 1e-6
    if np.any(plan.q < robot.lower - tol) or np.any(plan.q > robot.upper + tol):
        raise PlanMismatchError(f"the plan leaves the joint limits of the scene's arm `{plan.arm}`")
    home = scene.home(plan.arm)
    if float(np.max(np.abs(plan.q[0] - home))) > 1e-3:
        raise PlanMismatchError(
            f"the plan does not start at the scene's home of arm `{plan.arm}` "
            f"(max joint difference {float(np.max(np.abs(plan.q[0] - home))):.3g} rad): planned in another scene?"
        )
    hand = scene.hand
    if plan.opening > hand["max_aperture"] + 1e-6 or np.any(plan.gripper > hand["max_aperture"] + 1e-6):
        raise PlanMismatchError(f"the plan opens the hand beyond the scene's hand `{hand['name']}` ({hand['max_aperture']} m)")
    for ph in ("close", "lift", "lower", "open"):
        if ph not in plan.phases:
            raise PlanMismatchError(f"the plan's trajectory has no `{ph}` phase")


# ---------------------------------------------------------------- the MuJoCo model


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _mat_quat(r: _F64) -> list[float]:
    mujoco = _mujoco()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=np.float64).reshape(9))
    return [float(x) for x in q]


def _robot_urdf(scene: Scene) -> str:
    text = scene.urdf
    if "package://" in text:
        raise SimError(
            "the robot's URDF names package:// meshes, which the replay cannot resolve; "
            "use relative mesh paths (resolved against the URDF's folder) or primitives"
        )
    # Keep every link as its own body (the TCP among them) and the collision
    # shapes: MuJoCo's URDF defaults fuse fixed joints away.
    compiler = '<compiler fusestatic="false" discardvisual="false" balanceinertia="true"'
    if scene.urdf_dir is not None:
        compiler += f' meshdir="{scene.urdf_dir}"'
    compiler += "/>"
    head = text.find("<robot")
    end = text.find(">", head)
    if head < 0 or end < 0:
        raise SimError("the robot's URDF has no <robot> element")
    return text[: end + 1] + f"<mujoco>{compiler}</mujoco>" + text[end + 1 :]


@dataclasses.dataclass
class _Model:
    model: Any
    data: Any
    arm_qpos: list[int]
    arm_act: list[int]
    finger_qpos: list[int]
    finger_act: list[int]
    hold_qpos: list[int]
    hold_act: list[int]
    hold_target: list[float]
    object_body: int
    object_qpos: int
    finger_bodies: set[int]
    tcp_body: int
    object_geoms: set[int]


def _build(
    scene: Scene,
    plan: _PlanData,
    verts_local: _F64,
    faces: _I64,
    object_pose: _F64,
    mass: float,
    grip_force: float,
    mu: float,
    torsional: float,
) -> _Model:
    mujoco = _mujoco()
    try:
        spec = mujoco.MjSpec.from_string(_robot_urdf(scene))
    except Exception as e:
        raise SimError(f"MuJoCo cannot load the scene's robot: {e}") from e
    spec.option.timestep = _TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    # Stiff friction rows against slow creep of a held object (MuJoCo's advice for grasping).
    spec.option.impratio = 10.0
    # MuJoCo's soft contacts let a held object creep (measured on the demo: 6 mm
    # and 5° in the hand over the carry at a holding margin of 3); the no-slip
    # pass and contacts stiffer than the default 20 ms time constant take that
    # to about 1 mm and 0.2°, near the rigid Coulomb contacts of the holding check.
    spec.option.noslip_iterations = 10
    # MuJoCo turns URDF mimic tags into joint couplings, kept: a parallel jaw's
    # fingers move together, so the grasped object cannot shift between them.
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    friction = [mu, torsional, 0.0001]
    for g in spec.geoms:
        g.contype, g.conaffinity = _ROBOT_TYPE, _ROBOT_AFFINITY
        g.friction = friction
        g.condim = 4
        g.solref = _SOLREF
    world = spec.worldbody
    floor = world.add_geom(name="sim_floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    boxes = [floor]
    for b in scene.boxes:
        boxes.append(
            world.add_geom(
                name=f"sim_box_{b['name']}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[s / 2.0 for s in b["size"]],
                pos=list(b["center"]),
                quat=_yaw_quat(b["yaw"]),
            )
        )
    for g in boxes:
        g.contype, g.conaffinity = _WORLD_TYPE, _WORLD_AFFINITY
        g.friction = friction
        g.condim = 4
        g.solref = _SOLREF
    spec.add_mesh(name="sim_object_mesh", uservert=verts_local.reshape(-1).tolist(), userface=faces.reshape(-1).tolist())
    obj = world.add_body(name="sim_object", pos=object_pose[:3, 3].tolist(), quat=_mat_quat(object_pose[:3, :3]))
    obj.add_freejoint(name="sim_object_free")
    og = obj.add_geom(
        name="sim_object_geom", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="sim_object_mesh", mass=mass
    )
    og.contype, og.conaffinity = _WORLD_TYPE, _WORLD_AFFINITY
    og.friction = friction
    og.condim = 4
    og.solref = _SOLREF

    # Which joints are whose: the plan's arm, its fingers (movable joints carried
    # by its last joint that are not arm joints), and everything else held still.
    joints = {j.name: j for j in spec.joints}
    missing = [n for n in plan.joint_names if n not in joints]
    if missing:
        raise PlanMismatchError(f"the plan's joints {missing} are not in the scene's URDF")
    try:
        model0 = spec.compile()
    except Exception as e:
        raise SimError(f"MuJoCo cannot compile the replay model: {e}") from e
    jid = {mujoco.mj_id2name(model0, mujoco.mjtObj.mjOBJ_JOINT, i): i for i in range(model0.njnt)}
    last_body = int(model0.jnt_bodyid[jid[plan.joint_names[-1]]])

    def carried_by(body: int, ancestor: int) -> bool:
        while body > 0:
            if body == ancestor:
                return True
            body = int(model0.body_parentid[body])
        return False

    fingers = [
        n
        for n, i in jid.items()
        if n not in plan.joint_names
        and n != "sim_object_free"
        and carried_by(int(model0.jnt_bodyid[i]), last_body)
    ]
    if not fingers:
        raise SimError(f"the arm `{plan.arm}` has no finger joints below its last joint in the URDF")
    for n in fingers:
        if model0.jnt_type[jid[n]] != mujoco.mjtJoint.mjJNT_SLIDE:
            raise SimError(f"finger joint `{n}` is not prismatic: the replay drives parallel-jaw fingers only")
    others = [n for n, i in jid.items() if n not in plan.joint_names and n not in fingers and n != "sim_object_free"]

    for n in plan.joint_names + others:
        joints[n].armature = _ARMATURE
        spec.add_actuator(
            name=f"sim_pos_{n}", target=n, trntype=mujoco.mjtTrn.mjTRN_JOINT
        ).set_to_position(kp=_ARM_KP, kv=_ARM_KV)
    for n in fingers:
        joints[n].armature = _FINGER_ARMATURE
        a = spec.add_actuator(name=f"sim_pos_{n}", target=n, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=_FINGER_KP, kv=_FINGER_KV)
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-grip_force, grip_force]
    try:
        model = spec.compile()
    except Exception as e:
        raise SimError(f"MuJoCo cannot compile the replay model: {e}") from e
    data = mujoco.MjData(model)

    def jq(n: str) -> int:
        return int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)])

    def act(n: str) -> int:
        return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"sim_pos_{n}"))

    # The other arms stand at their homes; other joints (their fingers) where the URDF puts them.
    hold_target = [0.0] * len(others)
    for name in scene.arms:
        if name == plan.arm:
            continue
        r = scene.robot(name)
        for jn, qv in zip(r.joint_names, scene.home(name)):
            if jn in others:
                hold_target[others.index(jn)] = float(qv)
    for i, n in enumerate(others):
        lo, hi = model.jnt_range[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]
        if model.jnt_limited[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]:
            hold_target[i] = float(np.clip(hold_target[i], lo, hi))
    tip = scene.robot(plan.arm).tip
    tcp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tip)
    if tcp < 0:
        raise SimError(f"the arm's tip link `{tip}` is not a body of the replay model")
    obj_body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "sim_object"))
    finger_bodies = {int(model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in fingers}
    return _Model(
        model=model,
        data=data,
        arm_qpos=[jq(n) for n in plan.joint_names],
        arm_act=[act(n) for n in plan.joint_names],
        finger_qpos=[jq(n) for n in fingers],
        finger_act=[act(n) for n in fingers],
        hold_qpos=[jq(n) for n in others],
        hold_act=[act(n) for n in others],
        hold_target=hold_target,
        object_body=obj_body,
        object_qpos=jq("sim_object_free"),
        finger_bodies=finger_bodies,
        tcp_body=int(tcp),
        object_geoms={i for i in range(model.ngeom) if int(model.geom_bodyid[i]) == obj_body},
    )


def _body_pose(sim: _Model, body: int) -> _F64:
    m = np.eye(4)
    m[:3, :3] = sim.data.xmat[body].reshape(3, 3)
    m[:3, 3] = sim.data.xpos[body]
    return m


def _fingers_touching(sim: _Model) -> int:
    """How many finger bodies touch the object now."""
    touching: set[int] = set()
    d, m = sim.data, sim.model
    for i in range(int(d.ncon)):
        c = d.contact[i]
        b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
        if b1 == sim.object_body and b2 in sim.finger_bodies:
            touching.add(b2)
        elif b2 == sim.object_body and b1 in sim.finger_bodies:
            touching.add(b1)
    return len(touching)


def _rotation_angle(r: _F64) -> float:
    return float(math.acos(float(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))


def _load_scene(scene: Scene | _PathLike) -> Scene:
    if isinstance(scene, Scene):
        return scene
    return Scene.from_toml(scene)


def _object_geometry(
    scene: Scene, plan: _PlanData, object_mesh: MeshInput | None, object_pose: npt.ArrayLike | None
) -> tuple[_F64, _I64, _F64, str]:
    """The object's mesh in its body frame, the body's start pose, and the source's name."""
    if object_mesh is None:
        v_world, f = plan.superquadric.mesh(24)
        pose = plan.object_start if object_pose is None else _pose(object_pose, "object pose")
        v_w, f = check_watertight(v_world, f, "the superquadric's mesh")
        inv = np.linalg.inv(plan.object_start)
        local: _F64 = v_w @ inv[:3, :3].T + inv[:3, 3]
        return local, f, pose, "superquadric"
    if isinstance(object_mesh, tuple):
        v, f = check_watertight(object_mesh[0], object_mesh[1], "the object mesh")
    else:
        v0, f0 = read_stl(object_mesh)
        v, f = check_watertight(v0, f0, str(object_mesh))
    if object_pose is not None:
        pose = _pose(object_pose, "object pose")
    else:
        start = scene.object_start
        if start is None:
            raise SimError(
                "a given mesh needs its start pose: pass object_pose or give the scene an [object] start"
            )
        pose = start
    return v, f, pose, "mesh"


def replay(
    scene: Scene | _PathLike,
    plan: Plan | Mapping[str, Any] | _PathLike,
    *,
    object_mesh: MeshInput | None = None,
    mass: float | None = None,
    object_pose: npt.ArrayLike | None = None,
    grip_force: float | None = None,
    mu: float | None = None,
) -> ReplayResult:
    """Replays a plan in MuJoCo and says whether the object reached its goal.

    Args:
        scene: the :class:`Scene` the plan was made in, or its TOML file.
        plan: a :class:`Plan`, the JSON of ``goalgrasp plan --json`` / ``demo``'s
            ``plan.json`` as a file or as a parsed dict.
        object_mesh: the real object: an STL file or ``(vertices, triangles)``
            in the object's own frame; None: the fitted superquadric's mesh.
        mass: the object's mass (kg); None: the scene's ``mass`` option, else
            the fitted superquadric's volume × the scene's ``density`` (what
            the holding check assumed).
        object_pose: where the object starts (4x4, world); None: the scene's
            ``[object] start`` for a given mesh, the fit's pose for the superquadric.
        grip_force: each finger's force limit (N); None: the hand's ``max_grip_force``.
        mu: friction coefficient of every contact; None: the scene's ``mu``.

    Raises:
        SimUnavailableError: MuJoCo is not installed.
        MeshError: an unreadable or not watertight mesh.
        PlanMismatchError: a plan that is not of this scene (arm, joints, start,
            phases) or a malformed plan JSON.
        SimError: a robot MuJoCo cannot build, bad numbers (mass, force, mu).
    """
    mujoco = _mujoco()
    sc = _load_scene(scene)
    pd = _plan_data(plan)
    _check_plan(sc, pd)
    holding = sc.holding
    if mass is None:
        mass = holding["mass"] if holding["mass"] is not None else pd.superquadric.volume * holding["density"]
    if grip_force is None:
        grip_force = sc.hand["max_grip_force"]
        if grip_force is None:
            raise SimError(f"the hand `{sc.hand['name']}` gives no max_grip_force: pass grip_force")
    if mu is None:
        mu = holding["mu"]
    for name, value in (("mass", mass), ("grip_force", grip_force), ("mu", mu)):
        if not (math.isfinite(value) and value > 0):
            raise SimError(f"{name} must be finite and > 0, got {value}")
    verts, faces, pose0, source = _object_geometry(sc, pd, object_mesh, object_pose)
    _, centroid_local = _mesh_volume_centroid(verts, faces)
    sim = _build(sc, pd, verts, faces, pose0, float(mass), float(grip_force), float(mu), holding["torsional_friction"])
    m, d = sim.model, sim.data

    def finger_target(g: float) -> float:
        # Past the contact width in proportion to how far the plan has closed the hand.
        s = float(np.clip((pd.opening - g) / max(pd.opening - pd.width, 1e-9), 0.0, 1.0))
        return g / len(sim.finger_qpos) - s * _SQUEEZE_M

    def command(t: float) -> None:
        q = np.array([np.interp(t, pd.t, pd.q[:, j]) for j in range(pd.q.shape[1])])
        d.ctrl[sim.arm_act] = q
        d.ctrl[sim.finger_act] = finger_target(float(np.interp(t, pd.t, pd.gripper)))
        d.ctrl[sim.hold_act] = sim.hold_target

    d.qpos[sim.arm_qpos] = pd.q[0]
    d.qpos[sim.finger_qpos] = pd.gripper[0] / len(sim.finger_qpos)
    d.qpos[sim.hold_qpos] = sim.hold_target
    mujoco.mj_forward(m, d)
    t0, t_end = float(pd.t[0]), float(pd.t[-1])
    closed, opened = pd.phases["close"][1], pd.phases["open"][1]

    def plan_time(s: float) -> float:
        # The arm waits _GRASP_DWELL_S after the close and after the open, as a
        # controller waits for the gripper's grasp or move action to finish.
        if s < closed:
            return s
        if s < closed + _GRASP_DWELL_S:
            return closed
        if s < opened + _GRASP_DWELL_S:
            return s - _GRASP_DWELL_S
        if s < opened + 2 * _GRASP_DWELL_S:
            return opened
        return s - 2 * _GRASP_DWELL_S

    # When (simulated time) to look: the grasp made, the lift done, the object set down.
    events = {
        "grasp": closed + _GRASP_DWELL_S,
        "lift_start": pd.phases["lift"][0] + _GRASP_DWELL_S,
        "lift": pd.phases["lift"][1] + _GRASP_DWELL_S,
        "lower": pd.phases["lower"][1] + _GRASP_DWELL_S,
    }
    snaps: dict[str, tuple[_F64, _F64, int]] = {}
    n_settle = int(round(_SETTLE_S / _TIMESTEP))
    for _ in range(n_settle):
        command(t0)
        mujoco.mj_step(m, d)
    start_pose = _body_pose(sim, sim.object_body)
    steps = int(math.ceil((t_end + 2 * _GRASP_DWELL_S - t0) / _TIMESTEP))
    pending = sorted(events.items(), key=lambda kv: kv[1])
    for k in range(steps + 1):
        s = t0 + k * _TIMESTEP
        while pending and s >= pending[0][1]:
            name, _ = pending.pop(0)
            snaps[name] = (_body_pose(sim, sim.object_body), _body_pose(sim, sim.tcp_body), _fingers_touching(sim))
        command(plan_time(s))
        mujoco.mj_step(m, d)
    for name, _ in pending:
        snaps[name] = (_body_pose(sim, sim.object_body), _body_pose(sim, sim.tcp_body), _fingers_touching(sim))
    for _ in range(n_settle):
        command(t_end)
        mujoco.mj_step(m, d)
    final = _body_pose(sim, sim.object_body)
    released = _fingers_touching(sim) == 0

    # Where the plan puts the object: its start moved as the plan moves the fitted object.
    motion = pd.object_goal @ np.linalg.inv(pd.object_start)
    goal = motion @ pose0
    c_final = final[:3, :3] @ centroid_local + final[:3, 3]
    c_goal = goal[:3, :3] @ centroid_local + goal[:3, 3]
    position_error = float(np.linalg.norm(c_final - c_goal))
    r_rel = final[:3, :3] @ goal[:3, :3].T
    rotation_error = _rotation_angle(r_rel)
    yaw_error = float(math.atan2(r_rel[1, 0] - r_rel[0, 1], r_rel[0, 0] + r_rel[1, 1]))
    up_goal, up_final = goal[:3, :3] @ np.array([0.0, 0.0, 1.0]), final[:3, :3] @ np.array([0.0, 0.0, 1.0])
    tilt = float(math.acos(float(np.clip(up_goal @ up_final, -1.0, 1.0))))

    obj_close, tcp_close, _ = snaps["grasp"]
    _, tcp_lift_start, _ = snaps["lift_start"]
    obj_lift, tcp_lift, touch_lift = snaps["lift"]
    obj_lower, tcp_lower, touch_lower = snaps["lower"]
    rise = float(tcp_lift[2, 3] - tcp_lift_start[2, 3])
    obj_rise = float(obj_lift[2, 3] - start_pose[2, 3])
    lifted = touch_lift > 0 and obj_rise > max(0.5 * rise, 0.005)
    in_hand_close = np.linalg.inv(tcp_close) @ obj_close
    in_hand_lower = np.linalg.inv(tcp_lower) @ obj_lower
    delta = np.linalg.inv(in_hand_close) @ in_hand_lower
    slip_distance = float(np.linalg.norm(delta[:3, :3] @ centroid_local + delta[:3, 3] - centroid_local))
    slip_angle = _rotation_angle(delta[:3, :3])
    held = touch_lower >= len(sim.finger_qpos)
    slipped = (not lifted) or slip_distance > SLIP_TOLERANCE_M or slip_angle > SLIP_TOLERANCE_RAD
    dropped = lifted and not held
    knocked_over = tilt > KNOCKED_OVER_RAD
    placed = (
        position_error <= PLACE_TOLERANCE_M
        and rotation_error <= PLACE_TOLERANCE_RAD
        and released
        and not knocked_over
    )
    return ReplayResult(
        placed=bool(placed),
        final_pose=final,
        goal_pose=goal,
        position_error=position_error,
        rotation_error=rotation_error,
        yaw_error=yaw_error,
        tilt=tilt,
        lifted=bool(lifted),
        slipped=bool(slipped),
        slip_distance=slip_distance,
        slip_angle=slip_angle,
        dropped=bool(dropped),
        knocked_over=bool(knocked_over),
        mass=float(mass),
        grip_force=float(grip_force),
        holding_margin=pd.holding_margin,
        object_source=source,
        arm=pd.arm,
        duration=float(d.time),
    )


# ---------------------------------------------------------------- a virtual depth camera


def virtual_cloud(
    scene: Scene | _PathLike,
    object_mesh: MeshInput,
    object_pose: npt.ArrayLike,
    *,
    camera_pose: npt.ArrayLike | None = None,
    width: int = 160,
    height: int = 120,
    fov_deg: float = 58.0,
    noise: bool = True,
    seed: int = 0,
) -> _F64:
    """A depth camera's view of the table, the obstacles and the object, by ray casting in MuJoCo.

    Rays go through a pinhole image ``width`` × ``height`` with a horizontal
    field of view ``fov_deg`` from the camera's optical frame (z forward, y
    down); the robot is not in the picture. With ``noise``, each depth gets
    Kinect-like Gaussian noise (σ = 1.2 mm + 1.9 mm·(z − 0.4 m)², Nguyen et
    al. 2012) drawn from ``seed``.

    Returns:
        (N, 3) points in the camera frame (rays that hit nothing are dropped).

    Raises:
        MeshError: as :func:`replay`.
        SimUnavailableError: MuJoCo is not installed.
    """
    mujoco = _mujoco()
    sc = _load_scene(scene)
    cam = sc.camera_pose if camera_pose is None else np.asarray(camera_pose, dtype=np.float64)
    if isinstance(object_mesh, tuple):
        v, f = check_watertight(object_mesh[0], object_mesh[1], "the object mesh")
    else:
        v0, f0 = read_stl(object_mesh)
        v, f = check_watertight(v0, f0, str(object_mesh))
    pose = np.asarray(object_pose, dtype=np.float64)
    spec = mujoco.MjSpec()
    for b in sc.boxes:
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX, size=[s / 2.0 for s in b["size"]], pos=list(b["center"]), quat=_yaw_quat(b["yaw"])
        )
    spec.add_mesh(name="obj", uservert=v.reshape(-1).tolist(), userface=f.reshape(-1).tolist())
    body = spec.worldbody.add_body(pos=pose[:3, 3].tolist(), quat=_mat_quat(pose[:3, :3]))
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="obj")
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    fx = (width / 2.0) / math.tan(math.radians(fov_deg) / 2.0)
    u, w = np.meshgrid(np.arange(width) + 0.5 - width / 2.0, np.arange(height) + 0.5 - height / 2.0)
    dirs_cam = np.stack([u.ravel() / fx, w.ravel() / fx, np.ones(u.size)], axis=1)
    dirs_world = dirs_cam @ cam[:3, :3].T
    n = len(dirs_world)
    geomid = np.zeros(n, dtype=np.int32)
    dist = np.zeros(n, dtype=np.float64)
    mujoco.mj_multiRay(
        model, data, cam[:3, 3].copy(), np.ascontiguousarray(dirs_world.ravel()), None, True, -1, geomid, dist, None, n, 10.0
    )
    hit = geomid >= 0
    # The ray parameter is the depth (z) since the camera-frame directions have z = 1.
    z = dist[hit]
    if noise:
        rng = np.random.default_rng(seed)
        z = z + rng.normal(0.0, 1.0, z.shape) * (0.0012 + 0.0019 * (z - 0.4) ** 2)
    pts: _F64 = dirs_cam[hit] * z[:, None]
    return pts


# ---------------------------------------------------------------- command line


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m goalgrasp.sim PLAN.json --scene S.toml [--mesh M.stl] [--mass KG] [--json]``."""
    ap = argparse.ArgumentParser(prog="goalgrasp sim", description="Replay a plan in MuJoCo (goalgrasp.sim.replay).")
    ap.add_argument("plan", help="plan JSON (goalgrasp plan --json, or demo's plan.json)")
    ap.add_argument("--scene", required=True, help="the scene TOML the plan was made in")
    ap.add_argument("--mesh", help="the object's watertight STL (default: the fitted superquadric)")
    ap.add_argument("--mass", type=float, help="the object's mass in kg (default: the holding check's)")
    ap.add_argument("--grip-force", type=float, help="force limit per finger in N (default: the hand's)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    a = ap.parse_args(argv)
    try:
        r = replay(a.scene, a.plan, object_mesh=a.mesh, mass=a.mass, grip_force=a.grip_force)
    except GoalgraspError as e:
        msg = " ".join(str(e).split())
        print(f"error: {msg}", file=sys.stderr)
        if a.json:
            print(json.dumps({"error": msg}))
        return 1
    if a.json:
        print(json.dumps(r.to_dict()))
    else:
        verdict = "placed" if r.placed else "NOT placed"
        print(
            f"{verdict}: position error {r.position_error * 1e3:.1f} mm, rotation error "
            f"{math.degrees(r.rotation_error):.1f} deg (yaw {math.degrees(r.yaw_error):.1f}, tilt {math.degrees(r.tilt):.1f}); "
            f"lifted {r.lifted}, slipped {r.slipped} ({r.slip_distance * 1e3:.1f} mm, {math.degrees(r.slip_angle):.1f} deg), "
            f"dropped {r.dropped}, knocked over {r.knocked_over}; mass {r.mass:.3f} kg, grip {r.grip_force:.0f} N per finger"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
