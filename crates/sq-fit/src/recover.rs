//! The whole chain: cloud → object → (mirror) → superquadric.

use std::time::{Duration, Instant};

use nalgebra::Point3;

use crate::cloud::{segment, CloudOptions, Selector};
use crate::error::{Error, Result};
use crate::fit::{fit, view_rank, Fit, FitOptions, FitRequest, DIAMOND_START};
use crate::plane::Plane;
use crate::points::principal_axes;
use crate::superquadric::Superquadric;
use crate::symmetry::{complete_in_view, SymmetryOptions};
use crate::view::ViewCheck;

/// Options of [`recover`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecoverOptions {
    /// Preprocessing and segmentation.
    pub cloud: CloudOptions,
    /// Which cluster is the object.
    pub select: Selector,
    /// Mirror the object about its best symmetry plane (needs a table).
    pub mirror: bool,
    /// Symmetry search.
    pub symmetry: SymmetryOptions,
    /// Look for a table and use it (segmentation, mirroring, resting constraint).
    /// Off: the whole cloud is clustered and the fit is unconstrained.
    pub use_table: bool,
    /// Rank fits by their consistency with the view ([`ViewCheck::violation`]): among
    /// the fit's starts, and, with `mirror`, between the fit of the observed points
    /// and the fit of the completed ones.
    pub visibility_ranking: bool,
    /// Keep the fit inside the object's silhouette ([`FitOptions::silhouette_weight`])
    /// also when no table was found. On by default: on one-sided views without a
    /// table it is what bounds the hidden side (on the study's 200 such views, seed
    /// 2026, it took the p90 Chamfer / longest semi-axis from 8 % to 3.5 %). Turn it
    /// off for a cloud segmented by someone else whose outline is their cut (a
    /// trimmed bottom, a clipped gable) rather than where the camera saw past the
    /// object. With a table, recover segments the object itself and exempts the
    /// band it cuts at the table ([`FitOptions::silhouette_band`]).
    pub silhouette_without_table: bool,
    /// The fit; its `table` is overwritten by the detected table when `use_table`.
    pub fit: FitOptions,
}

impl Default for RecoverOptions {
    fn default() -> Self {
        Self {
            cloud: CloudOptions::default(),
            select: Selector::Largest,
            mirror: true,
            symmetry: SymmetryOptions::default(),
            use_table: true,
            visibility_ranking: true,
            silhouette_without_table: true,
            fit: FitOptions::default(),
        }
    }
}

/// Wall-clock time of each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Non-finite removal, voxel grid, outliers, table, clusters.
    pub preprocess: Duration,
    /// The view's range image (for the symmetry search and the fit's ranking) and
    /// symmetry completion.
    pub symmetry: Duration,
    /// Superquadric fit.
    pub fit: Duration,
    /// Everything.
    pub total: Duration,
}

/// Result of [`recover`].
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// The superquadric and its fit statistics.
    pub fit: Fit,
    /// The table (normal up, toward the camera), if found and used.
    pub table: Option<Plane>,
    /// The object's observed points (after preprocessing).
    pub object_points: Vec<Point3<f64>>,
    /// The points the fit saw: observed plus mirrored.
    pub fitted_points: Vec<Point3<f64>>,
    /// The symmetry plane, if mirroring was done.
    pub symmetry_plane: Option<Plane>,
    /// Violation share of the best symmetry plane (lower is better), if searched.
    pub symmetry_score: Option<f64>,
    /// The other clusters (clutter obstacles), largest first.
    pub other_clusters: Vec<Vec<Point3<f64>>>,
    /// Non-finite input points dropped.
    pub dropped_nonfinite: usize,
    /// Stage timings.
    pub timings: Timings,
}

/// [`Error::FlatCluster`] if `points` lie flat on a plane: their RMS distance to
/// their least-squares plane is within half of `plane_distance` (the table's
/// thickness: sensor noise) and under 5 % of their narrower in-plane spread.
fn flat_cluster(points: &[Point3<f64>], plane_distance: f64) -> Result<Option<Error>> {
    let (_, _, vals) = principal_axes(points)?;
    let rms = vals[2].max(0.0).sqrt();
    if !(rms <= 0.5 * plane_distance && rms <= 0.05 * vals[1].max(0.0).sqrt()) {
        return Ok(None);
    }
    Ok(Some(Error::FlatCluster {
        points: points.len(),
        rms_mm: rms * 1e3,
    }))
}

/// Recovers the superquadric of one object from one depth view.
///
/// `points` are in any frame; `camera` is the sensor's optical centre in that frame.
///
/// # Errors
/// Those of [`segment`] and [`fit`]: [`Error::EmptyCloud`], [`Error::AllNonFinite`],
/// [`Error::OnlyPlane`], [`Error::NoCluster`], [`Error::TooFewPoints`],
/// [`Error::DegenerateCloud`], …; without a table, [`Error::FlatCluster`] if the
/// object's points lie flat on a plane.
pub fn recover(
    points: &[Point3<f64>],
    camera: Point3<f64>,
    opts: &RecoverOptions,
) -> Result<Recovery> {
    let t0 = Instant::now();
    let mut copts = opts.cloud.clone();
    copts.find_table &= opts.use_table;
    let mut seg = segment(points, camera, &copts)?;
    let pick = seg.select(opts.select).ok_or(Error::NoCluster)?;
    let object = seg.clusters.swap_remove(pick);
    // swap_remove moved the last cluster into `pick`: restore size order
    seg.clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
    let t1 = Instant::now();
    let table = seg.table.filter(|_| opts.use_table);
    if table.is_none() {
        // without a table to rest on, a flat cluster is no solid (a bare table)
        if let Some(e) = flat_cluster(&object, opts.cloud.plane_distance)? {
            return Err(e);
        }
    }
    let mirror = table.filter(|_| opts.mirror);
    // one range image of the object serves the symmetry search and the fit's ranking
    let view = (opts.visibility_ranking || mirror.is_some())
        .then(|| ViewCheck::new(&object, camera, &opts.symmetry.view()));
    let (fitted, sym_plane, sym_score) = match (&mirror, &view) {
        (Some(tb), Some(v)) => {
            let c = complete_in_view(&object, tb, v, &opts.symmetry);
            (c.points, c.plane, Some(c.score))
        }
        _ => (object.clone(), None, None),
    };
    let t2 = Instant::now();
    let mut fopts = opts.fit.clone();
    if opts.use_table {
        fopts.table = table;
    }
    fopts.silhouette_band = fopts.silhouette_band.max(2.0 * opts.cloud.plane_distance);
    if table.is_none() && !opts.silhouette_without_table {
        fopts.silhouette_weight = 0.0;
    }
    if table.is_none() && !fopts.starts.epsilon.contains(&DIAMOND_START) {
        fopts.starts.epsilon.push(DIAMOND_START);
    }
    let view = view.filter(|_| opts.visibility_ranking);
    let mut request = FitRequest::new(&fopts);
    if let Some(v) = &view {
        request = request.in_view(v);
        // the completion is a guess: with a view check, the fit of the observed
        // points alone competes with it (from the same screened starts)
        if sym_plane.is_some() {
            request = request.with_second(&object);
        }
    }
    let fits = fit(&fitted, request)?;
    let mut f = fits.fit;
    let mut fitted = fitted;
    let mut sym_plane = sym_plane;
    if let (Some(plain), Some(v)) = (fits.second, &view) {
        // keep the completion only if it explains the view (the observed points) better
        let rank = |sq: &Superquadric| view_rank(sq, &object, &fopts, v);
        if rank(&plain.superquadric) < rank(&f.superquadric) {
            f = plain;
            fitted = object.clone();
            sym_plane = None;
        }
    }
    let t3 = Instant::now();
    Ok(Recovery {
        fit: f,
        table,
        object_points: object,
        fitted_points: fitted,
        symmetry_plane: sym_plane,
        symmetry_score: sym_score,
        other_clusters: seg.clusters,
        dropped_nonfinite: seg.dropped_nonfinite,
        timings: Timings {
            preprocess: t1 - t0,
            symmetry: t2 - t1,
            fit: t3 - t2,
            total: t3 - t0,
        },
    })
}
