//! The TOPP-RA grid over the path parameter.

use crate::spline::Spline;

/// How many times the first and the last grid interval are halved towards the path's ends.
pub(crate) const END_GRADING: usize = 6;

/// Gridpoints `s_0 = 0 < … < s_N = L`, every spline knot among them.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    /// The gridpoints.
    pub s: Vec<f64>,
    /// The spline segment of each interval `[s_i, s_{i+1}]` (`N` entries).
    pub seg: Vec<usize>,
    /// The grid index of each spline knot.
    pub knot_index: Vec<usize>,
}

impl Grid {
    /// Splits segment `k` (length `h_k`, path length `L`) uniformly into
    /// `max(per_segment, ceil(min_total · h_k / L), ceil(h_k / max_step))` intervals.
    pub(crate) fn new(
        spline: &Spline,
        per_segment: usize,
        min_total: usize,
        max_step: f64,
    ) -> Self {
        let knots = spline.knots();
        let m = spline.segments();
        let total = spline.length();
        let mut s = Vec::with_capacity(m * per_segment + min_total + 1);
        let mut seg = Vec::with_capacity(s.capacity());
        let mut knot_index = Vec::with_capacity(m + 1);
        s.push(0.0);
        knot_index.push(0);
        for k in 0..m {
            let (a, b) = (knots[k], knots[k + 1]);
            let share = (min_total as f64 * (b - a) / total).ceil() as usize;
            let by_step = ((b - a) / max_step).ceil();
            let by_step = if by_step.is_finite() && by_step < 1e7 {
                by_step as usize
            } else {
                1
            };
            let n = per_segment.max(share).max(by_step).max(1);
            for i in 1..=n {
                s.push(if i == n {
                    b
                } else {
                    a + (b - a) * i as f64 / n as f64
                });
                seg.push(k);
            }
            knot_index.push(s.len() - 1);
        }
        let mut g = Grid { s, seg, knot_index };
        g.grade_ends();
        g
    }

    /// Splits the first and the last interval geometrically ([`END_GRADING`] halvings each).
    ///
    /// At the clamped ends `q' = 0`, so the joint acceleration there is `q'' ṡ²` whatever
    /// `s̈`: leaving rest (`ṡ = 0`) is limited by the path's curvature, and the first interval
    /// costs about 2.4× the time of the continuous optimum over it. Halving it repeatedly makes
    /// that loss negligible for a dozen extra gridpoints.
    fn grade_ends(&mut self) {
        if self.intervals() == 1 {
            self.refine(&[true], 2);
        }
        let n = self.intervals();
        let (s0, s1) = (self.s[0], self.s[1]);
        let (e0, e1) = (self.s[n - 1], self.s[n]);
        let mut s = Vec::with_capacity(self.s.len() + 2 * END_GRADING);
        let mut seg = Vec::with_capacity(s.capacity());
        s.push(s0);
        for k in (1..=END_GRADING).rev() {
            s.push(s0 + (s1 - s0) / (1u64 << k) as f64);
            seg.push(self.seg[0]);
        }
        let last_seg = self.seg[n - 1];
        s.extend_from_slice(&self.s[1..n]);
        seg.extend_from_slice(&self.seg[..n - 1]);
        for k in 1..=END_GRADING {
            s.push(e1 - (e1 - e0) / (1u64 << k) as f64);
            seg.push(last_seg);
        }
        s.push(e1);
        seg.push(last_seg);
        // Every inner knot index moves by the points added before it.
        let shift = END_GRADING;
        let last = self.knot_index.len() - 1;
        for (k, ki) in self.knot_index.iter_mut().enumerate() {
            if k == last {
                *ki = s.len() - 1;
            } else if k > 0 {
                *ki += shift;
            }
        }
        self.s = s;
        self.seg = seg;
    }

    /// Number of intervals.
    pub(crate) fn intervals(&self) -> usize {
        self.s.len() - 1
    }

    /// Splits every interval `i` with `split[i]` into `parts` equal intervals.
    pub(crate) fn refine(&mut self, split: &[bool], parts: usize) {
        let n = self.intervals();
        let extra = split.iter().filter(|&&b| b).count() * (parts - 1);
        let mut s = Vec::with_capacity(self.s.len() + extra);
        let mut seg = Vec::with_capacity(n + extra);
        let mut knot_index = Vec::with_capacity(self.knot_index.len());
        let mut next_knot = 0;
        s.push(self.s[0]);
        for i in 0..n {
            if self.knot_index[next_knot] == i {
                knot_index.push(s.len() - 1);
                next_knot += 1;
            }
            let (a, b) = (self.s[i], self.s[i + 1]);
            let p = if split[i] { parts } else { 1 };
            for k in 1..p {
                s.push(a + (b - a) * k as f64 / p as f64);
                seg.push(self.seg[i]);
            }
            s.push(b);
            seg.push(self.seg[i]);
        }
        knot_index.push(s.len() - 1);
        debug_assert_eq!(knot_index.len(), self.knot_index.len());
        self.s = s;
        self.seg = seg;
        self.knot_index = knot_index;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_interval_is_graded_at_both_ends() {
        let sp = Spline::new(&[vec![0.0], vec![1.0]]);
        let g = Grid::new(&sp, 1, 1, f64::INFINITY);
        assert_eq!(g.intervals(), 2 + 2 * END_GRADING);
        assert!(g.s.windows(2).all(|p| p[1] > p[0]));
        assert_eq!(g.knot_index, vec![0, g.intervals()]);
    }

    #[test]
    fn knots_are_gridpoints_and_refine_keeps_them() {
        let w = vec![vec![0.0], vec![1.0], vec![1.1], vec![3.0]];
        let sp = Spline::new(&w);
        let mut g = Grid::new(&sp, 4, 30, f64::INFINITY);
        for (k, &gi) in g.knot_index.iter().enumerate() {
            assert_eq!(g.s[gi], sp.knots()[k]);
        }
        assert!(g.intervals() >= 30 + 2 * END_GRADING);
        assert!(g.s[1] - g.s[0] < 0.05 * (g.s[END_GRADING + 1] - g.s[END_GRADING]));
        assert_eq!(g.seg.len(), g.intervals());
        assert!(g.s.windows(2).all(|p| p[1] > p[0]));
        let n = g.intervals();
        let split: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
        g.refine(&split, 2);
        assert_eq!(g.intervals(), n + split.iter().filter(|b| **b).count());
        for (k, &gi) in g.knot_index.iter().enumerate() {
            assert_eq!(g.s[gi], sp.knots()[k]);
        }
        for i in 0..g.intervals() {
            let k = g.seg[i];
            assert!(g.s[i + 1] > g.s[i]);
            assert!(g.s[i] >= sp.knots()[k] && g.s[i + 1] <= sp.knots()[k + 1]);
        }
    }
}
