//! The crate's error type.

/// Which planning budget ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Limit {
    /// [`PlannerOptions::max_iterations`](crate::PlannerOptions::max_iterations).
    Iterations,
    /// [`PlannerOptions::max_time`](crate::PlannerOptions::max_time).
    Time,
    /// [`PlannerOptions::max_nodes`](crate::PlannerOptions::max_nodes).
    Nodes,
    /// [`PlannerOptions::stop`](crate::PlannerOptions::stop) was requested.
    Stopped,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Limit::Iterations => "iteration limit",
            Limit::Time => "time limit",
            Limit::Nodes => "node limit",
            Limit::Stopped => "stop request",
        })
    }
}

fn because(r: &Option<String>) -> String {
    match r {
        Some(s) => format!(" ({s})"),
        None => String::new(),
    }
}

/// Errors of the planner and of the path helpers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The configuration space is malformed (empty, lengths differ, non-finite, `lower >= upper`,
    /// non-positive weight).
    #[error("invalid configuration space: {0}")]
    InvalidSpace(String),
    /// An option is out of range (zero or non-finite step, resolution, probability...).
    #[error("invalid planner option: {0}")]
    InvalidOptions(String),
    /// Some input other than the space or the options is malformed (wrong length, NaN...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The start configuration is outside the joint limits.
    #[error("start configuration outside the joint limits: joint {joint} = {value} not in [{lower}, {upper}]")]
    StartOutOfLimits {
        /// Index of the first offending joint.
        joint: usize,
        /// Its value.
        value: f64,
        /// Lower limit of that joint.
        lower: f64,
        /// Upper limit of that joint.
        upper: f64,
    },
    /// A goal configuration is outside the joint limits.
    #[error("goal configuration {index} outside the joint limits: joint {joint} = {value} not in [{lower}, {upper}]")]
    GoalOutOfLimits {
        /// Index of the goal in the goal set (0 for a single configuration goal).
        index: usize,
        /// Index of the first offending joint.
        joint: usize,
        /// Its value.
        value: f64,
        /// Lower limit of that joint.
        lower: f64,
        /// Upper limit of that joint.
        upper: f64,
    },
    /// The start configuration is invalid (in collision).
    #[error("start configuration in collision{}", because(.reason))]
    StartInCollision {
        /// What collides, from [`Validity::explain`](crate::Validity::explain).
        reason: Option<String>,
    },
    /// The single goal configuration is invalid (in collision).
    #[error("goal configuration in collision{}", because(.reason))]
    GoalInCollision {
        /// What collides, from [`Validity::explain`](crate::Validity::explain).
        reason: Option<String>,
    },
    /// The goal set has no members and no sampler.
    #[error("empty goal set: no goal configuration and no goal sampler")]
    EmptyGoalSet,
    /// No goal configuration of the goal set is valid, and the sampler (if any) found none.
    #[error(
        "no valid goal configuration: {candidates} given, {draws} sampler draws without a valid one{}",
        because(.reason)
    )]
    NoValidGoal {
        /// How many initial goal configurations were given (all invalid).
        candidates: usize,
        /// How many sampler draws were made before giving up.
        draws: usize,
        /// Why the first invalid candidate is invalid, from [`Validity::explain`](crate::Validity::explain).
        reason: Option<String>,
    },
    /// The search ran out of budget before connecting the trees.
    #[error(
        "no path found: {limit} reached after {iterations} iterations \
         (start tree {start_tree} nodes, goal tree {goal_tree} nodes, {goal_roots} goal roots)"
    )]
    BudgetExhausted {
        /// Which limit was hit.
        limit: Limit,
        /// Iterations done.
        iterations: usize,
        /// Nodes in the start tree.
        start_tree: usize,
        /// Nodes in the goal tree (all roots included).
        goal_tree: usize,
        /// Goal configurations rooted in the goal tree.
        goal_roots: usize,
    },
    /// A straight segment is blocked.
    #[error("straight segment blocked at t = {t:.4}{}", because(.reason))]
    SegmentBlocked {
        /// Parameter in `[0, 1]` of an invalid configuration on the segment.
        t: f64,
        /// What collides there, from [`Validity::explain`](crate::Validity::explain).
        reason: Option<String>,
    },
}

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
