//! Laplace fibre-field solve (assembly + Jacobi PCG to 1e-8) on the pennate block of
//! `fascicle::mesh::samples` at three mesh sizes (tetrahedra = 6 nx ny nz).

use fascicle::flow::solve_laplace;
use fascicle::mesh::samples::{pennate_block, INSERTION, ORIGIN};

fn main() {
    divan::main();
}

/// Cells along (x, y, z); each size doubles the resolution of the last along every axis.
const SIZES: [[usize; 3]; 3] = [[12, 3, 40], [24, 6, 80], [48, 12, 160]];

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn assemble_and_solve(bencher: divan::Bencher, cells: [usize; 3]) {
    let mesh = pennate_block(cells);
    bencher.counter(mesh.nodes.len()).bench(|| {
        let potential =
            solve_laplace(&mesh, &[(ORIGIN, 1.0), (INSERTION, 0.0)], 1e-8).expect("solve");
        divan::black_box(potential.iterations)
    });
}
