//! The inline binary `DataArray`s of VTK XML files (`format="binary"`, VTK's "File Formats"
//! document, "Binary data"; what meshio writes by default and ParaView's "Data Mode: Binary"):
//! base64 text of a header of `header_type` integers (UInt32 by default, or UInt64) followed by
//! the array's little-endian bytes, the header and the data encoded together or one after the
//! other (each then ends in its own `=` padding).
//!
//! - Uncompressed, the header is one integer, the data's byte count.
//! - With `compressor="vtkZLibDataCompressor"` the header is `[blocks, block size, last block size,
//!   compressed size of each block]` and the data the zlib streams of the blocks one after
//!   another; each is inflated (`miniz_oxide`), never past the bytes the array is expected to hold.
//!
//! Arrays are returned as `f64` whatever their `type` (Float32/64, Int8-64, UInt8-64).

/// How the file's binary arrays are laid out (attributes of `<VTKFile>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub header_u64: bool,
    pub zlib: bool,
}

fn sextet(c: u8) -> Option<u32> {
    match c {
        b'A'..=b'Z' => Some((c - b'A') as u32),
        b'a'..=b'z' => Some((c - b'a') as u32 + 26),
        b'0'..=b'9' => Some((c - b'0') as u32 + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    }
}

/// Standard base64 of whole 4-character groups (the last may carry `=` padding).
fn decode_chunk(chunk: &[u8], out: &mut Vec<u8>) -> Result<(), String> {
    if !chunk.len().is_multiple_of(4) {
        return Err(format!(
            "a base64 run of {} characters, not a multiple of 4",
            chunk.len()
        ));
    }
    for group in chunk.chunks_exact(4) {
        let pad = group.iter().rev().take_while(|&&c| c == b'=').count();
        if pad > 2 {
            return Err("a base64 group of padding only".into());
        }
        let mut v = 0u32;
        for &c in &group[..4 - pad] {
            v = (v << 6) | sextet(c).ok_or_else(|| format!("'{}' is not base64", c as char))?;
        }
        v <<= 6 * pad as u32;
        let bytes = [(v >> 16) as u8, (v >> 8) as u8, v as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    Ok(())
}

/// The bytes of base64 text that may be several encodings one after another.
pub fn base64_runs(text: &str) -> Result<Vec<u8>, String> {
    let clean: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(clean.len() / 4 * 3);
    let mut start = 0;
    while start < clean.len() {
        // A run ends after its padding (or at the end of the text).
        let mut end = clean[start..]
            .iter()
            .position(|&c| c == b'=')
            .map_or(clean.len(), |p| start + p);
        while end < clean.len() && clean[end] == b'=' {
            end += 1;
        }
        decode_chunk(&clean[start..end], &mut out)?;
        start = end;
    }
    Ok(out)
}

/// Reads one little-endian value.
type Decoder = fn(&[u8]) -> f64;

/// The byte size and decoder of a VTK scalar type.
fn scalar(kind: &str) -> Option<(usize, Decoder)> {
    fn arr<const N: usize>(b: &[u8]) -> [u8; N] {
        b.try_into().expect("sized chunk")
    }
    Some(match kind {
        "Float64" => (8, |b| f64::from_le_bytes(arr(b))),
        "Float32" => (4, |b| f32::from_le_bytes(arr(b)) as f64),
        "Int64" => (8, |b| i64::from_le_bytes(arr(b)) as f64),
        "UInt64" => (8, |b| u64::from_le_bytes(arr(b)) as f64),
        "Int32" => (4, |b| i32::from_le_bytes(arr(b)) as f64),
        "UInt32" => (4, |b| u32::from_le_bytes(arr(b)) as f64),
        "Int16" => (2, |b| i16::from_le_bytes(arr(b)) as f64),
        "UInt16" => (2, |b| u16::from_le_bytes(arr(b)) as f64),
        "Int8" => (1, |b| b[0] as i8 as f64),
        "UInt8" => (1, |b| b[0] as f64),
        _ => return None,
    })
}

/// The values of a binary array of `kind` expected to hold `expected` values; `Err` says why not.
pub fn decode(text: &str, kind: &str, expected: usize, layout: Layout) -> Result<Vec<f64>, String> {
    let (size, read) = scalar(kind).ok_or_else(|| {
        format!("type=\"{kind}\" is not a VTK scalar type (Float32/64, Int8-64, UInt8-64)")
    })?;
    let want = expected
        .checked_mul(size)
        .ok_or("an array too large to hold")?;
    let bytes = base64_runs(text)?;
    let h = if layout.header_u64 { 8 } else { 4 };
    let int_at = |i: usize| -> Result<usize, String> {
        let b = bytes
            .get(i * h..(i + 1) * h)
            .ok_or("the binary header is cut short")?;
        Ok(if h == 8 {
            u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize
        } else {
            u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize
        })
    };
    let data = if layout.zlib {
        let blocks = int_at(0)?;
        if blocks > bytes.len() {
            return Err(format!("the header gives {blocks} blocks"));
        }
        let mut at = (3 + blocks) * h;
        let mut data = Vec::with_capacity(want);
        for k in 0..blocks {
            let n = int_at(3 + k)?;
            let block = bytes
                .get(at..at.saturating_add(n))
                .ok_or("a compressed block runs past the data")?;
            let room = want.saturating_sub(data.len()).max(1);
            let inflated = miniz_oxide::inflate::decompress_to_vec_zlib_with_limit(block, room)
                .map_err(|e| format!("a zlib block does not inflate ({:?})", e.status))?;
            data.extend_from_slice(&inflated);
            at += n;
        }
        data
    } else {
        let n = int_at(0)?;
        bytes
            .get(h..h.saturating_add(n))
            .ok_or("the data is shorter than its header says")?
            .to_vec()
    };
    if data.len() != want {
        return Err(format!(
            "{} bytes of {kind}, expected {expected} values ({want} bytes)",
            data.len()
        ));
    }
    Ok(data.chunks_exact(size).map(read).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_runs_decode_joint_and_separate_encodings() {
        // "Man" and "Ma" encoded apart, then together with a third byte.
        assert_eq!(base64_runs("TWFu TWE=").unwrap(), b"ManMa");
        assert_eq!(base64_runs("TWE=TWFu").unwrap(), b"MaMan");
        assert!(base64_runs("TWF").is_err());
        assert!(base64_runs("TW!u").is_err());
    }

    #[test]
    fn uncompressed_and_zlib_arrays_decode() {
        let values = [1.5f64, -2.0, 1e-300];
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let encode = |bytes: &[u8]| -> String {
            const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
            let mut s = String::new();
            for c in bytes.chunks(3) {
                let v = (c[0] as u32) << 16
                    | (*c.get(1).unwrap_or(&0) as u32) << 8
                    | *c.get(2).unwrap_or(&0) as u32;
                for k in 0..4 {
                    if k <= c.len() {
                        s.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
                    } else {
                        s.push('=');
                    }
                }
            }
            s
        };
        let mut raw = (data.len() as u32).to_le_bytes().to_vec();
        raw.extend(&data);
        let plain = Layout {
            header_u64: false,
            zlib: false,
        };
        assert_eq!(decode(&encode(&raw), "Float64", 3, plain).unwrap(), values);
        assert!(decode(&encode(&raw), "Float64", 4, plain).is_err());
        let packed = miniz_oxide::deflate::compress_to_vec_zlib(&data, 6);
        let header: Vec<u8> = [
            1u64,
            data.len() as u64,
            data.len() as u64,
            packed.len() as u64,
        ]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
        let zlib = Layout {
            header_u64: true,
            zlib: true,
        };
        let text = encode(&header) + &encode(&packed);
        assert_eq!(decode(&text, "Float64", 3, zlib).unwrap(), values);
        // A block that would inflate past the expected bytes is refused, not allocated.
        assert!(decode(&text, "Float64", 2, zlib).is_err());
    }
}
