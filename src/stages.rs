//! The one conversion from a scene's options to each stage's own options, so
//! the pipeline and the study configure the stages the same way.

use crate::grasp_gen::hold::HoldOptions;
use crate::grasp_gen::moves::{MoveOptions, Task};
use crate::grasp_gen::seen::SeenOptions;
use crate::grasp_gen::{self, Checks, EvalOptions, GenerateOptions, Hand};
use crate::kinematics::Geometry;
use crate::motion::{MotionOptions, TimingSpec};
use crate::scene::{Arm, OptionsSpec, Scene};
use crate::sq_fit::{cloud::Selector, objects::ImageSize, RecoverOptions};
use crate::strategy::Validation;
use crate::trajectory::TimingOptions;

impl OptionsSpec {
    /// Superquadric recovery, picking the object `select` says, of a cloud of
    /// `image` size if organized.
    pub fn recover_options(&self, select: Selector, image: Option<ImageSize>) -> RecoverOptions {
        RecoverOptions {
            mirror: self.mirror,
            select,
            max_range: self.max_range.unwrap_or(f64::INFINITY),
            allow_partial: self.allow_partial,
            image,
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

    /// Grasp validation by `validation` (the straight moves of `task` for
    /// [`Validation::Full`]) and ranking by `ranking`, the IK sampler seeded by
    /// `seed`, the holding check for the task's hand ([`OptionsSpec::hold_options`]).
    pub fn eval_options(
        &self,
        ranking: grasp_gen::Strategy,
        seed: u64,
        validation: Validation,
        task: &Task,
    ) -> EvalOptions {
        let mut eopts = EvalOptions {
            strategy: ranking,
            seed,
            checks: match validation {
                Validation::Paper => Checks::Paper,
                Validation::Full => Checks::Full(Box::new(task.clone())),
            },
            ..EvalOptions::default()
        };
        eopts.sampler.solutions = self.ik_solutions.max(1);
        eopts.hold = self.hold_options(&task.hand);
        eopts
    }

    /// The screen of the open fingers against the points seen on the object
    /// ([`grasp_gen::seen`]), with the approach and the opening of `moves`;
    /// off for the paper's validation, which is Algorithms 1 and 2 only.
    pub fn seen_options(&self, validation: Validation, moves: &MoveOptions) -> SeenOptions {
        SeenOptions {
            tolerance: self.seen_tolerance,
            min_points: match validation {
                Validation::Paper => 0,
                Validation::Full => self.seen_min_points,
            },
            ..SeenOptions::for_moves(moves)
        }
    }

    /// The holding check's options for `hand`: `None` (not computed) when
    /// `min_holding_margin` is 0 and the hand has no grip-force limit.
    pub fn hold_options(&self, hand: &Hand) -> Option<HoldOptions> {
        (self.min_holding_margin > 0.0 || hand.max_grip_force.is_some()).then(|| HoldOptions {
            mu: self.mu,
            torsional_friction: self.torsional_friction,
            mass: self.mass,
            density: self.density,
            min_margin: self.min_holding_margin,
            ..HoldOptions::default()
        })
    }

    /// How motions are timed: the limits, their scales, the gripper.
    pub fn timing_spec(&self) -> TimingSpec {
        TimingSpec {
            max_acceleration: self.max_acceleration.clone(),
            max_velocity: self.max_velocity.clone(),
            options: TimingOptions {
                velocity_scale: self.velocity_scale,
                acceleration_scale: self.acceleration_scale,
                ..TimingOptions::default()
            },
            gripper_speed: self.gripper_speed,
            ..TimingSpec::default()
        }
    }

    /// The straight moves' options, the fresh pre-grasp samples seeded by `seed`.
    pub fn move_options(&self, seed: u64) -> MoveOptions {
        MoveOptions {
            pregrasp: self.pregrasp,
            lift: self.lift,
            seed,
            ..MoveOptions::default()
        }
    }
}

impl Scene {
    /// The searches of a pick-and-place, seeded by `seed` and given
    /// `max_iterations` each.
    pub fn motion_options(&self, seed: u64, max_iterations: usize) -> MotionOptions {
        let defaults = MotionOptions::default();
        MotionOptions {
            planner: birrt::PlannerOptions {
                seed,
                max_iterations,
                ..defaults.planner
            },
            timing: self.spec.options.timing_spec(),
            carry_clearance: self.spec.options.carry_clearance,
            max_detour: self.spec.options.max_detour,
        }
    }

    /// What `arm`'s validation and planner know of the task: the hand, the
    /// object's shapes `(surface, keep_off)` ([`crate::motion::object_shapes`]),
    /// the links that may touch it, the straight moves' options
    /// (their samples seeded by `seed`).
    pub fn task(&self, arm: &Arm, (surface, object): (Geometry, Geometry), seed: u64) -> Task {
        Task {
            hand: self.hand.clone(),
            object,
            surface,
            touch_links: arm.touch_links.clone(),
            finger_links: arm.finger_links.clone(),
            moves: self.spec.options.move_options(seed),
        }
    }
}
