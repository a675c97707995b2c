//! The collision world: the robot's link geometry, environment obstacles and
//! objects attached to the hand, with configuration and segment queries and a
//! clearance (signed distance) query.
//!
//! parry appears only in this module. Robot spheres and capsules (the URDF
//! "cylinder + two end spheres" idiom is fused into one capsule) are tested with
//! closed-form distances; every other pair goes through parry after a
//! bounding-sphere early-out.
//!
//! Files, lower layers first (each uses only those above it):
//! - `geometry`: [`Geometry`], [`Obstacle`] and the internal body they become.
//! - `narrow`: the pair test of two placed bodies.
//! - `robot`: the bodies of the robot's links.
//! - `world`: [`CollisionWorld`], [`CollisionOptions`], [`CollisionData`]; placing bodies.
//! - `pairs`: which body pairs are tested (disabled link pairs, allowed contacts).
//! - `setup`: [`CollisionWorld::new`], obstacles, attachments, allowed contacts.
//! - `query`: [`Contact`], [`CollisionWorld::check`] and the other queries.
//! - `distance`: [`CollisionWorld::clearance`], the signed distance to the obstacles.

mod distance;
mod geometry;
mod narrow;
mod pairs;
mod query;
mod robot;
mod setup;
mod world;

pub use geometry::{hull_deficit, Geometry, Obstacle};
pub use query::Contact;
pub use setup::ShapeSet;
pub use world::{CollisionData, CollisionOptions, CollisionWorld};

/// Kept here for callers of `collision::srdf_disabled_pairs`, its old home.
pub use crate::srdf::srdf_disabled_pairs;
