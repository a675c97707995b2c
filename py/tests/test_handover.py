"""goalgrasp.Pipeline.plan_handover / goalgrasp.Handover: one arm hands the demo's box to the other."""

from __future__ import annotations

import numpy as np
import pytest

import goalgrasp


@pytest.fixture(scope="module")
def handover() -> tuple[goalgrasp.Scene, goalgrasp.Handover]:
    scene = goalgrasp.Scene.demo()
    return scene, goalgrasp.Pipeline(scene).plan_handover(goalgrasp.demo_cloud())


def test_both_arms_take_turns_on_one_clock(handover: tuple[goalgrasp.Scene, goalgrasp.Handover]) -> None:
    scene, h = handover
    assert {h.giver, h.taker} == {"left", "right"}
    for arm in (h.giver, h.taker):
        t, q, qd, qdd = h.trajectory(arm)
        assert q.shape == (len(t), 7) and qd.shape == q.shape and qdd.shape == q.shape
        assert np.all(np.diff(t) >= 0) and t[0] == 0.0
        assert t[-1] == pytest.approx(h.duration)
        assert len(h.gripper(arm)) == len(t)
        assert len(h.joint_names(arm)) == 7
        np.testing.assert_allclose(q[0], scene.home(arm), atol=1e-9)
    giver = [p["phase"] for p in h.phases(h.giver)]
    taker = [p["phase"] for p in h.phases(h.taker)]
    assert giver[:6] == ["reach", "approach", "close", "lift", "transport", "lower"]
    assert "return" in giver and "wait" in giver and taker[0] == "wait"
    # the giver opens only once the taker has closed on the object
    close = next(p for p in h.phases(h.taker) if p["phase"] == "close")
    opened = next(p for p in h.phases(h.giver) if p["phase"] == "open")
    assert close["start_s"] + close["duration_s"] <= opened["start_s"] + 1e-9
    assert h.pairs_tried >= 1 and h.planning_time > 0.0 and h.score > 0.0


def test_the_hands_meet_at_the_handover_pose(handover: tuple[goalgrasp.Scene, goalgrasp.Handover]) -> None:
    scene, h = handover
    hand = h.T_world_object_handover
    for arm, tool_in_object, phase in (
        (h.giver, h.T_object_tool_give, "lower"),
        (h.taker, h.T_object_tool_take, "approach"),
    ):
        robot = goalgrasp.Robot.from_scene(scene, arm)
        t, q, _, _ = h.trajectory(arm)
        end = next(p for p in h.phases(arm) if p["phase"] == phase)
        k = int(np.searchsorted(t, end["start_s"] + end["duration_s"] - 1e-9))
        np.testing.assert_allclose(robot.fk(q[k]), hand @ tool_in_object, atol=1e-3)
    # the two grasps hold the object from different sides
    give, take = h.T_object_tcp_give, h.T_object_tcp_take
    assert np.linalg.norm(give[:3, 3] - take[:3, 3]) > 0.02
    # the object is lifted off the table at the handover and rests at the goal
    assert h.T_world_object_handover[2, 3] > h.T_world_object_start[2, 3] + 0.1
    np.testing.assert_allclose(h.T_world_object_goal[:2, 3], [0.6, -0.1], atol=1e-9)


def test_an_arm_not_in_the_handover_is_a_scene_error(handover: tuple[goalgrasp.Scene, goalgrasp.Handover]) -> None:
    _, h = handover
    with pytest.raises(goalgrasp.SceneError, match="no arm `middle`"):
        h.trajectory("middle")
