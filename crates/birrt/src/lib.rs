//! IK-BiRRT: RRT-Connect between a start configuration and a goal set (IK solutions of a goal
//! pose, with more drawn from a [`GoalSampler`] during the search), with shortcut smoothing.
//!
//! The planner knows nothing of collision geometry: it is generic over [`Validity`].
//!
//! Entry points:
//! - [`Space`]: joint limits and a weighted joint-space metric; its [`Space::extent`] (the
//!   weighted diagonal of the limit box) is the unit of every *normalized* length.
//! - [`plan`] with [`Goal`] and [`PlannerOptions`], giving a [`Plan`] or an [`Error`].
//! - [`edge_valid`] (bisection-order edge check), [`check_path`] (re-check a whole path at any
//!   resolution), [`straight_line`] (approach / lift moves), [`interpolate`], [`path_length`].
//! - With `goalgrasp-kinematics`: `kinematics::CollisionWorld` implements [`Validity`];
//!   [`IkGoal`] samples IK solutions of a goal pose; [`Space::from_model`].
//!
//! # Normalized lengths
//! With `extent = Space::extent()` (for unit weights `sqrt(Σ (upper_i − lower_i)²)`, OMPL's
//! `getMaximumExtent()` of a `RealVectorStateSpace`):
//! - `step`: the trees extend by at most `step · extent` (OMPL's RRTConnect *range* is
//!   `0.2 · extent` by default);
//! - `resolution`: an edge of length `L` is checked at its end and at the `n − 1` interior
//!   states `k/n`, `n = ceil(L / (resolution · extent))` — the states OMPL's
//!   `DiscreteMotionValidator` checks for a state-validity-checking resolution of
//!   `resolution` (OMPL's default and the peers' setting: 0.01).

mod edge;
mod error;
mod options;
mod planner;
mod robot;
mod smooth;
mod space;
mod tree;
mod validity;

pub use edge::{check_path, check_path_with, edge_valid, straight_line};
pub use error::{Error, Limit, Result};
pub use options::{PlannerOptions, Stop};
pub use planner::{path_length, plan, Goal, Plan};
pub use robot::IkGoal;
pub use space::{interpolate, Space};
pub use validity::{GoalSampler, Validity};
