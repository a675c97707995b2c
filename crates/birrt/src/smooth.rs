//! Path post-processing: shortcutting and resampling; and the validity-checking context.

use crate::edge::{check_edge, segments};
use crate::space::interpolate;
use crate::{Space, Validity};
use rand::Rng;

/// A validity checker with its scratch, an interpolation buffer and a check counter.
pub(crate) struct Checker<'p, V: Validity + ?Sized> {
    pub space: &'p Space,
    validity: &'p V,
    scratch: V::Scratch,
    buf: Vec<f64>,
    pub checks: usize,
}

impl<'p, V: Validity + ?Sized> Checker<'p, V> {
    pub fn new(space: &'p Space, validity: &'p V) -> Self {
        Checker {
            space,
            validity,
            scratch: validity.scratch(),
            buf: vec![0.0; space.dim()],
            checks: 0,
        }
    }

    #[inline]
    pub fn valid(&mut self, q: &[f64]) -> bool {
        self.checks += 1;
        self.validity.is_valid(&mut self.scratch, q)
    }

    pub fn explain(&mut self, q: &[f64]) -> Option<String> {
        self.validity.explain(&mut self.scratch, q)
    }

    #[inline]
    /// Edge check at every resolution of `res` in turn (the end only at the first).
    pub fn edge_all(&mut self, a: &[f64], b: &[f64], res: &[f64], check_end: bool) -> bool {
        res.iter()
            .enumerate()
            .all(|(k, &r)| self.edge(a, b, r, check_end && k == 0).is_ok())
    }

    #[inline]
    pub fn edge(&mut self, a: &[f64], b: &[f64], res_abs: f64, check_end: bool) -> Result<(), f64> {
        check_edge(
            self.space,
            self.validity,
            &mut self.scratch,
            a,
            b,
            res_abs,
            check_end,
            &mut self.buf,
            &mut self.checks,
        )
    }
}

/// Smallest gain, as a fraction of the path length, for which a random shortcut is checked.
const MIN_GAIN: f64 = 1e-3;

/// Cumulative lengths of the flat path `pts` into `cum` (`cum[0] = 0`).
fn cumulative(space: &Space, pts: &[f64], cum: &mut Vec<f64>) {
    let dim = space.dim();
    cum.clear();
    cum.push(0.0);
    let mut acc = 0.0;
    for k in 1..pts.len() / dim {
        acc += space.distance(&pts[(k - 1) * dim..k * dim], &pts[k * dim..(k + 1) * dim]);
        cum.push(acc);
    }
}

/// Point at arc length `s` of segment `i` (`cum` from [`cumulative`]) into `out`.
fn point_at(space: &Space, pts: &[f64], cum: &[f64], i: usize, s: f64, out: &mut [f64]) {
    let dim = space.dim();
    let len = cum[i + 1] - cum[i];
    let t = if len > 0.0 {
        ((s - cum[i]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    interpolate(
        &pts[i * dim..(i + 1) * dim],
        &pts[(i + 1) * dim..(i + 2) * dim],
        t,
        out,
    );
}

/// Random shortcuts: `iterations` times, pick two points `p1`, `p2` uniformly by arc length on
/// different edges of the flat path `pts`; if the straight edge between them is valid at
/// every resolution of `res` and shorter by at least 0.1 % of the path length, it replaces the
/// part of the path between them. Never lengthens the path. The two remaining pieces of the
/// cut edges (`v_i1 → p1`, `p2 → v_i2+1`) are checked too, so that every edge of the result
/// has been checked exactly as [`check_path`](crate::check_path) at each resolution would.
pub(crate) fn shortcut_random<V: Validity + ?Sized, R: Rng>(
    ck: &mut Checker<'_, V>,
    pts: &mut Vec<f64>,
    rng: &mut R,
    iterations: usize,
    res: &[f64],
) {
    let space = ck.space;
    let dim = space.dim();
    let mut cum = Vec::with_capacity(pts.len() / dim + 2);
    let mut tmp: Vec<f64> = Vec::with_capacity(pts.len() + 2 * dim);
    let (mut p1, mut p2) = (vec![0.0; dim], vec![0.0; dim]);
    let mut dirty = true;
    for _ in 0..iterations {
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
        let seg = |s: f64| (cum.partition_point(|&c| c <= s).max(1) - 1).min(n - 2);
        let (i1, i2) = (seg(s1), seg(s2));
        if i1 == i2 {
            continue;
        }
        point_at(space, pts, &cum, i1, s1, &mut p1);
        point_at(space, pts, &cum, i2, s2, &mut p2);
        let old = s2 - s1;
        let new = space.distance(&p1, &p2);
        // Not worth the edge checks for less than 0.1 % of the path's length.
        if old - new < MIN_GAIN * total {
            continue;
        }
        if !ck.valid(&p1)
            || !ck.edge_all(&p1, &p2, res, true)
            || !ck.edge_all(&pts[i1 * dim..(i1 + 1) * dim], &p1, res, false)
            || !ck.edge_all(&p2, &pts[(i2 + 1) * dim..(i2 + 2) * dim], res, false)
        {
            continue;
        }
        // pts[..=i1], p1, p2, pts[i2+1..], without duplicating coincident vertices.
        tmp.clear();
        tmp.extend_from_slice(&pts[..(i1 + 1) * dim]);
        if p1.as_slice() != &pts[i1 * dim..(i1 + 1) * dim] {
            tmp.extend_from_slice(&p1);
        }
        let next = &pts[(i2 + 1) * dim..(i2 + 2) * dim];
        if p2.as_slice() != next {
            tmp.extend_from_slice(&p2);
        }
        tmp.extend_from_slice(&pts[(i2 + 1) * dim..]);
        std::mem::swap(pts, &mut tmp);
        dirty = true;
    }
}

/// Deterministic pass: from each vertex in turn, connect to the farthest later vertex whose
/// straight edge is valid at every resolution of `res` (and not longer than the path between them), dropping
/// the vertices in between.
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
            if ck.edge_all(a, b, res, false) {
                pts.drain((i + 1) * dim..j * dim);
                cumulative(space, pts, &mut cum);
                break;
            }
        }
        i += 1;
    }
}

/// Subdivides every edge of `path` into `ceil(length / step_abs)` equal segments (zero-length
/// edges are dropped), keeping the vertices. With `verify = Some(res)`, the segments of each
/// edge are checked at `res` and an edge whose segments fail is kept whole.
pub(crate) fn resample<V: Validity + ?Sized>(
    ck: &mut Checker<'_, V>,
    path: &[Vec<f64>],
    step_abs: f64,
    verify: Option<f64>,
) -> Vec<Vec<f64>> {
    let space = ck.space;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(path.len());
    let Some(first) = path.first() else {
        return out;
    };
    out.push(first.clone());
    for w in path.windows(2) {
        let d = space.distance(&w[0], &w[1]);
        if d == 0.0 {
            continue;
        }
        let m = segments(d, step_abs);
        let base = out.len();
        for k in 1..=m {
            let mut q = vec![0.0; w[0].len()];
            interpolate(&w[0], &w[1], k as f64 / m as f64, &mut q);
            out.push(q);
        }
        if let (Some(res), true) = (verify, m > 1) {
            let ok = (base..out.len()).all(|k| {
                ck.edge(&out[k - 1], &out[k], res, k + 1 != out.len())
                    .is_ok()
            });
            if !ok {
                out.truncate(base);
                out.push(w[1].clone());
            }
        }
    }
    if out.len() == 1 {
        out.push(first.clone());
    }
    out
}
