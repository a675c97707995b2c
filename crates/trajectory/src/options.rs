//! Joint limits, timing options and their validation.

use crate::error::{Error, Result};

/// Joint acceleration limits: one value for every joint, or one per joint (rad/s²).
#[derive(Debug, Clone, PartialEq)]
pub enum AccelLimit {
    /// The same limit for every joint.
    Uniform(f64),
    /// One limit per joint, in joint order.
    PerJoint(Vec<f64>),
}

/// The robot's joint limits, before scaling (the URDF's `<limit velocity=…>` and the robot's
/// acceleration limits, which URDF does not carry).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Velocity limit of each joint (rad/s), finite and > 0.
    pub velocity: Vec<f64>,
    /// Acceleration limits (rad/s²), finite and > 0.
    pub acceleration: AccelLimit,
}

impl Limits {
    /// Limits from per-joint velocity and acceleration limits.
    pub fn new(velocity: Vec<f64>, acceleration: AccelLimit) -> Self {
        Self {
            velocity,
            acceleration,
        }
    }
}

/// Options of [`time_parameterize`](crate::time_parameterize) and
/// [`time_parameterize_checked`](crate::time_parameterize_checked).
///
/// The defaults are MoveIt's (scales of 1), a 10 ms sample period, and a TOPP-RA grid with
/// at least 8 intervals per spline segment and 100 overall.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingOptions {
    /// Factor in (0, 1] on every velocity limit (MoveIt's `velocity_scaling_factor`).
    /// Default 1.
    pub velocity_scale: f64,
    /// Factor in (0, 1] on every acceleration limit (MoveIt's
    /// `acceleration_scaling_factor`). Default 1.
    pub acceleration_scale: f64,
    /// Upper bound on the time between output samples (s), in (0, 0.01]. The samples are
    /// uniform, `duration / ceil(duration / sample_period)` apart. Default 0.01.
    pub sample_period: f64,
    /// Minimum number of TOPP-RA grid intervals in each spline segment (between two
    /// consecutive distinct waypoints), ≥ 1. Default 8.
    pub gridpoints_per_segment: usize,
    /// Minimum number of TOPP-RA grid intervals over the whole path, spread in proportion to
    /// segment length, ≥ 1. Default 100 (toppra's `propose_gridpoints` minimum).
    pub min_gridpoints: usize,
    /// Largest TOPP-RA grid interval (in the path parameter, rad of chord length), > 0
    /// (`f64::INFINITY`: no bound). Default 0.02.
    pub max_grid_step: f64,
    /// Only for [`time_parameterize_checked`](crate::time_parameterize_checked): the largest
    /// joint-space (Euclidean, rad) distance allowed between the smoothed path and the chord
    /// between the two waypoints it joins. Segments that deviate more get their midpoint
    /// inserted as a waypoint. Bounds how far the timed motion strays from the polyline the
    /// planner checked; `f64::INFINITY` leaves only the validity callback. Default 0.05 rad.
    pub max_deviation: f64,
    /// Only for [`time_parameterize_checked`](crate::time_parameterize_checked): how many
    /// rounds of midpoint insertion are allowed before giving up with
    /// [`Error::RecheckFailed`]. Default 8.
    pub max_recheck_rounds: usize,
}

impl Default for TimingOptions {
    fn default() -> Self {
        Self {
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            sample_period: 0.01,
            gridpoints_per_segment: 8,
            min_gridpoints: 100,
            max_grid_step: 0.02,
            max_deviation: 0.05,
            max_recheck_rounds: 8,
        }
    }
}

/// The largest allowed `sample_period` (s).
pub const MAX_SAMPLE_PERIOD: f64 = 0.01;

/// Limits after validation and scaling: one velocity and one acceleration limit per joint.
#[derive(Debug, Clone)]
pub(crate) struct JointLimits {
    pub vel: Vec<f64>,
    pub acc: Vec<f64>,
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn unit_scale(v: f64) -> bool {
    v > 0.0 && v <= 1.0
}

/// Checks the waypoints (count, lengths, finiteness) and returns the number of joints.
pub(crate) fn validate_waypoints(waypoints: &[Vec<f64>]) -> Result<usize> {
    if waypoints.len() < 2 {
        return Err(Error::TooFewWaypoints {
            got: waypoints.len(),
        });
    }
    let dof = waypoints[0].len();
    if dof == 0 {
        return Err(Error::ZeroDof);
    }
    for (index, w) in waypoints.iter().enumerate() {
        if w.len() != dof {
            return Err(Error::WaypointDof {
                index,
                got: w.len(),
                expected: dof,
            });
        }
        if let Some((joint, &value)) = w.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFiniteWaypoint {
                index,
                joint,
                value,
            });
        }
    }
    Ok(dof)
}

/// Checks the limits and options against `dof` joints and returns the scaled limits.
pub(crate) fn validate_limits(
    dof: usize,
    limits: &Limits,
    opts: &TimingOptions,
) -> Result<JointLimits> {
    if limits.velocity.len() != dof {
        return Err(Error::VelocityLimitCount {
            got: limits.velocity.len(),
            expected: dof,
        });
    }
    for (joint, &value) in limits.velocity.iter().enumerate() {
        if !positive(value) {
            return Err(Error::VelocityLimit { joint, value });
        }
    }
    let acc: Vec<f64> = match &limits.acceleration {
        AccelLimit::Uniform(value) => {
            if !positive(*value) {
                return Err(Error::UniformAccelerationLimit { value: *value });
            }
            vec![*value; dof]
        }
        AccelLimit::PerJoint(a) => {
            if a.len() != dof {
                return Err(Error::AccelerationLimitCount {
                    got: a.len(),
                    expected: dof,
                });
            }
            for (joint, &value) in a.iter().enumerate() {
                if !positive(value) {
                    return Err(Error::AccelerationLimit { joint, value });
                }
            }
            a.clone()
        }
    };
    if !unit_scale(opts.velocity_scale) {
        return Err(Error::VelocityScale(opts.velocity_scale));
    }
    if !unit_scale(opts.acceleration_scale) {
        return Err(Error::AccelerationScale(opts.acceleration_scale));
    }
    if !(opts.sample_period > 0.0 && opts.sample_period <= MAX_SAMPLE_PERIOD) {
        return Err(Error::SamplePeriod(opts.sample_period));
    }
    if opts.gridpoints_per_segment == 0 {
        return Err(Error::InvalidOption {
            name: "gridpoints_per_segment",
            value: 0.0,
            expected: ">= 1",
        });
    }
    if opts.min_gridpoints == 0 {
        return Err(Error::InvalidOption {
            name: "min_gridpoints",
            value: 0.0,
            expected: ">= 1",
        });
    }
    if opts.max_grid_step.is_nan() || opts.max_grid_step <= 0.0 {
        return Err(Error::InvalidOption {
            name: "max_grid_step",
            value: opts.max_grid_step,
            expected: "> 0 (rad, or infinity)",
        });
    }
    if opts.max_deviation.is_nan() || opts.max_deviation <= 0.0 {
        return Err(Error::InvalidOption {
            name: "max_deviation",
            value: opts.max_deviation,
            expected: "> 0 (rad, or infinity)",
        });
    }
    let vel = limits
        .velocity
        .iter()
        .map(|v| v * opts.velocity_scale)
        .collect();
    let acc = acc.iter().map(|a| a * opts.acceleration_scale).collect();
    Ok(JointLimits { vel, acc })
}
