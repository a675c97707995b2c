//! Scalar types shared by the binary formats, read as `f64`.

/// A scalar type of a binary point layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// Size in bytes.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Whether this is `F32` or `F64`.
    pub(crate) fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Reads one value from the start of `b` (which the caller has checked holds
    /// [`size`](Self::size) bytes); `None` if it is too short.
    pub(crate) fn read(self, b: &[u8], big_endian: bool) -> Option<f64> {
        macro_rules! rd {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b.get(..$n)?.try_into().ok()?;
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        Some(match self {
            Scalar::I8 => rd!(i8, 1),
            Scalar::U8 => rd!(u8, 1),
            Scalar::I16 => rd!(i16, 2),
            Scalar::U16 => rd!(u16, 2),
            Scalar::I32 => rd!(i32, 4),
            Scalar::U32 => rd!(u32, 4),
            Scalar::F32 => rd!(f32, 4),
            Scalar::F64 => rd!(f64, 8),
        })
    }

    /// Parses a text value (`nan`, `inf` accepted); a `F32` value is rounded to
    /// `f32`, as a binary file of the same declared type would hold it.
    pub(crate) fn parse_text(self, t: &str) -> Option<f64> {
        let v = t.parse::<f64>().ok()?;
        Some(if self == Scalar::F32 {
            f64::from(v as f32)
        } else {
            v
        })
    }

    /// The ROS `sensor_msgs/PointField` datatype code.
    pub(crate) fn from_ros(code: u64) -> Option<Scalar> {
        Some(match code {
            1 => Scalar::I8,
            2 => Scalar::U8,
            3 => Scalar::I16,
            4 => Scalar::U16,
            5 => Scalar::I32,
            6 => Scalar::U32,
            7 => Scalar::F32,
            8 => Scalar::F64,
            _ => return None,
        })
    }

    /// The `foxglove.PackedElementField.NumericType` code.
    pub(crate) fn from_foxglove(code: u64) -> Option<Scalar> {
        Some(match code {
            1 => Scalar::U8,
            2 => Scalar::I8,
            3 => Scalar::U16,
            4 => Scalar::I16,
            5 => Scalar::U32,
            6 => Scalar::I32,
            7 => Scalar::F32,
            8 => Scalar::F64,
            _ => return None,
        })
    }

    /// The `foxglove.PackedElementField.NumericType` name (as JSON may spell it).
    pub(crate) fn from_foxglove_name(name: &str) -> Option<Scalar> {
        Some(match name.to_ascii_uppercase().as_str() {
            "UINT8" => Scalar::U8,
            "INT8" => Scalar::I8,
            "UINT16" => Scalar::U16,
            "INT16" => Scalar::I16,
            "UINT32" => Scalar::U32,
            "INT32" => Scalar::I32,
            "FLOAT32" => Scalar::F32,
            "FLOAT64" => Scalar::F64,
            _ => return None,
        })
    }
}

/// Where x, y and z sit in a packed (interleaved) point record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PackedXyz {
    /// Byte offsets of x, y, z inside a record.
    pub offsets: [usize; 3],
    /// Their types.
    pub types: [Scalar; 3],
    /// Byte order of the data.
    pub big_endian: bool,
}

impl PackedXyz {
    /// The end of the furthest coordinate inside a record.
    pub(crate) fn extent(&self) -> usize {
        (0..3)
            .map(|i| self.offsets[i].saturating_add(self.types[i].size()))
            .max()
            .unwrap_or(0)
    }

    /// Reads the point of the record starting at `rec`; `None` if it is short.
    pub(crate) fn read(&self, rec: &[u8]) -> Option<[f64; 3]> {
        let mut p = [0.0; 3];
        for i in 0..3 {
            p[i] = self.types[i].read(rec.get(self.offsets[i]..)?, self.big_endian)?;
        }
        Some(p)
    }
}
