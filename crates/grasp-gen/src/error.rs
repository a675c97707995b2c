//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong when describing hands or generating and ranking grasps.
///
/// An unreachable goal or an object no grasp fits is *not* an error: it is an
/// empty [`crate::GraspSet`] whose [`crate::Rejections`] say why.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A hand file could not be read.
    #[error("cannot read hand file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A hand description is not valid TOML or misses / misspells a field.
    #[error("malformed hand description: {0}")]
    MalformedHand(String),
    /// A hand description parses but a value is out of range.
    #[error("invalid hand `{hand}`: {reason}")]
    InvalidHand {
        /// The hand's name.
        hand: String,
        /// What is wrong.
        reason: String,
    },
    /// The hand's tip link is not part of the robot chain.
    #[error("hand `{hand}` is mounted on link `{link}`, which the chain `{base}` -> `{tip}` does not carry")]
    TipLinkNotInChain {
        /// The hand's name.
        hand: String,
        /// The link named by the hand.
        link: String,
        /// The chain's base link.
        base: String,
        /// The chain's tip link.
        tip: String,
    },
    /// A pose given by the caller is non-finite or not a rigid transform.
    #[error("invalid pose `{name}`: {reason}")]
    InvalidPose {
        /// Which pose.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An option or argument is out of its valid range.
    #[error("invalid argument `{name}`: {reason}")]
    InvalidArgument {
        /// The argument's name.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The superquadric is degenerate (zero or non-finite size, bad exponents, NaN pose).
    #[error("invalid superquadric: {0}")]
    InvalidShape(#[from] sq_fit::Error),
    /// The kinematics crate failed (IK sampler, collision queries).
    #[error("kinematics: {0}")]
    Kinematics(#[from] kinematics::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid_arg(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name,
        reason: reason.into(),
    }
}

/// Checks that a pose is finite with a unit quaternion.
pub(crate) fn check_pose(name: &'static str, pose: &nalgebra::Isometry3<f64>) -> Result<()> {
    let q = pose.rotation.quaternion();
    if !(pose.translation.vector.iter().all(|v| v.is_finite())
        && q.coords.iter().all(|v| v.is_finite()))
    {
        return Err(Error::InvalidPose {
            name,
            reason: "non-finite value (NaN or infinity)".into(),
        });
    }
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(Error::InvalidPose {
            name,
            reason: format!("rotation quaternion has norm {}, not 1", q.norm()),
        });
    }
    Ok(())
}

/// Re-validates a superquadric whose public fields may have been edited.
pub(crate) fn check_shape(sq: &sq_fit::Superquadric) -> Result<()> {
    sq_fit::Superquadric::new(sq.pose, sq.scale, sq.epsilon)?;
    Ok(())
}
