//! The crate's error type.

use std::fmt;

/// Which kind of joint limit a [`Error::LimitsNotMet`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LimitKind {
    /// A joint velocity limit (rad/s).
    Velocity,
    /// A joint acceleration limit (rad/s²).
    Acceleration,
}

impl fmt::Display for LimitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LimitKind::Velocity => "velocity",
            LimitKind::Acceleration => "acceleration",
        })
    }
}

/// Everything that can go wrong when timing a path.
///
/// Every variant names the offending input (waypoint, joint, option) so the message alone says
/// what to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Fewer than two waypoints.
    #[error("need at least 2 waypoints, got {got}")]
    TooFewWaypoints {
        /// How many were given.
        got: usize,
    },
    /// The first waypoint has no joint values at all.
    #[error("waypoint 0 has 0 values (need at least one joint)")]
    ZeroDof,
    /// A waypoint's length differs from the first waypoint's.
    #[error("waypoint {index} has {got} values, expected {expected}")]
    WaypointDof {
        /// Index of the waypoint in the input.
        index: usize,
        /// Its number of values.
        got: usize,
        /// The first waypoint's number of values.
        expected: usize,
    },
    /// A waypoint holds a NaN or an infinity.
    #[error("waypoint {index} is not finite (joint {joint} is {value})")]
    NonFiniteWaypoint {
        /// Index of the waypoint in the input.
        index: usize,
        /// The first non-finite joint.
        joint: usize,
        /// Its value.
        value: f64,
    },
    /// The number of velocity limits differs from the waypoints' number of joints.
    #[error("{got} velocity limits given, expected {expected} (one per joint)")]
    VelocityLimitCount {
        /// How many were given.
        got: usize,
        /// The waypoints' number of joints.
        expected: usize,
    },
    /// The number of per-joint acceleration limits differs from the number of joints.
    #[error("{got} acceleration limits given, expected {expected} (one per joint)")]
    AccelerationLimitCount {
        /// How many were given.
        got: usize,
        /// The waypoints' number of joints.
        expected: usize,
    },
    /// A velocity limit is zero, negative or not finite.
    #[error("velocity limit of joint {joint} is {value} (must be finite and > 0)")]
    VelocityLimit {
        /// The joint (0-based).
        joint: usize,
        /// The limit given.
        value: f64,
    },
    /// A per-joint acceleration limit is zero, negative or not finite.
    #[error("acceleration limit of joint {joint} is {value} (must be finite and > 0)")]
    AccelerationLimit {
        /// The joint (0-based).
        joint: usize,
        /// The limit given.
        value: f64,
    },
    /// The uniform acceleration limit is zero, negative or not finite.
    #[error("uniform acceleration limit is {value} (must be finite and > 0)")]
    UniformAccelerationLimit {
        /// The limit given.
        value: f64,
    },
    /// `velocity_scale` is outside (0, 1].
    #[error("velocity_scale {0} outside (0, 1]")]
    VelocityScale(f64),
    /// `acceleration_scale` is outside (0, 1].
    #[error("acceleration_scale {0} outside (0, 1]")]
    AccelerationScale(f64),
    /// `sample_period` is not in (0, 0.01] s.
    #[error("sample_period {0} s outside (0, 0.01] (samples must be at most 10 ms apart)")]
    SamplePeriod(f64),
    /// Another numeric option is out of range.
    #[error("option {name} is {value} (must be {expected})")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The validity callback rejects one of the input waypoints.
    #[error("waypoint {index} is invalid (the validity callback rejects it)")]
    InvalidWaypoint {
        /// Index of the waypoint in the input.
        index: usize,
    },
    /// The straight segment between two input waypoints is invalid at every point the
    /// re-check tried to insert (its midpoint, thirds and quarters), so the polyline itself
    /// was not valid there.
    #[error(
        "the straight segment between waypoints {from} and {to} is invalid at a point the \
         collision re-check wanted to insert (was the polyline checked?)"
    )]
    InvalidPolyline {
        /// Index (in the input) of the waypoint before the point.
        from: usize,
        /// Index (in the input) of the waypoint after the point.
        to: usize,
    },
    /// The smoothed path still left the valid region or the deviation tolerance after the
    /// allowed number of waypoint-insertion rounds.
    #[error(
        "the smoothed path is still invalid or deviates more than max_deviation on {segments} \
         segment(s) (first between waypoints {from} and {to}) after {rounds} round(s) of waypoint \
         insertion"
    )]
    RecheckFailed {
        /// How many rounds of midpoint insertion were run.
        rounds: usize,
        /// How many spline segments were still offending.
        segments: usize,
        /// Index (in the input) of the waypoint before the first offending segment.
        from: usize,
        /// Index (in the input) of the waypoint after the first offending segment.
        to: usize,
    },
    /// The path cannot be traversed under the limits (the reachable path velocity dropped to
    /// zero inside the path). Not expected for finite, positive limits.
    #[error("the path cannot be timed: it stalls at path parameter s = {s}")]
    Infeasible {
        /// Path parameter (cumulative chord length, rad) where it stalls.
        s: f64,
    },
    /// The sampled trajectory still exceeded a limit by more than
    /// [`LIMIT_TOLERANCE`](crate::LIMIT_TOLERANCE) after grid refinement and limit shrinking.
    #[error(
        "could not meet the {kind} limit of joint {joint} at the samples: {:.2} % over after \
         refinement",
        (ratio - 1.0) * 100.0
    )]
    LimitsNotMet {
        /// Which limit.
        kind: LimitKind,
        /// The joint (0-based).
        joint: usize,
        /// Worst |value| / limit seen.
        ratio: f64,
    },
    /// The trajectory would need more samples than [`MAX_SAMPLES`](crate::MAX_SAMPLES).
    #[error("the trajectory lasts {duration} s and would need {samples} samples (at most {max})")]
    TooManySamples {
        /// Its duration (s).
        duration: f64,
        /// The number of samples it would need.
        samples: f64,
        /// The maximum.
        max: usize,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
