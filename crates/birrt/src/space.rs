//! The configuration space: joint limits and a weighted joint-space metric.

use crate::{Error, Result};
use rand::RngCore;

/// A box-shaped configuration space with a weighted Euclidean metric.
///
/// The distance between two configurations is
/// `d(a, b) = sqrt(Σ_i (w_i · (a_i − b_i))²)` with `w = weights`: with all weights 1 this is the
/// plain Euclidean joint-space distance in radians (OMPL's `RealVectorStateSpace` metric).
///
/// The *extent* of the space is the weighted diagonal of the joint-limit box,
/// `d(lower, upper)` — OMPL's `getMaximumExtent()` for unit weights. Every "normalized" length
/// in this crate (step, resolution) is a fraction of this extent.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// Lower joint limits.
    pub lower: Vec<f64>,
    /// Upper joint limits (each strictly above the lower one).
    pub upper: Vec<f64>,
    /// Positive, finite per-joint weights of the metric.
    pub weights: Vec<f64>,
}

impl Space {
    /// A space with unit weights.
    ///
    /// # Errors
    /// [`Error::InvalidSpace`] if the limits are empty, of different lengths, non-finite or
    /// `lower[i] >= upper[i]`.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        let weights = vec![1.0; lower.len()];
        Self::with_weights(lower, upper, weights)
    }

    /// A space with per-joint metric weights.
    ///
    /// # Errors
    /// As [`Space::new`], and if a weight is not finite and positive or `weights` has another length.
    pub fn with_weights(lower: Vec<f64>, upper: Vec<f64>, weights: Vec<f64>) -> Result<Self> {
        let s = Space {
            lower,
            upper,
            weights,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks the invariants (the fields are public, so [`plan`](crate::plan) calls this again).
    ///
    /// # Errors
    /// [`Error::InvalidSpace`] saying what is wrong.
    pub fn validate(&self) -> Result<()> {
        let n = self.lower.len();
        if n == 0 {
            return Err(Error::InvalidSpace("no joints".into()));
        }
        if self.upper.len() != n || self.weights.len() != n {
            return Err(Error::InvalidSpace(format!(
                "lower has {n} joints, upper {}, weights {}",
                self.upper.len(),
                self.weights.len()
            )));
        }
        for i in 0..n {
            let (lo, hi, w) = (self.lower[i], self.upper[i], self.weights[i]);
            if !lo.is_finite() || !hi.is_finite() {
                return Err(Error::InvalidSpace(format!(
                    "joint {i}: non-finite limits [{lo}, {hi}]"
                )));
            }
            if lo >= hi {
                return Err(Error::InvalidSpace(format!(
                    "joint {i}: lower {lo} >= upper {hi}"
                )));
            }
            if !(w.is_finite() && w > 0.0) {
                return Err(Error::InvalidSpace(format!(
                    "joint {i}: weight {w} is not finite and positive"
                )));
            }
        }
        if !self.extent().is_finite() {
            return Err(Error::InvalidSpace(
                "the weighted diagonal overflows".into(),
            ));
        }
        Ok(())
    }

    /// Number of joints.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Squared weighted distance.
    #[inline]
    pub fn distance_squared(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut s = 0.0;
        for ((x, y), w) in a.iter().zip(b).zip(&self.weights) {
            let d = w * (x - y);
            s += d * d;
        }
        s
    }

    /// Weighted distance `sqrt(Σ (w_i (a_i − b_i))²)`.
    #[inline]
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.distance_squared(a, b).sqrt()
    }

    /// The weighted diagonal of the joint-limit box, `distance(lower, upper)`.
    pub fn extent(&self) -> f64 {
        self.distance(&self.lower, &self.upper)
    }

    /// Whether `q` has the right length, is finite and is within the limits (inclusive).
    pub fn contains(&self, q: &[f64]) -> bool {
        q.len() == self.dim()
            && q.iter()
                .zip(&self.lower)
                .zip(&self.upper)
                .all(|((x, lo), hi)| x.is_finite() && lo <= x && x <= hi)
    }

    /// Checks length and finiteness; returns the first joint outside the limits, if any, as
    /// `(joint, value)`.
    pub(crate) fn check_point(&self, what: &str, q: &[f64]) -> Result<Option<(usize, f64)>> {
        if q.len() != self.dim() {
            return Err(Error::InvalidInput(format!(
                "{what} has {} values, the space has {} joints",
                q.len(),
                self.dim()
            )));
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "{what}: joint {i} is {}",
                q[i]
            )));
        }
        Ok(q.iter()
            .zip(&self.lower)
            .zip(&self.upper)
            .position(|((x, lo), hi)| x < lo || x > hi)
            .map(|i| (i, q[i])))
    }

    /// Writes a configuration drawn uniformly from the joint-limit box into `out`.
    pub fn sample_uniform(&self, rng: &mut dyn RngCore, out: &mut [f64]) {
        for ((o, lo), hi) in out.iter_mut().zip(&self.lower).zip(&self.upper) {
            // 53 random bits → [0, 1).
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            *o = lo + (hi - lo) * u;
        }
    }
}

/// Linear interpolation `out = a + t (b − a)`; `t = 0` gives `a` and `t = 1` gives `b` exactly.
///
/// # Panics
/// If the slices have different lengths.
#[inline]
pub fn interpolate(a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
    assert!(
        a.len() == b.len() && a.len() == out.len(),
        "interpolate: length mismatch"
    );
    if t == 1.0 {
        out.copy_from_slice(b);
        return;
    }
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x + t * (y - x);
    }
}
