//! Glue to `goalgrasp-kinematics`: the collision world as a [`Validity`], IK of a goal pose as
//! a [`GoalSampler`], and a [`Space`] from a chain's joint limits.

use crate::{Error, GoalSampler, Result, Space, Validity};
use kinematics::{CollisionData, CollisionWorld, Data, Frame, IkOptions, Model};
use nalgebra::Isometry3;
use rand::RngCore;
use std::sync::Mutex;

impl Validity for CollisionWorld {
    type Scratch = CollisionData;

    fn scratch(&self) -> CollisionData {
        self.data()
    }

    /// Collision-free (robot vs obstacles, self, attached objects); a configuration of the
    /// wrong length is invalid.
    #[inline]
    fn is_valid(&self, d: &mut CollisionData, q: &[f64]) -> bool {
        q.len() == self.model().dof() && self.is_free(d, q)
    }

    /// The first contact found, as `"panda_link5 vs table"`.
    fn explain(&self, d: &mut CollisionData, q: &[f64]) -> Option<String> {
        if q.len() != self.model().dof() {
            return Some(format!(
                "{} joint values for a {}-joint robot",
                q.len(),
                self.model().dof()
            ));
        }
        self.check(d, q).map(|c| c.to_string())
    }

    /// [`CollisionWorld::clearance`] less the world's margin: metres to the nearest
    /// obstacle or attached-object contact (self-collisions are left to the validity check).
    #[inline]
    fn clearance(&self, d: &mut CollisionData, q: &[f64], up_to: f64) -> Option<f64> {
        if q.len() != self.model().dof() {
            return None;
        }
        let m = self.margin();
        Some(CollisionWorld::clearance(self, d, q, up_to + m) - m)
    }

    /// [`CollisionWorld::is_free_with_clearance`]: one FK, one pass over the pairs.
    #[inline]
    fn is_valid_with_clearance(&self, d: &mut CollisionData, q: &[f64], clearance: f64) -> bool {
        q.len() == self.model().dof() && self.is_free_with_clearance(d, q, clearance)
    }
}

impl Space {
    /// The joint-limit box of a chain with unit weights; continuous joints get `[−π, π]` (the
    /// metric does not wrap around).
    ///
    /// # Errors
    /// [`Error::InvalidSpace`] for a chain without joints or with an empty joint range.
    pub fn from_model(model: &Model) -> Result<Space> {
        let (lower, upper) = model.joints.iter().map(|j| j.sampling_range()).unzip();
        Space::new(lower, upper)
    }
}

/// IK solutions of one tool pose as a goal sampler: each draw starts the model's damped
/// least-squares IK from a random configuration (drawn with the planner's generator, so plans
/// stay reproducible) and returns the solution if it converged within the joint limits.
/// The planner then checks it for collisions.
pub struct IkGoal<'m> {
    model: &'m Model,
    target: Frame,
    /// IK budget of one draw (keep it small: a draw that fails costs one planner iteration).
    pub ik: IkOptions,
    data: Mutex<Data>,
}

impl<'m> IkGoal<'m> {
    /// A sampler of IK solutions of `target` (the tool frame's pose in the base frame), with
    /// the default budget of 300 IK iterations (5 starts) per draw.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] if `target` is not finite.
    pub fn new(model: &'m Model, target: &Isometry3<f64>) -> Result<Self> {
        let finite = target.translation.vector.iter().all(|x| x.is_finite())
            && target.rotation.coords.iter().all(|x| x.is_finite());
        if !finite {
            return Err(Error::InvalidInput(format!(
                "IK goal pose is not finite: {target}"
            )));
        }
        let ik = IkOptions {
            max_iterations: 300,
            ..IkOptions::default()
        };
        Ok(IkGoal {
            model,
            target: Frame::from_isometry(target),
            ik,
            data: Mutex::new(model.data()),
        })
    }
}

impl GoalSampler for IkGoal<'_> {
    fn sample(&self, rng: &mut dyn RngCore, out: &mut [f64]) -> bool {
        if out.len() != self.model.dof() {
            return false;
        }
        let Ok(mut d) = self.data.lock() else {
            return false;
        };
        self.model.random_configuration(rng, out);
        let stats = self.model.ik_into(&mut d, &self.target, out, rng, &self.ik);
        if !stats.converged {
            return false;
        }
        let q = self.model.ik_result(&d);
        if !self.model.within_limits(q, 0.0) {
            return false;
        }
        out.copy_from_slice(q);
        true
    }
}
