//! The two traits the planner is generic over: configuration validity and goal sampling.

use rand::RngCore;

/// Validity of configurations (collision-free, within any extra constraint).
///
/// Implemented by the collision world of `goalgrasp-kinematics` and by test spaces. The planner
/// calls [`Validity::scratch`] once per planning call (per thread) and passes that scratch to
/// every check, so an implementation keeps its buffers there and allocates nothing per check.
/// Joint limits are checked by the planner; `is_valid` is only called within them.
pub trait Validity: Sync {
    /// Per-thread buffers.
    type Scratch: Send;
    /// Fresh per-thread buffers.
    fn scratch(&self) -> Self::Scratch;
    /// Whether `q` is valid (e.g. collision-free).
    fn is_valid(&self, scratch: &mut Self::Scratch, q: &[f64]) -> bool;
    /// Why `q` is invalid, for error messages (e.g. `"panda_link5 vs table"`); `None` if valid or
    /// unknown. Called only on error paths, so it may be slow.
    fn explain(&self, scratch: &mut Self::Scratch, q: &[f64]) -> Option<String> {
        let _ = (scratch, q);
        None
    }
    /// How far `q` is from being invalid, in the checker's own distance unit (metres for the
    /// collision world: the smallest distance between the robot, its attached objects and
    /// the obstacles, less the safety margin); negative (a penetration depth) or zero when
    /// invalid, and any value of at least `up_to` may be reported as `up_to` (so that an
    /// implementation can skip pairs that are farther). `None` (the default) if the checker
    /// has no such measure: the planner then smooths without it, by validity alone.
    ///
    /// Used by the planner's tightening pass
    /// ([`PlannerOptions::clearance`](crate::PlannerOptions::clearance)) to keep the shortened
    /// path off the obstacles. `q` is within the joint limits and has the right length.
    fn clearance(&self, scratch: &mut Self::Scratch, q: &[f64], up_to: f64) -> Option<f64> {
        let _ = (scratch, q, up_to);
        None
    }
    /// Whether `q` is valid with at least `clearance` to spare (see
    /// [`clearance`](Self::clearance)); just valid for a checker without a clearance measure.
    /// The planner's smoother puts the states of every new edge to this test. The default
    /// calls both methods; an implementation that can do it in one pass should.
    fn is_valid_with_clearance(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        clearance: f64,
    ) -> bool {
        self.is_valid(scratch, q)
            && self
                .clearance(scratch, q, clearance)
                .is_none_or(|c| c >= clearance)
    }
}

/// A source of goal configurations, e.g. IK solutions of a goal pose from random seeds.
///
/// Used by the IK-BiRRT goal tree: with probability
/// [`PlannerOptions::goal_sample_probability`](crate::PlannerOptions::goal_sample_probability)
/// an iteration draws a goal, and a valid draw becomes a new root of the goal tree.
pub trait GoalSampler: Sync {
    /// Writes a goal configuration into `out` and returns `true`, or returns `false` if this
    /// draw found none (e.g. IK did not converge). Use `rng` for all randomness so that a
    /// plan is reproducible from its seed. The planner checks the limits and the validity of
    /// what is returned.
    fn sample(&self, rng: &mut dyn RngCore, out: &mut [f64]) -> bool;
}

impl<T: Validity + ?Sized> Validity for &T {
    type Scratch = T::Scratch;
    fn scratch(&self) -> Self::Scratch {
        (**self).scratch()
    }
    #[inline]
    fn is_valid(&self, scratch: &mut Self::Scratch, q: &[f64]) -> bool {
        (**self).is_valid(scratch, q)
    }
    fn explain(&self, scratch: &mut Self::Scratch, q: &[f64]) -> Option<String> {
        (**self).explain(scratch, q)
    }
    #[inline]
    fn clearance(&self, scratch: &mut Self::Scratch, q: &[f64], up_to: f64) -> Option<f64> {
        (**self).clearance(scratch, q, up_to)
    }
    #[inline]
    fn is_valid_with_clearance(
        &self,
        scratch: &mut Self::Scratch,
        q: &[f64],
        clearance: f64,
    ) -> bool {
        (**self).is_valid_with_clearance(scratch, q, clearance)
    }
}

/// Any `Fn(rng, out) -> bool` closure is a goal sampler.
impl<F> GoalSampler for F
where
    F: Fn(&mut dyn RngCore, &mut [f64]) -> bool + Sync,
{
    fn sample(&self, rng: &mut dyn RngCore, out: &mut [f64]) -> bool {
        self(rng, out)
    }
}
