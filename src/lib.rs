//! goalgrasp: goal-driven pick-and-place planning for objects a robot has never seen.
//!
//! From one depth view it fits a superquadric ([`sq_fit`]), generates grasps on it
//! ([`grasp_gen`]), keeps those a 7-DOF arm can execute at the start and at the goal,
//! ranks them by situated grasp manipulability at the goal ([`kinematics`]) and plans
//! reach and transport with an IK-BiRRT ([`birrt`]).
//!
//! This root library holds the method's orchestration; `docs/architecture.md`
//! maps the crates and the data flow. Its modules, lower layers first:
//! - [`strategy`]: the ranking strategies as users name them.
//! - [`scene`]: scene files, typed and checked, and each arm's collision world;
//!   [`limits`]: the accepted range of every scene option, checked on load.
//! - `stages`: the one conversion from scene options to each stage's options.
//! - [`motion`]: one grasp's pick-and-place ([`motion::plan_pick_place`]) and
//!   the rank-order loop ([`motion::try_in_rank_order`]), timed phase by phase
//!   ([`motion::timing`], the [`trajectory`] crate).
//! - [`pipeline`]: cloud → fit → grasps → ranked → plan, for every arm.
//! - [`handover`]: one arm hands the object to another where neither can do
//!   both ends.
//! - [`study`]: the paper's simulation study on the same stages and loop.
//! - [`viewer`]: the scene's robot as a viewer draws it (mesh URIs made absolute).
//! - [`sequence`]: several objects in one plan, their order chosen.
//! - [`io`] (the `goalgrasp-io` crate): point clouds and recordings in and out.
//! - [`assets`]: the embedded default robots, hands and demo scene.

pub use birrt;
pub use goalgrasp_io as io;
pub use grasp_gen;
pub use kinematics;
pub use sq_fit;
pub use trajectory;

pub mod assets;
mod error;
pub mod handover;
pub mod limits;
pub mod motion;
pub mod pipeline;
pub mod scene;
pub mod sequence;
mod stages;
pub mod strategy;
pub mod study;
pub mod viewer;

pub use error::{ArmFailure, Error, GoalBlocker, PlanningError, SceneError, StudySetupError};
pub use pipeline::{HandoverPlanned, Pipeline, Plan, PlanOptions, Planned};
pub use scene::{CloudFrame, Scene};
pub use strategy::{Strategy, Validation};
