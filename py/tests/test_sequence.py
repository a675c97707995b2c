"""goalgrasp.Pipeline.plan_sequence / goalgrasp.Sequence: both objects of the demo's
real recording moved, one after the other, each step from home back to home."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO

import goalgrasp

SCENES = REPO / "assets" / "scenes"
DEMO_TOML = (SCENES / "demo.toml").read_text()
# the box (the larger object) to the demo's goal; the can to the front left
TASKS = """
[[tasks]]
size_rank = 0
goal = { xy = [0.6, -0.1], yaw = 0.6 }

[[tasks]]
size_rank = 1
goal = { xy = [0.5, 0.2], yaw = 0.0 }
"""


@pytest.fixture(scope="module")
def sequence() -> tuple[goalgrasp.Scene, goalgrasp.Sequence]:
    scene = goalgrasp.Scene.from_toml_string(DEMO_TOML + TASKS, SCENES)
    return scene, goalgrasp.Pipeline(scene).plan_sequence(goalgrasp.demo_cloud())


def test_both_objects_are_moved_in_an_order_that_plans(
    sequence: tuple[goalgrasp.Scene, goalgrasp.Sequence],
) -> None:
    scene, s = sequence
    assert sorted(s.order) == [0, 1] and s.choice in ("written", "greedy", "alternative")
    assert s.reason and "Sequence(order=" in repr(s)
    assert [st["task"] for st in s.steps] == s.order
    assert s.task_objects[0] != s.task_objects[1]
    assert {o["id"] for o in s.objects} >= set(s.task_objects)
    assert s.written["order"] == [0, 1]
    assert s.written["planned"] == (s.written["failure"] is None)
    # steps of the written order shown from the kept order's work: only when
    # it is not the order kept, and only steps of it (positions in its order)
    reused = s.written["reused"]
    assert all(0 <= i < 2 for i in reused)
    assert not reused or s.order != [0, 1]
    assert set(s.timings) == {"fit", "ordering", "planning", "total"}
    total = 0.0
    for k, st in enumerate(s.steps):
        plan = st["plan"]
        # the steps one after the other on one clock
        assert st["start_s"] == pytest.approx(total)
        assert st["object"] == s.task_objects[st["task"]]
        # the other object stands in the world of this step
        assert plan.object["id"] == st["object"]
        assert [i for i in s.task_objects if i != st["object"]][0] in plan.object["clutter_ids"]
        t, q, _, _ = plan.trajectory()
        home = scene.home(plan.arm)
        # every step starts at home and comes back there: one motion
        np.testing.assert_allclose(q[0], home, atol=1e-9)
        np.testing.assert_allclose(q[-1], home, atol=1e-9)
        phases = [p["phase"] for p in plan.phases]
        assert phases[-2:] == ["retreat", "return"], phases
        # the goal reached is the task's goal
        goal = plan.T_world_object_goal
        task_goal = [(0.6, -0.1), (0.5, 0.2)][st["task"]]
        np.testing.assert_allclose(goal[:2, 3], task_goal, atol=1e-9)
        total += plan.duration
        assert k < 2
    assert s.duration == pytest.approx(total)


def test_a_scene_without_tasks_is_refused() -> None:
    with pytest.raises(goalgrasp.SceneError, match="no \\[\\[tasks\\]\\]"):
        goalgrasp.Pipeline(goalgrasp.Scene.demo()).plan_sequence(goalgrasp.demo_cloud())
