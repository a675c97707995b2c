//! Symmetry completion (Huamán Quispe et al. 2015, "Exploiting symmetries and
//! extrusions for grasping household objects"): infer the hidden side of an object
//! by mirroring its observed points about the best plane perpendicular to the table.
//!
//! Candidate planes are searched over angles (their normal is horizontal) and
//! offsets near the cluster. Each mirrored cloud is scored by visibility from the
//! camera: a mirrored point the camera would have seen — in front of the observed
//! surface, or where the camera saw past the object — is evidence against the plane;
//! a mirrored point behind the observed surface (in unseen space) is fine. The
//! plane with the smallest share of such violations wins, coarse then fine.

use nalgebra::{Point3, Unit, Vector3};

use crate::plane::Plane;
use crate::points::centroid;
/// The view the planes are scored against, defined in [`crate::view`]; still
/// named from here by callers that predate that module.
pub use crate::view::ViewCheck;
use crate::view::ViewOptions;

/// Options of [`complete`].
#[derive(Debug, Clone, PartialEq)]
pub struct SymmetryOptions {
    /// Coarse plane angles over [0, π).
    pub angles: usize,
    /// Coarse offsets over `offset_range`.
    pub offsets: usize,
    /// Offsets of the plane from the observed centroid, along its normal (pointing
    /// away from the camera), in units of the cluster's horizontal extent.
    pub offset_range: [f64; 2],
    /// Refinement rounds around the best coarse plane (each halves the steps).
    pub refine: usize,
    /// Range-image pixel size in multiples of the typical point spacing.
    pub pixel_scale: f64,
    /// Cells grown around observed pixels before calling a pixel "seen past".
    pub dilate: usize,
    /// A mirrored point closer to the camera than the observed surface by more than
    /// this (m) is a violation.
    pub depth_tolerance: f64,
    /// Points scored per candidate (a deterministic subset).
    pub max_points: usize,
    /// If the best plane's violation share exceeds this, nothing is mirrored.
    pub max_violation: f64,
}

impl Default for SymmetryOptions {
    fn default() -> Self {
        let view = ViewOptions::default();
        Self {
            angles: 12,
            offsets: 16,
            offset_range: [-0.25, 0.75],
            refine: 2,
            pixel_scale: view.pixel_scale,
            dilate: view.dilate,
            depth_tolerance: view.depth_tolerance,
            max_points: 256,
            max_violation: 0.25,
        }
    }
}

impl SymmetryOptions {
    /// The range image's options: the symmetry search scores its planes against
    /// the same image the fit is ranked by, so one [`ViewCheck`] serves both.
    pub fn view(&self) -> ViewOptions {
        ViewOptions {
            pixel_scale: self.pixel_scale,
            dilate: self.dilate,
            depth_tolerance: self.depth_tolerance,
        }
    }
}

/// Result of [`complete`].
#[derive(Debug, Clone, PartialEq)]
pub struct Completion {
    /// Observed points followed by their mirror images (observed only if no plane
    /// was good enough).
    pub points: Vec<Point3<f64>>,
    /// The symmetry plane used, if any.
    pub plane: Option<Plane>,
    /// Violation share of the best plane (0 = perfectly consistent with the view).
    pub score: f64,
    /// Candidate planes scored.
    pub candidates: usize,
}

/// Mirrors `points` (one object's observed cloud) about the best symmetry plane
/// perpendicular to `table`, judged from `camera`.
pub fn complete(
    points: &[Point3<f64>],
    table: &Plane,
    camera: Point3<f64>,
    opts: &SymmetryOptions,
) -> Completion {
    complete_in_view(
        points,
        table,
        &ViewCheck::new(points, camera, &opts.view()),
        opts,
    )
}

/// [`complete`] judged against `view`, the [`ViewCheck`] of `points` from the
/// camera built with the same `opts`: a caller that also ranks fits by the view
/// (as [`crate::recover`] does) builds its range image once.
pub fn complete_in_view(
    points: &[Point3<f64>],
    table: &Plane,
    view: &ViewCheck,
    opts: &SymmetryOptions,
) -> Completion {
    let camera = view.camera();
    let none = |score: f64, candidates: usize| Completion {
        points: points.to_vec(),
        plane: None,
        score,
        candidates,
    };
    if points.len() < 8 {
        return none(1.0, 0);
    }
    let Some(img) = view.image() else {
        return none(1.0, 0);
    };
    let up = table.normal.into_inner();
    let c0 = table.project(&centroid(points));
    let dir = table.project(&c0) - table.project(&camera);
    // the candidate planes' angles counted from the horizontal view direction, not
    // from an axis of the input's frame: a rigid motion of the input then moves the
    // candidates with it (a camera right above the object leaves only an input axis)
    let e1 = Unit::try_new(dir, 1e-9).map_or_else(
        || {
            let helper = if up.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            up.cross(&helper).normalize()
        },
        Unit::into_inner,
    );
    let e2 = up.cross(&e1);
    // horizontal extent
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in points {
        let d = p - c0;
        let (a, b) = (d.dot(&e1), d.dot(&e2));
        lo = [lo[0].min(a), lo[1].min(b)];
        hi = [hi[0].max(a), hi[1].max(b)];
    }
    let extent = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2))
        .sqrt()
        .max(1e-4);
    let step = (points.len() / opts.max_points.max(1)).max(1);
    let probe: Vec<Point3<f64>> = points.iter().step_by(step).copied().collect();
    let tol = opts.depth_tolerance;
    let mut candidates = 0usize;
    // Violations of the best plane so far: a candidate is only counted until it
    // has more, since only planes at least as good as the best change the outcome
    // (most candidates are far worse, so this skips most of the probes).
    let mut limit = usize::MAX;
    let mut score = |phi: f64, s: f64, limit: usize| -> (f64, Plane) {
        let mut m = e1 * phi.cos() + e2 * phi.sin();
        if m.dot(&dir) < 0.0 {
            m = -m;
        }
        let n = Unit::new_unchecked(m);
        let pl = Plane::from_point_normal(&(c0 + m * (s * extent)), n);
        let mut bad = 0usize;
        for p in &probe {
            if img.violates(&pl.reflect(p), tol) {
                bad += 1;
                if bad > limit {
                    break;
                }
            }
        }
        candidates += 1;
        (bad as f64 / probe.len() as f64, pl)
    };
    let na = opts.angles.max(1);
    let no = opts.offsets.max(2);
    let [s_lo, s_hi] = opts.offset_range;
    let mut da = std::f64::consts::PI / na as f64;
    let mut ds = (s_hi - s_lo) / (no - 1) as f64;
    let mut best = (f64::INFINITY, 0.0, 0.0, None);
    for i in 0..na {
        let phi = i as f64 * da;
        for j in 0..no {
            let s = s_lo + j as f64 * ds;
            let (sc, pl) = score(phi, s, limit);
            if sc < best.0 {
                best = (sc, phi, s, Some(pl));
                limit = (sc * probe.len() as f64).round() as usize;
            }
        }
    }
    for _ in 0..opts.refine {
        da *= 0.5;
        ds *= 0.5;
        let (_, phi0, s0, _) = best;
        // ties at equal score: keep the middle offset of the tied run
        let mut tied = Vec::new();
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                let (phi, s) = (phi0 + i as f64 * da, s0 + j as f64 * ds);
                let (sc, pl) = score(phi, s, limit);
                if sc < best.0 - 1e-12 {
                    best = (sc, phi, s, Some(pl));
                    limit = (sc * probe.len() as f64).round() as usize;
                    tied.clear();
                }
                if (sc - best.0).abs() <= 1e-12 && (phi - best.1).abs() < 1e-12 {
                    tied.push((s, pl));
                }
            }
        }
        if tied.len() > 1 {
            tied.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mid = tied[tied.len() / 2];
            best.2 = mid.0;
            best.3 = Some(mid.1);
        }
    }
    let (sc, _, _, pl) = best;
    match pl {
        Some(pl) if sc <= opts.max_violation => {
            let mut out = Vec::with_capacity(points.len() * 2);
            out.extend_from_slice(points);
            out.extend(points.iter().map(|p| pl.reflect(p)));
            Completion {
                points: out,
                plane: Some(pl),
                score: sc,
                candidates,
            }
        }
        _ => none(sc, candidates),
    }
}
