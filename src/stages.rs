//! The one conversion from a scene's options to each stage's own options, so
//! the pipeline and the study configure the stages the same way.

use crate::grasp_gen::{self, EvalOptions, GenerateOptions};
use crate::motion::MotionOptions;
use crate::scene::{Arm, OptionsSpec, Scene};
use crate::sq_fit::{cloud::Selector, RecoverOptions};

impl OptionsSpec {
    /// Superquadric recovery, picking the cluster `select` says.
    pub fn recover_options(&self, select: Selector) -> RecoverOptions {
        RecoverOptions {
            mirror: self.mirror,
            select,
            ..RecoverOptions::default()
        }
    }

    /// Grasp generation on the superquadric.
    pub fn generate_options(&self) -> GenerateOptions {
        GenerateOptions {
            spacing: self.grasp_spacing,
            tilt: self.tilt_deg.to_radians(),
            ..GenerateOptions::default()
        }
    }

    /// Grasp validation and ranking by `ranking`, the IK sampler seeded by `seed`.
    pub fn eval_options(&self, ranking: grasp_gen::Strategy, seed: u64) -> EvalOptions {
        let mut eopts = EvalOptions {
            strategy: ranking,
            seed,
            ..EvalOptions::default()
        };
        eopts.sampler.solutions = self.ik_solutions.max(1);
        eopts
    }
}

impl Scene {
    /// Reach and transport of `arm`, its searches seeded by `seed` and given
    /// `max_iterations` each.
    pub fn motion_options(&self, arm: &Arm, seed: u64, max_iterations: usize) -> MotionOptions {
        let o = &self.spec.options;
        let defaults = MotionOptions::default();
        MotionOptions {
            planner: birrt::PlannerOptions {
                seed,
                max_iterations,
                ..defaults.planner
            },
            pregrasp: o.pregrasp,
            lift: o.lift,
            touch_links: arm.touch_links.clone(),
            table: self.spec.table.as_ref().map(|t| t.name.clone()),
            ..defaults
        }
    }
}
