//! [`Data`], the per-thread scratch of a [`crate::Model`], with the buffers of
//! every algorithm that runs on it (FK, Jacobian, link frames, IK).
//!
//! It sits below both `model` and `ik` so that neither has to reach into the
//! other for it: the scratch a solver needs is known here, its algorithm is not.

use nalgebra::{Matrix6xX, Vector3};

use crate::frame::Frame;

/// Per-thread scratch for a [`crate::Model`]: nothing in it is shared, nothing is
/// allocated after creation.
#[derive(Clone, Debug)]
pub struct Data {
    /// Chain frames: `frames[0]` is the base, `frames[k]` follows movable joint `k − 1`.
    pub frames: Vec<Frame>,
    /// World (base) axis of each movable joint.
    pub axes: Vec<Vector3<f64>>,
    /// World (base) origin of each movable joint.
    pub origins: Vec<Vector3<f64>>,
    /// Tool frame from the last FK.
    pub tool: Frame,
    /// Geometric Jacobian of the tool origin, linear rows first.
    pub jacobian: Matrix6xX<f64>,
    /// Link frames from the last [`crate::Model::link_frames_from_fk`].
    pub link_frames: Vec<Frame>,
    pub(crate) ik: IkScratch,
}

impl Data {
    /// Scratch for a chain of `dof` movable joints carrying `links` links.
    pub(crate) fn new(dof: usize, links: usize) -> Self {
        Self {
            frames: vec![Frame::identity(); dof + 1],
            axes: vec![Vector3::zeros(); dof],
            origins: vec![Vector3::zeros(); dof],
            tool: Frame::identity(),
            jacobian: Matrix6xX::zeros(dof),
            link_frames: vec![Frame::identity(); links],
            ik: IkScratch::new(dof),
        }
    }
}

/// Joint vectors of one IK solve: the iterate, the trial step and the best seen.
#[derive(Clone, Debug)]
pub(crate) struct IkScratch {
    /// The current iterate; after a solve, its result.
    pub(crate) q: Vec<f64>,
    pub(crate) cand: Vec<f64>,
    pub(crate) best: Vec<f64>,
    /// The step, and the joints it holds at a limit ([`crate::IkOptions::hold_limits`]).
    pub(crate) dq: Vec<f64>,
    pub(crate) held: Vec<bool>,
}

impl IkScratch {
    /// Buffers for `n` joints (`n = 0` allocates nothing: IK swaps such an empty
    /// one into [`Data`] while it borrows the real buffers).
    pub(crate) fn new(n: usize) -> Self {
        Self {
            q: vec![0.0; n],
            cand: vec![0.0; n],
            best: vec![0.0; n],
            dq: vec![0.0; n],
            held: vec![false; n],
        }
    }
}
