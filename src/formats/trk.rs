//! TrackVis's `.trk` format, version 2 (the TrackVis file format page; nibabel's `trackvis`
//! reader follows it): a 1000-byte little-endian header (`id_string` "TRACK", `dim`,
//! `voxel_size`, `origin`, scalar and property counts and names, `vox_to_ras`, `voxel_order`,
//! ..., `n_count`, `version` 2, `hdr_size` 1000), then per track an `int32` point count and the
//! points as float32 triplets (no scalars or properties are written).
//!
//! TrackVis points are "voxmm": millimetres from the corner of voxel (0, 0, 0). The writer uses
//! 1 mm voxels over the tracts' bounding box: a point `p` is stored as `p − lo + 0.5` (`lo` the
//! box's lower corner), and `vox_to_ras` is the translation by `lo`, so that
//! `vox_to_ras · (voxmm / voxel_size − 0.5)` (nibabel's rule) gives back `p`: the mesh's
//! coordinates, taken to be RAS mm. The reader applies that rule to any v2 file (and, for
//! version 1 files without `vox_to_ras`, returns voxmm).

use super::{FormatError, Polyline};
use nalgebra::{Matrix4, Vector3, Vector4};

const HEADER: usize = 1000;

/// The `.trk` bytes of `tracts`.
pub fn write(tracts: &[Polyline]) -> Vec<u8> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in tracts.iter().flatten() {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if !lo.x.is_finite() {
        (lo, hi) = (Vector3::zeros(), Vector3::zeros());
    }
    let mut h = vec![0u8; HEADER];
    h[0..5].copy_from_slice(b"TRACK");
    for k in 0..3 {
        let dim = ((hi[k] - lo[k]).ceil() as i64 + 1).clamp(1, i16::MAX as i64) as i16;
        h[6 + 2 * k..8 + 2 * k].copy_from_slice(&dim.to_le_bytes());
        h[12 + 4 * k..16 + 4 * k].copy_from_slice(&1.0f32.to_le_bytes());
    }
    let mut affine = Matrix4::<f64>::identity();
    for k in 0..3 {
        affine[(k, 3)] = lo[k];
    }
    for r in 0..4 {
        for c in 0..4 {
            let at = 440 + 4 * (4 * r + c);
            h[at..at + 4].copy_from_slice(&(affine[(r, c)] as f32).to_le_bytes());
        }
    }
    h[948..951].copy_from_slice(b"RAS");
    h[988..992].copy_from_slice(&(tracts.len() as i32).to_le_bytes());
    h[992..996].copy_from_slice(&2i32.to_le_bytes());
    h[996..1000].copy_from_slice(&(HEADER as i32).to_le_bytes());
    for t in tracts {
        h.extend_from_slice(&(t.len() as i32).to_le_bytes());
        for p in t {
            for k in 0..3 {
                h.extend_from_slice(&((p[k] - lo[k] + 0.5) as f32).to_le_bytes());
            }
        }
    }
    h
}

/// Reads the tracks of a little-endian `.trk` file, in RAS mm (see the module documentation).
pub fn parse(bytes: &[u8], file: &str) -> Result<Vec<Polyline>, FormatError> {
    let err = |m: String| FormatError::syntax(file, 0, m);
    if bytes.len() < HEADER || &bytes[0..5] != b"TRACK" {
        return Err(err(
            "expected a TrackVis .trk file (a 1000-byte header starting 'TRACK')".into(),
        ));
    }
    let i32_at = |at: usize| i32::from_le_bytes(bytes[at..at + 4].try_into().unwrap_or([0; 4]));
    let f32_at =
        |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap_or([0; 4])) as f64;
    if i32_at(996) != HEADER as i32 {
        return Err(err(format!(
            "hdr_size is {}, expected 1000 (a big-endian .trk is not read)",
            i32_at(996)
        )));
    }
    let scalars = i16::from_le_bytes([bytes[36], bytes[37]]).max(0) as usize;
    let properties = i16::from_le_bytes([bytes[238], bytes[239]]).max(0) as usize;
    let voxel: Vec<f64> = (0..3).map(|k| f32_at(12 + 4 * k)).collect();
    let mut affine = Matrix4::<f64>::zeros();
    for r in 0..4 {
        for c in 0..4 {
            affine[(r, c)] = f32_at(440 + 4 * (4 * r + c));
        }
    }
    let to_ras = i32_at(992) >= 2 && affine[(3, 3)] != 0.0 && voxel.iter().all(|v| *v > 0.0);
    let count = i32_at(988);
    let mut at = HEADER;
    let mut tracts = Vec::new();
    while at < bytes.len() {
        if at + 4 > bytes.len() {
            return Err(err(format!(
                "the file ends inside track {}'s point count",
                tracts.len()
            )));
        }
        let n = i32_at(at);
        at += 4;
        let per = 3 + scalars;
        let need = usize::try_from(n)
            .ok()
            .map(|n| n * per * 4 + properties * 4);
        let Some(need) = need.filter(|need| at + need <= bytes.len()) else {
            return Err(err(format!(
                "track {} claims {n} points, more than the file holds",
                tracts.len()
            )));
        };
        let mut t = Vec::with_capacity(n as usize);
        for i in 0..n as usize {
            let b = at + i * per * 4;
            let v = Vector3::new(f32_at(b), f32_at(b + 4), f32_at(b + 8));
            t.push(if to_ras {
                let vox = Vector4::new(
                    v.x / voxel[0] - 0.5,
                    v.y / voxel[1] - 0.5,
                    v.z / voxel[2] - 0.5,
                    1.0,
                );
                (affine * vox).xyz()
            } else {
                v
            });
        }
        at += need;
        tracts.push(t);
    }
    if count > 0 && count as usize != tracts.len() {
        return Err(err(format!(
            "n_count is {count} but {} tracks were read",
            tracts.len()
        )));
    }
    Ok(tracts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_trackvis_v2_and_points_come_back_in_mm() {
        let t = vec![
            vec![Vector3::new(-10.0, 2.0, 30.0), Vector3::new(4.0, 5.5, 36.0)],
            vec![Vector3::new(0.0, 0.0, 31.0)],
        ];
        let bytes = write(&t);
        assert_eq!(bytes.len(), 1000 + 4 + 24 + 4 + 12);
        assert_eq!(&bytes[0..6], b"TRACK\0");
        assert_eq!(i16::from_le_bytes([bytes[6], bytes[7]]), 15);
        assert_eq!(i32::from_le_bytes(bytes[992..996].try_into().unwrap()), 2);
        assert_eq!(i32::from_le_bytes(bytes[1000..1004].try_into().unwrap()), 2);
        // voxmm of the first point: p − lo + 0.5 = (0.5, 0.5, 0.5).
        assert_eq!(
            f32::from_le_bytes(bytes[1004..1008].try_into().unwrap()),
            0.5
        );
        let back = parse(&bytes, "t.trk").unwrap();
        for (a, b) in back.iter().flatten().zip(t.iter().flatten()) {
            assert!((a - b).norm() < 1e-5, "{a} {b}");
        }
        let e = parse(&bytes[..1010], "t.trk").unwrap_err().to_string();
        assert!(e.contains("more than the file holds"), "{e}");
    }
}
