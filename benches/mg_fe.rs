//! Benchmark of one Newton iteration of chapter 4's MG contraction (§4.3.3) on the chapter's own
//! mesh (4,322 nodes, 3,300 HEX8): the stiffness assembly and the sparse factorisation + solve at
//! the reference state with activation 0.5, for the labelled calibration `[fe.calibration]` that
//! the contracted states come from. A whole solve is 30 steps of a few iterations each (plus
//! cut-back attempts): its wall time is in report/timings.json. `cargo bench --bench mg_fe`.
use fascicle::fem::{linearize, Linearization};
use fascicle::mg_model::contraction::build;
use fascicle::mg_model::ModelInputs;
use nalgebra::Vector3;
use std::path::Path;

fn main() {
    divan::main();
}

fn linearization() -> (fascicle::fem::Model, Vec<Vector3<f64>>, Linearization) {
    let text = std::fs::read_to_string("chapters/mg_model/inputs.toml").expect("inputs.toml");
    let inputs: ModelInputs =
        fascicle::inputs::parse(Path::new("inputs.toml"), &text).expect("valid inputs");
    let e = inputs.fe.aponeurosis.youngs_modulus_mpa;
    let spec = inputs
        .calibrated_spec(e)
        .unwrap_or_else(|| inputs.fe_spec(e));
    let model = build(&spec).expect("the FE model builds").model;
    let u = vec![Vector3::zeros(); model.nodes.len()];
    let lin = linearize(&model, &u, 0.5).expect("assembles");
    (model, u, lin)
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn assemble(bencher: divan::Bencher) {
    let (model, u, _) = linearization();
    bencher.bench_local(|| linearize(&model, &u, 0.5).unwrap().values.len());
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn factorise_and_solve(bencher: divan::Bencher) {
    let (_, _, mut lin) = linearization();
    let (_, kind) = lin.system.solve(&lin.values, &lin.residual).unwrap();
    eprintln!(
        "{} dofs, {} nonzeros, {kind:?}",
        lin.residual.len(),
        lin.system.nnz()
    );
    bencher.bench_local(|| {
        lin.system
            .solve(&lin.values, &lin.residual)
            .unwrap()
            .0
            .len()
    });
}
