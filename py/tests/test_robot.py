"""goalgrasp.Robot on the embedded Panda and a URDF from disk."""

from __future__ import annotations

import pathlib
import threading

import numpy as np
import pytest

import goalgrasp
from conftest import DATA, Q_READY, data_file, rotation, transform


def test_embedded_panda_description(panda: goalgrasp.Robot) -> None:
    assert panda.dof == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert (panda.base, panda.tip) == ("panda_link0", "panda_hand_tcp")
    np.testing.assert_allclose(panda.lower[[0, 3]], [-2.8973, -3.0718], atol=1e-4)
    np.testing.assert_allclose(panda.upper[[1, 5]], [1.7628, 3.7525], atol=1e-4)
    assert "dof=7" in repr(panda)


def test_manipulability_at_q_ready(panda: goalgrasp.Robot) -> None:
    assert panda.manipulability(Q_READY) == pytest.approx(0.080165, abs=5e-6)
    j = panda.jacobian(Q_READY)
    assert j.shape == (6, 7)
    assert np.sqrt(np.linalg.det(j @ j.T)) == pytest.approx(panda.manipulability(Q_READY), rel=1e-9)


def test_fk_at_q_ready(panda: goalgrasp.Robot) -> None:
    t = panda.fk(Q_READY)
    assert t.shape == (4, 4)
    np.testing.assert_allclose(t[3], [0, 0, 0, 1])
    np.testing.assert_allclose(t[:3, :3].T @ t[:3, :3], np.eye(3), atol=1e-12)
    # the ready pose: hand about 0.31 m in front of the base at 0.49 m, pointing down
    np.testing.assert_allclose(t[:3, 3], [0.307, 0.0, 0.487], atol=2e-3)
    assert t[2, 2] == pytest.approx(-1.0, abs=1e-3)


def test_jacobian_matches_finite_differences_of_fk(panda: goalgrasp.Robot) -> None:
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(panda.lower, panda.upper)
        j = panda.jacobian(q)
        t0 = panda.fk(q)
        h = 1e-6
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = h
            t1 = panda.fk(q + dq)
            np.testing.assert_allclose((t1[:3, 3] - t0[:3, 3]) / h, j[:3, k], atol=1e-5)
            dr = (t1[:3, :3] - t0[:3, :3]) / h @ t0[:3, :3].T  # ≈ [ω]×
            np.testing.assert_allclose([dr[2, 1], dr[0, 2], dr[1, 0]], j[3:, k], atol=1e-5)


def test_ik_round_trip(panda: goalgrasp.Robot) -> None:
    target = panda.fk(Q_READY) @ transform(rotation(0.2, -0.1, 0.3), [0.05, -0.05, 0.02])
    q = panda.ik(target)
    assert q is not None and q.shape == (7,)
    np.testing.assert_allclose(panda.fk(q), target, atol=1e-4)
    assert np.all(q >= panda.lower - 1e-9) and np.all(q <= panda.upper + 1e-9)
    # from a given start, and with other seeds
    for seed in range(3):
        q2 = panda.ik(target, q0=Q_READY, seed=seed)
        assert q2 is not None
        np.testing.assert_allclose(panda.fk(q2), target, atol=1e-4)


def test_ik_of_random_reachable_poses(panda: goalgrasp.Robot) -> None:
    rng = np.random.default_rng(7)
    solved = 0
    for _ in range(20):
        target = panda.fk(rng.uniform(panda.lower, panda.upper))
        q = panda.ik(target, seed=1)
        if q is not None:
            solved += 1
            np.testing.assert_allclose(panda.fk(q), target, atol=1e-4)
    assert solved >= 19


def test_ik_unreachable_is_none(panda: goalgrasp.Robot) -> None:
    assert panda.ik(transform(np.eye(3), [3.0, 0.0, 0.5])) is None


def test_ik_solutions_all_reach_the_pose(panda: goalgrasp.Robot) -> None:
    pose = transform(rotation(np.pi, 0.0, 0.3), [0.5, 0.1, 0.3])
    sols = panda.ik_solutions(pose, n=40, seed=3)
    assert sols.ndim == 2 and sols.shape[1] == 7 and 5 <= sols.shape[0] <= 40
    for q in sols:
        np.testing.assert_allclose(panda.fk(q), pose, atol=1e-4)
        assert panda.in_collision(q) is None
        assert np.all(q >= panda.lower - 1e-9) and np.all(q <= panda.upper + 1e-9)
    # distinct, and deterministic for a seed
    assert len({tuple(np.round(q, 4)) for q in sols}) == len(sols)
    np.testing.assert_array_equal(panda.ik_solutions(pose, n=40, seed=3), sols)
    # out of reach: none
    far = panda.ik_solutions(transform(np.eye(3), [3.0, 0, 0]), n=10)
    assert far.shape == (0, 7)


def test_situated_manipulability_is_the_mean_over_the_solutions(panda: goalgrasp.Robot) -> None:
    pose = transform(rotation(np.pi, 0.0, 0.3), [0.5, 0.1, 0.3])
    m_g, count = panda.situated_manipulability(pose, n=40, seed=3)
    sols = panda.ik_solutions(pose, n=40, seed=3)
    assert count == len(sols) > 0
    assert m_g == pytest.approx(np.mean([panda.manipulability(q) for q in sols]), rel=1e-9)
    assert panda.situated_manipulability(transform(np.eye(3), [3.0, 0, 0]), n=10) == (0.0, 0)


def test_box_obstacles_and_collisions() -> None:
    robot = goalgrasp.Robot.embedded()
    assert robot.in_collision(Q_READY) is None
    hand = robot.fk(Q_READY)[:3, 3]
    robot.add_box("block", hand, [0.05, 0.05, 0.05])
    assert robot.obstacle_names == ["block"]
    contact = robot.in_collision(Q_READY)
    assert contact is not None and "block" in contact
    assert robot.remove_obstacle("block") == 1
    assert robot.in_collision(Q_READY) is None
    # IK solutions avoid an obstacle near the elbow's usual place
    pose = transform(rotation(np.pi, 0.0, 0.0), [0.5, 0.0, 0.3])
    free = robot.ik_solutions(pose, n=30)
    robot.add_box("wall", [0.3, 0.25, 0.5], [0.3, 0.02, 0.3])
    blocked = robot.ik_solutions(pose, n=30)
    assert all(robot.in_collision(q) is None for q in blocked)
    assert len(blocked) < len(free)


def test_from_urdf_on_disk_matches_the_embedded_arm(panda: goalgrasp.Robot) -> None:
    root = DATA / "robots" / "example-robot-data"
    urdf = data_file("robots/example-robot-data/robots/panda_description/urdf/panda.urdf")
    srdf = next((root / "robots" / "panda_description" / "srdf").glob("*.srdf"))
    r = goalgrasp.Robot.from_urdf(
        urdf, "panda_link0", "panda_link8", package_roots=[f"example-robot-data={root}"], srdf=srdf
    )
    assert r.dof == 7
    e = goalgrasp.Robot.from_urdf_string(
        (pathlib.Path(__file__).resolve().parents[2] / "assets/robots/panda_arm.urdf").read_text(),
        "panda_link0",
        "panda_link8",
    )
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(r.lower, r.upper)
        np.testing.assert_allclose(r.fk(q), e.fk(q), atol=1e-6)
    # its collision meshes load and the arm is free at q_ready
    assert r.in_collision(Q_READY) is None


def test_bimanual_arms() -> None:
    left = goalgrasp.Robot.embedded("bimanual_left")
    right = goalgrasp.Robot.embedded("bimanual_right")
    assert (left.base, left.tip) == ("torso", "left_panda_hand_tcp")
    assert right.tip == "right_panda_hand_tcp" and right.dof == left.dof == 7
    pl, pr = left.fk(Q_READY)[:3, 3], right.fk(Q_READY)[:3, 3]
    assert np.linalg.norm(pl - pr) > 0.1


def test_threads_share_one_robot(panda: goalgrasp.Robot) -> None:
    pose = transform(rotation(np.pi, 0.0, 0.3), [0.5, 0.1, 0.3])
    expect = panda.ik_solutions(pose, n=20, seed=5)
    out: list[np.ndarray] = []
    errors: list[BaseException] = []

    def work() -> None:
        try:
            out.append(panda.ik_solutions(pose, n=20, seed=5))
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    ts = [threading.Thread(target=work) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors
    assert len(out) == 4
    for o in out:
        np.testing.assert_array_equal(o, expect)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda r: r.fk(np.zeros(6)), "6 values, the chain has 7"),
        (lambda r: r.fk(np.zeros(8)), "8 values"),
        (lambda r: r.fk([0, 0, 0, np.nan, 0, 0, 0]), "not finite"),
        (lambda r: r.fk(np.zeros((7, 1))), r"shape \(n,\), got shape \(7, 1\)"),
        (lambda r: r.jacobian(np.zeros(3)), "3 values"),
        (lambda r: r.manipulability([]), "0 values"),
        (lambda r: r.in_collision(np.zeros(2)), "2 values"),
        (lambda r: r.ik(np.eye(4), q0=np.zeros(3)), "3 values"),
        (lambda r: r.ik(np.diag([1.0, 1.0, 2.0, 1.0])), "orthonormal"),
        (lambda r: r.ik(np.diag([1.0, 1.0, -1.0, 1.0])), "determinant"),
        (lambda r: r.ik(np.eye(3)), r"shape \(4, 4\)"),
        (lambda r: r.ik(np.full((4, 4), np.nan)), "non-finite"),
        (lambda r: r.ik_solutions(np.eye(4)[[0, 1, 2, 2]]), "last row"),
        (lambda r: r.ik_solutions(np.eye(4), n=0), "invalid argument"),
        (lambda r: r.ik_solutions(np.eye(4), n=10**6), "at most 100000"),
        (lambda r: r.situated_manipulability(2 * np.eye(4)), "pose"),
        (lambda r: r.add_box("b", [0, 0], [1, 1, 1]), r"shape \(3,\)"),
        (lambda r: r.add_box("b", [0, 0, 0], [1, 0, 1]), "half_extents"),
    ],
)
def test_bad_input_raises_kinematics_error(panda: goalgrasp.Robot, call, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(goalgrasp.KinematicsError, match=match):
        call(panda)


def test_bad_urdf(tmp_path: pathlib.Path) -> None:
    with pytest.raises(goalgrasp.KinematicsError, match="malformed URDF"):
        goalgrasp.Robot.from_urdf_string("<robot name='x'><link name='a'>", "a", "b")
    with pytest.raises(goalgrasp.KinematicsError, match="malformed URDF"):
        goalgrasp.Robot.from_urdf_string("not xml at all", "a", "b")
    urdf = (pathlib.Path(__file__).resolve().parents[2] / "assets/robots/panda_arm.urdf").read_text()
    with pytest.raises(goalgrasp.KinematicsError, match="unknown link `nope`"):
        goalgrasp.Robot.from_urdf_string(urdf, "panda_link0", "nope")
    with pytest.raises(goalgrasp.KinematicsError, match="not a descendant"):
        goalgrasp.Robot.from_urdf_string(urdf, "panda_link8", "panda_link0")
    with pytest.raises(goalgrasp.KinematicsError, match="cannot read .*missing.urdf"):
        goalgrasp.Robot.from_urdf(tmp_path / "missing.urdf", "a", "b")
    (tmp_path / "r.urdf").write_text(urdf)
    with pytest.raises(goalgrasp.KinematicsError, match="cannot read .*missing.srdf"):
        goalgrasp.Robot.from_urdf(tmp_path / "r.urdf", "panda_link0", "panda_link8", srdf=tmp_path / "missing.srdf")
    with pytest.raises(goalgrasp.KinematicsError, match="unknown embedded robot"):
        goalgrasp.Robot.embedded("ur5")


def test_ur5_from_disk_six_joints() -> None:
    root = DATA / "robots" / "example-robot-data"
    ur = goalgrasp.Robot.from_urdf(
        data_file("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"),
        "base_link",
        "tool0",
        package_roots=[f"example-robot-data={root}"],
        srdf=data_file("robots/example-robot-data/robots/ur_description/srdf/ur5.srdf"),
    )
    assert ur.dof == 6
    assert ur.joint_names[0] == "shoulder_pan_joint"
    q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    j = ur.jacobian(q)
    assert j.shape == (6, 6)
    assert ur.manipulability(q) == pytest.approx(abs(np.linalg.det(j)), rel=1e-9)
    target = ur.fk(q)
    sol = ur.ik(target, seed=2)
    assert sol is not None
    np.testing.assert_allclose(ur.fk(sol), target, atol=1e-4)
    # a 6-DOF arm has finitely many IK branches: distinct solutions, all reaching the pose
    sols = ur.ik_solutions(target, n=16)
    assert 1 <= len(sols) <= 16
    for s in sols:
        np.testing.assert_allclose(ur.fk(s), target, atol=1e-4)
    with pytest.raises(goalgrasp.KinematicsError, match="7 values, the chain has 6"):
        ur.fk(np.zeros(7))
