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

/// [`voxel_downsample_where`] on a grid that moves with the points, cornered at
/// `eye`. A grid aligned with the input's axes keeps other points once the input
/// is rotated, and every stage after it (outliers, table, clusters, the fit) sees
/// a different cloud; on this one a rigid motion of the points and the eye moves
/// the output with them (up to rounding at cell walls). With a known table (`up`,
/// its normal, in the same frame) the cells lie flat on it, across the points'
/// principal axes: they cut an object's bottom as the table's band does (cells
/// turned to the view raised the study's p90 from 1.5 to 1.8 %, the study's
/// world axes having been the table's). Else they are turned to the view
/// ([`view_frame`]).
pub(crate) fn voxel_downsample_seen_from(
    points: &[Point3<f64>],
    size: f64,
    eye: &Point3<f64>,
    up: Option<Vector3<f64>>,
    keep: impl Fn(&Point3<f64>) -> bool,
) -> (Vec<Point3<f64>>, usize) {
    let frame = if size.is_nan() || size <= 0.0 {
        None
    } else {
        let kept = points.iter().filter(|p| finite(p) && keep(p));
        match up {
            Some(u) => principal_frame(kept, Some(u)),
            // every 16th kept point (an order, so the frame still moves with the
            // points): a full scene's axes at a sixteenth of the passes
            None => view_frame(kept.step_by(16), eye),
        }
        .map(|m| (*eye, m.transpose()))
    };
    grid_downsample(points, size, &keep, frame)
}

/// The points' principal axes as the columns of a rotation, each signed by the
/// points' third moment along it (the last one completing a right-handed frame);
/// with `up`, the principal axes across it and `up` last. `None` for no points.
fn principal_frame<'a, I>(points: I, up: Option<Vector3<f64>>) -> Option<Matrix3<f64>>
where
    I: Iterator<Item = &'a Point3<f64>> + Clone,
{
    let (sum, n) = points
        .clone()
        .fold((Vector3::zeros(), 0usize), |(s, n), p| {
            (s + p.coords, n + 1)
        });
    if n == 0 {
        return None;
    }
    let mean = sum / n as f64;
    let mut cov = Matrix3::zeros();
    for p in points.clone() {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    if let Some(u) = up {
        // the covariance across `up` only: its largest axis lies across it
        let p = Matrix3::identity() - u * u.transpose();
        cov = p * cov * p;
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let axis = |k: usize| eig.eigenvectors.column(idx[k]).into_owned();
    let (mut x, mut y) = (axis(0), axis(1));
    let (mut mx, mut my) = (0.0, 0.0);
    for p in points {
        let d = p.coords - mean;
        mx += d.dot(&x).powi(3);
        my += d.dot(&y).powi(3);
    }
    if mx < 0.0 {
        x = -x;
    }
    if my < 0.0 {
        y = -y;
    }
    if let Some(u) = up {
        y = u.cross(&x);
    }
    Some(Matrix3::from_columns(&[x, y, x.cross(&y)]))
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
