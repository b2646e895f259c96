//! Structured, mapped hexahedral grids (§3.3.2, §4.3.2: the reconstructed solids are maps of a
//! parameter box).
//!
//! Parameter values `u_0 < … < u_{nu−1}`, `v_0 < …`, `w_0 < …` span cells `(i, j, k)` with corners
//! `ξ = (u_{i+a}, v_{j+b}, w_{k+c})`, `a, b, c ∈ {0, 1}`; each corner is mapped to space by
//! `x = M(ξ)`. Cells the caller does not keep (slits, holes) are dropped, then nodes that no kept
//! cell uses. A hexahedron's nodes are in VTK/FEBio order: 0..3 the bottom face (`w = w_k`)
//! counter-clockwise seen from above, `(0,0), (1,0), (1,1), (0,1)` in `(a, b)`, and 4..7 the same
//! on the top face. Where `M` preserves orientation (positive Jacobian determinant) every cell is
//! positively oriented.
//!
//! The volume of a hexahedron is the sum of its six Kuhn tetrahedra (the same split as
//! [`HexMesh::to_tets`]), so the volume of a grid and of its tetrahedral mesh agree exactly.

use nalgebra::Vector3;

use super::tet::{signed_tet_volume, TetMesh};

/// A hexahedral mesh: nodes, 8-node cells in VTK order, and a region label per cell.
#[derive(Debug, Clone, PartialEq)]
pub struct HexMesh {
    pub nodes: Vec<Vector3<f64>>,
    pub hexes: Vec<[usize; 8]>,
    pub region: Vec<u32>,
}

/// Local corner offsets `(a, b, c)` of the eight hexahedron nodes in VTK order.
pub const CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// The six Kuhn tetrahedra of a hexahedron (local VTK node numbers), all sharing the diagonal
/// 0–6, each positively oriented on the unit cube. Tetrahedron `σ` runs 0 → 0+e_σ1 → … → 6 along
/// the axes in the order of permutation `σ`; odd permutations have their last two inner nodes
/// swapped to keep the orientation positive. Every face of the hexahedron is cut along its diagonal
/// through the face's lowest `(a, b, c)` corner, so neighbouring cells of a structured grid split
/// their shared face the same way: the split is conforming.
pub const KUHN_TETS: [[usize; 4]; 6] = [
    [0, 1, 2, 6], // x, y, z
    [0, 5, 1, 6], // x, z, y (odd)
    [0, 2, 3, 6], // y, x, z (odd)
    [0, 3, 7, 6], // y, z, x
    [0, 4, 5, 6], // z, x, y
    [0, 7, 4, 6], // z, y, x (odd)
];

/// A structured grid in parameter space: the parameter values along each axis (strictly
/// increasing), mapped to space by `map`; cells for which `keep(i, j, k, centre_param)` is false
/// are left out (that is how slits/holes are cut); `region(i,j,k,centre_param)` labels cells.
/// Nodes not used by any kept cell are dropped; node order is deterministic (k, then j, then i).
///
/// An axis with fewer than two values has no cells, and the mesh is then empty. Values that are not
/// increasing give inverted cells, which [`TetMesh::min_quality`] reports as non-positive.
pub fn mapped_grid(
    u: &[f64],
    v: &[f64],
    w: &[f64],
    map: impl Fn(Vector3<f64>) -> Vector3<f64>,
    keep: impl Fn([usize; 3], Vector3<f64>) -> bool,
    region: impl Fn([usize; 3], Vector3<f64>) -> u32,
) -> HexMesh {
    let (nu, nv, nw) = (u.len(), v.len(), w.len());
    if nu < 2 || nv < 2 || nw < 2 {
        return HexMesh {
            nodes: Vec::new(),
            hexes: Vec::new(),
            region: Vec::new(),
        };
    }
    let grid_node = |i: usize, j: usize, k: usize| (k * nv + j) * nu + i;
    let mut kept_cells: Vec<([usize; 3], u32)> = Vec::new();
    let mut used = vec![false; nu * nv * nw];
    for k in 0..nw - 1 {
        for j in 0..nv - 1 {
            for i in 0..nu - 1 {
                let centre = Vector3::new(
                    0.5 * (u[i] + u[i + 1]),
                    0.5 * (v[j] + v[j + 1]),
                    0.5 * (w[k] + w[k + 1]),
                );
                if !keep([i, j, k], centre) {
                    continue;
                }
                kept_cells.push(([i, j, k], region([i, j, k], centre)));
                for [a, b, c] in CORNERS {
                    used[grid_node(i + a, j + b, k + c)] = true;
                }
            }
        }
    }
    // Renumber the used grid nodes in grid order (k slowest, i fastest).
    let mut new_index = vec![usize::MAX; used.len()];
    let mut nodes = Vec::new();
    for (k, &wk) in w.iter().enumerate() {
        for (j, &vj) in v.iter().enumerate() {
            for (i, &ui) in u.iter().enumerate() {
                let g = grid_node(i, j, k);
                if used[g] {
                    new_index[g] = nodes.len();
                    nodes.push(map(Vector3::new(ui, vj, wk)));
                }
            }
        }
    }
    let hexes = kept_cells
        .iter()
        .map(|&([i, j, k], _)| CORNERS.map(|[a, b, c]| new_index[grid_node(i + a, j + b, k + c)]))
        .collect();
    let region = kept_cells.iter().map(|&(_, r)| r).collect();
    HexMesh {
        nodes,
        hexes,
        region,
    }
}

impl HexMesh {
    /// Splits every hexahedron into its six Kuhn tetrahedra ([`KUHN_TETS`]); tetrahedron
    /// `6 h + s` comes from hexahedron `h` and inherits its region. The split is conforming for
    /// grids from [`mapped_grid`] (neighbouring cells share local orientation). Boundary faces are
    /// found and left unlabelled (label 0).
    pub fn to_tets(&self) -> TetMesh {
        let mut tets = Vec::with_capacity(6 * self.hexes.len());
        let mut region = Vec::with_capacity(6 * self.hexes.len());
        for (hex, &r) in self.hexes.iter().zip(&self.region) {
            for local in KUHN_TETS {
                tets.push(local.map(|n| hex[n]));
                region.push(r);
            }
        }
        TetMesh::new(self.nodes.clone(), tets, region)
    }

    /// Volume of hexahedron `h`: the sum of its six Kuhn tetrahedra (exact for trilinear cells
    /// whose faces are planar, and the volume of the tetrahedral mesh in every case).
    pub fn hex_volume(&self, h: usize) -> f64 {
        let hex = &self.hexes[h];
        KUHN_TETS
            .iter()
            .map(|t| {
                signed_tet_volume(
                    &self.nodes[hex[t[0]]],
                    &self.nodes[hex[t[1]]],
                    &self.nodes[hex[t[2]]],
                    &self.nodes[hex[t[3]]],
                )
            })
            .sum()
    }

    /// Total volume (sequential sum over cells in order).
    pub fn volume(&self) -> f64 {
        (0..self.hexes.len()).map(|h| self.hex_volume(h)).sum()
    }
}

/// `n + 1` equally spaced values from `a` to `b` (a helper for building parameter axes).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 0 {
        return vec![a];
    }
    (0..=n)
        .map(|i| {
            if i == n {
                b
            } else {
                a + (b - a) * i as f64 / n as f64
            }
        })
        .collect()
}
