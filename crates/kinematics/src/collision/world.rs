//! [`CollisionWorld`] (shared, read-only while queried), its options and its
//! per-thread [`CollisionData`], and placing the bodies at a configuration.

use std::collections::HashSet;
use std::fmt;
use std::sync::Arc;

use super::geometry::Body;
use crate::data::Data;
use crate::frame::Frame;
use crate::model::Model;

/// Options of [`CollisionWorld::new`].
#[derive(Clone, Debug)]
pub struct CollisionOptions {
    /// Bodies closer than this (metres) are in collision.
    pub margin: f64,
    /// SRDF text whose `disable_collisions` pairs are skipped.
    pub srdf: Option<String>,
    /// Without an SRDF, sample this many random configurations to find the link
    /// pairs that never or always collide and skip them (0 = do not sample).
    pub sample_disabled_pairs: usize,
    /// Seed of that sampling.
    pub seed: u64,
    /// With sampling: link pairs in collision at this configuration are skipped
    /// too (the setup assistant's "default" pairs); `None` = the joint-range middle.
    pub default_configuration: Option<Vec<f64>>,
}

impl Default for CollisionOptions {
    fn default() -> Self {
        Self {
            margin: 0.0,
            srdf: None,
            sample_disabled_pairs: 2000,
            seed: 0,
            default_configuration: None,
        }
    }
}

/// Per-thread scratch of a [`CollisionWorld`].
#[derive(Clone, Debug)]
pub struct CollisionData {
    /// Kinematics scratch (FK frames of the last query).
    pub kin: Data,
    pub(super) robot: Vec<Frame>,
    pub(super) attached: Vec<Frame>,
}

/// Robot + environment + attached objects, immutable once built and `Send + Sync`;
/// clone it cheaply to make a variant (another attachment, an allowed contact).
#[derive(Clone)]
pub struct CollisionWorld {
    pub(super) model: Arc<Model>,
    pub(super) robot: Vec<Body>,
    pub(super) env: Vec<Body>,
    pub(super) attached: Vec<Body>,
    pub(super) margin: f64,
    /// Link pairs never tested, as indices into `model.links`, smaller first.
    pub(super) disabled_links: HashSet<(usize, usize)>,
    /// Body names allowed to touch, in the order given (looked up both ways).
    pub(super) allowed: HashSet<(String, String)>,
    /// The body index pairs queries test, kept in step with the fields above by
    /// `rebuild_pairs` so that a query only walks lists.
    pub(super) self_pairs: Vec<(u32, u32)>,
    pub(super) env_pairs: Vec<(u32, u32)>,
    pub(super) att_env_pairs: Vec<(u32, u32)>,
    pub(super) att_robot_pairs: Vec<(u32, u32)>,
}

impl fmt::Debug for CollisionWorld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CollisionWorld")
            .field("robot_bodies", &self.robot.len())
            .field(
                "obstacles",
                &self.env.iter().map(|b| b.name.as_str()).collect::<Vec<_>>(),
            )
            .field("attached", &self.attached.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("margin", &self.margin)
            .finish()
    }
}

impl CollisionWorld {
    /// The kinematic model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The safety margin.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of self-collision body pairs tested per query.
    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// Names of the obstacles.
    pub fn obstacle_names(&self) -> Vec<&str> {
        self.env.iter().map(|b| b.name.as_str()).collect()
    }

    /// Fresh per-thread scratch.
    pub fn data(&self) -> CollisionData {
        CollisionData {
            kin: self.model.data(),
            robot: vec![Frame::identity(); self.robot.len()],
            attached: vec![Frame::identity(); self.attached.len()],
        }
    }

    /// FK at `q`, then the frame of every moving body into `d` (an obstacle's
    /// frame is its offset, so it has none there).
    pub(super) fn place(&self, d: &mut CollisionData, q: &[f64]) {
        self.model.fk_unchecked(&mut d.kin, q);
        for (b, f) in self.robot.iter().zip(d.robot.iter_mut()) {
            *f = d.kin.frames[b.frame].mul(&b.offset);
        }
        for (b, f) in self.attached.iter().zip(d.attached.iter_mut()) {
            *f = d.kin.tool.mul(&b.offset);
        }
    }
}
