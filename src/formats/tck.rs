//! MRtrix's tracks format `.tck` (MRtrix 3 documentation, "Tracks file format (.tck)"): a text
//! header that starts `mrtrix tracks`, holds `key: value` lines (`datatype`, `count`,
//! `file: . OFFSET`) and ends `END`, then from byte `OFFSET` the points of every track as
//! triplets of the declared type (written as `Float32LE`), each track closed by a NaN triplet and
//! the file by an Inf triplet. Coordinates are the mesh's, mm (MRtrix's scanner space).

use super::{FormatError, Polyline};
use nalgebra::Vector3;

/// The `.tck` bytes of `tracts` (float32, little endian).
pub fn write(tracts: &[Polyline]) -> Vec<u8> {
    let head = |offset: usize| {
        format!(
            "mrtrix tracks\ndatatype: Float32LE\ncount: {}\nfile: . {offset}\nEND\n",
            tracts.len()
        )
    };
    // The offset counts its own digits: settle it, then pad the header with zeros to it.
    let mut offset = head(0).len();
    while head(offset).len() > offset {
        offset = head(offset).len();
    }
    let offset = offset.div_ceil(4) * 4;
    let mut bytes = head(offset).into_bytes();
    bytes.resize(offset, 0);
    let mut triplet = |v: [f32; 3]| {
        for c in v {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    };
    for t in tracts {
        for p in t {
            triplet([p.x as f32, p.y as f32, p.z as f32]);
        }
        triplet([f32::NAN; 3]);
    }
    triplet([f32::INFINITY; 3]);
    bytes
}

/// Reads the tracks of a `.tck` file (Float32 or Float64, either byte order).
pub fn parse(bytes: &[u8], file: &str) -> Result<Vec<Polyline>, FormatError> {
    let err = |line: usize, m: &str| FormatError::syntax(file, line, m.to_string());
    if !bytes.starts_with(b"mrtrix tracks") {
        return Err(err(
            1,
            "expected 'mrtrix tracks' on the first line (an MRtrix .tck file)",
        ));
    }
    let end = bytes
        .windows(4)
        .position(|w| w == b"END\n")
        .ok_or_else(|| err(0, "the header has no END line"))?;
    let header =
        std::str::from_utf8(&bytes[..end]).map_err(|_| err(0, "the header is not text"))?;
    let (mut datatype, mut offset) = (None, None);
    for (i, line) in header.lines().enumerate().skip(1) {
        let Some((key, value)) = line.split_once(':') else {
            return Err(err(i + 1, "expected 'key: value'"));
        };
        match key.trim() {
            "datatype" => datatype = Some((i + 1, value.trim().to_string())),
            "file" => {
                let v = value.trim();
                let Some(n) = v
                    .strip_prefix(". ")
                    .and_then(|n| n.trim().parse::<usize>().ok())
                else {
                    return Err(err(
                        i + 1,
                        "expected 'file: . OFFSET' (the data in this file)",
                    ));
                };
                offset = Some(n);
            }
            _ => {}
        }
    }
    let (line, datatype) = datatype.ok_or_else(|| err(0, "no datatype line"))?;
    let (size, little) = match datatype.as_str() {
        "Float32LE" => (4, true),
        "Float32BE" => (4, false),
        "Float64LE" => (8, true),
        "Float64BE" => (8, false),
        _ => {
            return Err(err(
                line,
                "datatype must be Float32LE, Float32BE, Float64LE or Float64BE",
            ))
        }
    };
    let offset = offset.ok_or_else(|| err(0, "no 'file: . OFFSET' line"))?;
    if offset > bytes.len() || offset < end + 4 {
        return Err(err(
            0,
            "the data offset lies outside the file or inside its header",
        ));
    }
    let value = |b: &[u8]| -> f64 {
        match (size, little) {
            (4, true) => f32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64,
            (4, false) => f32::from_be_bytes(b.try_into().unwrap_or([0; 4])) as f64,
            (_, true) => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
            (_, false) => f64::from_be_bytes(b.try_into().unwrap_or([0; 8])),
        }
    };
    let mut tracts = Vec::new();
    let mut current = Vec::new();
    for chunk in bytes[offset..].chunks_exact(3 * size) {
        let p = Vector3::new(
            value(&chunk[..size]),
            value(&chunk[size..2 * size]),
            value(&chunk[2 * size..]),
        );
        if p.x.is_nan() && p.y.is_nan() && p.z.is_nan() {
            tracts.push(std::mem::take(&mut current));
        } else if p.iter().all(|c| c.is_infinite()) {
            break;
        } else {
            current.push(p);
        }
    }
    if !current.is_empty() {
        return Err(err(
            0,
            "the last track is not closed by a NaN triplet (a truncated file?)",
        ));
    }
    Ok(tracts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_byte_layout_is_mrtrix_s() {
        let t = vec![vec![
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(4.0, 5.5, -6.0),
        ]];
        let bytes = write(&t);
        let text = String::from_utf8_lossy(&bytes[..60]);
        assert!(
            text.starts_with("mrtrix tracks\ndatatype: Float32LE\ncount: 1\nfile: . 60\nEND\n"),
            "{text}"
        );
        assert_eq!(bytes.len(), 60 + 4 * 3 * 4);
        assert_eq!(&bytes[60..64], &1.0f32.to_le_bytes());
        assert!(f32::from_le_bytes(bytes[84..88].try_into().unwrap()).is_nan());
        assert!(f32::from_le_bytes(bytes[96..100].try_into().unwrap()).is_infinite());
        assert_eq!(parse(&bytes, "t.tck").unwrap(), t);
        let e = parse(&bytes[..90], "t.tck").unwrap_err().to_string();
        assert!(e.contains("not closed"), "{e}");
    }
}
