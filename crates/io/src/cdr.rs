//! ROS 2 messages in (XCDR1) CDR: `sensor_msgs/msg/PointCloud2` read, and the
//! writer the recorder's joint states and trajectories use.
//!
//! The 4-byte encapsulation header (`00 01 00 00` for little endian, `00 00 00 00`
//! for big endian) comes first; alignment counts from after it; string lengths
//! include the terminating NUL.

/// One `sensor_msgs/PointField`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// A decoded `PointCloud2` whose `data` borrows from the message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PointCloud2<'a> {
    pub sec: i32,
    pub nanosec: u32,
    pub frame_id: String,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: &'a [u8],
}

struct Cdr<'a> {
    body: &'a [u8],
    pos: usize,
    be: bool,
}

impl<'a> Cdr<'a> {
    fn align(&mut self, n: usize) {
        self.pos = self.pos.div_ceil(n) * n;
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.body.len())
            .ok_or_else(|| format!("CDR message ends inside {what}"))?;
        let s = &self.body[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.align(4);
        let b = self.take(4, what)?;
        let a = [b[0], b[1], b[2], b[3]];
        Ok(if self.be {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }

    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        let b = self.take(n, what)?;
        let b = b.strip_suffix(&[0]).unwrap_or(b);
        String::from_utf8(b.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }
}

/// Decodes a CDR-serialized `PointCloud2`.
pub(crate) fn decode_pointcloud2(msg: &[u8]) -> Result<PointCloud2<'_>, String> {
    let head = msg
        .get(..4)
        .ok_or("CDR message shorter than its 4-byte encapsulation header")?;
    let be = match (head[0], head[1]) {
        (0, 0) => true,
        (0, 1) => false,
        (a, b) => {
            return Err(format!(
                "unsupported CDR encapsulation {a:02x} {b:02x} (expected 00 01 or 00 00)"
            ))
        }
    };
    let mut c = Cdr {
        body: &msg[4..],
        pos: 0,
        be,
    };
    let sec = c.u32("header.stamp.sec")? as i32;
    let nanosec = c.u32("header.stamp.nanosec")?;
    let frame_id = c.string("header.frame_id")?;
    let height = c.u32("height")?;
    let width = c.u32("width")?;
    let nfields = c.u32("fields")?;
    let mut fields = Vec::new();
    for _ in 0..nfields {
        // Each field takes at least 13 bytes, so a lying count fails quickly.
        let name = c.string("fields[].name")?;
        let offset = c.u32("fields[].offset")?;
        let datatype = c.u8("fields[].datatype")?;
        let count = c.u32("fields[].count")?;
        fields.push(PointField {
            name,
            offset,
            datatype,
            count,
        });
    }
    let is_bigendian = c.u8("is_bigendian")? != 0;
    let point_step = c.u32("point_step")?;
    let row_step = c.u32("row_step")?;
    let n = c.u32("data")? as usize;
    let data = c.take(n, "data")?;
    c.u8("is_dense")?;
    Ok(PointCloud2 {
        sec,
        nanosec,
        frame_id,
        height,
        width,
        fields,
        is_bigendian,
        point_step,
        row_step,
        data,
    })
}

/// Encodes a `PointCloud2` in little-endian CDR (for tests).
/// A little-endian (XCDR1) CDR message being written: the encapsulation header,
/// then fields aligned to their size counted from after it.
pub(crate) struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    pub fn new() -> Self {
        CdrWriter {
            buf: vec![0, 1, 0, 0],
        }
    }

    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - 4;
        self.buf.resize(4 + pos.div_ceil(n) * n, 0);
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A sequence's or string's length, refusing one CDR cannot hold.
    pub fn seq_len(&mut self, n: usize) -> Result<(), String> {
        self.u32(u32::try_from(n).map_err(|_| format!("{n} elements do not fit a CDR sequence"))?);
        Ok(())
    }

    /// A string: its length with the NUL, its bytes, the NUL.
    pub fn string(&mut self, s: &str) -> Result<(), String> {
        self.seq_len(s.len() + 1)?;
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        Ok(())
    }

    pub fn f64_seq(&mut self, v: &[f64]) -> Result<(), String> {
        self.seq_len(v.len())?;
        for &x in v {
            self.f64(x);
        }
        Ok(())
    }

    pub fn string_seq<S: AsRef<str>>(&mut self, v: &[S]) -> Result<(), String> {
        self.seq_len(v.len())?;
        for s in v {
            self.string(s.as_ref())?;
        }
        Ok(())
    }

    /// A `builtin_interfaces/Time` or `Duration` of `ns` nanoseconds.
    pub fn time(&mut self, ns: u64) -> Result<(), String> {
        let sec = i32::try_from(ns / 1_000_000_000)
            .map_err(|_| format!("{ns} ns is beyond a ROS 2 time's range"))?;
        self.i32(sec);
        self.u32((ns % 1_000_000_000) as u32);
        Ok(())
    }

    /// A `std_msgs/Header`.
    pub fn header(&mut self, stamp_ns: u64, frame_id: &str) -> Result<(), String> {
        self.time(stamp_ns)?;
        self.string(frame_id)
    }

    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
pub(crate) fn encode_pointcloud2(m: &PointCloud2<'_>) -> Vec<u8> {
    let mut out = vec![0u8, 1, 0, 0];
    let mut body: Vec<u8> = Vec::new();
    fn u32le(b: &mut Vec<u8>, v: u32) {
        while b.len() % 4 != 0 {
            b.push(0);
        }
        b.extend_from_slice(&v.to_le_bytes());
    }
    fn string(b: &mut Vec<u8>, s: &str) {
        u32le(b, s.len() as u32 + 1);
        b.extend_from_slice(s.as_bytes());
        b.push(0);
    }
    u32le(&mut body, m.sec as u32);
    u32le(&mut body, m.nanosec);
    string(&mut body, &m.frame_id);
    u32le(&mut body, m.height);
    u32le(&mut body, m.width);
    u32le(&mut body, m.fields.len() as u32);
    for f in &m.fields {
        string(&mut body, &f.name);
        u32le(&mut body, f.offset);
        body.push(f.datatype);
        u32le(&mut body, f.count);
    }
    body.push(u8::from(m.is_bigendian));
    u32le(&mut body, m.point_step);
    u32le(&mut body, m.row_step);
    u32le(&mut body, m.data.len() as u32);
    body.extend_from_slice(m.data);
    body.push(1);
    out.extend_from_slice(&body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_truncation() {
        let data: Vec<u8> = (0..24u8).collect();
        let m = PointCloud2 {
            sec: 17,
            nanosec: 5,
            frame_id: "cam".into(),
            height: 1,
            width: 2,
            fields: vec![PointField {
                name: "x".into(),
                offset: 0,
                datatype: 7,
                count: 1,
            }],
            is_bigendian: false,
            point_step: 12,
            row_step: 24,
            data: &data,
        };
        let enc = encode_pointcloud2(&m);
        // "cam\0" is 4 bytes after its length: no padding before height.
        assert_eq!(&enc[4..16], &[17, 0, 0, 0, 5, 0, 0, 0, 4, 0, 0, 0]);
        assert_eq!(decode_pointcloud2(&enc), Ok(m));
        for cut in 0..enc.len() {
            assert!(decode_pointcloud2(&enc[..cut]).is_err(), "cut {cut}");
        }
    }
}
