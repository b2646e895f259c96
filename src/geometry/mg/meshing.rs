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
use crate::mesh::{mapped_grid, HexMesh, TetMesh};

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
