//! The fit's unknowns and the per-point residual: the LM state (pose, log sizes,
//! exponents), its step, and the residual with its analytic Jacobian.

use nalgebra::{
    Isometry3, Matrix3, Point3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3,
};

use super::Cost;
use crate::superquadric::{LnF, Superquadric, EPS_MAX, EPS_MIN};

/// A step, or a gradient, in the 11 step parameters `[τ, ρ, ln a, ln b, ln c, ε1, ε2]`.
pub(super) type Vec11 = SVector<f64, 11>;
/// The normal equations' matrix.
pub(super) type Mat11 = SMatrix<f64, 11, 11>;

/// LM state.
#[derive(Debug, Clone, Copy)]
pub(super) struct State {
    pub(super) rot: UnitQuaternion<f64>,
    pub(super) t: Vector3<f64>,
    pub(super) ln_s: Vector3<f64>,
    pub(super) e: [f64; 2],
}

impl State {
    pub(super) fn of(sq: &Superquadric) -> Self {
        Self {
            rot: sq.pose.rotation,
            t: sq.pose.translation.vector,
            ln_s: sq.scale.map(f64::ln),
            e: sq.epsilon,
        }
    }

    pub(super) fn sq(&self) -> Superquadric {
        Superquadric {
            pose: Isometry3::from_parts(Translation3::from(self.t), self.rot),
            scale: self.ln_s.map(f64::exp),
            epsilon: self.e,
        }
    }

    pub(super) fn step(&self, d: &Vec11, ln_min: f64, ln_max: f64) -> Self {
        let tau = Vector3::new(d[0], d[1], d[2]);
        let rho = Vector3::new(d[3], d[4], d[5]);
        Self {
            t: self.t + self.rot * tau,
            rot: self.rot * UnitQuaternion::from_scaled_axis(rho),
            ln_s: Vector3::new(d[6], d[7], d[8])
                .zip_map(&self.ln_s, |a, b| (a + b).clamp(ln_min, ln_max)),
            e: [
                (self.e[0] + d[9]).clamp(EPS_MIN, EPS_MAX),
                (self.e[1] + d[10]).clamp(EPS_MIN, EPS_MAX),
            ],
        }
    }
}

/// Precomputed per-state constants.
pub(super) struct Eval {
    rt: Matrix3<f64>,
    t: Vector3<f64>,
    inv_s: Vector3<f64>,
    e1: f64,
    e2: f64,
    sqrt_abc: f64,
    cost: Cost,
}

impl Eval {
    pub(super) fn new(s: &State, cost: Cost) -> Self {
        let scale = s.ln_s.map(f64::exp);
        Self {
            rt: s.rot.to_rotation_matrix().into_inner().transpose(),
            t: s.t,
            inv_s: scale.map(|v| 1.0 / v),
            e1: s.e[0],
            e2: s.e[1],
            sqrt_abc: (scale.x * scale.y * scale.z).sqrt(),
            cost,
        }
    }

    /// Residual of one point; with `jac`, also its gradient w.r.t. the 11 step
    /// parameters `[τ, ρ, ln a, ln b, ln c, ε1, ε2]`.
    #[inline(always)]
    pub(super) fn residual(&self, p: &Point3<f64>, jac: Option<&mut Vec11>) -> f64 {
        const TINY: f64 = 1e-10;
        let q = self.rt * (p.coords - self.t);
        let (e1, e2) = (self.e1, self.e2);
        let l = LnF::new(&q, &self.inv_s, e1, e2, TINY);
        let (lx, ly, lf, ls, lg, lw) = (l.lx, l.ly, l.lf, l.ls, l.lg, l.lw);
        let (ax, ay, az) = (l.ax, l.ay, l.az);
        let qn = q.norm();
        let mut h = 0.0;
        let (r, dr_dlf, dr_de1_explicit, dr_dlnabc) = match self.cost {
            Cost::Radial => {
                h = (-0.5 * e1 * lf).exp();
                (qn * (1.0 - h), qn * 0.5 * e1 * h, qn * 0.5 * lf * h, 0.0)
            }
            Cost::SolinaBajcsy => {
                let pw = (e1 * lf).exp();
                let k = self.sqrt_abc;
                (
                    k * (pw - 1.0),
                    k * e1 * pw,
                    k * pw * lf,
                    0.5 * k * (pw - 1.0),
                )
            }
        };
        if let Some(j) = jac {
            let (wg, ww, su, sv) = (l.wg, l.ww, l.su, l.sv);
            let k1 = 2.0 / e1;
            let sgn = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
            // ∂lnF/∂q
            let gq = Vector3::new(
                wg * su * k1 * self.inv_s.x / ax * sgn(q.x),
                wg * sv * k1 * self.inv_s.y / ay * sgn(q.y),
                ww * k1 * self.inv_s.z / az * sgn(q.z),
            );
            let mut dq = gq * dr_dlf;
            if self.cost == Cost::Radial && qn > 0.0 {
                dq += q * ((1.0 - h) / qn);
            }
            let dlf_la = -wg * su * k1;
            let dlf_lb = -wg * sv * k1;
            let dlf_lc = -ww * k1;
            let dlf_e2 = wg / e1 * (ls - 2.0 / e2 * (su * lx + sv * ly));
            let dlf_e1 = -(wg * lg + ww * lw) / e1;
            let rot = dq.cross(&q);
            j[0] = -dq.x;
            j[1] = -dq.y;
            j[2] = -dq.z;
            j[3] = rot.x;
            j[4] = rot.y;
            j[5] = rot.z;
            j[6] = dr_dlf * dlf_la + dr_dlnabc;
            j[7] = dr_dlf * dlf_lb + dr_dlnabc;
            j[8] = dr_dlf * dlf_lc + dr_dlnabc;
            j[9] = dr_dlf * dlf_e1 + dr_de1_explicit;
            j[10] = dr_dlf * dlf_e2;
        }
        r
    }
}
