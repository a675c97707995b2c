//! The error type of the point-cloud readers and writers.

use std::path::PathBuf;

use super::CloudFormat;

/// What can go wrong reading or writing a point cloud.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The file could not be opened, read or written.
    #[error("cannot access {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// Neither the extension nor the first bytes name a supported format.
    #[error("unknown point-cloud format for {what} (supported: .ply, .pcd, .npy, .mcap)")]
    UnknownFormat {
        /// The path, or a description of the bytes.
        what: String,
    },
    /// The file does not follow its format.
    #[error("malformed {format} data: {reason}")]
    Malformed {
        /// The format being read.
        format: CloudFormat,
        /// What is wrong, and where.
        reason: String,
    },
    /// The file is well formed but uses a feature this reader does not handle.
    #[error("unsupported {format} feature: {what}")]
    Unsupported {
        /// The format being read.
        format: CloudFormat,
        /// The feature.
        what: String,
    },
    /// The MCAP file has no topic whose schema is a supported point cloud.
    #[error(
        "no point-cloud topic (sensor_msgs/msg/PointCloud2 in cdr, foxglove.PointCloud in protobuf or json) among [{}]",
        available.join(", ")
    )]
    NoCloudTopic {
        /// The topics the file has.
        available: Vec<String>,
    },
    /// The requested MCAP topic is not in the file.
    #[error("topic {topic:?} not found among [{}]", available.join(", "))]
    TopicNotFound {
        /// The requested topic.
        topic: String,
        /// The topics the file has.
        available: Vec<String>,
    },
    /// The requested MCAP topic exists but does not carry a supported point cloud.
    #[error(
        "topic {topic:?} has schema {schema_name:?} with message encoding {message_encoding:?}, not a supported point cloud"
    )]
    UnsupportedSchema {
        /// The requested topic.
        topic: String,
        /// Its schema name (empty if it has none).
        schema_name: String,
        /// Its message encoding.
        message_encoding: String,
    },
    /// The topic has fewer messages than the requested index.
    #[error("message index {index} out of range: topic {topic:?} has {count} messages")]
    MessageIndexOutOfRange {
        /// The topic.
        topic: String,
        /// The requested index (0-based).
        index: usize,
        /// How many messages the topic has.
        count: usize,
    },
    /// A coordinate field (`x`, `y` or `z`) is absent.
    #[error("{format} data has no field {field:?}")]
    MissingField {
        /// The format being read.
        format: CloudFormat,
        /// The missing field.
        field: String,
    },
    /// A recording could not be written.
    #[error("cannot write the recording: {reason}")]
    Write {
        /// What failed.
        reason: String,
    },
    /// The file claims more points than [`ReadOptions::max_points`](super::ReadOptions::max_points).
    #[error("{format} data claims {claimed} points, more than the limit of {max}")]
    TooLarge {
        /// The format being read.
        format: CloudFormat,
        /// The number of points the file claims.
        claimed: u128,
        /// The limit in force.
        max: usize,
    },
    /// The file announces more bytes of some part than the reader's cap for it
    /// (checked from the header, before anything is inflated or allocated).
    #[error("{format} {what} of {claimed} bytes is more than the limit of {max} bytes")]
    TooManyBytes {
        /// The format being read.
        format: CloudFormat,
        /// The part, e.g. `binary_compressed data once decompressed`.
        what: &'static str,
        /// The bytes announced.
        claimed: u128,
        /// The limit in force.
        max: u64,
    },
}

impl IoError {
    pub(crate) fn malformed(format: CloudFormat, reason: impl Into<String>) -> Self {
        IoError::Malformed {
            format,
            reason: reason.into(),
        }
    }

    pub(crate) fn unsupported(format: CloudFormat, what: impl Into<String>) -> Self {
        IoError::Unsupported {
            format,
            what: what.into(),
        }
    }

    pub(crate) fn missing(format: CloudFormat, field: &str) -> Self {
        IoError::MissingField {
            format,
            field: field.to_owned(),
        }
    }
}

/// Checks a claimed point count against the limit.
pub(crate) fn check_count(
    format: CloudFormat,
    claimed: u128,
    max: usize,
) -> Result<usize, IoError> {
    if claimed > max as u128 {
        return Err(IoError::TooLarge {
            format,
            claimed,
            max,
        });
    }
    // `claimed <= max <= usize::MAX`.
    usize::try_from(claimed).map_err(|_| IoError::TooLarge {
        format,
        claimed,
        max,
    })
}
