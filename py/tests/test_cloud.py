"""goalgrasp.read_cloud / read_cloud_info on real files and on bad ones."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import goalgrasp
from conftest import data_file


def test_milk_pcd() -> None:
    path = data_file("clouds/pcd/milk_color.pcd")
    pts = goalgrasp.read_cloud(path)
    assert pts.shape == (13704, 3) and pts.dtype == np.float64
    info = goalgrasp.read_cloud_info(str(path))
    assert info["points"] == 13704 and info["width"] == 13704 and info["height"] == 1
    assert info["finite"] == int(np.isfinite(pts).all(axis=1).sum())
    assert "pcd" in info["source"].lower()
    vp = info["viewpoint"]
    assert vp is not None
    np.testing.assert_allclose(vp, np.eye(4))
    # a Kinect view of an object about a metre away, in the optical frame (z forward)
    fin = pts[np.isfinite(pts).all(axis=1)]
    assert 0.3 < np.median(fin[:, 2]) < 2.0


@pytest.mark.parametrize(
    ("rel", "topic"),
    [
        ("clouds/mcap/milk_pointcloud2.mcap", None),
        ("clouds/mcap/milk_pointcloud2.mcap", "/camera/points"),
        ("clouds/mcap/milk_foxglove.mcap", "/cloud"),
    ],
)
def test_mcap_holds_the_same_cloud(rel: str, topic: str | None) -> None:
    pcd = goalgrasp.read_cloud(data_file("clouds/pcd/milk_color.pcd"))
    m = goalgrasp.read_cloud(data_file(rel), topic=topic)
    assert m.shape == pcd.shape
    np.testing.assert_allclose(m, pcd, atol=1e-6, equal_nan=True)
    info = goalgrasp.read_cloud_info(data_file(rel), topic=topic)
    assert "mcap" in info["source"]


def test_organized_cloud_keeps_nans() -> None:
    path = data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd")
    pts = goalgrasp.read_cloud(path)
    info = goalgrasp.read_cloud_info(path)
    assert (info["width"], info["height"]) == (640, 480)
    assert pts.shape == (640 * 480, 3)
    nan_rows = int((~np.isfinite(pts).all(axis=1)).sum())
    assert nan_rows > 1000 and info["finite"] == len(pts) - nan_rows


def test_npy_round_trip(tmp_path: pathlib.Path) -> None:
    pts = np.array([[0.1, 0.2, 0.3], [1.0, np.nan, 2.0], [-4.0, 5.0, 6.5]])
    np.save(tmp_path / "c.npy", pts)
    np.testing.assert_array_equal(goalgrasp.read_cloud(tmp_path / "c.npy"), pts)
    # the format is found from the bytes when the extension says nothing
    (tmp_path / "c.bin").write_bytes((tmp_path / "c.npy").read_bytes())
    np.testing.assert_array_equal(goalgrasp.read_cloud(tmp_path / "c.bin"), pts)


def test_missing_file(tmp_path: pathlib.Path) -> None:
    with pytest.raises(goalgrasp.CloudError, match="cannot access .*nope.pcd"):
        goalgrasp.read_cloud(tmp_path / "nope.pcd")
    with pytest.raises(goalgrasp.CloudError):
        goalgrasp.read_cloud_info(tmp_path / "nope.pcd")


def test_malformed_and_unknown_files(tmp_path: pathlib.Path) -> None:
    real = data_file("clouds/pcd/milk_color.pcd").read_bytes()
    (tmp_path / "cut.pcd").write_bytes(real[: len(real) // 2])
    with pytest.raises(goalgrasp.CloudError, match="PCD"):
        goalgrasp.read_cloud(tmp_path / "cut.pcd")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(goalgrasp.CloudError, match="unknown point-cloud format"):
        goalgrasp.read_cloud(tmp_path / "x.txt")
    with pytest.raises(goalgrasp.CloudError, match="not found"):
        goalgrasp.read_cloud(data_file("clouds/mcap/milk_foxglove.mcap"), topic="/nope")
