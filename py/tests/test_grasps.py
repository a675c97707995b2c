"""goalgrasp.Pipeline.grasps (Grasps / ArmGrasps / Grasp), Robot.from_scene and the
name lists: against the CLI's `grasps --json`, the planner's arm, and real clouds."""

from __future__ import annotations

import json
import subprocess
from typing import Any

import numpy as np
import pytest

import goalgrasp
from conftest import REPO, data_file, goalgrasp_cli

DEMO_TOML = REPO / "assets" / "scenes" / "demo.toml"
DEMO_MCAP = REPO / "assets" / "scenes" / "demo.mcap"


def test_grasps_agree_with_the_cli_json(demo_grasps: tuple[goalgrasp.Scene, goalgrasp.Grasps]) -> None:
    _, g = demo_grasps
    out = subprocess.run(
        [goalgrasp_cli(), "grasps", "--scene", str(DEMO_TOML), "--cloud", str(DEMO_MCAP), "--top", "0", "--json"],
        check=True,
        capture_output=True,
        text=True,
    )
    cli: dict[str, Any] = json.loads(out.stdout)
    sq = cli["superquadric"]
    np.testing.assert_allclose(g.superquadric.scale, sq["scale"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.superquadric.epsilon, sq["epsilon"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.object_start, sq["pose"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.superquadric.pose, sq["pose"], rtol=1e-9, atol=1e-12)
    assert g.residual == pytest.approx(sq["residual"], rel=1e-9)
    assert g.points_used == sq["points_used"]
    np.testing.assert_allclose(g.object_goal, cli["object_goal"], rtol=1e-9, atol=1e-12)
    assert g.candidates == cli["candidates"] > 0
    assert len(g.object["clutter_ids"]) == cli["clutter"]
    assert g.object == cli["object"]
    assert [a.arm for a in g.arms] == [a["arm"] for a in cli["arms"]] == ["left", "right"]
    for arm, c in zip(g.arms, cli["arms"]):
        assert (arm.candidates, arm.kept, len(arm)) == (c["candidates"], c["kept"], c["kept"])
        assert arm.rejected == c["rejected"]
        assert arm.rejected_detail == c["rejected_detail"]
        assert len(arm.grasps) == len(c["grasps"]) == arm.kept > 0
        for gr, cg in zip(arm.grasps, c["grasps"]):
            assert gr.arm == arm.arm and gr.rank == cg["rank"]
            np.testing.assert_allclose(gr.T_object_tcp, cg["pose"], rtol=1e-9, atol=1e-12)
            assert (gr.m_g_goal, gr.m_g_start) == pytest.approx((cg["mg_goal"], cg["mg_start"]), rel=1e-9)
            assert (gr.solutions_goal, gr.solutions_start) == (cg["solutions_goal"], cg["solutions_start"])
            assert gr.width == pytest.approx(cg["width"], rel=1e-9)
            np.testing.assert_allclose(gr.approach_goal, cg["approach_goal"], rtol=1e-9, atol=1e-12)
            assert gr.holding_margin == pytest.approx(cg["holding_margin"], rel=1e-9)
            assert gr.grip_force == pytest.approx(cg["grip_force_n"], rel=1e-9)


def test_grasp_frames_and_the_planners_arm(demo_grasps: tuple[goalgrasp.Scene, goalgrasp.Grasps]) -> None:
    scene, g = demo_grasps
    assert g.strategy == "mg-goal" and g.validation == "full" and g.seed == 0
    np.testing.assert_array_equal(g.T_world_object_start, g.object_start)
    np.testing.assert_array_equal(g.T_world_object_goal, g.object_goal)
    for arm in g.arms:
        robot = goalgrasp.Robot.from_scene(scene, arm.arm)
        assert robot.joint_names == scene.robot(arm.arm).joint_names
        assert robot.in_collision(scene.home(arm.arm)) is None
        m_g = [gr.m_g_goal for gr in arm.grasps]
        # mg-goal: best comfort at the goal first
        assert m_g == sorted(m_g, reverse=True)
        assert [gr.rank for gr in arm.grasps] == list(range(arm.kept))
        for gr in arm.grasps:
            # the grasp is rigid: one tool pose in the object frame, at both ends
            np.testing.assert_allclose(g.object_start @ gr.T_object_tool, gr.T_world_tool_start, atol=1e-9)
            np.testing.assert_allclose(g.object_goal @ gr.T_object_tool, gr.T_world_tool_goal, atol=1e-9)
            np.testing.assert_allclose(gr.approach_goal, gr.T_world_tool_goal[:3, 2], atol=1e-12)
            np.testing.assert_allclose(gr.approach_start, gr.T_world_tool_start[:3, 2], atol=1e-12)
            # the arm's tip link is at the Franka hand's TCP, turned about the
            # approach axis (the hand file's finger axes are not the URDF's)
            tcp_in_tool = np.linalg.inv(gr.T_object_tool) @ gr.T_object_tcp
            np.testing.assert_allclose(tcp_in_tool[:3, 3], 0.0, atol=1e-9)
            np.testing.assert_allclose(tcp_in_tool[:3, 2], [0.0, 0.0, 1.0], atol=1e-9)
            assert gr.ik_goal.shape == (gr.solutions_goal, robot.dof)
            assert gr.ik_start.shape == (gr.solutions_start, robot.dof)
            # the IK solutions are the planner's arm's: FK gives the tool pose
            # and m_g is their mean manipulability
            for ik, pose, mg in (
                (gr.ik_goal, gr.T_world_tool_goal, gr.m_g_goal),
                (gr.ik_start, gr.T_world_tool_start, gr.m_g_start),
            ):
                for q in ik:
                    np.testing.assert_allclose(robot.fk(q), pose, atol=1e-4)
                    assert robot.in_collision(q) is None
                assert np.mean([robot.manipulability(q) for q in ik]) == pytest.approx(mg, rel=1e-9)
            # every kept grasp was checked for holding (the Franka hand: 70 N)
            assert gr.holding_margin is not None and gr.holding_margin >= scene.holding["min_holding_margin"]
            assert gr.grip_force is not None and 0 < gr.grip_force < 70
            assert 0 < gr.width <= scene.hand["max_aperture"]
        assert "ArmGrasps(" in repr(arm)
    assert "Grasp(arm=" in repr(g.arms[0].grasps[0]) and "Grasps(" in repr(g)


def test_rejections_name_every_reason(demo_grasps: tuple[goalgrasp.Scene, goalgrasp.Grasps]) -> None:
    _, g = demo_grasps
    reasons = goalgrasp.rejection_reasons()
    closing = goalgrasp.aperture_reasons()
    assert "slip" in closing and "cannot_hold" in reasons and reasons[: len(closing)] == closing
    assert len(set(reasons)) == len(reasons)
    for arm in g.arms:
        r = arm.rejected
        assert list(r) == ["aperture", *reasons]
        assert r["aperture"] == sum(r[k] for k in closing)
        assert arm.kept + sum(r[k] for k in reasons) == arm.candidates
        # the demo's box is wider than the Franka hand along its long axis, and
        # its edges pinch: both show, with the narrowest too-wide closing
        assert r["too_wide"] > 0 and r["slip"] > 0
        d = arm.rejected_detail
        assert d["narrowest_too_wide_m"] is not None and d["narrowest_too_wide_m"] > goalgrasp.Scene.demo().hand["max_aperture"]
        assert sum(d["obstacles_hit"].values()) == r["hand_collision_goal"] + r["hand_collision_start"]


def test_grasps_of_another_object_by_id_and_by_near() -> None:
    scene = goalgrasp.Scene.demo()
    pipe = goalgrasp.Pipeline(scene)
    cloud = goalgrasp.demo_cloud()
    # object 1 is the cylinder beside the box; the box (object 0) is then clutter
    by_id = pipe.grasps(cloud, object=1)
    assert by_id.object["id"] == 1 and by_id.object["clutter_ids"] == [0]
    assert by_id.object["near_distance_m"] is None
    centre = by_id.object_start[:3, 3]
    by_near = pipe.grasps(cloud, near=centre)
    assert by_near.object["id"] == 1
    # the distance is from the cluster's centre, which the fit's (the whole
    # cylinder's, seen from one side) lies behind
    assert by_near.object["near_distance_m"] is not None and by_near.object["near_distance_m"] < 0.05
    np.testing.assert_allclose(by_near.object_start, by_id.object_start, atol=1e-12)
    assert [a.kept for a in by_near.arms] == [a.kept for a in by_id.arms]
    assert all(a.kept > 0 for a in by_id.arms)


def test_bad_grasps_input_raises_the_right_errors(demo_grasps: tuple[goalgrasp.Scene, goalgrasp.Grasps]) -> None:
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.demo())
    cloud = goalgrasp.demo_cloud()
    with pytest.raises(goalgrasp.FitError, match=r"shape \(N, 3\)"):
        pipe.grasps(np.zeros((4, 2)))
    with pytest.raises(goalgrasp.SceneError, match="not both"):
        pipe.grasps(cloud, object=0, near=[0.5, -0.3, 0.8])
    with pytest.raises(goalgrasp.SceneError, match="not finite"):
        pipe.grasps(cloud, near=[float("nan"), 0.0, 0.0])
    with pytest.raises(goalgrasp.SceneError, match=r"shape \(3,\)"):
        pipe.grasps(cloud, near=[1.0, 2.0])
    with pytest.raises(goalgrasp.FitError, match="there is no object 7"):
        pipe.grasps(cloud, object=7)
    with pytest.raises(goalgrasp.FitError, match="no object near"):
        pipe.plan(cloud, near=[3.0, 3.0, 3.0])
    with pytest.raises(goalgrasp.FitError, match=r"width × height must equal the number of points"):
        pipe.grasps(cloud, image=(5, 5))
    with pytest.raises(goalgrasp.SceneError, match=r"unknown validation `strict`"):
        pipe.grasps(cloud, validation="strict")  # type: ignore[arg-type]
    with pytest.raises(goalgrasp.FitError):
        pipe.grasps(np.zeros((0, 3)))
    with pytest.raises(goalgrasp.SceneError, match=r"no arm `middle` in the scene \(have: left, right\)"):
        demo_grasps[1].arm("middle")


def test_robot_from_scene_is_the_scene_arm() -> None:
    scene = goalgrasp.Scene.demo()
    with pytest.raises(goalgrasp.SceneError, match=r"no arm `middle` in the scene \(have: left, right\)"):
        goalgrasp.Robot.from_scene(scene, "middle")
    right = goalgrasp.Robot.from_scene(scene, "right")
    assert (right.base, right.tip, right.dof) == ("torso", "right_panda_hand_tcp", 7)
    # the chain is the embedded torso → right hand chain: the same FK
    alone = goalgrasp.Robot.embedded("bimanual_right")
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = right.lower + rng.random(7) * (right.upper - right.lower)
        np.testing.assert_allclose(right.fk(q), alone.fk(q), atol=1e-12)
    # its collision world holds the scene's table: the hand pushed down into it collides
    # (its palm: the Franka hand file's palm face is 45 mm behind the TCP; the fingers
    # move and are not in this world)
    home = scene.home("right")
    assert right.in_collision(home) is None
    table_top = scene.boxes[0]["center"][2] + 0.5 * scene.boxes[0]["size"][2]
    pose = right.fk(home)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])  # pointing down
    pose[:3, 3] = [0.6, -0.3, table_top - 0.06]
    down = right.ik(pose, q0=home)
    assert down is not None
    assert "table" in str(right.in_collision(down))
    assert "table" not in str(alone.in_collision(down))


def test_embedded_names_are_those_scene_files_take() -> None:
    robots, hands = goalgrasp.embedded_robots(), goalgrasp.embedded_hands()
    assert "embedded:bimanual" in robots and "embedded:panda_arm" in robots
    assert "embedded:franka_hand" in hands and "embedded:schunk_sdh" in hands
    text = DEMO_TOML.read_text()
    # an unknown name's error lists exactly these (the library's own tables)
    for line, names in (('hand = "embedded:franka_hand"', hands), ('urdf = "embedded:bimanual"', robots)):
        assert line in text
        bad = line.split("embedded:")[0] + 'embedded:nope"'
        with pytest.raises(goalgrasp.SceneError) as e:
            goalgrasp.Scene.from_toml_string(text.replace(line, bad))
        listed = str(e.value).split("(have: ")[1].rstrip(")").split(", ")
        assert ["embedded:" + n for n in listed] == names
    # every hand loads in a scene
    loaded = {
        goalgrasp.Scene.from_toml_string(text.replace('"embedded:franka_hand"', f'"{h}"')).hand["name"] for h in hands
    }
    assert len(loaded) == len(hands)
    # every robot loads where the CLI takes a URDF
    for r in robots:
        out = subprocess.run([goalgrasp_cli(), "urdf", r], check=True, capture_output=True, text=True)
        assert out.stdout.strip(), r


def test_real_kinect_milk_carton_grasps_with_a_tcp_ahead_of_the_tool() -> None:
    # the PCL milk-carton scan as ROS 2 PointCloud2 in MCAP, in the demo workcell
    # with the three-finger hand (tests/fixtures/milk_scene.toml), whose TCP lies
    # ahead of the arm's tip link: T_object_tool and T_object_tcp differ
    scene = goalgrasp.Scene.from_toml(REPO / "tests" / "fixtures" / "milk_scene.toml")
    assert scene.hand["fingers"] == 3
    cloud = goalgrasp.read_cloud(data_file("clouds/mcap/milk_pointcloud2.mcap"))
    g = goalgrasp.Pipeline(scene).grasps(cloud, image=(len(cloud), 1))
    assert any(w["measure"] == "no_table_seen" for w in g.object["warnings"])
    assert sum(a.kept for a in g.arms) > 0
    for arm in g.arms:
        robot = goalgrasp.Robot.from_scene(scene, arm.arm)
        for gr in arm.grasps[:5]:
            tcp_in_tool = np.linalg.inv(gr.T_object_tool) @ gr.T_object_tcp
            # the TCP is ahead of the tool along its approach axis, not rotated
            np.testing.assert_allclose(tcp_in_tool[:3, :3], np.eye(3), atol=1e-9)
            assert tcp_in_tool[2, 3] > 0.05 and np.linalg.norm(tcp_in_tool[:2, 3]) < 1e-9
            np.testing.assert_allclose(g.object_goal @ gr.T_object_tool, gr.T_world_tool_goal, atol=1e-9)
            for q in gr.ik_goal:
                np.testing.assert_allclose(robot.fk(q), gr.T_world_tool_goal, atol=1e-4)
            assert gr.holding_margin is not None and gr.holding_margin >= scene.holding["min_holding_margin"]
