//! The fibre-field formulations (`fascicle::flow::solve_field`: uniform flux, 1 / 0 potential,
//! Stokes) on the pennate block of `fascicle::mesh::samples` at three mesh sizes, each doubling
//! the resolution of the last along every axis (tetrahedra = 6 nx ny nz), so the cost exponent in
//! the node count follows from consecutive sizes. The solve includes the fibre field's recovery.

use fascicle::flow::{solve_field, FieldSettings, Formulation};
use fascicle::mesh::samples::{pennate_block, INSERTION, ORIGIN};

fn main() {
    divan::main();
}

const SIZES: [[usize; 3]; 3] = [[6, 2, 20], [12, 3, 40], [24, 6, 80]];

fn solve(formulation: Formulation, bencher: divan::Bencher, cells: [usize; 3]) {
    let mesh = pennate_block(cells);
    let settings = FieldSettings {
        formulation,
        tolerance: 1e-10,
        origin_potential: 1.0,
        insertion_potential: 0.0,
        stokes_friction: 1e-6,
    };
    bencher.counter(mesh.nodes.len()).bench(|| {
        let solved = solve_field(&mesh, &[ORIGIN], &[INSERTION], &settings).expect("solve");
        divan::black_box(solved.iterations)
    });
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn uniform_flux(bencher: divan::Bencher, cells: [usize; 3]) {
    solve(Formulation::UniformFlux, bencher, cells);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn potential(bencher: divan::Bencher, cells: [usize; 3]) {
    solve(Formulation::Potential, bencher, cells);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn stokes(bencher: divan::Bencher, cells: [usize; 3]) {
    solve(Formulation::Stokes, bencher, cells);
}
