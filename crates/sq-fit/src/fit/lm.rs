//! One Levenberg–Marquardt run: the problem (points, probes, options, view), its
//! linearisation, the iteration, and the truncated score that ranks its result.

use nalgebra::Point3;

use super::loss::CostSum;
use super::model::{Eval, Mat11, State, Vec11};
use super::terms::{self, hidden_excess, support_deficit, table_gap, table_gap_grad, ProbeGrid};
use super::{Cost, FitOptions};
use crate::view::ViewCheck;

/// One set of points to fit, and what else the fit answers to.
pub(super) struct Problem<'a> {
    pub(super) points: &'a [Point3<f64>],
    pub(super) probes: &'a ProbeGrid,
    pub(super) opts: &'a FitOptions,
    /// The view whose silhouette the shape is held inside, if any.
    pub(super) view: Option<&'a ViewCheck>,
    pub(super) ln_min: f64,
    pub(super) ln_max: f64,
    /// Whether the support term ([`FitOptions::support_weight`]) applies: not
    /// in screening, where a start's axes are still off and the spread along
    /// them overstates the sizes (a diamond's start at 45° would be stretched
    /// into a box).
    pub(super) support: bool,
}

/// Where one LM run ended, and after how many iterations.
pub(super) struct LmOut {
    pub(super) state: State,
    pub(super) iters: usize,
}

/// One state's per-point residuals, Jacobian rows and |residuals| (reordered by σ's
/// median), and the silhouette probes' residuals and rows.
pub(super) struct Lin {
    r: Vec<f64>,
    j: Vec<Vec11>,
    abs: Vec<f64>,
    sil: Vec<(f64, Vec11)>,
}

impl Lin {
    pub(super) fn with_capacity(n: usize) -> Self {
        Self {
            r: Vec::with_capacity(n),
            j: Vec::with_capacity(n),
            abs: Vec::with_capacity(n),
            sil: Vec::new(),
        }
    }
}

impl Problem<'_> {
    fn sigma_of(&self, abs_res: &mut [f64]) -> f64 {
        if abs_res.is_empty() {
            return self.opts.robust.min_sigma;
        }
        let mid = abs_res.len() / 2;
        let (_, med, _) = abs_res.select_nth_unstable_by(mid, f64::total_cmp);
        (1.4826 * *med).max(self.opts.robust.min_sigma)
    }

    /// The hidden-extent weight in effect: none with a table, whose contact, the
    /// mirrored points and the silhouette already bound the shape (and whose
    /// occluded bottom the spread of the points would wrongly call unsupported).
    fn hidden_weight(&self) -> f64 {
        if self.opts.table.is_some() {
            0.0
        } else {
            self.opts.hidden_weight
        }
    }

    /// The support weight in effect: as [`Problem::hidden_weight`], none with a
    /// table (whose occluded bottom and mirrored points it would stretch to).
    fn support_weight(&self) -> f64 {
        if self.opts.table.is_some() || !self.support {
            0.0
        } else {
            self.opts.support_weight
        }
    }

    /// Per-probe weight of the silhouette term (0: off).
    fn silhouette_weight(&self) -> f64 {
        match self.view {
            Some(_) if self.opts.silhouette_weight > 0.0 => {
                self.opts.silhouette_weight * self.points.len() as f64 / self.probes.len() as f64
            }
            _ => 0.0,
        }
    }

    /// Calls `f(r, ∂r/∂step)` for each silhouette probe of `s` outside the silhouette.
    pub(super) fn silhouette(&self, s: &State, f: impl FnMut(f64, &Vec11)) {
        let Some(view) = self.view else {
            return;
        };
        terms::silhouette(view, self.probes, self.opts, s, f);
    }

    fn table_weight(&self) -> f64 {
        self.opts.table_weight * self.points.len() as f64
    }

    /// Robust cost at `s` (loss width `k`), keeping each point's residual and
    /// Jacobian row in `out`: an accepted step's linearisation is the next
    /// iteration's, so each iteration evaluates the points once.
    fn linearize(&self, s: &State, k: f64, out: &mut Lin) -> f64 {
        let ev = Eval::new(s, self.opts.cost);
        out.r.clear();
        out.j.clear();
        out.abs.clear();
        let mut cost = CostSum::new(self.opts.robust.loss, k);
        let mut j = Vec11::zeros();
        for p in self.points {
            let r = ev.residual(p, Some(&mut j));
            out.r.push(r);
            out.j.push(j);
            out.abs.push(r.abs());
            cost.add(r);
        }
        let c = cost.value();
        // the terms besides the points: table contact, hidden extent, silhouette
        let mut extra = 0.0;
        if let Some(pl) = &self.opts.table {
            extra += 0.5 * self.table_weight() * table_gap(s, pl).powi(2);
        }
        if self.hidden_weight() > 0.0 {
            let w = self.hidden_weight() * self.points.len() as f64;
            extra += 0.5 * w * hidden_excess(self.points, s).norm_squared();
        }
        if self.support_weight() > 0.0 {
            let w = self.support_weight() * self.points.len() as f64;
            extra += 0.5 * w * support_deficit(self.points, s).norm_squared();
        }
        out.sil.clear();
        let ws = self.silhouette_weight();
        if ws > 0.0 {
            self.silhouette(s, |r, j| {
                extra += 0.5 * ws * r * r;
                out.sil.push((r, *j));
            });
        }
        c + extra
    }

    pub(super) fn lm(&self, mut s: State, max_iters: usize, bufs: &mut [Lin; 2]) -> LmOut {
        let mut lambda = 1e-3;
        let mut iters = 0;
        let [cur, cand_lin] = bufs;
        // the current state's residuals (for σ) and Jacobian; replaced by accepted steps'
        self.linearize(&s, 1.0, cur);
        let mut sigma = 0.0;
        for _ in 0..max_iters {
            iters += 1;
            if iters <= self.opts.robust.sigma_iters.max(1) {
                sigma = self.sigma_of(&mut cur.abs);
            }
            let k = self.opts.robust.k * sigma;
            let mut h = Mat11::zeros();
            let mut g = Vec11::zeros();
            let mut cost = CostSum::new(self.opts.robust.loss, k);
            for (r, j) in cur.r.iter().zip(&cur.j) {
                let w = cost.add(*r);
                h.syger(w, j, j, 1.0);
                g.axpy(w * r, j, 1.0);
            }
            let mut c0 = cost.value();
            if let Some(pl) = &self.opts.table {
                let wt = self.table_weight();
                let (r0, jt) = table_gap_grad(&s, pl);
                c0 += 0.5 * wt * r0 * r0;
                h.syger(wt, &jt, &jt, 1.0);
                g.axpy(wt * r0, &jt, 1.0);
            }
            if self.hidden_weight() > 0.0 {
                // Gauss–Newton in the sizes; the spreads are held at this state's axes
                let w = self.hidden_weight() * self.points.len() as f64;
                let ex = hidden_excess(self.points, &s);
                for k in 0..3 {
                    if ex[k] > 0.0 {
                        let dk = 2.0 * s.ln_s[k].exp();
                        c0 += 0.5 * w * ex[k] * ex[k];
                        h[(6 + k, 6 + k)] += w * dk * dk;
                        g[6 + k] += w * ex[k] * dk;
                    }
                }
            }
            if self.support_weight() > 0.0 {
                // the same, from below: the deficit falls as the size grows
                let w = self.support_weight() * self.points.len() as f64;
                let df = support_deficit(self.points, &s);
                for k in 0..3 {
                    if df[k] > 0.0 {
                        let dk = 2.0 * s.ln_s[k].exp();
                        c0 += 0.5 * w * df[k] * df[k];
                        h[(6 + k, 6 + k)] += w * dk * dk;
                        g[6 + k] -= w * df[k] * dk;
                    }
                }
            }
            let ws = self.silhouette_weight();
            for (r, j) in &cur.sil {
                c0 += 0.5 * ws * r * r;
                h.syger(ws, j, j, 1.0);
                g.axpy(ws * r, j, 1.0);
            }
            let mut improved = false;
            let mut converged = false;
            for _ in 0..8 {
                let mut a = h;
                for i in 0..11 {
                    a[(i, i)] += lambda * (h[(i, i)] + 1e-12);
                }
                let Some(ch) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let d = -ch.solve(&g);
                let cand = s.step(&d, self.ln_min, self.ln_max);
                let c1 = self.linearize(&cand, k, cand_lin);
                if c1.is_finite() && c1 < c0 {
                    std::mem::swap(cur, cand_lin);
                    converged = (c0 - c1) <= self.opts.tolerance * c0;
                    s = cand;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = true;
                    break;
                }
                lambda *= 8.0;
            }
            if !improved || converged || lambda > 1e9 {
                break;
            }
        }
        LmOut { state: s, iters }
    }

    /// Truncated score for ranking: mean of min(d², τ²) over the points + table term.
    pub(super) fn score(&self, s: &State) -> f64 {
        let ev = Eval::new(s, Cost::Radial);
        let tau2 = self.opts.inlier_distance.powi(2);
        let mut c = 0.0;
        for p in self.points {
            c += ev.residual(p, None).powi(2).min(tau2);
        }
        c /= self.points.len() as f64;
        if let Some(pl) = &self.opts.table {
            c += self.opts.table_weight * table_gap(s, pl).powi(2);
        }
        if self.hidden_weight() > 0.0 {
            c += self.hidden_weight() * hidden_excess(self.points, s).norm_squared();
        }
        if self.support_weight() > 0.0 {
            c += self.support_weight() * support_deficit(self.points, s).norm_squared();
        }
        if self.view.is_some() && self.opts.silhouette_weight > 0.0 {
            // the silhouette energy per point, as the data term counts it
            let mut e = 0.0;
            self.silhouette(s, |r, _| e += r * r);
            c += self.opts.silhouette_weight * e / self.probes.len() as f64;
        }
        c
    }
}
