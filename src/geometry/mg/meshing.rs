//! Meshes of the MG solid (§4.3.2: "a single volume/model with three parts"): the structured grid
//! of [`MgSolid::grid`] mapped by [`MgSolid::map`] (`crate::mesh::mapped_grid`), with the region of
//! each cell, the parameter point of each node, and the boundary faces of its tetrahedral split
//! labelled by [`MgSolid::face_label`] (a tetrahedron's boundary face lies in one cell face, the
//! plane where one parameter is constant over its three nodes).
//!
//! Meshing only some regions (for example the muscle alone for the fibre-field solve, §4.3.2)
//! makes the muscle-aponeurosis interfaces boundary faces, labelled as such.

use nalgebra::Vector3;

use super::solid::{MgSolid, Region, Resolution};
use super::surface::{face_nodes, CellFace, SurfaceLabel};
use crate::mesh::{mapped_grid, HexMesh, TetMesh};

/// A labelled quadrilateral face of a hexahedral mesh: its hexahedron, its four mesh nodes
/// (ordered so that their normal points out of the hexahedron) and its label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HexFace {
    pub label: SurfaceLabel,
    pub hex: usize,
    pub nodes: [usize; 4],
}

/// A mesh of (some regions of) the MG solid.
#[derive(Debug, Clone, PartialEq)]
pub struct MgMesh {
    /// The parameter values of the grid.
    pub grid: [Vec<f64>; 3],
    /// Hexahedra in space; `region` holds [`Region::id`].
    pub hex: HexMesh,
    /// The parameter point `(u, v, w)` of each node of `hex`.
    pub node_params: Vec<Vector3<f64>>,
}

impl MgSolid {
    /// Meshes the cells of `regions` on the grid of `resolution`.
    pub fn mesh(&self, resolution: Resolution, regions: &[Region]) -> MgMesh {
        let grid = self.grid(resolution);
        let keep = |_: [usize; 3], c: Vector3<f64>| {
            let r = self.region_of(c);
            r != Region::None && regions.contains(&r)
        };
        let region = |_: [usize; 3], c: Vector3<f64>| self.region_of(c).id();
        let [u, v, w] = &grid;
        let hex = mapped_grid(u, v, w, |p| self.map(p), keep, region);
        // The same grid through the identity: node for node, the parameter points.
        let node_params = mapped_grid(u, v, w, |p| p, keep, region).nodes;
        MgMesh {
            grid,
            hex,
            node_params,
        }
    }

    /// Labels the boundary faces of `tets` (whose nodes have the parameter points `node_params`)
    /// with [`crate::geometry::mg::SurfaceLabel::id`] (0 where a face has no label).
    pub fn label_tet_faces(&self, tets: &mut TetMesh, node_params: &[Vector3<f64>]) {
        for face in &mut tets.faces {
            let p = face.nodes.map(|n| node_params[n]);
            let axis = (0..3).find(|&a| {
                let (lo, hi) = p
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                        (lo.min(q[a]), hi.max(q[a]))
                    });
                hi - lo < 1e-12
            });
            face.label = axis
                .and_then(|axis| self.face_label((p[0] + p[1] + p[2]) / 3.0, axis))
                .map_or(0, |l| l.id());
        }
    }
}

impl MgMesh {
    /// The grid position `[i, j, k]` of each node.
    pub fn node_grid_index(&self) -> Vec<[usize; 3]> {
        let find = |axis: usize, x: f64| self.grid[axis].partition_point(|&g| g < x);
        self.node_params
            .iter()
            .map(|p| [find(0, p.x), find(1, p.y), find(2, p.z)])
            .collect()
    }

    /// The labelled faces of the hexahedral mesh: its boundary faces, and the muscle-aponeurosis
    /// interfaces inside it (once, from the muscle side), in hexahedron order then
    /// [`CellFace::ALL`] order. The node sets of the FE boundary conditions (§4.3.3) are the
    /// nodes of the `ProximalEnd` and `DistalEnd` faces.
    pub fn labelled_hex_faces(&self, solid: &MgSolid) -> Vec<HexFace> {
        let [nu, nv, nw] = [0, 1, 2].map(|a| self.grid[a].len());
        let index = self.node_grid_index();
        let grid_id = |[i, j, k]: [usize; 3]| (k * nv + j) * nu + i;
        let mut node_of = vec![usize::MAX; nu * nv * nw];
        for (n, &g) in index.iter().enumerate() {
            node_of[grid_id(g)] = n;
        }
        // The cell of a hexahedron is the grid index of its first (lowest) node.
        let cells: Vec<[usize; 3]> = self.hex.hexes.iter().map(|h| index[h[0]]).collect();
        let mut kept = vec![false; nu * nv * nw];
        for &c in &cells {
            kept[grid_id(c)] = true;
        }
        let mut out = Vec::new();
        for (hex, &cell) in cells.iter().enumerate() {
            for face in CellFace::ALL {
                let Some(label) = solid.cell_face_label(&self.grid, cell, face) else {
                    continue;
                };
                let mut next = cell;
                let neighbour_kept = if face.plus {
                    next[face.axis] += 1;
                    next[face.axis] + 1 < self.grid[face.axis].len() && kept[grid_id(next)]
                } else {
                    next[face.axis] > 0 && {
                        next[face.axis] -= 1;
                        kept[grid_id(next)]
                    }
                };
                let interface = matches!(
                    label,
                    SurfaceLabel::SuperficialInterface | SurfaceLabel::DeepInterface
                );
                let from_muscle = self.hex.region[hex] == Region::Muscle.id();
                if !neighbour_kept || (interface && from_muscle) {
                    let nodes = face_nodes(cell, face).map(|g| node_of[grid_id(g)]);
                    out.push(HexFace { label, hex, nodes });
                }
            }
        }
        out
    }

    /// The tetrahedral split (six Kuhn tetrahedra per hexahedron) with its boundary faces labelled.
    pub fn labelled_tets(&self, solid: &MgSolid) -> TetMesh {
        let mut tets = self.hex.to_tets();
        solid.label_tet_faces(&mut tets, &self.node_params);
        tets
    }

    /// Volume of the hexahedra of `region` (each the sum of its Kuhn tetrahedra), mm³.
    pub fn region_volume(&self, region: Region) -> f64 {
        (0..self.hex.hexes.len())
            .filter(|&h| self.hex.region[h] == region.id())
            .map(|h| self.hex.hex_volume(h))
            .sum()
    }
}
