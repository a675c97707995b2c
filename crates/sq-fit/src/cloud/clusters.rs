//! Euclidean clustering.

use nalgebra::Point3;

use super::FxMap;
use crate::knn::Grid;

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

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};

    use super::*;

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
}
