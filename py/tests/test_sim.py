"""goalgrasp.sim: the physics replay (MuJoCo) of real plans, and its honesty.

Every plan here is made by the wheel's own pipeline (or the CLI) from a real
cloud: the demo recording, or a YCB object seen by the replay's virtual camera.
A replay that says "placed" must also say "not placed" when the grasp misses
or cannot hold, so both kinds of plan are replayed.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import goalgrasp
import goalgrasp.sim as sim
from conftest import REPO, data_file

# Not skipped when missing: scripts/test_python.sh installs MuJoCo, and a replay
# test that skipped there would pass unseen.
import mujoco  # type: ignore[import-untyped,unused-ignore]  # noqa: F401

DEMO_TOML = (REPO / "assets" / "scenes" / "demo.toml").read_text()


def scene_text(start_xyz: list[float], start_yaw: float, options: str = "") -> str:
    """The demo scene with the object's true start moved (the goal stays)."""
    text = DEMO_TOML.replace(
        "start = { xyz = [0.55, -0.3, 0.83], rpy = [0.0, 0.0, 0.4] }",
        f"start = {{ xyz = [{start_xyz[0]}, {start_xyz[1]}, {start_xyz[2]}], rpy = [0.0, 0.0, {start_yaw}] }}",
    )
    assert text != DEMO_TOML or start_xyz == [0.55, -0.3, 0.83]
    return text.replace("[options]\n", f"[options]\n{options}\n")


@pytest.fixture(scope="module")
def demo() -> tuple[goalgrasp.Scene, goalgrasp.Plan, sim.ReplayResult]:
    scene = goalgrasp.Scene.demo()
    plan = goalgrasp.Pipeline(scene).plan(goalgrasp.demo_cloud())
    return scene, plan, sim.replay(scene, plan)


def test_the_demo_plan_places_the_object(demo: tuple[goalgrasp.Scene, goalgrasp.Plan, sim.ReplayResult]) -> None:
    _, plan, r = demo
    assert isinstance(r, sim.ReplayResult)
    assert r.object_source == "superquadric" and r.arm == plan.arm
    assert r.lifted and not r.slipped and not r.dropped and not r.knocked_over
    assert r.placed, r
    assert r.position_error <= sim.PLACE_TOLERANCE_M
    assert abs(r.yaw_error) <= sim.PLACE_TOLERANCE_RAD
    # The goal is the plan's: the fitted object moved to its goal pose.
    np.testing.assert_allclose(r.goal_pose, plan.object_goal, atol=1e-9)
    assert r.final_pose.shape == (4, 4)
    assert r.duration > plan.duration
    d = r.to_dict()
    assert json.loads(json.dumps(d))["placed"] is True


def test_a_grasp_5cm_off_the_object_fails(demo: tuple[goalgrasp.Scene, goalgrasp.Plan, sim.ReplayResult]) -> None:
    scene, plan, _ = demo
    # The object 5 cm away from where the plan grasps it (horizontally, along
    # the grasp's closing axis): the same as the grasp moved 5 cm off the object.
    tcp = plan.object_start @ plan.grasp_pose
    closing = tcp[:3, 0].copy()
    closing[2] = 0.0
    closing /= np.linalg.norm(closing)
    for sign in (1.0, -1.0):
        moved = plan.object_start.copy()
        moved[:3, 3] += sign * 0.05 * closing
        r = sim.replay(scene, plan, object_pose=moved)
        assert not r.placed, r
        assert not r.lifted or r.dropped or r.slipped, r


def test_a_grasp_whose_margin_is_below_1_slips() -> None:
    # The demo with the object heavy and the holding check off, so the plan keeps
    # a grasp the check says cannot hold. (The check is conservative: its 0.3 g
    # envelope in every direction and one soft contact per finger; on this grasp
    # the replay still holds 3 kg at a margin of 0.70 and slips at 6 kg, 0.35 —
    # docs/sim/README.md.)
    heavy = goalgrasp.Scene.from_toml_string(
        scene_text([0.55, -0.3, 0.83], 0.4, "mass = 9.0\nmin_holding_margin = 0.0"), REPO / "assets" / "scenes"
    )
    plan = goalgrasp.Pipeline(heavy).plan(goalgrasp.demo_cloud())
    assert plan.holding_margin is not None and plan.holding_margin < 1.0
    r = sim.replay(heavy, plan)
    assert r.mass == 9.0
    assert r.slipped and not r.placed, r
    # The same grasp on a light object holds.
    light = sim.replay(heavy, plan, mass=0.5)
    assert light.lifted and not light.slipped, light


def test_the_cli_plan_json_replays_as_the_python_plan(tmp_path: pathlib.Path) -> None:
    exe = os.environ.get("GOALGRASP_BIN") or shutil.which("goalgrasp")
    if not exe:
        pytest.fail("no goalgrasp binary: set GOALGRASP_BIN or build crates/app")
    subprocess.run([exe, "demo", "--out", str(tmp_path)], check=True, capture_output=True)
    scene_file = REPO / "assets" / "scenes" / "demo.toml"
    r = sim.replay(scene_file, tmp_path / "plan.json")
    assert r.placed, r
    doc = json.loads((tmp_path / "plan.json").read_text())
    r2 = sim.replay(goalgrasp.Scene.from_toml(scene_file), doc)
    assert r2.position_error == pytest.approx(r.position_error, abs=1e-9)


def resting_pose(vertices: np.ndarray, xy: list[float], yaw: float, table_top: float = 0.75) -> list[float]:
    """Where the mesh's frame goes for the mesh to stand on the table, its
    bounding box centred at ``xy`` and turned by ``yaw`` (YCB frames are not centred)."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    c = 0.5 * (lo + hi)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return [xy[0] - (cy * c[0] - sy * c[1]), xy[1] - (sy * c[0] + cy * c[1]), table_top - lo[2]]


@pytest.mark.parametrize(
    ("name", "xy", "yaw"),
    [
        ("005_tomato_soup_can", [0.55, -0.3], 0.4),
        ("003_cracker_box", [0.55, -0.28], 2.6),
        pytest.param(
            "003_cracker_box",
            [0.55, -0.28],
            1.9,
            marks=pytest.mark.xfail(
                strict=True,
                reason="sq-fit: from this view the cracker box's 16.4 cm face fits 5.4 cm deep "
                "(semi-axes 0.105, 0.033, 0.027 m for 0.107, 0.082, 0.036), and the grasp across "
                "it knocks the box over; it placed before with another grasp, chosen when the "
                "hand collided as the URDF's box (issue 18)",
            ),
        ),
    ],
)
def test_a_ycb_object_seen_planned_and_replayed(name: str, xy: list[float], yaw: float) -> None:
    stl = data_file(f"meshes/ycb/{name}.stl")
    v, _ = sim.read_stl(stl)
    scene = goalgrasp.Scene.from_toml_string(scene_text(resting_pose(v, xy, yaw), yaw), REPO / "assets" / "scenes")
    start = scene.object_start
    assert start is not None
    cloud = sim.virtual_cloud(scene, stl, start, seed=1)
    plan = goalgrasp.Pipeline(scene).plan(cloud, seed=0)
    r = sim.replay(scene, plan, object_mesh=stl)
    assert r.object_source == "mesh"
    np.testing.assert_allclose(r.goal_pose, plan.object_goal @ np.linalg.inv(plan.object_start) @ start, atol=1e-9)
    assert r.placed and r.lifted and not r.slipped, r


def test_fingers_that_would_land_on_the_seen_banana_are_refused() -> None:
    # A banana is no superquadric. Seen by a Kinect-sized view (640 x 480) at the right
    # of the table, its straight fit leaves the curve: with the seen-surface check off
    # the plan's open fingers come down on the real banana and push it instead of
    # lifting it; with the check on (the default) every such grasp is refused, and the
    # error says so, rather than a plan that fails on the robot.
    stl = data_file("meshes/ycb/011_banana.stl")
    v, _ = sim.read_stl(stl)
    xyz = resting_pose(v, [0.55, -0.3], 0.4)

    def scene(options: str) -> goalgrasp.Scene:
        return goalgrasp.Scene.from_toml_string(scene_text(xyz, 0.4, options), REPO / "assets" / "scenes")

    checked = scene("mass = 0.066")
    start = checked.object_start
    assert start is not None
    cloud = sim.virtual_cloud(checked, stl, start, seed=0, width=640, height=480)
    unchecked = scene("mass = 0.066\nseen_min_points = 0")
    plan = goalgrasp.Pipeline(unchecked).plan(cloud, seed=0)
    assert plan.rejected["seen_surface"] == 0
    r = sim.replay(unchecked, plan, object_mesh=stl)
    assert not r.placed and not r.lifted, r
    with pytest.raises(goalgrasp.PlanningError, match=r"seen surface [1-9]") as e:
        goalgrasp.Pipeline(checked).plan(cloud, seed=0)
    assert "no grasp could be planned" in str(e.value)


def test_a_mesh_with_a_hole_is_refused() -> None:
    v, f = sim.read_stl(data_file("meshes/ycb/011_banana.stl"))
    sim.check_watertight(v, f)
    with pytest.raises(sim.MeshError, match="not watertight: 3 edges"):
        sim.check_watertight(v, f[1:])
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(sim.MeshError, match="not watertight"):
        sim.check_watertight(v, flipped)
    with pytest.raises(sim.MeshError, match="not positive"):
        sim.check_watertight(v, f[:, ::-1])
    with pytest.raises(sim.MeshError, match="cannot read"):
        sim.read_stl(REPO / "no-such-mesh.stl")
    assert issubclass(sim.MeshError, goalgrasp.GoalgraspError) and issubclass(sim.MeshError, ValueError)


def test_replay_refuses_a_mesh_with_a_hole(
    demo: tuple[goalgrasp.Scene, goalgrasp.Plan, sim.ReplayResult], tmp_path: pathlib.Path
) -> None:
    scene, plan, _ = demo
    v, f = sim.read_stl(data_file("meshes/ycb/011_banana.stl"))
    with pytest.raises(sim.MeshError, match="not watertight"):
        sim.replay(scene, plan, object_mesh=(v, f[2:]))
    bad = tmp_path / "bad.stl"
    bad.write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n")
    with pytest.raises(sim.MeshError, match="V >= 4"):
        sim.replay(scene, plan, object_mesh=bad)


def test_a_plan_of_another_scene_is_refused(tmp_path: pathlib.Path) -> None:
    scene = goalgrasp.Scene.demo()
    plan = goalgrasp.Pipeline(scene).plan(goalgrasp.demo_cloud())
    exe = os.environ.get("GOALGRASP_BIN") or shutil.which("goalgrasp")
    if not exe:
        pytest.fail("no goalgrasp binary: set GOALGRASP_BIN or build crates/app")
    subprocess.run([exe, "demo", "--out", str(tmp_path)], check=True, capture_output=True)
    doc = json.loads((tmp_path / "plan.json").read_text())

    other = dict(doc, arm="middle")
    with pytest.raises(sim.PlanMismatchError, match="arm `middle` is not an arm of the scene"):
        sim.replay(scene, other)
    moved_home = DEMO_TOML.replace("home = [-0.9065, -1.4471", "home = [-0.7, -1.4471").replace(
        "home = [0.9065, -1.4471", "home = [0.7, -1.4471"
    )
    with pytest.raises(sim.PlanMismatchError, match="does not start at the scene's home"):
        sim.replay(goalgrasp.Scene.from_toml_string(moved_home, REPO / "assets" / "scenes"), plan)
    truncated = dict(doc)
    del truncated["trajectory"]
    with pytest.raises(sim.PlanMismatchError, match="not a goalgrasp plan JSON"):
        sim.replay(scene, truncated)
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(sim.PlanMismatchError, match="not JSON"):
        sim.replay(scene, tmp_path / "junk.json")
    renamed = json.loads(json.dumps(doc))
    renamed["trajectory"]["joint_names"][0] = "elbow"
    with pytest.raises(sim.PlanMismatchError, match="are not the scene's arm"):
        sim.replay(scene, renamed)


def test_the_module_command_line(tmp_path: pathlib.Path) -> None:
    exe = os.environ.get("GOALGRASP_BIN") or shutil.which("goalgrasp")
    if not exe:
        pytest.fail("no goalgrasp binary: set GOALGRASP_BIN or build crates/app")
    subprocess.run([exe, "demo", "--out", str(tmp_path)], check=True, capture_output=True)
    scene_file = str(REPO / "assets" / "scenes" / "demo.toml")
    assert sim.main([str(tmp_path / "plan.json"), "--scene", scene_file, "--json"]) == 0
    assert sim.main([str(tmp_path / "nothing.json"), "--scene", scene_file, "--json"]) == 1
