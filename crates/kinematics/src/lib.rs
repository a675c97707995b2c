//! Kinematics for goalgrasp: URDF → chain [`Model`], forward kinematics, the
//! geometric Jacobian, Yoshikawa manipulability and numeric IK.
//!
//! Entry points:
//! - [`RobotDescription::from_urdf_file`] / [`RobotDescription::from_urdf_str`]: a checked link/joint tree.
//! - [`RobotDescription::chain`] or [`Model::from_urdf_file`]: an immutable chain `base → tip`.
//! - [`Model::data`]: per-thread scratch; [`Model::fk`], [`Model::jacobian`],
//!   [`Model::manipulability`], [`Model::ik`].
//!
//! ```
//! use kinematics::{Model, IkOptions};
//! let urdf = r#"<robot name="r">
//!   <link name="base"/><link name="l1"/><link name="tip"/>
//!   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
//!     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
//!   <joint name="j2" type="fixed"><parent link="l1"/><child link="tip"/>
//!     <origin xyz="0.5 0 0"/></joint>
//! </robot>"#;
//! let model = Model::from_urdf_str(urdf, "base", "tip").unwrap();
//! let mut data = model.data();
//! let pose = model.fk(&mut data, &[std::f64::consts::FRAC_PI_2]).unwrap();
//! assert!((pose.translation.y - 0.5).abs() < 1e-12);
//! ```
//!
//! Modules, lower layers first; each uses only modules listed above it, so
//! the graph is a DAG:
//! - `error`: [`Error`], [`Result`].
//! - [`frame`]: [`Frame`], the rotation-matrix transform of the hot loops.
//! - `urdf`: [`RobotDescription`], the checked link/joint tree, and mesh loading.
//! - `srdf`: the SRDF's disabled collision pairs ([`parse_disabled_collisions`]).
//! - `data`: [`Data`], the per-thread scratch of a model (IK's buffers included).
//! - `model`: [`Model`], cut from a description; FK, Jacobian, manipulability into a [`Data`].
//! - `tree`: the whole tree for a viewer: [`RobotDescription::joint_transforms`] and
//!   [`absolute_mesh_uris`] (uses urdf).
//! - `ik`: [`Model::ik`], damped least squares with restarts, on a [`Data`].
//! - [`collision`]: [`CollisionWorld`] (uses model, data, urdf shapes, srdf).
//! - `sampler`: [`CollisionWorld::ik_solutions`], the parallel IK sampler (uses collision, ik).
#![warn(missing_docs)]

pub mod collision;
mod data;
mod error;
pub mod frame;
mod ik;
mod model;
mod sampler;
mod srdf;
mod tree;
mod urdf;

pub use collision::{
    hull_deficit, CollisionData, CollisionOptions, CollisionWorld, Contact, Geometry, Obstacle,
    ShapeSet,
};
pub use data::Data;
pub use error::{Error, Result};
pub use frame::Frame;
pub use ik::{IkOptions, IkSolution, IkStats};
pub use model::{manipulability_of, wrap_angle, ChainJoint, ChainLink, Model};
pub use sampler::{pose_seed, IkMemo, IkSet, SamplerOptions, Situated};
pub use srdf::{parse_disabled_collisions, srdf_disabled_pairs, DisabledCollision};
pub use tree::{absolute_mesh_uris, AbsoluteUrdf, JointTransform};
pub use urdf::{
    read_stl_vertices, CollisionGeometry, JointInfo, JointKind, LinkInfo, PackageRoots,
    RobotDescription, Shape, MAX_MESH_BYTES, MAX_MESH_TRIANGLES, MAX_XML_DEPTH, TREE_MAX_INDENT,
};

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync>() {}

    #[test]
    fn model_is_send_sync() {
        assert_send_sync::<Model>();
    }
}
