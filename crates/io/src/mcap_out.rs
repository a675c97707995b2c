//! [`SceneRecorder`]: writes what the pipeline saw and planned as an MCAP file
//! that Foxglove opens: `foxglove.PointCloud`, `foxglove.SceneUpdate` (meshes as
//! triangle lists, cubes, arrows, axes, texts), `foxglove.FrameTransform` and
//! `foxglove.FrameTransforms`, and a `sensor_msgs/msg/JointState`-shaped
//! message, all JSON with `jsonschema` schemas; and the ROS 2 messages
//! `sensor_msgs/msg/JointState`, `trajectory_msgs/msg/JointTrajectory` and
//! `std_msgs/msg/String` (a robot description), CDR with `ros2msg` schemas.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use base64::Engine as _;
use nalgebra::{Isometry3, Point3, Vector3};
use serde_json::{json, Value};

use super::IoError;
use crate::cdr::CdrWriter;

/// An RGBA colour, components in `[0, 1]`.
pub type Rgba = [f64; 4];

/// One drawable part of a [`SceneEntity`], placed by its pose in the entity's frame.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Primitive {
    /// A triangle mesh: `vertices` indexed by `triangles`.
    Mesh {
        /// Placement of the vertices.
        pose: Isometry3<f64>,
        /// The vertices.
        vertices: Vec<Point3<f64>>,
        /// Vertex indices, three per triangle.
        triangles: Vec<[u32; 3]>,
        /// The colour.
        color: Rgba,
    },
    /// A box centred on its pose.
    Cube {
        /// Centre and orientation.
        pose: Isometry3<f64>,
        /// Edge lengths along the pose's x, y, z.
        size: Vector3<f64>,
        /// The colour.
        color: Rgba,
    },
    /// An arrow from the pose's origin along its x axis.
    Arrow {
        /// Tail and direction (x axis).
        pose: Isometry3<f64>,
        /// Total length, head included.
        length: f64,
        /// Shaft diameter (the head is twice as wide).
        diameter: f64,
        /// The colour.
        color: Rgba,
    },
    /// An ellipsoid centred on its pose.
    Sphere {
        /// Centre and orientation.
        pose: Isometry3<f64>,
        /// Diameters along the pose's x, y, z.
        size: Vector3<f64>,
        /// The colour.
        color: Rgba,
    },
    /// A polyline through `points` (e.g. a planned end-effector path).
    LineStrip {
        /// Placement of the points.
        pose: Isometry3<f64>,
        /// The vertices, in order.
        points: Vec<Point3<f64>>,
        /// Line width in metres.
        thickness: f64,
        /// The colour.
        color: Rgba,
    },
    /// A coordinate frame: red x, green y, blue z arrows of the given length.
    Axes {
        /// The frame.
        pose: Isometry3<f64>,
        /// Arrow length.
        length: f64,
    },
    /// A label at the pose's origin, facing the viewer (a billboard).
    Text {
        /// Where.
        pose: Isometry3<f64>,
        /// What it says.
        text: String,
        /// Font size in pixels (drawn the same size at any distance).
        font_size: f64,
        /// The colour.
        color: Rgba,
    },
}

/// A named group of primitives in one frame (a `foxglove.SceneEntity`).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneEntity {
    /// Identifier; a later entity with the same id replaces this one.
    pub id: String,
    /// The frame the primitives are expressed in.
    pub frame_id: String,
    /// What to draw.
    pub primitives: Vec<Primitive>,
    /// Key-value pairs Foxglove shows when the entity is selected (what it
    /// stands for: a rejection reason, a count).
    pub metadata: Vec<(String, String)>,
}

/// Writes an MCAP recording of clouds, scenes, transforms and joint states.
///
/// # Example
/// ```
/// use goalgrasp_io::{Primitive, SceneEntity, SceneRecorder};
/// use nalgebra::{Isometry3, Point3};
///
/// let mut rec = SceneRecorder::new(std::io::Cursor::new(Vec::new()))?;
/// rec.point_cloud("/cloud", 0, "camera", &[Point3::new(0.0, 0.0, 0.6)])?;
/// rec.frame_transform("/tf", 0, "world", "camera", &Isometry3::identity())?;
/// rec.scene("/scene", 0, &[SceneEntity {
///     id: "grasp0".into(),
///     frame_id: "world".into(),
///     primitives: vec![Primitive::Axes { pose: Isometry3::identity(), length: 0.1 }],
///     metadata: vec![("rank".into(), "0".into())],
/// }])?;
/// let bytes = rec.finish()?.into_inner();
/// assert!(bytes.starts_with(b"\x89MCAP0\r\n"));
/// # Ok::<(), goalgrasp_io::IoError>(())
/// ```
pub struct SceneRecorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    /// (schema name, schema encoding) -> schema id
    schemas: BTreeMap<(&'static str, &'static str), u16>,
    /// (topic, schema name) -> channel id
    channels: BTreeMap<(String, &'static str), u16>,
    sequence: u32,
}

fn write_err(e: mcap::McapError) -> IoError {
    IoError::Write {
        reason: e.to_string(),
    }
}

impl SceneRecorder<BufWriter<File>> {
    /// Creates (or truncates) the file at `path`.
    ///
    /// # Errors
    /// [`IoError::Io`] if the file cannot be created, [`IoError::Write`] if the
    /// MCAP header cannot be written.
    pub fn create(path: &Path) -> Result<Self, IoError> {
        let f = File::create(path).map_err(|source| IoError::Io {
            path: path.to_owned(),
            source,
        })?;
        SceneRecorder::new(BufWriter::new(f))
    }
}

impl<W: Write + Seek> SceneRecorder<W> {
    /// Starts a recording into `w`.
    ///
    /// # Errors
    /// [`IoError::Write`] if the MCAP header cannot be written.
    pub fn new(w: W) -> Result<Self, IoError> {
        let opts = mcap::WriteOptions::new()
            .library(concat!("goalgrasp ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd));
        Ok(SceneRecorder {
            writer: opts.create(w).map_err(write_err)?,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    fn write(
        &mut self,
        topic: &str,
        schema: &'static str,
        stamp_ns: u64,
        msg: &Value,
    ) -> Result<(), IoError> {
        let data = serde_json::to_vec(msg).map_err(|e| IoError::Write {
            reason: e.to_string(),
        })?;
        self.write_encoded(topic, Encoding::Json(schema), stamp_ns, &data)
    }

    fn write_encoded(
        &mut self,
        topic: &str,
        encoding: Encoding,
        stamp_ns: u64,
        data: &[u8],
    ) -> Result<(), IoError> {
        let (name, schema_encoding, message_encoding) = match encoding {
            Encoding::Json(n) => (n, "jsonschema", "json"),
            Encoding::Ros2(n) => (n, "ros2msg", "cdr"),
        };
        let key = (name, schema_encoding);
        let schema_id = match self.schemas.get(&key) {
            Some(&id) => id,
            None => {
                let text = match encoding {
                    Encoding::Json(n) => schema_json(n).to_string(),
                    Encoding::Ros2(n) => ros2_definition(n).to_string(),
                };
                let id = self
                    .writer
                    .add_schema(name, schema_encoding, text.as_bytes())
                    .map_err(write_err)?;
                self.schemas.insert(key, id);
                id
            }
        };
        let key = (topic.to_owned(), name);
        let channel_id = match self.channels.get(&key) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
                    .map_err(write_err)?;
                self.channels.insert(key, id);
                id
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: stamp_ns,
            publish_time: stamp_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(write_err)
    }

    /// Logs a `foxglove.PointCloud` of float64 `x y z` (exact), identity pose.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails.
    pub fn point_cloud(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        frame_id: &str,
        points: &[Point3<f64>],
    ) -> Result<(), IoError> {
        let mut data = Vec::with_capacity(24 * points.len());
        for p in points {
            for c in p.coords.iter() {
                data.extend_from_slice(&c.to_le_bytes());
            }
        }
        let fields: Vec<Value> = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(i, n)| json!({"name": n, "offset": 8 * i, "type": 8}))
            .collect();
        let msg = json!({
            "timestamp": stamp(stamp_ns),
            "frame_id": frame_id,
            "pose": pose(&Isometry3::identity()),
            "point_stride": 24,
            "fields": fields,
            "data": base64::engine::general_purpose::STANDARD.encode(&data),
        });
        self.write(topic, "foxglove.PointCloud", stamp_ns, &msg)
    }

    /// Logs a `foxglove.FrameTransform`: `child` placed in `parent` by `pose`.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails.
    pub fn frame_transform(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        parent: &str,
        child: &str,
        pose: &Isometry3<f64>,
    ) -> Result<(), IoError> {
        let q = pose.rotation.quaternion();
        let t = pose.translation.vector;
        let msg = json!({
            "timestamp": stamp(stamp_ns),
            "parent_frame_id": parent,
            "child_frame_id": child,
            "translation": {"x": t.x, "y": t.y, "z": t.z},
            "rotation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
        });
        self.write(topic, "foxglove.FrameTransform", stamp_ns, &msg)
    }

    /// Logs a `foxglove.FrameTransforms`: several transforms of one instant in
    /// one message, each `(parent, child, pose)` placing `child` in `parent`.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails.
    pub fn frame_transforms<S: AsRef<str>>(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        transforms: &[(S, S, Isometry3<f64>)],
    ) -> Result<(), IoError> {
        let transforms: Vec<Value> = transforms
            .iter()
            .map(|(parent, child, pose)| {
                let q = pose.rotation.quaternion();
                let t = pose.translation.vector;
                json!({
                    "timestamp": stamp(stamp_ns),
                    "parent_frame_id": parent.as_ref(),
                    "child_frame_id": child.as_ref(),
                    "translation": {"x": t.x, "y": t.y, "z": t.z},
                    "rotation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
                })
            })
            .collect();
        let msg = json!({ "transforms": transforms });
        self.write(topic, "foxglove.FrameTransforms", stamp_ns, &msg)
    }

    /// Logs a ROS 2 `std_msgs/msg/String` (CDR, `ros2msg` schema), as ROS 2
    /// publishes a robot's URDF on `/robot_description` (latched: one message).
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails or the text holds a NUL (a CDR string ends at one).
    pub fn ros2_string(&mut self, topic: &str, stamp_ns: u64, data: &str) -> Result<(), IoError> {
        if data.contains('\0') {
            return Err(IoError::Write {
                reason: "a ROS 2 string cannot hold a NUL character".into(),
            });
        }
        let mut w = CdrWriter::new();
        w.string(data).map_err(|reason| IoError::Write { reason })?;
        self.write_encoded(
            topic,
            Encoding::Ros2("std_msgs/msg/String"),
            stamp_ns,
            &w.finish(),
        )
    }

    /// The channels written so far: `(topic, schema name)`, by topic.
    pub fn topics(&self) -> Vec<(String, String)> {
        self.channels
            .keys()
            .map(|(t, s)| (t.clone(), s.to_string()))
            .collect()
    }

    /// Logs a `foxglove.SceneUpdate` with the given entities.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails.
    pub fn scene(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        entities: &[SceneEntity],
    ) -> Result<(), IoError> {
        let entities: Vec<Value> = entities.iter().map(|e| entity(e, stamp_ns)).collect();
        let msg = json!({"deletions": [], "entities": entities});
        self.write(topic, "foxglove.SceneUpdate", stamp_ns, &msg)
    }

    /// Logs joint positions as a `sensor_msgs/msg/JointState`-shaped JSON message.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails or `names` and `positions` differ in length.
    pub fn joint_state(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        names: &[&str],
        positions: &[f64],
    ) -> Result<(), IoError> {
        if names.len() != positions.len() {
            return Err(IoError::Write {
                reason: format!(
                    "joint state with {} names but {} positions",
                    names.len(),
                    positions.len()
                ),
            });
        }
        let msg = json!({
            "header": {
                "stamp": {"sec": stamp_ns / 1_000_000_000, "nanosec": stamp_ns % 1_000_000_000},
                "frame_id": "",
            },
            "name": names,
            "position": positions,
            "velocity": [],
            "effort": [],
        });
        self.write(topic, "sensor_msgs/msg/JointState", stamp_ns, &msg)
    }

    /// Logs a ROS 2 `sensor_msgs/msg/JointState` (CDR, `ros2msg` schema): what
    /// ROS 2 tools, Foxglove and `mcap-ros2-support` read. `velocity` and
    /// `effort` may be empty (as in ROS 2).
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails, or `position` (or a non-empty
    /// `velocity` or `effort`) has another length than `names`.
    pub fn ros2_joint_state<S: AsRef<str>>(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        names: &[S],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<(), IoError> {
        let n = names.len();
        for (what, v, may_be_empty) in [
            ("positions", position, false),
            ("velocities", velocity, true),
            ("efforts", effort, true),
        ] {
            if v.len() != n && !(may_be_empty && v.is_empty()) {
                return Err(IoError::Write {
                    reason: format!("joint state with {n} names but {} {what}", v.len()),
                });
            }
        }
        let mut w = CdrWriter::new();
        let body = (|| {
            w.header(stamp_ns, "")?;
            w.string_seq(names)?;
            w.f64_seq(position)?;
            w.f64_seq(velocity)?;
            w.f64_seq(effort)
        })();
        body.map_err(|reason| IoError::Write { reason })?;
        self.write_encoded(
            topic,
            Encoding::Ros2("sensor_msgs/msg/JointState"),
            stamp_ns,
            &w.finish(),
        )
    }

    /// Logs a ROS 2 `trajectory_msgs/msg/JointTrajectory` (CDR, `ros2msg` schema)
    /// stamped `stamp_ns`: the points' positions, velocities and accelerations
    /// (rad, rad/s, rad/s², row-major, one row of `names.len()` per point) at
    /// `time_from_start` (s, non-negative and increasing).
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails, the arrays do not have one row per
    /// time, or a time is negative, not finite or beyond a ROS 2 duration.
    #[allow(clippy::too_many_arguments)] // the message's fields, each a slice
    pub fn ros2_joint_trajectory<S: AsRef<str>>(
        &mut self,
        topic: &str,
        stamp_ns: u64,
        frame_id: &str,
        names: &[S],
        time_from_start: &[f64],
        positions: &[f64],
        velocities: &[f64],
        accelerations: &[f64],
    ) -> Result<(), IoError> {
        let (n, k) = (names.len(), time_from_start.len());
        for (what, v) in [
            ("positions", positions),
            ("velocities", velocities),
            ("accelerations", accelerations),
        ] {
            if v.len() != n * k {
                return Err(IoError::Write {
                    reason: format!(
                        "joint trajectory of {k} points of {n} joints has {} {what}",
                        v.len()
                    ),
                });
            }
        }
        let mut w = CdrWriter::new();
        let body = (|| {
            w.header(stamp_ns, frame_id)?;
            w.string_seq(names)?;
            w.seq_len(k)?;
            for (i, &t) in time_from_start.iter().enumerate() {
                for v in [positions, velocities, accelerations] {
                    w.f64_seq(&v[i * n..(i + 1) * n])?;
                }
                w.f64_seq(&[])?;
                if !(t.is_finite() && t >= 0.0) {
                    return Err(format!("time_from_start {t} s is not finite and >= 0"));
                }
                w.time((t * 1e9).round() as u64)?;
            }
            Ok(())
        })();
        body.map_err(|reason| IoError::Write { reason })?;
        self.write_encoded(
            topic,
            Encoding::Ros2("trajectory_msgs/msg/JointTrajectory"),
            stamp_ns,
            &w.finish(),
        )
    }

    /// Writes the summary and footer and returns the underlying writer.
    ///
    /// # Errors
    /// [`IoError::Write`] if writing fails.
    pub fn finish(mut self) -> Result<W, IoError> {
        self.writer.finish().map_err(write_err)?;
        Ok(self.writer.into_inner())
    }
}

/// How a channel's messages are encoded, with its schema's name.
#[derive(Clone, Copy)]
enum Encoding {
    /// JSON with a `jsonschema` schema (the Foxglove schemas).
    Json(&'static str),
    /// ROS 2 CDR with a `ros2msg` schema.
    Ros2(&'static str),
}

const ROS2_SEPARATOR: &str =
    "================================================================================\n";

const ROS2_HEADER: &str = "MSG: std_msgs/Header\n\
# Standard metadata for higher-level stamped data types.\n\
builtin_interfaces/Time stamp\n\
string frame_id\n";

const ROS2_TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

const ROS2_DURATION: &str = "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n";

/// The `ros2msg` schema text of a message: its definition and, after
/// separators, those of the types it uses (as rosbag2 writes them).
fn ros2_definition(name: &str) -> String {
    let (main, deps): (&str, &[&str]) = match name {
        "sensor_msgs/msg/JointState" => (
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
            &[ROS2_HEADER, ROS2_TIME],
        ),
        "std_msgs/msg/String" => ("string data\n", &[]),
        "trajectory_msgs/msg/JointTrajectory" => (
            "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
            &[
                ROS2_HEADER,
                ROS2_TIME,
                "MSG: trajectory_msgs/JointTrajectoryPoint\n\
                 float64[] positions\n\
                 float64[] velocities\n\
                 float64[] accelerations\n\
                 float64[] effort\n\
                 builtin_interfaces/Duration time_from_start\n",
                ROS2_DURATION,
            ],
        ),
        _ => ("", &[]),
    };
    let mut s = main.to_string();
    for d in deps {
        s.push_str(ROS2_SEPARATOR);
        s.push_str(d);
    }
    s
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn pose(p: &Isometry3<f64>) -> Value {
    let q = p.rotation.quaternion();
    let t = p.translation.vector;
    json!({
        "position": {"x": t.x, "y": t.y, "z": t.z},
        "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
    })
}

fn color(c: &Rgba) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

fn arrow(pose_: &Isometry3<f64>, length: f64, diameter: f64, c: &Rgba) -> Value {
    let head = (0.25 * length).min(4.0 * diameter.max(1e-9));
    json!({
        "pose": pose(pose_),
        "shaft_length": (length - head).max(0.0),
        "shaft_diameter": diameter,
        "head_length": head,
        "head_diameter": 2.0 * diameter,
        "color": color(c),
    })
}

fn entity(e: &SceneEntity, stamp_ns: u64) -> Value {
    let (mut arrows, mut cubes, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
    let (mut spheres, mut lines, mut texts) = (Vec::new(), Vec::new(), Vec::new());
    for p in &e.primitives {
        match p {
            Primitive::Mesh {
                pose: pz,
                vertices,
                triangles: tris,
                color: c,
            } => {
                let points: Vec<Value> = vertices
                    .iter()
                    .map(|v| json!({"x": v.x, "y": v.y, "z": v.z}))
                    .collect();
                let indices: Vec<u32> = tris.iter().flatten().copied().collect();
                triangles.push(json!({
                    "pose": pose(pz),
                    "points": points,
                    "color": color(c),
                    "colors": [],
                    "indices": indices,
                }))
            }
            Primitive::Cube {
                pose: pz,
                size,
                color: c,
            } => cubes.push(json!({
                "pose": pose(pz),
                "size": {"x": size.x, "y": size.y, "z": size.z},
                "color": color(c),
            })),
            Primitive::Arrow {
                pose: pz,
                length,
                diameter,
                color: c,
            } => arrows.push(arrow(pz, *length, *diameter, c)),
            Primitive::Sphere {
                pose: pz,
                size,
                color: c,
            } => spheres.push(json!({
                "pose": pose(pz),
                "size": {"x": size.x, "y": size.y, "z": size.z},
                "color": color(c),
            })),
            Primitive::LineStrip {
                pose: pz,
                points,
                thickness,
                color: c,
            } => {
                let pts: Vec<Value> = points
                    .iter()
                    .map(|v| json!({"x": v.x, "y": v.y, "z": v.z}))
                    .collect();
                lines.push(json!({
                    "type": 0,
                    "pose": pose(pz),
                    "thickness": thickness,
                    "scale_invariant": false,
                    "points": pts,
                    "color": color(c),
                    "colors": [],
                    "indices": [],
                }))
            }
            Primitive::Text {
                pose: pz,
                text,
                font_size,
                color: c,
            } => texts.push(json!({
                "pose": pose(pz),
                "billboard": true,
                "font_size": font_size,
                "scale_invariant": true,
                "color": color(c),
                "text": text,
            })),
            Primitive::Axes { pose: pz, length } => {
                // x as is; y and z by turning the arrow's x axis onto them.
                let turn_y = nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    std::f64::consts::FRAC_PI_2,
                );
                let turn_z = nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::y_axis(),
                    -std::f64::consts::FRAC_PI_2,
                );
                let d = 0.05 * length;
                arrows.push(arrow(pz, *length, d, &[1.0, 0.0, 0.0, 1.0]));
                arrows.push(arrow(
                    &(pz * Isometry3::from_parts(Default::default(), turn_y)),
                    *length,
                    d,
                    &[0.0, 1.0, 0.0, 1.0],
                ));
                arrows.push(arrow(
                    &(pz * Isometry3::from_parts(Default::default(), turn_z)),
                    *length,
                    d,
                    &[0.0, 0.0, 1.0, 1.0],
                ));
            }
        }
    }
    json!({
        "timestamp": stamp(stamp_ns),
        "frame_id": e.frame_id,
        "id": e.id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": e.metadata.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
        "arrows": arrows,
        "cubes": cubes,
        "spheres": spheres,
        "cylinders": [],
        "lines": lines,
        "triangles": triangles,
        "texts": texts,
        "models": [],
    })
}

/// Trimmed JSON schemas of the messages written (after foxglove's
/// `schemas/jsonschema`; Foxglove picks the panel by the schema name).
fn schema_json(name: &str) -> Value {
    let time = json!({"type": "object", "properties": {
        "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}});
    let vec3 = json!({"type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
    let quat = json!({"type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}});
    let pose = json!({"type": "object", "properties": {"position": vec3, "orientation": quat}});
    let color = json!({"type": "object", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}});
    let obj = |props: Value| json!({"title": name, "type": "object", "properties": props});
    match name {
        "foxglove.PointCloud" => obj(json!({
            "timestamp": time, "frame_id": {"type": "string"}, "pose": pose,
            "point_stride": {"type": "integer", "minimum": 0},
            "fields": {"type": "array", "items": {"type": "object", "properties": {
                "name": {"type": "string"}, "offset": {"type": "integer", "minimum": 0},
                "type": {"type": "integer", "description":
                    "0 UNKNOWN 1 UINT8 2 INT8 3 UINT16 4 INT16 5 UINT32 6 INT32 7 FLOAT32 8 FLOAT64"}}}},
            "data": {"type": "string", "contentEncoding": "base64"},
        })),
        "foxglove.FrameTransform" => obj(json!({
            "timestamp": time, "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"}, "translation": vec3, "rotation": quat,
        })),
        "foxglove.FrameTransforms" => obj(json!({
            "transforms": {"type": "array", "items": {"type": "object", "properties": {
                "timestamp": time, "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"}, "translation": vec3, "rotation": quat,
            }}},
        })),
        "foxglove.SceneUpdate" => {
            let arr = |items: Value| json!({"type": "array", "items": items});
            let prim = |extra: Value| {
                let mut p = json!({"pose": pose, "color": color});
                if let (Some(m), Some(e)) = (p.as_object_mut(), extra.as_object()) {
                    m.extend(e.clone());
                }
                json!({"type": "object", "properties": p})
            };
            obj(json!({
                "deletions": arr(json!({"type": "object", "properties": {
                    "timestamp": time, "type": {"type": "integer"}, "id": {"type": "string"}}})),
                "entities": arr(json!({"type": "object", "properties": {
                    "timestamp": time, "frame_id": {"type": "string"}, "id": {"type": "string"},
                    "lifetime": time, "frame_locked": {"type": "boolean"},
                    "metadata": arr(json!({"type": "object", "properties": {
                        "key": {"type": "string"}, "value": {"type": "string"}}})),
                    "arrows": arr(prim(json!({"shaft_length": {"type": "number"},
                        "shaft_diameter": {"type": "number"}, "head_length": {"type": "number"},
                        "head_diameter": {"type": "number"}}))),
                    "cubes": arr(prim(json!({"size": vec3}))),
                    "spheres": arr(prim(json!({"size": vec3}))),
                    "cylinders": arr(json!({"type": "object"})),
                    "lines": arr(prim(json!({"type": {"type": "integer",
                            "description": "0 LINE_STRIP 1 LINE_LOOP 2 LINE_LIST"},
                        "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
                        "points": arr(vec3.clone()), "colors": arr(color.clone()),
                        "indices": arr(json!({"type": "integer", "minimum": 0}))}))),
                    "triangles": arr(prim(json!({"points": arr(vec3.clone()),
                        "colors": arr(color.clone()),
                        "indices": arr(json!({"type": "integer", "minimum": 0}))}))),
                    "texts": arr(prim(json!({"billboard": {"type": "boolean"},
                        "font_size": {"type": "number"}, "scale_invariant": {"type": "boolean"},
                        "text": {"type": "string"}}))),
                    "models": arr(json!({"type": "object"})),
                }})),
            }))
        }
        _ => obj(json!({
            "header": {"type": "object", "properties": {
                "stamp": {"type": "object", "properties": {
                    "sec": {"type": "integer"}, "nanosec": {"type": "integer"}}},
                "frame_id": {"type": "string"}}},
            "name": {"type": "array", "items": {"type": "string"}},
            "position": {"type": "array", "items": {"type": "number"}},
            "velocity": {"type": "array", "items": {"type": "number"}},
            "effort": {"type": "array", "items": {"type": "number"}},
        })),
    }
}
