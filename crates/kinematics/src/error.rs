use std::path::PathBuf;

/// Errors of the kinematics crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The URDF text could not be parsed.
    #[error("malformed URDF: {0}")]
    MalformedUrdf(String),
    /// The SRDF text is not well-formed XML, not a `<robot>`, or has a
    /// `disable_collisions` entry without both links.
    #[error("malformed SRDF: {0}")]
    MalformedSrdf(String),
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// The URDF's link/joint structure is not a tree.
    #[error("invalid URDF tree: {0}")]
    InvalidTree(String),
    /// A joint element is invalid (zero axis, bad limits, non-finite origin...).
    #[error("invalid joint `{joint}`: {reason}")]
    InvalidJoint {
        /// The joint's name.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// The URDF uses a joint type this crate does not model inside a chain.
    #[error("joint `{joint}` has unsupported type {kind} inside the chain")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A movable joint on the chain follows another joint (URDF `<mimic>`);
    /// coupled joints are not modelled, and a free one would break the coupling.
    #[error("joint `{joint}` mimics joint `{follows}`: coupled (mimic) joints are not supported inside a chain; make it fixed or end the chain before it")]
    MimicJoint {
        /// The mimic joint.
        joint: String,
        /// The joint it follows.
        follows: String,
    },
    /// A link named by the caller is not in the URDF.
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    /// The tip is not below the base in the tree.
    #[error("link `{tip}` is not a descendant of `{base}`")]
    NotAChain {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// The chain has no revolute, continuous or prismatic joint.
    #[error("chain `{base}` -> `{tip}` has no movable joint")]
    NoMovableJoint {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A joint vector has the wrong length.
    #[error("joint vector has {got} values, the chain has {expected} movable joints")]
    WrongDof {
        /// The chain's number of movable joints.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A joint vector holds NaN or infinity.
    #[error("joint vector holds a non-finite value at index {index}")]
    NonFiniteJoints {
        /// The first bad index.
        index: usize,
    },
    /// A target pose is non-finite or its rotation is not orthonormal.
    #[error("invalid pose: {0}")]
    InvalidPose(String),
    /// IK did not reach the pose within its budget.
    #[error("IK did not reach the pose within {iterations} iterations ({restarts} restarts); best error {position_error:.3e} m, {rotation_error:.3e} rad")]
    IkNotReached {
        /// Iterations spent.
        iterations: usize,
        /// Random restarts spent.
        restarts: usize,
        /// Best position error seen.
        position_error: f64,
        /// Best rotation error seen.
        rotation_error: f64,
    },
    /// A collision mesh is missing or not a readable STL file.
    #[error("collision mesh of link `{link}` ({path}): {reason}")]
    Mesh {
        /// The link whose collision geometry names the mesh.
        link: String,
        /// The mesh path as resolved.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// An option or argument is out of its valid range.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
