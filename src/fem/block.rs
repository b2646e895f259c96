//! Structured meshes of a rectangular block, for verification problems and benchmarks (§4.3.3).
//!
//! `nx × ny × nz` cells over `[0, Lx] × [0, Ly] × [0, Lz]`; each cell is one HEX8 (FEBio node
//! order) or six TET4 of the Kuhn split along the cell diagonal `(0,0,0)–(1,1,1)`, which is
//! conforming because every cell is split the same way. Node `(i, j, k)` has index
//! `i + (nx+1)(j + (ny+1)k)`.
use super::model::ElementKind;
use nalgebra::Vector3;

/// Nodes and connectivity of a structured block.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockMesh {
    /// Node positions.
    pub nodes: Vec<Vector3<f64>>,
    /// Elements (zero-based node indices).
    pub elements: Vec<Vec<usize>>,
    /// Cells per direction.
    pub cells: [usize; 3],
}

impl BlockMesh {
    /// Index of grid node `(i, j, k)`.
    pub fn node(&self, i: usize, j: usize, k: usize) -> usize {
        let [nx, ny, _] = self.cells;
        i + (nx + 1) * (j + (ny + 1) * k)
    }

    /// Nodes with coordinate `axis` equal to `value` (within 1e-9 of the block size).
    pub fn nodes_on(&self, axis: usize, value: f64) -> Vec<usize> {
        let scale = self.nodes.iter().fold(1.0f64, |m, p| m.max(p.abs().max()));
        (0..self.nodes.len())
            .filter(|&n| (self.nodes[n][axis] - value).abs() <= 1e-9 * scale)
            .collect()
    }
}

/// A structured block mesh of HEX8 or TET4 elements.
pub fn block_mesh(cells: [usize; 3], size: Vector3<f64>, kind: ElementKind) -> BlockMesh {
    let [nx, ny, nz] = cells;
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(Vector3::new(
                    size.x * i as f64 / nx as f64,
                    size.y * j as f64 / ny as f64,
                    size.z * k as f64 / nz as f64,
                ));
            }
        }
    }
    let mut mesh = BlockMesh {
        nodes,
        elements: Vec::new(),
        cells,
    };
    let mut elements = Vec::new();
    use crate::mesh::grid::CORNERS;
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let at = |c: [usize; 3]| mesh.node(i + c[0], j + c[1], k + c[2]);
                match kind {
                    ElementKind::Hex8 => {
                        let e = CORNERS.iter().map(|&c| at(c)).collect();
                        elements.push(e);
                    }
                    ElementKind::Tet4 => {
                        for p in PERMS {
                            let mut c = [0usize; 3];
                            let mut v = vec![at(c)];
                            for &axis in &p {
                                c[axis] = 1;
                                v.push(at(c));
                            }
                            let x = |a: usize| mesh.nodes[v[a]];
                            let vol = (x(1) - x(0)).cross(&(x(2) - x(0))).dot(&(x(3) - x(0)));
                            if vol < 0.0 {
                                v.swap(1, 2);
                            }
                            elements.push(v);
                        }
                    }
                }
            }
        }
    }
    mesh.elements = elements;
    mesh
}
