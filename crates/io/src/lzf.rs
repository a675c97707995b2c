//! LZF (liblzf) decompression, as PCL's `binary_compressed` uses, and a small
//! compressor for writing such files.

/// Why LZF data could not be decompressed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum LzfError {
    /// The input ends inside a token.
    Truncated,
    /// A back reference points before the start of the output.
    BadReference,
    /// The output would be longer than announced.
    TooLong,
    /// The output is shorter than announced.
    TooShort,
}

impl std::fmt::Display for LzfError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LzfError::Truncated => "LZF data ends inside a token",
            LzfError::BadReference => "LZF back reference before the start of the output",
            LzfError::TooLong => "LZF data decompresses to more than the announced size",
            LzfError::TooShort => "LZF data decompresses to less than the announced size",
        })
    }
}

/// Decompresses `input` into exactly `expected` bytes.
///
/// The output buffer grows with the data actually produced (one LZF input byte
/// yields at most 88 output bytes), so a lying `expected` costs no memory.
pub(crate) fn decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, LzfError> {
    let mut out: Vec<u8> = Vec::with_capacity(expected.min(input.len().saturating_mul(88)));
    let mut ip = 0;
    while ip < input.len() {
        let ctrl = usize::from(input[ip]);
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            let lit = input.get(ip..ip + len).ok_or(LzfError::Truncated)?;
            if out.len() + len > expected {
                return Err(LzfError::TooLong);
            }
            out.extend_from_slice(lit);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += usize::from(*input.get(ip).ok_or(LzfError::Truncated)?);
                ip += 1;
            }
            let low = usize::from(*input.get(ip).ok_or(LzfError::Truncated)?);
            ip += 1;
            len += 2;
            let back = ((ctrl & 0x1f) << 8) + low + 1;
            if back > out.len() {
                return Err(LzfError::BadReference);
            }
            if out.len() + len > expected {
                return Err(LzfError::TooLong);
            }
            let start = out.len() - back;
            // Overlapping copies repeat the pattern, byte by byte.
            for k in 0..len {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected {
        return Err(LzfError::TooShort);
    }
    Ok(out)
}

/// Compresses `input` (greedy, hash of three bytes), output readable by liblzf.
pub(crate) fn compress(input: &[u8]) -> Vec<u8> {
    const HASH_BITS: u32 = 14;
    const MAX_OFF: usize = 1 << 13;
    const MAX_LEN: usize = 264;
    let mut table = vec![usize::MAX; 1 << HASH_BITS];
    let hash = |b: &[u8]| -> usize {
        let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        (v.wrapping_mul(2_654_435_761) >> (32 - HASH_BITS)) as usize
    };
    let mut out = Vec::with_capacity(input.len() + input.len() / 32 + 1);
    let mut lit_start = 0;
    let flush = |out: &mut Vec<u8>, lits: &[u8]| {
        for run in lits.chunks(32) {
            out.push((run.len() - 1) as u8);
            out.extend_from_slice(run);
        }
    };
    let mut i = 0;
    while i < input.len() {
        if i + 3 <= input.len() {
            let h = hash(&input[i..]);
            let cand = table[h];
            table[h] = i;
            if cand != usize::MAX && i - cand <= MAX_OFF && input[cand..cand + 3] == input[i..i + 3]
            {
                let mut len = 3;
                while i + len < input.len() && len < MAX_LEN && input[cand + len] == input[i + len]
                {
                    len += 1;
                }
                flush(&mut out, &input[lit_start..i]);
                let off = i - cand - 1;
                let l = len - 2;
                if l < 7 {
                    out.push(((l << 5) | (off >> 8)) as u8);
                } else {
                    out.push(((7 << 5) | (off >> 8)) as u8);
                    out.push((l - 7) as u8);
                }
                out.push((off & 0xff) as u8);
                for k in i + 1..(i + len).min(input.len().saturating_sub(2)) {
                    table[hash(&input[k..])] = k;
                }
                i += len;
                lit_start = i;
                continue;
            }
        }
        i += 1;
    }
    flush(&mut out, &input[lit_start..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_repetitive_and_random() {
        let mut data: Vec<u8> = Vec::new();
        for k in 0..5000u32 {
            data.extend_from_slice(&(k / 7).to_le_bytes());
        }
        data.extend(std::iter::repeat_n(0xab, 1000));
        let mut x = 12345u32;
        for _ in 0..3000 {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            data.push((x >> 16) as u8);
        }
        let c = compress(&data);
        assert!(c.len() < data.len());
        assert_eq!(decompress(&c, data.len()).as_deref(), Ok(&data[..]));
        assert_eq!(decompress(&c, data.len() - 1), Err(LzfError::TooLong));
        assert_eq!(decompress(&c, data.len() + 1), Err(LzfError::TooShort));
    }

    #[test]
    fn hand_made_tokens() {
        // literal "ab", then a back reference of length 5 at distance 2: "ababa".
        let c = [1, b'a', b'b', (3 << 5), 1];
        assert_eq!(decompress(&c, 7).as_deref(), Ok(&b"abababa"[..]));
        // long back reference: len code 7 + extra 10 + 2 = 19 of the previous byte.
        let c = [0, b'z', (7 << 5), 10, 0];
        assert_eq!(decompress(&c, 20).unwrap(), vec![b'z'; 20]);
    }

    #[test]
    fn bad_inputs() {
        assert_eq!(decompress(&[5, 1, 2], 6), Err(LzfError::Truncated));
        assert_eq!(decompress(&[(1 << 5), 0], 3), Err(LzfError::BadReference));
        assert_eq!(decompress(&[0, 1, (7 << 5)], 300), Err(LzfError::Truncated));
        assert_eq!(decompress(&[], 0), Ok(vec![]));
        assert_eq!(decompress(&[], 1), Err(LzfError::TooShort));
        for n in 0..=4 {
            let c = compress(&b"abcabcabcabc"[..n]);
            assert_eq!(decompress(&c, n).as_deref(), Ok(&b"abcabcabcabc"[..n]));
        }
    }
}
