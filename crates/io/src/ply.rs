//! Stanford PLY: `ascii`, `binary_little_endian`, `binary_big_endian`.

use std::path::Path;

use nalgebra::Point3;

use super::error::check_count;
use super::num::Scalar;
use super::{write_file, CloudFormat, IoError, PointCloud, ReadOptions};

const F: CloudFormat = CloudFormat::Ply;

/// How [`write_ply_with`] stores the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// Text, one vertex a line.
    Ascii,
    /// Little-endian binary.
    #[default]
    BinaryLittleEndian,
    /// Big-endian binary.
    BinaryBigEndian,
}

#[derive(Debug)]
enum Prop {
    Scalar(String, Scalar),
    List(Scalar, Scalar),
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Prop>,
}

fn bad(reason: impl Into<String>) -> IoError {
    IoError::malformed(F, reason)
}

fn scalar(name: &str) -> Result<Scalar, IoError> {
    Ok(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return Err(bad(format!("unknown property type {name:?}"))),
    })
}

/// Parses the header: encoding, elements, offset of the body.
fn parse_header(bytes: &[u8]) -> Result<(PlyEncoding, Vec<Element>, usize), IoError> {
    if !(bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n")) {
        return Err(bad("does not start with the line \"ply\""));
    }
    let mut pos = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(bad("header ends before end_header"));
        }
        if pos > 1 << 20 {
            return Err(bad("no end_header in the first MiB"));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|e| pos + e + 1)
            .ok_or_else(|| bad("header ends before end_header"))?;
        let line = String::from_utf8_lossy(&bytes[pos..end]);
        pos = end;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] | [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => PlyEncoding::Ascii,
                    "binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    "binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    _ => return Err(bad(format!("unknown format {f:?}"))),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| bad(format!("element {name} count {count:?} is not a number")))?,
                props: Vec::new(),
            }),
            ["property", "list", ct, it, _name] => elements
                .last_mut()
                .ok_or_else(|| bad("property before any element"))?
                .props
                .push(Prop::List(scalar(ct)?, scalar(it)?)),
            ["property", t, name] => elements
                .last_mut()
                .ok_or_else(|| bad("property before any element"))?
                .props
                .push(Prop::Scalar(name.to_string(), scalar(t)?)),
            ["end_header"] => break,
            _ => return Err(bad(format!("bad header line {:?}", line.trim_end()))),
        }
    }
    let encoding = encoding.ok_or_else(|| bad("no format line"))?;
    Ok((encoding, elements, pos))
}

/// A cursor over the body, ascii (tokens) or binary.
enum Body<'a> {
    Ascii(std::str::SplitAsciiWhitespace<'a>),
    Binary {
        data: &'a [u8],
        pos: usize,
        be: bool,
    },
}

impl Body<'_> {
    fn value(&mut self, s: Scalar) -> Result<f64, IoError> {
        match self {
            Body::Ascii(it) => {
                let t = it.next().ok_or_else(|| bad("truncated ascii body"))?;
                s.parse_text(t)
                    .ok_or_else(|| bad(format!("{t:?} is not a number")))
            }
            Body::Binary { data, pos, be } => {
                let v = data
                    .get(*pos..)
                    .and_then(|b| s.read(b, *be))
                    .ok_or_else(|| bad("truncated binary body"))?;
                *pos += s.size();
                Ok(v)
            }
        }
    }

    /// Skips `n` values of type `s`.
    fn skip(&mut self, s: Scalar, n: usize) -> Result<(), IoError> {
        match self {
            Body::Binary { data, pos, .. } => {
                let len = n
                    .checked_mul(s.size())
                    .and_then(|l| l.checked_add(*pos))
                    .filter(|&e| e <= data.len())
                    .ok_or_else(|| bad("truncated binary body"))?;
                *pos = len;
                Ok(())
            }
            Body::Ascii(_) => {
                for _ in 0..n {
                    self.value(s)?;
                }
                Ok(())
            }
        }
    }

    /// Skips all records of an element.
    fn skip_element(&mut self, e: &Element) -> Result<(), IoError> {
        if e.props.is_empty() {
            return Ok(());
        }
        // Every record consumes input, so a lying count ends in a truncation error.
        for _ in 0..e.count {
            for p in &e.props {
                match p {
                    Prop::Scalar(_, s) => self.skip(*s, 1)?,
                    Prop::List(ct, it) => {
                        let k = self.list_len(*ct)?;
                        self.skip(*it, k)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn list_len(&mut self, s: Scalar) -> Result<usize, IoError> {
        let v = self.value(s)?;
        if !(v >= 0.0 && v.fract() == 0.0 && v < 1e12) {
            return Err(bad(format!("list length {v} is not a count")));
        }
        Ok(v as usize)
    }
}

pub(crate) fn read(bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud, IoError> {
    if bytes.is_empty() {
        return Err(bad("empty input"));
    }
    let (encoding, elements, start) = parse_header(bytes)?;
    let vi = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| bad("no vertex element"))?;
    let vertex = &elements[vi];
    let n = check_count(F, u128::from(vertex.count), opts.max_points)?;
    let find = |axis: &str| {
        vertex
            .props
            .iter()
            .position(|p| matches!(p, Prop::Scalar(name, _) if name == axis))
            .ok_or_else(|| IoError::missing(F, axis))
    };
    let idx = [find("x")?, find("y")?, find("z")?];
    let data = &bytes[start..];
    let mut body = match encoding {
        PlyEncoding::Ascii => Body::Ascii(
            std::str::from_utf8(data)
                .map_err(|e| bad(format!("ascii body is not UTF-8: {e}")))?
                .split_ascii_whitespace(),
        ),
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => Body::Binary {
            data,
            pos: 0,
            be: encoding == PlyEncoding::BinaryBigEndian,
        },
    };
    // Skip the elements before the vertices.
    for e in &elements[..vi] {
        body.skip_element(e)?;
    }
    // Each vertex takes at least one byte (binary) or two (ascii): bound the
    // allocation by what the body can hold.
    let mut points = Vec::with_capacity(n.min(data.len()));
    let mut v = [0.0f64; 3];
    for _ in 0..n {
        for (k, p) in vertex.props.iter().enumerate() {
            match p {
                Prop::Scalar(_, s) => {
                    let val = body.value(*s)?;
                    if let Some(a) = idx.iter().position(|&i| i == k) {
                        v[a] = val;
                    }
                }
                Prop::List(ct, it) => {
                    let len = body.list_len(*ct)?;
                    body.skip(*it, len)?;
                }
            }
        }
        points.push(Point3::new(v[0], v[1], v[2]));
    }
    // Read through the elements after the vertices too (faces...), so that a
    // truncated file is reported rather than silently accepted.
    for e in &elements[vi + 1..] {
        body.skip_element(e)?;
    }
    let kind = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    PointCloud::unorganized(points, F, format!("ply {kind}"))
}

/// Encodes points as a PLY file with `double x y z` vertices.
pub fn write_ply_to_bytes(points: &[Point3<f64>], encoding: PlyEncoding) -> Vec<u8> {
    let kind = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let mut out = format!(
        "ply\nformat {kind} 1.0\ncomment written by goalgrasp\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\nend_header\n",
        points.len()
    )
    .into_bytes();
    for p in points {
        match encoding {
            PlyEncoding::Ascii => {
                out.extend_from_slice(format!("{} {} {}\n", p.x, p.y, p.z).as_bytes())
            }
            PlyEncoding::BinaryLittleEndian => {
                for c in p.coords.iter() {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            PlyEncoding::BinaryBigEndian => {
                for c in p.coords.iter() {
                    out.extend_from_slice(&c.to_be_bytes());
                }
            }
        }
    }
    out
}

/// Writes points as a binary little-endian PLY file.
///
/// # Errors
/// [`IoError::Io`] if the file cannot be written.
pub fn write_ply(path: &Path, points: &[Point3<f64>]) -> Result<(), IoError> {
    write_ply_with(path, points, PlyEncoding::BinaryLittleEndian)
}

/// Writes points as a PLY file in the given encoding.
///
/// # Errors
/// [`IoError::Io`] if the file cannot be written.
pub fn write_ply_with(
    path: &Path,
    points: &[Point3<f64>],
    encoding: PlyEncoding,
) -> Result<(), IoError> {
    write_file(path, &write_ply_to_bytes(points, encoding))
}
