"""The demo's recording as Foxglove reads it, read back with the `mcap` package: the
robot (its URDF on /robot_description, its links posed on /tf_static and /tf), every
grasp candidate coloured by m_g or by its rejection reason, and the layout beside it."""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import subprocess
import xml.etree.ElementTree as ET
from typing import Any

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
MOVABLE = {"revolute", "continuous", "prismatic"}


def _cli() -> str:
    exe = os.environ.get("GOALGRASP_BIN") or shutil.which("goalgrasp")
    if exe is None:
        for p in (REPO / "target" / "debug" / "goalgrasp", REPO / "target" / "release" / "goalgrasp"):
            if p.exists():
                return str(p)
        pytest.fail("no goalgrasp binary: set GOALGRASP_BIN or build crates/app")
    return exe


Message = tuple[str, int, Any]


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[pathlib.Path, list[Message]]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = tmp_path_factory.mktemp("recording") / "demo"
    subprocess.run([_cli(), "demo", "--out", str(out)], check=True, capture_output=True)
    messages: list[Message] = []
    with open(out / "plan.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(
            topics=["/robot_description", "/gripper", "/joint_states"]
        ):
            messages.append((channel.topic, message.log_time, decoded))
    with open(out / "plan.mcap", "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding == "json":
                messages.append((channel.topic, message.log_time, json.loads(message.data)))
    return out, messages


def _topic(messages: list[Message], topic: str) -> list[tuple[int, Any]]:
    return [(t, m) for name, t, m in messages if name == topic]


def _start(messages: list[Message]) -> int:
    """The recording's start: after 0, where Foxglove's URDF layer puts the URDF's own
    zero-position transforms (so the first frame shows the robot at home)."""
    t0 = min(t for _, t, _ in messages)
    assert t0 > 0
    return t0


def _urdf(messages: list[Message]) -> ET.Element:
    desc = _topic(messages, "/robot_description")
    assert len(desc) == 1 and desc[0][0] == _start(messages), "one latched message at the start"
    return ET.fromstring(desc[0][1].data)


def _quat_mul(a: list[float], b: list[float]) -> list[float]:
    (ax, ay, az, aw), (bx, by, bz, bw) = a, b
    return [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]


def _rotate(q: list[float], v: list[float]) -> list[float]:
    x, y, z, w = q
    p = _quat_mul(_quat_mul(q, [v[0], v[1], v[2], 0.0]), [-x, -y, -z, w])
    return p[:3]


def _world_position(link: str, frames: dict[str, dict[str, Any]]) -> list[float]:
    """The link's origin in the world, composing the transforms up to `world`."""
    pos, rot = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
    at = link
    while at != "world":
        tf = frames[at]
        t, r = tf["translation"], tf["rotation"]
        q = [r["x"], r["y"], r["z"], r["w"]]
        pos = [a + b for a, b in zip(_rotate(q, pos), [t["x"], t["y"], t["z"]])]
        rot = _quat_mul(q, rot)
        at = tf["parent_frame_id"]
    return pos


def test_the_urdf_names_the_links_the_transforms_pose(demo: tuple[pathlib.Path, list[Message]]) -> None:
    _, messages = demo
    robot = _urdf(messages)
    assert robot.tag == "robot"
    links = {l.get("name") for l in robot.findall("link")}
    joints = {j.get("name"): j for j in robot.findall("joint")}
    parent = {j.find("child").get("link"): j.find("parent").get("link") for j in joints.values()}  # type: ignore[union-attr]
    movable = {j.find("child").get("link") for j in joints.values() if j.get("type") in MOVABLE}  # type: ignore[union-attr]
    (root,) = links - set(parent)
    assert len(links) == 27 and len(movable) == 18, "two 7-joint arms, two fingers each"
    static = _topic(messages, "/tf_static")
    assert len(static) == 1 and static[0][0] == _start(messages)
    tf = _topic(messages, "/tf")
    posed = {t["child_frame_id"] for t in static[0][1]["transforms"]}
    for _, m in tf:
        moving = {t["child_frame_id"] for t in m["transforms"]}
        # every movable joint, both arms (the parked one too) and the fingers, every time
        assert moving == movable
        posed |= moving
    assert posed == links, "every link is posed, nothing else"
    # each transform has the URDF's parent, so Foxglove's URDF layer keeps its tree
    for _, m in static + tf:
        for t in m["transforms"]:
            want = "world" if t["child_frame_id"] == root else parent[t["child_frame_id"]]
            assert t["parent_frame_id"] == want, t


def test_transforms_follow_the_motion_at_30_hz_or_more(demo: tuple[pathlib.Path, list[Message]]) -> None:
    _, messages = demo
    tf = _topic(messages, "/tf")
    states = _topic(messages, "/joint_states")
    stamps = [t for t, _ in tf]
    assert stamps == sorted(stamps) and stamps[0] == _start(messages)
    assert stamps[-1] == states[-1][0], "transforms to the end of the motion"
    gaps = [(b - a) * 1e-9 for a, b in zip(stamps, stamps[1:])]
    assert max(gaps) <= 1 / 30, f"largest gap {max(gaps)} s"
    duration = (stamps[-1] - stamps[0]) * 1e-9
    assert len(stamps) / duration >= 30
    for _, m in tf:
        for t in m["transforms"]:
            assert t["timestamp"]["sec"] * 10**9 + t["timestamp"]["nsec"] in stamps


def test_the_fingers_follow_the_gripper_and_the_tool_the_planned_path(
    demo: tuple[pathlib.Path, list[Message]],
) -> None:
    _, messages = demo
    robot = _urdf(messages)
    fingers = [
        j for j in robot.findall("joint") if j.get("type") == "prismatic" and j.get("name", "").startswith("right_")
    ]
    assert len(fingers) == 2
    openings = dict(_topic(messages, "/gripper"))
    static = {t["child_frame_id"]: t for t in _topic(messages, "/tf_static")[0][1]["transforms"]}
    tf = _topic(messages, "/tf")
    seen = set()
    for stamp, m in tf:
        frames = {t["child_frame_id"]: t for t in m["transforms"]}
        opening = openings[stamp].position[0]
        for j in fingers:
            child = j.find("child").get("link")  # type: ignore[union-attr]
            origin = [float(v) for v in j.find("origin").get("xyz").split()]  # type: ignore[union-attr]
            axis = [float(v) for v in j.find("axis").get("xyz").split()]  # type: ignore[union-attr]
            t = frames[child]["translation"]
            moved = [t["x"] - origin[0], t["y"] - origin[1], t["z"] - origin[2]]
            along = sum(a * b for a, b in zip(moved, axis))
            assert math.isclose(along, 0.5 * opening, abs_tol=1e-9), (child, along, opening)
            seen.add(round(along, 4))
    assert len(seen) > 2, "the fingers open and close"
    # the tool frame, composed from the frames, runs through the planned path's ends
    scene = _topic(messages, "/scene")[0][1]
    (plan,) = [e for e in scene["entities"] if e["id"] == "plan"]
    path = plan["lines"][0]["points"]
    for (_, m), p in [(tf[0], path[0]), (tf[-1], path[-1])]:
        frames = {**static, **{t["child_frame_id"]: t for t in m["transforms"]}}
        at = _world_position("right_panda_hand_tcp", frames)
        assert math.dist(at, [p["x"], p["y"], p["z"]]) < 1e-6, (at, p)


def _colours(entity: dict[str, Any]) -> set[tuple[float, ...]]:
    return {tuple(round(a["color"][k], 6) for k in "rgba") for a in entity["arrows"]}


def test_candidates_are_coloured_by_m_g_and_by_rejection_reason(
    demo: tuple[pathlib.Path, list[Message]],
) -> None:
    _, messages = demo
    for arm in ("left", "right"):
        kept = _topic(messages, f"/candidates/{arm}/kept")
        assert len(kept) == 1
        ents = {e["id"]: e for e in kept[0][1]["entities"]}
        meta = {m["key"]: m["value"] for m in ents["kept"]["metadata"]}
        n = int(meta["kept"])
        assert n == len(ents["kept"]["arrows"]) > 1
        assert float(meta["m_g_goal_min"]) < float(meta["m_g_goal_max"])
        assert len(_colours(ents["kept"])) > n // 2, "colours vary with m_g"
        rejected = _topic(messages, f"/candidates/{arm}/rejected")
        assert len(rejected) == 1
        ents = {e["id"]: e for e in rejected[0][1]["entities"]}
        reasons = {k: e for k, e in ents.items() if k.startswith("rejected/")}
        assert len(reasons) >= 2
        legend = " ".join(t["text"] for t in ents["legend"]["texts"])
        palette = set()
        for key, e in reasons.items():
            meta = {m["key"]: m["value"] for m in e["metadata"]}
            assert key == f"rejected/{meta['reason']}"
            assert int(meta["candidates"]) == len(e["arrows"]) > 0
            assert f"{meta['reason']}: {meta['candidates']}" in legend
            (colour,) = _colours(e)
            palette.add(colour)
        assert len(palette) == len(reasons), "one colour per reason"


def test_the_layout_beside_the_recording_names_its_topics(demo: tuple[pathlib.Path, list[Message]]) -> None:
    from mcap.reader import make_reader

    out, messages = demo
    layout = json.loads((out / "plan.foxglove-layout.json").read_text())
    with open(out / "plan.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    topics = {c.topic for c in summary.channels.values()}
    (three_d,) = [v for k, v in layout["configById"].items() if k.startswith("3D!")]
    assert three_d["followTf"] == "world"
    shown = {t for t, s in three_d["topics"].items() if s["visible"]}
    assert set(three_d["topics"]) <= topics
    for t in ["/robot_description", "/scene", "/objects", "/cloud", "/candidates/right/kept", "/candidates/right/rejected"]:
        assert t in shown, t
    assert "/candidates/left/kept" in set(three_d["topics"]) - shown, "the other arm's, hidden"
    plotted = [p["value"] for k, v in layout["configById"].items() if k.startswith("Plot!") for p in v["paths"]]
    assert "/joint_states.position[0]" in plotted
    for p in plotted:
        assert p.split(".")[0] in topics, p
    names = list(_topic(messages, "/joint_states")[0][1].name)
    labels = [p["label"] for p in layout["configById"]["Plot!joints"]["paths"]]
    assert labels == names
    # every panel the layout tree names is configured
    def panels(node: Any) -> list[str]:
        return [node] if isinstance(node, str) else panels(node["first"]) + panels(node["second"])

    assert set(panels(layout["layout"])) == set(layout["configById"])
