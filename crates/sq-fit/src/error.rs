//! The crate's error type.

/// Everything that can go wrong when recovering a superquadric.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The cloud has no points at all (or none left after dropping non-finite ones).
    #[error("empty point cloud")]
    EmptyCloud,
    /// Fewer points than the stage needs.
    #[error("too few points: {got} given, at least {needed} needed")]
    TooFewPoints {
        /// Points available.
        got: usize,
        /// Points needed.
        needed: usize,
    },
    /// Every point was NaN or infinite.
    #[error("all {count} points are non-finite")]
    AllNonFinite {
        /// Number of points given.
        count: usize,
    },
    /// The points span fewer than three dimensions (collinear or coplanar).
    #[error("degenerate point cloud: its spread has rank {rank} (collinear or coplanar points)")]
    DegenerateCloud {
        /// Numerical rank of the covariance (0, 1 or 2).
        rank: usize,
    },
    /// RANSAC found no supporting plane with objects on it.
    #[error("no table plane found")]
    NoPlane,
    /// The cloud is a plane (a table) and nothing else: nothing stands on it and
    /// nothing lies behind it (as a lone object's other faces would).
    #[error(
        "the cloud holds only a plane (the table): no object stands on it ({on_plane} of {points} points lie on the plane)"
    )]
    OnlyPlane {
        /// Points (after downsampling) within the plane distance of the plane.
        on_plane: usize,
        /// Points after downsampling.
        points: usize,
    },
    /// Without a table, the object cluster is flat: a bare table or a single face
    /// seen head-on, not a solid to fit.
    #[error(
        "the object cluster is flat: its {points} points lie within {rms_mm:.1} mm (RMS) of a plane (a table with nothing on it?)"
    )]
    FlatCluster {
        /// Points of the cluster.
        points: usize,
        /// RMS distance to the cluster's least-squares plane (mm).
        rms_mm: f64,
    },
    /// Nothing is left once the table and small clusters are removed.
    #[error("no object cluster left after segmentation")]
    NoCluster,
    /// A parameter or option is out of its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// Reading a mesh failed.
    #[error("mesh I/O: {0}")]
    Io(String),
    /// The optimiser produced no finite solution.
    #[error("fit failed: {0}")]
    FitFailed(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidParameter {
        name,
        reason: reason.into(),
    }
}
