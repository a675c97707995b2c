//! The bodies a plan's picture shows, as point sets in the world (a robot
//! link, a box, a superquadric, a hand part) and their outlines in a view.
//!
//! Every body drawn is convex or close to it (a link's spheres and cylinders,
//! a box, a superquadric with ε ≤ 2), so its silhouette in an orthographic view
//! is the convex hull of its points' projections. The points are chosen so that
//! the hull is exact in the three axis-aligned views: a box's corners, a
//! cylinder's end circles, a sphere's three great circles in the world's
//! coordinate planes.

use nalgebra::{Isometry3, Point3, Vector3};

use goalgrasp::kinematics::{Data, Geometry, Model, Shape};

/// Points on a circle: enough that a 10 cm link's outline shows no facets at
/// the picture's scale.
const CIRCLE: usize = 20;

/// A box's eight corners.
pub(super) fn box_points(pose: &Isometry3<f64>, half: &Vector3<f64>) -> Vec<Point3<f64>> {
    let mut out = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                out.push(pose * Point3::new(sx * half.x, sy * half.y, sz * half.z));
            }
        }
    }
    out
}

/// A sphere's outline in every axis-aligned view: three great circles in the
/// world's coordinate planes.
fn sphere_points(centre: &Point3<f64>, r: f64, out: &mut Vec<Point3<f64>>) {
    for k in 0..CIRCLE {
        let a = std::f64::consts::TAU * k as f64 / CIRCLE as f64;
        let (s, c) = a.sin_cos();
        out.push(centre + Vector3::new(r * c, r * s, 0.0));
        out.push(centre + Vector3::new(r * c, 0.0, r * s));
        out.push(centre + Vector3::new(0.0, r * c, r * s));
    }
}

/// A cylinder along its frame's z: its two end circles.
fn cylinder_points(pose: &Isometry3<f64>, r: f64, half: f64, out: &mut Vec<Point3<f64>>) {
    for z in [-half, half] {
        for k in 0..CIRCLE {
            let a = std::f64::consts::TAU * k as f64 / CIRCLE as f64;
            out.push(pose * Point3::new(r * a.cos(), r * a.sin(), z));
        }
    }
}

/// The points of a URDF collision shape at `pose` (world). A mesh whose file
/// was not read has none.
fn shape_points(shape: &Shape, pose: &Isometry3<f64>, out: &mut Vec<Point3<f64>>) {
    match shape {
        Shape::Box { half_extents } => out.extend(box_points(pose, half_extents)),
        Shape::Cylinder { radius, length } => cylinder_points(pose, *radius, 0.5 * length, out),
        Shape::Capsule { radius, length } => {
            for z in [-0.5 * length, 0.5 * length] {
                sphere_points(&(pose * Point3::new(0.0, 0.0, z)), *radius, out);
            }
        }
        Shape::Sphere { radius } => {
            sphere_points(&Point3::from(pose.translation.vector), *radius, out)
        }
        Shape::Mesh { vertices, .. } => {
            if let Some(v) = vertices {
                out.extend(v.iter().map(|p| pose * p));
            }
        }
    }
}

/// The points of a collision-world geometry at `pose` (world): the hand's
/// parts, the scene's boxes, the clutter's hulls.
pub(super) fn geometry_points(g: &Geometry, pose: &Isometry3<f64>) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    match g {
        Geometry::Sphere { radius } => {
            sphere_points(&Point3::from(pose.translation.vector), *radius, &mut out)
        }
        Geometry::Capsule {
            radius,
            half_length,
        } => {
            for z in [-half_length, *half_length] {
                sphere_points(&(pose * Point3::new(0.0, 0.0, z)), *radius, &mut out);
            }
        }
        Geometry::Box { half_extents } => out.extend(box_points(pose, half_extents)),
        Geometry::Cylinder {
            radius,
            half_length,
        } => cylinder_points(pose, *radius, *half_length, &mut out),
        Geometry::Convex { points } => out.extend(points.iter().map(|p| pose * p)),
        Geometry::RoundConvex { points, radius } => {
            for p in points {
                sphere_points(&(pose * p), *radius, &mut out);
            }
        }
    }
    out
}

/// Which links of a chain to take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Links {
    /// Those fixed to the base: the body, and the other arms held at their
    /// home (a chain holds the joints off its path where the scene put them).
    Fixed,
    /// Those the chain's joints move: the arm itself and its hand.
    Moving,
}

/// Every link of `model` at `q` that `which` asks for, each as the points of
/// all its collision shapes (world frame: the chain's base is the world's).
/// Empty if `q` is not a configuration of the chain.
pub(super) fn link_points(
    model: &Model,
    d: &mut Data,
    q: &[f64],
    which: Links,
) -> Vec<Vec<Point3<f64>>> {
    let Ok(poses) = model.link_poses(d, q) else {
        return Vec::new();
    };
    model
        .links
        .iter()
        .zip(poses)
        .filter(|(l, _)| (l.frame == 0) == (which == Links::Fixed))
        .map(|(l, (_, pose))| {
            let mut pts = Vec::new();
            for c in &l.collisions {
                shape_points(&c.shape, &(pose * c.origin.to_isometry()), &mut pts);
            }
            pts
        })
        .filter(|p| !p.is_empty())
        .collect()
}

/// The convex hull of 2-D points, counter-clockwise, without repeats
/// (Andrew's monotone chain); fewer than three distinct points are returned
/// as they are.
pub(super) fn hull(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.retain(|q| q.0.is_finite() && q.1.is_finite());
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f64, f64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let pts: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in pts {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        // the last point of a chain is the first of the next
        h.pop();
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_of_a_square_and_its_inside_is_the_square() {
        let mut p = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        p.extend([(0.5, 0.5), (0.2, 0.7), (1.0, 0.5)]);
        let h = hull(p);
        assert_eq!(h.len(), 4, "{h:?}");
        for c in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            assert!(h.contains(&c), "{h:?}");
        }
        // counter-clockwise: positive area
        let area: f64 = (0..h.len())
            .map(|i| {
                let (a, b) = (h[i], h[(i + 1) % h.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        assert!((area - 2.0).abs() < 1e-12, "{area}");
    }

    #[test]
    fn a_sphere_is_a_circle_in_every_axis_view() {
        let mut pts = Vec::new();
        sphere_points(&Point3::new(1.0, 2.0, 3.0), 0.5, &mut pts);
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let h = hull(pts.iter().map(|p| (p[a], p[b])).collect());
            let (ca, cb) = ([1.0, 2.0, 3.0][a], [1.0, 2.0, 3.0][b]);
            assert!(h.len() >= CIRCLE - 1, "{} in ({a}, {b})", h.len());
            for q in h {
                let r = ((q.0 - ca).powi(2) + (q.1 - cb).powi(2)).sqrt();
                assert!((r - 0.5).abs() < 1e-9, "{r}");
            }
        }
    }
}
