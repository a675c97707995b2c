//! Path post-processing, in the order the planner runs it: shortcutting (`shortcut`: random
//! full and partial shortcuts in passes until the length converges, then the deterministic
//! pass), tightening against the clearance (`tighten`), resampling (here); and the
//! validity-checking context [`Checker`] they share.

mod shortcut;
mod tighten;

pub(crate) use shortcut::{shortcut_converging, shortcut_deterministic, Shortcuts};
pub(crate) use tighten::{tighten, Tighten};

use crate::edge::{check_edge, segments};
use crate::space::interpolate;
use crate::{Space, Validity};

/// A validity checker with its scratch, an interpolation buffer and a check counter.
pub(crate) struct Checker<'p, V: Validity + ?Sized> {
    pub space: &'p Space,
    validity: &'p V,
    scratch: V::Scratch,
    buf: Vec<f64>,
    pub checks: usize,
    /// Clearance the states of new edges keep ([`Checker::new_edge_all`]); 0 for none.
    keep: f64,
    /// The path's fixed ends and their clearance (capped at `keep`): an edge from an end
    /// closer than `keep` keeps only what the end has, or it could never leave it.
    ends: Vec<(Vec<f64>, f64)>,
}

/// The test of the states of new edges: valid with a clearance to spare.
struct Clear<'a, V: ?Sized> {
    v: &'a V,
    c: f64,
}

impl<V: Validity + ?Sized> Validity for Clear<'_, V> {
    type Scratch = V::Scratch;
    fn scratch(&self) -> V::Scratch {
        self.v.scratch()
    }
    #[inline]
    fn is_valid(&self, s: &mut V::Scratch, q: &[f64]) -> bool {
        self.v.is_valid_with_clearance(s, q, self.c)
    }
}

impl<'p, V: Validity + ?Sized> Checker<'p, V> {
    pub fn new(space: &'p Space, validity: &'p V) -> Self {
        Checker {
            space,
            validity,
            scratch: validity.scratch(),
            buf: vec![0.0; space.dim()],
            checks: 0,
            keep: 0.0,
            ends: Vec::new(),
        }
    }

    /// New edges from now on keep `keep` of clearance, or what the fixed ends `start` and
    /// `goal` of the path have if less, on edges from them. 0 (or a validity without a
    /// clearance measure) for plain validity.
    pub fn keep_clearance(&mut self, keep: f64, start: &[f64], goal: &[f64]) {
        self.ends.clear();
        self.keep = 0.0;
        if keep <= 0.0 {
            return;
        }
        for q in [start, goal] {
            let Some(c) = self.clearance(q, keep) else {
                return;
            };
            self.ends.push((q.to_vec(), c.min(keep)));
        }
        self.keep = keep;
    }

    /// Edge check of a new edge (one the smoother adds): as [`edge_all`](Self::edge_all),
    /// every state also keeping the clearance set by [`keep_clearance`](Self::keep_clearance).
    pub fn new_edge_all(&mut self, a: &[f64], b: &[f64], res: &[f64], check_end: bool) -> bool {
        let mut c = self.keep;
        for (q, cq) in &self.ends {
            if q.as_slice() == a || q.as_slice() == b {
                c = c.min(*cq);
            }
        }
        if c <= 0.0 {
            return self.edge_all(a, b, res, check_end);
        }
        let clear = Clear {
            v: self.validity,
            c,
        };
        res.iter().enumerate().all(|(k, &r)| {
            check_edge(
                self.space,
                &clear,
                &mut self.scratch,
                a,
                b,
                r,
                check_end && k == 0,
                &mut self.buf,
                &mut self.checks,
            )
            .is_ok()
        })
    }

    #[inline]
    pub fn valid(&mut self, q: &[f64]) -> bool {
        self.checks += 1;
        self.validity.is_valid(&mut self.scratch, q)
    }

    pub fn explain(&mut self, q: &[f64]) -> Option<String> {
        self.validity.explain(&mut self.scratch, q)
    }

    /// The validity's clearance at `q` (see [`Validity::clearance`]); `None` if it has none.
    #[inline]
    pub fn clearance(&mut self, q: &[f64], up_to: f64) -> Option<f64> {
        self.validity.clearance(&mut self.scratch, q, up_to)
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

/// Length of the flat path `pts`.
pub(crate) fn path_len(space: &Space, pts: &[f64]) -> f64 {
    let dim = space.dim();
    pts.chunks_exact(dim)
        .zip(pts.chunks_exact(dim).skip(1))
        .map(|(a, b)| space.distance(a, b))
        .sum()
}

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
