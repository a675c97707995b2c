//! The smooth path: a clamped C2 cubic spline through the waypoints, parameterised by
//! cumulative joint-space chord length.

/// Two consecutive waypoints closer than this (Euclidean, rad) are one knot.
pub(crate) const DUPLICATE_DISTANCE: f64 = 1e-9;

/// A clamped (zero end slope) C2 cubic spline `q(s)` through distinct waypoints, with knots at
/// the cumulative chord lengths `s_k = Σ |w_k − w_{k−1}|`.
#[derive(Debug, Clone)]
pub(crate) struct Spline {
    dof: usize,
    /// Knot parameters, strictly increasing, `knots[0] = 0`.
    knots: Vec<f64>,
    /// The knots' configurations, `knots.len() × dof`, row-major.
    points: Vec<f64>,
    /// Per segment and joint: `[a, b, c, d]` of `a + b t + c t² + d t³`, `t = s − s_k`.
    coef: Vec<[f64; 4]>,
    /// For every input waypoint, the knot it became.
    input_knot: Vec<usize>,
}

impl Spline {
    /// Builds the spline; `waypoints` are validated (≥ 2, same length ≥ 1, finite).
    pub(crate) fn new(waypoints: &[Vec<f64>]) -> Self {
        let dof = waypoints[0].len();
        let mut knots = vec![0.0];
        let mut points = waypoints[0].clone();
        let mut input_knot = Vec::with_capacity(waypoints.len());
        input_knot.push(0);
        for w in &waypoints[1..] {
            let last = &points[points.len() - dof..];
            let d = dist(last, w);
            if d > DUPLICATE_DISTANCE {
                knots.push(knots[knots.len() - 1] + d);
                points.extend_from_slice(w);
            }
            input_knot.push(knots.len() - 1);
        }
        let mut sp = Spline {
            dof,
            knots,
            points,
            coef: Vec::new(),
            input_knot,
        };
        sp.fit();
        sp
    }

    /// Solves the clamped moment system (one tridiagonal factorisation shared by the joints)
    /// and fills the per-segment polynomial coefficients.
    fn fit(&mut self) {
        let m = self.knots.len() - 1; // segments
        let dof = self.dof;
        self.coef = vec![[0.0; 4]; m * dof];
        if m == 0 {
            return;
        }
        let h: Vec<f64> = self.knots.windows(2).map(|w| w[1] - w[0]).collect();
        let n = m + 1;
        // Tridiagonal rows: sub[i] M_{i-1} + diag[i] M_i + sup[i] M_{i+1} = rhs[i].
        let mut diag = vec![0.0; n];
        let mut sub = vec![0.0; n];
        let mut sup = vec![0.0; n];
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        for i in 1..m {
            sub[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i];
        }
        sub[m] = h[m - 1];
        diag[m] = 2.0 * h[m - 1];
        // Thomas forward elimination of the matrix (shared by every joint).
        let mut cp = vec![0.0; n];
        let mut den = vec![0.0; n];
        den[0] = diag[0];
        cp[0] = sup[0] / den[0];
        for i in 1..n {
            den[i] = diag[i] - sub[i] * cp[i - 1];
            cp[i] = sup[i] / den[i];
        }
        let mut rhs = vec![0.0; n];
        let mut mom = vec![0.0; n];
        for j in 0..dof {
            let y = |k: usize| self.points[k * dof + j];
            let slope = |k: usize| (y(k + 1) - y(k)) / h[k];
            rhs[0] = 6.0 * slope(0);
            for i in 1..m {
                rhs[i] = 6.0 * (slope(i) - slope(i - 1));
            }
            rhs[m] = -6.0 * slope(m - 1);
            // Forward substitution, then back substitution.
            mom[0] = rhs[0] / den[0];
            for i in 1..n {
                mom[i] = (rhs[i] - sub[i] * mom[i - 1]) / den[i];
            }
            for i in (0..n - 1).rev() {
                mom[i] -= cp[i] * mom[i + 1];
            }
            for k in 0..m {
                let hk = h[k];
                let (m0, m1) = (mom[k], mom[k + 1]);
                let b = slope(k) - hk * (2.0 * m0 + m1) / 6.0;
                self.coef[k * dof + j] = [y(k), b, 0.5 * m0, (m1 - m0) / (6.0 * hk)];
            }
        }
    }

    /// Number of joints.
    pub(crate) fn dof(&self) -> usize {
        self.dof
    }

    /// Number of segments (0 when every waypoint is the same).
    pub(crate) fn segments(&self) -> usize {
        self.knots.len() - 1
    }

    /// The knot parameters.
    pub(crate) fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The total length (the last knot).
    pub(crate) fn length(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// The configuration at knot `k`.
    pub(crate) fn point(&self, k: usize) -> &[f64] {
        &self.points[k * self.dof..(k + 1) * self.dof]
    }

    /// For every input waypoint, the knot it became.
    pub(crate) fn input_knot(&self) -> &[usize] {
        &self.input_knot
    }

    /// The segment holding `s` (binary search).
    #[cfg(test)]
    pub(crate) fn segment(&self, s: f64) -> usize {
        let m = self.segments();
        let i = self.knots.partition_point(|&k| k <= s);
        i.saturating_sub(1).min(m - 1)
    }

    /// `q(s)` on segment `seg`.
    pub(crate) fn eval_q(&self, seg: usize, s: f64, q: &mut [f64]) {
        let t = s - self.knots[seg];
        let c = &self.coef[seg * self.dof..(seg + 1) * self.dof];
        for (qj, [a, b, c2, d]) in q.iter_mut().zip(c) {
            *qj = a + t * (b + t * (c2 + t * d));
        }
    }

    /// `q(s)`, `q'(s)` and `q''(s)` on segment `seg`.
    pub(crate) fn eval(&self, seg: usize, s: f64, q: &mut [f64], d1: &mut [f64], d2: &mut [f64]) {
        let t = s - self.knots[seg];
        let c = &self.coef[seg * self.dof..(seg + 1) * self.dof];
        for j in 0..self.dof {
            let [a, b, c2, d] = c[j];
            q[j] = a + t * (b + t * (c2 + t * d));
            d1[j] = b + t * (2.0 * c2 + 3.0 * d * t);
            d2[j] = 2.0 * c2 + 6.0 * d * t;
        }
    }

    /// An upper bound of `max_j |q_j'(s)|` over segment `seg` (exact: the maximum of each
    /// quadratic over the segment).
    pub(crate) fn max_speed(&self, seg: usize) -> f64 {
        let h = self.knots[seg + 1] - self.knots[seg];
        let c = &self.coef[seg * self.dof..(seg + 1) * self.dof];
        let mut best: f64 = 0.0;
        for &[_, b, c2, d] in c {
            let f = |t: f64| (b + t * (2.0 * c2 + 3.0 * d * t)).abs();
            best = best.max(f(0.0)).max(f(h));
            if d != 0.0 {
                let tv = -c2 / (3.0 * d);
                if tv > 0.0 && tv < h {
                    best = best.max(f(tv));
                }
            }
        }
        best
    }
}

/// Euclidean distance between two configurations.
pub(crate) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wps() -> Vec<Vec<f64>> {
        vec![
            vec![0.0, 0.0],
            vec![1.0, 0.5],
            vec![1.0, 0.5],
            vec![2.0, -0.5],
            vec![2.5, 0.0],
        ]
    }

    #[test]
    fn interpolates_and_is_clamped_and_c2() {
        let w = wps();
        let sp = Spline::new(&w);
        assert_eq!(sp.segments(), 3);
        assert_eq!(sp.input_knot(), &[0, 1, 1, 2, 3]);
        let (mut q, mut d1, mut d2) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        for (i, wp) in w.iter().enumerate() {
            let k = sp.input_knot()[i];
            let s = sp.knots()[k];
            let seg = sp.segment(s);
            sp.eval(seg, s, &mut q, &mut d1, &mut d2);
            for j in 0..2 {
                assert!((q[j] - wp[j]).abs() < 1e-12, "{q:?} vs {wp:?}");
            }
        }
        // Clamped ends.
        sp.eval(0, 0.0, &mut q, &mut d1, &mut d2);
        assert!(d1.iter().all(|v| v.abs() < 1e-12));
        let l = sp.length();
        sp.eval(2, l, &mut q, &mut d1, &mut d2);
        assert!(d1.iter().all(|v| v.abs() < 1e-12), "{d1:?}");
        // Continuity of q' and q'' at interior knots.
        for k in 1..sp.segments() {
            let s = sp.knots()[k];
            let (mut qa, mut a1, mut a2) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
            sp.eval(k - 1, s, &mut qa, &mut a1, &mut a2);
            sp.eval(k, s, &mut q, &mut d1, &mut d2);
            for j in 0..2 {
                assert!((qa[j] - q[j]).abs() < 1e-12);
                assert!((a1[j] - d1[j]).abs() < 1e-9);
                assert!((a2[j] - d2[j]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn max_speed_bounds_samples() {
        let sp = Spline::new(&wps());
        let (mut q, mut d1, mut d2) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        for seg in 0..sp.segments() {
            let bound = sp.max_speed(seg);
            let (a, b) = (sp.knots()[seg], sp.knots()[seg + 1]);
            for i in 0..=100 {
                let s = a + (b - a) * i as f64 / 100.0;
                sp.eval(seg, s, &mut q, &mut d1, &mut d2);
                assert!(d1.iter().all(|v| v.abs() <= bound + 1e-12));
            }
        }
    }
}
