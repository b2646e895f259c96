//! `trace_all` of 200 seeds on the mid-thickness plane of the pennate block of
//! `fascicle::mesh::samples`, at three mesh sizes (the field is solved once per size, untimed).

use fascicle::flow::{solve_laplace, FibreField};
use fascicle::mesh::samples::{pennate_block, BLOCK_MM, INSERTION, ORIGIN};
use fascicle::tract::{trace_all, TractSettings};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

const SIZES: [[usize; 3]; 3] = [[12, 3, 40], [24, 6, 80], [48, 12, 160]];

fn seeds() -> Vec<Vector3<f64>> {
    let [lx, ly, lz] = BLOCK_MM;
    (0..10)
        .flat_map(|i| {
            (0..20).map(move |k| {
                Vector3::new(
                    lx * (i as f64 + 0.5) / 10.0,
                    0.5 * ly,
                    lz * (k as f64 + 0.5) / 20.0,
                )
            })
        })
        .collect()
}

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn trace_200_seeds(bencher: divan::Bencher, cells: [usize; 3]) {
    let mesh = pennate_block(cells);
    let potential = solve_laplace(&mesh, &[(ORIGIN, 1.0), (INSERTION, 0.0)], 1e-10).expect("solve");
    let field = FibreField::with_walls(&mesh, &potential.phi, &[ORIGIN, INSERTION]);
    let seeds = seeds();
    let settings = TractSettings::default();
    bencher.bench(|| divan::black_box(trace_all(&field, &seeds, &settings)));
}
