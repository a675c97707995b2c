//! The collision re-check of the smoothed path: sample it densely, and where it is invalid or
//! strays from the polyline, insert points of the polyline (its segments' midpoints, or the
//! valid point nearest one) as waypoints and rebuild.

use crate::error::{Error, Result};
use crate::options::TimingOptions;
use crate::spline::Spline;

/// Where on an offending segment's chord a waypoint is inserted: the first of
/// these fractions whose state is valid, the midpoint first.
const INSERT_AT: [f64; 5] = [0.5, 1.0 / 3.0, 2.0 / 3.0, 0.25, 0.75];

/// Distance from `q` to the segment `[a, b]` (Euclidean, joint space).
fn segment_distance(q: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let mut dd = 0.0;
    let mut dq = 0.0;
    for j in 0..q.len() {
        let d = b[j] - a[j];
        dd += d * d;
        dq += (q[j] - a[j]) * d;
    }
    let lambda = if dd > 0.0 {
        (dq / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut e = 0.0;
    for j in 0..q.len() {
        let r = q[j] - a[j] - lambda * (b[j] - a[j]);
        e += r * r;
    }
    e.sqrt()
}

/// The input waypoints enclosing position `p` of the augmented list (`orig[p]` is the input
/// index of an original waypoint, `None` for an inserted one): the last original at or
/// before `p`, the first at or after `p + 1`.
fn enclosing(orig: &[Option<usize>], p: usize) -> (usize, usize) {
    let from = orig[..=p].iter().rev().find_map(|o| *o).unwrap_or(0);
    let to = orig[p + 1..].iter().find_map(|o| *o).unwrap_or(from);
    (from, to)
}

/// The smoothed path of `waypoints` after the re-check, and for each input waypoint its index
/// in the waypoint list the spline was built from.
pub(crate) fn recheck(
    waypoints: &[Vec<f64>],
    opts: &TimingOptions,
    valid: &mut dyn FnMut(&[f64]) -> bool,
    resolution: f64,
) -> Result<(Spline, Vec<usize>)> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(Error::InvalidOption {
            name: "resolution",
            value: resolution,
            expected: "finite and > 0 (rad)",
        });
    }
    for (index, w) in waypoints.iter().enumerate() {
        if !valid(w) {
            return Err(Error::InvalidWaypoint { index });
        }
    }
    let dof = waypoints[0].len();
    let mut pts: Vec<Vec<f64>> = waypoints.to_vec();
    let mut orig: Vec<Option<usize>> = (0..waypoints.len()).map(Some).collect();
    let mut q = vec![0.0; dof];
    let mut offending: Vec<usize> = Vec::new();
    let mut round = 0;
    loop {
        let sp = Spline::new(&pts);
        offending.clear();
        for seg in 0..sp.segments() {
            let (a, b) = (sp.knots()[seg], sp.knots()[seg + 1]);
            let n = ((b - a) * sp.max_speed(seg) / resolution).ceil().max(1.0) as usize;
            let (p0, p1) = (sp.point(seg), sp.point(seg + 1));
            for i in 1..n {
                let s = a + (b - a) * i as f64 / n as f64;
                sp.eval_q(seg, s, &mut q);
                if segment_distance(&q, p0, p1) > opts.max_deviation || !valid(&q) {
                    offending.push(seg);
                    break;
                }
            }
        }
        // The first list position of each knot.
        let mut first_of_knot = vec![usize::MAX; sp.segments() + 1];
        for (p, &k) in sp.input_knot().iter().enumerate().rev() {
            first_of_knot[k] = p;
        }
        if offending.is_empty() {
            let index = orig
                .iter()
                .enumerate()
                .filter_map(|(p, o)| o.map(|_| p))
                .collect();
            return Ok((sp, index));
        }
        if round == opts.max_recheck_rounds {
            let (from, to) = enclosing(&orig, first_of_knot[offending[0] + 1] - 1);
            return Err(Error::RecheckFailed {
                rounds: round,
                segments: offending.len(),
                from,
                to,
            });
        }
        // Insert a point of each offending segment's chord just before the segment's end knot.
        let mut next_pts = Vec::with_capacity(pts.len() + offending.len());
        let mut next_orig = Vec::with_capacity(pts.len() + offending.len());
        let mut off = offending.iter().peekable();
        for p in 0..pts.len() {
            if let Some(&&seg) = off.peek() {
                if p == first_of_knot[seg + 1] {
                    let (p0, p1) = (sp.point(seg), sp.point(seg + 1));
                    // The chord's midpoint, or the valid point nearest it among a few
                    // fractions: a planner checks its edges at discrete states, which
                    // the midpoint need not be one of.
                    let at = |t: f64| -> Vec<f64> {
                        p0.iter().zip(p1).map(|(x, y)| x + t * (y - x)).collect()
                    };
                    let Some(mid) = INSERT_AT.iter().map(|&t| at(t)).find(|q| valid(q)) else {
                        let (from, to) = enclosing(&orig, p - 1);
                        return Err(Error::InvalidPolyline { from, to });
                    };
                    next_pts.push(mid);
                    next_orig.push(None);
                    off.next();
                }
            }
            next_pts.push(std::mem::take(&mut pts[p]));
            next_orig.push(orig[p]);
        }
        pts = next_pts;
        orig = next_orig;
        round += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_segment() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert!((segment_distance(&[1.0, 1.0], &a, &b) - 1.0).abs() < 1e-15);
        assert!((segment_distance(&[3.0, 0.0], &a, &b) - 1.0).abs() < 1e-15);
        assert!((segment_distance(&[-1.0, 1.0], &a, &b) - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn enclosing_originals() {
        let orig = [Some(0), None, Some(1), None, None, Some(2)];
        assert_eq!(enclosing(&orig, 0), (0, 1));
        assert_eq!(enclosing(&orig, 1), (0, 1));
        assert_eq!(enclosing(&orig, 3), (1, 2));
    }
}
