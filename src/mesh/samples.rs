//! Sample meshes for benchmarks and examples: a block the size of the ex vivo MG model of §3.3.2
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
