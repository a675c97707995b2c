"""goalgrasp.fit_superquadric on points sampled from known shapes and on a real Kinect scan."""

from __future__ import annotations

import numpy as np
import pytest

import goalgrasp
from conftest import data_file, rotation, transform


def test_recovers_a_known_superquadric_from_its_surface() -> None:
    true = goalgrasp.Superquadric(
        [0.03, 0.05, 0.08], [0.4, 1.0], transform(rotation(0.2, -0.4, 0.9), [0.1, 0.05, 0.6])
    )
    pts, _ = true.sample(0.003)
    fit = goalgrasp.fit_superquadric(pts, table=False, mirror=False)
    sq = fit.superquadric
    assert fit.table is None and not fit.mirrored
    # the shape: within 2 mm everywhere, same volume
    assert np.abs(sq.radial_distance(pts)).max() < 2e-3
    assert fit.residual < 1e-3 and fit.inlier_share > 0.99
    assert sq.volume == pytest.approx(true.volume, rel=0.03)
    # the parameters (a and b may swap with a quarter turn about z)
    s = sq.scale
    np.testing.assert_allclose(sorted(s[:2]), [0.03, 0.05], atol=2e-3)
    assert s[2] == pytest.approx(0.08, abs=2e-3)
    np.testing.assert_allclose(sq.epsilon, [0.4, 1.0], atol=0.1)
    np.testing.assert_allclose(sq.pose[:3, 3], [0.1, 0.05, 0.6], atol=2e-3)
    z_true, z_fit = true.pose[:3, 2], sq.pose[:3, 2]
    assert abs(z_true @ z_fit) > 0.999
    assert fit.points_used > 0 and fit.time_ms > 0


def test_fit_is_deterministic() -> None:
    true = goalgrasp.Superquadric([0.04, 0.04, 0.1], [0.2, 1.0], transform(np.eye(3), [0, 0, 0.7]))
    pts, _ = true.sample(0.004)
    a = goalgrasp.fit_superquadric(pts, table=False, mirror=False).superquadric
    b = goalgrasp.fit_superquadric(pts, table=False, mirror=False).superquadric
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.scale, b.scale)


def test_nan_points_are_dropped_and_counted() -> None:
    true = goalgrasp.Superquadric([0.04, 0.04, 0.1], [0.2, 1.0], transform(np.eye(3), [0, 0, 0.7]))
    pts, _ = true.sample(0.004)
    with_nan = np.vstack([pts, np.full((7, 3), np.nan), [[np.inf, 0, 0]]])
    fit = goalgrasp.fit_superquadric(with_nan, table=False, mirror=False)
    assert fit.dropped_nonfinite == 8
    assert np.abs(fit.superquadric.radial_distance(pts)).max() < 2e-3


def _milk() -> tuple[np.ndarray, goalgrasp.Fit]:
    cloud = goalgrasp.read_cloud(data_file("clouds/pcd/milk_color.pcd"))
    return cloud, goalgrasp.fit_superquadric(cloud, table=False, mirror=False)


def test_real_kinect_milk_carton() -> None:
    cloud, fit = _milk()
    sq = fit.superquadric
    obj = fit.object_points
    assert 3000 < len(obj) < len(cloud) and fit.table is None
    # a carton: box-like in both profiles
    assert sq.epsilon.max() < 0.5, sq
    # its observed points are on the surface (real Kinect noise: mm)
    d = np.abs(sq.radial_distance(obj))
    assert np.median(d) < 2e-3 and fit.inlier_share > 0.8, (np.median(d), fit)
    # the view spans 25 cm along the carton: the longest axis matches it within 1 cm
    # (issue 3: sizes within 1 cm of the visible extents)
    centred = obj - obj.mean(0)
    span = np.ptp(centred @ np.linalg.svd(centred, full_matrices=False)[2][0])
    assert 0.24 < span < 0.27
    assert abs(sq.scale.max() - span / 2) < 0.01, sq


@pytest.mark.xfail(
    strict=True,
    reason="sq-fit: milk_color's gable top (the last ~3.5 cm of the carton) is no box: "
    "every fit leaves it outside (6-7% of the view, up to 2.4 cm) and lets the box run "
    "~3 cm past the other end of the observed points instead",
)
def test_real_kinect_milk_carton_holds_the_whole_view() -> None:
    _, fit = _milk()
    sq = fit.superquadric
    local = (fit.object_points - sq.pose[:3, 3]) @ sq.pose[:3, :3]
    lo, hi = np.percentile(local, [1, 99], axis=0)
    assert np.all(hi < sq.scale + 5e-3) and np.all(lo > -sq.scale - 5e-3), (lo, hi, sq.scale)


def test_real_cloud_with_table() -> None:
    cloud = goalgrasp.read_cloud(data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd"))
    # the table within 1.5 m of the camera, not the floor behind it
    fit = goalgrasp.fit_superquadric(cloud, max_range=1.5)
    assert fit.object_id == 0 and fit.objects_found == 1
    # nothing refused (the gate would have raised), and the mug is whole in view
    assert "cut_by_image_border" not in [m for m, _ in fit.warnings]
    assert fit.table is not None
    normal, offset = fit.table
    assert normal.shape == (3,) and np.linalg.norm(normal) == pytest.approx(1.0)
    # the normal points toward the camera (at the origin): the origin is above the table
    assert -offset > 0.5
    assert fit.dropped_nonfinite > 10_000
    obj = fit.object_points
    assert obj.shape[1] == 3 and len(obj) > 100
    assert np.all(obj @ normal - offset > 0)
    assert len(fit.fitted_points) >= len(obj)
    # the superquadric rests on the table: its lowest point is on the plane
    pts, _ = fit.superquadric.sample(0.003)
    assert abs((pts @ normal - offset).min()) < 3e-3


def test_a_fit_that_is_not_one_object_is_refused_unless_allowed() -> None:
    cloud = goalgrasp.read_cloud(data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd"))
    # without a range the floor 2 m away is the largest plane, and what stands
    # on it is fitted as one shape: the gate refuses it, naming the measure
    with pytest.raises(goalgrasp.FitError, match="not one whole object: residual"):
        goalgrasp.fit_superquadric(cloud)
    fit = goalgrasp.fit_superquadric(cloud, allow_partial=True)
    assert "residual" in [m for m, _ in fit.warnings]
    assert fit.residual > 0.02


def test_the_object_is_chosen_by_id_or_near_a_point() -> None:
    cloud = goalgrasp.read_cloud(data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd"))
    mug = goalgrasp.fit_superquadric(cloud, max_range=1.5)
    centre = mug.object_points.mean(axis=0)
    near = goalgrasp.fit_superquadric(cloud, max_range=1.5, near=centre + [0.01, 0.0, 0.0])
    assert near.object_id == 0
    assert near.near_distance is not None and near.near_distance < 0.02
    with pytest.raises(goalgrasp.FitError, match="there is no object 4"):
        goalgrasp.fit_superquadric(cloud, max_range=1.5, object=4)
    with pytest.raises(goalgrasp.FitError, match="no object near"):
        goalgrasp.fit_superquadric(cloud, max_range=1.5, near=centre + [0.5, 0.0, 0.0])
    with pytest.raises(goalgrasp.FitError, match="not both"):
        goalgrasp.fit_superquadric(cloud, object=0, near=centre)


@pytest.mark.parametrize(
    ("points", "match"),
    [
        (np.full((50, 3), np.nan), "non-finite"),
        (np.zeros((0, 3)), "empty"),
        (np.zeros((10, 2)), r"shape \(N, 3\), got shape \(10, 2\)"),
        (np.zeros(30), r"shape \(N, 3\), got shape \(30,\)"),
        (np.zeros((2, 5, 3)), r"got shape \(2, 5, 3\)"),
        ([[1, 2], [3]], "float64"),
    ],
)
def test_bad_clouds_raise_fit_error(points: object, match: str) -> None:
    with pytest.raises(goalgrasp.FitError, match=match):
        goalgrasp.fit_superquadric(points, table=False, mirror=False)  # type: ignore[arg-type]


def test_degenerate_cloud_raises_fit_error() -> None:
    rng = np.random.default_rng(0)
    plane = np.column_stack([rng.uniform(-0.05, 0.05, (500, 2)), np.full(500, 0.6)])
    with pytest.raises(goalgrasp.FitError):
        goalgrasp.fit_superquadric(plane, table=False, mirror=False)


def test_table_only_clouds_raise_fit_error() -> None:
    # a 0.6 m square of table with 2 mm sensor noise and nothing on it
    rng = np.random.default_rng(1)
    table = np.column_stack([rng.uniform(-0.3, 0.3, (5000, 2)), 0.7 + rng.uniform(-0.002, 0.002, 5000)])
    only = r"the cloud holds only a plane \(the table\): no object stands on it"
    with pytest.raises(goalgrasp.FitError, match=only):
        goalgrasp.fit_superquadric(table)
    with pytest.raises(goalgrasp.FitError, match=only):
        goalgrasp.fit_superquadric(table, camera=[1.5, 0.2, 0.9])
    with pytest.raises(goalgrasp.FitError, match="the object cluster is flat"):
        goalgrasp.fit_superquadric(table, table=False, mirror=False)
    # the real table of PCL's mug scene, cropped to 1.5 m, the mug cut away
    # (uncropped, the floor 2 m away is the biggest plane)
    cloud = goalgrasp.read_cloud(data_file("clouds/pcd/table_scene_mug_stereo_textured.pcd"))
    finite = cloud[np.isfinite(cloud).all(axis=1)]
    cropped = finite[np.linalg.norm(finite, axis=1) <= 1.5]
    fit = goalgrasp.fit_superquadric(cropped)
    assert fit.table is not None
    normal, offset = fit.table
    near = cropped[cropped @ normal - offset < 0.008]
    assert 50_000 < len(near) < len(cropped)
    with pytest.raises(goalgrasp.FitError, match=only):
        goalgrasp.fit_superquadric(near)


def test_bad_camera_raises_fit_error() -> None:
    with pytest.raises(goalgrasp.FitError, match="camera"):
        goalgrasp.fit_superquadric(np.zeros((10, 3)), camera=[0, 0])
    with pytest.raises(goalgrasp.FitError, match="not finite"):
        goalgrasp.fit_superquadric(np.zeros((10, 3)), camera=[0, np.inf, 0])
