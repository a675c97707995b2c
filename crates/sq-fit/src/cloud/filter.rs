//! Point filters: non-finite removal and voxel-grid downsampling, statistical
//! outlier removal.

use nalgebra::{Matrix3, Point3, Vector3};

use super::FxMap;
use crate::knn::mean_knn_distances;
use crate::points::{floor_i64, view_frame};

#[inline]
pub(super) fn finite(p: &Point3<f64>) -> bool {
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
    grid_downsample(points, size, &keep, None)
}

/// [`voxel_downsample_where`] on a grid that moves with the points: cornered at
/// `eye` and aligned with [`view_frame`] of the kept points. A grid aligned with
/// the input's axes keeps other points once the input is rotated, and every stage
/// after it (outliers, table, clusters, the fit) sees a different cloud; on this one
/// a rigid motion of the points and the eye moves the output with them (up to
/// rounding at cell walls).
pub(crate) fn voxel_downsample_seen_from(
    points: &[Point3<f64>],
    size: f64,
    eye: &Point3<f64>,
    keep: impl Fn(&Point3<f64>) -> bool,
) -> (Vec<Point3<f64>>, usize) {
    let kept = points.iter().filter(|p| finite(p) && keep(p));
    let frame = if size.is_nan() || size <= 0.0 {
        None
    } else {
        view_frame(kept, eye).map(|m| (*eye, m.transpose()))
    };
    grid_downsample(points, size, &keep, frame)
}

/// The voxel grid, in the input's axes or (`frame`: origin and rotation into the
/// grid's axes) in a frame of its own.
fn grid_downsample(
    points: &[Point3<f64>],
    size: f64,
    keep: &impl Fn(&Point3<f64>) -> bool,
    frame: Option<(Point3<f64>, Matrix3<f64>)>,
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
    let (origin, rot) = frame.unwrap_or((Point3::origin(), Matrix3::identity()));
    let rot = rot * inv;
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
        let g = if frame.is_some() {
            rot * (p - origin)
        } else {
            p.coords * inv
        };
        let k = [floor_i64(g.x), floor_i64(g.y), floor_i64(g.z)];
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

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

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
