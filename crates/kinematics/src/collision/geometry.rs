//! Shapes: the public [`Geometry`] and [`Obstacle`], and the internal [`Body`]
//! every shape of the world (link, obstacle, attached object, query) becomes,
//! with the closed-form primitive kept beside its parry shape.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::{
    Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, RoundShape, Shape as ParryShape,
};

use crate::error::{Error, Result};
use crate::frame::{rpy_matrix, Frame};

/// Geometry of an obstacle or attached object, in its own frame.
#[derive(Clone, Debug)]
pub enum Geometry {
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Capsule along z: a segment of length `2·half_length` swept by `radius`.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half length of the segment.
        half_length: f64,
    },
    /// Box with these half extents.
    Box {
        /// Half extents.
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half length.
        half_length: f64,
    },
    /// Convex hull of these points (a convex mesh, a superquadric's hull).
    Convex {
        /// The points.
        points: Vec<Point3<f64>>,
    },
    /// The convex hull of these points grown by `radius` in every direction
    /// (its Minkowski sum with a ball): a hull with a clearance margin, or a
    /// coarse hull grown to cover the surface it was sampled from
    /// ([`hull_deficit`]).
    RoundConvex {
        /// The points.
        points: Vec<Point3<f64>>,
        /// How far the hull is grown (m).
        radius: f64,
    },
}

/// How far the surface points `fine` reach outside the convex hull of `coarse`
/// (m; 0 if all are inside): the radius that grows a coarse hull of a convex
/// surface ([`Geometry::RoundConvex`]) over a finer sampling of it.
///
/// # Errors
/// [`Error::InvalidArgument`] for degenerate or non-finite `coarse` points.
pub fn hull_deficit(coarse: &[Point3<f64>], fine: &[Point3<f64>]) -> Result<f64> {
    use parry3d_f64::query::PointQuery;
    use parry3d_f64::shape::{TriMesh, TriMeshFlags};
    use rayon::prelude::*;
    // the same checks and centring as the collision shape built from `coarse`
    let (corr, _, _, _) = build(
        &Geometry::Convex {
            points: coarse.to_vec(),
        },
        "hull",
    )?;
    let pts: Vec<Vector> = coarse
        .iter()
        .map(|p| Vector::new(p.x - corr.p.x, p.y - corr.p.y, p.z - corr.p.z))
        .collect();
    // The hull as an oriented triangle mesh: its bounding-volume tree finds
    // each point's nearest face in a few tests, where projecting on the
    // convex polyhedron (GJK over every vertex) costs a scan per iteration.
    let (vertices, triangles) = parry3d_f64::transformation::try_convex_hull(&pts)
        .map_err(|e| Error::InvalidArgument(format!("hull: no convex hull ({e:?})")))?;
    let hull = TriMesh::with_flags(vertices, triangles, TriMeshFlags::ORIENTED)
        .map_err(|e| Error::InvalidArgument(format!("hull: no convex hull ({e:?})")))?;
    Ok(fine
        .par_iter()
        .map(|p| {
            let local = Vector::new(p.x - corr.p.x, p.y - corr.p.y, p.z - corr.p.z);
            let proj = hull.project_local_point(local, true);
            if proj.is_inside {
                0.0
            } else {
                (proj.point - local).length()
            }
        })
        .reduce(|| 0.0, f64::max))
}

/// A named obstacle at a pose in the robot's base frame.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// Name, used in contact reports and in [`CollisionWorld::allow`](crate::CollisionWorld::allow).
    pub name: String,
    /// Pose in the base frame.
    pub pose: Isometry3<f64>,
    /// Geometry.
    pub geometry: Geometry,
}

/// The closed form of a body, if it has one: pairs of these skip parry.
#[derive(Clone)]
pub(super) enum Prim {
    Sphere(f64),
    /// half length along z, radius
    Capsule(f64, f64),
    Other,
}

/// A shape riding on a frame of the world (a chain frame, the tool, or none),
/// in the form the narrow phase reads.
#[derive(Clone)]
pub(super) struct Body {
    pub(super) name: String,
    /// Index of the frame it rides on: robot chain frame, or [`STATIC`] for
    /// obstacles, or [`TOOL`] for attached objects.
    pub(super) frame: usize,
    /// Shape frame in the frame it rides on.
    pub(super) offset: Frame,
    pub(super) prim: Prim,
    pub(super) parry: Arc<dyn ParryShape>,
    pub(super) radius: f64,
    /// For robot bodies: index into model.links.
    pub(super) link: usize,
    /// The shape's own correction (its centre, its axis) that `offset` ends with,
    /// so an attached body can be moved ([`CollisionWorld::move_attached`](super::CollisionWorld::move_attached)).
    pub(super) corr: Frame,
}

impl Body {
    /// A body of `geometry` fixed at `pose` (base frame): an obstacle, a
    /// query shape, a part of a [`ShapeSet`](super::ShapeSet).
    pub(super) fn fixed(name: String, geometry: &Geometry, pose: &Isometry3<f64>) -> Result<Self> {
        crate::frame::check_isometry(pose)?;
        let (corr, prim, parry, radius) = build(geometry, &name)?;
        Ok(Body {
            name,
            frame: STATIC,
            offset: Frame::from_isometry(pose).mul(&corr),
            prim,
            parry,
            radius,
            link: usize::MAX,
            corr,
        })
    }
}

/// [`Body::frame`] of obstacles: they ride on no frame, their offset is their pose.
pub(super) const STATIC: usize = usize::MAX;
/// [`Body::frame`] of attached objects: they ride on the tool frame.
pub(super) const TOOL: usize = usize::MAX - 1;

/// Parry cylinders run along y; URDF and our geometry along z.
fn z_to_y() -> Frame {
    Frame {
        r: rpy_matrix(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        p: Vector3::zeros(),
    }
}

/// The check of every size and margin: NaN, infinities and negatives are errors.
pub(super) fn finite_pos(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// What [`build`] makes of a geometry: the offset correction, the primitive,
/// its parry shape and its bounding radius.
pub(super) type Built = (Frame, Prim, Arc<dyn ParryShape>, f64);

/// Builds (offset correction, prim, parry shape, bounding radius) for a geometry.
pub(super) fn build(geometry: &Geometry, what: &str) -> Result<Built> {
    let bad = |m: &str| Error::InvalidArgument(format!("{what}: {m}"));
    Ok(match geometry {
        Geometry::Sphere { radius } => {
            if !finite_pos(*radius) {
                return Err(bad("sphere radius must be finite and non-negative"));
            }
            (
                Frame::identity(),
                Prim::Sphere(*radius),
                Arc::new(Ball::new(*radius)),
                *radius,
            )
        }
        Geometry::Capsule {
            radius,
            half_length,
        } => {
            if !finite_pos(*radius) || !finite_pos(*half_length) {
                return Err(bad("capsule sizes must be finite and non-negative"));
            }
            (
                Frame::identity(),
                Prim::Capsule(*half_length, *radius),
                Arc::new(Capsule::new_z(*half_length, *radius)),
                half_length + radius,
            )
        }
        Geometry::Box { half_extents } => {
            if !half_extents.iter().all(|v| finite_pos(*v)) {
                return Err(bad("box half extents must be finite and non-negative"));
            }
            let h = half_extents;
            (
                Frame::identity(),
                Prim::Other,
                Arc::new(Cuboid::new(Vector::new(h.x, h.y, h.z))),
                h.norm(),
            )
        }
        Geometry::Cylinder {
            radius,
            half_length,
        } => {
            if !finite_pos(*radius) || !finite_pos(*half_length) {
                return Err(bad("cylinder sizes must be finite and non-negative"));
            }
            (
                z_to_y(),
                Prim::Other,
                Arc::new(Cylinder::new(*half_length, *radius)),
                (radius * radius + half_length * half_length).sqrt(),
            )
        }
        Geometry::RoundConvex { points, radius } => {
            if !finite_pos(*radius) {
                return Err(bad("a round convex radius must be finite and non-negative"));
            }
            let (corr, prim, hull, r) = build(
                &Geometry::Convex {
                    points: points.clone(),
                },
                what,
            )?;
            let inner = hull
                .as_convex_polyhedron()
                .cloned()
                .ok_or_else(|| bad("no convex hull"))?;
            (
                corr,
                prim,
                Arc::new(RoundShape {
                    inner_shape: inner,
                    border_radius: *radius,
                }),
                r + radius,
            )
        }
        Geometry::Convex { points } => {
            if points.len() < 4
                || points
                    .iter()
                    .any(|p| !p.coords.iter().all(|c| c.is_finite()))
            {
                return Err(bad("a convex shape needs at least 4 finite points"));
            }
            let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
            let pts: Vec<Vector> = points
                .iter()
                .map(|p| Vector::new(p.x - c.x, p.y - c.y, p.z - c.z))
                .collect();
            let radius = points
                .iter()
                .map(|p| (p.coords - c).norm())
                .fold(0.0, f64::max);
            let mut cov = nalgebra::Matrix3::<f64>::zeros();
            for p in points {
                let d = p.coords - c;
                cov += d * d.transpose();
            }
            let ev = cov.symmetric_eigenvalues();
            if ev.min() <= 1e-12 * ev.max().max(1e-300) {
                return Err(bad(
                    "the points are degenerate (flat or collinear): no convex hull",
                ));
            }
            let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or_else(|| {
                bad("the points are degenerate (flat or collinear): no convex hull")
            })?;
            (
                Frame {
                    r: nalgebra::Matrix3::identity(),
                    p: c,
                },
                Prim::Other,
                Arc::new(hull),
                radius,
            )
        }
    })
}
