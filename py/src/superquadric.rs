//! `goalgrasp.Superquadric`: the shape, its implicit function, samples and mesh.

use nalgebra::{Isometry3, Point3, Vector3};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use goalgrasp::sq_fit;

use crate::arrays::{self, NonFinite};
use crate::errors::{guard, Kind, OrRaise};

/// Most samples [`Superquadric::sample`] may make (bounds memory).
const MAX_SAMPLES: f64 = 2e7;
/// Largest mesh resolution (2·1024² triangles).
const MAX_RESOLUTION: usize = 1024;

/// Two arrays: points and normals, or vertices and triangles.
type ArrayPair<'py, T> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<T>>);

/// A superquadric (superellipsoid) in a rigid pose.
///
/// In its object frame the surface is
/// ``((|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1)) = 1``;
/// ``pose`` (4x4) maps object-frame coordinates to the world frame.
#[pyclass(module = "goalgrasp", frozen)]
#[derive(Clone)]
pub struct Superquadric {
    pub(crate) inner: sq_fit::Superquadric,
}

impl Superquadric {
    fn query(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        f: fn(&sq_fit::Superquadric, &Point3<f64>) -> f64,
    ) -> PyResult<Py<PyArray1<f64>>> {
        let pts = arrays::points(points, "points", Kind::Fit, NonFinite::Reject)?;
        let sq = self.inner;
        let out: Vec<f64> = py.detach(|| pts.iter().map(|p| f(&sq, p)).collect());
        Ok(PyArray1::from_vec(py, out).unbind())
    }
}

#[pymethods]
impl Superquadric {
    #[new]
    #[pyo3(signature = (scale, epsilon, pose=None))]
    fn new(
        scale: &Bound<'_, PyAny>,
        epsilon: &Bound<'_, PyAny>,
        pose: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let s = arrays::vec3(scale, "scale", Kind::Fit)?;
            let e = arrays::vector(epsilon, "epsilon", Some(2), Kind::Fit)?;
            let iso = match pose {
                Some(p) => arrays::pose(p, "pose", Kind::Fit)?,
                None => Isometry3::identity(),
            };
            let inner = sq_fit::Superquadric::new(iso, Vector3::from(s), [e[0], e[1]])
                .or_raise(Kind::Fit)?;
            Ok(Self { inner })
        })
    }

    /// Semi-axes ``[a, b, c]`` (m) along the object frame's x, y, z.
    #[getter]
    fn scale<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.scale.as_slice())
    }

    /// Shape exponents ``[e1, e2]``.
    #[getter]
    fn epsilon<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.epsilon)
    }

    /// Object frame → world frame, 4x4.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::pose_array(py, &self.inner.pose))
    }

    /// Enclosed volume (m³).
    #[getter]
    fn volume(&self) -> PyResult<f64> {
        guard(|| Ok(self.inner.volume()))
    }

    /// Inside–outside function F of world points, shape (N,): < 1 inside, 1 on, > 1 outside.
    fn inside_outside(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyArray1<f64>>> {
        guard(|| self.query(py, points, sq_fit::Superquadric::inside_outside))
    }

    /// Signed radial distance (m, > 0 outside) of world points, shape (N,).
    fn radial_distance(
        &self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyArray1<f64>>> {
        guard(|| self.query(py, points, sq_fit::Superquadric::radial_distance))
    }

    /// Pilu–Fisher equal-distance surface samples ``(points (M,3), normals (M,3))``.
    fn sample<'py>(&self, py: Python<'py>, spacing: f64) -> PyResult<ArrayPair<'py, f64>> {
        guard(|| {
            if !(spacing.is_finite() && spacing > 0.0) {
                return Err(
                    Kind::Fit.err(format!("`spacing` must be finite and > 0, got {spacing}"))
                );
            }
            let sq = self.inner;
            // The surface of a convex shape in the box [-a,a]x[-b,b]x[-c,c] is at most the
            // box's, 8(ab + bc + ca): a bound on the sample count before allocating it.
            let (a, b, c) = (sq.scale.x, sq.scale.y, sq.scale.z);
            let d = spacing.max(1e-4 * sq.scale.max());
            let bound = 8.0 * (a * b + b * c + c * a) / (d * d);
            if bound > MAX_SAMPLES {
                return Err(Kind::Fit.err(format!(
                    "`spacing` {spacing} is too small for this shape: up to {bound:.3e} samples (limit {MAX_SAMPLES:.0e})"
                )));
            }
            let samples = py.detach(|| sq.sample(spacing));
            let pts: Vec<Point3<f64>> = samples.iter().map(|s| s.point).collect();
            let nrm: Vec<Point3<f64>> = samples
                .iter()
                .map(|s| Point3::from(s.normal.into_inner()))
                .collect();
            Ok((
                arrays::points_array(py, &pts)?,
                arrays::points_array(py, &nrm)?,
            ))
        })
    }

    /// Closed world-frame triangle mesh ``(vertices (V,3) float64, triangles (T,3) int64)``
    /// with ``resolution`` latitude bands (at least 3).
    #[pyo3(signature = (resolution=16))]
    fn mesh<'py>(&self, py: Python<'py>, resolution: usize) -> PyResult<ArrayPair<'py, i64>> {
        guard(|| {
            if resolution > MAX_RESOLUTION {
                return Err(Kind::Fit.err(format!(
                    "`resolution` must be at most {MAX_RESOLUTION}, got {resolution}"
                )));
            }
            let sq = self.inner;
            let m = py.detach(|| sq.mesh(resolution));
            let tris: Vec<i64> = m.triangles.iter().flat_map(|t| t.map(i64::from)).collect();
            let tris = PyArray1::from_vec(py, tris).reshape([m.triangles.len(), 3])?;
            Ok((arrays::points_array(py, &m.vertices)?, tris))
        })
    }

    fn __repr__(&self) -> String {
        self.describe()
    }
}

impl Superquadric {
    /// `Superquadric(scale=[..], epsilon=[..], centre=[..])`.
    pub(crate) fn describe(&self) -> String {
        let s = &self.inner;
        let t = s.pose.translation.vector;
        format!(
            "Superquadric(scale=[{:.4}, {:.4}, {:.4}], epsilon=[{:.3}, {:.3}], centre=[{:.4}, {:.4}, {:.4}])",
            s.scale.x, s.scale.y, s.scale.z, s.epsilon[0], s.epsilon[1], t.x, t.y, t.z
        )
    }
}
