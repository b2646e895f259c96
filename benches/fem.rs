//! Benchmarks of the finite-element core (§4.3.3): stiffness assembly and sparse factorisation +
//! solve on unit-block HEX8 meshes of the muscle material (three-field), ~10k and ~50k dofs; the
//! first steps of issue 19's pennate slab (3,367 nodes, HEX8 and TET4), the whole Newton path, by
//! the robust path and FEBio's algorithm, and the whole TET4 slab at three mesh sizes.
use fascicle::fem::block::block_mesh;
use fascicle::fem::material::{DevMaterial, Material};
use fascicle::fem::{
    linearize, ElementBlock, ElementKind, FixedBc, LoadCurve, Model, MuscleParams, Param,
};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

/// A unit block of `n³` HEX8 (3(n+1)³ dofs), base fixed, muscle; `active` gives activation 0.5
/// and a deformed state (indefinite stiffness: LBLᵀ), otherwise the reference state (Cholesky).
fn block(n: usize, active: bool) -> (Model, Vec<Vector3<f64>>) {
    let mesh = block_mesh([n, n, n], Vector3::new(1.0, 1.0, 1.0), ElementKind::Hex8);
    let ne = mesh.elements.len();
    let muscle = MuscleParams {
        activation: Param::constant(if active { 0.5 } else { 0.0 }),
        ..MuscleParams::dissertation()
    };
    let mut model = Model {
        nodes: mesh.nodes.clone(),
        blocks: vec![ElementBlock {
            name: "block".into(),
            kind: ElementKind::Hex8,
            material: 0,
            connectivity: mesh.elements.clone(),
            fibres: vec![Vector3::new(0.0, 0.3, 1.0).normalize(); ne],
        }],
        materials: vec![Material::Uncoupled {
            k: 10.0,
            parts: vec![DevMaterial::Muscle(muscle)],
        }],
        material_names: vec!["muscle".into()],
        curves: vec![LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)])],
        ..Model::default()
    };
    model.fixed.push(FixedBc {
        nodes: mesh.nodes_on(2, 0.0),
        dofs: [true; 3],
    });
    // A smooth non-trivial deformation to evaluate at.
    let s = if active { 1.0 } else { 0.0 };
    let u = mesh
        .nodes
        .iter()
        .map(|x| Vector3::new(0.02 * x.z * x.y, -0.01 * x.z, -0.05 * x.z * x.z) * s)
        .collect();
    (model, u)
}

#[divan::bench(args = [14, 25, 36], sample_count = 3, sample_size = 1)]
fn assemble(bencher: divan::Bencher, n: usize) {
    let (model, u) = block(n, true);
    bencher.bench_local(|| linearize(&model, &u, 1.0).unwrap().values.len());
}

fn factorise(bencher: divan::Bencher, n: usize, active: bool) {
    let (model, u) = block(n, active);
    let mut lin = linearize(&model, &u, 1.0).unwrap();
    // First solve: symbolic factorisation (reused afterwards, as in Newton iterations).
    let (_, kind) = lin.system.solve(&lin.values, &lin.residual).unwrap();
    eprintln!(
        "n = {n}: {} dofs, {} nonzeros, {kind:?}",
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

/// Numeric Cholesky + solve of a positive definite stiffness (symbolic factorisation reused).
#[divan::bench(args = [14, 25, 36], sample_count = 1, sample_size = 1)]
fn factorise_spd(bencher: divan::Bencher, n: usize) {
    factorise(bencher, n, false);
}

/// Indefinite stiffness of the activated, deformed muscle: failed Cholesky, then LBLᵀ + solve.
#[divan::bench(args = [14, 25], sample_count = 3, sample_size = 1)]
fn factorise_indefinite(bencher: divan::Bencher, n: usize) {
    factorise(bencher, n, true);
}

/// The first two steps (t = 0.04) of issue 19's pennate slab, 40 × 20 × 120 mm, 6 × 12 × 36
/// cells (3,367 nodes), activated, HEX8 three-field and TET4, by the robust path and by FEBio's
/// algorithm (`fem::Algorithm`): the whole Newton path.
#[divan::bench(
    args = ["hex8 robust", "hex8 febio", "tet4 robust", "tet4 febio"],
    sample_count = 1,
    sample_size = 1
)]
fn pennate_slab_two_steps(bencher: divan::Bencher, case: &str) {
    let mut model = slab(case, [6, 12, 36]);
    model.control.time_steps = 2;
    bencher.bench_local(|| steps_reached(&model));
}

/// The steps `model` takes, also where the run stops early (said on stderr: a stopped run's time
/// is not comparable with a finished one's).
fn steps_reached(model: &Model) -> usize {
    match fascicle::fem::solve(model, &mut |_| {}) {
        Ok(run) => run.steps,
        Err(e) => {
            eprintln!("the run stops: {e}");
            0
        }
    }
}

/// The whole activated TET4 slab by FEBio's algorithm at three mesh sizes (the cost exponent in
/// dofs: 3 × 6 × 18, 6 × 12 × 36 and 8 × 16 × 48 cells).
#[divan::bench(args = [3, 6, 8], sample_count = 1, sample_size = 1)]
fn pennate_slab_tet4_febio_sizes(bencher: divan::Bencher, nx: usize) {
    let model = slab("tet4 febio", [nx, 2 * nx, 6 * nx]);
    bencher.bench_local(|| steps_reached(&model));
}

/// The pennate slab of `case` ("hex8|tet4 robust|febio") on `cells`, dtmax 0.02.
fn slab(case: &str, cells: [usize; 3]) -> Model {
    use fascicle::fem::slab::{pennate_slab, SlabParams};
    use fascicle::fem::{Algorithm, QuasiNewton};
    let kind = if case.starts_with("hex8") {
        ElementKind::Hex8
    } else {
        ElementKind::Tet4
    };
    let mut model = pennate_slab(&SlabParams {
        kind,
        cells,
        dtmax: 0.02,
        ..SlabParams::default()
    });
    if case.ends_with("febio") {
        model.control.algorithm = Algorithm::Febio(QuasiNewton::default());
    }
    model
}
