//! Verification of the continuation in material parameters (`fem::continuation`, used by the
//! stiffness sweep of §4.3.7) against an analytic answer: two neo-Hookean segments (ν = 0) in
//! series, stretched together. With λ = 0 the lateral stress vanishes at lateral stretch 1, so each
//! segment stretches homogeneously and the nominal stresses `μ (λ − 1/λ)` of the two are equal.
use fascicle::fem::block::{block_mesh, BlockMesh};
use fascicle::fem::material::{CoupledMaterial, Material};
use fascicle::fem::{
    continue_materials, solve, ContinuationControl, ElementBlock, ElementKind, FemError, FixedBc,
    LoadCurve, Model, Param, PrescribedBc,
};
use nalgebra::Vector3;

const STRETCH: f64 = 1.3;

fn neo_hookean(e: f64) -> Material {
    Material::Coupled {
        parts: vec![CoupledMaterial::neo_hookean(e, 0.0)],
    }
}

/// A 2 × 1 × 1 mm bar of four HEX8 along x: the first two cells material 0, the others material
/// 1; symmetry planes x = 0, y = 0, z = 0; the end x = 2 displaced to `STRETCH` × 2.
fn bar(e_first: f64, e_second: f64) -> (Model, BlockMesh) {
    let mesh = block_mesh([4, 1, 1], Vector3::new(2.0, 1.0, 1.0), ElementKind::Hex8);
    let (first, second): (Vec<_>, Vec<_>) = mesh
        .elements
        .iter()
        .cloned()
        .enumerate()
        .partition(|(_, e)| e.iter().map(|&n| mesh.nodes[n].x).sum::<f64>() / 8.0 < 1.0);
    let block = |name: &str, material: usize, cells: Vec<(usize, Vec<usize>)>| ElementBlock {
        name: name.into(),
        kind: ElementKind::Hex8,
        material,
        fibres: vec![Vector3::x(); cells.len()],
        connectivity: cells.into_iter().map(|(_, e)| e).collect(),
    };
    let mut model = Model {
        nodes: mesh.nodes.clone(),
        blocks: vec![block("a", 0, first), block("b", 1, second)],
        materials: vec![neo_hookean(e_first), neo_hookean(e_second)],
        material_names: vec!["a".into(), "b".into()],
        curves: vec![LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)])],
        ..Model::default()
    };
    for axis in 0..3 {
        let mut dofs = [false; 3];
        dofs[axis] = true;
        model.fixed.push(FixedBc {
            nodes: mesh.nodes_on(axis, 0.0),
            dofs,
        });
    }
    model.prescribed.push(PrescribedBc {
        nodes: mesh.nodes_on(0, 2.0),
        dof: 0,
        value: Param {
            value: 2.0 * (STRETCH - 1.0),
            curve: Some(0),
        },
    });
    model.control.rtol = 1e-20;
    (model, mesh)
}

/// The stretch of the first segment: `μ_a (λ_a − 1/λ_a) = μ_b (λ_b − 1/λ_b)`, `λ_a + λ_b = 2 STRETCH`.
fn analytic_first_stretch(e_first: f64, e_second: f64) -> f64 {
    let nominal = |e: f64, l: f64| 0.5 * e * (l - 1.0 / l);
    let gap = |la: f64| nominal(e_first, la) - nominal(e_second, 2.0 * STRETCH - la);
    let (mut lo, mut hi) = (1.0, 2.0 * STRETCH - 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gap(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

fn final_displacements(model: &Model) -> Vec<Vector3<f64>> {
    solve(model, &mut |_| {})
        .expect("the bar solves")
        .displacements
}

/// Mean x-displacement of the nodes at the interface x = 1 (= λ_a − 1).
fn interface_displacement(mesh: &BlockMesh, u: &[Vector3<f64>]) -> f64 {
    let nodes = mesh.nodes_on(0, 1.0);
    nodes.iter().map(|&n| u[n].x).sum::<f64>() / nodes.len() as f64
}

const CONTROL: ContinuationControl = ContinuationControl {
    initial_step: 0.25,
    min_step: 1e-3,
};

#[test]
fn continuation_reaches_the_analytic_equilibrium_of_the_target_materials() {
    let (homogeneous, mesh) = bar(1.0, 1.0);
    let start = final_displacements(&homogeneous);
    assert!((interface_displacement(&mesh, &start) - (STRETCH - 1.0)).abs() < 1e-10);
    for e_second in [20.0, 0.05] {
        let (target, _) = bar(1.0, e_second);
        let done = continue_materials(&homogeneous, 1.0, &start, &target.materials, &CONTROL)
            .expect("the continuation converges");
        let exact = analytic_first_stretch(1.0, e_second) - 1.0;
        let got = interface_displacement(&mesh, &done.state.displacements);
        assert!(
            (got - exact).abs() < 1e-8,
            "E_b = {e_second}: interface displacement {got}, analytic {exact}"
        );
        assert!(done.steps >= 1);
        // Path independence: the full load ramp with the target materials gives the same state.
        let direct = final_displacements(&target);
        let worst = direct
            .iter()
            .zip(&done.state.displacements)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-8,
            "E_b = {e_second}: ramp and continuation differ by {worst}"
        );
    }
}

/// A chain of continuations (the stiffness sweep's 1000 → 100 → 50 pattern: each target reached
/// from its neighbour's equilibrium, the model carrying the neighbour's materials) reaches the
/// same analytic equilibrium as one continuation over the whole distance.
#[test]
fn chained_continuations_reach_the_analytic_equilibrium() {
    let (homogeneous, mesh) = bar(1.0, 1.0);
    let start = final_displacements(&homogeneous);
    let mut from = homogeneous.clone();
    let mut state = start;
    for e_second in [0.2, 0.05] {
        let (target, _) = bar(1.0, e_second);
        let done = continue_materials(&from, 1.0, &state, &target.materials, &CONTROL)
            .expect("the link converges");
        state = done.state.displacements;
        from = target;
    }
    let exact = analytic_first_stretch(1.0, 0.05) - 1.0;
    let got = interface_displacement(&mesh, &state);
    assert!(
        (got - exact).abs() < 1e-8,
        "interface displacement {got}, analytic {exact}"
    );
}

#[test]
fn continuation_with_unchanged_materials_keeps_the_start_state() {
    let (model, _) = bar(1.0, 3.0);
    let start = final_displacements(&model);
    let done = continue_materials(&model, 1.0, &start, &model.materials, &CONTROL).unwrap();
    let worst = start
        .iter()
        .zip(&done.state.displacements)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "moved by {worst}");
}

#[test]
fn continuation_names_what_is_wrong_with_its_input() {
    let (model, _) = bar(1.0, 1.0);
    let start = final_displacements(&model);
    let err = |e: FemError| e.to_string();
    let short = continue_materials(&model, 1.0, &start[1..], &model.materials, &CONTROL);
    assert!(err(short.unwrap_err()).contains("start displacements"));
    let one = continue_materials(&model, 1.0, &start, &model.materials[..1], &CONTROL);
    assert!(err(one.unwrap_err()).contains("target materials"));
    let other = [
        model.materials[0].clone(),
        Material::Uncoupled {
            k: 1.0,
            parts: Vec::new(),
        },
    ];
    let kinds = continue_materials(&model, 1.0, &start, &other, &CONTROL);
    assert!(err(kinds.unwrap_err()).contains("material 2"));
    let bad = ContinuationControl {
        initial_step: 0.0,
        ..CONTROL
    };
    let step = continue_materials(&model, 1.0, &start, &model.materials, &bad);
    assert!(err(step.unwrap_err()).contains("initial_step"));
}
