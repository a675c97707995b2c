//! Numeric inverse kinematics: damped least squares (Levenberg–Marquardt) with
//! joint-limit clamping and seeded random restarts, in the spirit of TRAC-IK's
//! restarted KDL solver but with adaptive damping and a step acceptance test.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::data::{Data, IkScratch};
use crate::error::{Error, Result};
use crate::frame::{check_isometry, log_so3, Frame};
use crate::model::Model;

/// Options of [`Model::ik`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Position tolerance, metres.
    pub position_tolerance: f64,
    /// Orientation tolerance, radians (angle of the residual rotation).
    pub rotation_tolerance: f64,
    /// Total iteration budget over all restarts.
    pub max_iterations: usize,
    /// Iterations before a start that has not converged is abandoned.
    pub iterations_per_start: usize,
    /// Optional wall-clock budget (checked every few iterations).
    pub max_time: Option<Duration>,
    /// Seed of the random restarts.
    pub seed: u64,
    /// Weight of the orientation error (metres per radian) in the damped step.
    pub rotation_weight: f64,
    /// A joint held at its initial value (the redundancy parameter of a 7-DOF
    /// arm, swept by the IK sampler); `None` moves every joint.
    pub locked_joint: Option<usize>,
    /// Stall cut: every `stall_window` iterations of a start, the start is
    /// abandoned for a random restart unless its cost fell below `stall_ratio` of
    /// what it was a window before. LM in a local minimum otherwise spends the rest
    /// of `iterations_per_start` there; 0 turns the cut off (a warm-started solve
    /// that must stay near its initial guess wants that).
    pub stall_window: usize,
    /// See `stall_window`.
    pub stall_ratio: f64,
    /// Random restarts after a start that did not converge; off, the solve is
    /// local: one start from the initial guess (a warm-started solve whose
    /// answer must stay near it has no use for a far one).
    pub restarts: bool,
    /// Joints the step would push past a limit are held at it and the step is
    /// solved again for the others (an active set), instead of clamping the
    /// step afterwards. Clamped, a redundant arm whose solution lies along a
    /// limit crawls there until the budget runs out; held, the other joints
    /// take up the motion. A step inside the limits is the same either way.
    pub hold_limits: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-5,
            rotation_tolerance: 1e-4,
            max_iterations: 3000,
            iterations_per_start: 60,
            max_time: None,
            seed: 0,
            rotation_weight: 0.5,
            locked_joint: None,
            stall_window: 5,
            stall_ratio: 0.5,
            restarts: true,
            hold_limits: false,
        }
    }
}

/// A solution of [`Model::ik`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint vector, within limits.
    pub q: Vec<f64>,
    /// Iterations used (over all starts).
    pub iterations: usize,
    /// Random restarts used.
    pub restarts: usize,
    /// Final position error, metres.
    pub position_error: f64,
    /// Final orientation error, radians.
    pub rotation_error: f64,
}

/// Outcome of [`Model::ik_into`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkStats {
    /// Whether the tolerances were met.
    pub converged: bool,
    /// Iterations used.
    pub iterations: usize,
    /// Random restarts used.
    pub restarts: usize,
    /// Best position error, metres.
    pub position_error: f64,
    /// Best orientation error, radians.
    pub rotation_error: f64,
}

#[inline]
fn pose_error(tool: &Frame, target: &Frame, w: f64) -> (Vector6<f64>, f64, f64) {
    let ep = target.p - tool.p;
    let eo = log_so3(&(target.r * tool.r.transpose()));
    let (pn, on) = (ep.norm(), eo.norm());
    (
        Vector6::new(ep.x, ep.y, ep.z, w * eo.x, w * eo.y, w * eo.z),
        pn,
        on,
    )
}

impl Model {
    /// Solves IK for the tool frame at `target` (in the base frame), starting from
    /// `initial` (or the middle of the joint ranges), then from seeded random
    /// configurations until the tolerances are met or the budget is spent.
    ///
    /// # Errors
    /// [`Error::InvalidPose`] for a non-finite or non-unit target, the errors of
    /// [`Model::check_q`] for a bad `initial`, and [`Error::IkNotReached`] when the
    /// budget runs out.
    pub fn ik(
        &self,
        data: &mut Data,
        target: &Isometry3<f64>,
        initial: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<IkSolution> {
        check_isometry(target)?;
        if !(opts.position_tolerance > 0.0 && opts.rotation_tolerance > 0.0) {
            return Err(Error::InvalidArgument(
                "IK tolerances must be positive".into(),
            ));
        }
        let init = match initial {
            Some(q) => {
                self.check_q(q)?;
                q.to_vec()
            }
            None => self.mid_configuration(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let stats = self.ik_into(data, &Frame::from_isometry(target), &init, &mut rng, opts);
        if stats.converged {
            Ok(IkSolution {
                q: data.ik.q.clone(),
                iterations: stats.iterations,
                restarts: stats.restarts,
                position_error: stats.position_error,
                rotation_error: stats.rotation_error,
            })
        } else {
            Err(Error::IkNotReached {
                iterations: stats.iterations,
                restarts: stats.restarts,
                position_error: stats.position_error,
                rotation_error: stats.rotation_error,
            })
        }
    }

    /// The allocation-free core of [`Model::ik`] for hot loops: no input checks,
    /// the result (or the best configuration seen) is left in [`Model::ik_result`].
    pub fn ik_into<R: Rng + ?Sized>(
        &self,
        data: &mut Data,
        target: &Frame,
        init: &[f64],
        rng: &mut R,
        opts: &IkOptions,
    ) -> IkStats {
        let n = self.dof();
        let w = opts.rotation_weight;
        let dist = (target.p - self.reach_centre()).norm();
        if dist > self.reach() + opts.position_tolerance {
            data.ik.q.copy_from_slice(init);
            return IkStats {
                converged: false,
                iterations: 0,
                restarts: 0,
                position_error: dist - self.reach(),
                rotation_error: f64::INFINITY,
            };
        }
        let start = opts.max_time.map(|_| Instant::now());
        let mut scratch = std::mem::replace(&mut data.ik, IkScratch::new(0));
        scratch.q.copy_from_slice(init);
        self.clamp(&mut scratch.q);
        let locked = opts
            .locked_joint
            .filter(|&k| k < n)
            .map(|k| (k, scratch.q[k]));
        let mut total = 0usize;
        let mut restarts = 0usize;
        let mut best_cost = f64::INFINITY;
        let (mut best_p, mut best_o) = (f64::INFINITY, f64::INFINITY);
        let mut converged = false;
        'starts: loop {
            self.fk_unchecked(data, &scratch.q);
            let (mut e, mut pn, mut on) = pose_error(&data.tool, target, w);
            let mut cost = e.norm_squared();
            let mut lambda_scale = 1.0;
            let mut it = 0;
            // J Jᵀ (lower triangle) of the weighted Jacobian at the current q; it and
            // `data.jacobian` stay valid across rejected steps, where q does not move.
            let mut jjt = Matrix6::<f64>::zeros();
            let mut jacobian_current = false;
            let mut checkpoint = cost;
            loop {
                if cost < best_cost {
                    best_cost = cost;
                    best_p = pn;
                    best_o = on;
                    scratch.best.copy_from_slice(&scratch.q);
                }
                if pn < opts.position_tolerance && on < opts.rotation_tolerance {
                    converged = true;
                    break 'starts;
                }
                if total >= opts.max_iterations {
                    break 'starts;
                }
                if let (Some(t0), Some(limit)) = (start, opts.max_time) {
                    if total % 16 == 0 && t0.elapsed() > limit {
                        break 'starts;
                    }
                }
                if it >= opts.iterations_per_start {
                    break;
                }
                if opts.stall_window > 0 && it > 0 && it % opts.stall_window == 0 {
                    if cost > opts.stall_ratio * checkpoint {
                        break;
                    }
                    checkpoint = cost;
                }
                it += 1;
                total += 1;
                if !jacobian_current {
                    self.jacobian_from_fk(data);
                    // J with weighted orientation rows, and its J Jᵀ (6×6, fixed size;
                    // Cholesky reads only the lower triangle).
                    let jac = &mut data.jacobian;
                    for c in 0..n {
                        for r in 3..6 {
                            jac[(r, c)] *= w;
                        }
                    }
                    if let Some((k, _)) = locked {
                        jac.column_mut(k).fill(0.0);
                    }
                    jjt = gram(jac.as_slice(), None);
                    jacobian_current = true;
                }
                let jac = &data.jacobian;
                // Damping grows with the error (Sugihara) and when steps fail.
                let lambda = (0.5 * cost + 1e-6) * lambda_scale;
                let Some(y) = damped(jjt, lambda, &e) else {
                    break;
                };
                for c in 0..n {
                    scratch.dq[c] = jac.fixed_view::<6, 1>(0, c).dot(&y);
                }
                if opts.hold_limits && !self.hold_at_limits(jac, &e, lambda, &mut scratch) {
                    break;
                }
                for c in 0..n {
                    scratch.cand[c] = scratch.q[c] + scratch.dq[c];
                }
                self.clamp(&mut scratch.cand);
                self.fk_unchecked(data, &scratch.cand);
                let (e2, pn2, on2) = pose_error(&data.tool, target, w);
                let cost2 = e2.norm_squared();
                if cost2 < cost {
                    std::mem::swap(&mut scratch.q, &mut scratch.cand);
                    e = e2;
                    pn = pn2;
                    on = on2;
                    cost = cost2;
                    lambda_scale = (lambda_scale * 0.5).max(1e-3);
                    jacobian_current = false;
                } else {
                    lambda_scale *= 8.0;
                    if lambda_scale > 1e6 {
                        break;
                    }
                    // q stays: the next step reuses its Jacobian and J Jᵀ, so the
                    // FK of the rejected candidate left in `data` is never read.
                }
            }
            restarts += 1;
            if !opts.restarts {
                break 'starts;
            }
            self.random_configuration(rng, &mut scratch.q);
            if let Some((k, v)) = locked {
                scratch.q[k] = v;
            }
        }
        if converged {
            // scratch.q holds the solution
        } else {
            scratch.q.copy_from_slice(&scratch.best);
        }
        data.ik = scratch;
        IkStats {
            converged,
            iterations: total,
            restarts: if converged {
                restarts
            } else {
                restarts.saturating_sub(1)
            },
            position_error: if converged { 0.0 } else { best_p },
            rotation_error: if converged { 0.0 } else { best_o },
        }
        .with_errors(self, data, target, converged)
    }

    /// The active set of [`IkOptions::hold_limits`] on the step `s.dq` from
    /// `s.q`: joints it pushes past a limit are held there and the damped step
    /// is solved again for the rest of the error `e` on the other joints, until
    /// no more leave their range. `false` if a system is singular.
    fn hold_at_limits(
        &self,
        jac: &nalgebra::Matrix6xX<f64>,
        e: &Vector6<f64>,
        lambda: f64,
        s: &mut IkScratch,
    ) -> bool {
        s.held.fill(false);
        for _ in 0..self.dof() {
            let mut more = false;
            for (c, j) in self.joints.iter().enumerate() {
                let next = s.q[c] + s.dq[c];
                if !s.held[c] && !j.is_continuous() && !(j.lower..=j.upper).contains(&next) {
                    s.held[c] = true;
                    more = true;
                }
            }
            if !more {
                return true;
            }
            let mut rest = *e;
            for (c, j) in self.joints.iter().enumerate() {
                if s.held[c] {
                    s.dq[c] = (s.q[c] + s.dq[c]).clamp(j.lower, j.upper) - s.q[c];
                    rest -= jac.fixed_view::<6, 1>(0, c) * s.dq[c];
                }
            }
            let Some(y) = damped(gram(jac.as_slice(), Some(&s.held)), lambda, &rest) else {
                return false;
            };
            for c in (0..self.dof()).filter(|&c| !s.held[c]) {
                s.dq[c] = jac.fixed_view::<6, 1>(0, c).dot(&y);
            }
        }
        true
    }

    /// The configuration left by the last [`Model::ik_into`].
    pub fn ik_result<'d>(&self, data: &'d Data) -> &'d [f64] {
        &data.ik.q
    }
}

/// `J Jᵀ` (its lower triangle, which Cholesky reads) of the columns of the
/// 6 × n Jacobian `jac` (column-major) that are not `held`.
#[inline]
fn gram(jac: &[f64], held: Option<&[bool]>) -> Matrix6<f64> {
    let mut jjt = Matrix6::<f64>::zeros();
    for (c, col) in jac.chunks_exact(6).enumerate() {
        if held.is_some_and(|h| h[c]) {
            continue;
        }
        for j in 0..6 {
            for i in j..6 {
                jjt[(i, j)] += col[i] * col[j];
            }
        }
    }
    jjt
}

/// `(A + λ I)⁻¹ e` by Cholesky.
#[inline]
fn damped(mut a: Matrix6<f64>, lambda: f64, e: &Vector6<f64>) -> Option<Vector6<f64>> {
    for d in 0..6 {
        a[(d, d)] += lambda;
    }
    a.cholesky().map(|ch| ch.solve(e))
}

impl IkStats {
    fn with_errors(
        mut self,
        model: &Model,
        data: &mut Data,
        target: &Frame,
        converged: bool,
    ) -> Self {
        if converged {
            let q = std::mem::take(&mut data.ik.q);
            model.fk_unchecked(data, &q);
            data.ik.q = q;
            let (_, pn, on) = pose_error(&data.tool, target, 1.0);
            self.position_error = pn;
            self.rotation_error = on;
        }
        self
    }
}
