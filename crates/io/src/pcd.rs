//! PCL's PCD format, v0.6 and v0.7: `ascii`, `binary` and `binary_compressed`.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};

use super::error::check_count;
use super::num::{PackedXyz, Scalar};
use super::{lzf, to_point, write_file, CloudFormat, IoError, PointCloud, ReadOptions};

const F: CloudFormat = CloudFormat::Pcd;

/// Largest decompressed `binary_compressed` PCD data (bytes), checked against
/// the header (points × point size) before inflating. 512 MiB holds 16 million
/// points of 32 bytes (x y z rgb and a normal); with the points read from it
/// (24 bytes each) a PCD never takes more than about 1.6 GB, whatever its
/// compression ratio.
pub const MAX_DECOMPRESSED_BYTES: u64 = 512 << 20;

/// How [`write_pcd`] stores the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PcdEncoding {
    /// One text line per point.
    Ascii,
    /// Little-endian records, one after the other.
    #[default]
    Binary,
    /// LZF-compressed, field by field (PCL's `binary_compressed`).
    BinaryCompressed,
}

#[derive(Debug)]
struct Field {
    name: String,
    size: usize,
    kind: char,
    count: usize,
}

#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    width: u64,
    height: u64,
    points: u64,
    viewpoint: Option<Isometry3<f64>>,
    data: String,
}

fn bad(reason: impl Into<String>) -> IoError {
    IoError::malformed(F, reason)
}

fn parse_u64(kw: &str, v: &str) -> Result<u64, IoError> {
    v.parse::<u64>()
        .map_err(|_| bad(format!("{kw} value {v:?} is not a non-negative integer")))
}

/// Parses the header; returns it and the offset of the data.
fn parse_header(bytes: &[u8]) -> Result<(Header, usize), IoError> {
    let mut pos = 0;
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<Vec<usize>> = None;
    let mut types: Option<Vec<char>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let (mut width, mut height, mut points) = (None, None, None);
    let mut viewpoint = None;
    loop {
        if pos >= bytes.len() {
            return Err(bad("header ends before its DATA line"));
        }
        if pos > 1 << 20 {
            return Err(bad("no DATA line in the first MiB"));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| pos + e + 1);
        let line = String::from_utf8_lossy(&bytes[pos..end]);
        pos = end;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_whitespace();
        let kw = it.next().unwrap_or("");
        let vals: Vec<&str> = it.collect();
        let one = |vals: &[&str]| -> Result<u64, IoError> {
            match vals {
                [v] => parse_u64(kw, v),
                _ => Err(bad(format!("{kw} takes one value, got {vals:?}"))),
            }
        };
        match kw {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => names = Some(vals.iter().map(|s| s.to_string()).collect()),
            "SIZE" => {
                sizes = Some(
                    vals.iter()
                        .map(|v| parse_u64(kw, v).map(|n| n as usize))
                        .collect::<Result<_, _>>()?,
                )
            }
            "COUNT" => {
                counts = Some(
                    vals.iter()
                        .map(|v| parse_u64(kw, v).map(|n| n as usize))
                        .collect::<Result<_, _>>()?,
                )
            }
            "TYPE" => {
                types = Some(
                    vals.iter()
                        .map(|v| match *v {
                            "F" | "I" | "U" => Ok(v.chars().next().unwrap_or('F')),
                            _ => Err(bad(format!("TYPE {v:?} is not F, I or U"))),
                        })
                        .collect::<Result<_, _>>()?,
                )
            }
            "WIDTH" => width = Some(one(&vals)?),
            "HEIGHT" => height = Some(one(&vals)?),
            "POINTS" => points = Some(one(&vals)?),
            "VIEWPOINT" => {
                let v: Vec<f64> = vals
                    .iter()
                    .map(|s| s.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(format!("VIEWPOINT {vals:?} is not 7 numbers")))?;
                if v.len() != 7 {
                    return Err(bad(format!("VIEWPOINT has {} values, not 7", v.len())));
                }
                let q = Quaternion::new(v[3], v[4], v[5], v[6]);
                if v.iter().all(|c| c.is_finite()) && q.norm() > 1e-12 {
                    viewpoint = Some(Isometry3::from_parts(
                        Translation3::new(v[0], v[1], v[2]),
                        UnitQuaternion::from_quaternion(q),
                    ));
                }
            }
            "DATA" => {
                let data = match vals.as_slice() {
                    [d] => d.to_ascii_lowercase(),
                    _ => return Err(bad(format!("DATA takes one value, got {vals:?}"))),
                };
                let names = names.ok_or_else(|| bad("no FIELDS line"))?;
                let n = names.len();
                let sizes = sizes.ok_or_else(|| bad("no SIZE line"))?;
                let types = types.ok_or_else(|| bad("no TYPE line"))?;
                let counts = counts.unwrap_or_else(|| vec![1; n]);
                if sizes.len() != n || types.len() != n || counts.len() != n {
                    return Err(bad(format!(
                        "FIELDS has {n} entries but SIZE {}, TYPE {}, COUNT {}",
                        sizes.len(),
                        types.len(),
                        counts.len()
                    )));
                }
                let fields = (0..n)
                    .map(|i| Field {
                        name: names[i].clone(),
                        size: sizes[i],
                        kind: types[i],
                        count: counts[i],
                    })
                    .collect();
                let (width, height, points) = match (width, height, points) {
                    (Some(w), h, p) => {
                        let h = h.unwrap_or(1);
                        let wh = u128::from(w) * u128::from(h);
                        let p = p.map_or(wh, u128::from);
                        if p != wh {
                            return Err(bad(format!(
                                "POINTS {p} differs from WIDTH {w} x HEIGHT {h}"
                            )));
                        }
                        (w, h, p)
                    }
                    (None, _, Some(p)) => (p, 1, u128::from(p)),
                    (None, _, None) => return Err(bad("neither WIDTH nor POINTS given")),
                };
                let points = u64::try_from(points).map_err(|_| IoError::TooLarge {
                    format: F,
                    claimed: points,
                    max: usize::MAX,
                })?;
                return Ok((
                    Header {
                        fields,
                        width,
                        height,
                        points,
                        viewpoint,
                        data,
                    },
                    pos,
                ));
            }
            _ => return Err(bad(format!("unknown header keyword {kw:?}"))),
        }
    }
}

/// Where one coordinate is: field index and type.
fn coord(h: &Header, name: &str) -> Result<(usize, Scalar), IoError> {
    let i = h
        .fields
        .iter()
        .position(|f| f.name == name)
        .ok_or_else(|| IoError::missing(F, name))?;
    let f = &h.fields[i];
    let s = match (f.kind, f.size) {
        ('F', 4) => Scalar::F32,
        ('F', 8) => Scalar::F64,
        _ => {
            return Err(IoError::unsupported(
                F,
                format!("field {name} of TYPE {} SIZE {}", f.kind, f.size),
            ))
        }
    };
    if f.count == 0 {
        return Err(bad(format!("field {name} has COUNT 0")));
    }
    Ok((i, s))
}

pub(crate) fn read(bytes: &[u8], opts: &ReadOptions) -> Result<PointCloud, IoError> {
    if bytes.is_empty() {
        return Err(bad("empty input"));
    }
    let (h, data_start) = parse_header(bytes)?;
    let n = check_count(F, u128::from(h.points), opts.max_points)?;
    let width = u32::try_from(h.width).map_err(|_| bad("WIDTH does not fit in 32 bits"))?;
    let height = u32::try_from(h.height).map_err(|_| bad("HEIGHT does not fit in 32 bits"))?;
    let cx = coord(&h, "x")?;
    let cy = coord(&h, "y")?;
    let cz = coord(&h, "z")?;
    let data = &bytes[data_start..];
    // Byte widths of each field in a record.
    let mut widths = Vec::with_capacity(h.fields.len());
    for f in &h.fields {
        widths.push(
            f.size
                .checked_mul(f.count)
                .ok_or_else(|| bad(format!("field {} is too wide", f.name)))?,
        );
    }
    let point_size = widths
        .iter()
        .try_fold(0usize, |a, &w| a.checked_add(w))
        .ok_or_else(|| bad("point record too wide"))?;
    let total = n
        .checked_mul(point_size)
        .ok_or_else(|| bad("data size overflows"))?;
    let offset_of = |i: usize| widths[..i].iter().sum::<usize>();
    let points = match h.data.as_str() {
        "ascii" => read_ascii(data, &h, n, [cx, cy, cz])?,
        "binary" => {
            if data.len() < total {
                return Err(bad(format!(
                    "truncated binary data: {n} points of {point_size} bytes need {total} bytes, {} present",
                    data.len()
                )));
            }
            let lay = PackedXyz {
                offsets: [offset_of(cx.0), offset_of(cy.0), offset_of(cz.0)],
                types: [cx.1, cy.1, cz.1],
                big_endian: false,
            };
            let mut pts = Vec::with_capacity(n);
            for rec in data[..total].chunks_exact(point_size.max(1)).take(n) {
                let p = lay.read(rec).ok_or_else(|| bad("record too short"))?;
                pts.push(to_point(p));
            }
            pts
        }
        "binary_compressed" => {
            let head = data
                .get(..8)
                .ok_or_else(|| bad("binary_compressed data shorter than its 8-byte sizes"))?;
            let csize = u32::from_le_bytes([head[0], head[1], head[2], head[3]]) as usize;
            let usize_ = u32::from_le_bytes([head[4], head[5], head[6], head[7]]) as usize;
            // Checked before inflating: a few MB of LZF can announce gigabytes.
            if total as u64 > MAX_DECOMPRESSED_BYTES {
                return Err(IoError::TooManyBytes {
                    format: F,
                    what: "binary_compressed data once decompressed",
                    claimed: total as u128,
                    max: MAX_DECOMPRESSED_BYTES,
                });
            }
            if usize_ != total {
                return Err(bad(format!(
                    "binary_compressed uncompressed size {usize_} differs from {n} points x {point_size} bytes = {total}"
                )));
            }
            let comp = data.get(8..8 + csize).ok_or_else(|| {
                bad(format!(
                    "truncated binary_compressed data: {csize} compressed bytes announced, {} present",
                    data.len() - 8
                ))
            })?;
            let raw = lzf::decompress(comp, total).map_err(|e| bad(e.to_string()))?;
            // Field by field: all of field 0 for every point, then field 1...
            let col = |c: (usize, Scalar)| offset_of(c.0) * n;
            let (bx, by, bz) = (col(cx), col(cy), col(cz));
            let (wx, wy, wz) = (widths[cx.0], widths[cy.0], widths[cz.0]);
            let get = |base: usize, w: usize, s: Scalar, i: usize| -> Result<f64, IoError> {
                raw.get(base + i * w..)
                    .and_then(|b| s.read(b, false))
                    .ok_or_else(|| bad("decompressed data too short"))
            };
            let mut pts = Vec::with_capacity(n);
            for i in 0..n {
                pts.push(Point3::new(
                    get(bx, wx, cx.1, i)?,
                    get(by, wy, cy.1, i)?,
                    get(bz, wz, cz.1, i)?,
                ));
            }
            pts
        }
        other => {
            return Err(IoError::unsupported(
                F,
                format!("DATA {other} (expected ascii, binary or binary_compressed)"),
            ))
        }
    };
    Ok(PointCloud {
        points,
        width,
        height,
        frame_id: None,
        stamp_ns: None,
        source: format!("pcd {}", h.data),
        viewpoint: h.viewpoint,
    })
}

fn read_ascii(
    data: &[u8],
    h: &Header,
    n: usize,
    c: [(usize, Scalar); 3],
) -> Result<Vec<Point3<f64>>, IoError> {
    // Token column of the first element of each field.
    let mut col = Vec::with_capacity(h.fields.len());
    let mut acc = 0usize;
    for f in &h.fields {
        col.push(acc);
        acc = acc
            .checked_add(f.count)
            .ok_or_else(|| bad("too many values per point"))?;
    }
    let per_line = acc;
    let cols = [col[c[0].0], col[c[1].0], col[c[2].0]];
    let text =
        std::str::from_utf8(data).map_err(|e| bad(format!("ascii data is not UTF-8: {e}")))?;
    let mut pts = Vec::with_capacity(n.min(data.len() / 6 + 1));
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    // every value takes at least two bytes ("0 "): a COUNT the data cannot hold
    // is refused before anything is sized by it
    if n > 0 && per_line > data.len() / 2 + 1 {
        return Err(bad(format!(
            "ascii data: FIELDS/COUNT give {per_line} values per point, more than its {} bytes hold",
            data.len()
        )));
    }
    let mut tok: Vec<&str> = Vec::with_capacity(per_line.min(1024));
    for k in 0..n {
        let (ln, line) = lines
            .next()
            .ok_or_else(|| bad(format!("truncated ascii data: {k} of {n} points present")))?;
        tok.clear();
        tok.extend(line.split_whitespace());
        if tok.len() != per_line {
            return Err(bad(format!(
                "ascii data line {} has {} values, expected {per_line}",
                ln + 1,
                tok.len()
            )));
        }
        let mut p = [0.0; 3];
        for a in 0..3 {
            let t = tok[cols[a]];
            p[a] = c[a]
                .1
                .parse_text(t)
                .ok_or_else(|| bad(format!("ascii data line {}: {t:?} is not a number", ln + 1)))?;
        }
        pts.push(to_point(p));
    }
    Ok(pts)
}

/// Encodes points as a PCD v0.7 file with `x y z` as `F 8` (exact for `f64`).
pub fn write_pcd_to_bytes(points: &[Point3<f64>], encoding: PcdEncoding) -> Vec<u8> {
    let n = points.len();
    let kind = match encoding {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
        PcdEncoding::BinaryCompressed => "binary_compressed",
    };
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\n\
         TYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {kind}\n"
    )
    .into_bytes();
    match encoding {
        PcdEncoding::Ascii => {
            for p in points {
                out.extend_from_slice(format!("{} {} {}\n", p.x, p.y, p.z).as_bytes());
            }
        }
        PcdEncoding::Binary => {
            for p in points {
                for c in p.coords.iter() {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        PcdEncoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(24 * n);
            for a in 0..3 {
                for p in points {
                    raw.extend_from_slice(&p[a].to_le_bytes());
                }
            }
            let comp = lzf::compress(&raw);
            out.extend_from_slice(&(comp.len() as u32).to_le_bytes());
            out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
            out.extend_from_slice(&comp);
        }
    }
    out
}

/// Writes points as a PCD v0.7 file (see [`write_pcd_to_bytes`]).
///
/// # Errors
/// [`IoError::Io`] if the file cannot be written.
pub fn write_pcd(
    path: &Path,
    points: &[Point3<f64>],
    encoding: PcdEncoding,
) -> Result<(), IoError> {
    write_file(path, &write_pcd_to_bytes(points, encoding))
}
