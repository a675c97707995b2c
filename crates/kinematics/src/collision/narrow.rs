//! Narrow phase: whether two placed bodies are closer than the margin, and
//! their signed distance. Sphere and capsule pairs have a closed form; any
//! other pair goes to parry, after a bounding-sphere test that rejects most
//! pairs before either.

use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Vector};

use super::geometry::{Body, Prim};
use crate::frame::Frame;

/// parry's pose of a frame: parry keeps rotations as unit quaternions.
fn to_pose(f: &Frame) -> Pose {
    use parry3d_f64::glamx::{DMat3, DQuat};
    let m = DMat3::from_cols_array(&[
        f.r[(0, 0)],
        f.r[(1, 0)],
        f.r[(2, 0)],
        f.r[(0, 1)],
        f.r[(1, 1)],
        f.r[(2, 1)],
        f.r[(0, 2)],
        f.r[(1, 2)],
        f.r[(2, 2)],
    ]);
    Pose::from_parts(
        Vector::new(f.p.x, f.p.y, f.p.z),
        DQuat::from_mat3(&m).normalize(),
    )
}

/// Segment–segment squared distance (closed form, clamped).
#[inline]
fn seg_seg_dist2(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t);
    if a <= 1e-18 && e <= 1e-18 {
        return r.norm_squared();
    }
    if a <= 1e-18 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= 1e-18 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 1e-18 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

#[inline]
fn segment_of(prim: &Prim, f: &Frame) -> (Vector3<f64>, Vector3<f64>, f64) {
    match *prim {
        Prim::Sphere(r) => (f.p, f.p, r),
        Prim::Capsule(hl, r) => {
            let z = f.r.column(2) * hl;
            (f.p - z, f.p + z, r)
        }
        Prim::Other => (f.p, f.p, 0.0),
    }
}

#[inline]
pub(super) fn bodies_collide(a: &Body, fa: &Frame, b: &Body, fb: &Frame, margin: f64) -> bool {
    let reach = a.radius + b.radius + margin;
    if (fa.p - fb.p).norm_squared() > reach * reach {
        return false;
    }
    match (&a.prim, &b.prim) {
        (Prim::Sphere(_) | Prim::Capsule(..), Prim::Other) if margin > 0.0 => {
            inflated_hits(a, fa, b, fb, margin)
        }
        (Prim::Other, Prim::Sphere(_) | Prim::Capsule(..)) if margin > 0.0 => {
            inflated_hits(b, fb, a, fa, margin)
        }
        (Prim::Other, _) | (_, Prim::Other) => {
            let (pa, pb) = (to_pose(fa), to_pose(fb));
            if margin > 0.0 {
                parry3d_f64::query::distance(&pa, a.parry.as_ref(), &pb, b.parry.as_ref())
                    .map(|d| d.distance < margin)
                    .unwrap_or(true)
            } else {
                parry3d_f64::query::intersection_test(&pa, a.parry.as_ref(), &pb, b.parry.as_ref())
                    .map(|i| i.intersecting)
                    .unwrap_or(true)
            }
        }
        _ => {
            let (p1, q1, r1) = segment_of(&a.prim, fa);
            let (p2, q2, r2) = segment_of(&b.prim, fb);
            let lim = r1 + r2 + margin;
            seg_seg_dist2(&p1, &q1, &p2, &q2) < lim * lim
        }
    }
}

/// Whether a sphere or capsule `a` at `fa`, grown by `margin`, meets `b`: the
/// same as "closer than `margin`" for these shapes, and parry's intersection
/// test is several times cheaper than its GJK distance (which the margin test of
/// every robot link against a box obstacle would otherwise run).
#[inline]
fn inflated_hits(a: &Body, fa: &Frame, b: &Body, fb: &Frame, margin: f64) -> bool {
    use parry3d_f64::shape::{Ball, Capsule};
    let (pa, pb) = (to_pose(fa), to_pose(fb));
    let hit = match a.prim {
        Prim::Sphere(r) => parry3d_f64::query::intersection_test(
            &pa,
            &Ball::new(r + margin),
            &pb,
            b.parry.as_ref(),
        ),
        Prim::Capsule(hl, r) => parry3d_f64::query::intersection_test(
            &pa,
            &Capsule::new_z(hl, r + margin),
            &pb,
            b.parry.as_ref(),
        ),
        Prim::Other => {
            return parry3d_f64::query::distance(&pa, a.parry.as_ref(), &pb, b.parry.as_ref())
                .map(|d| d.distance < margin)
                .unwrap_or(true)
        }
    };
    hit.map(|i| i.intersecting).unwrap_or(true)
}

/// Signed distance between two placed bodies: the gap between their surfaces,
/// or minus the penetration depth when they overlap. A pair whose bounding
/// spheres are `up_to` or more apart reports the gap of those spheres (a lower
/// bound of the distance, at least `up_to`) without a narrow-phase query, so a
/// caller after the smallest distance passes the smallest found so far.
#[inline]
pub(super) fn bodies_distance(a: &Body, fa: &Frame, b: &Body, fb: &Frame, up_to: f64) -> f64 {
    let bound = (fa.p - fb.p).norm() - a.radius - b.radius;
    if bound >= up_to {
        return bound;
    }
    match (&a.prim, &b.prim) {
        (Prim::Other, _) | (_, Prim::Other) => {
            let (pa, pb) = (to_pose(fa), to_pose(fb));
            // GJK gives the gap; only overlapping pairs (gap 0) need EPA's depth.
            // A pair parry cannot measure counts as touching (0): conservative for a
            // caller keeping a clearance.
            match parry3d_f64::query::distance(&pa, a.parry.as_ref(), &pb, b.parry.as_ref()) {
                Ok(g) if g.distance > 0.0 => g.distance,
                Ok(_) => {
                    parry3d_f64::query::contact(&pa, a.parry.as_ref(), &pb, b.parry.as_ref(), 0.0)
                        .ok()
                        .flatten()
                        .map_or(0.0, |c| c.dist.min(0.0))
                }
                Err(_) => 0.0,
            }
        }
        _ => {
            let (p1, q1, r1) = segment_of(&a.prim, fa);
            let (p2, q2, r2) = segment_of(&b.prim, fb);
            seg_seg_dist2(&p1, &q1, &p2, &q2).sqrt() - r1 - r2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::geometry::{build, Geometry, STATIC};
    use super::*;
    use std::sync::Arc;

    fn body(g: &Geometry, at: Vector3<f64>) -> (Body, Frame) {
        let (corr, prim, parry, radius) = build(g, "test").unwrap();
        let f = Frame {
            r: nalgebra::Matrix3::identity(),
            p: at,
        }
        .mul(&corr);
        let b = Body {
            name: "test".into(),
            frame: STATIC,
            offset: f,
            prim,
            parry: Arc::clone(&parry),
            radius,
            link: usize::MAX,
            corr,
        };
        (b, f)
    }

    #[test]
    fn sphere_box_distance_is_the_gap_or_minus_the_depth() {
        // A 0.2 × 0.4 × 0.6 box at the origin; a sphere of radius 0.05 on the +x axis.
        let boxed = Geometry::Box {
            half_extents: Vector3::new(0.1, 0.2, 0.3),
        };
        let sphere = Geometry::Sphere { radius: 0.05 };
        let (b, fb) = body(&boxed, Vector3::zeros());
        for (x, expected) in [(0.5, 0.35), (0.2, 0.05), (0.15, 0.0), (0.12, -0.03)] {
            let (s, fs) = body(&sphere, Vector3::new(x, 0.0, 0.0));
            let d = bodies_distance(&s, &fs, &b, &fb, f64::INFINITY);
            assert!((d - expected).abs() < 1e-9, "x {x}: {d} vs {expected}");
            // Symmetric, and agrees with the collision test at a margin.
            assert!((bodies_distance(&b, &fb, &s, &fs, f64::INFINITY) - d).abs() < 1e-9);
            assert_eq!(bodies_collide(&s, &fs, &b, &fb, 0.01), d < 0.01);
        }
        // Off a corner: the distance to the corner (0.1, 0.2, 0.3).
        let (s, fs) = body(&sphere, Vector3::new(0.4, 0.6, 0.3));
        let expected = (0.3f64 * 0.3 + 0.4 * 0.4).sqrt() - 0.05;
        let d = bodies_distance(&s, &fs, &b, &fb, f64::INFINITY);
        assert!((d - expected).abs() < 1e-9, "{d} vs {expected}");
        // Far apart with a small `up_to`: the bounding-sphere gap, a lower bound.
        let (s, fs) = body(&sphere, Vector3::new(5.0, 0.0, 0.0));
        let d = bodies_distance(&s, &fs, &b, &fb, 0.1);
        assert!((0.1..=4.85).contains(&d), "{d}");
    }

    #[test]
    fn capsule_distance_is_closed_form() {
        let cap = Geometry::Capsule {
            radius: 0.05,
            half_length: 0.2,
        };
        let (a, fa) = body(&cap, Vector3::zeros());
        // Parallel capsules 0.3 apart along x: gap 0.3 − 0.1.
        let (b, fb) = body(&cap, Vector3::new(0.3, 0.0, 0.0));
        assert!((bodies_distance(&a, &fa, &b, &fb, f64::INFINITY) - 0.2).abs() < 1e-12);
        // Overlapping by 0.02.
        let (b, fb) = body(&cap, Vector3::new(0.08, 0.0, 0.1));
        assert!((bodies_distance(&a, &fa, &b, &fb, f64::INFINITY) + 0.02).abs() < 1e-12);
    }
}
