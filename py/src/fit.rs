//! `goalgrasp.fit_superquadric` and its result, `goalgrasp.Fit`.

use nalgebra::Point3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use goalgrasp::sq_fit::{self, cloud::Selector, RecoverOptions, Recovery};

use crate::arrays::{self, NonFinite};
use crate::errors::{guard, Kind, OrRaise};
use crate::superquadric::Superquadric;

/// The result of :func:`fit_superquadric`.
#[pyclass(module = "goalgrasp", frozen)]
pub struct Fit {
    rec: Recovery,
    /// RMS radial distance (m) of the points the fit used.
    #[pyo3(get)]
    residual: f64,
    /// Number of points the fit used (a seeded subset of the object points).
    #[pyo3(get)]
    points_used: usize,
    /// Share of the used points within 4 mm of the surface.
    #[pyo3(get)]
    inlier_share: f64,
    /// Wall-clock time of the recovery in Rust (ms).
    #[pyo3(get)]
    time_ms: f64,
}

#[pymethods]
impl Fit {
    /// The fitted superquadric.
    #[getter]
    fn superquadric(&self) -> Superquadric {
        Superquadric {
            inner: self.rec.fit.superquadric,
        }
    }

    /// The table plane ``(normal (3,), offset)`` with ``normal·x = offset``, or None.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> Option<(Bound<'py, PyArray1<f64>>, f64)> {
        self.rec
            .table
            .map(|p| (PyArray1::from_slice(py, p.normal.as_slice()), p.offset))
    }

    /// The object's observed points after preprocessing, (N,3).
    #[getter]
    fn object_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::points_array(py, &self.rec.object_points))
    }

    /// The points the fit saw (observed plus mirrored), (M,3).
    #[getter]
    fn fitted_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| arrays::points_array(py, &self.rec.fitted_points))
    }

    /// Whether the view was mirrored about a symmetry plane.
    #[getter]
    fn mirrored(&self) -> bool {
        self.rec.symmetry_plane.is_some()
    }

    /// Non-finite input points dropped.
    #[getter]
    fn dropped_nonfinite(&self) -> usize {
        self.rec.dropped_nonfinite
    }

    /// Levenberg–Marquardt iterations summed over all starts.
    #[getter]
    fn iterations(&self) -> usize {
        self.rec.fit.stats.iterations
    }

    /// The fitted object's id among the cloud's objects (largest first, as
    /// ``goalgrasp objects`` lists them).
    #[getter]
    fn object_id(&self) -> usize {
        self.rec.object_id
    }

    /// Number of objects the cloud holds.
    #[getter]
    fn objects_found(&self) -> usize {
        self.rec.objects.len()
    }

    /// With ``near``: the distance (m) of the object's centre from the point.
    #[getter]
    fn near_distance(&self) -> Option<f64> {
        self.rec.near_distance
    }

    /// The quality gate's doubts about the fit, ``(measure, message)`` each
    /// (with ``allow_partial``, its refusals too).
    #[getter]
    fn warnings(&self) -> Vec<(&'static str, String)> {
        self.rec
            .quality
            .refusals
            .iter()
            .chain(&self.rec.quality.warnings)
            .map(|c| (c.name(), c.to_string()))
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Fit({}, residual={:.2e}, points_used={}, inlier_share={:.3}, time_ms={:.2})",
            self.superquadric().describe(),
            self.residual,
            self.points_used,
            self.inlier_share,
            self.time_ms
        )
    }
}

/// Recovers the superquadric of the object in one depth view.
#[pyfunction]
#[pyo3(signature = (points, camera=None, *, mirror=true, table=true, object=None, near=None, max_range=None, allow_partial=false))]
#[allow(clippy::too_many_arguments)]
pub fn fit_superquadric(
    py: Python<'_>,
    points: &Bound<'_, PyAny>,
    camera: Option<&Bound<'_, PyAny>>,
    mirror: bool,
    table: bool,
    object: Option<usize>,
    near: Option<&Bound<'_, PyAny>>,
    max_range: Option<f64>,
    allow_partial: bool,
) -> PyResult<Fit> {
    guard(|| {
        let pts = arrays::points(points, "points", Kind::Fit, NonFinite::Keep)?;
        let cam = match camera {
            Some(c) => Point3::from(arrays::vec3(c, "camera", Kind::Fit)?),
            None => Point3::origin(),
        };
        let select = match (object, near) {
            (Some(_), Some(_)) => {
                return Err(Kind::Fit.err("give object or near, not both"));
            }
            (Some(id), None) => Selector::Id(id),
            (None, Some(p)) => {
                Selector::NearestTo(Point3::from(arrays::vec3(p, "near", Kind::Fit)?))
            }
            (None, None) => Selector::Largest,
        };
        let opts = RecoverOptions {
            mirror,
            use_table: table,
            select,
            max_range: max_range.unwrap_or(f64::INFINITY),
            allow_partial,
            ..RecoverOptions::default()
        };
        let rec = py
            .detach(|| sq_fit::recover(&pts, cam, &opts))
            .or_raise(Kind::Fit)?;
        let stats = rec.fit.stats;
        Ok(Fit {
            residual: stats.residual,
            points_used: stats.points_used,
            inlier_share: stats.inlier_share,
            time_ms: rec.timings.total.as_secs_f64() * 1e3,
            rec,
        })
    })
}
