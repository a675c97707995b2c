//! Nearest neighbours: a thin kd-tree (kiddo) wrapper over nalgebra points, a
//! grid for the k-NN distances of dense clouds, and the Chamfer distance.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::Point3;
use rayon::prelude::*;

use crate::points::floor_i64;

/// Nearest-neighbour index over a fixed point set.
pub(crate) struct PointIndex {
    tree: Option<ImmutableKdTree<f64, 3>>,
}

#[inline]
fn arr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

impl PointIndex {
    pub(crate) fn new(points: &[Point3<f64>]) -> Self {
        let a: Vec<[f64; 3]> = points.iter().map(arr).collect();
        Self {
            tree: if a.is_empty() {
                None
            } else {
                ImmutableKdTree::new_from_slice(&a).ok()
            },
        }
    }

    /// `(index, distance)` of the nearest point.
    #[inline]
    pub(crate) fn nearest(&self, p: &Point3<f64>) -> Option<(usize, f64)> {
        let t = self.tree.as_ref()?;
        let r = t
            .query(&arr(p))
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        Some((r.item as usize, r.distance.sqrt()))
    }

    /// Squared distances to the `k` nearest points (ascending), appended to `out`.
    pub(crate) fn nearest_n_dist2(&self, p: &Point3<f64>, k: usize, out: &mut Vec<f64>) {
        out.clear();
        let (Some(t), Some(k)) = (self.tree.as_ref(), NonZeroUsize::new(k)) else {
            return;
        };
        out.extend(
            t.query(&arr(p))
                .nearest_n::<SquaredEuclidean<f64>>(k)
                .execute()
                .into_iter()
                .map(|r| r.distance),
        );
    }
}

/// Mean distance of every point to its `k` nearest other points, exactly as `k + 1`
/// kd-tree queries would give it (ascending, the point itself dropped).
///
/// A kd-tree query costs about a microsecond, most of it fixed overhead; on the
/// near-uniform spacing of a voxel-filtered surface a grid answers most points from
/// the 27 cells around them. The cells are 1.5 times the typical `k`-th neighbour
/// distance (from kd-tree queries of a sample). A point with `k + 1` points of its
/// 3 × 3 × 3 block within one cell width has its true neighbours among them
/// (nothing that near can lie outside the block); the others, isolated points
/// most of all, ask the kd-tree.
pub(crate) fn mean_knn_distances(points: &[Point3<f64>], k: usize) -> Vec<f64> {
    let idx = PointIndex::new(points);
    let m = k + 1;
    let mut buf = Vec::with_capacity(m);
    let mut exact = |p: &Point3<f64>| {
        idx.nearest_n_dist2(p, m, &mut buf);
        mean_of_rest(&buf, k)
    };
    if k == 0 || points.len() < m {
        return points.iter().map(&mut exact).collect();
    }
    let step = (points.len() / 32).max(1);
    let mut kth: Vec<f64> = Vec::with_capacity(33);
    let mut sample_buf = Vec::with_capacity(m);
    for p in points.iter().step_by(step) {
        idx.nearest_n_dist2(p, m, &mut sample_buf);
        if let Some(d) = sample_buf.get(k) {
            kth.push(d.sqrt());
        }
    }
    kth.sort_by(f64::total_cmp);
    let h = kth.get(kth.len() / 2).map_or(0.0, |d| 1.5 * d);
    if !(h.is_finite() && h > 0.0) {
        return points.iter().map(&mut exact).collect();
    }
    let grid = Grid::new(points, h);
    let h2 = h * h;
    let mut out = vec![0.0; points.len()];
    let mut ranges: Vec<(usize, usize)> = Vec::with_capacity(27);
    let mut near: Vec<f64> = Vec::new();
    for c in 0..grid.cells() {
        ranges.clear();
        // the cell's key, loaded (and bounds-checked) once for its 27 neighbours:
        // LLVM's hoisting of it out of the loop comes and goes with the code layout
        let key = grid.keys[c];
        for d in &BLOCK {
            if let Some(n) = grid.at_offset(&key, d) {
                ranges.push(grid.range(n));
            }
        }
        let reach: usize = ranges.iter().map(|r| r.1 - r.0).sum();
        if reach > 1024 + 64 * m {
            // far more points than a neighbourhood holds: coordinates beyond the
            // cells' integer range share the edge cells; the kd-tree keeps it n log n
            for slot in grid.range(c).0..grid.range(c).1 {
                let i = grid.original[slot] as usize;
                out[i] = exact(&points[i]);
            }
            continue;
        }
        near.resize(reach + 1, 0.0);
        for slot in grid.range(c).0..grid.range(c).1 {
            let p = grid.sorted[slot];
            // only neighbours within one cell width count (the rest cannot be
            // proven nearest); kept without a branch per candidate, since about
            // two in three fail and a mispredicted branch costs more than the test
            let mut len = 0;
            for &(a, b) in &ranges {
                for q in &grid.sorted[a..b] {
                    let d = (q - p).norm_squared();
                    near[len] = d;
                    len += usize::from(d <= h2);
                }
            }
            let i = grid.original[slot] as usize;
            out[i] = if len >= m {
                let near = &mut near[..len];
                near.select_nth_unstable_by(m - 1, f64::total_cmp);
                near[..m].sort_unstable_by(f64::total_cmp);
                mean_of_rest(&near[..m], k)
            } else {
                exact(&points[i])
            };
        }
    }
    out
}

/// Mean of the square roots of `d2[1..]` (ascending squared distances, the query
/// point itself first).
#[inline]
fn mean_of_rest(d2: &[f64], k: usize) -> f64 {
    d2.iter().skip(1).map(|d| d.sqrt()).sum::<f64>() / k as f64
}

/// The offsets of a 3 × 3 × 3 block of cells.
const BLOCK: [[i64; 3]; 27] = {
    let mut out = [[0i64; 3]; 27];
    let mut i = 0;
    while i < 27 {
        out[i] = [
            (i % 3) as i64 - 1,
            ((i / 3) % 3) as i64 - 1,
            (i / 9) as i64 - 1,
        ];
        i += 1;
    }
    out
};

/// Points sorted into cubic cells, numbered in the order their first point comes;
/// the points of a cell keep their input order. The k-NN search here and
/// [`crate::cloud::euclidean_clusters`] share it.
pub(crate) struct Grid {
    /// occupied cell → its index
    index: rustc_hash::FxHashMap<[i64; 3], u32>,
    /// per cell, its first slot in `sorted` (and one past the end)
    start: Vec<u32>,
    keys: Vec<[i64; 3]>,
    sorted: Vec<Point3<f64>>,
    /// the input index of each slot
    original: Vec<u32>,
    /// the cell of each input point
    pub(crate) point_cell: Vec<u32>,
}

impl Grid {
    pub(crate) fn new(points: &[Point3<f64>], size: f64) -> Self {
        let mut index = rustc_hash::FxHashMap::default();
        let mut keys = Vec::new();
        let mut count: Vec<u32> = Vec::new();
        let cell: Vec<u32> = points
            .iter()
            .map(|p| {
                // saturating casts keep far-off (finite) points in the edge cells
                let k = [
                    floor_i64(p.x / size),
                    floor_i64(p.y / size),
                    floor_i64(p.z / size),
                ];
                let c = *index.entry(k).or_insert_with(|| {
                    keys.push(k);
                    count.push(0);
                    (keys.len() - 1) as u32
                });
                count[c as usize] += 1;
                c
            })
            .collect();
        let mut start = Vec::with_capacity(keys.len() + 1);
        start.push(0u32);
        for c in &count {
            start.push(start.last().copied().unwrap_or(0) + c);
        }
        let mut fill = start.clone();
        let mut sorted = vec![Point3::origin(); points.len()];
        let mut original = vec![0u32; points.len()];
        for (i, &c) in cell.iter().enumerate() {
            let s = fill[c as usize] as usize;
            sorted[s] = points[i];
            original[s] = i as u32;
            fill[c as usize] += 1;
        }
        Self {
            index,
            start,
            keys,
            sorted,
            original,
            point_cell: cell,
        }
    }

    pub(crate) fn cells(&self) -> usize {
        self.keys.len()
    }

    fn range(&self, c: usize) -> (usize, usize) {
        (self.start[c] as usize, self.start[c + 1] as usize)
    }

    /// The input indices of cell `c`'s points, ascending.
    pub(crate) fn members(&self, c: usize) -> &[u32] {
        let (a, b) = self.range(c);
        &self.original[a..b]
    }

    /// The cell `d` cells away from cell `c`, if occupied.
    #[inline]
    pub(crate) fn neighbour(&self, c: usize, d: &[i64; 3]) -> Option<usize> {
        self.at_offset(&self.keys[c], d)
    }

    /// The cell `d` cells away from the cell keyed `k`, if occupied.
    #[inline]
    fn at_offset(&self, k: &[i64; 3], d: &[i64; 3]) -> Option<usize> {
        self.index
            .get(&[
                k[0].saturating_add(d[0]),
                k[1].saturating_add(d[1]),
                k[2].saturating_add(d[2]),
            ])
            .map(|&n| n as usize)
    }
}

/// Symmetric Chamfer distance: the mean of (mean distance from each point of `a` to
/// its nearest point in `b`) and (the same from `b` to `a`), in the points' unit.
///
/// Returns 0 if both are empty and `f64::INFINITY` if exactly one is.
///
/// # Example
/// ```
/// use nalgebra::Point3;
/// let a = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)];
/// let b = [Point3::new(0.0, 0.1, 0.0)];
/// // a→b: (0.1 + √1.01)/2, b→a: 0.1
/// let d = sq_fit::chamfer_distance(&a, &b);
/// assert!((d - ((0.1 + 1.01f64.sqrt()) / 2.0 + 0.1) / 2.0).abs() < 1e-12);
/// ```
pub fn chamfer_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> f64 {
    match (a.is_empty(), b.is_empty()) {
        (true, true) => return 0.0,
        (true, false) | (false, true) => return f64::INFINITY,
        _ => {}
    }
    let one_way = |from: &[Point3<f64>], to: &[Point3<f64>]| -> f64 {
        let idx = PointIndex::new(to);
        let sum: f64 = if from.len() > 4096 {
            from.par_iter()
                .map(|p| idx.nearest(p).map_or(0.0, |(_, d)| d))
                .sum()
        } else {
            from.iter()
                .map(|p| idx.nearest(p).map_or(0.0, |(_, d)| d))
                .sum()
        };
        sum / from.len() as f64
    };
    0.5 * (one_way(a, b) + one_way(b, a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn by_kd_tree(points: &[Point3<f64>], k: usize) -> Vec<f64> {
        let idx = PointIndex::new(points);
        let mut buf = Vec::new();
        points
            .iter()
            .map(|p| {
                idx.nearest_n_dist2(p, k + 1, &mut buf);
                mean_of_rest(&buf, k)
            })
            .collect()
    }

    #[test]
    fn grid_neighbours_are_the_kd_trees() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // a noisy sphere surface (what SOR sees), with far outliers and duplicates
        let mut surface: Vec<Point3<f64>> = (0..3000)
            .map(|_| {
                let v = nalgebra::Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0f64),
                )
                .normalize();
                Point3::from(v * (0.08 + rng.random_range(-0.001..0.001)))
            })
            .collect();
        surface.extend((0..60).map(|_| {
            Point3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
            )
        }));
        surface.extend_from_within(0..20);
        let uniform: Vec<Point3<f64>> = (0..500)
            .map(|_| {
                Point3::new(
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                )
            })
            .collect();
        for (cloud, ks) in [(&surface, [1, 8, 30]), (&uniform, [2, 8, 70])] {
            for k in ks {
                let got = mean_knn_distances(cloud, k);
                let want = by_kd_tree(cloud, k);
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        (g - w).abs() <= 1e-12 * w.abs(),
                        "k {k}, point {i}: {g} vs {w}"
                    );
                }
            }
        }
        // coordinates beyond the cells' integer range (they share the edge cells)
        let mut far = surface.clone();
        far.extend((0..3000).map(|i| Point3::new(1e300 * (1.0 + i as f64 * 1e-3), 1e300, 0.0)));
        let got = mean_knn_distances(&far, 8);
        let want = by_kd_tree(&far, 8);
        for (g, w) in got.iter().zip(&want) {
            assert!(g == w || (g - w).abs() <= 1e-12 * w.abs(), "{g} vs {w}");
        }
        // fewer points than neighbours asked for: the kd-tree answers (all there are)
        let few = &uniform[..5];
        assert_eq!(mean_knn_distances(few, 8), by_kd_tree(few, 8));
    }
}
