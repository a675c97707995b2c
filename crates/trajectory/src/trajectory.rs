//! The timed trajectory: uniform samples plus the continuous profile behind them.

use crate::grid::Grid;
use crate::sample::{path_state, Samples};
use crate::spline::Spline;
use crate::toppra::Profile;

/// A time-parameterised joint trajectory, at rest at both ends.
///
/// The arrays are row-major: sample `k` of joint `j` is `q[k * dof + j]` (use
/// [`q_row`](Self::q_row) and friends). Samples are uniform in time, at most
/// [`TimingOptions::sample_period`](crate::TimingOptions::sample_period) apart; the first is at
/// `t = 0`, the last exactly at [`duration`](Self::duration), both with `qd = 0`. Every
/// sample's `|qd_j|` and `|qdd_j|` are within [`LIMIT_TOLERANCE`](crate::LIMIT_TOLERANCE) of the
/// scaled limits.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Number of joints.
    pub dof: usize,
    /// Sample times (s), increasing from 0 to the duration.
    pub t: Vec<f64>,
    /// Positions (rad), `t.len() × dof`, row-major.
    pub q: Vec<f64>,
    /// Velocities (rad/s), `t.len() × dof`, row-major.
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²), `t.len() × dof`, row-major.
    pub qdd: Vec<f64>,
    /// For each input waypoint, the time at which the trajectory passes through it (duplicates
    /// of a waypoint share its time).
    pub waypoint_times: Vec<f64>,
    timed: Option<Timed>,
}

/// The continuous profile: the spline, the grid and the solved `ṡ²`, `s̈`, `t` on it.
#[derive(Debug, Clone)]
struct Timed {
    spline: Spline,
    s: Vec<f64>,
    seg: Vec<usize>,
    profile: Profile,
}

/// Position, velocity and acceleration of every joint at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Positions (rad).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²).
    pub qdd: Vec<f64>,
}

impl Trajectory {
    pub(crate) fn new(
        spline: Spline,
        grid: Grid,
        profile: Profile,
        samples: Samples,
        waypoint_times: Vec<f64>,
    ) -> Self {
        Trajectory {
            dof: spline.dof(),
            t: samples.t,
            q: samples.q,
            qd: samples.qd,
            qdd: samples.qdd,
            waypoint_times,
            timed: Some(Timed {
                spline,
                s: grid.s,
                seg: grid.seg,
                profile,
            }),
        }
    }

    /// The trajectory of a path that does not move: one sample at `t = 0`.
    pub(crate) fn at_rest(q: &[f64], waypoints: usize) -> Self {
        Trajectory {
            dof: q.len(),
            t: vec![0.0],
            q: q.to_vec(),
            qd: vec![0.0; q.len()],
            qdd: vec![0.0; q.len()],
            waypoint_times: vec![0.0; waypoints],
            timed: None,
        }
    }

    /// A trajectory that holds `q` at rest for `duration` seconds, sampled uniformly at most
    /// `sample_period` apart: the arm standing still while something else moves (a gripper
    /// closing), so that a sequence of phases has samples throughout.
    ///
    /// # Errors
    /// [`crate::Error::NonFiniteWaypoint`] for a non-finite `q`, [`crate::Error::ZeroDof`] for an empty one,
    /// [`crate::Error::InvalidOption`] for a `duration` that is not finite and ≥ 0,
    /// [`crate::Error::SamplePeriod`] for a period outside (0, 0.01], [`crate::Error::TooManySamples`].
    pub fn hold(q: &[f64], duration: f64, sample_period: f64) -> crate::Result<Self> {
        if q.is_empty() {
            return Err(crate::Error::ZeroDof);
        }
        if let Some((joint, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(crate::Error::NonFiniteWaypoint {
                index: 0,
                joint,
                value,
            });
        }
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(crate::Error::InvalidOption {
                name: "duration",
                value: duration,
                expected: "finite and >= 0",
            });
        }
        if !(sample_period > 0.0 && sample_period <= crate::MAX_SAMPLE_PERIOD) {
            return Err(crate::Error::SamplePeriod(sample_period));
        }
        let steps = (duration / sample_period).ceil();
        if steps >= crate::MAX_SAMPLES as f64 {
            return Err(crate::Error::TooManySamples {
                duration,
                samples: steps + 1.0,
                max: crate::MAX_SAMPLES,
            });
        }
        let steps = steps as usize;
        let dof = q.len();
        let t: Vec<f64> = (0..=steps)
            .map(|k| {
                if k == steps {
                    duration
                } else {
                    duration * k as f64 / steps.max(1) as f64
                }
            })
            .collect();
        let n = t.len();
        Ok(Trajectory {
            dof,
            q: q.repeat(n),
            qd: vec![0.0; n * dof],
            qdd: vec![0.0; n * dof],
            waypoint_times: vec![0.0, duration],
            t,
            timed: None,
        })
    }

    /// The time of the last sample (s).
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples (never, for a trajectory this crate returns).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Positions of sample `k`.
    ///
    /// # Panics
    /// If `k >= self.len()`.
    pub fn q_row(&self, k: usize) -> &[f64] {
        &self.q[k * self.dof..(k + 1) * self.dof]
    }

    /// Velocities of sample `k`.
    ///
    /// # Panics
    /// If `k >= self.len()`.
    pub fn qd_row(&self, k: usize) -> &[f64] {
        &self.qd[k * self.dof..(k + 1) * self.dof]
    }

    /// Accelerations of sample `k`.
    ///
    /// # Panics
    /// If `k >= self.len()`.
    pub fn qdd_row(&self, k: usize) -> &[f64] {
        &self.qdd[k * self.dof..(k + 1) * self.dof]
    }

    /// The state at any time `t` (clamped to `[0, duration]`), from the continuous profile the
    /// samples were taken from (constant path acceleration between TOPP-RA gridpoints).
    ///
    /// Limits are checked at the samples only; between them they hold to the same
    /// discretisation accuracy but are not verified.
    pub fn state_at(&self, t: f64) -> State {
        let dof = self.dof;
        let Some(tm) = &self.timed else {
            // At rest throughout: every sample holds the first one's positions.
            return State {
                q: self.q[..dof].to_vec(),
                qd: vec![0.0; dof],
                qdd: vec![0.0; dof],
            };
        };
        let p = &tm.profile;
        let n = p.u.len();
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, p.t[n])
        };
        let i =
            p.t.partition_point(|&ti| ti <= t)
                .saturating_sub(1)
                .min(n - 1);
        let (s, sd, u) = path_state(&tm.s, p, i, t - p.t[i]);
        let mut st = State {
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            qdd: vec![0.0; dof],
        };
        let mut d2 = vec![0.0; dof];
        tm.spline.eval(tm.seg[i], s, &mut st.q, &mut st.qd, &mut d2);
        for j in 0..dof {
            let d1 = st.qd[j];
            st.qd[j] = d1 * sd;
            st.qdd[j] = d1 * u + d2[j] * sd * sd;
        }
        st
    }
}
