//! Writes the README's own-muscle example mesh: a pennate slab, 20 mm wide, 10 mm thick and 60 mm
//! long, its superficial face shifted 30 mm along its length against the deep face
//! (`fascicle::mesh::samples::parallelogram_slab`), as a Gmsh 4.1 ASCII mesh of 8 × 4 × 24 HEX8
//! with the physical surfaces `superficial_aponeurosis` and `deep_aponeurosis`. Under uniform flux
//! its fibres are straight, 31.623 mm (√(10² + 30²)) long at 18.435° (atan(10 / 30)).
//!
//! `cargo run --release --example pennate_slab_mesh [OUT.msh]` (default
//! `examples/data/pennate_slab.msh`, the file the repository holds).

use fascicle::mesh::samples::parallelogram_slab;

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/data/pennate_slab.msh".to_string());
    let mesh = parallelogram_slab([8, 4, 24], [20.0, 10.0, 60.0], 30.0, false);
    let text = fascicle::formats::msh::write(&mesh);
    if let Err(e) = std::fs::write(&out, text) {
        eprintln!("error: {out}: {e}");
        std::process::exit(1);
    }
    eprintln!(
        "wrote {out}: {} nodes, {} hexahedra",
        mesh.nodes.len(),
        mesh.cells.len()
    );
}
