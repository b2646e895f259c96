//! Tracts as a legacy VTK polydata file (VTK's "File Formats" document, simple legacy format,
//! `DATASET POLYDATA` with `POINTS` and `LINES`), ASCII, in double precision so that a written
//! file reads back to the same numbers (ParaView reads it).

use super::{FormatError, Polyline};
use nalgebra::Vector3;
use std::fmt::Write;

/// Tracts as a legacy VTK polydata file of polylines.
pub fn write(title: &str, tracts: &[Vec<Vector3<f64>>]) -> String {
    let n: usize = tracts.iter().map(Vec::len).sum();
    let mut s = format!(
        "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\nPOINTS {n} double\n"
    );
    for p in tracts.iter().flatten() {
        let _ = writeln!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "LINES {} {}", tracts.len(), n + tracts.len());
    let mut k = 0;
    for t in tracts {
        let _ = write!(s, "{}", t.len());
        for _ in t {
            let _ = write!(s, " {k}");
            k += 1;
        }
        s.push('\n');
    }
    s
}

/// Reads the polylines of an ASCII legacy polydata file (its `POINTS` and `LINES`; other
/// sections are ignored).
pub fn parse(text: &str, file: &str) -> Result<Vec<Polyline>, FormatError> {
    let err = |line: usize, m: String| FormatError::syntax(file, line, m);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let Some((_, first)) = lines.next() else {
        return Err(err(
            1,
            "an empty file: expected '# vtk DataFile Version ...'".into(),
        ));
    };
    if !first.starts_with("# vtk DataFile") {
        return Err(err(
            1,
            "expected '# vtk DataFile Version ...' on the first line".into(),
        ));
    }
    lines.next();
    match lines.next() {
        Some((_, l)) if l.trim() == "ASCII" => {}
        Some((n, _)) => {
            return Err(err(
                n,
                "expected ASCII (a binary legacy file is not read; save as ASCII)".into(),
            ))
        }
        None => return Err(err(3, "the file ends before its format line".into())),
    }
    // The rest as tokens with their lines.
    let tokens: Vec<(usize, &str)> = lines
        .flat_map(|(n, l)| l.split_whitespace().map(move |t| (n, t)))
        .collect();
    let mut at = 0;
    let mut points: Vec<Vector3<f64>> = Vec::new();
    let mut tracts = Vec::new();
    let mut seen_polydata = false;
    let number = |at: usize, what: &str| -> Result<f64, FormatError> {
        let Some(&(n, t)) = tokens.get(at) else {
            return Err(err(0, format!("the file ends where {what} was expected")));
        };
        t.parse::<f64>().map_err(|_| {
            err(
                n,
                format!("'{}' found, expected {what}", crate::quote::clip(t)),
            )
        })
    };
    while at < tokens.len() {
        let (n, word) = tokens[at];
        match word {
            "DATASET" => {
                if tokens.get(at + 1).map(|t| t.1) != Some("POLYDATA") {
                    return Err(err(n, "expected DATASET POLYDATA".into()));
                }
                seen_polydata = true;
                at += 2;
            }
            "POINTS" => {
                let count = number(at + 1, "the number of points")? as usize;
                at += 3;
                points.reserve(count.min(1 << 24));
                for _ in 0..count {
                    points.push(Vector3::new(
                        number(at, "x")?,
                        number(at + 1, "y")?,
                        number(at + 2, "z")?,
                    ));
                    at += 3;
                }
            }
            "LINES" => {
                let count = number(at + 1, "the number of lines")? as usize;
                at += 3;
                for _ in 0..count {
                    let len = number(at, "the number of points of a line")? as usize;
                    at += 1;
                    let mut t = Vec::with_capacity(len.min(1 << 20));
                    for _ in 0..len {
                        let line = tokens.get(at).map_or(0, |t| t.0);
                        let i = number(at, "a point index")? as usize;
                        let Some(p) = points.get(i) else {
                            return Err(err(
                                line,
                                format!("point index {i} is beyond the {} points", points.len()),
                            ));
                        };
                        t.push(*p);
                        at += 1;
                    }
                    tracts.push(t);
                }
            }
            _ => at += 1,
        }
    }
    if !seen_polydata {
        return Err(err(
            0,
            "no DATASET POLYDATA: expected tracts as polylines".into(),
        ));
    }
    Ok(tracts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_tracts_read_back_exactly() {
        let tracts = vec![
            vec![
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(1.0 / 3.0, -2.5e-7, 9.0),
            ],
            vec![Vector3::new(5.0, 6.0, 7.0); 3],
        ];
        let back = parse(&write("t", &tracts), "t.vtk").unwrap();
        assert_eq!(back, tracts);
        let bad = write("t", &tracts).replace("LINES 2 7\n2 0 1", "LINES 2 7\n2 0 9");
        let e = parse(&bad, "t.vtk").unwrap_err().to_string();
        assert!(e.contains("point index 9 is beyond the 5 points"), "{e}");
    }
}
