//! Time-optimal time parameterisation of a joint-space waypoint path under joint velocity and
//! acceleration limits: a smooth spline through the waypoints, timed with TOPP-RA (Pham &
//! Pham 2018, "A new approach to time-optimal path parameterization based on reachability
//! analysis"), sampled uniformly, at rest at both ends.
//!
//! Entry points:
//! - [`time_parameterize`]: waypoints + [`Limits`] + [`TimingOptions`] → [`Trajectory`].
//! - [`time_parameterize_checked`]: the same, re-checking the smoothed path with a validity
//!   callback (collisions) and inserting waypoints where the spline leaves the valid region or
//!   strays from the polyline by more than [`TimingOptions::max_deviation`].
//!
//! # The path
//! A C2 cubic spline `q(s)` through the waypoints, with `s` the cumulative joint-space chord
//! length (rad), clamped (`q'(s) = 0`) at both ends. Consecutive waypoints closer than 1e-9
//! rad are one knot (they share a passing time). The spline passes exactly through every
//! waypoint, but between them it is not the straight segment the planner checked: around
//! sharp turns it bulges out of the polyline. Hence [`time_parameterize_checked`].
//!
//! # The timing
//! TOPP-RA on a grid over `s` (every knot a gridpoint; each segment split into at least
//! [`TimingOptions::gridpoints_per_segment`] intervals, at least
//! [`TimingOptions::min_gridpoints`] overall, none longer than
//! [`TimingOptions::max_grid_step`], and the first and last interval halved 6 times towards
//! the ends): joint velocity and acceleration constraints at the start, middle and end of
//! every interval with the interval's constant path acceleration (toppra's *interpolation*
//! scheme, plus the middle point), controllable sets by a backward pass (each a 2-variable LP
//! solved exactly), the greedy forward pass from rest (`ṡ = 0`) to rest. Times from
//! `Δt = 2Δs / (√x_i + √x_{i+1})`, `x = ṡ²`.
//!
//! # Limits at the samples
//! The limits hold exactly at the constrained points but only to higher order between them
//! (the path's curvature varies inside an interval of constant `s̈`). Every output sample is
//! therefore verified; if one is over `1 + LIMIT_TOLERANCE / 2`, the intervals holding such
//! samples (or such interval midpoints) are split and the problem is solved again (up to 4
//! rounds), then the offending joints' limits are scaled down (up to 4 rounds). A trajectory
//! with any sample over `1 + LIMIT_TOLERANCE` is never returned: that is
//! [`Error::LimitsNotMet`].
//!
//! # Example
//! ```
//! use trajectory::{time_parameterize, AccelLimit, Limits, TimingOptions};
//!
//! let waypoints = vec![vec![0.0, 0.0], vec![0.5, 0.3], vec![1.0, -0.2]];
//! let limits = Limits::new(vec![2.0, 2.0], AccelLimit::Uniform(5.0));
//! let traj = time_parameterize(&waypoints, &limits, &TimingOptions::default())?;
//! assert!(traj.duration() > 0.0);
//! assert!(traj.t.windows(2).all(|w| w[1] - w[0] <= 0.01 + 1e-12));
//! assert_eq!(traj.qd_row(traj.len() - 1), &[0.0, 0.0]);
//! # Ok::<(), trajectory::Error>(())
//! ```

mod error;
mod grid;
mod options;
mod recheck;
mod sample;
mod spline;
mod timing;
mod toppra;
mod trajectory;

pub use error::{Error, LimitKind, Result};
pub use options::{AccelLimit, Limits, TimingOptions, MAX_SAMPLE_PERIOD};
pub use sample::MAX_SAMPLES;
pub use timing::LIMIT_TOLERANCE;
pub use trajectory::{State, Trajectory};

use options::{validate_limits, validate_waypoints};
use spline::Spline;

/// Times the path through `waypoints` (each a configuration, rad) under `limits` scaled by
/// `opts`, rest to rest.
///
/// # Errors
/// A bad input, each naming the offending item: fewer than 2 waypoints, waypoints of
/// different lengths or not finite, limit counts that differ from the number of joints, a
/// limit that is not finite and > 0, a scale outside (0, 1], a `sample_period` outside
/// (0, 0.01]. [`Error::LimitsNotMet`] if the samples cannot be brought within
/// [`LIMIT_TOLERANCE`] of the limits; [`Error::TooManySamples`] for absurdly long
/// trajectories.
///
/// # Example
/// ```
/// use trajectory::{time_parameterize, AccelLimit, Limits, TimingOptions};
///
/// let w = vec![vec![0.0; 3], vec![1.0, 0.5, -0.5]];
/// let fast = Limits::new(vec![1.0; 3], AccelLimit::PerJoint(vec![4.0, 4.0, 2.0]));
/// let slow = TimingOptions { velocity_scale: 0.5, ..Default::default() };
/// let a = time_parameterize(&w, &fast, &TimingOptions::default())?;
/// let b = time_parameterize(&w, &fast, &slow)?;
/// assert!(b.duration() > a.duration());
/// # Ok::<(), trajectory::Error>(())
/// ```
pub fn time_parameterize(
    waypoints: &[Vec<f64>],
    limits: &Limits,
    opts: &TimingOptions,
) -> Result<Trajectory> {
    let dof = validate_waypoints(waypoints)?;
    let lim = validate_limits(dof, limits, opts)?;
    timing::time_spline(Spline::new(waypoints), &lim, opts)
}

/// [`time_parameterize`] with a collision re-check of the smoothed path.
///
/// The spline is sampled densely in `s`, at most `resolution` (rad, largest joint step)
/// apart. Where a sample is rejected by `valid`, or lies farther than
/// [`TimingOptions::max_deviation`] from the chord between the two waypoints its segment
/// joins, the chord's midpoint is inserted as a waypoint (it must itself be valid: the caller
/// checked the polyline) and the spline is rebuilt, for at most
/// [`TimingOptions::max_recheck_rounds`] rounds. Each insertion halves the chord, so the
/// spline hugs the checked polyline more closely there.
///
/// Straight-line phases (Cartesian approach, lift) must be given as dense waypoints: the
/// spline through them stays within about `h² κ / 8` of them (`h` the spacing, `κ` the
/// path's curvature), and `max_deviation` bounds what is left, also at their junctions with
/// free-space segments. `waypoint_times` refers to the input waypoints only.
///
/// # Errors
/// Those of [`time_parameterize`]; [`Error::InvalidOption`] for a `resolution` that is not
/// finite and > 0; [`Error::InvalidWaypoint`] if `valid` rejects an input waypoint;
/// [`Error::InvalidPolyline`] if it rejects every point tried on a chord where a waypoint
/// is to be inserted (its midpoint, then its thirds and quarters: a planner checks an edge
/// at discrete states, which the midpoint need not be);
/// [`Error::RecheckFailed`] if segments still offend after the allowed rounds.
///
/// # Example
/// ```
/// use trajectory::{time_parameterize_checked, AccelLimit, Limits, TimingOptions};
///
/// // An L-shaped path: the spline through the corner overshoots below the first leg, into
/// // a box the straight polyline stays clear of.
/// let w = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
/// let forbidden = |q: &[f64]| q[0] > 0.6 && q[0] < 0.95 && q[1] > -0.2 && q[1] < -0.03;
/// let limits = Limits::new(vec![1.0, 1.0], AccelLimit::Uniform(3.0));
/// let traj = time_parameterize_checked(
///     &w, &limits, &TimingOptions::default(), |q| !forbidden(q), 0.005)?;
/// assert!((0..traj.len()).all(|k| !forbidden(traj.q_row(k))));
/// # Ok::<(), trajectory::Error>(())
/// ```
pub fn time_parameterize_checked(
    waypoints: &[Vec<f64>],
    limits: &Limits,
    opts: &TimingOptions,
    mut valid: impl FnMut(&[f64]) -> bool,
    resolution: f64,
) -> Result<Trajectory> {
    let dof = validate_waypoints(waypoints)?;
    let lim = validate_limits(dof, limits, opts)?;
    let (spline, index) = recheck::recheck(waypoints, opts, &mut valid, resolution)?;
    let mut traj = timing::time_spline(spline, &lim, opts)?;
    traj.waypoint_times = index.iter().map(|&p| traj.waypoint_times[p]).collect();
    Ok(traj)
}
