//! STL surfaces (the 3D Systems format as every mesh tool writes it): binary (an 80-byte header, a
//! `u32` triangle count, then per triangle a normal and three vertices as little-endian `f32` and a
//! 2-byte attribute) and ASCII (`solid`, `facet normal`, `outer loop`, three `vertex` lines,
//! `endloop`, `endfacet`, `endsolid`). The writers serve the chapter 4 exports; the reader checks
//! what a surface must be to bound a region: not empty, finite, and, when asked, closed (every edge
//! shared by exactly two triangles once equal vertices are merged).

use super::FormatError;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// A triangle's three vertices, mm.
pub type Triangle = [Vector3<f64>; 3];

/// Writes triangles as an ASCII STL solid named `name` (facet normals from the vertex order).
pub fn write_stl_ascii(
    out: &mut impl Write,
    name: &str,
    triangles: &[[Vector3<f64>; 3]],
) -> io::Result<()> {
    writeln!(out, "solid {name}")?;
    for [a, b, c] in triangles {
        let n = (b - a).cross(&(c - a));
        let n = if n.norm() > 0.0 { n.normalize() } else { n };
        writeln!(out, "  facet normal {:e} {:e} {:e}", n.x, n.y, n.z)?;
        writeln!(out, "    outer loop")?;
        for p in [a, b, c] {
            writeln!(out, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z)?;
        }
        writeln!(out, "    endloop")?;
        writeln!(out, "  endfacet")?;
    }
    writeln!(out, "endsolid {name}")
}

/// Writes triangles as a binary STL (80-byte header, count, 50 bytes per facet, f32 little endian).
pub fn write_stl_binary(
    out: &mut impl Write,
    header: &str,
    triangles: &[[Vector3<f64>; 3]],
) -> io::Result<()> {
    let mut head = [0u8; 80];
    for (h, b) in head.iter_mut().zip(header.bytes()) {
        *h = b;
    }
    out.write_all(&head)?;
    let count = u32::try_from(triangles.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "too many triangles for STL"))?;
    out.write_all(&count.to_le_bytes())?;
    for [a, b, c] in triangles {
        let n = (b - a).cross(&(c - a));
        let n = if n.norm() > 0.0 { n.normalize() } else { n };
        for v in [n, *a, *b, *c] {
            for x in v.iter() {
                out.write_all(&(*x as f32).to_le_bytes())?;
            }
        }
        out.write_all(&[0, 0])?;
    }
    Ok(())
}

/// Reads an STL file's triangles (binary or ASCII, told apart by the size a binary file of its
/// count must have).
pub fn parse(bytes: &[u8], file: &str) -> Result<Vec<Triangle>, FormatError> {
    let err = |line: usize, m: String| FormatError::syntax(file, line, m);
    if bytes.is_empty() {
        return Err(err(
            0,
            "the file is empty: expected a binary or ASCII STL".into(),
        ));
    }
    let binary_count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize);
    let triangles: Vec<Triangle> = match binary_count {
        Some(n) if bytes.len() == 84 + 50 * n => {
            let f = |at: usize| {
                f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as f64
            };
            (0..n)
                .map(|t| {
                    let base = 84 + 50 * t + 12;
                    [0, 1, 2].map(|v| {
                        let at = base + 12 * v;
                        Vector3::new(f(at), f(at + 4), f(at + 8))
                    })
                })
                .collect()
        }
        _ => {
            let text = std::str::from_utf8(bytes).map_err(|_| {
                err(0, format!(
                    "neither a binary STL ({} bytes, not 84 + 50 × its triangle count) nor ASCII text",
                    bytes.len()
                ))
            })?;
            if !text.trim_start().starts_with("solid") {
                return Err(err(1, "an ASCII STL starts with 'solid'; this is neither ASCII nor a binary STL of the size its count gives".into()));
            }
            let mut vertices = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let mut words = line.split_whitespace();
                if words.next() == Some("vertex") {
                    let v: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
                    if v.len() != 3 {
                        return Err(err(i + 1, "expected 'vertex x y z'".into()));
                    }
                    vertices.push((i + 1, Vector3::new(v[0], v[1], v[2])));
                }
            }
            if vertices.len() % 3 != 0 {
                return Err(err(
                    0,
                    format!("{} vertices, not three per facet", vertices.len()),
                ));
            }
            vertices
                .chunks_exact(3)
                .map(|c| [c[0].1, c[1].1, c[2].1])
                .collect()
        }
    };
    if triangles.is_empty() {
        return Err(err(0, "no triangles: expected a surface".into()));
    }
    if let Some(t) = triangles
        .iter()
        .position(|t| t.iter().any(|v| !v.iter().all(|c| c.is_finite())))
    {
        return Err(err(
            0,
            format!("triangle {t} has a coordinate that is not finite"),
        ));
    }
    Ok(triangles)
}

/// The edges used by other than two triangles, once vertices with equal coordinates are merged
/// (0 for a closed surface).
pub fn open_edges(triangles: &[Triangle]) -> usize {
    let key = |v: &Vector3<f64>| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let mut ids: BTreeMap<[u64; 3], usize> = BTreeMap::new();
    let mut edges: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for t in triangles {
        let v = t.map(|p| {
            let n = ids.len();
            *ids.entry(key(&p)).or_insert(n)
        });
        for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    edges.values().filter(|&&n| n != 2).count()
}

/// [`parse`], and the surface must be closed.
pub fn parse_closed(bytes: &[u8], file: &str) -> Result<Vec<Triangle>, FormatError> {
    let triangles = parse(bytes, file)?;
    match open_edges(&triangles) {
        0 => Ok(triangles),
        n => Err(FormatError::syntax(
            file,
            0,
            format!("the surface is not closed: {n} edges are not shared by exactly two triangles (expected a closed surface, for example exported as a solid's boundary)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Vec<Triangle> {
        crate::mesh::samples::box_surface([0.0; 3], [1.0; 3])
    }

    #[test]
    fn binary_and_ascii_read_back_and_closure_is_checked() {
        let cube = cube();
        let (mut binary, mut ascii) = (Vec::new(), Vec::new());
        write_stl_binary(&mut binary, "cube", &cube).unwrap();
        write_stl_ascii(&mut ascii, "cube", &cube).unwrap();
        assert_eq!(binary.len(), 84 + 50 * 12);
        assert_eq!(parse_closed(&binary, "b.stl").unwrap(), cube);
        assert_eq!(parse_closed(&ascii, "a.stl").unwrap(), cube);
        let open = &cube[..11];
        let mut bytes = Vec::new();
        write_stl_binary(&mut bytes, "open", open).unwrap();
        let e = parse_closed(&bytes, "open.stl").unwrap_err().to_string();
        assert!(
            e.contains("open.stl") && e.contains("not closed: 3 edges"),
            "{e}"
        );
        let mut empty = Vec::new();
        write_stl_binary(&mut empty, "none", &[]).unwrap();
        assert!(parse(&empty, "e.stl")
            .unwrap_err()
            .to_string()
            .contains("no triangles"));
        let e = parse(&binary[..500], "cut.stl").unwrap_err().to_string();
        assert!(
            e.contains("neither a binary STL") || e.contains("starts with 'solid'"),
            "{e}"
        );
    }
}
