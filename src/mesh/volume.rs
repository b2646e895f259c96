//! A volume mesh as a user gives it (TET4 and HEX8 cells in regions, named surfaces of triangle
//! and quadrilateral facets; read by `crate::formats`), and its conforming split into the linear
//! tetrahedra that the fibre-field solve needs (§3.3.3, §4.3.2 on a user's own muscle).
//!
//! A tetrahedron is kept (reoriented if its volume is negative). A hexahedron is split into 24
//! tetrahedra: a node at the centre of each of its faces (shared with the neighbour across the
//! face) and one at its centre, each tetrahedron spanning one edge of a face, that face's centre
//! and the cell centre. A mirrored cell (listed in the other orientation) is turned back, a
//! folded one (its tetrahedra of both signs) refused. Shared face centres make the split conforming for any neighbours, with no
//! choice of diagonals to agree on (a Kuhn split needs a consistent ordering, which a user's mesh
//! does not promise). A quadrilateral surface facet becomes the four triangles around its centre.
//! The new nodes are appended after the mesh's own, so node `i < nodes.len()` keeps its number.

use super::tet::signed_tet_volume;
use super::TetMesh;
use crate::fem::model::ElementKind;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// One volume cell: its kind, its nodes (zero-based, FEBio's and Gmsh's node order, which agree
/// for TET4 and HEX8) and its region (an index into [`VolumeMesh::regions`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub kind: ElementKind,
    pub nodes: Vec<usize>,
    pub region: usize,
}

/// A volume mesh as the own-muscle commands read it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VolumeMesh {
    /// Node positions, mm.
    pub nodes: Vec<Vector3<f64>>,
    pub cells: Vec<Cell>,
    /// Region names, in the order first met.
    pub regions: Vec<String>,
    /// Named surfaces: each facet a triangle or quadrilateral of zero-based node indices.
    pub surfaces: BTreeMap<String, Vec<Vec<usize>>>,
}

impl VolumeMesh {
    /// The index of region `name`, added if new.
    pub fn region_index(&mut self, name: &str) -> usize {
        match self.regions.iter().position(|r| r == name) {
            Some(i) => i,
            None => {
                self.regions.push(name.to_string());
                self.regions.len() - 1
            }
        }
    }

    /// The surface names, for messages.
    pub fn surface_names(&self) -> String {
        if self.surfaces.is_empty() {
            "none".to_string()
        } else {
            self.surfaces
                .keys()
                .map(|k| format!("'{k}'"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    }

    /// The smallest box around the nodes.
    pub fn bbox(&self) -> (Vector3<f64>, Vector3<f64>) {
        bounds(&self.nodes)
    }
}

/// The smallest box `(min, max)` around `points` (infinite, inside out, for none).
pub fn bounds(points: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

/// The faces of a HEX8 in FEBio's / Gmsh's node order (nodes 0-3 one end, 4-7 the other).
const HEX_FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

/// Why a volume mesh cannot be split or labelled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VolumeError {
    #[error("cell {cell} ({kind}) has zero volume or is inverted: expected a valid element")]
    Degenerate { cell: usize, kind: &'static str },
    #[error("cell {cell} lists node {node} twice: expected distinct nodes")]
    RepeatedNode { cell: usize, node: usize },
    #[error("cell {cell} names node {node}, beyond the {nodes} nodes")]
    NodeOutOfRange {
        cell: usize,
        node: usize,
        nodes: usize,
    },
    #[error("facet {facet} of surface '{surface}' (nodes {nodes:?}) is not a face on the boundary of the mesh")]
    NotBoundary {
        surface: String,
        facet: usize,
        nodes: Vec<usize>,
    },
}

/// A volume mesh split into tetrahedra.
#[derive(Debug, Clone)]
pub struct Tetrahedralised {
    /// The tetrahedra (positively oriented); nodes `0..n` are the volume mesh's own.
    pub mesh: TetMesh,
    /// The cell each tetrahedron comes from.
    pub parent: Vec<usize>,
    /// For each node appended after the mesh's own, the nodes whose mean it is.
    pub centres: Vec<Vec<usize>>,
    /// The volume mesh's cells in positive orientation ([`oriented_cells`]).
    pub cells: Vec<Vec<usize>>,
    /// Cells whose node order was reversed to make their volume positive.
    pub reoriented: usize,
    quad_centre: BTreeMap<[usize; 4], usize>,
}

fn key3(a: usize, b: usize, c: usize) -> [usize; 3] {
    let mut k = [a, b, c];
    k.sort_unstable();
    k
}

fn key4(f: &[usize]) -> [usize; 4] {
    let mut k = [f[0], f[1], f[2], f[3]];
    k.sort_unstable();
    k
}

/// The orientation of the 24 tetrahedra `[a, face centre, b, cell centre]` (`a b` an edge of a
/// face listed outward) of a hexahedron, one sign per face (0 where its four disagree): all
/// positive for FEBio's node order.
fn hex_face_signs(nodes: &[Vector3<f64>], cell: &[usize]) -> [f64; 6] {
    let m = cell.iter().map(|&n| nodes[n]).sum::<Vector3<f64>>() / 8.0;
    HEX_FACES.map(|face| {
        let f = face.map(|i| nodes[cell[i]]);
        let centre = (f[0] + f[1] + f[2] + f[3]) / 4.0;
        let volumes = (0..4).map(|e| signed_tet_volume(&f[e], &centre, &f[(e + 1) % 4], &m));
        let volumes: Vec<f64> = volumes.collect();
        if volumes.iter().all(|&v| v > 0.0) {
            1.0
        } else if volumes.iter().all(|&v| v < 0.0) {
            -1.0
        } else {
            0.0
        }
    })
}

/// The cells of `volume` in positive orientation: a TET4 with negative volume gets nodes 1 and 2
/// swapped, a mirrored HEX8 its two ends swapped; the count of those changed. A cell with zero
/// volume, a folded hexahedron, a repeated node or a node out of range is an error.
pub fn oriented_cells(volume: &VolumeMesh) -> Result<(Vec<Vec<usize>>, usize), VolumeError> {
    let mut cells = Vec::with_capacity(volume.cells.len());
    let mut reoriented = 0;
    for (c, cell) in volume.cells.iter().enumerate() {
        if cell.nodes.len() != cell.kind.nodes() {
            return Err(VolumeError::Degenerate {
                cell: c,
                kind: cell.kind.febio_name(),
            });
        }
        for (i, &n) in cell.nodes.iter().enumerate() {
            if n >= volume.nodes.len() {
                return Err(VolumeError::NodeOutOfRange {
                    cell: c,
                    node: n,
                    nodes: volume.nodes.len(),
                });
            }
            if cell.nodes[..i].contains(&n) {
                return Err(VolumeError::RepeatedNode { cell: c, node: n });
            }
        }
        let degenerate = VolumeError::Degenerate {
            cell: c,
            kind: cell.kind.febio_name(),
        };
        let mut nodes = cell.nodes.clone();
        let flip = match cell.kind {
            ElementKind::Tet4 => {
                let p = nodes.iter().map(|&n| &volume.nodes[n]).collect::<Vec<_>>();
                let v = signed_tet_volume(p[0], p[1], p[2], p[3]);
                if v == 0.0 || !v.is_finite() {
                    return Err(degenerate);
                }
                v < 0.0
            }
            ElementKind::Hex8 => {
                let signs = hex_face_signs(&volume.nodes, &nodes);
                if signs.iter().all(|&s| s > 0.0) {
                    false
                } else if signs.iter().all(|&s| s < 0.0) {
                    true
                } else {
                    return Err(degenerate);
                }
            }
        };
        if flip {
            reoriented += 1;
            match cell.kind {
                ElementKind::Tet4 => nodes.swap(1, 2),
                ElementKind::Hex8 => nodes.rotate_left(4),
            }
        }
        cells.push(nodes);
    }
    Ok((cells, reoriented))
}

/// Splits `volume` into positively oriented tetrahedra (region = the cell's region).
pub fn tetrahedralise(volume: &VolumeMesh) -> Result<Tetrahedralised, VolumeError> {
    let (cells, reoriented) = oriented_cells(volume)?;
    let mut nodes = volume.nodes.clone();
    let mut centres: Vec<Vec<usize>> = Vec::new();
    let mut quad_centre: BTreeMap<[usize; 4], usize> = BTreeMap::new();
    let (mut tets, mut region, mut parent) = (Vec::new(), Vec::new(), Vec::new());
    for (c, (cell, own)) in cells.iter().zip(&volume.cells).enumerate() {
        match own.kind {
            ElementKind::Tet4 => tets.push([cell[0], cell[1], cell[2], cell[3]]),
            ElementKind::Hex8 => {
                let centre_of = |nodes: &mut Vec<Vector3<f64>>,
                                 centres: &mut Vec<Vec<usize>>,
                                 of: &[usize]| {
                    let p = of.iter().map(|&n| nodes[n]).sum::<Vector3<f64>>() / of.len() as f64;
                    nodes.push(p);
                    centres.push(of.to_vec());
                    nodes.len() - 1
                };
                let m = centre_of(&mut nodes, &mut centres, cell);
                for face in HEX_FACES {
                    let f = face.map(|i| cell[i]);
                    let centre = match quad_centre.get(&key4(&f)) {
                        Some(&k) => k,
                        None => {
                            let k = centre_of(&mut nodes, &mut centres, &f);
                            quad_centre.insert(key4(&f), k);
                            k
                        }
                    };
                    for e in 0..4 {
                        tets.push([f[e], centre, f[(e + 1) % 4], m]);
                    }
                }
            }
        }
        let count = tets.len() - parent.len();
        region.extend(std::iter::repeat_n(own.region as u32, count));
        parent.extend(std::iter::repeat_n(c, count));
    }
    Ok(Tetrahedralised {
        mesh: TetMesh::new(nodes, tets, region),
        parent,
        centres,
        cells,
        reoriented,
        quad_centre,
    })
}

impl Tetrahedralised {
    /// The boundary faces (indices into `mesh.faces`) of surface facets `facets` (triangles and
    /// quadrilaterals of the volume mesh's nodes).
    pub fn surface_faces(
        &self,
        name: &str,
        facets: &[Vec<usize>],
    ) -> Result<Vec<usize>, VolumeError> {
        let by_key: BTreeMap<[usize; 3], usize> = self
            .mesh
            .faces
            .iter()
            .enumerate()
            .map(|(i, f)| (key3(f.nodes[0], f.nodes[1], f.nodes[2]), i))
            .collect();
        let missing = |facet: usize| VolumeError::NotBoundary {
            surface: name.to_string(),
            facet,
            nodes: facets[facet].clone(),
        };
        let mut out = Vec::new();
        for (k, f) in facets.iter().enumerate() {
            let triangles: Vec<[usize; 3]> = match f.len() {
                3 => vec![key3(f[0], f[1], f[2])],
                4 => {
                    let centre = *self.quad_centre.get(&key4(f)).ok_or_else(|| missing(k))?;
                    (0..4).map(|e| key3(f[e], f[(e + 1) % 4], centre)).collect()
                }
                _ => return Err(missing(k)),
            };
            for t in triangles {
                out.push(*by_key.get(&t).ok_or_else(|| missing(k))?);
            }
        }
        Ok(out)
    }

    /// Values at every node of the split mesh from values at the volume mesh's nodes (each
    /// centre node gets the mean of its corners).
    pub fn extend_nodal<T>(&self, own: &[T]) -> Vec<T>
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let mut all = own.to_vec();
        for corners in &self.centres {
            let sum = corners[1..]
                .iter()
                .fold(all[corners[0]], |s, &n| s + all[n]);
            all.push(sum * (1.0 / corners.len() as f64));
        }
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> VolumeMesh {
        let nodes = (0..8)
            .map(|i| {
                let (x, y) = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)][i % 4];
                Vector3::new(x, y, (i / 4) as f64)
            })
            .collect();
        let mut m = VolumeMesh {
            nodes,
            ..VolumeMesh::default()
        };
        let r = m.region_index("muscle");
        m.cells.push(Cell {
            kind: ElementKind::Hex8,
            nodes: (0..8).collect(),
            region: r,
        });
        m.surfaces.insert("bottom".into(), vec![vec![0, 3, 2, 1]]);
        m
    }

    #[test]
    fn a_hexahedron_becomes_24_tetrahedra_of_its_volume() {
        let t = tetrahedralise(&unit_cube()).unwrap();
        assert_eq!(t.mesh.tets.len(), 24);
        assert_eq!(t.mesh.nodes.len(), 8 + 1 + 6);
        assert!((t.mesh.volume() - 1.0).abs() < 1e-14);
        assert!((0..24).all(|k| t.mesh.tet_volume(k) > 0.0));
        assert_eq!(t.mesh.faces.len(), 24);
        let bottom = t.surface_faces("bottom", &[vec![0, 1, 2, 3]]).unwrap();
        assert_eq!(bottom.len(), 4);
        let area: f64 = bottom.iter().map(|&f| t.mesh.face_area(f)).sum();
        assert!((area - 1.0).abs() < 1e-14);
        let e = t
            .surface_faces("diag", &[vec![0, 2, 4]])
            .unwrap_err()
            .to_string();
        assert!(e.contains("facet 0 of surface 'diag'"), "{e}");
    }

    #[test]
    fn inverted_and_repeated_cells_are_named() {
        let mut m = unit_cube();
        m.cells[0].nodes.swap(0, 4);
        m.cells[0].nodes.swap(1, 5);
        m.cells[0].nodes.swap(2, 6);
        m.cells[0].nodes.swap(3, 7);
        // Mirrored: a valid hexahedron listed in the other orientation, turned back.
        let t = tetrahedralise(&m).unwrap();
        assert_eq!(
            (t.reoriented, t.cells[0].clone()),
            (1, (0..8).collect::<Vec<_>>())
        );
        assert!((0..24).all(|k| t.mesh.tet_volume(k) > 0.0));
        m.cells[0].nodes[1] = 0;
        let e = tetrahedralise(&m).unwrap_err().to_string();
        assert!(e.contains("cell 0 lists node 0 twice"), "{e}");
    }
}
