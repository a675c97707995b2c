//! Cloud preprocessing: non-finite removal, voxel grid, statistical outlier removal,
//! RANSAC table plane (normal toward the camera = "up"), Euclidean clustering of
//! what stands on the table, object selection.
//!
//! Works on organized clouds (pass the `width × height` points in row order, NaNs
//! included) and unorganized ones alike, in any frame, given the camera position
//! in that frame.

mod clusters;
mod filter;

use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use rand::{Rng, SeedableRng};

use crate::error::{invalid, Error, Result};
pub use crate::plane::Plane;
pub use crate::points::centroid;
use crate::points::principal_axes;
pub use clusters::euclidean_clusters;
use filter::finite;
pub use filter::{remove_statistical_outliers, voxel_downsample, voxel_downsample_where};

// FxHash (rustc's hasher): fast, and deterministic (no random state).
type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// Options of [`segment`]. Lengths in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudOptions {
    /// Voxel-grid cell size (0: no downsampling).
    pub voxel_size: f64,
    /// Points farther than this from the camera are ignored (a pass-through range
    /// filter, as PCL's tutorials use on `table_scene_mug_stereo_textured`).
    pub max_distance: f64,
    /// Neighbours of the statistical outlier filter (0: no filtering).
    pub outlier_neighbors: usize,
    /// A point is an outlier if its mean neighbour distance exceeds the cloud's
    /// mean by this many standard deviations.
    pub outlier_std_ratio: f64,
    /// The table is looked for only among points this close to the camera
    /// (what lies beyond is still clustered: a survey flags it as beyond range).
    pub table_range: f64,
    /// Look for a table plane at all.
    pub find_table: bool,
    /// A known table plane (normal up), e.g. from calibration: used instead of
    /// RANSAC when `find_table` is on.
    pub known_table: Option<Plane>,
    /// RANSAC inlier distance.
    pub plane_distance: f64,
    /// RANSAC hypotheses (an upper bound; it stops early once confident).
    pub plane_iterations: usize,
    /// Minimum share of the (downsampled) cloud on the plane.
    pub min_plane_share: f64,
    /// If set, the table normal must lie within `up_tolerance` (rad) of this direction.
    pub up_hint: Option<Unit<Vector3<f64>>>,
    /// Angular tolerance of `up_hint`.
    pub up_tolerance: f64,
    /// Points closer than this to the table belong to it.
    pub min_height: f64,
    /// Points higher than this above the table are ignored.
    pub max_height: f64,
    /// Clusters must reach down to within this height of the table ("stand on it");
    /// if none does, all clusters above the table are kept.
    pub support_gap: f64,
    /// Euclidean clustering distance.
    pub cluster_tolerance: f64,
    /// Smallest cluster kept.
    pub min_cluster_size: usize,
    /// Largest cluster kept.
    pub max_cluster_size: usize,
    /// RANSAC seed.
    pub seed: u64,
}

impl Default for CloudOptions {
    fn default() -> Self {
        Self {
            voxel_size: 0.004,
            max_distance: f64::INFINITY,
            table_range: f64::INFINITY,
            outlier_neighbors: 8,
            outlier_std_ratio: 2.0,
            find_table: true,
            known_table: None,
            plane_distance: 0.006,
            plane_iterations: 300,
            min_plane_share: 0.1,
            up_hint: None,
            up_tolerance: 0.5,
            min_height: 0.008,
            max_height: 0.6,
            support_gap: 0.04,
            cluster_tolerance: 0.012,
            min_cluster_size: 30,
            max_cluster_size: usize::MAX,
            seed: 0,
        }
    }
}

/// Result of [`segment`].
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The table, normal toward the camera, if one was found (and looked for).
    pub table: Option<Plane>,
    /// Clusters standing on the table (or of the whole cloud without a table),
    /// largest first.
    pub clusters: Vec<Vec<Point3<f64>>>,
    /// Non-finite points dropped.
    pub dropped_nonfinite: usize,
    /// Points after the voxel grid.
    pub downsampled: usize,
    /// Points removed by the outlier filter.
    pub outliers_removed: usize,
    /// Points on the table plane.
    pub table_inliers: usize,
    /// The table's points (after downsampling; empty without a table): where
    /// the table was seen, for what stands outside it.
    pub table_points: Vec<Point3<f64>>,
}

/// Which cluster is the object.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Selector {
    /// The largest cluster.
    #[default]
    Largest,
    /// The cluster whose centroid is nearest to this point.
    NearestTo(Point3<f64>),
    /// The cluster with this id (its index in [`Segmentation::clusters`]:
    /// largest first, ties by position in the cloud).
    Id(usize),
}

impl Selector {
    /// The choice an `id` or a `near` point makes (the id first: callers
    /// refuse both together), else the largest.
    pub fn of(id: Option<usize>, near: Option<[f64; 3]>) -> Self {
        match (id, near) {
            (Some(id), _) => Selector::Id(id),
            (None, Some(p)) => Selector::NearestTo(Point3::new(p[0], p[1], p[2])),
            (None, None) => Selector::Largest,
        }
    }
}

impl Segmentation {
    /// Index of the selected cluster, `None` if there is none.
    pub fn select(&self, sel: Selector) -> Option<usize> {
        match sel {
            Selector::Largest => (!self.clusters.is_empty()).then_some(0),
            Selector::NearestTo(q) => self
                .clusters
                .iter()
                .enumerate()
                .map(|(i, c)| ((centroid(c) - q).norm(), i))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|x| x.1),
            Selector::Id(i) => (i < self.clusters.len()).then_some(i),
        }
    }
}
/// Least-squares plane through points (normal = smallest principal axis).
fn plane_lsq(points: &[Point3<f64>]) -> Option<Plane> {
    let c = centroid(points);
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - c;
        cov += d * d.transpose();
    }
    let eig = SymmetricEigen::new(cov);
    let i = eig.eigenvalues.imin();
    let n = Unit::try_new(eig.eigenvectors.column(i).into_owned(), 1e-12)?;
    Some(Plane::from_point_normal(&c, n))
}

/// RANSAC plane with its normal oriented toward `camera`. Returns the plane refined
/// by least squares on its inliers and their count; `None` if no plane reaches
/// `min_inliers`.
pub fn ransac_plane(
    points: &[Point3<f64>],
    camera: &Point3<f64>,
    opts: &CloudOptions,
    min_inliers: usize,
) -> Option<(Plane, usize)> {
    if points.len() < 3 {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    // score on a fixed random subset for big clouds
    let probe: Vec<Point3<f64>> = if points.len() > 3000 {
        (0..3000)
            .map(|_| points[rng.random_range(0..points.len())])
            .collect()
    } else {
        points.to_vec()
    };
    let n = points.len();
    let mut best: Option<(Plane, usize)> = None;
    let mut needed = opts.plane_iterations;
    let mut it = 0;
    while it < needed.min(opts.plane_iterations) {
        it += 1;
        let a = points[rng.random_range(0..n)];
        let b = points[rng.random_range(0..n)];
        let c = points[rng.random_range(0..n)];
        let Some(nrm) = Unit::try_new((b - a).cross(&(c - a)), 1e-12) else {
            continue;
        };
        let mut pl = Plane::from_point_normal(&a, nrm);
        if pl.signed_distance(camera) < 0.0 {
            pl = pl.flipped();
        }
        if let Some(h) = &opts.up_hint {
            if pl.normal.dot(h).clamp(-1.0, 1.0).acos() > opts.up_tolerance {
                continue;
            }
        }
        let count = probe
            .iter()
            .filter(|p| pl.signed_distance(p).abs() <= opts.plane_distance)
            .count();
        if best.as_ref().is_none_or(|b| count > b.1) {
            best = Some((pl, count));
            // adaptive stop: 99 % confidence of one all-inlier sample
            let w = count as f64 / probe.len() as f64;
            let w3 = w * w * w;
            if w3 > 1e-9 && w3 < 1.0 {
                needed = ((0.01f64).ln() / (1.0 - w3).ln()).ceil() as usize;
            }
        }
    }
    let (pl, _) = best?;
    // refine twice on the inliers of the full cloud
    let mut pl = pl;
    let mut count = 0;
    for _ in 0..2 {
        let inl: Vec<Point3<f64>> = points
            .iter()
            .filter(|p| pl.signed_distance(p).abs() <= opts.plane_distance)
            .copied()
            .collect();
        count = inl.len();
        if inl.len() < 3 {
            return None;
        }
        let mut r = plane_lsq(&inl)?;
        if r.signed_distance(camera) < 0.0 {
            r = r.flipped();
        }
        pl = r;
    }
    (count >= min_inliers.max(3)).then_some((pl, count))
}
fn check(opts: &CloudOptions) -> Result<()> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !(opts.voxel_size.is_finite() && opts.voxel_size >= 0.0) {
        return Err(invalid("voxel_size", "must be finite and >= 0"));
    }
    if opts.max_distance.is_nan() || opts.max_distance <= 0.0 {
        return Err(invalid("max_distance", "must be > 0"));
    }
    if opts.table_range.is_nan() || opts.table_range <= 0.0 {
        return Err(invalid("table_range", "must be > 0"));
    }
    if !pos(opts.cluster_tolerance) {
        return Err(invalid("cluster_tolerance", "must be finite and > 0"));
    }
    if opts.find_table && !pos(opts.plane_distance) {
        return Err(invalid("plane_distance", "must be finite and > 0"));
    }
    Ok(())
}

/// Drops non-finite points, downsamples, removes outliers, finds the table and
/// clusters what stands on it.
///
/// If no acceptable table is found (or `find_table` is off) the whole filtered
/// cloud is clustered and `table` is `None`. A plane is accepted as the table only
/// if it holds `min_plane_share` of the points and at least `min_cluster_size`
/// points stand above it on the camera side (a face of a lone object has its
/// other faces behind it).
///
/// A plane that forms a cluster, with nothing above it and next to nothing behind
/// it (clusters of under 5 % of its points; a lone object's face has its other
/// faces there), is a bare table: [`Error::OnlyPlane`] (exactly coplanar points give
/// [`Error::DegenerateCloud`] instead).
///
/// # Errors
/// [`Error::EmptyCloud`], [`Error::AllNonFinite`], [`Error::InvalidParameter`] for
/// bad options or a non-finite camera, [`Error::OnlyPlane`] for a cloud of only the
/// table, [`Error::NoCluster`] if no cluster is left.
pub fn segment(
    points: &[Point3<f64>],
    camera: Point3<f64>,
    opts: &CloudOptions,
) -> Result<Segmentation> {
    check(opts)?;
    if !finite(&camera) {
        return Err(invalid("camera", "non-finite camera position"));
    }
    if points.is_empty() {
        return Err(Error::EmptyCloud);
    }
    let maxd2 = opts.max_distance * opts.max_distance;
    // a known table is in the same frame: the grid lies flat on it
    let up = opts
        .known_table
        .filter(|_| opts.find_table)
        .map(|t| t.normal.into_inner());
    let (down, dropped) =
        filter::voxel_downsample_seen_from(points, opts.voxel_size, &camera, up, |p| {
            (p - camera).norm_squared() <= maxd2
        });
    if dropped == points.len() {
        return Err(Error::AllNonFinite {
            count: points.len(),
        });
    }
    if down.is_empty() {
        return Err(Error::EmptyCloud);
    }
    let downsampled = down.len();
    let cluster = |pts: &[Point3<f64>]| {
        let f = remove_statistical_outliers(pts, opts.outlier_neighbors, opts.outlier_std_ratio);
        let removed = pts.len() - f.len();
        let c = euclidean_clusters(
            &f,
            opts.cluster_tolerance,
            opts.min_cluster_size,
            opts.max_cluster_size,
        );
        (c, removed)
    };
    let mut table = None;
    let mut table_inliers = 0;
    let mut table_points = Vec::new();
    let mut result = None;
    if opts.find_table {
        let min_in = (opts.min_plane_share * down.len() as f64).ceil() as usize;
        let found = match opts.known_table {
            Some(pl) => {
                let cnt = down
                    .iter()
                    .filter(|p| pl.signed_distance(p).abs() <= opts.plane_distance)
                    .count();
                Some((pl, cnt))
            }
            None if opts.table_range.is_finite() => {
                let r2 = opts.table_range * opts.table_range;
                let near: Vec<Point3<f64>> = down
                    .iter()
                    .filter(|p| (*p - camera).norm_squared() <= r2)
                    .copied()
                    .collect();
                let min_near = (opts.min_plane_share * near.len() as f64).ceil() as usize;
                ransac_plane(&near, &camera, opts, min_near)
            }
            None => ransac_plane(&down, &camera, opts, min_in),
        };
        if let Some((pl, cnt)) = found {
            let above: Vec<Point3<f64>> = down
                .iter()
                .filter(|p| {
                    let h = pl.signed_distance(p);
                    h > opts.min_height && h <= opts.max_height
                })
                .copied()
                .collect();
            let (cl, removed) = cluster(&above);
            // a table must carry something (a lone object's face carries nothing:
            // its other faces lie behind it)
            let carries = !cl.is_empty();
            let low = |c: &Vec<Point3<f64>>| {
                c.iter()
                    .map(|p| pl.signed_distance(p))
                    .fold(f64::INFINITY, f64::min)
                    <= opts.support_gap
            };
            // prefer what stands on it; keep everything above if nothing reaches down
            let standing: Vec<_> = if cl.iter().any(low) {
                cl.into_iter().filter(low).collect()
            } else {
                cl
            };
            if !carries {
                // nothing stands on the plane; a lone object's face has its other
                // faces behind it, a bare table has nothing off the plane at all
                let behind: Vec<Point3<f64>> = down
                    .iter()
                    .filter(|p| {
                        let h = pl.signed_distance(p);
                        h < -opts.min_height && h >= -opts.max_height
                    })
                    .copied()
                    .collect();
                let on: Vec<Point3<f64>> = down
                    .iter()
                    .filter(|p| pl.signed_distance(p).abs() <= opts.plane_distance)
                    .copied()
                    .collect();
                // (a real table's edge may show a little below it; too few or too
                // sparse points on the plane are no table)
                let behind_n: usize = cluster(&behind).0.iter().map(Vec::len).sum();
                if behind_n * 20 < on.len() && !cluster(&on).0.is_empty() {
                    // exactly coplanar (or collinear) points keep their own error
                    principal_axes(&down)?;
                    return Err(Error::OnlyPlane {
                        on_plane: cnt,
                        points: down.len(),
                    });
                }
            }
            if carries || opts.known_table.is_some() {
                table = Some(pl);
                table_inliers = cnt;
                table_points = down
                    .iter()
                    .filter(|p| pl.signed_distance(p).abs() <= opts.plane_distance)
                    .copied()
                    .collect();
                result = Some((standing, removed));
            }
        }
    }
    let (clusters, outliers_removed) = match result {
        Some(r) => r,
        None => cluster(&down),
    };
    if clusters.is_empty() {
        return Err(Error::NoCluster);
    }
    Ok(Segmentation {
        table,
        clusters,
        dropped_nonfinite: dropped,
        downsampled,
        outliers_removed,
        table_inliers,
        table_points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn scene(seed: u64) -> (Vec<Point3<f64>>, Point3<f64>) {
        // table z = 0, two boxes on it, camera up and to the side; frame rotated so
        // "up" is not an axis
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::new();
        for _ in 0..6000 {
            pts.push(Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.001..0.001),
            ));
        }
        let mut cube = |c: Vector3<f64>, h: f64, n: usize| {
            for _ in 0..n {
                let p = Vector3::new(
                    rng.random_range(-h..h),
                    rng.random_range(-h..h),
                    rng.random_range(0.0..2.0 * h),
                );
                // push to the box surface (top or a side)
                let mut q = p;
                match rng.random_range(0..3) {
                    0 => q.z = 2.0 * h,
                    1 => q.x = h,
                    _ => q.y = -h,
                }
                pts.push(Point3::from(c + q));
            }
        };
        cube(Vector3::new(0.05, 0.0, 0.0), 0.04, 1500);
        cube(Vector3::new(-0.15, 0.1, 0.0), 0.02, 400);
        let rot = nalgebra::Rotation3::from_euler_angles(1.0, 0.3, -0.5);
        let cam = rot * Point3::new(0.6, -0.6, 0.7);
        (pts.iter().map(|p| rot * p).collect(), cam)
    }
    #[test]
    fn finds_table_and_clusters_in_any_frame() {
        let (mut pts, cam) = scene(1);
        pts.push(Point3::new(f64::NAN, 0.0, 0.0));
        pts.push(Point3::new(0.0, f64::INFINITY, 0.0));
        let s = segment(&pts, cam, &CloudOptions::default()).unwrap();
        assert_eq!(s.dropped_nonfinite, 2);
        let t = s.table.unwrap();
        let up = nalgebra::Rotation3::from_euler_angles(1.0, 0.3, -0.5) * Vector3::z();
        assert!(t.normal.dot(&up) > 0.999, "{t:?}");
        assert_eq!(
            s.clusters.len(),
            2,
            "{:?}",
            s.clusters.iter().map(|c| c.len()).collect::<Vec<_>>()
        );
        assert!(s.clusters[0].len() > s.clusters[1].len());
        let big = s.select(Selector::Largest).unwrap();
        let small = s
            .select(Selector::NearestTo(centroid(&s.clusters[1])))
            .unwrap();
        assert_eq!((big, small), (0, 1));
    }

    #[test]
    fn lone_object_has_no_table() {
        let (pts, cam) = scene(2);
        let rot = nalgebra::Rotation3::from_euler_angles(1.0, 0.3, -0.5);
        let box_only: Vec<_> = pts
            .into_iter()
            .filter(|p| (rot.inverse() * p).z > 0.005)
            .collect();
        let s = segment(&box_only, cam, &CloudOptions::default()).unwrap();
        assert!(s.table.is_none());
        assert_eq!(s.clusters.len(), 2);
    }

    #[test]
    fn bad_clouds_give_errors() {
        let o = CloudOptions::default();
        assert_eq!(
            segment(&[], Point3::origin(), &o).unwrap_err(),
            Error::EmptyCloud
        );
        let nan = vec![Point3::new(f64::NAN, 0.0, 0.0); 10];
        assert_eq!(
            segment(&nan, Point3::origin(), &o).unwrap_err(),
            Error::AllNonFinite { count: 10 }
        );
        // a bare plane: the plane is found but nothing stands on it, so it is no
        // table to put an object on; exactly coplanar points are degenerate, a
        // noisy plane is a bare table
        let flat: Vec<_> = (0..2500)
            .map(|i| Point3::new((i % 50) as f64 * 0.01, (i / 50) as f64 * 0.01, 0.0))
            .collect();
        assert_eq!(
            segment(&flat, Point3::new(0.2, 0.2, 1.0), &o).unwrap_err(),
            Error::DegenerateCloud { rank: 2 }
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let noisy: Vec<_> = flat
            .iter()
            .map(|p| p + Vector3::z() * rng.random_range(-0.002..0.002))
            .collect();
        let e = segment(&noisy, Point3::new(0.2, 0.2, 1.0), &o).unwrap_err();
        assert!(
            matches!(e, Error::OnlyPlane { on_plane, points } if on_plane == points),
            "{e:?}"
        );
        let sparse: Vec<_> = (0..20).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(
            segment(&sparse, Point3::origin(), &o).unwrap_err(),
            Error::NoCluster
        );
    }
}
