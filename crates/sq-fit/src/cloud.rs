//! Cloud preprocessing: non-finite removal, voxel grid, statistical outlier removal,
//! RANSAC table plane (normal toward the camera = "up"), Euclidean clustering of
//! what stands on the table, object selection.
//!
//! Works on organized clouds (pass the `width × height` points in row order, NaNs
//! included) and unorganized ones alike, in any frame, given the camera position
//! in that frame.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use rand::{Rng, SeedableRng};

use crate::error::{invalid, Error, Result};
use crate::knn::{mean_knn_distances, Grid};
pub use crate::plane::Plane;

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
}

/// Which cluster is the object.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Selector {
    /// The largest cluster.
    #[default]
    Largest,
    /// The cluster whose centroid is nearest to this point.
    NearestTo(Point3<f64>),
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
        }
    }
}

/// Mean of the points (origin for none).
pub fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    if points.is_empty() {
        return Point3::origin();
    }
    Point3::from(points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64)
}

// FxHash (rustc's hasher): fast, and deterministic (no random state).
type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// `⌊v⌋ as i64`: `f64::floor` is a libm call on baseline x86-64 (no SSE4.1), and
/// the grids and range images call it for every point. Saturates, and maps NaN to
/// 0, as the cast does.
#[inline]
pub(crate) fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub(i64::from((t as f64) > v))
}

#[inline]
fn finite(p: &Point3<f64>) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// Voxel-grid downsampling (centroid per occupied cell), dropping non-finite points.
/// Returns the points and the number of non-finite points dropped. Memory is
/// proportional to the occupied cells, not to the input. `size <= 0` keeps every
/// finite point.
pub fn voxel_downsample(points: &[Point3<f64>], size: f64) -> (Vec<Point3<f64>>, usize) {
    voxel_downsample_where(points, size, |_| true)
}

/// [`voxel_downsample`] of the finite points that satisfy `keep`; the count returned
/// is that of the non-finite points only.
pub fn voxel_downsample_where(
    points: &[Point3<f64>],
    size: f64,
    keep: impl Fn(&Point3<f64>) -> bool,
) -> (Vec<Point3<f64>>, usize) {
    let mut dropped = 0;
    if size.is_nan() || size <= 0.0 {
        let dropped = points.iter().filter(|p| !finite(p)).count();
        let out: Vec<_> = points
            .iter()
            .filter(|p| finite(p) && keep(p))
            .copied()
            .collect();
        return (out, dropped);
    }
    let inv = 1.0 / size;
    // cell → its slot in `sums`, which keeps the cells in first-seen order (the
    // output order, deterministic) without sorting them afterwards
    let mut slot: FxMap<[i64; 3], u32> = FxMap::default();
    let mut sums: Vec<(Vector3<f64>, u32)> = Vec::new();
    for p in points {
        if !finite(p) {
            dropped += 1;
            continue;
        }
        if !keep(p) {
            continue;
        }
        let k = [
            floor_i64(p.x * inv),
            floor_i64(p.y * inv),
            floor_i64(p.z * inv),
        ];
        let i = *slot.entry(k).or_insert_with(|| {
            sums.push((Vector3::zeros(), 0));
            (sums.len() - 1) as u32
        }) as usize;
        sums[i].0 += p.coords;
        sums[i].1 += 1;
    }
    (
        sums.into_iter()
            .map(|(s, n)| Point3::from(s / n as f64))
            .collect(),
        dropped,
    )
}

/// Statistical outlier removal: drops points whose mean distance to their `k`
/// nearest neighbours exceeds the cloud mean by `std_ratio` standard deviations.
pub fn remove_statistical_outliers(
    points: &[Point3<f64>],
    k: usize,
    std_ratio: f64,
) -> Vec<Point3<f64>> {
    if k == 0 || points.len() <= k + 1 {
        return points.to_vec();
    }
    let md = mean_knn_distances(points, k);
    let n = md.len() as f64;
    let mean = md.iter().sum::<f64>() / n;
    let std = (md.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt();
    let thr = mean + std_ratio * std;
    points
        .iter()
        .zip(&md)
        .filter(|(_, d)| **d <= thr)
        .map(|(p, _)| *p)
        .collect()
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

/// Euclidean clusters (the connected components of "closer than `tolerance`"),
/// largest first, keeping sizes in `[min_size, max_size]`; each cluster's points are
/// in input order, and clusters of equal size in the order of their first point.
///
/// A grid of cells `tolerance/√3` wide holds the points: all points of one cell are
/// within `tolerance` of each other, so the components are found between cells,
/// and a pair of neighbouring cells is compared point by point only while the two
/// are not yet joined. On a voxel-filtered cloud this takes a fraction of the
/// per-point radius queries of the textbook flood fill.
pub fn euclidean_clusters(
    points: &[Point3<f64>],
    tolerance: f64,
    min_size: usize,
    max_size: usize,
) -> Vec<Vec<Point3<f64>>> {
    if points.is_empty() || !(tolerance.is_finite() && tolerance > 0.0) {
        return Vec::new();
    }
    let grid = Grid::new(points, tolerance / 3f64.sqrt());
    let nc = grid.cells();
    let mut parent: Vec<u32> = (0..nc as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let g = parent[parent[i as usize] as usize];
            parent[i as usize] = g;
            i = g;
        }
        i
    }
    let tol2 = tolerance * tolerance;
    for c in 0..nc {
        // half of the 5×5×5 neighbourhood: each pair of cells is visited once
        for dx in -2i64..=2 {
            for dy in -2i64..=2 {
                for dz in -2i64..=2 {
                    if (dx, dy, dz) <= (0, 0, 0) {
                        continue;
                    }
                    let Some(n) = grid.neighbour(c, &[dx, dy, dz]) else {
                        continue;
                    };
                    let (rc, rn) = (find(&mut parent, c as u32), find(&mut parent, n as u32));
                    if rc == rn {
                        continue;
                    }
                    let near = grid.members(c).iter().any(|&i| {
                        let p = &points[i as usize];
                        grid.members(n)
                            .iter()
                            .any(|&j| (points[j as usize] - p).norm_squared() <= tol2)
                    });
                    if near {
                        // the smaller root wins: the result does not depend on visit order
                        let (lo, hi) = (rc.min(rn), rc.max(rn));
                        parent[hi as usize] = lo;
                    }
                }
            }
        }
    }
    // components in the order of their first point, members in input order
    let mut comp_of_root: FxMap<u32, usize> = FxMap::default();
    let mut comps: Vec<Vec<Point3<f64>>> = Vec::new();
    for (i, &c) in grid.point_cell.iter().enumerate() {
        let r = find(&mut parent, c);
        let k = *comp_of_root.entry(r).or_insert_with(|| {
            comps.push(Vec::new());
            comps.len() - 1
        });
        comps[k].push(points[i]);
    }
    comps.retain(|c| c.len() >= min_size && c.len() <= max_size);
    comps.sort_by_key(|c| std::cmp::Reverse(c.len()));
    comps
}

fn check(opts: &CloudOptions) -> Result<()> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !(opts.voxel_size.is_finite() && opts.voxel_size >= 0.0) {
        return Err(invalid("voxel_size", "must be finite and >= 0"));
    }
    if opts.max_distance.is_nan() || opts.max_distance <= 0.0 {
        return Err(invalid("max_distance", "must be > 0"));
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
    let (down, dropped) = voxel_downsample_where(points, opts.voxel_size, |p| {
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
                    crate::fit::principal_axes(&down)?;
                    return Err(Error::OnlyPlane {
                        on_plane: cnt,
                        points: down.len(),
                    });
                }
            }
            if carries || opts.known_table.is_some() {
                table = Some(pl);
                table_inliers = cnt;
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
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_i64_is_the_floor_cast() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut vals = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            -1.0,
            1.0,
            -1e-300,
            2.5e18,
            -2.5e18,
            1e30,
            -1e30,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        vals.extend((0..10_000).map(|_| rng.random_range(-1e4..1e4)));
        vals.extend((-40..40).map(|i| i as f64 * 0.25));
        for v in vals {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
        }
    }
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
    fn grid_clusters_are_the_connected_components() {
        // blobs, chains and strays at random; the components by brute force
        for seed in 0..20u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let tol = 0.01;
            let mut pts = Vec::new();
            for _ in 0..rng.random_range(1..6) {
                let c = Vector3::new(
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                );
                for _ in 0..rng.random_range(1..80) {
                    let d = Vector3::new(
                        rng.random_range(-0.03..0.03),
                        rng.random_range(-0.03..0.03),
                        rng.random_range(-0.03..0.03),
                    );
                    pts.push(Point3::from(c + d));
                }
            }
            let n = pts.len();
            let mut comp = vec![usize::MAX; n];
            let mut sizes = Vec::new();
            for s in 0..n {
                if comp[s] != usize::MAX {
                    continue;
                }
                let id = sizes.len();
                comp[s] = id;
                let mut stack = vec![s];
                let mut size = 0;
                while let Some(i) = stack.pop() {
                    size += 1;
                    for j in 0..n {
                        if comp[j] == usize::MAX && (pts[j] - pts[i]).norm() <= tol {
                            comp[j] = id;
                            stack.push(j);
                        }
                    }
                }
                sizes.push(size);
            }
            let got = euclidean_clusters(&pts, tol, 1, usize::MAX);
            assert_eq!(got.len(), sizes.len(), "seed {seed}");
            assert_eq!(got.iter().map(Vec::len).sum::<usize>(), n);
            for c in &got {
                // every cluster is exactly one brute-force component
                let id = comp[pts.iter().position(|p| p == &c[0]).unwrap()];
                assert_eq!(c.len(), sizes[id], "seed {seed}");
                for p in c {
                    assert_eq!(comp[pts.iter().position(|q| q == p).unwrap()], id);
                }
            }
            assert!(got.windows(2).all(|w| w[0].len() >= w[1].len()));
        }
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

    #[test]
    fn million_points_are_downsampled() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<_> = (0..1_000_000)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(0.0..0.002),
                )
            })
            .collect();
        let (d, _) = voxel_downsample(&pts, 0.01);
        assert!(d.len() <= 100 * 100 + 200 && d.len() > 9000, "{}", d.len());
    }
}
