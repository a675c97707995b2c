//! A thin kd-tree (kiddo) wrapper over nalgebra points.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::Point3;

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
