//! goalgrasp: goal-driven pick-and-place planning for objects a robot has never seen.
//!
//! From one depth view it fits a superquadric ([`sq_fit`]), generates grasps on it
//! ([`grasp_gen`]), keeps those a 7-DOF arm can execute at the start and at the goal,
//! ranks them by situated grasp manipulability at the goal ([`kinematics`]) and plans
//! reach and transport with an IK-BiRRT ([`birrt`]).
//!
//! Entry points of this root package:
//! - [`io`]: point-cloud readers (PLY, PCD, NPY, MCAP) and writers.
//! - [`assets`]: the embedded default robots.

pub use birrt;
pub use grasp_gen;
pub use kinematics;
pub use sq_fit;

pub mod assets;
mod error;
pub mod experiment;
pub mod scene;
pub use error::Error;
pub use scene::Scene;
pub mod io;
pub mod motion;
pub mod pipeline;
pub mod report;
pub use pipeline::{Pipeline, Plan};
