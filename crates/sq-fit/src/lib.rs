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
//! - [`objects::survey`]: every object on the table, with stable ids and flags;
//!   [`objects::assess`]: the quality gate on a fit.
//! - [`recover`]: the whole chain, cloud → [`Recovery`].
//! - [`fit::fit`]: Levenberg–Marquardt superquadric fit ([`fit::FitOptions`],
//!   [`fit::FitRequest`]).
//! - [`view::ViewCheck`]: the observed view, which shapes are judged against.
//! - [`camera::VirtualCamera`]: ray-cast partial views with Kinect noise.
//! - [`synthetic`]: seeded random table scenes for studies.
//! - [`TriMesh`]: triangle meshes (STL loading).
//!
//! Modules, lower layers first; each uses only modules above it (`error` and
//! `plane` everywhere):
//! - `points`: centroid, principal axes, `floor_i64`.
//! - `superquadric`, `sample`, `mesh`: the shape, its sampling, triangle meshes.
//! - `knn` (on points): kd-tree and grid neighbours, [`chamfer_distance`].
//! - [`cloud`] (on knn, points): filters, table plane, clusters, [`cloud::segment`].
//! - [`view`] (on knn, points, superquadric): the range image, its silhouette's
//!   distance transform, [`view::ViewCheck`].
//! - [`symmetry`] (on view, points): symmetry completion.
//! - [`fit`] (on view, points, superquadric): the LM fit.
//! - [`objects`] (on cloud, fit, points): the survey, the choice, the gate.
//! - `recover` (on objects, symmetry, view, fit, points): the whole chain.
//! - [`camera`] (on mesh, superquadric), [`synthetic`] (on camera, recover): virtual
//!   views and seeded studies.

#![warn(missing_docs)]

pub mod camera;
pub mod cloud;
mod error;
pub mod fit;
mod knn;
mod mesh;
pub mod objects;
mod plane;
mod points;
mod recover;
mod sample;
mod superquadric;
pub mod symmetry;
pub mod synthetic;
pub mod view;

pub use error::{Error, Result};
pub use knn::chamfer_distance;
pub use mesh::TriMesh;
pub use plane::Plane;
pub use recover::{
    fit_object, fit_objects, recover, recover_in, ObjectFit, RecoverOptions, Recovery, Timings,
};
pub use sample::{superellipse_quadrant, superellipse_ring, SurfaceSample};
pub use superquadric::{Superquadric, EPS_MAX, EPS_MAX_VALID, EPS_MIN};
