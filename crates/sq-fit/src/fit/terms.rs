//! The terms besides the points' residuals: the silhouette probes, the hidden
//! (unsupported) extent, the table contact.

use nalgebra::{Point3, Vector3};

use super::model::{State, Vec11};
use super::FitOptions;

use crate::plane::Plane;
use crate::view::ViewCheck;

/// The silhouette term's fixed surface points: a grid in the spherical-product
/// angles `(η, ω)`, off the axes (where a logarithm would be −∞), as the
/// logarithms of their |cos| and |sin| and their signs. On thin exponents the
/// points gather at edges and corners, which is where a shape leaves its
/// silhouette first. A grid, because the product's powers factor over it:
/// `|cos η|^ε1·|cos ω|^ε2` takes one exponential per row and one per column
/// instead of three per probe.
pub(super) struct ProbeGrid {
    /// Per row: `ln|cos η|`, `ln|sin η|`, sign of `sin η` (`cos η > 0`).
    rows: Vec<[f64; 3]>,
    /// Per column: `ln|cos ω|`, `ln|sin ω|`, signs of `cos ω` and `sin ω`.
    cols: Vec<[f64; 4]>,
}

/// Most columns of a [`ProbeGrid`].
const MAX_PROBE_COLS: usize = 16;

impl ProbeGrid {
    /// `rows` latitudes × `2·rows` longitudes.
    fn new(rows: usize) -> Self {
        use std::f64::consts::{FRAC_PI_2, PI};
        let m = rows as f64;
        Self {
            rows: (0..rows)
                .map(|i| {
                    let eta = -FRAC_PI_2 + PI * (i as f64 + 0.5) / m;
                    [eta.cos().ln(), eta.sin().abs().ln(), eta.sin().signum()]
                })
                .collect(),
            cols: (0..2 * rows)
                .map(|k| {
                    let omega = -PI + PI * (k as f64 + 0.5) / m;
                    let (co, so) = (omega.cos(), omega.sin());
                    [co.abs().ln(), so.abs().ln(), co.signum(), so.signum()]
                })
                .collect(),
        }
    }

    pub(super) fn len(&self) -> usize {
        self.rows.len() * self.cols.len()
    }
}

/// The probes of refinement and ranking: 8 × 16.
pub(super) static SILHOUETTE_PROBES: std::sync::LazyLock<ProbeGrid> =
    std::sync::LazyLock::new(|| ProbeGrid::new(MAX_PROBE_COLS / 2));

/// The probes of screening, 4 × 8: a screened start only has to rank, and on the
/// 100-point screening subsample 128 probes would cost more than the points.
pub(super) static SCREEN_PROBES: std::sync::LazyLock<ProbeGrid> =
    std::sync::LazyLock::new(|| ProbeGrid::new(4));

/// Spread (max − min) of the points along the state's axes.
fn spreads(points: &[Point3<f64>], s: &State) -> Vector3<f64> {
    let rt = s.rot.to_rotation_matrix().into_inner().transpose();
    let mut lo = Vector3::repeat(f64::MAX);
    let mut hi = Vector3::repeat(f64::MIN);
    for p in points {
        let q = rt * p.coords;
        lo = lo.inf(&q);
        hi = hi.sup(&q);
    }
    hi - lo
}

/// Unsupported extent per axis, `(2·size − spread)₊`.
pub(super) fn hidden_excess(points: &[Point3<f64>], s: &State) -> Vector3<f64> {
    let sp = spreads(points, s);
    Vector3::from_fn(|k, _| (2.0 * s.ln_s[k].exp() - sp[k]).max(0.0))
}

/// Share of the points left off each end of an axis before their spread bounds
/// the shape's size there from below ([`support_deficit`]): a few points past
/// the rest (an outlier the filters kept, a flying pixel) must not stretch it.
pub(super) const SUPPORT_TRIM: f64 = 0.01;

/// Extent of the points the shape does not reach, per axis: `(spread − 2·size)₊`
/// with the spread between the [`SUPPORT_TRIM`] quantiles of the points along
/// the state's axes. A convex shape spans at least the spread of any of its
/// surface's points, seen or not, so this never argues against the true shape;
/// it stops a robust loss from settling on the majority of the points (a can's
/// recessed lid, a bulging face) and leaving the rims beyond it outside.
pub(super) fn support_deficit(points: &[Point3<f64>], s: &State) -> Vector3<f64> {
    let n = points.len();
    if n == 0 {
        return Vector3::zeros();
    }
    let rt = s.rot.to_rotation_matrix().into_inner().transpose();
    let cut = ((n as f64 * SUPPORT_TRIM).floor() as usize).min((n - 1) / 2);
    let mut proj: Vec<f64> = Vec::with_capacity(n);
    Vector3::from_fn(|k, _| {
        proj.clear();
        let row = rt.row(k);
        proj.extend(points.iter().map(|p| row.dot(&p.coords.transpose())));
        let (_, lo, _) = proj.select_nth_unstable_by(cut, f64::total_cmp);
        let lo = *lo;
        let (_, hi, _) = proj.select_nth_unstable_by(n - 1 - cut, f64::total_cmp);
        (*hi - lo - 2.0 * s.ln_s[k].exp()).max(0.0)
    })
}

/// Table contact residual: height of the lowest point above the plane.
pub(super) fn table_gap(s: &State, plane: &Plane) -> f64 {
    let sq = s.sq();
    -sq.support(&-plane.normal) - plane.offset
}

/// [`table_gap`] and its gradient w.r.t. the step parameters. The support value is
/// a maximum over the surface, so (envelope theorem) its derivative w.r.t. pose and
/// sizes is that of the support point held fixed; only the exponents, which move the
/// point along the surface, take finite differences.
pub(super) fn table_gap_grad(s: &State, plane: &Plane) -> (f64, Vec11) {
    let sq = s.sq();
    let d = -plane.normal.into_inner();
    let m = s.rot.inverse_transform_vector(&d);
    let p = sq.local_support_point(&m).coords;
    let gap = -(d.dot(&s.t) + m.dot(&p)) - plane.offset;
    let rot = p.cross(&m);
    let mut j = Vec11::zeros();
    for i in 0..3 {
        j[i] = -m[i];
        j[3 + i] = -rot[i];
        j[6 + i] = -m[i] * p[i];
    }
    let h = 1e-6;
    for k in 0..2 {
        let mut d = Vec11::zeros();
        d[9 + k] = h;
        let sp = s.step(&d, f64::MIN, f64::MAX);
        d[9 + k] = -h;
        let sm = s.step(&d, f64::MIN, f64::MAX);
        j[9 + k] = (table_gap(&sp, plane) - table_gap(&sm, plane)) / (2.0 * h);
    }
    (gap, j)
}

/// Calls `f(r, ∂r/∂step)` for each probe of `grid` on `s` that lies outside the
/// silhouette of `view` (probes in the band above the table exempt).
pub(super) fn silhouette(
    view: &ViewCheck,
    grid: &ProbeGrid,
    opts: &FitOptions,
    s: &State,
    mut f: impl FnMut(f64, &Vec11),
) {
    let r = s.rot.to_rotation_matrix();
    let scale = s.ln_s.map(f64::exp);
    let [e1, e2] = s.e;
    let mut j = Vec11::zeros();
    let mut col_pow = [[0.0; 2]; MAX_PROBE_COLS];
    for (pw, c) in col_pow.iter_mut().zip(&grid.cols) {
        *pw = [c[2] * (e2 * c[0]).exp(), c[3] * (e2 * c[1]).exp()];
    }
    for row in &grid.rows {
        let (ln_cos_eta, ln_sin_eta) = (row[0], row[1]);
        let ce = (e1 * ln_cos_eta).exp();
        let z = row[2] * scale.z * (e1 * ln_sin_eta).exp();
        for (col, pw) in grid.cols.iter().zip(&col_pow) {
            let (ln_cos_omega, ln_sin_omega) = (col[0], col[1]);
            let q = Vector3::new(scale.x * ce * pw[0], scale.y * ce * pw[1], z);
            let p = Point3::from(s.t + r * q);
            if let Some(pl) = &opts.table {
                if pl.signed_distance(&p) < opts.silhouette_band {
                    continue;
                }
            }
            let Some((e, gp)) = view.silhouette_excess(&p) else {
                continue;
            };
            let dl = r.inverse_transform_vector(&gp);
            let rot = q.cross(&dl);
            for k in 0..3 {
                j[k] = dl[k];
                j[3 + k] = rot[k];
                j[6 + k] = dl[k] * q[k];
            }
            j[9] = dl.x * q.x * ln_cos_eta + dl.y * q.y * ln_cos_eta + dl.z * q.z * ln_sin_eta;
            j[10] = dl.x * q.x * ln_cos_omega + dl.y * q.y * ln_sin_omega;
            f(e, &j);
        }
    }
}
