"""Robot.plan / plan_to_pose / time_parameterize: the pipeline's planner and timing on any chain."""

from __future__ import annotations

import numpy as np
import pytest

import goalgrasp


@pytest.fixture()
def walled() -> goalgrasp.Robot:
    r = goalgrasp.Robot.embedded("panda")
    r.add_box("wall", [0.45, 0.0, 0.5], [0.05, 0.05, 0.3])
    return r


START = np.array([-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785])
GOAL = np.array([0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785])


def test_plan_goes_round_the_wall_and_is_deterministic(walled: goalgrasp.Robot) -> None:
    # the straight joint line is blocked, so the test means something
    assert any(walled.in_collision(START + s * (GOAL - START)) for s in np.linspace(0, 1, 21))
    path = walled.plan(START, GOAL, seed=3)
    assert path.shape[1] == 7 and path.shape[0] >= 2
    np.testing.assert_allclose(path[0], START, atol=0)
    np.testing.assert_allclose(path[-1], GOAL, atol=1e-12)
    for a, b in zip(path, path[1:]):
        for s in np.linspace(0, 1, 9):
            q = a + s * (b - a)
            assert walled.in_collision(q) is None
            assert np.all(q >= walled.lower - 1e-9) and np.all(q <= walled.upper + 1e-9)
    np.testing.assert_array_equal(walled.plan(START, GOAL, seed=3), path)


def test_plan_to_pose_ends_at_the_pose(walled: goalgrasp.Robot) -> None:
    pose = walled.fk(GOAL)
    path = walled.plan_to_pose(START, pose, seed=1)
    np.testing.assert_allclose(path[0], START, atol=0)
    np.testing.assert_allclose(walled.fk(path[-1]), pose, atol=1e-3)


def test_planning_errors_say_why(walled: goalgrasp.Robot) -> None:
    blocked = goalgrasp.Robot.embedded("panda")
    tip = blocked.fk(GOAL)[:3, 3]
    blocked.add_box("block", tip, [0.05, 0.05, 0.05])
    with pytest.raises(goalgrasp.PlanningError, match="goal configuration .*in collision.*block"):
        blocked.plan(START, GOAL)
    with pytest.raises(goalgrasp.PlanningError, match="start configuration in collision.*block"):
        blocked.plan(GOAL, START)
    with pytest.raises(goalgrasp.PlanningError, match="max_iterations"):
        walled.plan(START, GOAL, max_iterations=0)
    with pytest.raises(goalgrasp.PlanningError, match="resolution"):
        walled.plan(START, GOAL, resolution=0.0)
    with pytest.raises(goalgrasp.KinematicsError):
        walled.plan(START[:3], GOAL)


def test_time_parameterize_respects_the_limits(walled: goalgrasp.Robot) -> None:
    path = walled.plan(START, GOAL, seed=3)
    t, q, qd, qdd = walled.time_parameterize(path, max_acceleration=4.0)
    assert q.shape == qd.shape == qdd.shape == (t.shape[0], 7)
    assert t[0] == 0 and np.all(np.diff(t) > 0) and np.all(np.diff(t) <= 0.01 + 1e-9)
    np.testing.assert_allclose(q[0], path[0], atol=0)
    np.testing.assert_allclose(q[-1], path[-1], atol=0)
    assert not qd[0].any() and not qd[-1].any()
    vmax = np.array([2.175] * 4 + [2.61] * 3)
    assert np.all(np.abs(qd) <= vmax * 1.01) and np.all(np.abs(qdd) <= 4.0 * 1.01)
    for row in q[::10]:
        assert walled.in_collision(row) is None
    per_joint = [4.0, 2.0, 4.0, 4.0, 4.0, 4.0, 4.0]
    t2, _, _, qdd2 = walled.time_parameterize(
        path, max_acceleration=per_joint, velocity_scale=0.5, acceleration_scale=0.5
    )
    assert t2[-1] > t[-1]
    assert np.all(np.abs(qdd2) <= np.array(per_joint) * 0.5 * 1.01)


def test_time_parameterize_refuses_bad_input(walled: goalgrasp.Robot) -> None:
    path = np.vstack([START, GOAL])
    for kwargs, says in [
        ({"max_acceleration": 0.0}, "max_acceleration"),
        ({"max_acceleration": -1.0}, "max_acceleration"),
        ({"max_acceleration": float("nan")}, "max_acceleration"),
        ({"max_acceleration": [1.0, 2.0]}, "max_acceleration has 2 values"),
        ({"max_acceleration": 2.0, "velocity_scale": 0.0}, "velocity_scale"),
        ({"max_acceleration": 2.0, "acceleration_scale": 1.5}, "acceleration_scale"),
    ]:
        with pytest.raises(goalgrasp.PlanningError, match=says):
            walled.time_parameterize(path, **kwargs)  # type: ignore[arg-type]
    beyond = path.copy()
    beyond[1, 3] = 0.5  # joint 4's upper limit is -0.0698
    with pytest.raises(goalgrasp.PlanningError, match="waypoint 1: joint `panda_joint4`.*outside its limits"):
        walled.time_parameterize(beyond, max_acceleration=2.0)
    with pytest.raises(goalgrasp.PlanningError, match=r"shape \(K, 7\)"):
        walled.time_parameterize(START[None, :], max_acceleration=2.0)
