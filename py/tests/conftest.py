"""Shared fixtures. Tests run on the installed wheel (scripts/test_python.sh)."""

from __future__ import annotations

import os
import pathlib
import shutil

import numpy as np
import pytest

import goalgrasp

# py/tests/conftest.py → the repository root; the shared test data lives beside it.
REPO = pathlib.Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"

Q_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def data_file(rel: str) -> pathlib.Path:
    p = DATA / rel
    if not p.exists():
        pytest.fail(f"test data {p} is missing (expected next to the repository)")
    return p


@pytest.fixture(scope="session")
def panda() -> goalgrasp.Robot:
    return goalgrasp.Robot.embedded("panda")


def rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    """R = Rz(rz) Ry(ry) Rx(rx)."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rx_ = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry_ = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz_ = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    r: np.ndarray = rz_ @ ry_ @ rx_
    return r


def transform(r: np.ndarray, t: np.ndarray | list[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = t
    return m


@pytest.fixture(scope="session")
def demo_grasps() -> tuple[goalgrasp.Scene, goalgrasp.Grasps]:
    """The demo scene file and its recording through :meth:`Pipeline.grasps`
    (read from disk, as the CLI reads them)."""
    scene = goalgrasp.Scene.from_toml(REPO / "assets" / "scenes" / "demo.toml")
    cloud = goalgrasp.read_cloud(REPO / "assets" / "scenes" / "demo.mcap")
    return scene, goalgrasp.Pipeline(scene).grasps(cloud)


def goalgrasp_cli() -> str:
    """The `goalgrasp` binary: $GOALGRASP_BIN, else on PATH, else the workspace's build."""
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
