//! Sample meshes for benchmarks, examples and closed-form tests: the parallelogram slab of the
//! uniform-flux closed form ([`parallelogram_slab`], the bundled mesh of the README's own-muscle
//! example), and a block the size of the ex vivo MG model of §3.3.2
//! (60 mm wide, 11.43 mm thick, 277 mm long) with a unipennate arrangement of its aponeuroses:
//! the origin (label [`ORIGIN`]) covers the proximal half of the superficial face `y = 11.43`, the
//! insertion (label [`INSERTION`]) the distal half of the deep face `y = 0`; every other boundary
//! face is a slip wall (label [`WALL`]). It is not a model of any chapter, only a realistic load.

use nalgebra::Vector3;

use super::grid::{linspace, mapped_grid};
use super::tet::TetMesh;

/// Label of the origin surface (φ = 1).
pub const ORIGIN: u32 = 1;
/// Label of the insertion surface (φ = 0).
pub const INSERTION: u32 = 2;
/// Label of the slip walls.
pub const WALL: u32 = 3;
/// Block dimensions (x width, y thickness, z length), mm.
pub const BLOCK_MM: [f64; 3] = [60.0, 11.43, 277.0];

/// The pennate block with `cells = [nx, ny, nz]` hexahedra along x, y, z (six tetrahedra each).
pub fn pennate_block(cells: [usize; 3]) -> TetMesh {
    let [lx, ly, lz] = BLOCK_MM;
    let mut mesh = mapped_grid(
        &linspace(0.0, lx, cells[0]),
        &linspace(0.0, ly, cells[1]),
        &linspace(0.0, lz, cells[2]),
        |p| p,
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|c: Vector3<f64>, n: Vector3<f64>| {
        if n.y > 0.99 && c.z > 0.5 * lz {
            ORIGIN
        } else if n.y < -0.99 && c.z < 0.5 * lz {
            INSERTION
        } else {
            WALL
        }
    });
    mesh
}

/// The surface names of [`parallelogram_slab`].
pub const SLAB_ORIGIN: &str = "superficial_aponeurosis";
pub const SLAB_INSERTION: &str = "deep_aponeurosis";

/// A parallelogram slab, the closed-form case of the uniform-flux field (FIBRE-FIELDS.md): width
/// `size[0]` (x), thickness `size[1]` (y), length `size[2]` (z), the superficial face `y = T`
/// shifted by `offset` along z against the deep face `y = 0`, so that the sides are parallel to
/// `(0, T, offset)`. Surfaces [`SLAB_ORIGIN`] (the superficial face) and [`SLAB_INSERTION`] (the
/// deep face); one region `muscle`; `cells` hexahedra along x, y, z, each HEX8, or split into
/// six Kuhn tetrahedra when `tets`. Uniform flux in at one face and out at the other gives the
/// constant field along the sides: fibres of length `√(T² + offset²)` at `atan(T / offset)` to
/// the faces.
pub fn parallelogram_slab(
    cells: [usize; 3],
    size: [f64; 3],
    offset: f64,
    tets: bool,
) -> crate::mesh::volume::VolumeMesh {
    use crate::fem::model::ElementKind;
    use crate::mesh::volume::{Cell, VolumeMesh};
    let [lx, ly, lz] = size;
    let hex = mapped_grid(
        &linspace(0.0, lx, cells[0]),
        &linspace(0.0, ly, cells[1]),
        &linspace(0.0, lz, cells[2]),
        |p| Vector3::new(p.x, p.y, p.z + offset * p.y / ly),
        |_, _| true,
        |_, _| 0,
    );
    let mut mesh = VolumeMesh {
        nodes: hex.nodes.clone(),
        regions: vec!["muscle".to_string()],
        ..VolumeMesh::default()
    };
    let nodes = hex.nodes.clone();
    let at = |n: usize, y: f64| (nodes[n].y - y).abs() < 1e-9 * ly;
    let (mut top, mut bottom) = (Vec::new(), Vec::new());
    if tets {
        let t = hex.to_tets();
        for tet in &t.tets {
            mesh.cells.push(Cell {
                kind: ElementKind::Tet4,
                nodes: tet.to_vec(),
                region: 0,
            });
        }
        for f in &t.faces {
            if f.nodes.iter().all(|&n| at(n, ly)) {
                top.push(f.nodes.to_vec());
            } else if f.nodes.iter().all(|&n| at(n, 0.0)) {
                bottom.push(f.nodes.to_vec());
            }
        }
    } else {
        for h in &hex.hexes {
            mesh.cells.push(Cell {
                kind: ElementKind::Hex8,
                nodes: h.to_vec(),
                region: 0,
            });
            let top_face = [3, 2, 6, 7].map(|i| h[i]);
            if top_face.iter().all(|&n| at(n, ly)) {
                top.push(top_face.to_vec());
            }
            let bottom_face = [0, 4, 5, 1].map(|i| h[i]);
            if bottom_face.iter().all(|&n| at(n, 0.0)) {
                bottom.push(bottom_face.to_vec());
            }
        }
    }
    mesh.surfaces.insert(SLAB_ORIGIN.to_string(), top);
    mesh.surfaces.insert(SLAB_INSERTION.to_string(), bottom);
    mesh
}

/// The closed surface of the box `[lo, hi]` as twelve outward-wound triangles (two per face),
/// as an STL solid or a signed-volume test wants it.
pub fn box_surface(lo: [f64; 3], hi: [f64; 3]) -> Vec<[Vector3<f64>; 3]> {
    // Corner i has x from bit 0, y from bit 1, z from bit 2; each quad runs outward.
    let corner = |i: usize| {
        let pick = |bit: usize, k: usize| if i >> bit & 1 == 1 { hi[k] } else { lo[k] };
        Vector3::new(pick(0, 0), pick(1, 1), pick(2, 2))
    };
    const QUADS: [[usize; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    QUADS
        .iter()
        .flat_map(|q| {
            let [a, b, c, d] = q.map(corner);
            [[a, b, c], [a, c, d]]
        })
        .collect()
}
