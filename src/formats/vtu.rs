//! A fibre field as a VTK XML unstructured grid (`.vtu`, VTK's "File Formats" document, XML
//! `UnstructuredGrid`), ASCII and in double precision, so that ParaView shows it and
//! `fascicle tracts` reads back the same numbers: the mesh's own cells (`VTK_TETRA` 10,
//! `VTK_HEXAHEDRON` 12, VTK's node order, which is FEBio's for both), the cell data `fibre`
//! (unit vector) and `region` (index into the region names, listed in a `FieldData` string
//! array), and the point data `potential` (the solved potential, or the flow's pressure) and
//! `direction` (the unit fibre direction at the node). The reader reads what the writer writes:
//! ASCII and inline binary `DataArray`s (`vtk_binary`: base64, optionally zlib-compressed, as
//! meshio writes by default); appended data is refused with that reason. [`parse_mesh`] reads any such grid as a volume mesh with labelled surfaces (the
//! `fibres` and `tracts` MESH); [`parse_displacement`] reads the same grid with the point data `displacement` instead,
//! a solved FE state as `fem::write_vtu` writes it (`fascicle probe --displacement`).

use super::{vtk_binary, vtk_cells, FormatError, VolumeMesh};
use crate::fem::model::ElementKind;
use crate::fem::xml::{self, XmlNode};
use nalgebra::Vector3;
use std::fmt::Write;

/// A fibre field on a volume mesh, as the `.vtu` carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFile {
    /// Nodes, cells and region names (no surfaces).
    pub mesh: VolumeMesh,
    /// Unit fibre direction per cell.
    pub fibre: Vec<Vector3<f64>>,
    /// Per node, when present.
    pub potential: Option<Vec<f64>>,
    pub direction: Option<Vec<Vector3<f64>>>,
}

fn vectors(s: &mut String, name: &str, v: &[Vector3<f64>]) {
    let _ = writeln!(
        s,
        "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for p in v {
        let _ = writeln!(s, "          {:?} {:?} {:?}", p.x, p.y, p.z);
    }
    s.push_str("        </DataArray>\n");
}

/// The `.vtu` text of `field` (cells in `field.mesh.cells`' node order).
pub fn write(field: &FieldFile) -> String {
    let m = &field.mesh;
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <UnstructuredGrid>\n    <FieldData>\n",
    );
    let _ = writeln!(
        s,
        "      <Array type=\"String\" Name=\"region_names\" NumberOfTuples=\"{}\" format=\"ascii\">",
        m.regions.len()
    );
    for r in &m.regions {
        // VTK's ASCII strings: the bytes as integers, each string closed by 0.
        let bytes: Vec<String> = r.bytes().chain([0]).map(|b| b.to_string()).collect();
        let _ = writeln!(s, "        {}", bytes.join(" "));
    }
    s.push_str("      </Array>\n    </FieldData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        m.nodes.len(),
        m.cells.len()
    );
    s.push_str("      <Points>\n");
    vectors(&mut s, "Points", &m.nodes);
    s.push_str("      </Points>\n      <Cells>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for c in &m.cells {
        let ids: Vec<String> = c.nodes.iter().map(|n| n.to_string()).collect();
        let _ = writeln!(s, "          {}", ids.join(" "));
    }
    s.push_str("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut offset = 0;
    for c in &m.cells {
        offset += c.nodes.len();
        let _ = writeln!(s, "          {offset}");
    }
    s.push_str("        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for c in &m.cells {
        let t = match c.kind {
            ElementKind::Tet4 => 10,
            ElementKind::Hex8 => 12,
        };
        let _ = writeln!(s, "          {t}");
    }
    s.push_str("        </DataArray>\n      </Cells>\n      <CellData Vectors=\"fibre\">\n");
    vectors(&mut s, "fibre", &field.fibre);
    s.push_str("        <DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">\n");
    for c in &m.cells {
        let _ = writeln!(s, "          {}", c.region);
    }
    s.push_str("        </DataArray>\n      </CellData>\n      <PointData>\n");
    if let Some(p) = &field.potential {
        s.push_str("        <DataArray type=\"Float64\" Name=\"potential\" format=\"ascii\">\n");
        for v in p {
            let _ = writeln!(s, "          {v:?}");
        }
        s.push_str("        </DataArray>\n");
    }
    if let Some(d) = &field.direction {
        vectors(&mut s, "direction", d);
    }
    s.push_str("      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

struct Reader<'a> {
    file: &'a str,
    /// The binary layout of `<VTKFile>`, or why its binary arrays cannot be read.
    layout: Result<vtk_binary::Layout, String>,
}

impl<'a> Reader<'a> {
    fn new(file: &'a str, root: &XmlNode) -> Reader<'a> {
        let layout = match (root.attr("byte_order"), root.attr("compressor")) {
            (Some("BigEndian"), _) => Err("byte_order=\"BigEndian\" binary arrays are not read: re-save little-endian or ascii".into()),
            (_, Some(c)) if c != "vtkZLibDataCompressor" => Err(format!("compressor=\"{c}\" is not read: expected vtkZLibDataCompressor or none")),
            (_, compressor) => Ok(vtk_binary::Layout {
                header_u64: root.attr("header_type") == Some("UInt64"),
                zlib: compressor.is_some(),
            }),
        };
        Reader { file, layout }
    }
}

impl Reader<'_> {
    fn err<T>(&self, line: usize, m: impl Into<String>) -> Result<T, FormatError> {
        Err(FormatError::syntax(self.file, line, m))
    }

    fn child<'n>(&self, node: &'n XmlNode, tag: &str) -> Result<&'n XmlNode, FormatError> {
        match node.children.iter().find(|c| c.tag == tag) {
            Some(c) => Ok(c),
            None => self.err(node.line, format!("<{}> has no <{tag}>", node.tag)),
        }
    }

    fn array<'n>(&self, node: &'n XmlNode, name: &str) -> Option<&'n XmlNode> {
        node.children
            .iter()
            .find(|c| c.tag == "DataArray" && c.attr("Name") == Some(name))
    }

    fn numbers(&self, a: &XmlNode, per: usize, count: usize) -> Result<Vec<f64>, FormatError> {
        let name = a.attr("Name").unwrap_or("?");
        match a.attr("format") {
            Some("ascii") => {}
            Some("binary") => {
                let layout = self
                    .layout
                    .clone()
                    .or_else(|m| self.err(a.line, format!("DataArray '{name}': {m}")))?;
                let values = vtk_binary::decode(
                    &a.text,
                    a.attr("type").unwrap_or(""),
                    per.saturating_mul(count),
                    layout,
                )
                .or_else(|m| self.err(a.line, format!("DataArray '{name}' (binary): {m}")))?;
                if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                    return self.err(
                        a.line,
                        format!("DataArray '{name}' holds {v}, expected finite numbers"),
                    );
                }
                return Ok(values);
            }
            other => {
                return self.err(
                    a.line,
                    format!(
                        "DataArray '{name}' is format=\"{}\": ascii and inline binary arrays are read, not appended data (ParaView: Save Data, Data Mode ascii or binary; meshio writes inline binary)",
                        other.unwrap_or("")
                    ),
                );
            }
        }
        let mut out = Vec::with_capacity(per.saturating_mul(count).min(a.text.len() / 2 + 1));
        for t in a.text.split_whitespace() {
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                _ => {
                    return self.err(
                        a.line,
                        format!(
                            "DataArray '{name}' holds '{}', expected finite numbers",
                            crate::quote::clip(t)
                        ),
                    )
                }
            }
        }
        if out.len() != per * count {
            return self.err(
                a.line,
                format!(
                    "DataArray '{name}' holds {} values, expected {count} × {per}",
                    out.len()
                ),
            );
        }
        Ok(out)
    }

    fn vectors(&self, a: &XmlNode, count: usize) -> Result<Vec<Vector3<f64>>, FormatError> {
        Ok(self
            .numbers(a, 3, count)?
            .chunks_exact(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect())
    }
}

/// The mesh of an ASCII unstructured grid and the `<Piece>` its data arrays are in.
struct Grid<'n> {
    mesh: VolumeMesh,
    piece: &'n XmlNode,
    n_points: usize,
    n_cells: usize,
    /// Surface facets among the cells.
    facets: usize,
}

use vtk_cells::LABEL_ARRAYS;

fn read_grid<'n>(r: &Reader, root: &'n XmlNode) -> Result<Grid<'n>, FormatError> {
    if root.tag != "VTKFile" || root.attr("type") != Some("UnstructuredGrid") {
        return r.err(root.line, "expected <VTKFile type=\"UnstructuredGrid\">");
    }
    let grid = r.child(root, "UnstructuredGrid")?;
    let piece = r.child(grid, "Piece")?;
    let count = |name: &str| -> Result<usize, FormatError> {
        piece
            .attr(name)
            .and_then(|v| v.trim().parse().ok())
            .map_or_else(
                || r.err(piece.line, format!("<Piece> needs a count {name}")),
                Ok,
            )
    };
    let (n_points, n_cells) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let points = r.child(piece, "Points")?;
    let Some(p) = points.children.iter().find(|c| c.tag == "DataArray") else {
        return r.err(points.line, "<Points> has no DataArray");
    };
    let nodes = r.vectors(p, n_points)?;
    let cells = r.child(piece, "Cells")?;
    let need = |name: &str| {
        r.array(cells, name).map_or_else(
            || r.err(cells.line, format!("<Cells> has no DataArray '{name}'")),
            Ok,
        )
    };
    let (connectivity, offsets, types) = (need("connectivity")?, need("offsets")?, need("types")?);
    let offsets_v = r.numbers(offsets, 1, n_cells)?;
    let types_v = r.numbers(types, 1, n_cells)?;
    let total = offsets_v.last().copied().unwrap_or(0.0) as usize;
    let ids = r.numbers(connectivity, 1, total)?;
    let cell_data = piece.children.iter().find(|c| c.tag == "CellData");
    let labels = match cell_data.and_then(|d| {
        LABEL_ARRAYS
            .iter()
            .find_map(|name| r.array(d, name).map(|a| (*name, a)))
    }) {
        Some((name, a)) => Some((name, r.numbers(a, 1, n_cells)?)),
        None => None,
    };
    let names: Vec<String> = grid
        .children
        .iter()
        .find(|c| c.tag == "FieldData")
        .and_then(|f| {
            f.children
                .iter()
                .find(|a| a.attr("Name") == Some("region_names"))
        })
        .map(|names| {
            let bytes: Vec<u8> = names
                .text
                .split_whitespace()
                .filter_map(|b| b.parse().ok())
                .collect();
            bytes
                .split(|&b| b == 0)
                .filter(|n| !n.is_empty())
                .map(|n| String::from_utf8_lossy(n).into_owned())
                .collect()
        })
        .unwrap_or_default();
    let ends: Vec<usize> = offsets_v.iter().map(|&v| v as usize).collect();
    let (mesh, facets) = vtk_cells::to_mesh(
        nodes,
        &types_v,
        &ends,
        &ids,
        labels.as_ref().map(|(n, v)| (*n, v.as_slice())),
        names,
    )
    .or_else(|m| r.err(cells.line, m))?;
    Ok(Grid {
        mesh,
        piece,
        n_points,
        n_cells,
        facets,
    })
}

fn parse_xml(text: &str, file: &str) -> Result<XmlNode, FormatError> {
    xml::parse(text).map_err(|e| FormatError::syntax(file, e.line, e.message))
}

/// Reads a fibre field written by [`write`] (or any ASCII `.vtu` with TET4 / HEX8 cells and a
/// cell vector array `fibre`).
pub fn parse(text: &str, file: &str) -> Result<FieldFile, FormatError> {
    let root = parse_xml(text, file)?;
    let r = Reader::new(file, &root);
    let Grid {
        mesh,
        piece,
        n_points,
        n_cells,
        facets,
    } = read_grid(&r, &root)?;
    if facets > 0 {
        return r.err(
            piece.line,
            format!("{facets} surface cells in a fibre field: expected volume cells only, as `fascicle fibres` writes it"),
        );
    }
    let cell_data = piece.children.iter().find(|c| c.tag == "CellData");
    let Some(fibre) = cell_data.and_then(|d| r.array(d, "fibre")) else {
        return r.err(
            piece.line,
            "no cell data 'fibre': expected the per-cell fibre directions",
        );
    };
    let fibre = r.vectors(fibre, n_cells)?;
    let point_data = piece.children.iter().find(|c| c.tag == "PointData");
    let potential = match point_data.and_then(|d| r.array(d, "potential")) {
        Some(a) => Some(r.numbers(a, 1, n_points)?),
        None => None,
    };
    let direction = match point_data.and_then(|d| r.array(d, "direction")) {
        Some(a) => Some(r.vectors(a, n_points)?),
        None => None,
    };
    Ok(FieldFile {
        mesh,
        fibre,
        potential,
        direction,
    })
}

/// Reads a volume mesh from an ASCII `.vtu` (VTK XML unstructured grid), as meshio (from Gmsh),
/// ParaView or this writer write it: TET4 (10) and HEX8 (12) cells are the volume, triangle (5)
/// and quad (9) cells the surfaces. The first integer cell data of `region`, `gmsh:physical`,
/// `CellEntityIds`, `label` labels them: a volume label is a region (named by `region_names`
/// where this writer gave them, else by the number), a surface label is a surface named by the
/// number (`--origin 2`).
pub fn parse_mesh(text: &str, file: &str) -> Result<VolumeMesh, FormatError> {
    let root = parse_xml(text, file)?;
    let r = Reader::new(file, &root);
    Ok(read_grid(&r, &root)?.mesh)
}

/// Reads a solved state as a `.vtu` carries it (the files `exports/ch4/mg_model_*.vtu`, or
/// ParaView's ASCII save of an FE result): the reference mesh and the nodal point data
/// `displacement` (three components per point).
pub fn parse_displacement(
    text: &str,
    file: &str,
) -> Result<(VolumeMesh, Vec<Vector3<f64>>), FormatError> {
    let root = parse_xml(text, file)?;
    let r = Reader::new(file, &root);
    let g = read_grid(&r, &root)?;
    let point_data = g.piece.children.iter().find(|c| c.tag == "PointData");
    let Some(a) = point_data.and_then(|d| r.array(d, "displacement")) else {
        return r.err(
            g.piece.line,
            "no point data 'displacement': expected the nodal displacements (three components per point)",
        );
    };
    let u = r.vectors(a, g.n_points)?;
    Ok((g.mesh, u))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::Cell;

    #[test]
    fn a_written_field_reads_back_exactly() {
        let mut mesh = VolumeMesh {
            nodes: vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(0.0, 1.0 / 3.0, 0.0),
                Vector3::new(0.0, 0.0, 1e-7),
            ],
            ..VolumeMesh::default()
        };
        let r = mesh.region_index("muscle belly");
        mesh.cells.push(Cell {
            kind: ElementKind::Tet4,
            nodes: vec![0, 1, 2, 3],
            region: r,
        });
        let field = FieldFile {
            mesh,
            fibre: vec![Vector3::new(0.6, 0.8, 0.0)],
            potential: Some(vec![1.0, 0.5, 0.25, -0.125]),
            direction: Some(vec![Vector3::new(0.0, 0.0, 1.0); 4]),
        };
        let text = write(&field);
        assert_eq!(parse(&text, "f.vtu").unwrap(), field);
        // A fibre field file names its regions; read as a mesh it is the same mesh.
        assert_eq!(parse_mesh(&text, "f.vtu").unwrap(), field.mesh);
        // ASCII numbers labelled binary are not base64; appended data is refused by name.
        let binary = text.replacen("format=\"ascii\"", "format=\"binary\"", 2);
        let e = parse(&binary, "f.vtu").unwrap_err().to_string();
        assert!(e.contains("(binary): '.' is not base64"), "{e}");
        let appended = text.replace("format=\"ascii\"", "format=\"appended\"");
        let e = parse(&appended, "f.vtu").unwrap_err().to_string();
        assert!(e.contains("not appended data"), "{e}");
    }

    /// meshio's ASCII layout for a Gmsh mesh (`meshio.write(..., binary=False)`, its
    /// `vtu/_vtu.py`): a comment, `Points` one `{:.11e}` value per line, connectivity / offsets /
    /// types, the physical tag as `gmsh:physical` on every cell.
    #[test]
    fn a_meshio_grid_gives_regions_and_numbered_surfaces() {
        let text = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
  <!--This file was created by meshio v5.3.5-->
  <UnstructuredGrid>
    <Piece NumberOfPoints="4" NumberOfCells="3">
      <Points>
        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">
0.00000000000e+00
0.00000000000e+00
0.00000000000e+00
1.00000000000e+00
0.00000000000e+00
0.00000000000e+00
0.00000000000e+00
1.00000000000e+00
0.00000000000e+00
0.00000000000e+00
0.00000000000e+00
1.00000000000e+00
        </DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 0 1 2 3 0 1 3</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">3 7 10</DataArray>
        <DataArray type="Int64" Name="types" format="ascii">5 10 5</DataArray>
      </Cells>
      <CellData>
        <DataArray type="Int64" Name="gmsh:physical" format="ascii">2 1 3</DataArray>
        <DataArray type="Int64" Name="gmsh:geometrical" format="ascii">1 1 2</DataArray>
      </CellData>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
"#;
        let mesh = parse_mesh(text, "m.vtu").unwrap();
        assert_eq!(mesh.cells.len(), 1);
        assert_eq!(mesh.cells[0].nodes, vec![0, 1, 2, 3]);
        assert_eq!(mesh.regions, vec!["1".to_string()]);
        assert_eq!(mesh.surfaces["2"], vec![vec![0, 1, 2]]);
        assert_eq!(mesh.surfaces["3"], vec![vec![0, 1, 3]]);
        // Unlabelled facets, a fractional label and a quadratic cell are refused.
        let e = parse_mesh(&text.replace("gmsh:physical", "tag"), "m.vtu").unwrap_err();
        assert!(
            e.to_string().contains("no cell data names the surfaces"),
            "{e}"
        );
        let e = parse_mesh(&text.replace(">2 1 3<", ">2 1.5 3<"), "m.vtu").unwrap_err();
        assert!(e.to_string().contains("non-negative integer label"), "{e}");
        let e = parse_mesh(&text.replace(">5 10 5<", ">5 24 5<"), "m.vtu").unwrap_err();
        assert!(e.to_string().contains("VTK type 24"), "{e}");
    }

    /// meshio 5.3.5's inline binary with UInt64 headers, uncompressed, Float32 points
    /// (`tests/reference/meshio/make.py`).
    #[test]
    fn meshio_s_binary_grid_reads_with_its_displacement() {
        let text = include_str!("../../tests/reference/meshio/two_tets_u64.vtu");
        let mesh = parse_mesh(text, "two_tets_u64.vtu").unwrap();
        assert_eq!(mesh.cells.len(), 2);
        assert_eq!(mesh.cells[1].nodes, vec![1, 2, 3, 4]);
        assert_eq!(mesh.regions, vec!["7".to_string()]);
        assert_eq!(mesh.surfaces["3"], vec![vec![0, 1, 2]]);
        assert_eq!(mesh.nodes[4], Vector3::new(1.0, 1.0, 1.0));
        let (_, u) = parse_displacement(text, "two_tets_u64.vtu").unwrap();
        assert!(
            (u[4] - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-7,
            "{}",
            u[4]
        );
        // A compressor other than zlib is named in the refusal.
        let lz = text.replace(
            "header_type=",
            "compressor=\"vtkLZ4DataCompressor\" header_type=",
        );
        let e = parse_mesh(&lz, "lz.vtu").unwrap_err().to_string();
        assert!(e.contains("vtkLZ4DataCompressor"), "{e}");
    }
}
