//! Uniform resampling of a solved profile into `(t, q, qd, qdd)` and the limit check of every
//! sample.

use crate::error::{Error, LimitKind, Result};
use crate::grid::Grid;
use crate::spline::Spline;
use crate::toppra::Profile;

/// The most samples a trajectory may have (about 28 h at 10 ms).
pub const MAX_SAMPLES: usize = 10_000_000;

/// The sampled arrays (row-major, `t.len() × dof`).
#[derive(Debug, Clone, Default)]
pub(crate) struct Samples {
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

/// The worst `|value| / limit` of the samples.
#[derive(Debug, Clone)]
pub(crate) struct Check {
    /// Worst ratio overall, its kind and joint.
    pub worst: f64,
    pub kind: LimitKind,
    pub joint: usize,
    /// Worst velocity ratio of each joint.
    pub vel_ratio: Vec<f64>,
    /// Worst acceleration ratio of each joint.
    pub acc_ratio: Vec<f64>,
    /// Grid intervals holding a sample whose ratio exceeds the refinement threshold.
    pub bad: Vec<bool>,
}

/// `|value| / limit`, infinite for a NaN value so that it can never pass a check.
#[inline]
fn ratio(value: f64, limit: f64) -> f64 {
    let r = value.abs() / limit;
    if r.is_nan() {
        f64::INFINITY
    } else {
        r
    }
}

/// Path state at time `tau` into grid interval `i`: `(s, ṡ, s̈)`.
pub(crate) fn path_state(grid_s: &[f64], p: &Profile, i: usize, tau: f64) -> (f64, f64, f64) {
    let dt = p.t[i + 1] - p.t[i];
    let tau = tau.clamp(0.0, dt);
    let sd0 = p.x[i].sqrt();
    let u = p.u[i];
    let sd = (sd0 + u * tau).max(0.0);
    let s = (grid_s[i] + sd0 * tau + 0.5 * u * tau * tau).clamp(grid_s[i], grid_s[i + 1]);
    (s, sd, u)
}

/// Samples `p` uniformly, at most `period` apart, the last sample exactly at the end; checks
/// every sample against `vel`, `acc`, flagging intervals over `1 + refine_above`.
pub(crate) fn sample(
    spline: &Spline,
    grid: &Grid,
    p: &Profile,
    vel: &[f64],
    acc: &[f64],
    period: f64,
    refine_above: f64,
) -> Result<(Samples, Check)> {
    let dof = spline.dof();
    let n_int = grid.intervals();
    let total = p.t[n_int];
    let steps_f = (total / period).ceil().max(1.0);
    if steps_f.is_nan() || steps_f >= MAX_SAMPLES as f64 {
        return Err(Error::TooManySamples {
            duration: total,
            samples: steps_f + 1.0,
            max: MAX_SAMPLES,
        });
    }
    let steps = steps_f as usize;
    let h = total / steps as f64;
    let ns = steps + 1;
    let mut out = Samples {
        t: Vec::with_capacity(ns),
        q: vec![0.0; ns * dof],
        qd: vec![0.0; ns * dof],
        qdd: vec![0.0; ns * dof],
    };
    let mut check = Check {
        worst: 0.0,
        kind: LimitKind::Velocity,
        joint: 0,
        vel_ratio: vec![0.0; dof],
        acc_ratio: vec![0.0; dof],
        bad: vec![false; n_int],
    };
    let mut d1 = vec![0.0; dof];
    let mut d2 = vec![0.0; dof];
    let mut i = 0;
    for k in 0..ns {
        let tk = if k == steps { total } else { k as f64 * h };
        while i + 1 < n_int && tk > p.t[i + 1] {
            i += 1;
        }
        let (mut s, mut sd, u) = path_state(&grid.s, p, i, tk - p.t[i]);
        if k == steps {
            s = grid.s[n_int];
            sd = 0.0;
        } else if k == 0 {
            s = 0.0;
            sd = 0.0;
        }
        let r = k * dof..(k + 1) * dof;
        spline.eval(grid.seg[i], s, &mut out.q[r.clone()], &mut d1, &mut d2);
        let mut over = false;
        for j in 0..dof {
            let qd = d1[j] * sd;
            let qdd = d1[j] * u + d2[j] * sd * sd;
            out.qd[k * dof + j] = qd;
            out.qdd[k * dof + j] = qdd;
            let rv = ratio(qd, vel[j]);
            let ra = ratio(qdd, acc[j]);
            check.vel_ratio[j] = check.vel_ratio[j].max(rv);
            check.acc_ratio[j] = check.acc_ratio[j].max(ra);
            if rv > check.worst {
                (check.worst, check.kind, check.joint) = (rv, LimitKind::Velocity, j);
            }
            if ra > check.worst {
                (check.worst, check.kind, check.joint) = (ra, LimitKind::Acceleration, j);
            }
            over |= rv.max(ra) > 1.0 + refine_above;
        }
        if over {
            check.bad[i] = true;
        }
        out.t.push(tk);
    }
    Ok((out, check))
}

/// Flags the grid intervals whose state half-way through (in time) exceeds `1 + above` of a
/// limit: a sample-independent hint of where to refine.
pub(crate) fn flag_midpoints(
    spline: &Spline,
    grid: &Grid,
    p: &Profile,
    vel: &[f64],
    acc: &[f64],
    above: f64,
    bad: &mut [bool],
) {
    let dof = spline.dof();
    let mut q = vec![0.0; dof];
    let mut d1 = vec![0.0; dof];
    let mut d2 = vec![0.0; dof];
    for i in 0..grid.intervals() {
        let (s, sd, u) = path_state(&grid.s, p, i, 0.5 * (p.t[i + 1] - p.t[i]));
        spline.eval(grid.seg[i], s, &mut q, &mut d1, &mut d2);
        let over = (0..dof).any(|j| {
            let rv = ratio(d1[j] * sd, vel[j]);
            let ra = ratio(d1[j] * u + d2[j] * sd * sd, acc[j]);
            rv.max(ra) > 1.0 + above
        });
        if over {
            bad[i] = true;
        }
    }
}
