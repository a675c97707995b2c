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
    /// No object has the id asked for.
    #[error("there is no object {id}: the cloud holds {count} (ids 0..{count}; `goalgrasp objects` lists them)")]
    NoSuchObject {
        /// The id asked for.
        id: usize,
        /// The objects there are.
        count: usize,
    },
    /// The point given to choose an object by lies far from every object.
    #[error(
        "no object near [{:.3}, {:.3}, {:.3}]: the nearest, object {nearest}, has its centre {distance:.3} m away (it spans {radius:.3} m about it)",
        point[0], point[1], point[2]
    )]
    NothingNear {
        /// The point.
        point: [f64; 3],
        /// The nearest object's id.
        nearest: usize,
        /// The distance of its centroid (m).
        distance: f64,
        /// Half its bounding diagonal (m).
        radius: f64,
    },
    /// The object asked for lies beyond the range limit.
    #[error("object {id} is {distance:.3} m from the camera, beyond max_range = {max_range} m")]
    BeyondRange {
        /// Its id.
        id: usize,
        /// Its centroid's distance from the camera (m).
        distance: f64,
        /// The limit (m).
        max_range: f64,
    },
    /// The fit says the chosen cluster is not one whole object.
    #[error(
        "object {id} is not one whole object: {reasons} (allow_partial / --allow-partial to go on)"
    )]
    NotWholeObject {
        /// The object's id.
        id: usize,
        /// The gate's refusals ([`crate::objects::Concern`]), in words.
        reasons: String,
    },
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
