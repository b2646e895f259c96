//! Writes the pennate slab of issue 19 (`fem::slab::pennate_slab`: a muscle block between two
//! aponeurosis layers, 40 × 20 × 120 mm) as an FEBio 4 `.feb`, for side-by-side runs with FEBio
//! and for measuring `fascicle fem`'s memory and speed on the 3,000-4,000-node class.
//!
//! `cargo run --release --example pennate_slab_feb -- hex8|tet4 NX NY NZ DTMAX OUT.feb`
//! (the case: `hex8 6 12 36 0.02 slab_hex8.feb`, 3,367 nodes; `tet4 6 12 36 0.02`).

use fascicle::fem::slab::{pennate_slab, SlabParams};
use fascicle::fem::{write_feb, ElementKind};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: pennate_slab_feb hex8|tet4 NX NY NZ DTMAX OUT.feb";
    if args.len() != 6 {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let kind = match args[0].as_str() {
        "hex8" => ElementKind::Hex8,
        "tet4" => ElementKind::Tet4,
        other => {
            eprintln!("element type {other:?}: expected hex8 or tet4; {usage}");
            std::process::exit(2);
        }
    };
    let number = |i: usize| -> f64 {
        args[i].parse().unwrap_or_else(|_| {
            eprintln!("argument {i} ({:?}) is not a number; {usage}", args[i]);
            std::process::exit(2);
        })
    };
    let cells = [number(1) as usize, number(2) as usize, number(3) as usize];
    let model = pennate_slab(&SlabParams {
        kind,
        cells,
        dtmax: number(4),
        ..SlabParams::default()
    });
    if let Err(e) = std::fs::write(&args[5], write_feb(&model, &[])) {
        eprintln!("error: {}: {e}", args[5]);
        std::process::exit(1);
    }
    eprintln!(
        "wrote {}: {} nodes, {} elements",
        args[5],
        model.nodes.len(),
        model.element_count()
    );
}
