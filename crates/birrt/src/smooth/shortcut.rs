//! Shortcutting: random full and partial (per-joint) shortcuts in passes until the length
//! stops falling, and the deterministic vertex-reduction pass.
//!
//! A *partial* shortcut (Geraerts & Overmars, "Creating high-quality paths for motion
//! planning", 2007) straightens only a subset of the joints between two points of the path and
//! lets the other joints follow the path as before. A full shortcut between two points fails
//! as soon as any joint must keep its detour (the elbow has to stay up to clear the wall);
//! straightening the other joints still shortens the path, so full shortcuts alone stall
//! well above the length a tight path has.

use super::{cumulative, path_len, point_at, Checker};
use crate::Validity;
use rand::Rng;

/// Smallest gain, as a fraction of the path length, for which a random shortcut is checked:
/// below it the edge checks cost more than the length is worth.
const MIN_GAIN: f64 = 1e-3;

/// A sampled point within this fraction of the path length of a vertex snaps to it, as OMPL's
/// `snapToVertex` (0.005): fewer new vertices, and the vertex is known to be valid.
const SNAP: f64 = 0.005;

/// How the random shortcuts run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shortcuts {
    /// Attempts per pass.
    pub attempts: usize,
    /// Most passes.
    pub passes: usize,
    /// Stop after a pass that shortened the path by less than this fraction of its length.
    pub tolerance: f64,
    /// Probability that an attempt is partial (a random proper subset of the joints).
    pub partial: f64,
}

/// Random shortcuts in passes of `sc.attempts` attempts, each pass followed by the
/// deterministic pass, until a pass gains less than `sc.tolerance` of the length or
/// `sc.passes` passes have run. Never lengthens the path; every edge of the result has been
/// checked at every resolution of `res`. Returns the number of passes run.
pub(crate) fn shortcut_converging<V: Validity + ?Sized, R: Rng>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    rng: &mut R,
    sc: &Shortcuts,
    res: &[f64],
) -> usize {
    let mut passes = 0;
    while passes < sc.passes {
        passes += 1;
        let before = path_len(ck.space, pts);
        shortcut_random(ck, pts, rng, sc.attempts, sc.partial, res);
        shortcut_deterministic(ck, pts, res);
        let after = path_len(ck.space, pts);
        if before - after <= sc.tolerance * before {
            break;
        }
    }
    passes
}

/// Where arc length `s` falls, with snapping: `(segment, s)` where `s` may have moved onto the
/// segment's start vertex (`at_start`) or its end vertex (then reported as the start of the
/// next segment when `prefer_start`, else as the end of this one).
fn locate(cum: &[f64], s: f64, snap: f64, prefer_start: bool) -> (usize, f64) {
    let n = cum.len();
    let mut i = (cum.partition_point(|&c| c <= s).max(1) - 1).min(n - 2);
    let mut s = s;
    if s - cum[i] < snap {
        s = cum[i];
        if !prefer_start && i > 0 {
            // The start vertex of segment i is the end vertex of segment i − 1.
            i -= 1;
        }
    } else if cum[i + 1] - s < snap {
        s = cum[i + 1];
        if prefer_start && i + 2 < n {
            i += 1;
        }
    }
    (i, s)
}

/// Random shortcuts: `attempts` times, pick two points `p1`, `p2` uniformly by arc length on
/// different edges of the flat path `pts` (snapped to a vertex within 0.5 % of the length);
/// with probability `partial` straighten only a random proper subset of the joints between
/// them (the others follow the path), else all of them. The new piece replaces the old one if
/// it is shorter by at least 0.1 % of the path length and every new edge is valid at every
/// resolution of `res`; the two remaining pieces of the cut edges (`v_i1 → p1`,
/// `p2 → v_i2+1`) are checked too, so that every edge of the result has been checked exactly
/// as [`check_path`](crate::check_path) at each resolution would. Never lengthens the path.
pub(crate) fn shortcut_random<V: Validity + ?Sized, R: Rng>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    rng: &mut R,
    attempts: usize,
    partial: f64,
    res: &[f64],
) {
    let space = ck.space;
    let dim = space.dim();
    let mut cum = Vec::with_capacity(pts.len() / dim + 2);
    let mut tmp: Vec<f64> = Vec::with_capacity(pts.len() + 2 * dim);
    // The new piece p1, (moved interior vertices), p2.
    let mut piece: Vec<f64> = Vec::with_capacity(pts.len() + 2 * dim);
    let mut mask = vec![false; dim];
    let mut p2 = vec![0.0; dim];
    let mut dirty = true;
    for _ in 0..attempts {
        let n = pts.len() / dim;
        if n < 3 {
            return;
        }
        if dirty {
            cumulative(space, pts, &mut cum);
            dirty = false;
        }
        let total = cum[n - 1];
        if total <= 0.0 {
            return;
        }
        let (mut s1, mut s2) = (rng.random::<f64>() * total, rng.random::<f64>() * total);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let is_partial = dim > 1 && rng.random::<f64>() < partial;
        if is_partial {
            // A random proper, non-empty subset of the joints.
            loop {
                for m in mask.iter_mut() {
                    *m = rng.random::<bool>();
                }
                let k = mask.iter().filter(|&&m| m).count();
                if k > 0 && k < dim {
                    break;
                }
            }
        }
        let snap = SNAP * total;
        let (i1, s1) = locate(&cum, s1, snap, true);
        let (i2, s2) = locate(&cum, s2, snap, false);
        if i1 >= i2 || s2 <= s1 {
            // One edge: straight already, in every joint.
            continue;
        }
        piece.clear();
        piece.resize(dim, 0.0);
        point_at(space, pts, &cum, i1, s1, &mut piece[..dim]);
        if is_partial {
            // Interior vertices i1+1..=i2, the masked joints on the straight line p1 → p2 at
            // the same fraction of arc length.
            point_at(space, pts, &cum, i2, s2, &mut p2);
            for k in i1 + 1..=i2 {
                let t = (cum[k] - s1) / (s2 - s1);
                for j in 0..dim {
                    let v = if mask[j] {
                        piece[j] + t * (p2[j] - piece[j])
                    } else {
                        pts[k * dim + j]
                    };
                    piece.push(v);
                }
            }
            piece.extend_from_slice(&p2);
        } else {
            let len = piece.len();
            piece.resize(len + dim, 0.0);
            point_at(space, pts, &cum, i2, s2, &mut piece[len..]);
        }
        let old = s2 - s1;
        let new = path_len(space, &piece);
        if old - new < MIN_GAIN * total {
            continue;
        }
        let m = piece.len() / dim;
        let (p1, p2) = (&piece[..dim], &piece[(m - 1) * dim..]);
        let (v1, v2) = (
            &pts[i1 * dim..(i1 + 1) * dim],
            &pts[(i2 + 1) * dim..(i2 + 2) * dim],
        );
        // A snapped end is a vertex of the path: valid, and its stub edge is empty.
        let ok = (p1 == v1 || ck.valid(p1))
            && (1..m).all(|k| {
                ck.new_edge_all(
                    &piece[(k - 1) * dim..k * dim],
                    &piece[k * dim..(k + 1) * dim],
                    res,
                    true,
                )
            })
            && (p1 == v1 || ck.edge_all(v1, p1, res, false))
            && (p2 == v2 || ck.edge_all(p2, v2, res, false));
        if !ok {
            continue;
        }
        // pts[..=i1], the piece, pts[i2+1..], without duplicating coincident vertices.
        tmp.clear();
        tmp.extend_from_slice(&pts[..(i1 + 1) * dim]);
        let from = if p1 == v1 { dim } else { 0 };
        let to = if p2 == v2 { (m - 1) * dim } else { m * dim };
        tmp.extend_from_slice(&piece[from..to.max(from)]);
        tmp.extend_from_slice(&pts[(i2 + 1) * dim..]);
        std::mem::swap(pts, &mut tmp);
        dirty = true;
    }
}

/// Deterministic pass: from each vertex in turn, connect to the farthest later vertex whose
/// straight edge is valid at every resolution of `res` (and not longer than the path between
/// them), dropping the vertices in between.
pub(crate) fn shortcut_deterministic<V: Validity + ?Sized>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    res: &[f64],
) {
    let space = ck.space;
    let dim = space.dim();
    let mut cum = Vec::with_capacity(pts.len() / dim + 1);
    cumulative(space, pts, &mut cum);
    let mut i = 0;
    while i + 2 < pts.len() / dim {
        let n = pts.len() / dim;
        for j in (i + 2..n).rev() {
            let (a, b) = (&pts[i * dim..(i + 1) * dim], &pts[j * dim..(j + 1) * dim]);
            if space.distance(a, b) > cum[j] - cum[i] {
                continue;
            }
            if ck.new_edge_all(a, b, res, false) {
                pts.drain((i + 1) * dim..j * dim);
                cumulative(space, pts, &mut cum);
                break;
            }
        }
        i += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_snaps_to_the_nearer_vertex() {
        let cum = [0.0, 1.0, 3.0, 4.0];
        assert_eq!(locate(&cum, 0.5, 0.01, true), (0, 0.5));
        assert_eq!(locate(&cum, 1.005, 0.01, true), (1, 1.0));
        // The same vertex as the end of the previous segment.
        assert_eq!(locate(&cum, 1.005, 0.01, false), (0, 1.0));
        assert_eq!(locate(&cum, 2.995, 0.01, true), (2, 3.0));
        assert_eq!(locate(&cum, 2.995, 0.01, false), (1, 3.0));
        assert_eq!(locate(&cum, 4.0, 0.01, false), (2, 4.0));
        assert_eq!(locate(&cum, 0.001, 0.01, false), (0, 0.0));
    }
}
