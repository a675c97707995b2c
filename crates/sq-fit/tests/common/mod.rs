//! Test-only helpers: a minimal PCD reader (ascii, binary, binary_compressed/LZF)
//! and data paths.
#![allow(dead_code)]

use nalgebra::Point3;

pub const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

pub fn data(rel: &str) -> String {
    format!("{DATA}/{rel}")
}

/// liblzf decompression.
pub fn lzf_decompress(input: &[u8], out_len: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(out_len);
    let mut ip = 0;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let n = ctrl + 1;
            if ip + n > input.len() {
                return Err("literal run past end".into());
            }
            out.extend_from_slice(&input[ip..ip + n]);
            ip += n;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or("truncated")? as usize;
                ip += 1;
            }
            let lo = *input.get(ip).ok_or("truncated")? as usize;
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + lo + 1;
            if back > out.len() {
                return Err("back reference before start".into());
            }
            let start = out.len() - back;
            for k in 0..len + 2 {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != out_len {
        return Err(format!(
            "decompressed {} bytes, expected {out_len}",
            out.len()
        ));
    }
    Ok(out)
}

pub struct Pcd {
    pub width: usize,
    pub height: usize,
    pub points: Vec<Point3<f64>>,
}

/// Reads x, y, z (F 4 or F 8) of a PCD v0.7 file.
pub fn read_pcd(path: &str) -> Result<Pcd, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let mut pos = 0;
    let mut fields = Vec::new();
    let mut sizes = Vec::new();
    let mut types = Vec::new();
    let mut counts = Vec::new();
    let (mut width, mut height, mut npts) = (0usize, 1usize, 0usize);
    let data_kind;
    loop {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .ok_or("header without DATA")?
            + pos;
        let line = std::str::from_utf8(&bytes[pos..end])
            .map_err(|e| e.to_string())?
            .trim()
            .to_string();
        pos = end + 1;
        let mut it = line.split_whitespace();
        match it.next() {
            Some("FIELDS") => fields = it.map(str::to_string).collect(),
            Some("SIZE") => sizes = it.map(|s| s.parse::<usize>().unwrap()).collect(),
            Some("TYPE") => types = it.map(str::to_string).collect(),
            Some("COUNT") => counts = it.map(|s| s.parse::<usize>().unwrap()).collect(),
            Some("WIDTH") => width = it.next().unwrap().parse().unwrap(),
            Some("HEIGHT") => height = it.next().unwrap().parse().unwrap(),
            Some("POINTS") => npts = it.next().unwrap().parse().unwrap(),
            Some("DATA") => {
                data_kind = it.next().unwrap_or("").to_string();
                break;
            }
            _ => {}
        }
    }
    if counts.is_empty() {
        counts = vec![1; fields.len()];
    }
    let field_bytes: Vec<usize> = sizes.iter().zip(&counts).map(|(s, c)| s * c).collect();
    let stride: usize = field_bytes.iter().sum();
    let idx = |name: &str| {
        fields
            .iter()
            .position(|f| f == name)
            .ok_or(format!("no field {name}"))
    };
    let (ix, iy, iz) = (idx("x")?, idx("y")?, idx("z")?);
    let read_f = |buf: &[u8], field: usize| -> f64 {
        match (types[field].as_str(), sizes[field]) {
            ("F", 4) => f32::from_le_bytes(buf[..4].try_into().unwrap()) as f64,
            ("F", 8) => f64::from_le_bytes(buf[..8].try_into().unwrap()),
            _ => f64::NAN,
        }
    };
    let mut points = Vec::with_capacity(npts);
    match data_kind.as_str() {
        "binary" => {
            let offs: Vec<usize> = field_bytes
                .iter()
                .scan(0, |a, b| {
                    let o = *a;
                    *a += b;
                    Some(o)
                })
                .collect();
            for k in 0..npts {
                let rec = &bytes[pos + k * stride..pos + (k + 1) * stride];
                points.push(Point3::new(
                    read_f(&rec[offs[ix]..], ix),
                    read_f(&rec[offs[iy]..], iy),
                    read_f(&rec[offs[iz]..], iz),
                ));
            }
        }
        "binary_compressed" => {
            let csize = u32::from_le_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
            let usize_ = u32::from_le_bytes(bytes[pos + 4..pos + 8].try_into().unwrap()) as usize;
            let raw = lzf_decompress(&bytes[pos + 8..pos + 8 + csize], usize_)?;
            // field-major layout: all values of field 0, then field 1, …
            let mut off = Vec::new();
            let mut acc = 0;
            for fb in &field_bytes {
                off.push(acc);
                acc += fb * npts;
            }
            for k in 0..npts {
                let at = |f: usize| &raw[off[f] + k * field_bytes[f]..];
                points.push(Point3::new(
                    read_f(at(ix), ix),
                    read_f(at(iy), iy),
                    read_f(at(iz), iz),
                ));
            }
        }
        "ascii" => {
            let text = std::str::from_utf8(&bytes[pos..]).map_err(|e| e.to_string())?;
            for line in text.lines().filter(|l| !l.trim().is_empty()) {
                let v: Vec<f64> = line
                    .split_whitespace()
                    .map(|s| s.parse().unwrap_or(f64::NAN))
                    .collect();
                points.push(Point3::new(v[ix], v[iy], v[iz]));
            }
        }
        k => return Err(format!("unsupported DATA {k}")),
    }
    Ok(Pcd {
        width,
        height,
        points,
    })
}
