//! Edge (straight joint-space segment) checking, path checking and straight-line moves.

use crate::space::interpolate;
use crate::{Error, Result, Space, Validity};

/// Upper bound on the number of sub-segments of one edge check (guards against a
/// vanishing resolution overflowing the index arithmetic).
const MAX_SEGMENTS: usize = 1 << 30;

/// Relative slack of [`check_path`]'s joint-limit test (floating-point rounding only).
const LIMIT_TOLERANCE: f64 = 1e-12;

/// Number of sub-segments of an edge of weighted length `len` at absolute resolution `res`:
/// `max(1, ceil(len / res))`, as OMPL's `validSegmentCount`.
#[inline]
pub(crate) fn segments(len: f64, res: f64) -> usize {
    let n = (len / res).ceil();
    if n >= MAX_SEGMENTS as f64 {
        MAX_SEGMENTS
    } else if n >= 1.0 {
        n as usize
    } else {
        1
    }
}

/// The state `v/n` of the way from `a` to `b` (`0 < v < n`), computed so that the edges
/// `a → b` and `b → a` give bitwise the same states: from the nearer end, and the midpoint as
/// `a/2 + b/2`. Thus a path checked in one direction (a goal-tree edge grows from the goal)
/// re-checks identically in the other.
#[inline]
pub(crate) fn edge_point(a: &[f64], b: &[f64], v: u64, n: u64, out: &mut [f64]) {
    let twice = 2 * v;
    if twice == n {
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o = 0.5 * x + 0.5 * y;
        }
    } else if twice < n {
        let t = v as f64 / n as f64;
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o = x + t * (y - x);
        }
    } else {
        let t = (n - v) as f64 / n as f64;
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o = y + t * (x - y);
        }
    }
}

/// Core edge check: `b` first (if `check_end`), then the interior states
/// `a + k/n (b − a)`, `k = 1..n−1`, `n = segments(d(a, b), res_abs)`, in bisection order
/// (midpoint, then the quarter points, then the eighths, ...). Every interior state is
/// checked exactly once. `a` is never checked. Returns the parameter of the first invalid
/// state found.
#[inline]
pub(crate) fn check_edge<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    scratch: &mut V::Scratch,
    a: &[f64],
    b: &[f64],
    res_abs: f64,
    check_end: bool,
    buf: &mut [f64],
    checks: &mut usize,
) -> std::result::Result<(), f64> {
    if check_end {
        *checks += 1;
        if !validity.is_valid(scratch, b) {
            return Err(1.0);
        }
    }
    let n = segments(space.distance(a, b), res_abs);
    if n <= 1 {
        return Ok(());
    }
    let n64 = n as u64;
    let nf = n as f64;
    // Level l splits [0, n] at floor(j n / 2^l), j = 0..2^l. The odd j are new at level l
    // unless they coincide with an (even, older) neighbour. At the level where 2^l >= n every
    // integer in 0..=n has appeared.
    let mut level = 1u32;
    loop {
        let count = 1u64 << level;
        let mut j = 1u64;
        while j < count {
            let v = (j * n64) >> level;
            if v != 0 && v != ((j - 1) * n64) >> level && v != ((j + 1) * n64) >> level {
                edge_point(a, b, v, n64, buf);
                *checks += 1;
                if !validity.is_valid(scratch, buf) {
                    return Err(v as f64 / nf);
                }
            }
            j += 2;
        }
        if count >= n64 {
            return Ok(());
        }
        level += 1;
    }
}

fn check_resolution(resolution: f64) -> Result<()> {
    if resolution.is_finite() && resolution > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidOptions(format!(
            "resolution {resolution} is not finite and positive"
        )))
    }
}

/// Checks the edge from `a` to `b`: first `b`, then the interior states in bisection order
/// (midpoint, quarter points, ...), so a collision in the middle is found after one check.
///
/// `resolution` is normalized: the states checked are at most `resolution ·`
/// [`Space::extent`] apart (OMPL's state validity checking resolution). `a` is assumed valid
/// and not checked; `buf` (length = dimension) holds the interpolated states. Returns the
/// parameter `t ∈ (0, 1]` of an invalid state if one is found (with the bisection order this
/// is not necessarily the one closest to `a`).
///
/// # Panics
/// If `a`, `b` and `buf` do not all have the space's dimension.
pub fn edge_valid<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    scratch: &mut V::Scratch,
    a: &[f64],
    b: &[f64],
    resolution: f64,
    buf: &mut [f64],
) -> std::result::Result<(), f64> {
    let mut checks = 0;
    check_edge(
        space,
        validity,
        scratch,
        a,
        b,
        resolution * space.extent(),
        true,
        buf,
        &mut checks,
    )
}

/// Re-checks a whole path: every vertex (including the limits) and every edge at `resolution`
/// (normalized, as in [`edge_valid`]; tests use a quarter of the planner's).
///
/// Returns `Err((i, t))` if the configuration `interpolate(path[i], path[i + 1], t)` was found
/// invalid (a one-vertex path reports `(0, 0.0)`). A vertex of the wrong length, non-finite or
/// outside the joint limits (beyond a rounding slack of 1e-12 of the joint's range) is
/// reported as invalid, and so is every path if the space or the
/// resolution is malformed (`(0, NaN)`). An empty path is valid.
pub fn check_path<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    path: &[Vec<f64>],
    resolution: f64,
) -> std::result::Result<(), (usize, f64)> {
    check_path_with(space, validity, &mut validity.scratch(), path, resolution)
}

/// [`check_path`] with the caller's scratch, for callers that check many short
/// paths (the straight moves of every grasp candidate) and should not allocate
/// one per path.
pub fn check_path_with<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    scratch: &mut V::Scratch,
    path: &[Vec<f64>],
    resolution: f64,
) -> std::result::Result<(), (usize, f64)> {
    if space.validate().is_err() || check_resolution(resolution).is_err() {
        return Err((0, f64::NAN));
    }
    let mut checks = 0;
    check_path_abs(
        space,
        validity,
        scratch,
        path,
        resolution * space.extent(),
        &mut checks,
    )
}

/// Where vertex `k` of a path of `len` vertices sits as `(edge, t)`.
fn vertex_position(k: usize, len: usize) -> (usize, f64) {
    if k + 1 < len || k == 0 {
        (k, 0.0)
    } else {
        (k - 1, 1.0)
    }
}

pub(crate) fn check_path_abs<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    scratch: &mut V::Scratch,
    path: &[Vec<f64>],
    res_abs: f64,
    checks: &mut usize,
) -> std::result::Result<(), (usize, f64)> {
    if path.is_empty() {
        return Ok(());
    }
    // Interpolated vertices may round a few ulps past a limit that an endpoint sits on.
    let inside = |q: &[f64]| {
        q.len() == space.dim()
            && q.iter()
                .zip(&space.lower)
                .zip(&space.upper)
                .all(|((x, lo), hi)| {
                    let tol = LIMIT_TOLERANCE * (hi - lo);
                    x.is_finite() && *x >= lo - tol && *x <= hi + tol
                })
    };
    if let Some(k) = path.iter().position(|q| !inside(q)) {
        return Err(vertex_position(k, path.len()));
    }
    *checks += 1;
    if !validity.is_valid(scratch, &path[0]) {
        return Err((0, 0.0));
    }
    let mut buf = vec![0.0; space.dim()];
    for (i, w) in path.windows(2).enumerate() {
        check_edge(
            space, validity, scratch, &w[0], &w[1], res_abs, true, &mut buf, checks,
        )
        .map_err(|t| (i, t))?;
    }
    Ok(())
}

/// A straight joint-space move from `a` to `b`, e.g. a short approach or lift: checks `a`, `b`
/// and the segment at `resolution` (normalized, as in [`edge_valid`]) and returns the
/// `n + 1` evenly spaced states `a, …, b` that were checked (bit for bit) (`n = ceil(d(a, b) /
/// (resolution · extent))`, at least 1).
///
/// # Errors
/// [`Error::InvalidSpace`], [`Error::InvalidOptions`] for a bad resolution,
/// [`Error::InvalidInput`] if `a` or `b` has the wrong length, is not finite or is outside the
/// joint limits, and [`Error::SegmentBlocked`] with the parameter of an invalid state found.
pub fn straight_line<V: Validity + ?Sized>(
    space: &Space,
    validity: &V,
    a: &[f64],
    b: &[f64],
    resolution: f64,
) -> Result<Vec<Vec<f64>>> {
    space.validate()?;
    check_resolution(resolution)?;
    for (what, q) in [("segment start", a), ("segment end", b)] {
        if let Some((j, v)) = space.check_point(what, q)? {
            return Err(Error::InvalidInput(format!(
                "{what}: joint {j} = {v} outside [{}, {}]",
                space.lower[j], space.upper[j]
            )));
        }
    }
    let mut scratch = validity.scratch();
    let blocked = |t: f64, scratch: &mut V::Scratch| {
        let mut q = vec![0.0; a.len()];
        interpolate(a, b, t, &mut q);
        Error::SegmentBlocked {
            t,
            reason: validity.explain(scratch, &q),
        }
    };
    if !validity.is_valid(&mut scratch, a) {
        return Err(blocked(0.0, &mut scratch));
    }
    let res_abs = resolution * space.extent();
    let mut buf = vec![0.0; a.len()];
    let mut checks = 0;
    if let Err(t) = check_edge(
        space,
        validity,
        &mut scratch,
        a,
        b,
        res_abs,
        true,
        &mut buf,
        &mut checks,
    ) {
        return Err(blocked(t, &mut scratch));
    }
    let n = segments(space.distance(a, b), res_abs);
    Ok((0..=n)
        .map(|k| {
            if k == 0 {
                a.to_vec()
            } else if k == n {
                b.to_vec()
            } else {
                let mut q = vec![0.0; a.len()];
                edge_point(a, b, k as u64, n as u64, &mut q);
                q
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Records every checked x (first coordinate); invalid where `x ∈ [lo, hi]`.
    struct Recorder {
        seen: Mutex<Vec<f64>>,
        lo: f64,
        hi: f64,
    }
    impl Validity for Recorder {
        type Scratch = ();
        fn scratch(&self) {}
        fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
            self.seen.lock().unwrap().push(q[0]);
            !(self.lo..=self.hi).contains(&q[0])
        }
    }
    fn rec(lo: f64, hi: f64) -> Recorder {
        Recorder {
            seen: Mutex::new(vec![]),
            lo,
            hi,
        }
    }

    #[test]
    fn every_interior_state_once_in_bisection_order() {
        let space = Space::new(vec![0.0], vec![1.0]).unwrap();
        for n in 1..200usize {
            let r = rec(2.0, 3.0);
            let mut buf = [0.0];
            // Edge [0, 1] at resolution exactly 1/n of the extent (1.0), slightly enlarged so
            // that ceil gives n.
            let res = 1.0 / n as f64 * (1.0 + 1e-9);
            edge_valid(&space, &r, &mut (), &[0.0], &[1.0], res, &mut buf).unwrap();
            let seen = r.seen.into_inner().unwrap();
            assert_eq!(seen[0], 1.0, "end first");
            let mut ks: Vec<usize> = seen[1..]
                .iter()
                .map(|x| (x * n as f64).round() as usize)
                .collect();
            if n >= 2 {
                assert_eq!(ks[0], n / 2, "midpoint first (n = {n})");
            }
            if n >= 4 {
                // The next two are near the quarter points.
                let q: Vec<f64> = seen[2..4].to_vec();
                assert!(
                    (q[0] - 0.25).abs() <= 0.5 / n as f64 + 1e-12 + 0.25 / n as f64,
                    "{q:?} n={n}"
                );
                assert!((q[1] - 0.75).abs() <= 1.0 / n as f64 + 1e-12, "{q:?} n={n}");
            }
            ks.sort_unstable();
            assert_eq!(ks, (1..n).collect::<Vec<_>>(), "n = {n}");
        }
    }

    #[test]
    fn collision_in_the_middle_found_with_two_checks() {
        let space = Space::new(vec![0.0], vec![1.0]).unwrap();
        let r = rec(0.45, 0.55);
        let mut buf = [0.0];
        let e = edge_valid(&space, &r, &mut (), &[0.0], &[1.0], 0.001, &mut buf);
        assert_eq!(e, Err(0.5));
        assert_eq!(r.seen.into_inner().unwrap().len(), 2);
        // A blocked end is found with one check.
        let r = rec(0.9, 1.0);
        assert_eq!(
            edge_valid(&space, &r, &mut (), &[0.0], &[1.0], 0.001, &mut buf),
            Err(1.0)
        );
        assert_eq!(r.seen.into_inner().unwrap().len(), 1);
    }

    #[test]
    fn edge_states_are_the_same_in_both_directions() {
        let (a, b) = ([0.1, -2.3, 1.7], [-1.9, 2.2, 0.3000001]);
        for n in 2..40u64 {
            let (mut p, mut q) = ([0.0; 3], [0.0; 3]);
            for v in 1..n {
                edge_point(&a, &b, v, n, &mut p);
                edge_point(&b, &a, n - v, n, &mut q);
                assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits), "n {n} v {v}");
                let t = v as f64 / n as f64;
                for k in 0..3 {
                    assert!((p[k] - (a[k] + t * (b[k] - a[k]))).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn resolution_is_a_fraction_of_the_extent() {
        // Extent of [0, 3] × [0, 4] is 5; resolution 0.01 → states 0.05 apart.
        let space = Space::new(vec![0.0, 0.0], vec![3.0, 4.0]).unwrap();
        let r = rec(10.0, 11.0);
        let mut buf = [0.0; 2];
        edge_valid(
            &space,
            &r,
            &mut (),
            &[0.0, 0.0],
            &[1.0, 0.0],
            0.01,
            &mut buf,
        )
        .unwrap();
        // 1.0 / 0.05 = 20 segments: the end + 19 interior states.
        assert_eq!(r.seen.into_inner().unwrap().len(), 20);
        assert_eq!(segments(0.0, 0.1), 1);
        assert_eq!(segments(1.0, 1e-300), MAX_SEGMENTS);
    }
}
