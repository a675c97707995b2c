//! # goalgrasp-sq-fit
//!
//! Superquadric recovery from one partial depth view of an unseen object.
//!
//! Entry points:
//! - [`Superquadric`]: the shape ([`Superquadric::inside_outside`],
//!   [`Superquadric::radial_distance`], [`Superquadric::sample`] (Pilu–Fisher
//!   equal-distance samples with normals), [`Superquadric::mesh`],
//!   [`Superquadric::hull_points`], [`Superquadric::volume`]).
//! - [`chamfer_distance`]: symmetric mean nearest-neighbour distance of two clouds.
//! - [`cloud::segment`]: preprocessing, table plane, clusters.
//! - [`symmetry::complete`]: mirror the view about the best symmetry plane.
//! - [`recover`]: the whole chain, cloud → [`Recovery`].
//! - [`fit::fit`]: Levenberg–Marquardt superquadric fit ([`fit::FitOptions`]).
//! - [`camera::VirtualCamera`]: ray-cast partial views with Kinect noise.
//! - [`synthetic`]: seeded random table scenes for studies.
//! - [`TriMesh`]: triangle meshes (STL loading).

#![warn(missing_docs)]

pub mod camera;
pub mod cloud;
mod error;
pub mod fit;
mod knn;
mod mesh;
mod plane;
mod recover;
mod sample;
mod superquadric;
pub mod symmetry;
pub mod synthetic;

pub use error::{Error, Result};
pub use mesh::TriMesh;
pub use plane::Plane;
pub use recover::{recover, RecoverOptions, Recovery, Timings};
pub use sample::{superellipse_quadrant, superellipse_ring, SurfaceSample};
pub use superquadric::{Superquadric, EPS_MAX, EPS_MAX_VALID, EPS_MIN};

use nalgebra::Point3;
use rayon::prelude::*;

/// Symmetric Chamfer distance: the mean of (mean distance from each point of `a` to
/// its nearest point in `b`) and (the same from `b` to `a`), in the points' unit.
///
/// Returns 0 if both are empty and `f64::INFINITY` if exactly one is.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// let a = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)];
/// let b = [Point3::new(0.0, 0.1, 0.0)];
/// // a→b: (0.1 + √1.01)/2, b→a: 0.1
/// let d = sq_fit::chamfer_distance(&a, &b);
/// assert!((d - ((0.1 + 1.01f64.sqrt()) / 2.0 + 0.1) / 2.0).abs() < 1e-12);
/// ```
pub fn chamfer_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> f64 {
    match (a.is_empty(), b.is_empty()) {
        (true, true) => return 0.0,
        (true, false) | (false, true) => return f64::INFINITY,
        _ => {}
    }
    let one_way = |from: &[Point3<f64>], to: &[Point3<f64>]| -> f64 {
        let idx = knn::PointIndex::new(to);
        let sum: f64 = if from.len() > 4096 {
            from.par_iter()
                .map(|p| idx.nearest(p).map_or(0.0, |(_, d)| d))
                .sum()
        } else {
            from.iter()
                .map(|p| idx.nearest(p).map_or(0.0, |(_, d)| d))
                .sum()
        };
        sum / from.len() as f64
    };
    0.5 * (one_way(a, b) + one_way(b, a))
}
