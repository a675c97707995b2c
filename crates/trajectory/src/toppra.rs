//! TOPP-RA (Pham & Pham 2018): controllable sets by a backward pass, then the greedy forward
//! pass, on a grid over the path parameter `s`.
//!
//! Variables per grid interval `i` (length `Δ_i`): `x_i = ṡ²` at `s_i` and `u_i = s̈`, constant
//! over the interval, so `x(s) = x_i + 2 (s − s_i) u_i` in between. Constraints, all linear
//! in `(u, x)`, at three points `σ ∈ {s_i, s_i + Δ_i/2, s_{i+1}}` of every interval with
//! `x(σ) = x_i + 2 (σ − s_i) u`:
//! - acceleration: `|q_j'(σ) u + q_j''(σ) x(σ)| ≤ a_j`. At the two ends this is toppra's
//!   *interpolation* scheme (its default for `JointAccelerationConstraint`); the middle point
//!   is ours: inside an interval the acceleration is a cubic in `s`, and constraining its
//!   middle cuts the overshoot between gridpoints about fourfold, so the sampled trajectory
//!   nearly always meets the limits on the first solve;
//! - velocity: `|q_j'(σ)|² x(σ) ≤ v_j²` at the start and the middle (the end is the next
//!   interval's start, enforced through its controllable set);
//! - reaching the next controllable set: `0 ≤ x + 2Δ_i u ≤ K_{i+1}`.
//!
//! Every right-hand side is ≥ 0, so `(u, x) = (0, 0)` is always feasible and each controllable
//! set is an interval `[0, K_i]`. Each constraint is kept as the bound on `u` it gives, linear
//! in `x`. The backward step's 2-variable LP (maximise `x`) is solved exactly by eliminating
//! `u`: `x` is feasible iff the smallest upper bound `U(x)` is at least the largest lower bound
//! `L(x)`, and Newton's method on the concave piecewise-linear gap `U − L` finds the largest
//! such `x` in a few O(constraints) steps (each step's root is the Fourier–Motzkin bound of
//! one pair of constraints). The forward step's LP (maximise `u` at the known `x_i`) is 1-D:
//! `U(x_i)`, on the upper bounds the backward pass stored.

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::spline::Spline;

/// Cap on `x = ṡ²` where no constraint bounds it (the clamped ends, where `q' = 0`).
const X_CAP: f64 = 1e8;

/// Below this `|coefficient of u|` a constraint is treated as a bound on `x` alone.
const U_COEF_EPS: f64 = 1e-10;

/// A bound on `u` linear in `x`: `u ≤ g − b x` (an upper bound) or `u ≥ g − b x` (a lower
/// bound).
#[derive(Debug, Clone, Copy)]
struct Bound {
    g: f64,
    b: f64,
}

impl Bound {
    /// Padding of a stored stage's upper bounds: never the smallest.
    const NONE: Bound = Bound {
        g: f64::INFINITY,
        b: 0.0,
    };

    #[inline]
    fn at(self, x: f64) -> f64 {
        self.g - self.b * x
    }
}

/// The solved path velocity profile on a grid.
#[derive(Debug, Clone)]
pub(crate) struct Profile {
    /// `ṡ²` at each gridpoint (`x_0 = x_N = 0`).
    pub x: Vec<f64>,
    /// `s̈` on each interval.
    pub u: Vec<f64>,
    /// Time at each gridpoint (`t_0 = 0`).
    pub t: Vec<f64>,
}

/// The constraints of one interval: upper and lower bounds on `u`, and the bound on `x` from
/// those that do not involve `u`.
struct Stage {
    upper: Vec<Bound>,
    lower: Vec<Bound>,
    x_max: f64,
}

impl Stage {
    fn with_capacity(n: usize) -> Self {
        Stage {
            upper: Vec::with_capacity(n),
            lower: Vec::with_capacity(n),
            x_max: X_CAP,
        }
    }

    fn clear(&mut self, x_max: f64) {
        self.upper.clear();
        self.lower.clear();
        self.x_max = x_max;
    }

    /// Adds `|a u + b x| ≤ c` (`c > 0`): `u ≤ c/|a| − (b/a) x` and `u ≥ −c/|a| − (b/a) x`.
    #[inline]
    fn push_abs(&mut self, a: f64, b: f64, c: f64) {
        let m = a.abs();
        if m <= U_COEF_EPS {
            let bb = b.abs();
            if bb > 0.0 {
                self.x_max = self.x_max.min(c / bb);
            }
            return;
        }
        let g = c / m;
        let slope = b / a;
        self.upper.push(Bound { g, b: slope });
        self.lower.push(Bound { g: -g, b: slope });
    }

    /// Adds `0 ≤ x + 2Δ u ≤ k`.
    fn push_next(&mut self, two_delta: f64, k: f64) {
        let inv = 1.0 / two_delta;
        self.upper.push(Bound { g: k * inv, b: inv });
        self.lower.push(Bound { g: 0.0, b: inv });
    }

    /// The largest `x` for which some `u` satisfies every constraint.
    ///
    /// `U` is concave, `L` convex and `U(0) ≥ 0 ≥ L(0)`, so the answer is the largest root of
    /// the concave `U − L`. Newton's method from the right on the piecewise-linear gap is
    /// exact: the active pieces' root is the Fourier–Motzkin bound of that pair of
    /// constraints, it never undershoots, and each step activates a new pair, so it ends after
    /// a few steps (at most one per constraint).
    fn max_x(&self) -> f64 {
        let mut x = self.x_max;
        for _ in 0..self.upper.len() + self.lower.len() + 2 {
            let lv = max_at(&self.lower, x);
            let uv = min_at(&self.upper, x);
            if uv >= lv - 1e-12 * (1.0 + uv.abs().max(lv.abs())) {
                return x;
            }
            // The active pieces (found again by the same arithmetic, so `==` is exact).
            let l = self.lower[self.lower.iter().position(|c| c.at(x) == lv).unwrap_or(0)];
            let p = self.upper[self.upper.iter().position(|c| c.at(x) == uv).unwrap_or(0)];
            // U − L = (p.g − l.g) − (p.b − l.b) x on the active pieces.
            let slope = p.b - l.b;
            let next = if slope > 0.0 {
                ((p.g - l.g) / slope).max(0.0)
            } else {
                0.0
            };
            if next >= x {
                return x;
            }
            x = next;
        }
        x
    }

    /// The same by brute force over every pair (for the tests).
    #[cfg(test)]
    fn max_x_pairs(&self) -> f64 {
        let mut x = self.x_max;
        for l in &self.lower {
            for p in &self.upper {
                let slope = p.b - l.b;
                if slope > 0.0 {
                    x = x.min((p.g - l.g) / slope);
                }
            }
        }
        x.max(0.0)
    }
}

/// The largest bound at `x` (branch-free: `maxsd`).
#[inline]
fn max_at(bounds: &[Bound], x: f64) -> f64 {
    bounds.iter().fold(f64::NEG_INFINITY, |m, c| m.max(c.at(x)))
}

/// The smallest bound at `x` (branch-free: `minsd`).
#[inline]
fn min_at(bounds: &[Bound], x: f64) -> f64 {
    bounds.iter().fold(f64::INFINITY, |m, c| m.min(c.at(x)))
}

/// Reusable buffers of [`solve`].
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    /// `q'`, `q''` (`dof` each) and the velocity bound on `x` at the half-gridpoints: index
    /// `2i` is gridpoint `i`, `2i + 1` the middle of interval `i`.
    d1: Vec<f64>,
    d2: Vec<f64>,
    x_vel: Vec<f64>,
    q: Vec<f64>,
    k: Vec<f64>,
    /// Every interval's upper bounds on `u`, [`stride`] per interval (padded).
    upper: Vec<Bound>,
}

/// Upper bounds on `u` per interval: one per joint at each of the 3 points, the velocity at
/// the middle, the next controllable set.
fn stride(dof: usize) -> usize {
    3 * dof + 2
}

/// Fills the stage constraints of interval `i` (length `delta`): acceleration at its start,
/// middle and end (`x` there is `x_i + 2 (s − s_i) u`), velocity at its start and middle.
fn build_stage(
    stage: &mut Stage,
    i: usize,
    delta: f64,
    sc: &Scratch,
    dof: usize,
    acc: &[f64],
    k_next: f64,
) {
    let p = |h: usize| {
        (
            &sc.d1[h * dof..(h + 1) * dof],
            &sc.d2[h * dof..(h + 1) * dof],
        )
    };
    stage.clear(sc.x_vel[2 * i]);
    let (a0, b0) = p(2 * i);
    let (am, bm) = p(2 * i + 1);
    let (a1, b1) = p(2 * i + 2);
    for j in 0..dof {
        stage.push_abs(a0[j], b0[j], acc[j]);
        stage.push_abs(am[j] + delta * bm[j], bm[j], acc[j]);
        stage.push_abs(a1[j] + 2.0 * delta * b1[j], b1[j], acc[j]);
    }
    // x + Δu ≤ x_vel(middle).
    let inv = 1.0 / delta;
    stage.upper.push(Bound {
        g: sc.x_vel[2 * i + 1] * inv,
        b: inv,
    });
    stage.push_next(2.0 * delta, k_next);
}

/// Runs TOPP-RA on `grid` for limits `vel`, `acc` (per joint, already scaled), rest to rest.
pub(crate) fn solve(
    spline: &Spline,
    grid: &Grid,
    vel: &[f64],
    acc: &[f64],
    sc: &mut Scratch,
) -> Result<Profile> {
    let dof = spline.dof();
    let n = grid.intervals();
    let np = n + 1;
    let nh = 2 * n + 1;
    let stride = stride(dof);
    sc.d1.resize(nh * dof, 0.0);
    sc.d2.resize(nh * dof, 0.0);
    sc.x_vel.resize(nh, 0.0);
    sc.q.resize(dof, 0.0);
    sc.k.resize(np, 0.0);
    sc.upper.clear();
    sc.upper.resize(n * stride, Bound::NONE);
    for h in 0..nh {
        let i = h / 2;
        let seg = grid.seg[i.min(n - 1)];
        let s = if h % 2 == 0 {
            grid.s[i]
        } else {
            0.5 * (grid.s[i] + grid.s[i + 1])
        };
        let r = h * dof..(h + 1) * dof;
        spline.eval(
            seg,
            s,
            &mut sc.q,
            &mut sc.d1[r.clone()],
            &mut sc.d2[r.clone()],
        );
        let mut xv = X_CAP;
        for j in 0..dof {
            let a = sc.d1[h * dof + j];
            if a != 0.0 {
                xv = xv.min(vel[j] * vel[j] / (a * a));
            }
        }
        sc.x_vel[h] = xv;
    }

    // Backward pass: controllable sets [0, k_i]; keep each stage's upper bounds.
    let mut stage = Stage::with_capacity(stride);
    sc.k[n] = 0.0;
    for i in (0..n).rev() {
        let delta = grid.s[i + 1] - grid.s[i];
        build_stage(&mut stage, i, delta, sc, dof, acc, sc.k[i + 1]);
        sc.k[i] = stage.max_x();
        sc.upper[i * stride..i * stride + stage.upper.len()].copy_from_slice(&stage.upper);
    }
    let (k, upper) = (&sc.k, &sc.upper);

    // Forward greedy pass from rest: the largest u keeping x_{i+1} controllable.
    let mut x = vec![0.0; np];
    let mut u = vec![0.0; n];
    for i in 0..n {
        let two_delta = 2.0 * (grid.s[i + 1] - grid.s[i]);
        let hi = min_at(&upper[i * stride..(i + 1) * stride], x[i]);
        let next = (x[i] + two_delta * hi).clamp(0.0, k[i + 1]);
        x[i + 1] = if i + 1 == n { 0.0 } else { next };
        u[i] = (x[i + 1] - x[i]) / two_delta;
    }

    // Times: t_{i+1} = t_i + 2Δ / (√x_i + √x_{i+1}).
    let mut t = vec![0.0; np];
    for i in 0..n {
        let v = x[i].sqrt() + x[i + 1].sqrt();
        let dt = 2.0 * (grid.s[i + 1] - grid.s[i]) / v;
        if v <= 0.0 || !dt.is_finite() {
            return Err(Error::Infeasible { s: grid.s[i] });
        }
        t[i + 1] = t[i] + dt;
    }
    Ok(Profile { x, u, t })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_joint_stage() {
        // |u| ≤ A, 0 ≤ x + 2Δu ≤ k: x ≤ k + 2ΔA (full deceleration).
        let mut st = Stage::with_capacity(4);
        st.clear(X_CAP);
        let (a, delta, k) = (3.0, 0.1, 2.0);
        st.push_abs(1.0, 0.0, a);
        st.push_next(2.0 * delta, k);
        assert!((st.max_x() - (k + 2.0 * delta * a)).abs() < 1e-12);
        assert!((st.max_x_pairs() - (k + 2.0 * delta * a)).abs() < 1e-12);
        let hi = min_at(&st.upper, 1.0);
        assert!((hi - ((k - 1.0) / (2.0 * delta)).min(a)).abs() < 1e-12);
        // A constraint without u bounds x alone.
        st.push_abs(0.0, 4.0, 2.0);
        assert_eq!(st.x_max, 0.5);
        assert_eq!(st.max_x(), 0.5);
    }

    #[test]
    fn newton_matches_all_pairs() {
        // Random stages shaped like the real ones (|a u + b x| ≤ c pairs plus the K rows).
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut st = Stage::with_capacity(32);
        let mut bounded = 0;
        for _ in 0..5000 {
            st.clear(X_CAP);
            for _ in 0..14 {
                let (a, b, c) = (rnd(), 3.0 * rnd(), 10.0 * (1.0 + rnd()));
                st.push_abs(a, b, c);
            }
            let (delta, k) = (0.05 * (1.0 + rnd()), 5.0 * (1.0 + rnd()));
            st.push_next(2.0 * delta, k);
            let (a, b) = (st.max_x(), st.max_x_pairs());
            assert!((a - b).abs() <= 1e-9 * (1.0 + b), "{a} vs {b}");
            if b < X_CAP {
                bounded += 1;
            }
        }
        assert!(bounded > 4000);
    }

    #[test]
    fn straight_line_rests_at_both_ends() {
        let w = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        let sp = Spline::new(&w);
        let g = Grid::new(&sp, 8, 100, f64::INFINITY);
        let p = solve(&sp, &g, &[1.0, 1.0], &[2.0, 2.0], &mut Scratch::default()).unwrap();
        assert_eq!(p.x[0], 0.0);
        assert_eq!(*p.x.last().unwrap(), 0.0);
        assert!(p.x[1..p.x.len() - 1].iter().all(|&x| x > 0.0));
        assert!(p.t.windows(2).all(|w| w[1] > w[0]));
    }
}
