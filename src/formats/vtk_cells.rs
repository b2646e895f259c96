//! VTK cell lists as a volume mesh, shared by the XML (`vtu`) and legacy (`vtk_legacy`)
//! unstructured-grid readers: TET4 (VTK type 10) and HEX8 (12) cells are the volume, triangles
//! (5) and quads (9) the surfaces, labelled by the first integer cell data of [`LABEL_ARRAYS`]: a
//! volume label is a region (named by `region_names` where this project's writer gave them, else
//! by the number), a surface label a surface named by the number (`--origin 2`).

use super::{Cell, VolumeMesh};
use crate::fem::model::ElementKind;
use nalgebra::Vector3;

/// The integer cell data that labels regions and surfaces, the first found of: this project's
/// writer's, meshio's for a Gmsh mesh, VTK's and a plain name.
pub const LABEL_ARRAYS: [&str; 4] = ["region", "gmsh:physical", "CellEntityIds", "label"];

/// The mesh of cells `types[k]` whose nodes are `ids[ends[k-1]..ends[k]]`, with the optional
/// `labels` (array name, one value per cell) and region `names`; also the number of surface
/// facets. `Err` says which cell is wrong and why.
pub fn to_mesh(
    nodes: Vec<Vector3<f64>>,
    types: &[f64],
    ends: &[usize],
    ids: &[f64],
    labels: Option<(&str, &[f64])>,
    names: Vec<String>,
) -> Result<(VolumeMesh, usize), String> {
    if let Some((name, v)) = labels {
        if let Some((k, x)) = v
            .iter()
            .enumerate()
            .find(|(_, x)| x.fract() != 0.0 || **x < 0.0 || **x > u32::MAX as f64)
        {
            return Err(format!(
                "cell data '{name}' of cell {k} is {x}: expected a non-negative integer label"
            ));
        }
    }
    let n_points = nodes.len();
    let mut mesh = VolumeMesh {
        nodes,
        regions: names.clone(),
        ..VolumeMesh::default()
    };
    let mut facets = 0;
    let mut start = 0;
    for (k, (&kind, &end)) in types.iter().zip(ends).enumerate() {
        let (kind, per) = match kind as u32 {
            10 => (Some(ElementKind::Tet4), 4),
            12 => (Some(ElementKind::Hex8), 8),
            5 => (None, 3),
            9 => (None, 4),
            t => {
                return Err(format!("cell {k} is VTK type {t}: expected 10 (tetra) or 12 (hexahedron) in the volume, 5 (triangle) or 9 (quad) on surfaces; remesh with first-order cells"));
            }
        };
        if end < start || end - start != per || end > ids.len() {
            return Err(format!("cell {k}'s offsets do not give {per} nodes"));
        }
        let cell: Vec<usize> = ids[start..end].iter().map(|&v| v as usize).collect();
        if let Some(&n) = cell.iter().find(|&&n| n >= n_points) {
            return Err(format!(
                "cell {k} names point {n}, beyond the {n_points} points"
            ));
        }
        start = end;
        let label = labels.map(|(_, v)| v[k] as u32);
        let Some(kind) = kind else {
            let Some(label) = label else {
                return Err(format!(
                    "cell {k} is a surface facet but no cell data names the surfaces: expected an integer array {}",
                    LABEL_ARRAYS.map(|n| format!("'{n}'")).join(", ")
                ));
            };
            mesh.surfaces
                .entry(label.to_string())
                .or_default()
                .push(cell);
            facets += 1;
            continue;
        };
        let region = match (label, labels.map(|(n, _)| n)) {
            (Some(l), Some("region")) if !names.is_empty() => {
                if l as usize >= names.len() {
                    return Err(format!(
                        "cell {k}'s region {l} is beyond the {} region_names",
                        names.len()
                    ));
                }
                l as usize
            }
            (Some(l), _) => mesh.region_index(&l.to_string()),
            (None, _) => mesh.region_index("0"),
        };
        mesh.cells.push(Cell {
            kind,
            nodes: cell,
            region,
        });
    }
    if mesh.cells.is_empty() {
        return Err("no volume cells: expected tetrahedra (10) or hexahedra (12)".into());
    }
    Ok((mesh, facets))
}
