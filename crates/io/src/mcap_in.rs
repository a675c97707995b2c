//! Point clouds from MCAP recordings: ROS 2 `sensor_msgs/msg/PointCloud2`
//! (`cdr`) and `foxglove.PointCloud` (`protobuf` or `json`).

use std::collections::HashMap;

use base64::Engine as _;
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};

use super::cdr::decode_pointcloud2;
use super::error::check_count;
use super::num::{PackedXyz, Scalar};
use super::protobuf::{fields, Wire};
use super::{CloudFormat, IoError, PointCloud, ReadOptions};

const F: CloudFormat = CloudFormat::Mcap;

fn bad(reason: impl Into<String>) -> IoError {
    IoError::malformed(F, reason)
}

/// A topic of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The topic name, e.g. `/camera/points`.
    pub topic: String,
    /// Its schema name, e.g. `sensor_msgs/msg/PointCloud2` (empty without schema).
    pub schema_name: String,
    /// Its message encoding, e.g. `cdr`, `protobuf`, `json`.
    pub message_encoding: String,
    /// How many messages the file has on it.
    pub message_count: usize,
}

/// The supported cloud message kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Ros2,
    FoxgloveProtobuf,
    FoxgloveJson,
}

fn kind(schema_name: &str, message_encoding: &str) -> Option<Kind> {
    match (schema_name, message_encoding) {
        ("sensor_msgs/msg/PointCloud2" | "sensor_msgs/PointCloud2", "cdr") => Some(Kind::Ros2),
        ("foxglove.PointCloud", "protobuf") => Some(Kind::FoxgloveProtobuf),
        ("foxglove.PointCloud", "json") => Some(Kind::FoxgloveJson),
        _ => None,
    }
}

struct Scan {
    topics: Vec<TopicInfo>,
    /// The chosen topic's requested message: topic index, log time, data.
    chosen: Option<(usize, u64, Vec<u8>)>,
    /// The first topic with a supported cloud schema.
    first_cloud: Option<usize>,
}

fn le_u64(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

/// Walks the file's top-level records and the records inside every uncompressed
/// chunk, checking that each inner record fits in what is left of its chunk.
///
/// mcap 0.26's `LinearReader` subtracts an inner record's length from the
/// chunk's remaining bytes unchecked (`sans_io/linear_reader.rs:745`): a record
/// longer than its uncompressed chunk panics with overflow checks (debug and
/// test builds, fuzzing) and wraps in release builds. This finds that case
/// first and reports it. Anything else that is wrong with the file (truncation,
/// bad lengths at the top level, bad chunk headers) ends the walk silently: the
/// mcap reader reports those itself.
///
/// Every compressed chunk's declared decompressed size is checked against
/// `limit` here too: mcap inflates what it has read before it compares that
/// size with its own limit.
fn check_uncompressed_chunks(bytes: &[u8], limit: usize) -> Result<(), IoError> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    const HEAD: usize = 9; // opcode + u64 length
    if !bytes.starts_with(MAGIC) {
        return Ok(());
    }
    let mut p = MAGIC.len();
    while let (Some(&opcode), Some(len)) = (bytes.get(p), le_u64(bytes, p + 1)) {
        let body = p + HEAD;
        let Some(end) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)) else {
            return Ok(());
        };
        if opcode == op::FOOTER {
            return Ok(());
        }
        // (mcap streams a chunk's records before the whole chunk is read, so a
        // chunk cut short by the end of the file is walked as far as it goes)
        if opcode == op::CHUNK {
            // start, end time, uncompressed size (u64 ×3), crc (u32), compression
            // (u32 length + bytes), records (u64 length + bytes)
            let Some(clen) = le_u32(bytes, body + 28) else {
                return Ok(());
            };
            // (an uncompressed chunk's records are in the file: its size field is not inflated)
            if let Some(n) = le_u64(bytes, body + 16).filter(|&n| clen > 0 && n > limit as u64) {
                return Err(IoError::TooManyBytes {
                    format: F,
                    what: "chunk (compressed or decompressed)",
                    claimed: u128::from(n),
                    max: limit as u64,
                });
            }
            let rec_len_at = body + 32 + clen as usize;
            let Some(records_len) = le_u64(bytes, rec_len_at) else {
                return Ok(());
            };
            let start = rec_len_at + 8;
            if start > end || records_len > (end - start) as u64 {
                return Ok(()); // a bad chunk header: mcap says so
            }
            if clen == 0 {
                let mut q = start;
                let mut left = records_len;
                while left > 0 {
                    let inner = || format!("uncompressed chunk at byte {p}, record at byte {q}");
                    if left < HEAD as u64 {
                        return Err(bad(format!(
                            "{}: {left} bytes left in the chunk, too few for a record header",
                            inner()
                        )));
                    }
                    let Some(n) = le_u64(bytes, q + 1) else {
                        return Ok(()); // the file ends here: mcap says so
                    };
                    if n > left - HEAD as u64 {
                        return Err(bad(format!(
                            "{}: record with opcode {} of {n} bytes is longer than the {} bytes left in the chunk",
                            inner(),
                            bytes[q],
                            left - HEAD as u64
                        )));
                    }
                    // HEAD + n <= left <= records_len, which fits in a usize
                    q += HEAD + n as usize;
                    left -= HEAD as u64 + n;
                }
            }
        }
        if end >= bytes.len() {
            return Ok(());
        }
        p = end;
    }
    Ok(())
}

/// Largest MCAP record or chunk, compressed or decompressed, read (bytes):
/// each is held in memory whole, and a chunk's declared decompressed size is
/// checked before it is inflated. Writers make chunks of about 1 MiB; below
/// this cap a smaller one follows from the file's size (1024 × it, at least
/// 64 MiB) and from `ReadOptions::max_points`.
pub const MAX_RECORD_BYTES: u64 = 512 << 20;

/// Reads every record of the file (so a damaged file is reported whatever is
/// asked), counting messages per topic and keeping message `index` of the
/// topic `want` (or of the first cloud topic when `want` is `None`).
fn scan(
    bytes: &[u8],
    want: Option<&str>,
    index: usize,
    max_points: usize,
) -> Result<Scan, IoError> {
    if bytes.is_empty() {
        return Err(bad("empty input"));
    }
    // Records may be larger than the file (compressed chunks) but not wildly:
    // bound what a corrupt length can make the reader allocate.
    let limit = bytes
        .len()
        .saturating_mul(1024)
        .max(64 << 20)
        .min(max_points.saturating_mul(1024).max(1 << 20))
        .min(MAX_RECORD_BYTES as usize);
    check_uncompressed_chunks(bytes, limit)?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(limit)
            .with_validate_chunk_crcs(true),
    );
    let mut rest = bytes;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channels: HashMap<u16, usize> = HashMap::new();
    // Topic → its index in `scan.topics`: a search of the list per channel made
    // 65,535 channels take over a minute.
    let mut topic_index: HashMap<String, usize> = HashMap::new();
    let mut scan = Scan {
        topics: Vec::new(),
        chosen: None,
        first_cloud: None,
    };
    let mcap_err = |e: mcap::McapError| match e {
        mcap::McapError::ChunkTooLarge(n) => IoError::TooManyBytes {
            format: CloudFormat::Mcap,
            what: "chunk (compressed or decompressed)",
            claimed: u128::from(n),
            max: limit as u64,
        },
        mcap::McapError::RecordTooLarge { len, .. } => IoError::TooManyBytes {
            format: CloudFormat::Mcap,
            what: "record",
            claimed: u128::from(len),
            max: limit as u64,
        },
        e => bad(e.to_string()),
    };
    while let Some(event) = reader.next_event() {
        match event.map_err(mcap_err)? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                // Only these records matter here; parsing no others also keeps
                // mcap 0.26's `parse_record` from panicking on a short attachment.
                if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
                    continue;
                }
                match mcap::parse_record(opcode, data).map_err(mcap_err)? {
                    Record::Schema { header, .. } => {
                        schemas.entry(header.id).or_insert(header.name);
                    }
                    Record::Channel(ch) => {
                        if channels.contains_key(&ch.id) {
                            continue;
                        }
                        let schema_name = if ch.schema_id == 0 {
                            String::new()
                        } else {
                            schemas.get(&ch.schema_id).cloned().ok_or_else(|| {
                                bad(format!(
                                    "channel {} ({}) names schema {} before it is defined",
                                    ch.id, ch.topic, ch.schema_id
                                ))
                            })?
                        };
                        let idx = match topic_index.get(&ch.topic) {
                            Some(&i) => i,
                            None => {
                                topic_index.insert(ch.topic.clone(), scan.topics.len());
                                if scan.first_cloud.is_none()
                                    && kind(&schema_name, &ch.message_encoding).is_some()
                                {
                                    scan.first_cloud = Some(scan.topics.len());
                                }
                                scan.topics.push(TopicInfo {
                                    topic: ch.topic.clone(),
                                    schema_name,
                                    message_encoding: ch.message_encoding.clone(),
                                    message_count: 0,
                                });
                                scan.topics.len() - 1
                            }
                        };
                        channels.insert(ch.id, idx);
                    }
                    Record::Message { header, data } => {
                        let idx = *channels.get(&header.channel_id).ok_or_else(|| {
                            bad(format!(
                                "message on channel {} that was never defined",
                                header.channel_id
                            ))
                        })?;
                        let t = &mut scan.topics[idx];
                        let target = match want {
                            Some(w) => t.topic == w,
                            None => scan.first_cloud == Some(idx),
                        };
                        if target && t.message_count == index {
                            scan.chosen = Some((idx, header.log_time, data.into_owned()));
                        }
                        t.message_count += 1;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(scan)
}

/// Lists every topic of an MCAP file with its schema, encoding and message
/// count, in order of first appearance.
///
/// # Errors
/// [`IoError::Malformed`] if the file is not a complete, valid MCAP.
pub fn list_topics(mcap_bytes: &[u8]) -> Result<Vec<TopicInfo>, IoError> {
    Ok(scan(mcap_bytes, None, usize::MAX, usize::MAX)?.topics)
}

/// Lists the topics of an MCAP file that [`read_cloud_bytes`](super::read_cloud_bytes)
/// can read: `sensor_msgs/msg/PointCloud2` in `cdr`, `foxglove.PointCloud` in
/// `protobuf` or `json`.
///
/// # Errors
/// [`IoError::Malformed`] if the file is not a complete, valid MCAP.
pub fn list_cloud_topics(mcap_bytes: &[u8]) -> Result<Vec<TopicInfo>, IoError> {
    Ok(list_topics(mcap_bytes)?
        .into_iter()
        .filter(|t| kind(&t.schema_name, &t.message_encoding).is_some())
        .collect())
}

pub(crate) fn read(bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud, IoError> {
    let scan = scan(
        bytes,
        opts.topic.as_deref(),
        opts.message_index,
        opts.max_points,
    )?;
    let names = || scan.topics.iter().map(|t| t.topic.clone()).collect();
    let idx = match &opts.topic {
        Some(w) => scan
            .topics
            .iter()
            .position(|t| &t.topic == w)
            .ok_or_else(|| IoError::TopicNotFound {
                topic: w.clone(),
                available: names(),
            })?,
        None => scan
            .first_cloud
            .ok_or_else(|| IoError::NoCloudTopic { available: names() })?,
    };
    let t = &scan.topics[idx];
    let k =
        kind(&t.schema_name, &t.message_encoding).ok_or_else(|| IoError::UnsupportedSchema {
            topic: t.topic.clone(),
            schema_name: t.schema_name.clone(),
            message_encoding: t.message_encoding.clone(),
        })?;
    let (_, log_time, data) = scan.chosen.as_ref().filter(|c| c.0 == idx).ok_or_else(|| {
        IoError::MessageIndexOutOfRange {
            topic: t.topic.clone(),
            index: opts.message_index,
            count: t.message_count,
        }
    })?;
    let mut cloud = match k {
        Kind::Ros2 => ros2_cloud(data, opts)?,
        Kind::FoxgloveProtobuf => foxglove_cloud(foxglove_from_protobuf(data)?, opts)?,
        Kind::FoxgloveJson => foxglove_cloud(foxglove_from_json(data)?, opts)?,
    };
    cloud.stamp_ns = cloud.stamp_ns.or(Some(*log_time));
    cloud.source = format!("mcap {} {} #{}", t.topic, t.schema_name, opts.message_index);
    Ok(cloud)
}

/// Nanoseconds from seconds and nanoseconds, `None` before the epoch or on overflow.
fn stamp(sec: i64, nsec: i64) -> Option<u64> {
    let ns = i128::from(sec) * 1_000_000_000 + i128::from(nsec);
    u64::try_from(ns).ok()
}

fn ros2_cloud(msg: &[u8], opts: &ReadOptions) -> Result<PointCloud, IoError> {
    let m = decode_pointcloud2(msg).map_err(bad)?;
    let n = check_count(
        F,
        u128::from(m.width) * u128::from(m.height),
        opts.max_points,
    )?;
    let coord = |axis: &str| -> Result<(usize, Scalar), IoError> {
        let f = m
            .fields
            .iter()
            .find(|f| f.name == axis)
            .ok_or_else(|| IoError::missing(F, axis))?;
        let s = Scalar::from_ros(u64::from(f.datatype))
            .filter(|s| s.is_float())
            .ok_or_else(|| {
                IoError::unsupported(
                    F,
                    format!(
                        "PointCloud2 field {axis} of datatype {} (only FLOAT32 7 and FLOAT64 8)",
                        f.datatype
                    ),
                )
            })?;
        Ok((f.offset as usize, s))
    };
    let (x, y, z) = (coord("x")?, coord("y")?, coord("z")?);
    let lay = PackedXyz {
        offsets: [x.0, y.0, z.0],
        types: [x.1, y.1, z.1],
        big_endian: m.is_bigendian,
    };
    let step = m.point_step as usize;
    let row = m.row_step as usize;
    let (w, h) = (m.width as usize, m.height as usize);
    if n > 0 {
        if lay.extent() > step {
            return Err(bad(format!(
                "PointCloud2 fields reach byte {} beyond point_step {step}",
                lay.extent()
            )));
        }
        let row_len = w
            .checked_mul(step)
            .ok_or_else(|| bad("PointCloud2 row size overflows"))?;
        if row < row_len {
            return Err(bad(format!(
                "PointCloud2 row_step {row} < width {w} x point_step {step}"
            )));
        }
        let need = (h - 1)
            .checked_mul(row)
            .and_then(|v| v.checked_add(row_len))
            .ok_or_else(|| bad("PointCloud2 data size overflows"))?;
        if m.data.len() < need {
            return Err(bad(format!(
                "PointCloud2 data has {} bytes, {h} rows of {w} points need {need}",
                m.data.len()
            )));
        }
    }
    let mut points = Vec::with_capacity(n);
    for r in 0..h {
        for c in 0..w {
            let rec = &m.data[r * row + c * step..];
            let p = lay
                .read(rec)
                .ok_or_else(|| bad("PointCloud2 data too short"))?;
            points.push(Point3::new(p[0], p[1], p[2]));
        }
    }
    Ok(PointCloud {
        points,
        width: m.width,
        height: m.height,
        frame_id: (!m.frame_id.is_empty()).then(|| m.frame_id.clone()),
        stamp_ns: stamp(i64::from(m.sec), i64::from(m.nanosec)),
        source: String::new(),
        viewpoint: None,
    })
}

/// The parts of a `foxglove.PointCloud` the reader uses.
struct Foxglove {
    stamp_ns: Option<u64>,
    frame_id: String,
    /// position x y z, orientation x y z w
    pose: Option<([f64; 3], Option<[f64; 4]>)>,
    point_stride: u64,
    /// name, offset, numeric type code
    fields: Vec<(String, u64, Option<Scalar>)>,
    data: Vec<u8>,
}

fn foxglove_from_protobuf(msg: &[u8]) -> Result<Foxglove, IoError> {
    fn pb(r: Result<(u32, Wire<'_>), String>) -> Result<(u32, Wire<'_>), IoError> {
        r.map_err(|e| bad(format!("foxglove.PointCloud: {e}")))
    }
    let wrong = |what: &str| {
        bad(format!(
            "foxglove.PointCloud: {what} has the wrong wire type"
        ))
    };
    let mut out = Foxglove {
        stamp_ns: None,
        frame_id: String::new(),
        pose: None,
        point_stride: 0,
        fields: Vec::new(),
        data: Vec::new(),
    };
    for f in fields(msg) {
        let (num, w) = pb(f)?;
        match num {
            1 => {
                let b = w.as_bytes().ok_or_else(|| wrong("timestamp"))?;
                let (mut s, mut ns) = (0i64, 0i64);
                for g in fields(b) {
                    match pb(g)? {
                        (1, v) => s = v.as_u64().ok_or_else(|| wrong("timestamp.seconds"))? as i64,
                        (2, v) => {
                            ns = v.as_u64().ok_or_else(|| wrong("timestamp.nanos"))? as i32 as i64
                        }
                        _ => {}
                    }
                }
                out.stamp_ns = stamp(s, ns);
            }
            2 => {
                let b = w.as_bytes().ok_or_else(|| wrong("frame_id"))?;
                out.frame_id = String::from_utf8(b.to_vec())
                    .map_err(|_| bad("foxglove.PointCloud: frame_id is not UTF-8"))?;
            }
            3 => {
                let b = w.as_bytes().ok_or_else(|| wrong("pose"))?;
                let mut pos = [0.0; 3];
                let mut q: Option<[f64; 4]> = None;
                for g in fields(b) {
                    match pb(g)? {
                        (1, v) => {
                            let b = v.as_bytes().ok_or_else(|| wrong("pose.position"))?;
                            for h in fields(b) {
                                if let (k @ 1..=3, v) = pb(h)? {
                                    pos[k as usize - 1] =
                                        v.as_f64().ok_or_else(|| wrong("pose.position"))?;
                                }
                            }
                        }
                        (2, v) => {
                            let b = v.as_bytes().ok_or_else(|| wrong("pose.orientation"))?;
                            let mut o = [0.0; 4];
                            for h in fields(b) {
                                if let (k @ 1..=4, v) = pb(h)? {
                                    o[k as usize - 1] =
                                        v.as_f64().ok_or_else(|| wrong("pose.orientation"))?;
                                }
                            }
                            q = Some(o);
                        }
                        _ => {}
                    }
                }
                out.pose = Some((pos, q));
            }
            4 => out.point_stride = w.as_u64().ok_or_else(|| wrong("point_stride"))?,
            5 => {
                let b = w.as_bytes().ok_or_else(|| wrong("fields"))?;
                let (mut name, mut offset, mut ty) = (String::new(), 0u64, 0u64);
                for g in fields(b) {
                    match pb(g)? {
                        (1, v) => {
                            let b = v.as_bytes().ok_or_else(|| wrong("fields.name"))?;
                            name = String::from_utf8_lossy(b).into_owned();
                        }
                        (2, v) => offset = v.as_u64().ok_or_else(|| wrong("fields.offset"))?,
                        (3, v) => ty = v.as_u64().ok_or_else(|| wrong("fields.type"))?,
                        _ => {}
                    }
                }
                out.fields.push((name, offset, Scalar::from_foxglove(ty)));
            }
            6 => out.data = w.as_bytes().ok_or_else(|| wrong("data"))?.to_vec(),
            _ => {}
        }
    }
    Ok(out)
}

fn foxglove_from_json(msg: &[u8]) -> Result<Foxglove, IoError> {
    use serde_json::Value;
    let v: Value =
        serde_json::from_slice(msg).map_err(|e| bad(format!("foxglove.PointCloud JSON: {e}")))?;
    let bad_json = |what: &str| bad(format!("foxglove.PointCloud JSON: bad or missing {what}"));
    let num = |v: Option<&Value>, what: &str| -> Result<f64, IoError> {
        match v {
            None | Some(Value::Null) => Ok(0.0),
            Some(v) => v.as_f64().ok_or_else(|| bad_json(what)),
        }
    };
    let stamp_ns = match v.get("timestamp") {
        Some(ts) => {
            let s = ts.get("sec").and_then(Value::as_i64).unwrap_or(0);
            let ns = ts.get("nsec").and_then(Value::as_i64).unwrap_or(0);
            stamp(s, ns)
        }
        None => None,
    };
    let frame_id = match v.get("frame_id") {
        None => String::new(),
        Some(f) => f.as_str().ok_or_else(|| bad_json("frame_id"))?.to_owned(),
    };
    let pose = match v.get("pose") {
        None | Some(Value::Null) => None,
        Some(p) => {
            let pos = p.get("position");
            let position = [
                num(pos.and_then(|q| q.get("x")), "pose.position.x")?,
                num(pos.and_then(|q| q.get("y")), "pose.position.y")?,
                num(pos.and_then(|q| q.get("z")), "pose.position.z")?,
            ];
            let orientation = match p.get("orientation") {
                None | Some(Value::Null) => None,
                Some(o) => Some([
                    num(o.get("x"), "pose.orientation.x")?,
                    num(o.get("y"), "pose.orientation.y")?,
                    num(o.get("z"), "pose.orientation.z")?,
                    num(o.get("w"), "pose.orientation.w")?,
                ]),
            };
            Some((position, orientation))
        }
    };
    let point_stride = v
        .get("point_stride")
        .and_then(Value::as_u64)
        .ok_or_else(|| bad_json("point_stride"))?;
    let mut fields = Vec::new();
    for f in v
        .get("fields")
        .and_then(Value::as_array)
        .ok_or_else(|| bad_json("fields"))?
    {
        let name = f
            .get("name")
            .and_then(Value::as_str)
            .ok_or_else(|| bad_json("fields[].name"))?;
        let offset = f
            .get("offset")
            .and_then(Value::as_u64)
            .ok_or_else(|| bad_json("fields[].offset"))?;
        let ty = match f.get("type") {
            Some(Value::Number(n)) => n.as_u64().and_then(Scalar::from_foxglove),
            Some(Value::String(s)) => Scalar::from_foxglove_name(s),
            _ => return Err(bad_json("fields[].type")),
        };
        fields.push((name.to_owned(), offset, ty));
    }
    let data = v
        .get("data")
        .and_then(Value::as_str)
        .ok_or_else(|| bad_json("data"))?;
    let data = base64::engine::general_purpose::STANDARD
        .decode(data)
        .map_err(|e| bad(format!("foxglove.PointCloud JSON: data is not base64: {e}")))?;
    Ok(Foxglove {
        stamp_ns,
        frame_id,
        pose,
        point_stride,
        fields,
        data,
    })
}

/// The pose as an isometry; a missing or zero quaternion is the identity.
fn pose_isometry(pose: &([f64; 3], Option<[f64; 4]>)) -> Result<Isometry3<f64>, IoError> {
    let (p, q) = pose;
    let [x, y, z, w] = q.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    if !p.iter().chain(&[x, y, z, w]).all(|c| c.is_finite()) {
        return Err(bad("foxglove.PointCloud pose is not finite"));
    }
    let q = Quaternion::new(w, x, y, z);
    let rot = if q.norm() < 1e-12 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_quaternion(q)
    };
    Ok(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        rot,
    ))
}

fn foxglove_cloud(m: Foxglove, opts: &ReadOptions) -> Result<PointCloud, IoError> {
    let stride = usize::try_from(m.point_stride).map_err(|_| bad("point_stride too large"))?;
    let n = if m.data.is_empty() {
        0
    } else if stride == 0 {
        return Err(bad("foxglove.PointCloud has data but point_stride 0"));
    } else if m.data.len() % stride != 0 {
        return Err(bad(format!(
            "foxglove.PointCloud data of {} bytes is not a multiple of point_stride {stride}",
            m.data.len()
        )));
    } else {
        m.data.len() / stride
    };
    let n = check_count(F, n as u128, opts.max_points)?;
    let coord = |axis: &str| -> Result<(usize, Scalar), IoError> {
        let (_, off, ty) = m
            .fields
            .iter()
            .find(|f| f.0 == axis)
            .ok_or_else(|| IoError::missing(F, axis))?;
        let s = ty.filter(|s| s.is_float()).ok_or_else(|| {
            IoError::unsupported(
                F,
                format!("foxglove.PointCloud field {axis} is not FLOAT32 or FLOAT64"),
            )
        })?;
        let off = usize::try_from(*off).map_err(|_| bad("field offset too large"))?;
        Ok((off, s))
    };
    let (x, y, z) = (coord("x")?, coord("y")?, coord("z")?);
    let lay = PackedXyz {
        offsets: [x.0, y.0, z.0],
        types: [x.1, y.1, z.1],
        big_endian: false,
    };
    if n > 0 && lay.extent() > stride {
        return Err(bad(format!(
            "foxglove.PointCloud fields reach byte {} beyond point_stride {stride}",
            lay.extent()
        )));
    }
    let iso = match &m.pose {
        Some(p) => Some(pose_isometry(p)?).filter(|i| *i != Isometry3::identity()),
        None => None,
    };
    let mut points = Vec::with_capacity(n);
    for rec in m.data.chunks_exact(stride.max(1)).take(n) {
        let p = lay.read(rec).ok_or_else(|| bad("point record too short"))?;
        let p = Point3::new(p[0], p[1], p[2]);
        points.push(match &iso {
            Some(i) => i * p,
            None => p,
        });
    }
    let width = u32::try_from(n).map_err(|_| bad("more than 2^32 points"))?;
    Ok(PointCloud {
        points,
        width,
        height: 1,
        frame_id: (!m.frame_id.is_empty()).then_some(m.frame_id),
        stamp_ns: m.stamp_ns,
        source: String::new(),
        viewpoint: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cdr::{encode_pointcloud2, PointCloud2, PointField};

    fn field(name: &str, offset: u32, datatype: u8) -> PointField {
        PointField {
            name: name.into(),
            offset,
            datatype,
            count: 1,
        }
    }

    fn cloud2(
        fields: Vec<PointField>,
        w: u32,
        h: u32,
        step: u32,
        row: u32,
        data: &[u8],
    ) -> Vec<u8> {
        encode_pointcloud2(&PointCloud2 {
            sec: 3,
            nanosec: 4,
            frame_id: String::new(),
            height: h,
            width: w,
            fields,
            is_bigendian: false,
            point_step: step,
            row_step: row,
            data,
        })
    }

    fn xyz() -> Vec<PointField> {
        vec![field("x", 0, 7), field("y", 4, 7), field("z", 8, 7)]
    }

    #[test]
    fn pointcloud2_checks() {
        let o = ReadOptions::default();
        let data: Vec<u8> = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let ok = ros2_cloud(&cloud2(xyz(), 2, 1, 12, 24, &data), &o).unwrap();
        assert_eq!(ok.points[1], Point3::new(4.0, 5.0, 6.0));
        assert_eq!(ok.frame_id, None);
        assert_eq!(ok.stamp_ns, Some(3_000_000_004));
        let e = ros2_cloud(&cloud2(xyz(), 2, 1, 12, 24, &data[..23]), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let e = ros2_cloud(&cloud2(xyz(), 2, 1, 12, 20, &data), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let e = ros2_cloud(&cloud2(xyz(), 2, 1, 8, 24, &data), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let mut f = xyz();
        f[0].datatype = 3;
        let e = ros2_cloud(&cloud2(f, 2, 1, 12, 24, &data), &o);
        assert!(matches!(e, Err(IoError::Unsupported { .. })), "{e:?}");
        let e = ros2_cloud(&cloud2(xyz()[..2].to_vec(), 2, 1, 12, 24, &data), &o);
        assert!(
            matches!(e, Err(IoError::MissingField { ref field, .. }) if field == "z"),
            "{e:?}"
        );
        let e = ros2_cloud(&cloud2(xyz(), u32::MAX, u32::MAX, 12, 24, &data), &o);
        assert!(matches!(e, Err(IoError::TooLarge { .. })), "{e:?}");
        // an empty cloud is fine
        let e = ros2_cloud(&cloud2(xyz(), 0, 0, 12, 0, &[]), &o).unwrap();
        assert!(e.is_empty());
    }

    /// A whole MCAP file (uncompressed chunks) whose PointCloud2 message claims
    /// 10⁶ × 10⁶ = 10¹² points over 12 bytes of data: refused from the header,
    /// with the numbers, before anything is allocated for the points.
    #[test]
    fn mcap_claiming_a_trillion_points_is_refused_before_allocating() {
        let msg = cloud2(xyz(), 1_000_000, 1_000_000, 12, 12_000_000, &[0u8; 12]);
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(&mut out)
            .unwrap();
        let schema = w
            .add_schema("sensor_msgs/msg/PointCloud2", "ros2msg", b"")
            .unwrap();
        let ch = w
            .add_channel(schema, "/points", "cdr", &std::collections::BTreeMap::new())
            .unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        };
        w.write_to_known_channel(&header, &msg).unwrap();
        w.finish().unwrap();
        drop(w);
        let bytes = out.into_inner();
        let e = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(
                e,
                IoError::TooLarge {
                    claimed: 1_000_000_000_000,
                    max: 50_000_000,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "MCAP data claims 1000000000000 points, more than the limit of 50000000"
        );
    }

    fn fox(stride: u64, data: Vec<u8>) -> Foxglove {
        Foxglove {
            stamp_ns: None,
            frame_id: "f".into(),
            pose: Some(([0.0; 3], Some([0.0; 4]))),
            point_stride: stride,
            fields: ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(i, n)| (n.to_string(), 4 * i as u64, Some(Scalar::F32)))
                .collect(),
            data,
        }
    }

    #[test]
    fn foxglove_checks() {
        let o = ReadOptions::default();
        let data: Vec<u8> = [1.0f32, 2.0, 3.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        // A zero quaternion is taken as the identity.
        let c = foxglove_cloud(fox(12, data.clone()), &o).unwrap();
        assert_eq!(c.points, [Point3::new(1.0, 2.0, 3.0)]);
        let e = foxglove_cloud(fox(0, data.clone()), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let e = foxglove_cloud(fox(5, data.clone()), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let e = foxglove_cloud(fox(4, data.clone()), &o);
        assert!(matches!(e, Err(IoError::Malformed { .. })), "{e:?}");
        let mut m = fox(12, data.clone());
        m.fields[1].2 = Some(Scalar::U8);
        let e = foxglove_cloud(m, &o);
        assert!(matches!(e, Err(IoError::Unsupported { .. })), "{e:?}");
        let mut m = fox(12, data);
        m.pose = Some(([f64::NAN, 0.0, 0.0], None));
        assert!(foxglove_cloud(m, &o).is_err());
    }

    #[test]
    fn foxglove_json_variants() {
        let json = br#"{"frame_id": "c", "point_stride": 12,
            "fields": [{"name": "x", "offset": 0, "type": "FLOAT32"},
                       {"name": "y", "offset": 4, "type": 7},
                       {"name": "z", "offset": 8, "type": 7}],
            "data": "AACAPwAAAEAAAEBA"}"#;
        let m = foxglove_from_json(json).unwrap();
        let c = foxglove_cloud(m, &ReadOptions::default()).unwrap();
        assert_eq!(c.points, [Point3::new(1.0, 2.0, 3.0)]);
        assert_eq!(c.stamp_ns, None);
        let bad64 = br#"{"point_stride": 12, "fields": [], "data": "@@@"}"#;
        assert!(matches!(
            foxglove_from_json(bad64),
            Err(IoError::Malformed { .. })
        ));
        assert!(foxglove_from_json(b"{").is_err());
        assert!(foxglove_from_json(br#"{"fields": [], "data": ""}"#).is_err());
    }

    #[test]
    fn protobuf_wrong_wire_types_are_errors() {
        // frame_id (field 2) as a varint
        assert!(foxglove_from_protobuf(&[0x10, 0x01]).is_err());
        // data (field 6) with a length past the end
        assert!(foxglove_from_protobuf(&[0x32, 0x05, 1, 2]).is_err());
        // unknown fields skipped, empty message: no points
        let m = foxglove_from_protobuf(&[0x78, 0x01]).unwrap();
        assert!(m.data.is_empty());
    }
}
