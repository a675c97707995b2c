//! The robust loss of the residuals, summed as they come: the Cauchy cost as one
//! logarithm of a running product rather than one per point.

use super::Loss;

/// `Σ ln xᵢ` over factors `xᵢ ≥ 1`, kept as the product's mantissa and binary
/// exponent: one logarithm per sum instead of one per term (the Cauchy cost is a
/// sum of logarithms, and a logarithm costs as much as the rest of its term).
/// The mantissa is renormalised into [1, 2) after every factor, so the product
/// cannot overflow; a non-finite factor makes the sum non-finite.
pub(super) struct LnSum {
    mantissa: f64,
    exponent: i64,
    nonfinite: f64,
}

impl LnSum {
    pub(super) fn new() -> Self {
        Self {
            mantissa: 1.0,
            exponent: 0,
            nonfinite: 0.0,
        }
    }

    #[inline]
    pub(super) fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.nonfinite += x;
            return;
        }
        const EXP: u64 = 0x7ff << 52;
        let bits = (self.mantissa * x).to_bits();
        self.exponent += ((bits & EXP) >> 52) as i64 - 1023;
        self.mantissa = f64::from_bits((bits & !EXP) | (1023 << 52));
    }

    pub(super) fn value(&self) -> f64 {
        self.mantissa.ln() + self.exponent as f64 * std::f64::consts::LN_2 + self.nonfinite
    }
}

/// The robust cost of a set of residuals, summed as they come.
pub(super) struct CostSum {
    loss: Loss,
    k: f64,
    plain: f64,
    logs: LnSum,
}

impl CostSum {
    pub(super) fn new(loss: Loss, k: f64) -> Self {
        Self {
            loss,
            k,
            plain: 0.0,
            logs: LnSum::new(),
        }
    }

    /// Adds `ρ(r)`; returns the IRLS weight of `r`.
    #[inline]
    pub(super) fn add(&mut self, r: f64) -> f64 {
        match self.loss {
            Loss::Cauchy => {
                let x = 1.0 + (r / self.k).powi(2);
                self.logs.add(x);
                1.0 / x
            }
            l => {
                let (rho, w) = loss(l, r, self.k);
                self.plain += rho;
                w
            }
        }
    }

    pub(super) fn value(&self) -> f64 {
        match self.loss {
            Loss::Cauchy => 0.5 * self.k * self.k * self.logs.value(),
            _ => self.plain,
        }
    }
}

#[inline]
pub(super) fn loss(l: Loss, r: f64, k: f64) -> (f64, f64) {
    // (ρ(r), weight)
    match l {
        Loss::Squared => (0.5 * r * r, 1.0),
        Loss::Huber => {
            let a = r.abs();
            if a <= k {
                (0.5 * r * r, 1.0)
            } else {
                (k * a - 0.5 * k * k, k / a)
            }
        }
        Loss::Cauchy => {
            let z = (r / k).powi(2);
            (0.5 * k * k * (1.0 + z).ln(), 1.0 / (1.0 + z))
        }
    }
}
