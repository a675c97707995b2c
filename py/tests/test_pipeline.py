"""goalgrasp.Scene / Pipeline / Plan: the whole method on the embedded demo and on scene files."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import goalgrasp
from conftest import REPO, data_file


@pytest.fixture(scope="module")
def demo() -> tuple[goalgrasp.Scene, goalgrasp.Plan]:
    scene = goalgrasp.Scene.demo()
    return scene, goalgrasp.Pipeline(scene).plan(goalgrasp.demo_cloud())


def test_demo_scene() -> None:
    scene = goalgrasp.Scene.demo()
    assert scene.arms == ["left", "right"]
    assert scene.cloud_frame == "camera"
    cam = scene.camera_pose
    np.testing.assert_allclose(cam[:3, :3].T @ cam[:3, :3], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(cam[:3, 3], [1.5, 0.0, 1.45])
    assert scene.home("left").shape == (7,)
    with pytest.raises(goalgrasp.SceneError, match="no arm `middle`"):
        scene.home("middle")


def test_demo_plan_is_executable(demo: tuple[goalgrasp.Scene, goalgrasp.Plan]) -> None:
    scene, plan = demo
    assert plan.arm in scene.arms
    robot = scene.robot(plan.arm)
    reach, transport = plan.reach, plan.transport
    assert reach.shape[1] == transport.shape[1] == robot.dof
    # reach starts at home and ends where transport starts, at the grasp
    np.testing.assert_allclose(reach[0], scene.home(plan.arm), atol=1e-9)
    np.testing.assert_allclose(reach[-1], transport[0], atol=1e-9)
    np.testing.assert_allclose(robot.fk(reach[-1]), plan.tool_start, atol=1e-3)
    np.testing.assert_allclose(robot.fk(transport[-1]), plan.tool_goal, atol=1e-3)
    # every waypoint within limits and clear of the table and obstacles
    # (the transport carries the object, which the robot here does not)
    for q in np.vstack([reach, transport]):
        assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)
    for q in reach:
        assert robot.in_collision(q) is None, q
    # the grasp is rigid: the tool moves with the object from start to goal
    # (the arms' base, the torso, is the world frame)
    moved = plan.object_goal @ np.linalg.inv(plan.object_start) @ plan.tool_start
    np.testing.assert_allclose(moved, plan.tool_goal, atol=1e-6)
    assert plan.m_g_goal > 0 and plan.m_g_start > 0
    assert 0 < plan.width < 0.08
    # the holding check ran (the Franka hand has a force limit) and kept a grasp that holds
    assert plan.holding_margin is not None and plan.holding_margin >= 1.5
    assert plan.grip_force is not None and 0 < plan.grip_force < 70
    assert plan.steps > 0 and plan.length > 0
    assert plan.kept <= plan.candidates and plan.candidates > 0
    # every reason is reported (slip once went missing), the hand's closing summed in aperture
    closing = ["too_wide", "too_narrow", "no_contact", "slip", "palm", "seen_surface"]
    arm = [
        "hand_collision_goal",
        "hand_collision_start",
        "no_ik_goal",
        "no_ik_start",
        "no_approach_start",
        "no_lift_start",
        "no_lowering_goal",
        "no_retreat_goal",
        "cannot_hold",
    ]
    assert list(plan.rejected) == ["aperture", *closing, *arm]
    # the same as the library's list (read from the Rust enum)
    assert list(plan.rejected) == ["aperture", *goalgrasp.rejection_reasons()]
    assert goalgrasp.aperture_reasons() == closing
    assert plan.rejected["aperture"] == sum(plan.rejected[k] for k in closing)
    assert plan.kept + plan.rejected["aperture"] + sum(plan.rejected[k] for k in arm) == plan.candidates
    assert set(plan.timings) == {"fit", "grasps", "planning", "total"}
    assert plan.timings["total"] >= plan.timings["fit"]
    outcomes = {a["arm"]: a for a in plan.arms}
    assert outcomes[plan.arm]["success_rank"] == plan.grasp_rank
    # the object is on the right of the table: the right arm, nearer, takes it
    assert plan.arm == "right"
    assert outcomes["right"]["shoulder_distance"] < outcomes["left"]["shoulder_distance"]
    # its plan is kept whatever the left arm finds, so the left arm is not planned
    assert outcomes["left"]["outranked_by"] == "right" and outcomes["right"]["outranked_by"] is None
    assert outcomes["left"]["success_rank"] is None and outcomes["left"]["kept"] > 0
    assert plan.validation == "full"
    # the hand opens beyond the grasp's width, leaves the object at the goal and backs off
    assert plan.width < plan.opening <= 0.08
    np.testing.assert_allclose(plan.retreat[0], transport[-1], atol=1e-12)
    back = np.linalg.inv(robot.fk(plan.retreat[0])) @ robot.fk(plan.retreat[-1])
    np.testing.assert_allclose(back[:3, 3], [0, 0, -0.06], atol=1e-3)
    assert "Plan(arm=" in repr(plan)


def test_plan_frames_and_the_grasps_listing(
    demo: tuple[goalgrasp.Scene, goalgrasp.Plan], demo_grasps: tuple[goalgrasp.Scene, goalgrasp.Grasps]
) -> None:
    scene, plan = demo
    # the clearly named poses are the old ones
    np.testing.assert_array_equal(plan.T_world_object_start, plan.object_start)
    np.testing.assert_array_equal(plan.T_world_object_goal, plan.object_goal)
    np.testing.assert_array_equal(plan.T_object_tcp, plan.grasp_pose)
    np.testing.assert_array_equal(plan.T_world_tool_start, plan.tool_start)
    np.testing.assert_array_equal(plan.T_world_tool_goal, plan.tool_goal)
    np.testing.assert_allclose(plan.object_start @ plan.T_object_tool, plan.tool_start, atol=1e-9)
    np.testing.assert_allclose(plan.object_goal @ plan.T_object_tool, plan.tool_goal, atol=1e-9)
    # the planner's arm: FK of the reach's end is the tool at the start
    robot = goalgrasp.Robot.from_scene(scene, plan.arm)
    np.testing.assert_allclose(robot.fk(plan.reach[-1]), plan.T_world_tool_start, atol=1e-3)
    assert plan.object["id"] == 0 and plan.object["clutter_ids"] == [1]
    d = plan.rejected_detail
    kept_arm = next(a for a in plan.arms if a["arm"] == plan.arm)
    assert kept_arm["rejected"] == plan.rejected and kept_arm["rejected_detail"] == d
    assert sum(d["obstacles_hit"].values()) == plan.rejected["hand_collision_goal"] + plan.rejected["hand_collision_start"]
    # the listing has the same object and, as no demo grasp fails to hold, the same
    # ranked grasps as the plan tried: the planned one at its rank
    _, g = demo_grasps
    np.testing.assert_allclose(g.object_start, plan.object_start, atol=1e-12)
    arm = g.arm(plan.arm)
    assert arm.rejected["cannot_hold"] == 0 and arm.kept == plan.kept
    assert {k: v for k, v in arm.rejected.items() if k != "cannot_hold"} == {
        k: v for k, v in plan.rejected.items() if k != "cannot_hold"
    }
    for a in plan.arms:
        listed = g.arm(a["arm"])
        assert a["rejected_detail"] == listed.rejected_detail
        assert {k: v for k, v in a["rejected"].items() if k != "cannot_hold"} == {
            k: v for k, v in listed.rejected.items() if k != "cannot_hold"
        }
    chosen = arm.grasps[plan.grasp_rank]
    np.testing.assert_allclose(chosen.T_object_tcp, plan.T_object_tcp, atol=1e-12)
    np.testing.assert_allclose(chosen.T_world_tool_goal, plan.tool_goal, atol=1e-12)
    assert chosen.m_g_goal == plan.m_g_goal and chosen.holding_margin == pytest.approx(plan.holding_margin)


def test_demo_object_goes_to_the_goal(demo: tuple[goalgrasp.Scene, goalgrasp.Plan]) -> None:
    _, plan = demo
    # goal = { xy = [0.6, -0.1], yaw = 0.6 } in demo.toml; the object rests at its start height
    np.testing.assert_allclose(plan.object_goal[:2, 3], [0.6, -0.1], atol=1e-9)
    assert plan.object_goal[2, 3] == pytest.approx(plan.object_start[2, 3])
    # the recording was made from a box at (0.55, -0.3, 0.83): the fit finds it
    np.testing.assert_allclose(plan.object_start[:3, 3], [0.55, -0.3, 0.83], atol=0.02)
    assert plan.cloud.shape[1] == 3 and np.isfinite(plan.cloud).all()


def test_plan_is_deterministic(demo: tuple[goalgrasp.Scene, goalgrasp.Plan]) -> None:
    scene, plan = demo
    again = goalgrasp.Pipeline(scene).plan(goalgrasp.demo_cloud())
    np.testing.assert_array_equal(again.reach, plan.reach)
    np.testing.assert_array_equal(again.transport, plan.transport)


def test_scene_file_from_disk() -> None:
    scene = goalgrasp.Scene.from_toml(REPO / "assets" / "scenes" / "demo.toml")
    assert scene.arms == goalgrasp.Scene.demo().arms
    cloud = goalgrasp.read_cloud(REPO / "assets" / "scenes" / "demo.mcap")
    np.testing.assert_array_equal(cloud, goalgrasp.demo_cloud())


def _demo_text() -> str:
    return (REPO / "assets" / "scenes" / "demo.toml").read_text()


def test_unreachable_goal_raises_planning_error() -> None:
    text = _demo_text().replace("goal = { xy = [0.6, -0.1], yaw = 0.6 }", "goal = { xy = [4.0, 3.0], yaw = 0.6 }")
    assert "4.0, 3.0" in text
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.from_toml_string(text))
    with pytest.raises(goalgrasp.PlanningError, match="no grasp could be planned"):
        pipe.plan(goalgrasp.demo_cloud())


def test_goal_in_collision_raises_planning_error_naming_the_obstacle() -> None:
    # a box standing where the object must go
    box = '[[obstacles]]\nname = "blocker"\ncenter = [0.6, -0.1, 0.85]\nsize = [0.3, 0.3, 0.2]\n\n[camera]'
    text = _demo_text().replace("[camera]", box, 1)
    assert "blocker" in text
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.from_toml_string(text))
    with pytest.raises(goalgrasp.PlanningError, match=r"the object at its goal .* inside obstacle `blocker`"):
        pipe.plan(goalgrasp.demo_cloud())
    # the goal sunk into the table
    text = _demo_text().replace(
        "goal = { xy = [0.6, -0.1], yaw = 0.6 }", "goal = { xy = [0.6, -0.1], z = 0.7, yaw = 0.6 }"
    )
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.from_toml_string(text))
    with pytest.raises(goalgrasp.PlanningError, match="inside the table `table`"):
        pipe.plan(goalgrasp.demo_cloud())


def test_bad_scenes_raise_scene_error(tmp_path: pathlib.Path) -> None:
    with pytest.raises(goalgrasp.SceneError, match="cannot read"):
        goalgrasp.Scene.from_toml(tmp_path / "none.toml")
    with pytest.raises(goalgrasp.SceneError):
        goalgrasp.Scene.from_toml_string("this is [not toml")
    with pytest.raises(goalgrasp.SceneError, match="unknown field"):
        goalgrasp.Scene.from_toml_string(_demo_text() + "\n[extra]\nfoo = 1\n")
    with pytest.raises(goalgrasp.SceneError, match="no embedded file"):
        goalgrasp.Scene.from_toml_string(_demo_text().replace('urdf = "embedded:bimanual"', 'urdf = "embedded:nope"'))


def test_bad_plan_input() -> None:
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.demo())
    with pytest.raises(goalgrasp.FitError, match=r"shape \(N, 3\)"):
        pipe.plan(np.zeros((5, 2)))
    with pytest.raises(goalgrasp.FitError):
        pipe.plan(np.zeros((0, 3)))
    with pytest.raises(goalgrasp.FitError):
        pipe.plan(np.full((100, 3), np.nan))
    with pytest.raises(goalgrasp.SceneError, match="unknown strategy"):
        # the stubs type `strategy` as the accepted names, so mypy flags this on purpose
        pipe.plan(goalgrasp.demo_cloud(), strategy="best")  # type: ignore[arg-type]
    with pytest.raises(goalgrasp.SceneError, match=r"unknown validation `strict` \(full, paper\)"):
        pipe.plan(goalgrasp.demo_cloud(), validation="strict")  # type: ignore[arg-type]


def test_paper_validation_keeps_at_least_what_full_keeps() -> None:
    pipe = goalgrasp.Pipeline(goalgrasp.Scene.demo())
    cloud = goalgrasp.demo_cloud()
    full, paper = pipe.plan(cloud), pipe.plan(cloud, validation="paper")
    assert (full.validation, paper.validation) == ("full", "paper")
    moves = ["no_approach_start", "no_lift_start", "no_lowering_goal", "no_retreat_goal"]
    assert all(paper.rejected[k] == 0 for k in moves)
    assert paper.kept == full.kept + sum(full.rejected[k] for k in moves)


def test_table_only_cloud_raises_fit_error() -> None:
    # the demo recording with everything above the table top (0.75 m) cut away
    scene = goalgrasp.Scene.demo()
    cloud = goalgrasp.demo_cloud()
    cam = scene.camera_pose
    world_z = cloud @ cam[2, :3] + cam[2, 3]
    table = cloud[world_z < 0.755]
    assert 1000 < len(table) < len(cloud)
    with pytest.raises(goalgrasp.FitError, match=r"only a plane \(the table\): no object stands on it"):
        goalgrasp.Pipeline(scene).plan(table)


def test_real_kinect_milk_carton_scan_plans() -> None:
    # the PCL milk-carton scan recorded as ROS 2 PointCloud2 in MCAP, placed in the
    # demo workcell by tests/fixtures/milk_scene.toml (three-finger hand)
    scene = goalgrasp.Scene.from_toml(REPO / "tests" / "fixtures" / "milk_scene.toml")
    cloud = goalgrasp.read_cloud(data_file("clouds/mcap/milk_pointcloud2.mcap"))
    assert cloud.shape == (13_704, 3)
    plan = goalgrasp.Pipeline(scene).plan(cloud)
    sq = plan.superquadric
    assert max(sq.epsilon) < 0.5, sq
    # standing: the longest axis is vertical
    long_axis = sq.pose[:3, int(np.argmax(sq.scale))]
    assert abs(long_axis[2]) > 0.98, long_axis
    robot = scene.robot(plan.arm)
    np.testing.assert_allclose(plan.reach[0], scene.home(plan.arm), atol=1e-9)
    for q in plan.reach:
        assert robot.in_collision(q) is None, q
    np.testing.assert_allclose(robot.fk(plan.transport[-1]), plan.tool_goal, atol=1e-3)
