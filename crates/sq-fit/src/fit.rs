//! Levenberg–Marquardt superquadric fit.
//!
//! Unknowns: pose (translation, rotation), semi-axes `a, b, c` (optimised as
//! logarithms, so they stay positive) and exponents `ε1, ε2` (kept in
//! `[EPS_MIN, EPS_MAX]` by projection). Each step linearises about the current pose:
//! `t ← t + R·τ`, `R ← R·exp([ρ]×)`, so the 11 × 11 normal equations are fixed-size
//! and the analytic Jacobian is expressed in the object frame.
//!
//! Costs: the radial distance `|q|·(1 − F^(−ε1/2))` (metres, the default) or the
//! Solina–Bajcsy volume-weighted `√(abc)·(F^ε1 − 1)`. A robust loss (Cauchy or
//! Huber, scale re-estimated from the median absolute residual in the first iterations)
//! re-weights the points. Several starts (principal-axis orders × exponent starts)
//! are screened on a subsample, and the best are refined on all points used.

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, SMatrix, SVector, SymmetricEigen, Translation3,
    UnitQuaternion, Vector3,
};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::plane::Plane;
use crate::superquadric::{LnF, Superquadric, EPS_MAX, EPS_MIN};
use crate::symmetry::ViewCheck;

type Vec11 = SVector<f64, 11>;
type Mat11 = SMatrix<f64, 11, 11>;

/// The residual minimised per point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Cost {
    /// Radial distance `|q|·(1 − F^(−ε1/2))`, metres (approximates the Euclidean distance).
    #[default]
    Radial,
    /// Solina & Bajcsy: `√(abc)·(F^ε1 − 1)` (volume-weighted inside–outside residual).
    SolinaBajcsy,
}

/// Robust loss applied to the residuals (iteratively re-weighted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Loss {
    /// Plain least squares.
    Squared,
    /// Huber: quadratic within `k·σ`, linear beyond.
    Huber,
    /// Cauchy (Lorentzian): `(kσ)²/2·ln(1 + (r/kσ)²)`; strong outlier rejection.
    #[default]
    Cauchy,
}

/// Robust weighting. `σ = max(min_sigma, 1.4826·median|r|)` in each of the first
/// `sigma_iters` iterations of an LM run, then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robust {
    /// The loss.
    pub loss: Loss,
    /// Loss width in units of σ.
    pub k: f64,
    /// Floor of σ, in residual units (metres for [`Cost::Radial`]).
    pub min_sigma: f64,
    /// Iterations of each LM run that re-estimate σ; then it is held, so the
    /// cost stops moving under LM and the tolerance can end the run (re-estimated
    /// every iteration, σ chases the fit and LM random-walks to its budget).
    pub sigma_iters: usize,
}

impl Default for Robust {
    fn default() -> Self {
        Self {
            loss: Loss::Cauchy,
            k: 2.5,
            min_sigma: 0.0005,
            sigma_iters: 5,
        }
    }
}

/// How the multistart is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Starts {
    /// Try each of the three principal axes as the superquadric's z axis (else only
    /// the first: the table normal if a table is given, else the smallest-spread axis).
    pub axis_orders: bool,
    /// Initial `[ε1, ε2]` of each start.
    pub epsilon: Vec<[f64; 2]>,
    /// Points used to screen the starts (0: all).
    pub screen_points: usize,
    /// Iterations of screening per start.
    pub screen_iters: usize,
    /// Starts refined on all points after screening.
    pub refine: usize,
}

impl Default for Starts {
    fn default() -> Self {
        Self {
            axis_orders: true,
            epsilon: vec![[1.0, 1.0], [0.3, 0.3]],
            screen_points: 100,
            screen_iters: 25,
            refine: 2,
        }
    }
}

/// Options of [`fit`]. The defaults work on real Kinect-like data (mm noise, a few
/// percent outliers, 2–20 cm objects).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Maximum LM iterations of each refined start.
    pub max_iters: usize,
    /// Residual minimised.
    pub cost: Cost,
    /// Robust loss.
    pub robust: Robust,
    /// Multistart set-up.
    pub starts: Starts,
    /// If given, the object rests on this plane (normal up): the superquadric's lowest
    /// point is pulled onto it, and its initial frame takes the plane normal as an axis.
    pub table: Option<Plane>,
    /// Weight of the table contact, relative to the whole data term.
    pub table_weight: f64,
    /// Weight (per point, 1/m² of excess) of the penalty on extent nothing
    /// supports: along each axis, `(2·size − spread of the points)₊²`. Where the
    /// view leaves a size undetermined (the hidden depth of a box seen from the
    /// front, with nothing mirrored to stand for its back), the data term is flat
    /// and LM drifts; this picks the smallest shape that explains the points.
    /// Used only without `table` (see the fit of a segmented cloud); 0 turns it off.
    pub hidden_weight: f64,
    /// Weight of the silhouette term, relative to the whole data term (used when the
    /// fit is given a view, see [`fit_ranked`]): probes spread over the surface,
    /// hidden side included, are pulled back inside the observed silhouette, in
    /// metres at their depth. A convex object projects inside its own silhouette,
    /// so what pokes out grew into space the camera saw past: the hidden depth of
    /// a box seen from above its front, which the points alone leave free. 0 turns
    /// it off.
    pub silhouette_weight: f64,
    /// Probes lower than this (m) above the table are exempt from the silhouette
    /// term: segmentation removes the object's points within the table's thickness,
    /// so its silhouette stops short of the table.
    pub silhouette_band: f64,
    /// At most this many points are used (a seeded random subset); 0: all.
    pub max_points: usize,
    /// Distance (m) under which a point counts as an inlier in [`FitStats`] and in the
    /// truncated score that ranks starts.
    pub inlier_distance: f64,
    /// Smallest semi-axis (m).
    pub min_size: f64,
    /// Relative cost decrease under which LM stops.
    pub tolerance: f64,
    /// Seed of the subsampling.
    pub seed: u64,
    /// Run starts on the rayon pool.
    pub parallel: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            max_iters: 40,
            cost: Cost::Radial,
            robust: Robust::default(),
            starts: Starts::default(),
            table: None,
            table_weight: 1.0,
            hidden_weight: HIDDEN_WEIGHT,
            silhouette_weight: 1.0,
            silhouette_band: 0.012,
            max_points: 350,
            inlier_distance: 0.004,
            min_size: 0.002,
            tolerance: 1e-4,
            seed: 0,
            parallel: true,
        }
    }
}

/// Statistics of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitStats {
    /// RMS radial distance (m) of the points used.
    pub residual: f64,
    /// Mean absolute radial distance (m) of the points used.
    pub mean_abs_distance: f64,
    /// Share of used points within [`FitOptions::inlier_distance`].
    pub inlier_share: f64,
    /// LM iterations summed over all starts, screening and refinement. The fit of
    /// the observed points that [`crate::recover`] runs beside a symmetry
    /// completion shares the completion's screening, and counts it.
    pub iterations: usize,
    /// Starts screened.
    pub starts: usize,
    /// Points used by the fit.
    pub points_used: usize,
    /// Distance (m) of the lowest point above the table (0 if resting; 0 without a table).
    pub table_gap: f64,
}

/// A fitted superquadric and its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The superquadric.
    pub superquadric: Superquadric,
    /// How well it fits.
    pub stats: FitStats,
}

/// LM state.
#[derive(Debug, Clone, Copy)]
struct State {
    rot: UnitQuaternion<f64>,
    t: Vector3<f64>,
    ln_s: Vector3<f64>,
    e: [f64; 2],
}

impl State {
    fn of(sq: &Superquadric) -> Self {
        Self {
            rot: sq.pose.rotation,
            t: sq.pose.translation.vector,
            ln_s: sq.scale.map(f64::ln),
            e: sq.epsilon,
        }
    }

    fn sq(&self) -> Superquadric {
        Superquadric {
            pose: Isometry3::from_parts(Translation3::from(self.t), self.rot),
            scale: self.ln_s.map(f64::exp),
            epsilon: self.e,
        }
    }

    fn step(&self, d: &Vec11, ln_min: f64, ln_max: f64) -> Self {
        let tau = Vector3::new(d[0], d[1], d[2]);
        let rho = Vector3::new(d[3], d[4], d[5]);
        Self {
            t: self.t + self.rot * tau,
            rot: self.rot * UnitQuaternion::from_scaled_axis(rho),
            ln_s: Vector3::new(d[6], d[7], d[8])
                .zip_map(&self.ln_s, |a, b| (a + b).clamp(ln_min, ln_max)),
            e: [
                (self.e[0] + d[9]).clamp(EPS_MIN, EPS_MAX),
                (self.e[1] + d[10]).clamp(EPS_MIN, EPS_MAX),
            ],
        }
    }
}

/// Precomputed per-state constants.
struct Eval {
    rt: Matrix3<f64>,
    t: Vector3<f64>,
    inv_s: Vector3<f64>,
    e1: f64,
    e2: f64,
    sqrt_abc: f64,
    cost: Cost,
}

impl Eval {
    fn new(s: &State, cost: Cost) -> Self {
        let scale = s.ln_s.map(f64::exp);
        Self {
            rt: s.rot.to_rotation_matrix().into_inner().transpose(),
            t: s.t,
            inv_s: scale.map(|v| 1.0 / v),
            e1: s.e[0],
            e2: s.e[1],
            sqrt_abc: (scale.x * scale.y * scale.z).sqrt(),
            cost,
        }
    }

    /// Residual of one point; with `jac`, also its gradient w.r.t. the 11 step
    /// parameters `[τ, ρ, ln a, ln b, ln c, ε1, ε2]`.
    #[inline(always)]
    fn residual(&self, p: &Point3<f64>, jac: Option<&mut Vec11>) -> f64 {
        const TINY: f64 = 1e-10;
        let q = self.rt * (p.coords - self.t);
        let (e1, e2) = (self.e1, self.e2);
        let l = LnF::new(&q, &self.inv_s, e1, e2, TINY);
        let (lx, ly, lf, ls, lg, lw) = (l.lx, l.ly, l.lf, l.ls, l.lg, l.lw);
        let (ax, ay, az) = (l.ax, l.ay, l.az);
        let qn = q.norm();
        let mut h = 0.0;
        let (r, dr_dlf, dr_de1_explicit, dr_dlnabc) = match self.cost {
            Cost::Radial => {
                h = (-0.5 * e1 * lf).exp();
                (qn * (1.0 - h), qn * 0.5 * e1 * h, qn * 0.5 * lf * h, 0.0)
            }
            Cost::SolinaBajcsy => {
                let pw = (e1 * lf).exp();
                let k = self.sqrt_abc;
                (
                    k * (pw - 1.0),
                    k * e1 * pw,
                    k * pw * lf,
                    0.5 * k * (pw - 1.0),
                )
            }
        };
        if let Some(j) = jac {
            let (wg, ww, su, sv) = (l.wg, l.ww, l.su, l.sv);
            let k1 = 2.0 / e1;
            let sgn = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
            // ∂lnF/∂q
            let gq = Vector3::new(
                wg * su * k1 * self.inv_s.x / ax * sgn(q.x),
                wg * sv * k1 * self.inv_s.y / ay * sgn(q.y),
                ww * k1 * self.inv_s.z / az * sgn(q.z),
            );
            let mut dq = gq * dr_dlf;
            if self.cost == Cost::Radial && qn > 0.0 {
                dq += q * ((1.0 - h) / qn);
            }
            let dlf_la = -wg * su * k1;
            let dlf_lb = -wg * sv * k1;
            let dlf_lc = -ww * k1;
            let dlf_e2 = wg / e1 * (ls - 2.0 / e2 * (su * lx + sv * ly));
            let dlf_e1 = -(wg * lg + ww * lw) / e1;
            let rot = dq.cross(&q);
            j[0] = -dq.x;
            j[1] = -dq.y;
            j[2] = -dq.z;
            j[3] = rot.x;
            j[4] = rot.y;
            j[5] = rot.z;
            j[6] = dr_dlf * dlf_la + dr_dlnabc;
            j[7] = dr_dlf * dlf_lb + dr_dlnabc;
            j[8] = dr_dlf * dlf_lc + dr_dlnabc;
            j[9] = dr_dlf * dlf_e1 + dr_de1_explicit;
            j[10] = dr_dlf * dlf_e2;
        }
        r
    }
}

/// `Σ ln xᵢ` over factors `xᵢ ≥ 1`, kept as the product's mantissa and binary
/// exponent: one logarithm per sum instead of one per term (the Cauchy cost is a
/// sum of logarithms, and a logarithm costs as much as the rest of its term).
/// The mantissa is renormalised into [1, 2) after every factor, so the product
/// cannot overflow; a non-finite factor makes the sum non-finite.
struct LnSum {
    mantissa: f64,
    exponent: i64,
    nonfinite: f64,
}

impl LnSum {
    fn new() -> Self {
        Self {
            mantissa: 1.0,
            exponent: 0,
            nonfinite: 0.0,
        }
    }

    #[inline]
    fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.nonfinite += x;
            return;
        }
        const EXP: u64 = 0x7ff << 52;
        let bits = (self.mantissa * x).to_bits();
        self.exponent += ((bits & EXP) >> 52) as i64 - 1023;
        self.mantissa = f64::from_bits((bits & !EXP) | (1023 << 52));
    }

    fn value(&self) -> f64 {
        self.mantissa.ln() + self.exponent as f64 * std::f64::consts::LN_2 + self.nonfinite
    }
}

/// The robust cost of a set of residuals, summed as they come.
struct CostSum {
    loss: Loss,
    k: f64,
    plain: f64,
    logs: LnSum,
}

impl CostSum {
    fn new(loss: Loss, k: f64) -> Self {
        Self {
            loss,
            k,
            plain: 0.0,
            logs: LnSum::new(),
        }
    }

    /// Adds `ρ(r)`; returns the IRLS weight of `r`.
    #[inline]
    fn add(&mut self, r: f64) -> f64 {
        match self.loss {
            Loss::Cauchy => {
                let x = 1.0 + (r / self.k).powi(2);
                self.logs.add(x);
                1.0 / x
            }
            l => {
                let (rho, w) = loss(l, r, self.k);
                self.plain += rho;
                w
            }
        }
    }

    fn value(&self) -> f64 {
        match self.loss {
            Loss::Cauchy => 0.5 * self.k * self.k * self.logs.value(),
            _ => self.plain,
        }
    }
}

#[inline]
fn loss(l: Loss, r: f64, k: f64) -> (f64, f64) {
    // (ρ(r), weight)
    match l {
        Loss::Squared => (0.5 * r * r, 1.0),
        Loss::Huber => {
            let a = r.abs();
            if a <= k {
                (0.5 * r * r, 1.0)
            } else {
                (k * a - 0.5 * k * k, k / a)
            }
        }
        Loss::Cauchy => {
            let z = (r / k).powi(2);
            (0.5 * k * k * (1.0 + z).ln(), 1.0 / (1.0 + z))
        }
    }
}

/// The silhouette term's fixed surface points: a grid in the spherical-product
/// angles `(η, ω)`, off the axes (where a logarithm would be −∞), as the
/// logarithms of their |cos| and |sin| and their signs. On thin exponents the
/// points gather at edges and corners, which is where a shape leaves its
/// silhouette first. A grid, because the product's powers factor over it:
/// `|cos η|^ε1·|cos ω|^ε2` takes one exponential per row and one per column
/// instead of three per probe.
struct ProbeGrid {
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

    fn len(&self) -> usize {
        self.rows.len() * self.cols.len()
    }
}

/// The probes of refinement and ranking: 8 × 16.
static SILHOUETTE_PROBES: std::sync::LazyLock<ProbeGrid> =
    std::sync::LazyLock::new(|| ProbeGrid::new(MAX_PROBE_COLS / 2));

/// The probes of screening, 4 × 8: a screened start only has to rank, and on the
/// 100-point screening subsample 128 probes would cost more than the points.
static SCREEN_PROBES: std::sync::LazyLock<ProbeGrid> =
    std::sync::LazyLock::new(|| ProbeGrid::new(4));

/// Default [`FitOptions::hidden_weight`]: 2 cm of unsupported extent cost as much as
/// every point lying 0.3 mm off the surface. Weak on purpose: on the synthetic study
/// (with tables, here switched on for every fit) 2e-4 cut the worst shape error from 45 % to 8 %
/// and the p90 from 1.7 % to 1.4 % of the longest semi-axis, while 2e-3 flattened
/// curved backs (median 0.6 % → 1.3 %).
pub const HIDDEN_WEIGHT: f64 = 2e-4;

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
fn hidden_excess(points: &[Point3<f64>], s: &State) -> Vector3<f64> {
    let sp = spreads(points, s);
    Vector3::from_fn(|k, _| (2.0 * s.ln_s[k].exp() - sp[k]).max(0.0))
}

/// Table contact residual: height of the lowest point above the plane.
fn table_gap(s: &State, plane: &Plane) -> f64 {
    let sq = s.sq();
    -sq.support(&-plane.normal) - plane.offset
}

/// [`table_gap`] and its gradient w.r.t. the step parameters. The support value is
/// a maximum over the surface, so (envelope theorem) its derivative w.r.t. pose and
/// sizes is that of the support point held fixed; only the exponents, which move the
/// point along the surface, take finite differences.
fn table_gap_grad(s: &State, plane: &Plane) -> (f64, Vec11) {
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

struct Problem<'a> {
    points: &'a [Point3<f64>],
    probes: &'a ProbeGrid,
    opts: &'a FitOptions,
    view: Option<&'a ViewCheck>,
    ln_min: f64,
    ln_max: f64,
}

struct LmOut {
    state: State,
    iters: usize,
}

/// One state's per-point residuals, Jacobian rows and |residuals| (reordered by σ's
/// median), and the silhouette probes' residuals and rows.
struct Lin {
    r: Vec<f64>,
    j: Vec<Vec11>,
    abs: Vec<f64>,
    sil: Vec<(f64, Vec11)>,
}

impl Lin {
    fn with_capacity(n: usize) -> Self {
        Self {
            r: Vec::with_capacity(n),
            j: Vec::with_capacity(n),
            abs: Vec::with_capacity(n),
            sil: Vec::new(),
        }
    }
}

impl Problem<'_> {
    fn sigma_of(&self, abs_res: &mut [f64]) -> f64 {
        if abs_res.is_empty() {
            return self.opts.robust.min_sigma;
        }
        let mid = abs_res.len() / 2;
        let (_, med, _) = abs_res.select_nth_unstable_by(mid, f64::total_cmp);
        (1.4826 * *med).max(self.opts.robust.min_sigma)
    }

    /// The hidden-extent weight in effect: none with a table, whose contact, the
    /// mirrored points and the silhouette already bound the shape (and whose
    /// occluded bottom the spread of the points would wrongly call unsupported).
    fn hidden_weight(&self) -> f64 {
        if self.opts.table.is_some() {
            0.0
        } else {
            self.opts.hidden_weight
        }
    }

    /// Per-probe weight of the silhouette term (0: off).
    fn silhouette_weight(&self) -> f64 {
        match self.view {
            Some(_) if self.opts.silhouette_weight > 0.0 => {
                self.opts.silhouette_weight * self.points.len() as f64 / self.probes.len() as f64
            }
            _ => 0.0,
        }
    }

    /// Calls `f(r, ∂r/∂step)` for each silhouette probe of `s` outside the silhouette.
    fn silhouette(&self, s: &State, mut f: impl FnMut(f64, &Vec11)) {
        let Some(view) = self.view else {
            return;
        };
        let r = s.rot.to_rotation_matrix();
        let scale = s.ln_s.map(f64::exp);
        let [e1, e2] = s.e;
        let mut j = Vec11::zeros();
        let grid = self.probes;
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
                if let Some(pl) = &self.opts.table {
                    if pl.signed_distance(&p) < self.opts.silhouette_band {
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

    fn table_weight(&self) -> f64 {
        self.opts.table_weight * self.points.len() as f64
    }

    /// Robust cost at `s` (loss width `k`), keeping each point's residual and
    /// Jacobian row in `out`: an accepted step's linearisation is the next
    /// iteration's, so each iteration evaluates the points once.
    fn linearize(&self, s: &State, k: f64, out: &mut Lin) -> f64 {
        let ev = Eval::new(s, self.opts.cost);
        out.r.clear();
        out.j.clear();
        out.abs.clear();
        let mut cost = CostSum::new(self.opts.robust.loss, k);
        let mut j = Vec11::zeros();
        for p in self.points {
            let r = ev.residual(p, Some(&mut j));
            out.r.push(r);
            out.j.push(j);
            out.abs.push(r.abs());
            cost.add(r);
        }
        let c = cost.value();
        // the terms besides the points: table contact, hidden extent, silhouette
        let mut extra = 0.0;
        if let Some(pl) = &self.opts.table {
            extra += 0.5 * self.table_weight() * table_gap(s, pl).powi(2);
        }
        if self.hidden_weight() > 0.0 {
            let w = self.hidden_weight() * self.points.len() as f64;
            extra += 0.5 * w * hidden_excess(self.points, s).norm_squared();
        }
        out.sil.clear();
        let ws = self.silhouette_weight();
        if ws > 0.0 {
            self.silhouette(s, |r, j| {
                extra += 0.5 * ws * r * r;
                out.sil.push((r, *j));
            });
        }
        c + extra
    }

    fn lm(&self, mut s: State, max_iters: usize, bufs: &mut [Lin; 2]) -> LmOut {
        let mut lambda = 1e-3;
        let mut iters = 0;
        let [cur, cand_lin] = bufs;
        // the current state's residuals (for σ) and Jacobian; replaced by accepted steps'
        self.linearize(&s, 1.0, cur);
        let mut sigma = 0.0;
        for _ in 0..max_iters {
            iters += 1;
            if iters <= self.opts.robust.sigma_iters.max(1) {
                sigma = self.sigma_of(&mut cur.abs);
            }
            let k = self.opts.robust.k * sigma;
            let mut h = Mat11::zeros();
            let mut g = Vec11::zeros();
            let mut cost = CostSum::new(self.opts.robust.loss, k);
            for (r, j) in cur.r.iter().zip(&cur.j) {
                let w = cost.add(*r);
                h.syger(w, j, j, 1.0);
                g.axpy(w * r, j, 1.0);
            }
            let mut c0 = cost.value();
            if let Some(pl) = &self.opts.table {
                let wt = self.table_weight();
                let (r0, jt) = table_gap_grad(&s, pl);
                c0 += 0.5 * wt * r0 * r0;
                h.syger(wt, &jt, &jt, 1.0);
                g.axpy(wt * r0, &jt, 1.0);
            }
            if self.hidden_weight() > 0.0 {
                // Gauss–Newton in the sizes; the spreads are held at this state's axes
                let w = self.hidden_weight() * self.points.len() as f64;
                let ex = hidden_excess(self.points, &s);
                for k in 0..3 {
                    if ex[k] > 0.0 {
                        let dk = 2.0 * s.ln_s[k].exp();
                        c0 += 0.5 * w * ex[k] * ex[k];
                        h[(6 + k, 6 + k)] += w * dk * dk;
                        g[6 + k] += w * ex[k] * dk;
                    }
                }
            }
            let ws = self.silhouette_weight();
            for (r, j) in &cur.sil {
                c0 += 0.5 * ws * r * r;
                h.syger(ws, j, j, 1.0);
                g.axpy(ws * r, j, 1.0);
            }
            let mut improved = false;
            let mut converged = false;
            for _ in 0..8 {
                let mut a = h;
                for i in 0..11 {
                    a[(i, i)] += lambda * (h[(i, i)] + 1e-12);
                }
                let Some(ch) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let d = -ch.solve(&g);
                let cand = s.step(&d, self.ln_min, self.ln_max);
                let c1 = self.linearize(&cand, k, cand_lin);
                if c1.is_finite() && c1 < c0 {
                    std::mem::swap(cur, cand_lin);
                    converged = (c0 - c1) <= self.opts.tolerance * c0;
                    s = cand;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = true;
                    break;
                }
                lambda *= 8.0;
            }
            if !improved || converged || lambda > 1e9 {
                break;
            }
        }
        LmOut { state: s, iters }
    }

    /// Truncated score for ranking: mean of min(d², τ²) over the points + table term.
    fn score(&self, s: &State) -> f64 {
        let ev = Eval::new(s, Cost::Radial);
        let tau2 = self.opts.inlier_distance.powi(2);
        let mut c = 0.0;
        for p in self.points {
            c += ev.residual(p, None).powi(2).min(tau2);
        }
        c /= self.points.len() as f64;
        if let Some(pl) = &self.opts.table {
            c += self.opts.table_weight * table_gap(s, pl).powi(2);
        }
        if self.hidden_weight() > 0.0 {
            c += self.hidden_weight() * hidden_excess(self.points, s).norm_squared();
        }
        if self.view.is_some() && self.opts.silhouette_weight > 0.0 {
            // the silhouette energy per point, as the data term counts it
            let mut e = 0.0;
            self.silhouette(s, |r, _| e += r * r);
            c += self.opts.silhouette_weight * e / self.probes.len() as f64;
        }
        c
    }
}

/// How [`fit_in_view`] ranks `sq` as a fit of `points`: the truncated residual
/// score with the table, hidden-extent and silhouette terms, in units of
/// `inlier_distance²`, plus [`ViewCheck::violation`]. [`crate::recover`] ranks the
/// fit of the completed view against that of the observed points with it.
pub(crate) fn view_rank(
    sq: &Superquadric,
    points: &[Point3<f64>],
    opts: &FitOptions,
    view: &ViewCheck,
) -> f64 {
    let pr = Problem {
        points,
        probes: &SILHOUETTE_PROBES,
        opts,
        view: Some(view),
        ln_min: f64::MIN,
        ln_max: f64::MAX,
    };
    pr.score(&State::of(sq)) / opts.inlier_distance.powi(2).max(1e-300) + view.violation(sq)
}

fn check_points(points: &[Point3<f64>]) -> Result<()> {
    if points.is_empty() {
        return Err(Error::EmptyCloud);
    }
    if points.len() < 11 {
        return Err(Error::TooFewPoints {
            got: points.len(),
            needed: 11,
        });
    }
    if let Some(p) = points
        .iter()
        .find(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(crate::error::invalid(
            "points",
            format!("non-finite point {p:?} (drop them first, e.g. with cloud::segment)"),
        ));
    }
    Ok(())
}

/// Centroid, and principal axes as columns sorted by descending spread; errors on
/// rank < 3.
pub(crate) fn principal_axes(
    points: &[Point3<f64>],
) -> Result<(Point3<f64>, Matrix3<f64>, Vector3<f64>)> {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    cov /= n;
    let eig = SymmetricEigen::new(cov);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let vals = Vector3::new(
        eig.eigenvalues[idx[0]],
        eig.eigenvalues[idx[1]],
        eig.eigenvalues[idx[2]],
    );
    let scale = vals[0].max(0.0);
    let tol = scale * 1e-9 + 1e-24;
    let rank = vals.iter().filter(|v| **v > tol).count();
    if rank < 3 {
        return Err(Error::DegenerateCloud { rank });
    }
    let mut axes = Matrix3::from_columns(&[
        eig.eigenvectors.column(idx[0]).into_owned(),
        eig.eigenvectors.column(idx[1]).into_owned(),
        eig.eigenvectors.column(idx[2]).into_owned(),
    ]);
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    Ok((Point3::from(mean), axes, vals))
}

/// The initial frame: columns are candidate axes (first = preferred z).
fn initial_frames(points: &[Point3<f64>], opts: &FitOptions) -> Result<Vec<Matrix3<f64>>> {
    let (_, axes, _) = principal_axes(points)?;
    // base: (x, y, z) right-handed with z the preferred "up"/thin axis
    let base = if let Some(pl) = &opts.table {
        let up = pl.normal.into_inner();
        // horizontal principal direction
        let helper = if up.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = up.cross(&helper).normalize();
        let v = up.cross(&u);
        let n = points.len() as f64;
        let m = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
        for p in points {
            let d = p.coords - m;
            let (a, b) = (d.dot(&u), d.dot(&v));
            suu += a * a;
            suv += a * b;
            svv += b * b;
        }
        let ang = 0.5 * (2.0 * suv).atan2(suu - svv);
        let x = u * ang.cos() + v * ang.sin();
        let y = up.cross(&x);
        Matrix3::from_columns(&[x, y, up])
    } else {
        // largest spread as x, then y, smallest as z
        axes
    };
    // A near-equal pair of spreads leaves the rotation within that pair's plane
    // undetermined (a square seen at 45° looks like a diamond to LM): add bases
    // rotated by 45° within each such pair.
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let spread = |v: &Vector3<f64>| {
        points
            .iter()
            .map(|p| (p.coords - mean).dot(v).powi(2))
            .sum::<f64>()
    };
    let cols = [
        base.column(0).into_owned(),
        base.column(1).into_owned(),
        base.column(2).into_owned(),
    ];
    let sp = cols.map(|c| spread(&c));
    let mut bases = vec![base];
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (i, j) in [(0usize, 1usize), (1, 2), (2, 0)] {
        if sp[i].max(sp[j]) < 1.5 * sp[i].min(sp[j]) {
            let mut c = cols;
            c[i] = (cols[i] + cols[j]) * h;
            c[j] = (cols[j] - cols[i]) * h;
            bases.push(Matrix3::from_columns(&c));
        }
    }
    let mut frames = Vec::new();
    for b in bases {
        let (x, y, z) = (
            b.column(0).into_owned(),
            b.column(1).into_owned(),
            b.column(2).into_owned(),
        );
        frames.push(b);
        if opts.starts.axis_orders {
            // z ← x and z ← y (cyclic permutations keep right-handedness)
            frames.push(Matrix3::from_columns(&[y, z, x]));
            frames.push(Matrix3::from_columns(&[z, x, y]));
        }
    }
    Ok(frames)
}

fn initial_state(
    points: &[Point3<f64>],
    frame: &Matrix3<f64>,
    eps: [f64; 2],
    opts: &FitOptions,
) -> State {
    let mut lo = Vector3::repeat(f64::MAX);
    let mut hi = Vector3::repeat(f64::MIN);
    for p in points {
        let l = frame.transpose() * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    if let Some(pl) = &opts.table {
        // extend down to the table along the frame axis most aligned with up
        let up_local = frame.transpose() * pl.normal.into_inner();
        let k = up_local.iamax();
        // table height in local coordinate k: points p with n·p = offset
        let table_k = pl.offset * up_local[k].signum();
        if up_local[k] > 0.0 {
            lo[k] = lo[k].min(table_k);
        } else {
            hi[k] = hi[k].max(table_k);
        }
    }
    let center_local = (lo + hi) * 0.5;
    let half = ((hi - lo) * 0.5).map(|v| v.max(opts.min_size));
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*frame));
    State {
        rot,
        t: frame * center_local,
        ln_s: half.map(f64::ln),
        e: eps,
    }
}

fn subsample(points: &[Point3<f64>], n: usize, seed: u64) -> Vec<Point3<f64>> {
    if n == 0 || points.len() <= n {
        return points.to_vec();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<u32> = (0..points.len() as u32).collect();
    for i in 0..n {
        let j = rng.random_range(i..idx.len());
        idx.swap(i, j);
    }
    idx[..n].iter().map(|&i| points[i as usize]).collect()
}

/// Fits a superquadric to `points` (world frame).
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::TooFewPoints`] (fewer than 11, the number of
/// parameters), [`Error::InvalidParameter`] (non-finite points or options),
/// [`Error::DegenerateCloud`] (collinear or coplanar points),
/// [`Error::FitFailed`] if no start yields a finite solution.
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// use sq_fit::{fit::{fit, FitOptions}, Superquadric};
/// let truth = Superquadric::new(Isometry3::translation(0.1, 0.0, 0.5), Vector3::new(0.03, 0.05, 0.08), [0.4, 1.0])?;
/// let pts: Vec<_> = truth.sample(0.004).iter().map(|s| s.point).collect();
/// let f = fit(&pts, &FitOptions::default())?;
/// assert!(f.stats.residual < 1e-3);
/// # Ok::<(), sq_fit::Error>(())
/// ```
pub fn fit(points: &[Point3<f64>], opts: &FitOptions) -> Result<Fit> {
    fit_ranked(points, opts, None)
}

/// [`fit`] against one observed view: starts are ranked by their truncated residual
/// score (in units of `inlier_distance²`) plus [`ViewCheck::violation`], and, with
/// [`FitOptions::silhouette_weight`], the fit keeps the shape inside the view's
/// silhouette.
///
/// # Errors
/// As [`fit`].
pub fn fit_in_view(points: &[Point3<f64>], opts: &FitOptions, view: &ViewCheck) -> Result<Fit> {
    fit_with(points, opts, Some(view), None)
}

/// [`fit`] with an extra penalty in the ranking of starts (e.g.
/// [`crate::symmetry::ViewCheck::violation`]): each start's rank is its truncated
/// residual score (in units of `inlier_distance²`) plus `penalty(sq)`.
///
/// # Errors
/// As [`fit`].
pub fn fit_ranked(
    points: &[Point3<f64>],
    opts: &FitOptions,
    penalty: Option<&(dyn Fn(&Superquadric) -> f64 + Sync)>,
) -> Result<Fit> {
    fit_with(points, opts, None, penalty)
}

/// The fit; the rank penalty is `penalty`, else the view's violation.
fn fit_with(
    points: &[Point3<f64>],
    opts: &FitOptions,
    view: Option<&ViewCheck>,
    penalty: Option<&(dyn Fn(&Superquadric) -> f64 + Sync)>,
) -> Result<Fit> {
    fit_sets(points, None, opts, view, penalty).map(|(f, _)| f)
}

/// [`fit_in_view`] of `points` and of `other` (the same object's observed points,
/// when `points` were completed by symmetry): the starts are screened once, on
/// `points`, and the best of them are refined on each set. A screened start has
/// found the object's axes and its kind of shape, which the two sets share; the
/// screening is most of a fit's cost.
///
/// # Errors
/// As [`fit`], for either set.
pub(crate) fn fit_pair_in_view(
    points: &[Point3<f64>],
    other: &[Point3<f64>],
    opts: &FitOptions,
    view: &ViewCheck,
) -> Result<(Fit, Fit)> {
    let (f, g) = fit_sets(points, Some(other), opts, Some(view), None)?;
    let g = g.ok_or_else(|| Error::FitFailed("the second set was not fitted".into()))?;
    Ok((f, g))
}

/// A point set prepared for refinement: its fitted subsample and the size bounds.
struct Prepared {
    used: Vec<Point3<f64>>,
    ln_min: f64,
    ln_max: f64,
}

fn prepare(points: &[Point3<f64>], opts: &FitOptions) -> Result<Prepared> {
    check_points(points)?;
    let used = subsample(points, opts.max_points, opts.seed);
    let (lo, hi) = used.iter().fold(
        (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN)),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    let diameter = (hi - lo).norm().max(opts.min_size);
    Ok(Prepared {
        used,
        ln_min: opts.min_size.ln(),
        ln_max: (2.0 * diameter).ln(),
    })
}

/// Screens the starts of `points`, refines the best on `points` (and on `other`).
fn fit_sets(
    points: &[Point3<f64>],
    other: Option<&[Point3<f64>]>,
    opts: &FitOptions,
    view: Option<&ViewCheck>,
    penalty: Option<&(dyn Fn(&Superquadric) -> f64 + Sync)>,
) -> Result<(Fit, Option<Fit>)> {
    if !(opts.min_size > 0.0 && opts.min_size.is_finite()) {
        return Err(crate::error::invalid("min_size", "must be finite and > 0"));
    }
    if opts.starts.epsilon.is_empty() {
        return Err(crate::error::invalid(
            "starts.epsilon",
            "needs at least one start",
        ));
    }
    let main = prepare(points, opts)?;
    let second = other.map(|o| prepare(o, opts)).transpose()?;
    let frames = initial_frames(&main.used, opts)?;
    let screen_pts = subsample(&main.used, opts.starts.screen_points, opts.seed ^ 0x5eed);
    let screen = Problem {
        points: &screen_pts,
        probes: &SCREEN_PROBES,
        opts,
        view,
        ln_min: main.ln_min,
        ln_max: main.ln_max,
    };
    let mut starts = Vec::new();
    for f in &frames {
        for &e in &opts.starts.epsilon {
            starts.push(initial_state(&main.used, f, e, opts));
        }
    }
    let n_starts = starts.len();
    let tau2 = opts.inlier_distance.powi(2).max(1e-300);
    let pen = |st: &State| match (penalty, view) {
        (Some(f), _) => f(&st.sq()),
        (None, Some(v)) => v.violation(&st.sq()),
        (None, None) => 0.0,
    };
    // the view's violation is a share, never negative: ranks can be pruned on the
    // score alone (a caller's penalty may be anything)
    let prune = penalty.is_none();
    let run_screen = |s: &State| {
        let n = screen.points.len();
        let mut bufs = [Lin::with_capacity(n), Lin::with_capacity(n)];
        let out = screen.lm(*s, opts.starts.screen_iters, &mut bufs);
        (screen.score(&out.state) / tau2, out)
    };
    let screened: Vec<(f64, LmOut)> = if opts.parallel {
        starts.par_iter().map(run_screen).collect()
    } else {
        starts.iter().map(run_screen).collect()
    };
    let screen_iters: usize = screened.iter().map(|s| s.1.iters).sum();
    let n_ref = opts.starts.refine.clamp(1, screened.len());
    let screened = lowest_ranks(screened, n_ref, prune, |o| pen(&o.state));
    let refine = |set: &Prepared, iterations: usize| -> Result<Fit> {
        let full = Problem {
            points: &set.used,
            probes: &SILHOUETTE_PROBES,
            opts,
            view,
            ln_min: set.ln_min,
            ln_max: set.ln_max,
        };
        let run_full = |s: &(f64, LmOut)| {
            let n = full.points.len();
            let mut bufs = [Lin::with_capacity(n), Lin::with_capacity(n)];
            let out = full.lm(s.1.state, opts.max_iters, &mut bufs);
            (full.score(&out.state) / tau2, out)
        };
        let refined: Vec<(f64, LmOut)> = if opts.parallel {
            screened.par_iter().map(run_full).collect()
        } else {
            screened.iter().map(run_full).collect()
        };
        let iterations = iterations + refined.iter().map(|s| s.1.iters).sum::<usize>();
        let finite: Vec<(f64, LmOut)> = refined.into_iter().filter(|s| s.0.is_finite()).collect();
        let best = lowest_ranks(finite, 1, prune, |o| pen(&o.state))
            .into_iter()
            .find(|s| s.0.is_finite())
            .ok_or_else(|| Error::FitFailed("no start converged to a finite solution".into()))?;
        let sq = best.1.state.sq();
        let stats = stats_of(&sq, &set.used, opts, iterations, n_starts);
        Ok(Fit {
            superquadric: sq,
            stats,
        })
    };
    let first = refine(&main, screen_iters)?;
    let second = second.map(|set| refine(&set, screen_iters)).transpose()?;
    Ok((first, second))
}

/// The `n` items of lowest rank, `score + penalty(item)`, ascending, each with its
/// rank. With `prune` (penalties known to be ≥ 0) the penalty, which costs more
/// than the score, is only evaluated while an item's score alone could still beat
/// the `n`-th best rank so far: the result is the same.
fn lowest_ranks<T>(
    mut items: Vec<(f64, T)>,
    n: usize,
    prune: bool,
    penalty: impl Fn(&T) -> f64,
) -> Vec<(f64, T)> {
    if prune {
        items.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let mut ranked: Vec<(f64, T)> = Vec::with_capacity(items.len());
    for (score, item) in items {
        if prune && ranked.len() >= n {
            // ranked is sorted: its n-th rank is the bar
            if score > ranked[n - 1].0 {
                break;
            }
        }
        let r = score + penalty(&item);
        let at = ranked.partition_point(|x| x.0.total_cmp(&r).is_le());
        ranked.insert(at, (r, item));
    }
    ranked.truncate(n);
    ranked
}

fn stats_of(
    sq: &Superquadric,
    pts: &[Point3<f64>],
    opts: &FitOptions,
    iterations: usize,
    starts: usize,
) -> FitStats {
    let mut ss = 0.0;
    let mut sa = 0.0;
    let mut inl = 0usize;
    for p in pts {
        let d = sq.radial_distance(p);
        ss += d * d;
        sa += d.abs();
        if d.abs() <= opts.inlier_distance {
            inl += 1;
        }
    }
    let n = pts.len() as f64;
    let table_gap = opts
        .table
        .as_ref()
        .map_or(0.0, |pl| -sq.support(&-pl.normal) - pl.offset);
    FitStats {
        residual: (ss / n).sqrt(),
        mean_abs_distance: sa / n,
        inlier_share: inl as f64 / n,
        iterations,
        starts,
        points_used: pts.len(),
        table_gap,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The surface samples of `sq` that face `camera`.
    fn seen_from(sq: &Superquadric, camera: Point3<f64>, spacing: f64) -> Vec<Point3<f64>> {
        sq.sample(spacing)
            .iter()
            .filter(|x| x.normal.dot(&(camera - x.point)) > 0.0)
            .map(|x| x.point)
            .collect()
    }

    fn truth(eps: [f64; 2]) -> Superquadric {
        Superquadric::new(
            Isometry3::from_parts(
                Translation3::new(0.2, -0.1, 0.7),
                UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2),
            ),
            Vector3::new(0.03, 0.05, 0.08),
            eps,
        )
        .unwrap()
    }

    #[test]
    fn table_gap_gradient_matches_finite_differences() {
        let plane = Plane {
            normal: nalgebra::Unit::new_normalize(Vector3::new(0.1, -0.2, 1.0)),
            offset: 0.3,
        };
        for e in [[0.3, 0.3], [1.0, 1.0], [1.6, 0.5]] {
            let s = State {
                rot: UnitQuaternion::from_euler_angles(0.5, -0.4, 0.9),
                t: Vector3::new(0.01, 0.02, 0.5),
                ln_s: Vector3::new(0.04f64.ln(), 0.03f64.ln(), 0.06f64.ln()),
                e,
            };
            let (g, j) = table_gap_grad(&s, &plane);
            assert!((g - table_gap(&s, &plane)).abs() < 1e-12);
            for i in 0..11 {
                let h = 1e-6;
                let mut d = Vec11::zeros();
                d[i] = h;
                let sp = s.step(&d, f64::MIN, f64::MAX);
                d[i] = -h;
                let sm = s.step(&d, f64::MIN, f64::MAX);
                let fd = (table_gap(&sp, &plane) - table_gap(&sm, &plane)) / (2.0 * h);
                assert!(
                    (fd - j[i]).abs() < 1e-5,
                    "eps {e:?} param {i}: {fd} vs {}",
                    j[i]
                );
            }
        }
    }

    #[test]
    fn silhouette_gradient_matches_finite_differences() {
        // the view: a thin box seen from above its front; the shape probed is
        // thicker, so its back pokes out of the silhouette
        let seen = Superquadric::new(
            Isometry3::translation(0.0, 0.0, 0.8),
            Vector3::new(0.08, 0.03, 0.1),
            [0.2, 0.2],
        )
        .unwrap();
        let camera = Point3::new(0.0, -0.6, 1.3);
        let pts = seen_from(&seen, camera, 0.003);
        let view = ViewCheck::new(&pts, camera, &crate::symmetry::SymmetryOptions::default());
        let opts = FitOptions::default();
        let pr = Problem {
            points: &pts,
            probes: &SILHOUETTE_PROBES,
            opts: &opts,
            view: Some(&view),
            ln_min: f64::MIN,
            ln_max: f64::MAX,
        };
        for e in [[0.3, 0.3], [1.0, 0.6]] {
            let s = State {
                rot: UnitQuaternion::from_euler_angles(0.05, -0.1, 0.2),
                t: Vector3::new(0.003, 0.02, 0.79),
                ln_s: Vector3::new(0.09f64.ln(), 0.08f64.ln(), 0.11f64.ln()),
                e,
            };
            let energy = |s: &State| {
                let mut c = 0.0;
                pr.silhouette(s, |r, _| c += 0.5 * r * r);
                c
            };
            let mut grad = Vec11::zeros();
            let mut n = 0;
            pr.silhouette(&s, |r, j| {
                grad.axpy(r, j, 1.0);
                n += 1;
            });
            assert!(n >= 5, "{n} probes outside");
            for i in 0..11 {
                let h = 1e-6;
                let mut d = Vec11::zeros();
                d[i] = h;
                let cp = energy(&s.step(&d, f64::MIN, f64::MAX));
                d[i] = -h;
                let cm = energy(&s.step(&d, f64::MIN, f64::MAX));
                let fd = (cp - cm) / (2.0 * h);
                assert!(
                    (fd - grad[i]).abs() <= 1e-3 * grad.amax() + 1e-9,
                    "eps {e:?} param {i}: analytic {} vs fd {fd}",
                    grad[i]
                );
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for cost in [Cost::Radial, Cost::SolinaBajcsy] {
            let s = State {
                rot: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
                t: Vector3::new(0.01, 0.02, 0.5),
                ln_s: Vector3::new(0.04f64.ln(), 0.03f64.ln(), 0.06f64.ln()),
                e: [0.7, 1.3],
            };
            let ev = Eval::new(&s, cost);
            for p in [
                Point3::new(0.05, 0.03, 0.52),
                Point3::new(-0.02, 0.06, 0.45),
                Point3::new(0.0, -0.01, 0.58),
            ] {
                let mut j = Vec11::zeros();
                ev.residual(&p, Some(&mut j));
                for i in 0..11 {
                    let h = 1e-6;
                    let mut d = Vec11::zeros();
                    d[i] = h;
                    let rp = Eval::new(&s.step(&d, -50.0, 50.0), cost).residual(&p, None);
                    d[i] = -h;
                    let rm = Eval::new(&s.step(&d, -50.0, 50.0), cost).residual(&p, None);
                    let num = (rp - rm) / (2.0 * h);
                    assert!(
                        (num - j[i]).abs() <= 1e-5 * (1.0 + num.abs()),
                        "{cost:?} param {i}: analytic {} numeric {num}",
                        j[i]
                    );
                }
            }
        }
    }

    #[test]
    fn recovers_clean_full_samples() {
        for eps in [[0.2, 0.2], [0.5, 1.0], [1.0, 1.0], [1.5, 0.3], [1.9, 1.9]] {
            let t = truth(eps);
            let pts: Vec<_> = t.sample(0.004).iter().map(|s| s.point).collect();
            let f = fit(&pts, &FitOptions::default()).unwrap();
            let est = f.superquadric;
            let cd = crate::chamfer_distance(
                &est.sample(0.002)
                    .iter()
                    .map(|s| s.point)
                    .collect::<Vec<_>>(),
                &t.sample(0.002).iter().map(|s| s.point).collect::<Vec<_>>(),
            );
            assert!(cd < 0.001, "{eps:?}: chamfer {cd} fit {:?}", est);
            assert!(f.stats.residual < 5e-4, "{eps:?} {:?}", f.stats);
            assert!(f.stats.inlier_share > 0.99);
        }
    }

    #[test]
    fn a_pair_is_fitted_from_one_screening() {
        // as recover uses it: a whole object, and the part of it one camera sees;
        // the starts screened on the first serve the second
        for eps in [[0.3, 0.3], [0.8, 1.0]] {
            let t = truth(eps);
            let camera = t.pose * Point3::new(0.3, -0.4, 0.25);
            let whole: Vec<Point3<f64>> = t.sample(0.003).iter().map(|s| s.point).collect();
            let seen = seen_from(&t, camera, 0.003);
            let view = ViewCheck::new(&seen, camera, &crate::symmetry::SymmetryOptions::default());
            let opts = FitOptions::default();
            let (fw, fs) = fit_pair_in_view(&whole, &seen, &opts, &view).unwrap();
            let truth_pts: Vec<Point3<f64>> = t.sample(0.002).iter().map(|s| s.point).collect();
            let cd = |f: &Fit| {
                let p: Vec<Point3<f64>> = f
                    .superquadric
                    .sample(0.002)
                    .iter()
                    .map(|s| s.point)
                    .collect();
                crate::chamfer_distance(&p, &truth_pts)
            };
            assert!(cd(&fw) < 0.001, "{eps:?}: {:?}", fw.superquadric);
            assert!(fs.stats.residual < 5e-4, "{eps:?}: {:?}", fs.stats);
            assert_eq!(fs.stats.points_used, opts.max_points.min(seen.len()));
            let alone = fit_in_view(&seen, &opts, &view).unwrap();
            assert!(
                fs.stats.residual <= 2.0 * alone.stats.residual + 2e-4,
                "{eps:?}: {:?} vs {:?}",
                fs.stats,
                alone.stats
            );
        }
    }

    #[test]
    fn solina_bajcsy_cost_also_recovers() {
        let t = truth([0.6, 0.8]);
        let pts: Vec<_> = t.sample(0.004).iter().map(|s| s.point).collect();
        let opts = FitOptions {
            cost: Cost::SolinaBajcsy,
            robust: Robust {
                min_sigma: 1e-9,
                ..Robust::default()
            },
            ..FitOptions::default()
        };
        let f = fit(&pts, &opts).unwrap();
        assert!(f.stats.residual < 1e-3, "{:?}", f);
    }

    #[test]
    fn table_constraint_puts_the_object_on_the_plane() {
        let t = Superquadric::new(
            Isometry3::translation(0.0, 0.0, 0.05),
            Vector3::new(0.04, 0.03, 0.05),
            [0.3, 0.3],
        )
        .unwrap();
        // only the top half is seen
        let pts: Vec<_> = t
            .sample(0.003)
            .iter()
            .map(|s| s.point)
            .filter(|p| p.z > 0.06)
            .collect();
        let table = Plane {
            normal: Vector3::z_axis(),
            offset: 0.0,
        };
        let f = fit(
            &pts,
            &FitOptions {
                table: Some(table),
                ..FitOptions::default()
            },
        )
        .unwrap();
        assert!(f.stats.table_gap.abs() < 2e-3, "{:?}", f.stats);
        assert!(
            (f.superquadric.scale.max() - 0.05).abs() < 0.005,
            "{:?}",
            f.superquadric
        );
    }

    #[test]
    fn log_sums_match_the_sum_of_logarithms() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // factors from 1 to 1e300: a plain product would overflow after two
        let xs: Vec<f64> = (0..2000)
            .map(|_| 10f64.powf(rng.random_range(0.0..300.0)))
            .collect();
        let mut s = LnSum::new();
        for x in &xs {
            s.add(*x);
        }
        let direct: f64 = xs.iter().map(|x| x.ln()).sum();
        assert!(
            (s.value() - direct).abs() <= 1e-12 * direct,
            "{} vs {direct}",
            s.value()
        );
        let mut one = LnSum::new();
        one.add(1.0);
        assert_eq!(one.value(), 0.0);
        for bad in [f64::INFINITY, f64::NAN] {
            let mut b = LnSum::new();
            b.add(2.0);
            b.add(bad);
            b.add(3.0);
            assert!(!b.value().is_finite());
        }
        // the Cauchy cost summed through it is the textbook one
        let (k, rs) = (0.003, [0.0, 1e-4, -0.002, 0.05, 3.0]);
        let mut c = CostSum::new(Loss::Cauchy, k);
        let ws: Vec<f64> = rs.iter().map(|r| c.add(*r)).collect();
        let direct: f64 = rs.iter().map(|r| loss(Loss::Cauchy, *r, k).0).sum();
        assert!((c.value() - direct).abs() <= 1e-12 * direct);
        for (w, r) in ws.iter().zip(rs) {
            assert_eq!(*w, loss(Loss::Cauchy, r, k).1);
        }
    }

    #[test]
    fn bad_inputs_give_clear_errors() {
        let o = FitOptions::default();
        assert_eq!(fit(&[], &o).unwrap_err(), Error::EmptyCloud);
        let few: Vec<_> = (0..5).map(|i| Point3::new(i as f64, 0.0, 1.0)).collect();
        assert!(matches!(
            fit(&few, &o),
            Err(Error::TooFewPoints { got: 5, .. })
        ));
        let line: Vec<_> = (0..50)
            .map(|i| Point3::new(i as f64 * 0.01, 0.0, 1.0))
            .collect();
        assert_eq!(
            fit(&line, &o).unwrap_err(),
            Error::DegenerateCloud { rank: 1 }
        );
        let plane: Vec<_> = (0..100)
            .map(|i| Point3::new((i % 10) as f64 * 0.01, (i / 10) as f64 * 0.01, 1.0))
            .collect();
        assert_eq!(
            fit(&plane, &o).unwrap_err(),
            Error::DegenerateCloud { rank: 2 }
        );
        let mut nan = plane.clone();
        nan[3].x = f64::NAN;
        assert!(matches!(fit(&nan, &o), Err(Error::InvalidParameter { .. })));
    }
}
