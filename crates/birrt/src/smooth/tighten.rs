//! Tightening: an elastic band that only shortens. The shortcut path is subdivided into
//! nodes; each sweep moves every interior node towards the midpoint of its neighbours (the
//! descent direction of the squared band length), keeping a move only if it shortens the
//! path and both new edges pass the checker's test of new edges at every checking
//! resolution: valid, with the clearance the planner keeps
//! ([`Checker::keep_clearance`]).
//!
//! The shortcuts leave corners where a chord just failed; the band cuts them further where
//! there is room and stops at the clearance, so that the path does not end up grazing the
//! obstacles (where the finer verification, or a time parameterisation's spline deviating
//! slightly from the straight edges, would then hit them). Without a clearance measure the
//! band runs on validity alone.

use super::{path_len, Checker};
use crate::space::interpolate;
use crate::Validity;

/// Smallest gain of one move, as a fraction of the path length, worth its checks.
const MIN_GAIN: f64 = 1e-4;

/// The step sizes tried for a move, as fractions of the way to the neighbours' midpoint.
const STEPS: [f64; 3] = [1.0, 0.5, 0.25];

/// How the band runs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tighten {
    /// Most sweeps over the nodes.
    pub sweeps: usize,
    /// Stop after a sweep that shortened the path by less than this fraction of its length.
    pub tolerance: f64,
    /// Target number of edges of the band (the path is subdivided to about this many).
    pub nodes: usize,
}

/// Runs the band on the flat path `pts` (see the module doc) and drops the nodes it left
/// (nearly) on a straight line. Never lengthens the path, never moves its ends; every new
/// edge is checked at every resolution of `res`. Returns the sweeps run.
pub(crate) fn tighten<V: Validity + ?Sized>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    tg: &Tighten,
    res: &[f64],
) -> usize {
    let space = ck.space;
    let dim = space.dim();
    let total = path_len(space, pts);
    if tg.sweeps == 0 || pts.len() < 2 * dim || total <= 0.0 {
        return 0;
    }
    let before_band = pts.clone();
    // Which nodes are vertices of the path the band starts from, and which edges have been
    // checked at `res`: the pieces of a subdivided edge have not (their checked states are not
    // the edge's), until a move of one of their nodes checks them.
    let original = subdivide(space, pts, total / tg.nodes.max(1) as f64);
    let n = pts.len() / dim;
    let mut checked: Vec<bool> = (0..n - 1).map(|k| original[k] && original[k + 1]).collect();
    // Nodes whose state has been checked: the vertices, and the band's moves (a move checks its
    // new state, not its unmoved neighbours, which may be pieces of an edge).
    let mut known = original.clone();
    let mut cand = vec![0.0; dim];
    let mut mid = vec![0.0; dim];
    let mut sweeps = 0;
    while sweeps < tg.sweeps && n > 2 {
        sweeps += 1;
        let before = path_len(space, pts);
        let min_gain = MIN_GAIN * before;
        // Alternate the direction so that the band does not drift towards one end.
        for step in 1..n - 1 {
            let i = if sweeps % 2 == 1 { step } else { n - 1 - step };
            let (prev, node, next) = (
                &pts[(i - 1) * dim..i * dim],
                &pts[i * dim..(i + 1) * dim],
                &pts[(i + 1) * dim..(i + 2) * dim],
            );
            let old = space.distance(prev, node) + space.distance(node, next);
            interpolate(prev, next, 0.5, &mut mid);
            let mut moved = false;
            for &alpha in &STEPS {
                interpolate(node, &mid, alpha, &mut cand);
                let new = space.distance(prev, &cand) + space.distance(&cand, next);
                if old - new < min_gain {
                    // Shorter steps gain less still.
                    break;
                }
                if ck.new_edge_all(prev, &cand, res, true)
                    && ck.new_edge_all(&cand, next, res, false)
                {
                    moved = true;
                    break;
                }
            }
            if moved {
                pts[i * dim..(i + 1) * dim].copy_from_slice(&cand);
                checked[i - 1] = true;
                checked[i] = true;
                known[i] = true;
            }
        }
        let after = path_len(space, pts);
        if before - after <= tg.tolerance * before {
            break;
        }
    }
    if !rejoin(ck, pts, &original, &checked, &known, res) {
        // A piece of an edge failed at its own checked states (rare: the edge passed at
        // others): give the band up rather than return an edge nobody checked.
        *pts = before_band;
        return sweeps;
    }
    drop_straight(ck, pts, res);
    sweeps
}

/// Replaces every run of unchecked pieces (nodes the band left where the subdivision put
/// them) by one edge: the original edge itself if the run spans it (checked already), else
/// its part between the run's ends, checked at every resolution of `res`. Every node kept
/// whose state is not `known` (a piece left beside a moved node: the move's edges checked
/// the states between, not their ends) is checked too: a point on an edge lies between its
/// checked states and may be inside a thin corner they missed. False if any check fails.
fn rejoin<V: Validity + ?Sized>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    original: &[bool],
    checked: &[bool],
    known: &[bool],
    res: &[f64],
) -> bool {
    let dim = ck.space.dim();
    let n = pts.len() / dim;
    let mut out = Vec::with_capacity(pts.len());
    out.extend_from_slice(&pts[..dim]);
    let mut k = 0;
    while k + 1 < n {
        if checked[k] {
            let b = &pts[(k + 1) * dim..(k + 2) * dim];
            if !known[k + 1] && !ck.valid(b) {
                return false;
            }
            out.extend_from_slice(b);
            k += 1;
            continue;
        }
        // The run of unchecked edges from node k, ending at an original vertex at the latest
        // (a run's nodes are unmoved, so it lies on one original edge).
        let mut e = k + 1;
        while e + 1 < n && !checked[e] && !original[e] {
            e += 1;
        }
        let (a, b) = (&pts[k * dim..(k + 1) * dim], &pts[e * dim..(e + 1) * dim]);
        // Both ends original: the run is the whole original edge, checked already.
        let whole = original[k] && original[e];
        if !whole && !ck.edge_all(a, b, res, !known[e]) {
            return false;
        }
        out.extend_from_slice(b);
        k = e;
    }
    *pts = out;
    true
}

/// Splits every edge of the flat path `pts` longer than `h` into `ceil(len / h)` equal parts;
/// which nodes of the result were vertices before.
fn subdivide(space: &crate::Space, pts: &mut Vec<f64>, h: f64) -> Vec<bool> {
    let dim = space.dim();
    let n = pts.len() / dim;
    let mut out = Vec::with_capacity(pts.len() * 2);
    let mut original = vec![true];
    out.extend_from_slice(&pts[..dim]);
    let mut q = vec![0.0; dim];
    for k in 1..n {
        let (a, b) = (&pts[(k - 1) * dim..k * dim], &pts[k * dim..(k + 1) * dim]);
        let m = (space.distance(a, b) / h).ceil().clamp(1.0, 64.0) as usize;
        for s in 1..m {
            interpolate(a, b, s as f64 / m as f64, &mut q);
            out.extend_from_slice(&q);
            original.push(false);
        }
        out.extend_from_slice(b);
        original.push(true);
    }
    *pts = out;
    original
}

/// Drops the nodes that sit (nearly) on the chord of their neighbours — what the band leaves
/// of the subdivision on a straight stretch — if that chord is valid: a trajectory generator
/// wants few vertices. The tolerance (1e-6 of the path length in excess length) keeps the
/// shape of the band.
fn drop_straight<V: Validity + ?Sized>(ck: &mut Checker<'_, V>, pts: &mut Vec<f64>, res: &[f64]) {
    let space = ck.space;
    let dim = space.dim();
    let tol = 1e-6 * path_len(space, pts);
    let mut i = 1;
    while i + 1 < pts.len() / dim {
        let (prev, node, next) = (
            &pts[(i - 1) * dim..i * dim],
            &pts[i * dim..(i + 1) * dim],
            &pts[(i + 1) * dim..(i + 2) * dim],
        );
        let excess =
            space.distance(prev, node) + space.distance(node, next) - space.distance(prev, next);
        if excess <= tol && ck.new_edge_all(prev, next, res, false) {
            pts.drain(i * dim..(i + 1) * dim);
        } else {
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{check_path, Space};

    /// The unit square with a disk of radius 0.2 at (0.5, 0.5); the clearance is the distance
    /// to the disk (or, with `measured = false`, none).
    struct Disk {
        measured: bool,
    }
    impl Validity for Disk {
        type Scratch = ();
        fn scratch(&self) {}
        fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
            (q[0] - 0.5).hypot(q[1] - 0.5) > 0.2
        }
        fn clearance(&self, _: &mut (), q: &[f64], _: f64) -> Option<f64> {
            self.measured.then(|| (q[0] - 0.5).hypot(q[1] - 0.5) - 0.2)
        }
    }

    fn run(v: &Disk, margin: f64) -> (Vec<f64>, f64, f64) {
        let space = Space::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
        let mut ck = Checker::new(&space, v);
        // Over the disk with a corner well above it.
        let mut pts = vec![0.1, 0.5, 0.5, 0.95, 0.9, 0.5];
        let before = path_len(&space, &pts);
        let tg = Tighten {
            sweeps: 30,
            tolerance: 0.0,
            nodes: 12,
        };
        ck.keep_clearance(margin, &[0.1, 0.5], &[0.9, 0.5]);
        let res = [0.01 * space.extent()];
        tighten(&mut ck, &mut pts, &tg, &res);
        let path: Vec<Vec<f64>> = pts.chunks(2).map(<[f64]>::to_vec).collect();
        assert!(check_path(&space, v, &path, 0.01).is_ok());
        assert_eq!(path.first().unwrap(), &vec![0.1, 0.5]);
        assert_eq!(path.last().unwrap(), &vec![0.9, 0.5]);
        (pts, before, path_len(&space, &path.concat()))
    }

    #[test]
    fn band_shortens_and_keeps_the_clearance() {
        let (pts, before, after) = run(&Disk { measured: true }, 0.05);
        assert!(after < 0.95 * before, "{after} vs {before}");
        // Every node keeps the margin (the corner started 0.25 off the disk).
        for q in pts.chunks(2) {
            let c = (q[0] - 0.5).hypot(q[1] - 0.5) - 0.2;
            assert!(c >= 0.05 - 1e-12, "{q:?}: clearance {c}");
        }
        // Deterministic.
        assert_eq!(run(&Disk { measured: true }, 0.05).0, pts);
        // Without a clearance measure the band pulls tighter, onto the disk.
        let (loose, _, tight) = run(&Disk { measured: false }, 0.05);
        assert!(tight < after, "{tight} vs {after}");
        let closest = loose
            .chunks(2)
            .map(|q| (q[0] - 0.5).hypot(q[1] - 0.5) - 0.2)
            .fold(f64::INFINITY, f64::min);
        assert!(closest < 0.05, "{closest}");
    }
}
