//! A volume mesh (and a nodal displacement) from a legacy VTK file, `DATASET UNSTRUCTURED_GRID`,
//! ASCII (VTK's "File Formats" document, "Simple Legacy Formats"; what meshio writes with
//! `binary=False`), versions up to 4.2 (`CELLS n size` with a count before each cell's points) and
//! 5.1 (`CELLS n+1 size` then `OFFSETS` and `CONNECTIVITY`). Cell and point data are read from
//! `SCALARS`, `VECTORS`, `NORMALS`, `TENSORS` and `FIELD` arrays; the cells become a mesh as the
//! XML reader makes them (`vtk_cells`): the cell data of `vtk_cells::LABEL_ARRAYS` labels regions
//! and surfaces, and the point vectors `displacement` are the displacement. A BINARY file, another
//! dataset and other attribute kinds are refused with that reason.

use super::{vtk_cells, FormatError, VolumeMesh};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// The whitespace-separated words of the text with their line numbers.
struct Words<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
    file: &'a str,
}

impl<'a> Words<'a> {
    fn new(text: &'a str, file: &'a str) -> Words<'a> {
        let words = text
            .lines()
            .enumerate()
            .skip(4)
            .flat_map(|(i, l)| l.split_whitespace().map(move |w| (i + 1, w)))
            .collect();
        Words { words, at: 0, file }
    }

    fn line(&self) -> usize {
        self.words
            .get(self.at.min(self.words.len().saturating_sub(1)))
            .map_or(0, |w| w.0)
    }

    fn err<T>(&self, m: impl Into<String>) -> Result<T, FormatError> {
        Err(FormatError::syntax(self.file, self.line(), m))
    }

    fn next(&mut self, what: &str) -> Result<&'a str, FormatError> {
        match self.words.get(self.at) {
            Some(&(_, w)) => {
                self.at += 1;
                Ok(w)
            }
            None => self.err(format!("the file ends where {what} was expected")),
        }
    }

    fn peek(&self) -> Option<&'a str> {
        self.words.get(self.at).map(|w| w.1)
    }

    fn count(&mut self, what: &str) -> Result<usize, FormatError> {
        let w = self.next(what)?;
        match w.parse::<usize>() {
            Ok(n) if n <= self.words.len() => Ok(n),
            _ => self.err(format!(
                "{what}: '{}' is not a count the file can hold",
                crate::quote::clip(w)
            )),
        }
    }

    /// `n` finite numbers.
    fn numbers(&mut self, n: usize, what: &str) -> Result<Vec<f64>, FormatError> {
        if n > self.words.len() - self.at.min(self.words.len()) {
            return self.err(format!("{what}: {n} numbers expected, the file ends first"));
        }
        (0..n)
            .map(|_| {
                let w = self.next(what)?;
                match w.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => self.err(format!(
                        "{what}: '{}' is not a finite number",
                        crate::quote::clip(w)
                    )),
                }
            })
            .collect()
    }
}

/// A grid's mesh parts before they are assembled.
struct Grid {
    nodes: Vec<Vector3<f64>>,
    types: Vec<f64>,
    ends: Vec<usize>,
    ids: Vec<f64>,
    cell_data: BTreeMap<String, Vec<f64>>,
    point_vectors: BTreeMap<String, Vec<Vector3<f64>>>,
}

/// Reads the attribute arrays of one `POINT_DATA` / `CELL_DATA` section of `n` tuples.
fn attributes(
    w: &mut Words,
    n: usize,
    scalars: &mut BTreeMap<String, Vec<f64>>,
    vectors: &mut BTreeMap<String, Vec<Vector3<f64>>>,
) -> Result<(), FormatError> {
    let as_vectors = |v: Vec<f64>| -> Vec<Vector3<f64>> {
        v.chunks_exact(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect()
    };
    while let Some(kind) = w.peek() {
        match kind {
            "POINT_DATA" | "CELL_DATA" => return Ok(()),
            "SCALARS" => {
                w.next("SCALARS")?;
                let name = w.next("the array name")?.to_string();
                w.next("the data type")?;
                let comps = match w.peek() {
                    Some(p) if p.parse::<usize>().is_ok() => w.count("the components")?,
                    _ => 1,
                };
                if w.peek() == Some("LOOKUP_TABLE") {
                    w.next("LOOKUP_TABLE")?;
                    w.next("the table name")?;
                }
                let v = w.numbers(n * comps, &format!("SCALARS {name}"))?;
                if comps == 1 {
                    scalars.insert(name, v);
                }
            }
            "VECTORS" | "NORMALS" | "TENSORS" => {
                let per = if kind == "TENSORS" { 9 } else { 3 };
                w.next(kind)?;
                let name = w.next("the array name")?.to_string();
                w.next("the data type")?;
                let v = w.numbers(n * per, &format!("{kind} {name}"))?;
                if per == 3 {
                    vectors.insert(name, as_vectors(v));
                }
            }
            "FIELD" => {
                w.next("FIELD")?;
                w.next("the field name")?;
                let arrays = w.count("the number of arrays")?;
                for _ in 0..arrays {
                    let name = w.next("the array name")?.to_string();
                    let comps = w.count("the components")?;
                    let tuples = w.count("the tuples")?;
                    w.next("the data type")?;
                    let v = w.numbers(comps * tuples, &format!("FIELD array {name}"))?;
                    match comps {
                        1 => {
                            scalars.insert(name, v);
                        }
                        3 => {
                            vectors.insert(name, as_vectors(v));
                        }
                        _ => {}
                    }
                }
            }
            "METADATA" => return w.err("METADATA blocks are not read: re-save without them"),
            other => {
                return w.err(format!(
                    "'{}' is not an attribute this reader takes: expected SCALARS, VECTORS, NORMALS, TENSORS or FIELD",
                    crate::quote::clip(other)
                ))
            }
        }
    }
    Ok(())
}

fn read_grid(text: &str, file: &str) -> Result<Grid, FormatError> {
    let head: Vec<&str> = text.lines().take(4).map(str::trim).collect();
    let fail = |line: usize, m: &str| Err(FormatError::syntax(file, line, m));
    if !head
        .first()
        .is_some_and(|l| l.starts_with("# vtk DataFile Version"))
    {
        return fail(
            1,
            "expected '# vtk DataFile Version x.y': a legacy VTK file",
        );
    }
    let version: f64 = head[0]
        .trim_start_matches("# vtk DataFile Version")
        .trim()
        .parse()
        .unwrap_or(0.0);
    match head.get(2).copied() {
        Some("ASCII") => {}
        Some("BINARY") => {
            return fail(3, "a BINARY legacy file: only ASCII is read (meshio: binary=False; ParaView: File Type Ascii)")
        }
        _ => return fail(3, "expected ASCII or BINARY"),
    }
    if head.get(3).copied() != Some("DATASET UNSTRUCTURED_GRID") {
        return fail(
            4,
            "expected 'DATASET UNSTRUCTURED_GRID' (a volume mesh; POLYDATA files are tracts)",
        );
    }
    let mut w = Words::new(text, file);
    let mut grid = Grid {
        nodes: Vec::new(),
        types: Vec::new(),
        ends: Vec::new(),
        ids: Vec::new(),
        cell_data: BTreeMap::new(),
        point_vectors: BTreeMap::new(),
    };
    let mut cell_vectors = BTreeMap::new();
    let mut point_scalars = BTreeMap::new();
    while let Some(section) = w.peek() {
        w.next(section)?;
        match section {
            "POINTS" => {
                let n = w.count("the number of points")?;
                w.next("the data type")?;
                grid.nodes = w
                    .numbers(3 * n, "POINTS")?
                    .chunks_exact(3)
                    .map(|c| Vector3::new(c[0], c[1], c[2]))
                    .collect();
            }
            "CELLS" if version >= 5.0 => {
                let offsets = w.count("the number of offsets")?;
                let size = w.count("the connectivity size")?;
                for (key, n) in [("OFFSETS", offsets), ("CONNECTIVITY", size)] {
                    if w.next(key)? != key {
                        return w.err(format!("expected {key} in a version {version} file"));
                    }
                    w.next("the data type")?;
                    let v = w.numbers(n, key)?;
                    if key == "OFFSETS" {
                        grid.ends = v.iter().skip(1).map(|&o| o as usize).collect();
                    } else {
                        grid.ids = v;
                    }
                }
            }
            "CELLS" => {
                let n = w.count("the number of cells")?;
                let size = w.count("the list size")?;
                let list = w.numbers(size, "CELLS")?;
                let mut at = 0;
                for k in 0..n {
                    let m = *list.get(at).ok_or_else(|| {
                        FormatError::syntax(file, w.line(), format!("cell {k}: the CELLS list ends early"))
                    })? as usize;
                    let cell = list.get(at + 1..at + 1 + m).ok_or_else(|| {
                        FormatError::syntax(file, w.line(), format!("cell {k}: the CELLS list ends early"))
                    })?;
                    grid.ids.extend_from_slice(cell);
                    grid.ends.push(grid.ids.len());
                    at += 1 + m;
                }
            }
            "CELL_TYPES" => {
                let n = w.count("the number of cell types")?;
                grid.types = w.numbers(n, "CELL_TYPES")?;
            }
            "CELL_DATA" => {
                let n = w.count("the number of cells")?;
                attributes(&mut w, n, &mut grid.cell_data, &mut cell_vectors)?;
            }
            "POINT_DATA" => {
                let n = w.count("the number of points")?;
                attributes(&mut w, n, &mut point_scalars, &mut grid.point_vectors)?;
            }
            other => {
                return w.err(format!(
                    "'{}' is not a section of an unstructured grid (POINTS, CELLS, CELL_TYPES, CELL_DATA, POINT_DATA)",
                    crate::quote::clip(other)
                ))
            }
        }
    }
    if grid.types.len() != grid.ends.len() {
        return w.err(format!(
            "{} cell types for {} cells",
            grid.types.len(),
            grid.ends.len()
        ));
    }
    Ok(grid)
}

fn mesh_of(grid: &mut Grid, file: &str) -> Result<VolumeMesh, FormatError> {
    let n = grid.types.len();
    let labels = vtk_cells::LABEL_ARRAYS
        .iter()
        .find_map(|name| grid.cell_data.get(*name).map(|v| (*name, v)));
    if let Some((name, v)) = labels {
        if v.len() != n {
            return Err(FormatError::syntax(
                file,
                0,
                format!("cell data '{name}' has {} values for {n} cells", v.len()),
            ));
        }
    }
    let (mesh, _) = vtk_cells::to_mesh(
        std::mem::take(&mut grid.nodes),
        &grid.types,
        &grid.ends,
        &grid.ids,
        labels.map(|(n, v)| (n, v.as_slice())),
        Vec::new(),
    )
    .map_err(|m| FormatError::syntax(file, 0, m))?;
    Ok(mesh)
}

/// Reads the volume mesh of a legacy unstructured grid.
pub fn parse_mesh(text: &str, file: &str) -> Result<VolumeMesh, FormatError> {
    mesh_of(&mut read_grid(text, file)?, file)
}

/// Reads the mesh and the point vectors `displacement`.
pub fn parse_displacement(
    text: &str,
    file: &str,
) -> Result<(VolumeMesh, Vec<Vector3<f64>>), FormatError> {
    let mut grid = read_grid(text, file)?;
    let u = grid.point_vectors.remove("displacement");
    let mesh = mesh_of(&mut grid, file)?;
    match u {
        Some(u) if u.len() == mesh.nodes.len() => Ok((mesh, u)),
        _ => Err(FormatError::syntax(
            file,
            0,
            "no point data 'displacement' of one vector per point: expected the nodal displacements",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// meshio 5.3.5's ASCII legacy files, versions 5.1 and 4.2 (`tests/reference/meshio/make.py`).
    #[test]
    fn meshio_s_legacy_files_read_in_both_versions() {
        for (name, text) in [
            (
                "two_tets_51.vtk",
                include_str!("../../tests/reference/meshio/two_tets_51.vtk"),
            ),
            (
                "two_tets_42.vtk",
                include_str!("../../tests/reference/meshio/two_tets_42.vtk"),
            ),
        ] {
            let mesh = parse_mesh(text, name).unwrap();
            assert_eq!(mesh.cells.len(), 2, "{name}");
            assert_eq!(mesh.cells[1].nodes, vec![1, 2, 3, 4], "{name}");
            assert_eq!(mesh.regions, vec!["7".to_string()], "{name}");
            assert_eq!(mesh.surfaces["3"], vec![vec![0, 1, 2]], "{name}");
            let (_, u) = parse_displacement(text, name).unwrap();
            assert_eq!(u[4], Vector3::new(0.0, 0.0, 0.1), "{name}");
        }
        let e = parse_mesh(
            "# vtk DataFile Version 4.2\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\n",
            "b.vtk",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("b.vtk:3") && e.contains("only ASCII"), "{e}");
        let e = parse_mesh(
            "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 double\n0 0 0 1 nan 0\n",
            "n.vtk",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("n.vtk:6") && e.contains("'nan' is not a finite number"),
            "{e}"
        );
    }
}
