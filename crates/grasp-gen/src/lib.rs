//! # goalgrasp-grasp-gen
//!
//! Grasps for an unseen object modelled as a superquadric, kept if a 7-DOF arm
//! can execute them with the object at its start *and* its goal pose, ranked by
//! situated grasp manipulability `m_g` (the paper's "Generating Valid
//! Candidates", Algorithms 1 and 2, and "Grasp Prioritization").
//!
//! Entry points:
//! - [`Hand`]: a gripper from TOML ([`Hand::from_file`], [`Hand::from_toml_str`],
//!   bundled [`Hand::franka`] and [`Hand::schunk_sdh`]), its collision
//!   [`Hand::geometry`] at an opening and [`Hand::close`] on a superquadric.
//! - [`generate`]: candidate TCP poses in the object frame from equal-distance
//!   surface samples ([`GenerateOptions`]).
//! - [`evaluate`]: hand collisions and IK at goal and start, `m_g`, ranking
//!   ([`Context`], [`EvalOptions`], [`Strategy`]) → [`GraspSet`].
//!
//! Conventions: the TCP frame has `z` along the approach and `x` along the
//! closing direction; a candidate's TCP starts at the surface sample pushed
//! `depth` into the object along the approach, then the closing centres it
//! between the finger stops and the palm standoff backs it off until the palm
//! face is `palm_clearance` from the object.
//!
//! ```
//! use nalgebra::{Isometry3, Vector3};
//! use grasp_gen::{generate, Hand};
//! // a 6 cm wide box: every kept candidate closes along its 6 cm side
//! let sq = sq_fit::Superquadric::new(Isometry3::identity(), Vector3::new(0.08, 0.03, 0.105), [0.1, 0.1])?;
//! let candidates = generate(&Hand::franka(), &sq, &Default::default())?;
//! for c in candidates.iter().filter(|c| c.width().is_some()) {
//!     assert!((c.width().unwrap() - 0.06).abs() < 2e-3);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

mod closing;
mod error;
mod evaluate;
mod generate;
mod hand;
pub mod hold;
pub mod moves;
pub mod seen;

pub use closing::{
    CloseFailure, Closure, FingerContact, CONTACT_TOLERANCE, FRICTION_ANGLE, MAX_FINGERS,
};
pub use error::{Error, Result};
pub use evaluate::{
    evaluate, rank, Checks, Context, EvalOptions, GraspSet, RankedGrasp, Reason, Rejected,
    Rejections, Strategy,
};
pub use generate::{approach_rotation, generate, Candidate, GenerateOptions, PARALLEL_COS};
pub use hand::{Finger, FingerPlace, Hand, Palm};
