//! `goalgrasp.read_cloud` and `goalgrasp.read_cloud_info`.

use std::path::PathBuf;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use goalgrasp::assets;
use goalgrasp::io::{self, CloudFormat, PointCloud, ReadOptions};

use crate::arrays;
use crate::errors::{guard, Kind, OrRaise};

fn read(py: Python<'_>, path: PathBuf, topic: Option<String>) -> PyResult<PointCloud> {
    let opts = ReadOptions {
        topic,
        ..ReadOptions::default()
    };
    py.detach(|| io::read_cloud(&path, &opts))
        .or_raise(Kind::Cloud)
}

/// Reads a point cloud (PLY, PCD, NPY or MCAP) as an (N, 3) float64 array.
#[pyfunction]
#[pyo3(signature = (path, topic=None))]
pub fn read_cloud(
    py: Python<'_>,
    path: PathBuf,
    topic: Option<String>,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    guard(|| {
        let cloud = read(py, path, topic)?;
        arrays::points_array(py, &cloud.points)
    })
}

/// Reads a point cloud's metadata.
#[pyfunction]
#[pyo3(signature = (path, topic=None))]
pub fn read_cloud_info(
    py: Python<'_>,
    path: PathBuf,
    topic: Option<String>,
) -> PyResult<Bound<'_, PyDict>> {
    guard(|| {
        let cloud = read(py, path, topic)?;
        let d = PyDict::new(py);
        d.set_item("points", cloud.len())?;
        d.set_item("finite", cloud.finite_count())?;
        d.set_item("width", cloud.width)?;
        d.set_item("height", cloud.height)?;
        d.set_item("frame_id", cloud.frame_id.as_deref())?;
        d.set_item("stamp_ns", cloud.stamp_ns)?;
        d.set_item("source", &cloud.source)?;
        let viewpoint = cloud
            .viewpoint
            .map(|v| arrays::pose_array(py, &v))
            .transpose()?;
        d.set_item("viewpoint", viewpoint)?;
        Ok(d)
    })
}

/// The embedded demo recording's cloud (camera frame), (N, 3): the view of the
/// demo scene (:meth:`Scene.demo`) by a virtual depth camera.
#[pyfunction]
pub fn demo_cloud(py: Python<'_>) -> PyResult<Bound<'_, PyArray2<f64>>> {
    guard(|| {
        let cloud = py
            .detach(|| {
                io::read_cloud_bytes(
                    assets::DEMO_MCAP,
                    CloudFormat::Mcap,
                    &ReadOptions::default(),
                )
            })
            .or_raise(Kind::Cloud)?;
        arrays::points_array(py, &cloud.points)
    })
}
