//! Narrow phase: whether two placed bodies are closer than the margin.
//! Sphere and capsule pairs have a closed form; any other pair goes to parry,
//! after a bounding-sphere test that rejects most pairs before either.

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
