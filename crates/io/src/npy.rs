//! NumPy `.npy` (format versions 1, 2 and 3).

use std::path::Path;

use nalgebra::Point3;

use super::error::check_count;
use super::num::Scalar;
use super::{write_file, CloudFormat, IoError, PointCloud, ReadOptions};

const F: CloudFormat = CloudFormat::Npy;
const MAGIC: &[u8] = b"\x93NUMPY";

fn bad(reason: impl Into<String>) -> IoError {
    IoError::malformed(F, reason)
}

/// A value of the header dictionary.
#[derive(Debug, PartialEq)]
enum Value {
    Str(String),
    Bool(bool),
    Tuple(Vec<u64>),
    Other,
}

/// Parses the Python dict literal of an NPY header, e.g.
/// `{'descr': '<f8', 'fortran_order': False, 'shape': (10, 3), }`.
fn parse_dict(s: &str) -> Result<Vec<(String, Value)>, IoError> {
    let b = s.trim().as_bytes();
    let mut i = 0;
    let skip_ws = |i: &mut usize| {
        while *i < b.len() && (b[*i] as char).is_ascii_whitespace() {
            *i += 1;
        }
    };
    let string = |i: &mut usize| -> Result<String, IoError> {
        let q = *b
            .get(*i)
            .ok_or_else(|| bad("header ends inside the dict"))?;
        if q != b'\'' && q != b'"' {
            return Err(bad("expected a quoted string in the header"));
        }
        let start = *i + 1;
        let len = b[start..]
            .iter()
            .position(|&c| c == q)
            .ok_or_else(|| bad("unterminated string in the header"))?;
        *i = start + len + 1;
        Ok(String::from_utf8_lossy(&b[start..start + len]).into_owned())
    };
    skip_ws(&mut i);
    if b.get(i) != Some(&b'{') {
        return Err(bad("header is not a dict"));
    }
    i += 1;
    let mut out = Vec::new();
    loop {
        skip_ws(&mut i);
        match b.get(i) {
            Some(b'}') => break,
            None => return Err(bad("header dict not closed")),
            _ => {}
        }
        let key = string(&mut i)?;
        skip_ws(&mut i);
        if b.get(i) != Some(&b':') {
            return Err(bad("expected ':' in the header dict"));
        }
        i += 1;
        skip_ws(&mut i);
        let value = match b.get(i) {
            Some(b'\'') | Some(b'"') => Value::Str(string(&mut i)?),
            Some(b'(') => {
                let end = b[i..]
                    .iter()
                    .position(|&c| c == b')')
                    .ok_or_else(|| bad("unterminated tuple in the header"))?;
                let inner = String::from_utf8_lossy(&b[i + 1..i + end]).into_owned();
                i += end + 1;
                let dims = inner
                    .split(',')
                    .map(str::trim)
                    .filter(|t| !t.is_empty())
                    .map(|t| {
                        t.trim_end_matches('L')
                            .parse::<u64>()
                            .map_err(|_| bad(format!("shape entry {t:?} is not a count")))
                    })
                    .collect::<Result<_, _>>()?;
                Value::Tuple(dims)
            }
            Some(b'[') => {
                return Err(IoError::unsupported(F, "structured dtype (a list descr)"));
            }
            _ => {
                let start = i;
                while i < b.len() && !matches!(b[i], b',' | b'}') {
                    i += 1;
                }
                match String::from_utf8_lossy(&b[start..i]).trim() {
                    "True" => Value::Bool(true),
                    "False" => Value::Bool(false),
                    _ => Value::Other,
                }
            }
        };
        out.push((key, value));
        skip_ws(&mut i);
        match b.get(i) {
            Some(b',') => i += 1,
            Some(b'}') => break,
            _ => return Err(bad("expected ',' or '}' in the header dict")),
        }
    }
    Ok(out)
}

pub(crate) fn read(bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud, IoError> {
    if bytes.is_empty() {
        return Err(bad("empty input"));
    }
    if !bytes.starts_with(MAGIC) {
        return Err(bad("no \\x93NUMPY magic"));
    }
    let major = *bytes.get(6).ok_or_else(|| bad("truncated preamble"))?;
    let (hlen, hstart) = match major {
        1 => {
            let b = bytes.get(8..10).ok_or_else(|| bad("truncated preamble"))?;
            (usize::from(u16::from_le_bytes([b[0], b[1]])), 10usize)
        }
        2 | 3 => {
            let b = bytes.get(8..12).ok_or_else(|| bad("truncated preamble"))?;
            (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize, 12)
        }
        v => return Err(IoError::unsupported(F, format!("format version {v}"))),
    };
    let header = bytes
        .get(hstart..hstart.saturating_add(hlen))
        .ok_or_else(|| bad("truncated header"))?;
    let header = std::str::from_utf8(header).map_err(|e| bad(format!("header not UTF-8: {e}")))?;
    let dict = parse_dict(header)?;
    let get = |k: &str| dict.iter().find(|(key, _)| key == k).map(|(_, v)| v);
    let descr = match get("descr") {
        Some(Value::Str(s)) => s.as_str(),
        _ => return Err(bad("header has no 'descr' string")),
    };
    let fortran = match get("fortran_order") {
        Some(Value::Bool(b)) => *b,
        None => false,
        _ => return Err(bad("'fortran_order' is not True or False")),
    };
    let shape = match get("shape") {
        Some(Value::Tuple(t)) => t.clone(),
        _ => return Err(bad("header has no 'shape' tuple")),
    };
    let native_be = cfg!(target_endian = "big");
    let (scalar, be) = match descr {
        "<f8" => (Scalar::F64, false),
        ">f8" => (Scalar::F64, true),
        "=f8" => (Scalar::F64, native_be),
        "<f4" => (Scalar::F32, false),
        ">f4" => (Scalar::F32, true),
        "=f4" => (Scalar::F32, native_be),
        other => {
            return Err(IoError::unsupported(
                F,
                format!("dtype {other:?} (expected <f8, >f8, <f4 or >f4)"),
            ))
        }
    };
    let (height, width, cols) = match shape.as_slice() {
        [n, c] => (1u64, *n, *c),
        [h, w, c] => (*h, *w, *c),
        _ => {
            return Err(IoError::unsupported(
                F,
                format!("shape {shape:?} (expected (N, 3) or (H, W, 3))"),
            ))
        }
    };
    if cols < 3 {
        return Err(bad(format!(
            "last axis of shape {shape:?} has {cols} entries, fewer than x y z"
        )));
    }
    // (3, N) with N > 3 is a transposed cloud (rows x, y, z), not 3 points
    // with N columns each; (3, 3) stays 3 points, as written.
    if let [3, c] = shape.as_slice() {
        if *c > 3 {
            return Err(bad(format!(
                "shape {shape:?} looks transposed: a cloud is (N, 3), one row per point; save points.T"
            )));
        }
    }
    let n = check_count(F, u128::from(height) * u128::from(width), opts.max_points)?;
    let cols = usize::try_from(cols).map_err(|_| bad("last axis too long"))?;
    let elem = scalar.size();
    let need = n
        .checked_mul(cols)
        .and_then(|v| v.checked_mul(elem))
        .ok_or_else(|| bad("data size overflows"))?;
    let data = &bytes[hstart + hlen..];
    if data.len() < need {
        return Err(bad(format!(
            "truncated data: shape {shape:?} needs {need} bytes, {} present",
            data.len()
        )));
    }
    let (h, w) = (height as usize, width as usize);
    let mut points = Vec::with_capacity(n);
    for p in 0..n {
        let mut v = [0.0; 3];
        for (k, c) in v.iter_mut().enumerate() {
            // Element index of point p (row-major i, j) and column k.
            let idx = if fortran {
                let (i, j) = (p / w.max(1), p % w.max(1));
                i + h * (j + w * k)
            } else {
                p * cols + k
            };
            *c = data
                .get(idx * elem..)
                .and_then(|b| scalar.read(b, be))
                .ok_or_else(|| bad("data too short"))?;
        }
        points.push(Point3::new(v[0], v[1], v[2]));
    }
    let width = u32::try_from(width).map_err(|_| bad("width does not fit in 32 bits"))?;
    let height = u32::try_from(height).map_err(|_| bad("height does not fit in 32 bits"))?;
    Ok(PointCloud {
        points,
        width,
        height,
        frame_id: None,
        stamp_ns: None,
        source: format!(
            "npy {descr} {}",
            if fortran { "fortran_order" } else { "c_order" }
        ),
        viewpoint: None,
    })
}

/// Encodes points as a version 1.0 `.npy` of dtype `<f8` and shape `(N, 3)`.
pub fn write_npy_to_bytes(points: &[Point3<f64>]) -> Vec<u8> {
    let mut header = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, 3), }}",
        points.len()
    );
    // Pad with spaces so that the data starts on a 64-byte boundary; end with '\n'.
    let total = MAGIC.len() + 4 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 24 * points.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for p in points {
        for c in p.coords.iter() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    out
}

/// Writes points as a `.npy` file (float64, shape `(N, 3)`).
///
/// # Errors
/// [`IoError::Io`] if the file cannot be written.
pub fn write_npy(path: &Path, points: &[Point3<f64>]) -> Result<(), IoError> {
    write_file(path, &write_npy_to_bytes(points))
}
