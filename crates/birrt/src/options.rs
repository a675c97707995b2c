//! Planner options.

use crate::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A request, from another thread, that a search stop: a caller planning the same task
/// several ways at once (one search per arm) ends the searches whose answer can no longer be
/// used once one of them has found its own. Clones share the request; a search that sees it
/// ends with [`Error::BudgetExhausted`] and [`Limit::Stopped`](crate::Limit::Stopped), so,
/// like [`PlannerOptions::max_time`], a stopped search is not reproducible from its seed:
/// its caller discards it.
#[derive(Debug, Clone, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// A request not yet made.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every search holding a clone of this request to stop.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether the stop has been requested.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Two requests are equal when they are clones of one.
impl PartialEq for Stop {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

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
    /// A stop request checked every iteration and between the smoothing stages; `None` for
    /// none.
    pub stop: Option<Stop>,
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
    /// Number of random shortcut attempts per pass (each between two random points of the
    /// path, full or [partial](Self::partial_shortcuts)). A deterministic pass (each vertex
    /// to the farthest later vertex it sees) runs before the first pass and after each.
    pub shortcut_iterations: usize,
    /// Most passes of [`shortcut_iterations`](Self::shortcut_iterations) random shortcuts;
    /// the passes stop earlier once one shortens the path by no more than
    /// [`shortcut_tolerance`](Self::shortcut_tolerance) of its length (then the length has
    /// converged: a fixed number of attempts either stops short of it or wastes checks).
    pub shortcut_passes: usize,
    /// Relative gain below which the shortcut passes, and the tightening sweeps, stop
    /// (0.01: one percent of the length).
    pub shortcut_tolerance: f64,
    /// Probability that a random shortcut is partial: it straightens only a random subset
    /// of the joints between its two points and the others follow the path (Geraerts &
    /// Overmars' partial shortcuts; OMPL shortcuts one subspace of a compound space in the
    /// same way). A full shortcut fails whenever a single joint must keep its detour.
    pub partial_shortcuts: f64,
    /// Clearance kept by every edge the smoothing adds (shortcuts, the deterministic pass,
    /// the tightening band), in the validity's distance unit (metres for the collision
    /// world; see [`Validity::is_valid_with_clearance`](crate::Validity::is_valid_with_clearance)):
    /// each checked state of a new edge must be valid with this much to spare (on an edge
    /// from the path's start or goal, only as much as that end has). A path that grazes the
    /// obstacles between the checked states fails the finer verification, and re-smoothing
    /// it at both resolutions costs several times the first smoothing; 1 cm makes that rare
    /// on the Panda problems. 0, or a validity without a clearance measure, for plain
    /// validity.
    pub clearance: f64,
    /// Most sweeps of the tightening pass (an elastic band that only shortens: interior
    /// nodes move towards their neighbours' midpoint while the edges stay valid and the
    /// clearance is kept); 0 disables it.
    pub tighten_sweeps: usize,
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
            stop: None,
            max_nodes: 100_000,
            goal_sample_probability: 0.1,
            max_goal_draws: 100,
            seed: 0,
            shortcut_iterations: 10,
            shortcut_passes: 10,
            shortcut_tolerance: 0.01,
            partial_shortcuts: 0.5,
            clearance: 0.01,
            tighten_sweeps: 4,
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
    /// Whether [`stop`](Self::stop) has been requested.
    pub fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(Stop::requested)
    }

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
        for (name, v) in [
            ("shortcut_tolerance", self.shortcut_tolerance),
            ("clearance", self.clearance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidOptions(format!(
                    "{name} = {v} must be finite and non-negative"
                )));
            }
        }
        if !(0.0..=1.0).contains(&self.partial_shortcuts) {
            return Err(Error::InvalidOptions(format!(
                "partial_shortcuts = {} must be in [0, 1]",
                self.partial_shortcuts
            )));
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
