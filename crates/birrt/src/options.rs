//! Planner options.

use crate::{Error, Result};
use std::time::Duration;

/// Options of [`plan`](crate::plan). Lengths are *normalized*: a fraction of the space's
/// [`extent`](crate::Space::extent) (the weighted diagonal of the joint-limit box), as OMPL's
/// range and state-validity-checking resolution are fractions of `getMaximumExtent()`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerOptions {
    /// Extension step of the trees, normalized (OMPL's RRTConnect default range is 0.2).
    pub step: f64,
    /// Edge-check resolution, normalized: consecutive checked states on an edge are at most
    /// `resolution · extent` apart (OMPL's default and the peers' setting: 0.01).
    pub resolution: f64,
    /// Step of the resampled output path, normalized; `None` uses [`step`](Self::step).
    /// [`Plan::steps`](crate::Plan::steps) counts segments of this length.
    pub resample_step: Option<f64>,
    /// Maximum number of iterations (an iteration is one random extension plus connection,
    /// or one goal-sampler draw).
    pub max_iterations: usize,
    /// Wall-clock limit of the search (checked every iteration); `None` for none. A plan that
    /// hits it is not reproducible from the seed.
    pub max_time: Option<Duration>,
    /// Maximum number of nodes in both trees together.
    pub max_nodes: usize,
    /// Probability that an iteration draws a new goal root from the goal sampler (IK-RRT's
    /// goal sampling); ignored without a sampler. While the goal tree is empty every
    /// iteration draws.
    pub goal_sample_probability: f64,
    /// With an empty goal tree, give up with [`Error::NoValidGoal`] after this many draws of
    /// the goal sampler in a row that gave no valid configuration.
    pub max_goal_draws: usize,
    /// Seed of the planner's random numbers (ChaCha8): the same seed, inputs and deterministic
    /// validity give the same plan, bit for bit.
    pub seed: u64,
    /// Number of random shortcut attempts (each between two random points of the path).
    /// A deterministic pass (each vertex to the farthest later vertex it sees) follows.
    pub shortcut_iterations: usize,
    /// Verify the output path at `resolution / verify_subdivision` (see
    /// [`Plan::path`](crate::Plan::path)); if it fails, the raw path is verified too, and a raw
    /// edge that fails is cut out of its tree and the search goes on. Default 4, so that
    /// returned paths pass [`check_path`](crate::check_path) at a four times finer resolution;
    /// 0 disables the verification (e.g. for a conservative, padded validity checker).
    pub verify_subdivision: u32,
    /// Before growing trees, try the straight edge from the start to the nearest goal root.
    pub try_direct: bool,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions {
            step: 0.2,
            resolution: 0.01,
            resample_step: None,
            max_iterations: 20_000,
            max_time: None,
            max_nodes: 100_000,
            goal_sample_probability: 0.1,
            max_goal_draws: 100,
            seed: 0,
            shortcut_iterations: 20,
            verify_subdivision: 4,
            try_direct: true,
        }
    }
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidOptions(format!(
            "{name} = {v} must be finite and positive"
        )))
    }
}

impl PlannerOptions {
    /// Checks the option ranges.
    ///
    /// # Errors
    /// [`Error::InvalidOptions`] naming the offending option.
    pub fn validate(&self) -> Result<()> {
        positive("step", self.step)?;
        positive("resolution", self.resolution)?;
        if let Some(r) = self.resample_step {
            positive("resample_step", r)?;
        }
        if !(0.0..=1.0).contains(&self.goal_sample_probability) {
            return Err(Error::InvalidOptions(format!(
                "goal_sample_probability = {} must be in [0, 1]",
                self.goal_sample_probability
            )));
        }
        if self.max_nodes < 2 {
            return Err(Error::InvalidOptions(format!(
                "max_nodes = {} must be at least 2",
                self.max_nodes
            )));
        }
        if self.max_nodes > u32::MAX as usize {
            return Err(Error::InvalidOptions(format!(
                "max_nodes = {} exceeds 2^32 - 1",
                self.max_nodes
            )));
        }
        Ok(())
    }
}
