"""goalgrasp.Superquadric: construction, implicit function, samples, mesh, volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

import goalgrasp
from conftest import rotation, transform

POSE = transform(rotation(0.3, -0.7, 1.1), [0.1, -0.2, 0.3])


def test_properties_round_trip() -> None:
    sq = goalgrasp.Superquadric([0.05, 0.03, 0.08], [0.5, 1.2], POSE)
    np.testing.assert_array_equal(sq.scale, [0.05, 0.03, 0.08])
    np.testing.assert_array_equal(sq.epsilon, [0.5, 1.2])
    np.testing.assert_allclose(sq.pose, POSE, atol=1e-12)
    assert sq.scale.dtype == np.float64 and sq.pose.shape == (4, 4)
    assert "Superquadric(scale=[0.0500, 0.0300, 0.0800]" in repr(sq)
    np.testing.assert_array_equal(goalgrasp.Superquadric([1, 1, 1], [1, 1]).pose, np.eye(4))


def test_sphere_volume_and_distances() -> None:
    sq = goalgrasp.Superquadric([0.1, 0.1, 0.1], [1.0, 1.0])
    assert sq.volume == pytest.approx(4.0 / 3.0 * math.pi * 0.001, rel=1e-9)
    pts = np.array([[0.3, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, -0.1]])
    np.testing.assert_allclose(sq.radial_distance(pts), [0.2, -0.05, 0.0], atol=1e-12)
    np.testing.assert_allclose(sq.inside_outside(pts), [9.0, 0.25, 1.0], atol=1e-12)


def test_box_like_volume_approaches_the_box() -> None:
    sq = goalgrasp.Superquadric([0.1, 0.2, 0.3], [0.1, 0.1])
    box = 8 * 0.1 * 0.2 * 0.3
    assert 0.95 * box < sq.volume < box


@pytest.mark.parametrize("eps", [(0.1, 0.1), (0.5, 1.2), (1.0, 1.0), (1.9, 0.3)])
def test_samples_lie_on_the_surface_with_outward_unit_normals(eps: tuple[float, float]) -> None:
    sq = goalgrasp.Superquadric([0.05, 0.03, 0.08], eps, POSE)
    pts, nrm = sq.sample(0.004)
    assert pts.shape == nrm.shape and pts.shape[1] == 3 and pts.shape[0] > 300
    np.testing.assert_allclose(sq.inside_outside(pts), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-9)
    # outward: stepping along the normal leaves the shape, stepping back enters it
    assert np.all(sq.inside_outside(pts + 1e-3 * nrm) > 1.0)
    assert np.all(sq.inside_outside(pts - 1e-3 * nrm) < 1.0)
    # equal-distance sampling: nearest-neighbour gaps close to the spacing
    d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    assert np.median(d.min(axis=1)) == pytest.approx(0.004, rel=0.35)


def test_mesh_is_closed_and_its_volume_converges() -> None:
    sq = goalgrasp.Superquadric([0.05, 0.03, 0.08], [0.6, 0.8], POSE)
    v, t = sq.mesh(48)
    assert v.dtype == np.float64 and t.dtype == np.int64
    assert t.min() == 0 and t.max() == len(v) - 1
    np.testing.assert_allclose(sq.inside_outside(v), 1.0, atol=1e-9)
    # closed: every edge shared by exactly two triangles, in opposite directions
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    fwd = {tuple(e) for e in edges}
    assert len(fwd) == len(edges)
    assert all((b, a) in fwd for a, b in fwd)
    # signed volume by the divergence theorem (positive: outward orientation)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    assert vol == pytest.approx(sq.volume, rel=0.01)
    assert sq.mesh(1)[1].shape[0] == 2 * 6 * 2  # resolution clamped to 3


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([0.0, 1, 1], [1, 1]), "semi-axes"),
        (([1, np.nan, 1], [1, 1]), "not finite"),
        (([1, 1, 1], [0.05, 1]), "exponents"),
        (([1, 1, 1], [1, 2.5]), "exponents"),
        (([1, 1], [1, 1]), r"shape \(3,\)"),
        (([1, 1, 1], [1, 1, 1]), r"shape \(2,\)"),
        (([1, 1, 1], [1, 1], np.eye(3)), r"shape \(4, 4\)"),
        (([1, 1, 1], [1, 1], np.diag([1.0, 2.0, 1.0, 1.0])), "orthonormal"),
        (([1, 1, 1], [1, 1], np.diag([1.0, 1.0, -1.0, 1.0])), "determinant"),
        (([1, 1, 1], ["a", "b"]), "float64"),
    ],
)
def test_bad_parameters_raise_fit_error(args: tuple[object, ...], match: str) -> None:
    with pytest.raises(goalgrasp.FitError, match=match):
        goalgrasp.Superquadric(*args)  # type: ignore[arg-type]


def test_bad_query_points_raise_fit_error() -> None:
    sq = goalgrasp.Superquadric([0.1, 0.1, 0.1], [1.0, 1.0])
    with pytest.raises(goalgrasp.FitError, match=r"shape \(N, 3\), got shape \(4, 2\)"):
        sq.inside_outside(np.zeros((4, 2)))
    with pytest.raises(goalgrasp.FitError, match=r"got shape \(3,\)"):
        sq.radial_distance(np.zeros(3))
    with pytest.raises(goalgrasp.FitError, match="row 1 is not finite"):
        sq.inside_outside(np.array([[0, 0, 0], [0, np.nan, 0]]))
    with pytest.raises(goalgrasp.FitError, match="spacing"):
        sq.sample(0.0)
    with pytest.raises(goalgrasp.FitError, match="resolution"):
        sq.mesh(1025)
    with pytest.raises(goalgrasp.FitError, match="too small"):
        goalgrasp.Superquadric([1, 1, 1], [1, 1]).sample(1e-6)
    # an empty query is not an error: it has an empty answer
    assert sq.inside_outside(np.zeros((0, 3))).shape == (0,)


def test_array_likes_are_accepted() -> None:
    sq = goalgrasp.Superquadric((0.1, 0.1, 0.1), np.array([1, 1], dtype=np.int32))
    f32 = np.array([[0.2, 0.0, 0.0]], dtype=np.float32)
    np.testing.assert_allclose(sq.inside_outside(f32), [4.0], rtol=1e-6)
    np.testing.assert_allclose(sq.inside_outside([[0.2, 0, 0]]), [4.0])
    # a non-contiguous view
    big = np.zeros((5, 6))
    big[:, 0] = 0.2
    np.testing.assert_allclose(sq.inside_outside(big[::2, ::2]), [4.0] * 3)
