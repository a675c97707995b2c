//! What a cloud holds: the table and every object on it, each with a stable id,
//! its measures and the flags that say whether it can be one whole object; the
//! choice of the object the user means ([`Survey::choose`]); and the quality
//! gate on a fit ([`assess`]).
//!
//! Ids are the clusters' order in [`Segmentation::clusters`]: by size (points
//! after preprocessing), ties by position in the cloud (the first point's index:
//! row-major pixel order in an organized cloud). They do not depend on the
//! frame the cloud is given in, nor on `max_range` (an object beyond it keeps its
//! id and is flagged), so `objects`, `fit --object` and a scene's `[object] id`
//! and clutter names (`object3`) all mean the same cluster.

use std::fmt;

use nalgebra::{Point2, Point3, Vector2, Vector3};

use crate::cloud::{segment, CloudOptions, Segmentation, Selector};
use crate::error::{invalid, Error, Result};
use crate::fit::FitStats;
use crate::plane::Plane;
use crate::points::{centroid, floor_i64, principal_axes};

type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// Width and height of an organized cloud (its points in row order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageSize {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// Options of [`survey`].
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyOptions {
    /// Preprocessing and segmentation.
    pub cloud: CloudOptions,
    /// Objects whose centroid is farther than this from the camera (m) are
    /// `beyond_range`: listed, never chosen by default, not clutter; the table
    /// is looked for within it.
    pub max_range: f64,
    /// The cloud's image size if it is organized (`width × height` points in row
    /// order), for [`ObjectFlags::cut_by_image_border`].
    pub image: Option<ImageSize>,
    /// Objects with fewer points (after preprocessing) are `few_points`.
    pub min_points: usize,
}

impl Default for SurveyOptions {
    fn default() -> Self {
        Self {
            cloud: CloudOptions::default(),
            max_range: f64::INFINITY,
            image: None,
            min_points: 100,
        }
    }
}

/// Flags of one object: each says why it may not be one whole, reachable object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ObjectFlags {
    /// Organized clouds: a share of its outline in the image above
    /// [`QualityLimits::max_border_share`] lies on the image border (the object
    /// goes on outside the view).
    pub cut_by_image_border: bool,
    /// Its centroid, projected onto the table, lies outside the seen table (more
    /// than 1 cm beyond the convex hull of the table's points).
    pub outside_table: bool,
    /// Its centroid is farther from the camera than `max_range`.
    pub beyond_range: bool,
    /// Fewer points than `min_points`.
    pub few_points: bool,
}

/// One object of a [`Survey`].
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Its id (its index in the survey).
    pub id: usize,
    /// Its points after preprocessing.
    pub points: usize,
    /// Centroid of its points.
    pub centroid: Point3<f64>,
    /// Extents of its points along their principal axes, longest first; with a
    /// table, the two in-plane principal extents and then the height above the
    /// table (so they do not depend on the frame).
    pub size: Vector3<f64>,
    /// Distance of the centroid from the camera (m).
    pub distance: f64,
    /// Organized clouds: the share of its image outline on the image border.
    pub border_share: Option<f64>,
    /// Its flags.
    pub flags: ObjectFlags,
}

/// Result of [`survey`].
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// The segmentation; `clusters[id]` are the points of object `id`.
    pub segmentation: Segmentation,
    /// Every object, by id.
    pub objects: Vec<SceneObject>,
    /// The options' range limit.
    pub max_range: f64,
}

/// The object [`Survey::choose`] picked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// Its id.
    pub id: usize,
    /// For [`Selector::NearestTo`]: the distance of its centroid from the point.
    pub distance: Option<f64>,
}

/// How far (m) beyond an object's bounding sphere a `near` point may lie and
/// still mean that object.
pub const NEAR_SLACK: f64 = 0.05;

/// Segments the cloud ([`segment`]) and describes every object found.
///
/// # Errors
/// Those of [`segment`]; [`Error::InvalidParameter`] for a `max_range` that is
/// not positive or an `image` whose size is not the number of points.
pub fn survey(points: &[Point3<f64>], camera: Point3<f64>, opts: &SurveyOptions) -> Result<Survey> {
    if opts.max_range.is_nan() || opts.max_range <= 0.0 {
        return Err(invalid("max_range", "must be > 0"));
    }
    if let Some(im) = opts.image {
        if im.width.checked_mul(im.height) != Some(points.len()) {
            return Err(invalid(
                "image",
                format!(
                    "{} × {} does not match the {} points of the cloud",
                    im.width,
                    im.height,
                    points.len()
                ),
            ));
        }
    }
    let mut copts = opts.cloud.clone();
    // the table is where the objects are, not the floor behind them
    copts.table_range = copts.table_range.min(opts.max_range);
    let seg = segment(points, camera, &copts)?;
    let hull = seg.table.map(|t| TableHull::new(&t, &seg.table_points));
    let borders = opts
        .image
        .map(|im| border_shares(points, im, &seg, &opts.cloud));
    let objects = seg
        .clusters
        .iter()
        .enumerate()
        .map(|(id, c)| {
            let cen = centroid(c);
            let size = extents(c, seg.table.as_ref());
            let distance = (cen - camera).norm();
            let border_share = borders.as_ref().map(|b| b[id]);
            let outside_table = hull
                .as_ref()
                .is_some_and(|h| h.outside(&cen, OUTSIDE_TABLE_SLACK));
            SceneObject {
                id,
                points: c.len(),
                centroid: cen,
                size,
                distance,
                border_share,
                flags: ObjectFlags {
                    cut_by_image_border: border_share
                        .is_some_and(|s| s > QualityLimits::default().max_border_share),
                    outside_table,
                    beyond_range: distance > opts.max_range,
                    few_points: c.len() < opts.min_points,
                },
            }
        })
        .collect();
    Ok(Survey {
        segmentation: seg,
        objects,
        max_range: opts.max_range,
    })
}

const OUTSIDE_TABLE_SLACK: f64 = 0.01;

impl Survey {
    /// The object `sel` means.
    ///
    /// [`Selector::Largest`] is the largest object within range;
    /// [`Selector::NearestTo`] the object whose centroid is nearest the point,
    /// among those within range, which the point must lie within
    /// [`NEAR_SLACK`] of the bounding sphere of; [`Selector::Id`] that object.
    ///
    /// # Errors
    /// [`Error::NoSuchObject`] (naming the ids there are), [`Error::NothingNear`]
    /// (naming the nearest and its distance), [`Error::BeyondRange`] for an id
    /// beyond `max_range`, [`Error::NoCluster`] if every object is beyond it.
    pub fn choose(&self, sel: Selector) -> Result<Choice> {
        let in_range = || self.objects.iter().filter(|o| !o.flags.beyond_range);
        match sel {
            Selector::Largest => in_range()
                .next()
                .map(|o| Choice {
                    id: o.id,
                    distance: None,
                })
                .ok_or(Error::NoCluster),
            Selector::Id(id) => {
                let o = self.objects.get(id).ok_or(Error::NoSuchObject {
                    id,
                    count: self.objects.len(),
                })?;
                if o.flags.beyond_range {
                    return Err(Error::BeyondRange {
                        id,
                        distance: o.distance,
                        max_range: self.max_range,
                    });
                }
                Ok(Choice { id, distance: None })
            }
            Selector::NearestTo(q) => {
                let (d, o) = in_range()
                    .map(|o| ((o.centroid - q).norm(), o))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .ok_or(Error::NoCluster)?;
                let radius = 0.5 * o.size.norm();
                if d > radius + NEAR_SLACK {
                    return Err(Error::NothingNear {
                        point: [q.x, q.y, q.z],
                        nearest: o.id,
                        distance: d,
                        radius,
                    });
                }
                Ok(Choice {
                    id: o.id,
                    distance: Some(d),
                })
            }
        }
    }
}

/// Extents along the principal axes (in the table plane and up, with a table).
fn extents(points: &[Point3<f64>], table: Option<&Plane>) -> Vector3<f64> {
    let span = |f: &dyn Fn(&Point3<f64>) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        (hi - lo).max(0.0)
    };
    match table {
        Some(t) => {
            let (u, v) = in_plane_basis(t);
            let flat: Vec<Point2<f64>> = points
                .iter()
                .map(|p| Point2::new(p.coords.dot(&u), p.coords.dot(&v)))
                .collect();
            let (a, b) = principal_2d(&flat);
            let h = span(&|p| t.signed_distance(p));
            let ea = span(&|p| p.coords.dot(&(u * a.x + v * a.y)));
            let eb = span(&|p| p.coords.dot(&(u * b.x + v * b.y)));
            Vector3::new(ea.max(eb), ea.min(eb), h)
        }
        None => match principal_axes(points) {
            Ok((_, axes, _)) => {
                let mut e: Vec<f64> = (0..3)
                    .map(|i| {
                        let a = axes.column(i).into_owned();
                        span(&|p| p.coords.dot(&a))
                    })
                    .collect();
                e.sort_by(|a, b| b.total_cmp(a));
                Vector3::new(e[0], e[1], e[2])
            }
            Err(_) => Vector3::zeros(),
        },
    }
}

/// Two unit vectors spanning the plane.
fn in_plane_basis(t: &Plane) -> (Vector3<f64>, Vector3<f64>) {
    let n = t.normal.into_inner();
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&seed).normalize();
    (u, n.cross(&u))
}

/// Principal directions of 2-D points (unit vectors, the major first).
pub fn principal_2d(points: &[Point2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let n = points.len().max(1) as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = p.coords - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let a = Vector2::new(angle.cos(), angle.sin());
    (a, Vector2::new(-a.y, a.x))
}

/// The convex hull of the table's points in the table plane.
struct TableHull {
    u: Vector3<f64>,
    v: Vector3<f64>,
    /// Counter-clockwise.
    hull: Vec<Point2<f64>>,
}

impl TableHull {
    fn new(t: &Plane, points: &[Point3<f64>]) -> Self {
        let (u, v) = in_plane_basis(t);
        let mut flat: Vec<Point2<f64>> = points
            .iter()
            .map(|p| Point2::new(p.coords.dot(&u), p.coords.dot(&v)))
            .collect();
        Self {
            u,
            v,
            hull: convex_hull_2d(&mut flat),
        }
    }

    /// `p` projected onto the plane lies more than `slack` outside the hull (a
    /// hull of under three points says nothing).
    fn outside(&self, p: &Point3<f64>, slack: f64) -> bool {
        if self.hull.len() < 3 {
            return false;
        }
        let q = Point2::new(p.coords.dot(&self.u), p.coords.dot(&self.v));
        let n = self.hull.len();
        (0..n).any(|i| {
            let a = self.hull[i];
            let b = self.hull[(i + 1) % n];
            let e = b - a;
            let len = e.norm();
            // signed distance to the right of the edge (outside, for a CCW hull)
            len > 0.0 && (e.y * (q.x - a.x) - e.x * (q.y - a.y)) / len > slack
        })
    }
}

/// Andrew's monotone chain; counter-clockwise, no collinear points.
fn convex_hull_2d(points: &mut [Point2<f64>]) -> Vec<Point2<f64>> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(points.len() / 4 + 8);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// For each cluster, the share of its image outline on the image border (2 px).
///
/// A pixel belongs to a cluster if a cluster point lies in its voxel-sized cell
/// or a neighbouring one; the outline is the cluster's pixels with a 4-neighbour
/// outside it.
fn border_shares(
    points: &[Point3<f64>],
    im: ImageSize,
    seg: &Segmentation,
    opts: &CloudOptions,
) -> Vec<f64> {
    let cell = opts.voxel_size.max(opts.cluster_tolerance * 0.5).max(1e-3);
    let key = |p: &Point3<f64>| {
        (
            floor_i64(p.x / cell),
            floor_i64(p.y / cell),
            floor_i64(p.z / cell),
        )
    };
    let mut owner: FxMap<(i64, i64, i64), u32> = FxMap::default();
    for (i, c) in seg.clusters.iter().enumerate() {
        for p in c {
            owner.entry(key(p)).or_insert(i as u32);
        }
    }
    let table = seg.table;
    let above = |p: &Point3<f64>| {
        table.is_none_or(|t| {
            let h = t.signed_distance(p);
            h > opts.min_height && h <= opts.max_height
        })
    };
    const NONE: u32 = u32::MAX;
    let label: Vec<u32> = points
        .iter()
        .map(|p| {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite() && above(p)) {
                return NONE;
            }
            let (x, y, z) = key(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(&c) = owner.get(&(x + dx, y + dy, z + dz)) {
                            return c;
                        }
                    }
                }
            }
            NONE
        })
        .collect();
    let (w, h) = (im.width, im.height);
    let mut outline = vec![0usize; seg.clusters.len()];
    let mut on_border = vec![0usize; seg.clusters.len()];
    for r in 0..h {
        for col in 0..w {
            let l = label[r * w + col];
            if l == NONE {
                continue;
            }
            let differs = |rr: usize, cc: usize| label[rr * w + cc] != l;
            let edge = r == 0
                || col == 0
                || r + 1 == h
                || col + 1 == w
                || differs(r - 1, col)
                || differs(r + 1, col)
                || differs(r, col - 1)
                || differs(r, col + 1);
            if edge {
                outline[l as usize] += 1;
                if r < 2 || col < 2 || r + 2 >= h || col + 2 >= w {
                    on_border[l as usize] += 1;
                }
            }
        }
    }
    outline
        .iter()
        .zip(&on_border)
        .map(|(&o, &b)| if o == 0 { 0.0 } else { b as f64 / o as f64 })
        .collect()
}

/// Thresholds of the quality gate ([`assess`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityLimits {
    /// A fit's RMS residual (m) above this refuses it: the points are not one
    /// superquadric (two objects, an object and its background).
    pub max_residual: f64,
    /// A residual above this is warned about.
    pub warn_residual: f64,
    /// An inlier share below this refuses the fit.
    pub min_inlier_share: f64,
    /// An inlier share below this is warned about.
    pub warn_inlier_share: f64,
    /// A share of the outline on the image border above this refuses the fit
    /// (the object goes on outside the view); any share above 0 is warned about.
    pub max_border_share: f64,
}

impl Default for QualityLimits {
    /// Fits of whole real objects have residuals of 2.5–4.5 mm and inlier
    /// shares of 0.85–0.9 (the milk carton, the mug, the demo's box); rendered
    /// YCB views up to 7.6 mm and down to 0.56, and the banana, which is whole
    /// but no superquadric, up to 15 mm and down to 0.18. The doubtful fits
    /// seen (an object with its background, a box cut by the image border) had
    /// 29–47 mm and 0.07–0.11.
    fn default() -> Self {
        Self {
            max_residual: 0.02,
            warn_residual: 0.008,
            min_inlier_share: 0.12,
            warn_inlier_share: 0.5,
            max_border_share: 0.05,
        }
    }
}

/// One reason to doubt that a fit is of one whole object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Concern {
    /// The fit's RMS residual (m) against the limit.
    Residual {
        /// The residual.
        value: f64,
        /// The limit it passed.
        limit: f64,
    },
    /// The fit's inlier share against the limit.
    InlierShare {
        /// The share.
        value: f64,
        /// The limit it fell below.
        limit: f64,
    },
    /// The share of the object's image outline on the image border.
    BorderCut {
        /// The share.
        value: f64,
        /// The limit it passed.
        limit: f64,
    },
    /// The object lies beyond the seen table.
    OutsideTable,
    /// A table was expected (the scene has one) but the cloud shows none: the
    /// object was fitted without resting on it.
    NoTableSeen,
    /// The object has few points.
    FewPoints {
        /// Its points.
        points: usize,
        /// The least expected.
        min: usize,
    },
}

impl Concern {
    /// A short stable name (the JSON forms' `measure`).
    pub fn name(&self) -> &'static str {
        match self {
            Concern::Residual { .. } => "residual",
            Concern::InlierShare { .. } => "inlier_share",
            Concern::BorderCut { .. } => "cut_by_image_border",
            Concern::OutsideTable => "outside_table",
            Concern::NoTableSeen => "no_table_seen",
            Concern::FewPoints { .. } => "few_points",
        }
    }
}

impl fmt::Display for Concern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Concern::Residual { value, limit } => write!(
                f,
                "residual {:.1} mm is above {:.1} mm",
                value * 1e3,
                limit * 1e3
            ),
            Concern::InlierShare { value, limit } => {
                write!(f, "inlier share {value:.3} is below {limit:.2}")
            }
            Concern::BorderCut { value, limit } => write!(
                f,
                "{:.0} % of its outline lies on the image border (cut_by_image_border above {:.0} %)",
                value * 1e2,
                limit * 1e2
            ),
            Concern::OutsideTable => write!(f, "its centre lies outside the seen table"),
            Concern::NoTableSeen => write!(
                f,
                "the cloud shows no table plane (a cloud segmented elsewhere?): the object was fitted without resting on the scene's table"
            ),
            Concern::FewPoints { points, min } => {
                write!(f, "it has {points} points, fewer than {min}")
            }
        }
    }
}

/// What the gate says of a fit: refusals (it is not one whole object) and milder
/// warnings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Quality {
    /// Reasons to refuse the fit.
    pub refusals: Vec<Concern>,
    /// Reasons to doubt it.
    pub warnings: Vec<Concern>,
}

/// The quality gate on the fit `stats` of `object` (with `min_points`, the
/// survey's few-points bound).
pub fn assess(
    stats: &FitStats,
    object: &SceneObject,
    min_points: usize,
    limits: &QualityLimits,
) -> Quality {
    let mut q = Quality::default();
    let residual = |limit| Concern::Residual {
        value: stats.residual,
        limit,
    };
    if stats.residual > limits.max_residual {
        q.refusals.push(residual(limits.max_residual));
    } else if stats.residual > limits.warn_residual {
        q.warnings.push(residual(limits.warn_residual));
    }
    let share = |limit| Concern::InlierShare {
        value: stats.inlier_share,
        limit,
    };
    if stats.inlier_share < limits.min_inlier_share {
        q.refusals.push(share(limits.min_inlier_share));
    } else if stats.inlier_share < limits.warn_inlier_share {
        q.warnings.push(share(limits.warn_inlier_share));
    }
    if let Some(b) = object.border_share {
        if b > limits.max_border_share {
            q.refusals.push(Concern::BorderCut {
                value: b,
                limit: limits.max_border_share,
            });
        } else if b > 0.0 {
            q.warnings.push(Concern::BorderCut {
                value: b,
                limit: 0.0,
            });
        }
    }
    if object.flags.outside_table {
        q.warnings.push(Concern::OutsideTable);
    }
    if object.flags.few_points {
        q.warnings.push(Concern::FewPoints {
            points: object.points,
            min: min_points,
        });
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_outside() {
        let mut pts: Vec<Point2<f64>> = (0..100)
            .map(|i| Point2::new((i % 10) as f64 * 0.1, (i / 10) as f64 * 0.1))
            .collect();
        let h = convex_hull_2d(&mut pts);
        assert_eq!(h.len(), 4, "{h:?}");
        let t = Plane::from_point_normal(&Point3::origin(), Vector3::z_axis());
        let pts3: Vec<Point3<f64>> = (0..100)
            .map(|i| Point3::new((i % 10) as f64 * 0.1, (i / 10) as f64 * 0.1, 0.0))
            .collect();
        let hull = TableHull::new(&t, &pts3);
        assert!(!hull.outside(&Point3::new(0.5, 0.5, 0.3), 0.01));
        assert!(!hull.outside(&Point3::new(0.905, 0.5, 0.3), 0.01));
        assert!(hull.outside(&Point3::new(0.95, 0.5, 0.3), 0.01));
        assert!(hull.outside(&Point3::new(0.5, -0.2, 0.0), 0.01));
    }
}
