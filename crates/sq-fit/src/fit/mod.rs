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
//! re-weights the points. Several starts (principal-axis orders × exponent starts;
//! without a table also the axes of the points' normals, turned by 45° in each
//! plane, with the first exponent start) are screened on a subsample, and the
//! best (without a table: the best distinct shapes) are refined on all points used.
//!
//! One entry point, [`fit`], takes a [`FitRequest`]: the options, the view the
//! fit answers to (if any: it ranks the starts and bounds the silhouette) and,
//! optionally, a second point set refined from the same screened starts.
//!
//! This file holds the entry point and its public types (options, request,
//! result); the stages of the computation are submodules, lower layers first:
//! `model` (the unknowns and the per-point residual with its Jacobian), `loss`
//! (the robust cost), `terms` (silhouette probes, hidden extent, table contact),
//! `lm` (one Levenberg–Marquardt run and its score), `starts` (checks,
//! subsampling, initial frames, screening and refinement).

mod lm;
mod loss;
mod model;
mod starts;
mod terms;
#[cfg(test)]
mod tests;

use nalgebra::Point3;

use crate::error::Result;
use crate::plane::Plane;
use crate::superquadric::Superquadric;
use crate::view::ViewCheck;
use lm::Problem;
use model::State;
use terms::SILHOUETTE_PROBES;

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
    /// Points used to screen the starts (0: all); without a table at most 40,
    /// which pays for screening the normals' frames besides the spread's (see
    /// the fit's module notes in `starts.rs`).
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
    /// Weight (per point, 1/m² of deficit) of the penalty on extent of the points
    /// the shape does not reach: along each axis, `(spread − 2·size)₊²`, the
    /// spread taken between the 1 % quantiles of the points at each end. A convex
    /// shape spans its points, so the true one pays nothing; without it a robust
    /// loss settles on the majority of the points and leaves rims outside (a
    /// soup can's recessed lids made it 9 mm short). Used only without `table`, as
    /// `hidden_weight`; 0 turns it off.
    pub support_weight: f64,
    /// Weight of the silhouette term, relative to the whole data term (used when the
    /// fit is given a view, see [`FitRequest::view`]): probes spread over the surface,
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
            support_weight: SUPPORT_WEIGHT,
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

/// Default [`FitOptions::hidden_weight`]: 2 cm of unsupported extent cost as much as
/// every point lying 0.2 mm off the surface. Weak on purpose: on one-sided views
/// of curved shapes the data fix the hidden depth, and a stronger prior pulls it
/// to the visible spread. On the study's 200 views without a table (seed 2026,
/// silhouette and support terms on) 2e-4 gave a median Chamfer / longest
/// semi-axis of 1.2 % and a p90 of 3.5 %, 1e-4 0.95 % and 2.9 %, 5e-5 0.9 % and
/// 3.6 % (face-on boxes drift).
pub const HIDDEN_WEIGHT: f64 = 1e-4;

/// The exponent start [`crate::recover`] adds without a table: a diamond cross-section,
/// which the default starts leave to a box turned by 45° (and shrunk by √2) on
/// one-sided views; with a table, the contact and the silhouette already rank
/// them apart (the study's p90 is the same with it), and it costs a third more
/// screening.
pub const DIAMOND_START: [f64; 2] = [0.3, 1.7];

/// Default [`FitOptions::support_weight`]: 1 mm of deficit costs as much as every
/// point lying 1 mm off the surface (as the squared loss counts it).
pub const SUPPORT_WEIGHT: f64 = 1.0;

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

/// A fit request: see [`fit`].
#[derive(Clone, Copy)]
pub struct FitRequest<'a> {
    /// Options.
    pub options: &'a FitOptions,
    /// The view the fit answers to: its starts are ranked by the truncated
    /// residual score (in units of `inlier_distance²`) plus
    /// [`ViewCheck::violation`], and with [`FitOptions::silhouette_weight`] the
    /// shape is kept inside the view's silhouette. `None`: the score alone.
    pub view: Option<&'a ViewCheck>,
    /// A second point set refined from the starts screened on the first: the
    /// object's observed points, when the first set was completed by symmetry. A
    /// screened start has found the object's axes and its kind of shape, which
    /// the two sets share, and the screening is most of a fit's cost.
    pub second: Option<&'a [Point3<f64>]>,
}

impl<'a> FitRequest<'a> {
    /// The plain fit: ranked by the score alone, one point set.
    pub fn new(options: &'a FitOptions) -> Self {
        Self {
            options,
            view: None,
            second: None,
        }
    }

    /// Ranked against, and kept inside the silhouette of, `view`
    /// ([`FitRequest::view`]).
    pub fn in_view(self, view: &'a ViewCheck) -> Self {
        Self {
            view: Some(view),
            ..self
        }
    }

    /// Also refined on `points` ([`FitRequest::second`]).
    pub fn with_second(self, points: &'a [Point3<f64>]) -> Self {
        Self {
            second: Some(points),
            ..self
        }
    }
}

impl<'a> From<&'a FitOptions> for FitRequest<'a> {
    fn from(options: &'a FitOptions) -> Self {
        Self::new(options)
    }
}

/// The result of [`fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fits {
    /// The fit of the points.
    pub fit: Fit,
    /// The fit of [`FitRequest::second`], if it was given.
    pub second: Option<Fit>,
}

/// Fits a superquadric to `points` (world frame), as `request` asks: pass
/// `&FitOptions` for the plain fit, or a [`FitRequest`].
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::TooFewPoints`] (fewer than 11, the number of
/// parameters), [`Error::InvalidParameter`] (non-finite points or options),
/// [`Error::DegenerateCloud`] (collinear or coplanar points),
/// [`Error::FitFailed`] if no start yields a finite solution; for either set.
///
/// [`Error::EmptyCloud`]: crate::Error::EmptyCloud
/// [`Error::TooFewPoints`]: crate::Error::TooFewPoints
/// [`Error::InvalidParameter`]: crate::Error::InvalidParameter
/// [`Error::DegenerateCloud`]: crate::Error::DegenerateCloud
/// [`Error::FitFailed`]: crate::Error::FitFailed
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// use sq_fit::{fit::{fit, FitOptions}, Superquadric};
/// let truth = Superquadric::new(Isometry3::translation(0.1, 0.0, 0.5), Vector3::new(0.03, 0.05, 0.08), [0.4, 1.0])?;
/// let pts: Vec<_> = truth.sample(0.004).iter().map(|s| s.point).collect();
/// let f = fit(&pts, &FitOptions::default())?.fit;
/// assert!(f.stats.residual < 1e-3);
/// # Ok::<(), sq_fit::Error>(())
/// ```
pub fn fit<'a>(points: &[Point3<f64>], request: impl Into<FitRequest<'a>>) -> Result<Fits> {
    starts::fit_sets(points, &request.into())
}

/// How a fit in a view ([`FitRequest::view`]) ranks `sq` as a fit of `points`: the truncated residual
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
        support: true,
    };
    pr.score(&State::of(sq)) / opts.inlier_distance.powi(2).max(1e-300) + view.violation(sq)
}
