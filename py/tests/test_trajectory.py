"""Plan.trajectory(): the timed pick-and-place; and the MCAP's ROS 2 channels read back
by the `mcap-ros2-support` package, as a ROS 2 user would read them."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import goalgrasp
from conftest import REPO


@pytest.fixture(scope="module")
def plan() -> goalgrasp.Plan:
    return goalgrasp.Pipeline(goalgrasp.Scene.demo()).plan(goalgrasp.demo_cloud())


def test_trajectory_is_timed_continuous_and_within_the_limits(plan: goalgrasp.Plan) -> None:
    t, q, qd, qdd = plan.trajectory()
    k = t.shape[0]
    assert q.shape == qd.shape == qdd.shape == (k, 7)
    assert plan.joint_names[0] == "right_panda_joint1" and len(plan.joint_names) == 7
    assert t[0] == 0.0 and t[-1] == pytest.approx(plan.duration)
    dt = np.diff(t)
    assert np.all(dt > 0) and np.all(dt <= 0.01 + 1e-9)
    # from home, through the grasp, to the retreat's end, at rest at both ends
    np.testing.assert_allclose(q[0], plan.reach[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], plan.retreat[-1], atol=1e-12)
    assert not qd[0].any() and not qd[-1].any()
    # the velocities are the positions' derivative (central differences)
    mid = slice(1, -1)
    fd = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    assert np.abs(fd - qd[mid]).max() < 0.05
    # within the URDF's velocity limits (Panda 2.175 rad/s for joints 1-4, 2.61 after)
    # and the default 3 rad/s^2, 1 % tolerance
    vmax = np.array([2.175] * 4 + [2.61] * 3)
    assert np.all(np.abs(qd) <= vmax * 1.01)
    assert np.all(np.abs(qdd) <= 3.0 * 1.01)
    grip = plan.gripper()
    assert grip.shape == (k,)
    assert grip[0] == pytest.approx(plan.opening) and grip[-1] == pytest.approx(plan.opening)
    assert grip.min() == pytest.approx(plan.width)


def test_phases_are_in_order_and_the_straight_moves_straight(plan: goalgrasp.Plan) -> None:
    ph = plan.phases
    assert [p["phase"] for p in ph] == [
        "reach", "approach", "close", "lift", "transport", "lower", "open", "retreat",
    ]
    for a, b in zip(ph, ph[1:]):
        assert b["start_s"] == pytest.approx(a["start_s"] + a["duration_s"])
    for p in ph:
        if p["phase"] in ("approach", "lift", "lower", "retreat"):
            assert p["line_error_m"] is not None and p["line_error_m"] <= 0.002
        else:
            assert p["line_error_m"] is None
        assert p["tcp_path_m"] >= p["tcp_straight_m"] - 1e-9
    # the gripper closes with the arm still
    close = next(p for p in ph if p["phase"] == "close")
    assert close["joint_path_rad"] == 0.0 and close["gripper_m"][1] == pytest.approx(plan.width)
    assert plan.carry_clearance == pytest.approx(0.01)


def test_slower_scales_give_a_longer_motion(tmp_path: pathlib.Path) -> None:
    text = (REPO / "assets" / "scenes" / "demo.toml").read_text()
    slow = text.replace("[options]", "[options]\nvelocity_scale = 0.5\nacceleration_scale = 0.25", 1)
    assert slow != text, "the demo scene has an [options] table"
    base = REPO / "assets" / "scenes"
    fast_plan = goalgrasp.Pipeline(goalgrasp.Scene.from_toml_string(text, base)).plan(goalgrasp.demo_cloud())
    slow_plan = goalgrasp.Pipeline(goalgrasp.Scene.from_toml_string(slow, base)).plan(goalgrasp.demo_cloud())
    assert slow_plan.duration > 1.5 * fast_plan.duration
    _, _, qd, qdd = slow_plan.trajectory()
    assert np.abs(qdd).max() <= 0.75 * 1.01


def test_bad_timing_options_are_scene_errors() -> None:
    text = (REPO / "assets" / "scenes" / "demo.toml").read_text()
    base = REPO / "assets" / "scenes"
    for bad, says in [
        ("velocity_scale = 0.0", "velocity_scale"),
        ("acceleration_scale = 1.5", "acceleration_scale"),
        ("max_acceleration = -1.0", "max_acceleration"),
        ("max_acceleration = [1.0, 2.0]", "max_acceleration has 2 values"),
        ("carry_clearance = -0.01", "carry_clearance"),
    ]:
        with pytest.raises(goalgrasp.SceneError, match=says):
            goalgrasp.Scene.from_toml_string(text.replace("[options]", f"[options]\n{bad}", 1), base)


def _cli() -> str:
    exe = os.environ.get("GOALGRASP_BIN") or shutil.which("goalgrasp")
    if exe is None:
        for profile in ("debug", "release"):
            p = REPO / "target" / profile / "goalgrasp"
            if p.exists():
                exe = str(p)
                break
    if exe is None:
        pytest.fail("no goalgrasp binary: set GOALGRASP_BIN or build crates/app")
    return exe


def test_mcap_ros2_channels_read_back_with_mcap_ros2_support(tmp_path: pathlib.Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = tmp_path / "demo"
    subprocess.run([_cli(), "demo", "--out", str(out)], check=True, capture_output=True)
    counts: dict[str, int] = {}
    traj = None
    states = []
    with open(out / "plan.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(
            topics=["/joint_trajectory", "/joint_states", "/gripper"]
        ):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/joint_trajectory":
                traj = msg
            elif channel.topic == "/joint_states":
                states.append((message.log_time, list(msg.position), list(msg.velocity)))
    assert counts["/joint_trajectory"] == 1
    assert counts["/joint_states"] == counts["/gripper"] == len(states) > 100
    assert traj is not None
    assert list(traj.joint_names) == [f"right_panda_joint{i}" for i in range(1, 8)]
    pts = traj.points
    assert len(pts) == len(states)
    times = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in pts]
    assert times[0] == 0 and all(b > a for a, b in zip(times, times[1:]))
    assert max(b - a for a, b in zip(times, times[1:])) <= 0.01 + 1e-9
    # the joint states are the trajectory's points at 100 Hz, stamped from 0
    for (stamp, pos, vel), p, t in zip(states, pts, times):
        assert abs(stamp * 1e-9 - t) < 1e-6
        np.testing.assert_allclose(pos, p.positions, atol=1e-12)
        np.testing.assert_allclose(vel, p.velocities, atol=1e-12)
        assert len(p.accelerations) == 7
    # at rest at both ends
    assert not any(pts[0].velocities) and not any(pts[-1].velocities)
