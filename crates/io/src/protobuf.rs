//! A minimal protobuf wire-format reader, enough for `foxglove.PointCloud`.

/// One field of a protobuf message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Wire<'a> {
    Varint(u64),
    Fixed64(u64),
    Bytes(&'a [u8]),
    Fixed32(u32),
}

impl Wire<'_> {
    /// The value as an unsigned integer, if it is an integer encoding.
    pub(crate) fn as_u64(&self) -> Option<u64> {
        match *self {
            Wire::Varint(v) | Wire::Fixed64(v) => Some(v),
            Wire::Fixed32(v) => Some(u64::from(v)),
            Wire::Bytes(_) => None,
        }
    }

    /// The value as a double (`fixed64`) or float (`fixed32`).
    pub(crate) fn as_f64(&self) -> Option<f64> {
        match *self {
            Wire::Fixed64(v) => Some(f64::from_bits(v)),
            Wire::Fixed32(v) => Some(f64::from(f32::from_bits(v))),
            _ => None,
        }
    }

    pub(crate) fn as_bytes(&self) -> Option<&[u8]> {
        match self {
            Wire::Bytes(b) => Some(b),
            _ => None,
        }
    }
}

/// Iterates over `(field number, value)` of a message; an `Err` ends it.
pub(crate) struct Fields<'a> {
    buf: &'a [u8],
    pos: usize,
    failed: bool,
}

pub(crate) fn fields(buf: &[u8]) -> Fields<'_> {
    Fields {
        buf,
        pos: 0,
        failed: false,
    }
}

impl<'a> Fields<'a> {
    fn varint(&mut self) -> Result<u64, String> {
        let mut v: u64 = 0;
        for shift in (0..64).step_by(7) {
            let b = *self
                .buf
                .get(self.pos)
                .ok_or_else(|| "protobuf varint runs past the end".to_string())?;
            self.pos += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err("protobuf varint longer than 10 bytes".into())
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| format!("protobuf field of {n} bytes runs past the end"))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn field(&mut self) -> Result<(u32, Wire<'a>), String> {
        let key = self.varint()?;
        let num = u32::try_from(key >> 3).map_err(|_| "protobuf field number too large")?;
        if num == 0 {
            return Err("protobuf field number 0".into());
        }
        let w = match key & 7 {
            0 => Wire::Varint(self.varint()?),
            1 => {
                let b = self.take(8)?;
                let mut a = [0u8; 8];
                a.copy_from_slice(b);
                Wire::Fixed64(u64::from_le_bytes(a))
            }
            2 => {
                let n = self.varint()?;
                let n = usize::try_from(n).map_err(|_| "protobuf length too large")?;
                Wire::Bytes(self.take(n)?)
            }
            5 => {
                let b = self.take(4)?;
                Wire::Fixed32(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            }
            t => return Err(format!("unsupported protobuf wire type {t}")),
        };
        Ok((num, w))
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = Result<(u32, Wire<'a>), String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.pos >= self.buf.len() {
            return None;
        }
        let r = self.field();
        self.failed = r.is_err();
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_each_wire_type() {
        // field 1 varint 300, field 2 bytes "hi", field 3 double 1.5, field 4 fixed32 7
        let mut m = vec![0x08, 0xac, 0x02, 0x12, 2, b'h', b'i', 0x19];
        m.extend_from_slice(&1.5f64.to_le_bytes());
        m.push(0x25);
        m.extend_from_slice(&7u32.to_le_bytes());
        let f: Vec<_> = fields(&m).collect::<Result<_, _>>().unwrap();
        assert_eq!(f[0], (1, Wire::Varint(300)));
        assert_eq!(f[1], (2, Wire::Bytes(b"hi")));
        assert_eq!(f[2].1.as_f64(), Some(1.5));
        assert_eq!(f[3], (4, Wire::Fixed32(7)));
        // truncated: every cut but the full message fails somewhere
        for cut in 1..m.len() {
            let r: Result<Vec<_>, _> = fields(&m[..cut]).collect();
            let cut_inside = ![3, 7, 16].contains(&cut);
            assert_eq!(r.is_err(), cut_inside, "cut {cut}");
        }
    }
}
