//! The whole chain: cloud → object → (mirror) → superquadric.

use std::time::{Duration, Instant};

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};

use crate::cloud::{CloudOptions, Selector};
use crate::error::{Error, Result};
use crate::fit::{fit, view_rank, Fit, FitOptions, FitRequest, DIAMOND_START};
use crate::objects::{
    assess, survey, ImageSize, Quality, QualityLimits, SceneObject, Survey, SurveyOptions,
};
use crate::plane::Plane;
use crate::points::{frame_about, principal_axes};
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
    /// Objects farther than this from the camera (m) are not chosen by default
    /// and are not clutter ([`SurveyOptions::max_range`]).
    pub max_range: f64,
    /// The cloud's image size, if organized (for the border cut).
    pub image: Option<ImageSize>,
    /// Objects with fewer points are `few_points` (a warning).
    pub min_points: usize,
    /// The quality gate's thresholds.
    pub quality: QualityLimits,
    /// Go on with a fit the gate refuses (its refusals stay in
    /// [`Recovery::quality`]); off: such a fit is [`Error::NotWholeObject`].
    pub allow_partial: bool,
}

impl RecoverOptions {
    /// The survey these options run.
    pub fn survey_options(&self) -> SurveyOptions {
        let mut cloud = self.cloud.clone();
        cloud.find_table &= self.use_table;
        SurveyOptions {
            cloud,
            max_range: self.max_range,
            image: self.image,
            min_points: self.min_points,
        }
    }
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
            max_range: f64::INFINITY,
            image: None,
            min_points: SurveyOptions::default().min_points,
            quality: QualityLimits::default(),
            allow_partial: false,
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
    /// The chosen object's id ([`crate::objects`]).
    pub object_id: usize,
    /// For a `near` choice, the distance of the object's centroid from the point.
    pub near_distance: Option<f64>,
    /// The other clusters within range (clutter obstacles), by id.
    pub other_clusters: Vec<Vec<Point3<f64>>>,
    /// The ids of `other_clusters`.
    pub other_ids: Vec<usize>,
    /// Every object the survey found, by id (the chosen one too).
    pub objects: Vec<SceneObject>,
    /// The quality gate's verdict on the fit (with `allow_partial`, its
    /// refusals too).
    pub quality: Quality,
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
/// The object is the one `opts.select` chooses among those [`survey`] finds.
///
/// # Errors
/// Those of [`survey`], [`Survey::choose`] and [`fit`]: [`Error::EmptyCloud`],
/// [`Error::AllNonFinite`], [`Error::OnlyPlane`], [`Error::NoCluster`],
/// [`Error::NoSuchObject`], [`Error::NothingNear`], [`Error::TooFewPoints`],
/// [`Error::DegenerateCloud`], …; without a table, [`Error::FlatCluster`] if the
/// object's points lie flat on a plane; [`Error::NotWholeObject`] if the quality
/// gate refuses the fit and `allow_partial` is off.
pub fn recover(
    points: &[Point3<f64>],
    camera: Point3<f64>,
    opts: &RecoverOptions,
) -> Result<Recovery> {
    let t0 = Instant::now();
    let sv = survey(points, camera, &opts.survey_options())?;
    recover_in(&sv, camera, opts, t0)
}

/// [`recover`] on a survey already made (with [`RecoverOptions::survey_options`]);
/// `t0` is when it started (for the timings).
///
/// # Errors
/// As [`recover`].
pub fn recover_in(
    sv: &Survey,
    camera: Point3<f64>,
    opts: &RecoverOptions,
    t0: Instant,
) -> Result<Recovery> {
    let choice = sv.choose(opts.select)?;
    let (seg, objects) = (&sv.segmentation, &sv.objects);
    let table = seg.table.filter(|_| opts.use_table);
    let object = seg.clusters[choice.id].clone();
    let mut other_clusters = Vec::new();
    let mut other_ids = Vec::new();
    for (id, c) in seg.clusters.iter().enumerate() {
        if id != choice.id && !objects[id].flags.beyond_range {
            other_clusters.push(c.clone());
            other_ids.push(id);
        }
    }
    let t1 = Instant::now();
    let of = fit_object(&object, table, camera, opts)?;
    let quality = assess(
        &of.fit.stats,
        &objects[choice.id],
        opts.min_points,
        &opts.quality,
    );
    if !opts.allow_partial && !quality.refusals.is_empty() {
        let reasons: Vec<String> = quality.refusals.iter().map(|c| c.to_string()).collect();
        return Err(Error::NotWholeObject {
            id: choice.id,
            reasons: reasons.join("; "),
        });
    }
    let t3 = Instant::now();
    Ok(Recovery {
        fit: of.fit,
        table,
        object_points: object,
        fitted_points: of.fitted_points,
        symmetry_plane: of.symmetry_plane,
        symmetry_score: of.symmetry_score,
        object_id: choice.id,
        near_distance: choice.distance,
        other_clusters,
        other_ids,
        objects: objects.clone(),
        quality,
        dropped_nonfinite: seg.dropped_nonfinite,
        timings: Timings {
            preprocess: t1 - t0,
            symmetry: of.symmetry_time,
            fit: (t3 - t1).saturating_sub(of.symmetry_time),
            total: t3 - t0,
        },
    })
}

/// Fits every object of a survey ([`fit_object`] each, in parallel), on the
/// survey's table, with the quality gate's verdict on each (never an error:
/// the verdict says what is doubtful). `opts.select` is not used.
pub fn fit_objects(
    sv: &Survey,
    camera: Point3<f64>,
    opts: &RecoverOptions,
) -> Vec<Result<(ObjectFit, Quality)>> {
    use rayon::prelude::*;
    let table = sv.segmentation.table.filter(|_| opts.use_table);
    sv.segmentation
        .clusters
        .par_iter()
        .zip(&sv.objects)
        .map(|(points, o)| {
            let f = fit_object(points, table, camera, opts)?;
            let q = assess(&f.fit.stats, o, opts.min_points, &opts.quality);
            Ok((f, q))
        })
        .collect()
}

/// The fit of one object's points: [`fit_object`].
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectFit {
    /// The superquadric and its statistics.
    pub fit: Fit,
    /// The points the fit saw: observed plus mirrored.
    pub fitted_points: Vec<Point3<f64>>,
    /// The symmetry plane, if mirroring was kept.
    pub symmetry_plane: Option<Plane>,
    /// Violation share of the best symmetry plane, if searched.
    pub symmetry_score: Option<f64>,
    /// Time of the view's range image and the symmetry completion.
    pub symmetry_time: Duration,
}

/// Fits one object's points (a cluster of a survey) on `table`, as [`recover`]
/// does: mirroring, view ranking, the table constraint. No quality gate.
///
/// # Errors
/// Those of [`fit`]; without a table, [`Error::FlatCluster`] if the points lie
/// flat on a plane.
///
/// The fit is worked out in a frame the data define ([`FitFrame`]), so a rigid
/// motion of the points, the table and the camera moves the fit with them and
/// changes nothing else.
pub fn fit_object(
    object: &[Point3<f64>],
    table: Option<Plane>,
    camera: Point3<f64>,
    opts: &RecoverOptions,
) -> Result<ObjectFit> {
    let table = table.filter(|_| opts.use_table);
    let frame = FitFrame::of(object, table.as_ref(), &camera);
    let local: Vec<Point3<f64>> = object.iter().map(|p| frame.point(p)).collect();
    let mut f = fit_object_here(
        &local,
        table.map(|t| frame.plane(&t)),
        frame.point(&camera),
        opts,
    )?;
    f.fit.superquadric.pose = frame.to_input * f.fit.superquadric.pose;
    f.fitted_points = match f.symmetry_plane {
        None => object.to_vec(),
        Some(_) => f.fitted_points.iter().map(|p| frame.to_input * p).collect(),
    };
    f.symmetry_plane = f.symmetry_plane.map(|pl| frame.plane_back(&pl));
    Ok(f)
}

/// Grid the fit's frame rounds its coordinates to, m (2⁻³⁰ m, about a nanometre,
/// a millionth of the sensor's noise).
const FIT_GRID: f64 = 1.0 / (1u64 << 30) as f64;

/// Below this sine of the camera's elevation angle from the table's normal
/// (about 3°) the camera is taken to look straight down, and the frame's `x`
/// comes from the points' spread instead of the camera's direction.
const OVERHEAD: f64 = 0.05;

/// The frame a fit is worked out in, defined by the data alone: its origin at the
/// object's centroid, `z` the table's normal (without a table: towards the
/// camera), `x` towards the camera across `z` (a camera looking straight down,
/// or no table: the points' principal spread across `z`, signed by its third
/// moment). The inputs' coordinates in it are rounded to [`FIT_GRID`]: the same
/// scan in two frames then gives the same numbers bit for bit, not only to the
/// last digit, and the fit, whose many starts and iterations would amplify a last
/// digit's difference into another of its near-equal local minima (a mug is no
/// superquadric), gives the same shape.
#[derive(Clone, Copy, Debug)]
struct FitFrame {
    /// The fit's frame → the input's.
    to_input: Isometry3<f64>,
}

impl FitFrame {
    fn of(object: &[Point3<f64>], table: Option<&Plane>, camera: &Point3<f64>) -> Self {
        let n = object.len().max(1) as f64;
        let centre = Point3::from(object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n);
        let to_camera = camera - centre;
        let z = match table {
            Some(t) => t.normal,
            None => Unit::try_new(to_camera, 1e-12).unwrap_or_else(Vector3::z_axis),
        };
        let across = to_camera - z.into_inner() * to_camera.dot(&z);
        let axes = if table.is_some() && across.norm() > OVERHEAD * to_camera.norm() {
            let x = across.normalize();
            Matrix3::from_columns(&[x, z.cross(&x), z.into_inner()])
        } else {
            frame_about(object.iter(), &centre, &Vector3::zeros(), &z)
        };
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        Self {
            to_input: Isometry3::from_parts(Translation3::from(centre.coords), rotation),
        }
    }

    /// `p` (input frame) in the fit's frame, on the grid.
    fn point(&self, p: &Point3<f64>) -> Point3<f64> {
        self.to_input.inverse_transform_point(p).map(on_grid)
    }

    /// `plane` (input frame) in the fit's frame, on the grid; the table's own
    /// normal is the frame's `z` exactly.
    fn plane(&self, plane: &Plane) -> Plane {
        let local = self
            .to_input
            .rotation
            .inverse_transform_unit_vector(&plane.normal);
        let normal = if (local.into_inner() - Vector3::z()).norm() <= 1e-9 {
            Vector3::z_axis()
        } else {
            Unit::new_normalize(local.map(on_grid))
        };
        let offset = plane.offset - plane.normal.dot(&self.to_input.translation.vector);
        Plane {
            normal,
            offset: on_grid(offset),
        }
    }

    /// `plane` (the fit's frame) in the input's.
    fn plane_back(&self, plane: &Plane) -> Plane {
        let normal = self.to_input.rotation * plane.normal;
        Plane {
            normal,
            offset: plane.offset + normal.dot(&self.to_input.translation.vector),
        }
    }
}

#[inline]
fn on_grid(v: f64) -> f64 {
    (v / FIT_GRID).round() * FIT_GRID
}

/// [`fit_object`] in the frame the inputs are given in.
fn fit_object_here(
    object: &[Point3<f64>],
    table: Option<Plane>,
    camera: Point3<f64>,
    opts: &RecoverOptions,
) -> Result<ObjectFit> {
    let t1 = Instant::now();
    let table = table.filter(|_| opts.use_table);
    if table.is_none() {
        // without a table to rest on, a flat cluster is no solid (a bare table)
        if let Some(e) = flat_cluster(object, opts.cloud.plane_distance)? {
            return Err(e);
        }
    }
    let mirror = table.filter(|_| opts.mirror);
    // one range image of the object serves the symmetry search and the fit's ranking
    let view = (opts.visibility_ranking || mirror.is_some())
        .then(|| ViewCheck::new(object, camera, &opts.symmetry.view()));
    let (fitted, sym_plane, sym_score) = match (&mirror, &view) {
        (Some(tb), Some(v)) => {
            let c = complete_in_view(object, tb, v, &opts.symmetry);
            (c.points, c.plane, Some(c.score))
        }
        _ => (object.to_vec(), None, None),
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
            request = request.with_second(object);
        }
    }
    let fits = fit(&fitted, request)?;
    let mut f = fits.fit;
    let mut fitted = fitted;
    let mut sym_plane = sym_plane;
    if let (Some(plain), Some(v)) = (fits.second, &view) {
        // keep the completion only if it explains the view (the observed points) better
        let rank = |sq: &Superquadric| view_rank(sq, object, &fopts, v);
        if rank(&plain.superquadric) < rank(&f.superquadric) {
            f = plain;
            fitted = object.to_vec();
            sym_plane = None;
        }
    }
    Ok(ObjectFit {
        fit: f,
        fitted_points: fitted,
        symmetry_plane: sym_plane,
        symmetry_score: sym_score,
        symmetry_time: t2 - t1,
    })
}
