//! Pilu & Fisher equal-distance sampling of superellipses and superquadrics.
//!
//! Pilu & Fisher (1995) step the superellipse angle by `Δθ = D / |P'(θ)|`, with
//! closed-form steps near the ends where the derivative vanishes or blows up. Here
//! that step is the initial guess of a short safeguarded root search that makes each
//! chord exactly `D`, and `D` is first adjusted so the quadrant splits into equal
//! chords. A superquadric is sampled as the spherical product: the meridian
//! superellipse gives rings of latitude, and each ring (itself a superellipse, scaled
//! by `cos^ε1 η`) is sampled with the same absolute spacing.

use nalgebra::{Point3, Unit, Vector3};

use crate::superquadric::{spow, Superquadric};

/// A surface point with its outward unit normal, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSample {
    /// World-frame point on the surface.
    pub point: Point3<f64>,
    /// World-frame outward unit normal.
    pub normal: Unit<Vector3<f64>>,
}

/// A point of `(a cos^e t, b sin^e t)` given `(cos t, sin t)`.
#[inline]
fn se_point_cs(a: f64, b: f64, e: f64, cs: (f64, f64)) -> (f64, f64) {
    (a * spow(cs.0, e), b * spow(cs.1, e))
}

#[cfg(test)]
#[inline]
fn se_point(a: f64, b: f64, e: f64, cs: (f64, f64)) -> (f64, f64) {
    se_point_cs(a, b, e, cs)
}

/// Pilu–Fisher angular step at `t` for spacing `d` on `(a cos^e t, b sin^e t)`,
/// `t ∈ [0, π/4]`.
fn pilu_fisher_step(a: f64, b: f64, e: f64, t: f64, d: f64) -> f64 {
    const END: f64 = 1e-2;
    if t < END {
        // x ≈ a, y ≈ b t^e: advance y by d
        (d / b + t.powf(e)).powf(1.0 / e) - t
    } else {
        let (c, s) = (t.cos(), t.sin());
        let dx = a * e * c.powf(e - 1.0) * s;
        let dy = b * e * s.powf(e - 1.0) * c;
        d / (dx * dx + dy * dy).sqrt().max(1e-300)
    }
}

/// Walks `t ∈ [0, π/4]` on `(a cos^e t, b sin^e t)` with chords `d`; writes the
/// parameters (0 first, each ≤ π/4) and returns the chord from the last to `t = π/4`.
fn walk_half(a: f64, b: f64, e: f64, d: f64, out: &mut Vec<f64>) -> f64 {
    const END: f64 = std::f64::consts::FRAC_PI_4;
    out.clear();
    out.push(0.0);
    let pt = |t: f64| se_point_cs(a, b, e, (t.cos(), t.sin()));
    let mut t = 0.0;
    loop {
        let p = pt(t);
        let dist = |u: f64| {
            let q = pt(u);
            ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt()
        };
        let chord = |u: f64| dist(u) - d;
        // the gap to the end measured, not recovered as (gap − d) + d: with a spacing
        // far above the curve's size that sum rounds to 0
        let gap = dist(END);
        let f_end = gap - d;
        if f_end < 0.0 || out.len() > 1_000_000 {
            return gap;
        }
        // safeguarded Illinois search on [t, π/4], Pilu–Fisher step as first guess
        let (mut lo, mut flo, mut hi, mut fhi) = (t, -d, END, f_end);
        let mut x = (t + pilu_fisher_step(a, b, e, t, d)).clamp(t, END);
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
        }
        let mut side = 0i8;
        for _ in 0..100 {
            let fx = chord(x);
            if fx.abs() <= 1e-7 * d || hi - lo <= 4.0 * f64::EPSILON * hi {
                break;
            }
            if fx < 0.0 {
                lo = x;
                flo = fx;
                if side == -1 {
                    fhi *= 0.5;
                }
                side = -1;
            } else {
                hi = x;
                fhi = fx;
                if side == 1 {
                    flo *= 0.5;
                }
                side = 1;
            }
            x = (lo * fhi - hi * flo) / (fhi - flo);
            if !(x > lo && x < hi) {
                x = 0.5 * (lo + hi);
            }
        }
        t = x;
        out.push(t);
    }
}

/// Equal-distance samples of one quadrant of the superellipse
/// `(a cos^e t, b sin^e t)`, as `(cos t, sin t)` pairs from `t = 0` to `t = π/2`
/// (both ends included), neighbouring chords ≈ `d`.
///
/// Each half is walked from its own end (the curve from `t = 0` and the swapped
/// curve from `t = π/2`), as Pilu & Fisher do, so corners of small-`e` curves
/// are resolved to full precision.
pub fn superellipse_quadrant(a: f64, b: f64, e: f64, d: f64) -> Vec<(f64, f64)> {
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    let ga = walk_half(a, b, e, d, &mut ta);
    let gb = walk_half(b, a, e, d, &mut tb);
    let length = (ta.len() + tb.len() - 2) as f64 * d + ga + gb;
    let n = (length / d).round().max(1.0);
    // a quadrant of no length (a degenerate curve) keeps the asked spacing: a
    // spacing of 0 would walk it in a million steps
    let d2 = if length > 0.0 { length / n } else { d };
    walk_half(a, b, e, d2, &mut ta);
    walk_half(b, a, e, d2, &mut tb);
    let mut out: Vec<(f64, f64)> = ta.iter().map(|t| (t.cos(), t.sin())).collect();
    // from the B side, t' = π/2 − t: (cos t, sin t) = (sin t', cos t')
    let mut back: Vec<(f64, f64)> = tb.iter().map(|t| (t.sin(), t.cos())).collect();
    let la = out[out.len() - 1];
    let lb = back[back.len() - 1];
    let pa = se_point_cs(a, b, e, la);
    let pb = se_point_cs(a, b, e, lb);
    let mid_gap = ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt();
    if mid_gap < 0.5 * d2 && out.len() + back.len() > 2 {
        // merge the two closest samples: drop the later one of the longer side
        if out.len() >= back.len() && out.len() > 1 {
            out.pop();
        } else if back.len() > 1 {
            back.pop();
        }
    } else if mid_gap > 1.5 * d2 {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        out.push((h, h));
    }
    out.extend(back.iter().rev());
    out
}

/// Equal-distance samples around the whole superellipse as `(cos t, sin t)` pairs,
/// counter-clockwise from `t = 0`, each quadrant boundary once.
pub fn superellipse_ring(a: f64, b: f64, e: f64, d: f64) -> Vec<(f64, f64)> {
    let q = superellipse_quadrant(a, b, e, d);
    let n = q.len() - 1; // q[n] = (0, 1)
    let mut out = Vec::with_capacity(4 * n);
    out.extend(q[..n].iter().copied());
    out.extend(q[1..=n].iter().rev().map(|&(c, s)| (-c, s)));
    out.extend(q[..n].iter().map(|&(c, s)| (-c, -s)));
    out.extend(q[1..=n].iter().rev().map(|&(c, s)| (c, -s)));
    out
}

impl Superquadric {
    /// Pilu–Fisher equal-distance surface samples with outward unit normals, world frame.
    ///
    /// `spacing` (metres) is the distance between neighbours along meridians and rings;
    /// it is clamped to at least 1e-4 of the largest semi-axis.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// use sq_fit::Superquadric;
    /// let sq = Superquadric::new(Isometry3::identity(), Vector3::new(0.04, 0.04, 0.1), [0.2, 1.0])?;
    /// let s = sq.sample(0.005);
    /// assert!(s.len() > 500);
    /// # Ok::<(), sq_fit::Error>(())
    /// ```
    pub fn sample(&self, spacing: f64) -> Vec<SurfaceSample> {
        let mut out = Vec::new();
        self.sample_into(spacing, &mut out);
        out
    }

    /// [`Self::sample`] into a reused buffer (cleared first).
    pub fn sample_into(&self, spacing: f64, out: &mut Vec<SurfaceSample>) {
        out.clear();
        let (a, b, c) = (self.scale.x, self.scale.y, self.scale.z);
        let [e1, e2] = self.epsilon;
        let d = if spacing.is_finite() {
            spacing.max(1e-4 * self.scale.max())
        } else {
            self.scale.max()
        };
        let r = a.max(b);
        let etas = superellipse_quadrant(r, c, e1, d);
        let push = |out: &mut Vec<SurfaceSample>, eta: (f64, f64), om: (f64, f64)| {
            out.push(SurfaceSample {
                point: self.pose * self.local_point_cs(eta, om),
                normal: self.pose.rotation * self.local_normal_cs(eta, om),
            });
        };
        let n = etas.len() - 1; // etas[n] = (0, 1): the pole
        for (k, &eta) in etas[..n].iter().enumerate() {
            let f = spow(eta.0, e1);
            let ring = superellipse_ring(a * f, b * f, e2, d);
            for &om in &ring {
                push(out, eta, om);
                if k > 0 {
                    push(out, (eta.0, -eta.1), om);
                }
            }
        }
        push(out, (0.0, 1.0), (1.0, 0.0));
        push(out, (0.0, -1.0), (1.0, 0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn stats(v: &[f64]) -> (f64, f64) {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        (m, s)
    }

    #[test]
    fn superellipse_spacing_is_uniform_over_the_whole_range() {
        for e in [0.1, 0.2, 0.5, 1.0, 1.5, 1.9] {
            for (a, b) in [(1.0, 1.0), (1.0, 0.3), (0.2, 1.0)] {
                let d = 0.02;
                let ts = superellipse_ring(a, b, e, d);
                let pts: Vec<_> = ts.iter().map(|&t| se_point(a, b, e, t)).collect();
                let gaps: Vec<f64> = (0..pts.len())
                    .map(|i| {
                        let p = pts[i];
                        let q = pts[(i + 1) % pts.len()];
                        ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt()
                    })
                    .collect();
                let (m, s) = stats(&gaps);
                assert!(s / m <= 0.1, "e={e} a={a} b={b}: std/mean {}", s / m);
                assert!((m - d).abs() < 0.1 * d, "mean spacing {m}");
            }
        }
    }

    #[test]
    fn superquadric_samples_lie_on_surface_with_outward_normals() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.3, 0.1, -0.2),
            UnitQuaternion::from_euler_angles(0.4, 0.2, -1.0),
        );
        for e1 in [0.1, 0.6, 1.0, 1.9] {
            for e2 in [0.1, 1.0, 1.9] {
                let s = Superquadric::new(pose, Vector3::new(0.05, 0.03, 0.07), [e1, e2]).unwrap();
                let samples = s.sample(0.004);
                assert!(samples.len() > 100);
                for x in &samples {
                    assert!(s.radial_distance(&x.point).abs() < 1e-9);
                    // outward: a small step along the normal goes outside, against it inside
                    let out = x.point + x.normal.into_inner() * 1e-4;
                    let inn = x.point - x.normal.into_inner() * 1e-4;
                    assert!(s.inside_outside(&out) > 1.0 && s.inside_outside(&inn) < 1.0);
                    assert!((x.normal.norm() - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    /// A spacing far above the shape's size (the fuzzer's 9.2e17 m in a scene's
    /// `grasp_spacing`) gives the few samples of the whole shape: the gap to the
    /// quadrant's end once rounded to 0 and the walk took a million steps of 0.
    #[test]
    fn a_spacing_far_above_the_size_gives_a_handful_of_samples() {
        let s = Superquadric::new(
            Isometry3::identity(),
            Vector3::new(0.08, 0.047, 0.038),
            [0.19, 0.24],
        )
        .unwrap();
        for d in [1.0, 1e6, 922337203685477554.0, 1e300, f64::MAX] {
            let q = superellipse_quadrant(0.08, 0.038, 0.19, d);
            assert!(
                (2..=3).contains(&q.len()),
                "d {d}: {} quadrant samples",
                q.len()
            );
            let samples = s.sample(d);
            assert!(samples.len() <= 12, "d {d}: {} samples", samples.len());
            for x in &samples {
                assert!(s.radial_distance(&x.point).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn normals_match_gradient_of_inside_outside() {
        let s = Superquadric::new(
            Isometry3::identity(),
            Vector3::new(0.05, 0.03, 0.07),
            [0.7, 1.3],
        )
        .unwrap();
        for x in s.sample(0.01) {
            let h = 1e-7;
            let g = Vector3::new(
                s.inside_outside(&(x.point + Vector3::x() * h))
                    - s.inside_outside(&(x.point - Vector3::x() * h)),
                s.inside_outside(&(x.point + Vector3::y() * h))
                    - s.inside_outside(&(x.point - Vector3::y() * h)),
                s.inside_outside(&(x.point + Vector3::z() * h))
                    - s.inside_outside(&(x.point - Vector3::z() * h)),
            );
            if g.norm() > 1e-3 {
                assert!(g.normalize().dot(&x.normal) > 0.999, "{:?}", x.point);
            }
        }
    }
}
