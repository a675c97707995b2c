//! Point-cloud readers and writers.
//!
//! Entry points:
//! - [`read_cloud`] reads a `.ply`, `.pcd`, `.npy` or `.mcap` file (format by
//!   extension, falling back to the first bytes); [`read_cloud_bytes`] reads from
//!   memory.
//! - [`list_topics`] / [`list_cloud_topics`] tell what an MCAP file holds.
//! - [`write_ply`], [`write_pcd`], [`write_npy`] (and their `*_to_bytes` twins)
//!   write clouds back.
//! - [`SceneRecorder`] writes an MCAP recording for Foxglove: clouds, scene
//!   entities (meshes, cubes, arrows, axes, texts, with metadata), frame
//!   transforms (one or several a message), joint states, and the ROS 2
//!   JointState, JointTrajectory and String (a robot description) in CDR.
//!
//! Supported:
//! - PLY: `ascii`, `binary_little_endian`, `binary_big_endian`; the `x y z`
//!   properties of the `vertex` element (any numeric type), other properties
//!   and elements skipped.
//! - PCD v0.6/v0.7: `ascii`, `binary`, `binary_compressed` (LZF); `x y z` of
//!   type `F` size 4 or 8; other fields skipped; organized clouds; `VIEWPOINT`.
//! - NPY v1/v2/v3: `<f8`, `>f8`, `<f4`, `>f4`, shape `(N, 3)` or `(H, W, 3)`
//!   (a last axis longer than 3 keeps its first three columns; (3, N) with N > 3 is refused as transposed), C or Fortran
//!   order.
//! - MCAP: ROS 2 `sensor_msgs/msg/PointCloud2` (`cdr`), `foxglove.PointCloud`
//!   (`protobuf` or `json`; its `pose` is applied so points are in `frame_id`).
//!
//! Non-finite coordinates are kept as they are in the file.
//!
//! # Example
//! ```
//! use goalgrasp_io::{read_cloud_bytes, write_npy_to_bytes, CloudFormat, ReadOptions};
//! use nalgebra::Point3;
//!
//! let pts = vec![Point3::new(0.1, 0.2, 0.3), Point3::new(1.0, f64::NAN, 2.0)];
//! let bytes = write_npy_to_bytes(&pts);
//! let cloud = read_cloud_bytes(&bytes, CloudFormat::Npy, &ReadOptions::default())?;
//! assert_eq!(cloud.points.len(), 2);
//! assert_eq!(cloud.points[0], pts[0]);
//! assert!(cloud.points[1].y.is_nan());
//! # Ok::<(), goalgrasp_io::IoError>(())
//! ```

use std::fmt;
use std::path::Path;

use nalgebra::{Isometry3, Point3};

mod cdr;
mod error;
mod lzf;
mod mcap_in;
mod mcap_out;
mod npy;
mod num;
mod pcd;
mod ply;
mod protobuf;

pub use error::IoError;
pub use mcap_in::{
    list_cloud_topics, list_topics, TopicInfo, MAX_RECORD_BYTES as MCAP_MAX_RECORD_BYTES,
};
pub use mcap_out::{Primitive, Rgba, SceneEntity, SceneRecorder};
pub use npy::{write_npy, write_npy_to_bytes};
pub use pcd::{
    write_pcd, write_pcd_to_bytes, PcdEncoding,
    MAX_DECOMPRESSED_BYTES as PCD_MAX_DECOMPRESSED_BYTES,
};
pub use ply::{write_ply, write_ply_to_bytes, write_ply_with, PlyEncoding};

/// A point cloud as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// The points, row by row for an organized cloud. NaN and infinite
    /// coordinates are kept as they are in the file: downstream counts and drops
    /// them.
    pub points: Vec<Point3<f64>>,
    /// Points per row (the number of points if unorganized).
    pub width: u32,
    /// Rows (1 if unorganized).
    pub height: u32,
    /// The frame the points are expressed in, if the file says.
    pub frame_id: Option<String>,
    /// The acquisition time in nanoseconds since the Unix epoch, if the file says.
    pub stamp_ns: Option<u64>,
    /// Where the cloud came from, e.g. `"pcd binary_compressed"` or
    /// `"mcap /camera/points sensor_msgs/msg/PointCloud2 #0"`.
    pub source: String,
    /// The sensor pose in the cloud's frame, if the file gives one (PCD
    /// `VIEWPOINT`). It is not applied to the points.
    pub viewpoint: Option<Isometry3<f64>>,
}

impl PointCloud {
    /// Number of points, finite or not.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points at all.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Whether the cloud is organized (an image of `height > 1` rows).
    pub fn is_organized(&self) -> bool {
        self.height > 1
    }

    /// Number of points whose three coordinates are all finite.
    pub fn finite_count(&self) -> usize {
        self.points
            .iter()
            .filter(|p| p.coords.iter().all(|c| c.is_finite()))
            .count()
    }

    /// The points whose three coordinates are all finite, in order.
    pub fn finite_points(&self) -> Vec<Point3<f64>> {
        self.points
            .iter()
            .filter(|p| p.coords.iter().all(|c| c.is_finite()))
            .copied()
            .collect()
    }

    /// An unorganized cloud (`height` 1) with no metadata.
    pub(crate) fn unorganized(
        points: Vec<Point3<f64>>,
        format: CloudFormat,
        source: String,
    ) -> Result<Self, IoError> {
        let width = u32::try_from(points.len()).map_err(|_| IoError::TooLarge {
            format,
            claimed: points.len() as u128,
            max: u32::MAX as usize,
        })?;
        Ok(PointCloud {
            points,
            width,
            height: 1,
            frame_id: None,
            stamp_ns: None,
            source,
            viewpoint: None,
        })
    }
}

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CloudFormat {
    /// Stanford PLY.
    Ply,
    /// PCL's PCD.
    Pcd,
    /// NumPy `.npy`.
    Npy,
    /// MCAP recording (ROS 2 or Foxglove point clouds).
    Mcap,
}

impl CloudFormat {
    /// The format a file extension names (case-insensitive), if any.
    pub fn from_extension(ext: &str) -> Option<CloudFormat> {
        match ext.to_ascii_lowercase().as_str() {
            "ply" => Some(CloudFormat::Ply),
            "pcd" => Some(CloudFormat::Pcd),
            "npy" => Some(CloudFormat::Npy),
            "mcap" => Some(CloudFormat::Mcap),
            _ => None,
        }
    }

    /// The format the first bytes of a file announce, if any.
    pub fn detect(bytes: &[u8]) -> Option<CloudFormat> {
        if bytes.starts_with(b"\x89MCAP") {
            return Some(CloudFormat::Mcap);
        }
        if bytes.starts_with(b"\x93NUMPY") {
            return Some(CloudFormat::Npy);
        }
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Some(CloudFormat::Ply);
        }
        // A PCD starts with comments or with its first header keyword.
        let head = &bytes[..bytes.len().min(512)];
        let text = String::from_utf8_lossy(head);
        for line in text.lines() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let kw = line.split_whitespace().next().unwrap_or("");
            return matches!(kw, "VERSION" | "FIELDS" | "COLUMNS").then_some(CloudFormat::Pcd);
        }
        None
    }
}

impl fmt::Display for CloudFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CloudFormat::Ply => "PLY",
            CloudFormat::Pcd => "PCD",
            CloudFormat::Npy => "NPY",
            CloudFormat::Mcap => "MCAP",
        })
    }
}

/// Options for [`read_cloud`] and [`read_cloud_bytes`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// MCAP topic to read; `None` takes the first topic whose schema is a
    /// supported point cloud.
    pub topic: Option<String>,
    /// Which cloud message on the topic (0-based).
    pub message_index: usize,
    /// Refuse files claiming more points than this, to bound memory.
    pub max_points: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            topic: None,
            message_index: 0,
            max_points: 50_000_000,
        }
    }
}

/// Reads a point cloud from a file, choosing the format by extension and
/// falling back to the file's first bytes.
///
/// Only regular files are read, and only as many bytes as the file had when
/// opened: a device (`/dev/zero`), a FIFO, a socket or a directory is an error,
/// not a read that never ends or blocks.
///
/// # Errors
/// [`IoError::Io`] if the file cannot be read or is not a regular file, [`IoError::UnknownFormat`] if
/// neither extension nor content is recognised, and the errors of
/// [`read_cloud_bytes`].
pub fn read_cloud(path: &Path, opts: &ReadOptions) -> Result<PointCloud, IoError> {
    let bytes = read_regular_file(path, u64::MAX).map_err(|source| IoError::Io {
        path: path.to_owned(),
        source,
    })?;
    let format = path
        .extension()
        .and_then(|e| e.to_str())
        .and_then(CloudFormat::from_extension)
        .or_else(|| CloudFormat::detect(&bytes))
        .ok_or_else(|| IoError::UnknownFormat {
            what: path.display().to_string(),
        })?;
    read_cloud_bytes(&bytes, format, opts)
}

/// Reads a point cloud of the given format from memory.
///
/// # Errors
/// [`IoError::Malformed`] for data that does not follow the format (truncated,
/// inconsistent header...), [`IoError::Unsupported`] for valid features not
/// handled, [`IoError::MissingField`] without `x`, `y` or `z`,
/// [`IoError::TooLarge`] when more than `opts.max_points` are claimed, and for
/// MCAP [`IoError::NoCloudTopic`], [`IoError::TopicNotFound`],
/// [`IoError::UnsupportedSchema`] and [`IoError::MessageIndexOutOfRange`].
pub fn read_cloud_bytes(
    bytes: &[u8],
    format: CloudFormat,
    opts: &ReadOptions,
) -> Result<PointCloud, IoError> {
    match format {
        CloudFormat::Ply => ply::read(bytes, opts),
        CloudFormat::Pcd => pcd::read(bytes, opts),
        CloudFormat::Npy => npy::read(bytes, opts),
        CloudFormat::Mcap => mcap_in::read(bytes, opts),
    }
}

/// What kind of file a non-regular file is, for error messages ("a FIFO
/// (named pipe)", "a directory", …): the readers refuse such inputs and the CLI
/// such outputs with the same words.
pub fn file_kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Reads a whole regular file of at most `max_bytes` bytes. Devices, FIFOs,
/// sockets and directories are refused before they are opened (reading
/// `/dev/zero` never ends, opening a FIFO blocks until a writer comes), and no
/// more bytes are read than the file had when it was looked at, so memory is
/// bounded by the file's size even if it grows.
///
/// # Errors
/// The operating system's, or [`std::io::ErrorKind::InvalidInput`] for a file
/// that is not regular or is larger than `max_bytes`.
pub fn read_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read as _;
    let invalid = |msg: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, msg);
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let kind = file_kind(&meta.file_type());
        return Err(invalid(if kind.starts_with("not") {
            kind.to_string()
        } else {
            format!("{kind}, not a regular file")
        }));
    }
    let len = meta.len();
    if len > max_bytes {
        return Err(invalid(format!(
            "the file has {len} bytes, more than the limit of {max_bytes}"
        )));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    std::fs::File::open(path)?
        .take(len)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Reads a whole regular text file (UTF-8) of at most `max_bytes` bytes; see
/// [`read_regular_file`].
///
/// # Errors
/// As [`read_regular_file`], and [`std::io::ErrorKind::InvalidData`] for text
/// that is not UTF-8.
pub fn read_regular_text(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    String::from_utf8(read_regular_file(path, max_bytes)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text: {e}"),
        )
    })
}

/// Largest scene, URDF, SRDF or hand file read (bytes): real ones are a few
/// hundred kB.
pub const MAX_TEXT_FILE_BYTES: u64 = 64 << 20;

/// Writes `bytes` to `path`, mapping the error.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    std::fs::write(path, bytes).map_err(|source| IoError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Converts raw coordinates into points.
pub(crate) fn to_point(p: [f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2])
}
