//! Points and tracts as plain CSV, the form spreadsheets, MATLAB (`readmatrix`) and pandas read:
//!
//! - points: rows `x,y,z` in mm (tract seeds, surface samples), one header row allowed;
//! - tracts: rows `tract,x,y,z` (the tract's index, then one of its points), points in order,
//!   tracts numbered 0, 1, 2, ... in the order they first appear, one header row allowed.
//!
//! Numbers are written with the shortest decimals that read back to the same `f64`, so a file
//! written here reads back bit for bit. A row that is not numbers (past the header), a value that
//! is not finite and a tract numbered out of order are refused with the file and the line.

use super::{FormatError, Polyline};
use nalgebra::Vector3;
use std::fmt::Write;

/// Points as CSV rows `x_mm,y_mm,z_mm` with a header.
pub fn write_points(points: &[Vector3<f64>]) -> String {
    let mut s = String::from("x_mm,y_mm,z_mm\n");
    for p in points {
        let _ = writeln!(s, "{:?},{:?},{:?}", p.x, p.y, p.z);
    }
    s
}

/// Tracts as CSV rows `tract,x_mm,y_mm,z_mm` with a header.
pub fn write_tracts(tracts: &[Polyline]) -> String {
    let mut s = String::from("tract,x_mm,y_mm,z_mm\n");
    for (i, t) in tracts.iter().enumerate() {
        for p in t {
            let _ = writeln!(s, "{i},{:?},{:?},{:?}", p.x, p.y, p.z);
        }
    }
    s
}

/// The numeric rows of a CSV with `columns` columns (line number, values); the first line may be
/// a header.
pub(crate) fn numeric_rows(
    text: &str,
    file: &str,
    columns: usize,
    expected: &str,
) -> Result<Vec<(usize, Vec<f64>)>, FormatError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let values: Option<Vec<f64>> = line.split(',').map(|c| c.trim().parse().ok()).collect();
        match values {
            Some(v) if v.len() == columns && v.iter().all(|x| x.is_finite()) => {
                out.push((i + 1, v))
            }
            _ if i == 0 => {} // a header
            _ => {
                return Err(FormatError::syntax(
                    file,
                    i + 1,
                    format!("expected {expected}, found '{}'", crate::quote::clip(line)),
                ))
            }
        }
    }
    Ok(out)
}

/// Reads points (`x,y,z` rows, mm); an empty file is refused.
pub fn parse_points(text: &str, file: &str) -> Result<Vec<Vector3<f64>>, FormatError> {
    let points: Vec<Vector3<f64>> = numeric_rows(text, file, 3, "three finite numbers x,y,z (mm)")?
        .into_iter()
        .map(|(_, v)| Vector3::new(v[0], v[1], v[2]))
        .collect();
    if points.is_empty() {
        return Err(FormatError::syntax(
            file,
            0,
            "no points: expected rows x,y,z in mm",
        ));
    }
    Ok(points)
}

/// Reads tracts (`tract,x,y,z` rows, mm); an empty file is refused.
pub fn parse_tracts(text: &str, file: &str) -> Result<Vec<Polyline>, FormatError> {
    let mut tracts: Vec<Polyline> = Vec::new();
    let expected = "four finite numbers tract,x,y,z (tract index, then mm)";
    for (line, v) in numeric_rows(text, file, 4, expected)? {
        let index = v[0];
        let next = tracts.len() as f64;
        let current = next - 1.0;
        if index == next {
            tracts.push(Vec::new());
        } else if index != current {
            return Err(FormatError::syntax(
                file,
                line,
                format!(
                    "tract {index} out of order: expected {} (the current tract) or {next} (the next)",
                    current.max(0.0)
                ),
            ));
        }
        tracts
            .last_mut()
            .expect("a tract was started")
            .push(Vector3::new(v[1], v[2], v[3]));
    }
    if tracts.is_empty() {
        return Err(FormatError::syntax(
            file,
            0,
            "no tracts: expected rows tract,x,y,z",
        ));
    }
    Ok(tracts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_tracts_read_back_bit_for_bit() {
        let p = vec![
            Vector3::new(0.1, -2.0 / 3.0, 1e-300),
            Vector3::new(12.5, 7.0, -0.0),
        ];
        assert_eq!(parse_points(&write_points(&p), "p.csv").unwrap(), p);
        let t = vec![p.clone(), vec![Vector3::new(1.0, 2.0, 3.0); 2]];
        assert_eq!(parse_tracts(&write_tracts(&t), "t.csv").unwrap(), t);
    }

    #[test]
    fn bad_rows_are_named_by_line() {
        let e = parse_points("x,y,z\n1,2,3\n1,2\n", "p.csv").unwrap_err();
        assert!(e.to_string().starts_with("p.csv:3: expected three"), "{e}");
        let e = parse_points("1,2,NaN\n", "p.csv").unwrap_err();
        assert!(e.to_string().contains("no points"), "{e}");
        let e = parse_tracts("0,1,2,3\n2,1,2,3\n", "t.csv").unwrap_err();
        assert!(
            e.to_string().starts_with("t.csv:2: tract 2 out of order"),
            "{e}"
        );
        assert!(parse_tracts("tract,x,y,z\n", "t.csv").is_err());
    }
}
