//! Round trip `.feb` write → read → same model and same answer; VTU output structure.
use fascicle::fem::block::block_mesh;
use fascicle::fem::material::{CoupledMaterial, DevMaterial, FiberExpPow, Material};
use fascicle::fem::{
    parse_feb, read_feb, solve, write_feb, write_vtu, Algorithm, ElementBlock, ElementKind,
    FixedBc, LoadCurve, Model, MuscleParams, NodalLoad, Param, PrescribedBc, QuasiNewton,
    StepResult,
};
use nalgebra::Vector3;
use std::path::Path;

fn run(model: &Model) -> Vec<StepResult> {
    let mut steps = Vec::new();
    solve(model, &mut |s| steps.push(s.clone())).unwrap();
    steps
}

/// Same steps, displacements and stresses to relative `tol`.
fn assert_same_answer(a: &[StepResult], b: &[StepResult], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.time, y.time);
        for (u, v) in x.displacements.iter().zip(&y.displacements) {
            assert!((u - v).norm() <= tol * (1.0 + u.norm()));
        }
        for (s, t) in x.element_stress.iter().zip(&y.element_stress) {
            assert!((s - t).norm() <= tol * (1e-6 + s.norm()), "{s} vs {t}");
        }
    }
}

#[test]
fn febio_case_round_trips_to_the_same_answer() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference/febio-cases/A_tet4_sym_stretch_act.feb");
    let first = read_feb(&path).unwrap();
    let text = write_feb(&first.model, &first.logs);
    let second = parse_feb(&text, "written.feb").unwrap();
    assert_eq!(first.model.nodes, second.model.nodes);
    assert_eq!(first.model.materials, second.model.materials);
    assert_eq!(first.model.curves, second.model.curves);
    assert_eq!(first.model.control, second.model.control);
    assert_eq!(first.logs, second.logs);
    assert_same_answer(&run(&first.model), &run(&second.model), 1e-14);
}

fn two_block_model() -> Model {
    let hex = block_mesh([2, 2, 3], Vector3::new(2.0, 1.0, 3.0), ElementKind::Hex8);
    let tet = block_mesh([2, 1, 3], Vector3::new(2.0, 0.3, 3.0), ElementKind::Tet4);
    // Glue the aponeurosis block onto the muscle's y = 1 face: coincident nodes are shared.
    let mut nodes = hex.nodes.clone();
    let map: Vec<usize> = tet
        .nodes
        .iter()
        .map(|x| {
            let x = x + Vector3::new(0.0, 1.0, 0.0);
            match (0..hex.nodes.len()).find(|&i| (hex.nodes[i] - x).norm() < 1e-12) {
                Some(i) => i,
                None => {
                    nodes.push(x);
                    nodes.len() - 1
                }
            }
        })
        .collect();
    let tets: Vec<Vec<usize>> = tet
        .elements
        .iter()
        .map(|e| e.iter().map(|&n| map[n]).collect())
        .collect();
    let nh = hex.elements.len();
    let nt = tets.len();
    let muscle = MuscleParams {
        activation: Param {
            value: 0.05,
            curve: Some(1),
        },
        ..MuscleParams::dissertation()
    };
    let mut model = Model {
        nodes,
        blocks: vec![
            ElementBlock {
                name: "muscle".into(),
                kind: ElementKind::Hex8,
                material: 0,
                connectivity: hex.elements.clone(),
                fibres: (0..nh)
                    .map(|e| Vector3::new(0.3, 0.1 * e as f64 / nh as f64, 1.0).normalize())
                    .collect(),
            },
            ElementBlock {
                name: "apo".into(),
                kind: ElementKind::Tet4,
                material: 1,
                connectivity: tets,
                fibres: vec![Vector3::z(); nt],
            },
        ],
        materials: vec![
            Material::Uncoupled {
                k: 10.0,
                parts: vec![DevMaterial::Muscle(muscle)],
            },
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(100.0, 0.3),
                    CoupledMaterial::FiberExpPow {
                        fiber: FiberExpPow {
                            alpha: 0.0,
                            beta: 2.5,
                            ksi: 5.0,
                        },
                        lam0: 1.0,
                    },
                ],
            },
        ],
        material_names: vec!["muscle".into(), "apo".into()],
        curves: vec![
            LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)]),
            LoadCurve::linear(vec![(0.0, 0.0), (0.5, 0.0), (1.0, 0.5)]),
        ],
        ..Model::default()
    };
    model.fixed.push(FixedBc {
        nodes: hex.nodes_on(2, 0.0),
        dofs: [true; 3],
    });
    let top: Vec<usize> = hex.nodes_on(2, 3.0);
    model.prescribed.push(PrescribedBc {
        nodes: top.clone(),
        dof: 2,
        value: Param {
            value: 0.05,
            curve: Some(0),
        },
    });
    model.loads.push(NodalLoad {
        nodes: vec![top[0]],
        force: Vector3::new(1e-4, 0.0, 0.0),
        curve: Some(0),
    });
    model.node_sets.insert("top".into(), top);
    model.control.time_steps = 5;
    model.control.step_size = 0.2;
    model.control.dtmax = 0.2;
    model
}

#[test]
fn code_built_model_round_trips_with_per_element_fibres() {
    let model = two_block_model();
    let text = write_feb(&model, &[]);
    let back = parse_feb(&text, "written.feb").unwrap().model;
    assert_eq!(model.nodes, back.nodes);
    // Muscle parameters come back exactly; neo-Hookean (μ, λ) pass through (E, ν) and may lose
    // the last bit.
    assert_eq!(model.materials[0], back.materials[0]);
    assert_same_materials(&model.materials[1], &back.materials[1]);
    for (a, b) in model.blocks.iter().zip(&back.blocks) {
        assert_eq!(a.connectivity, b.connectivity);
        assert_eq!(a.kind, b.kind);
        for (f, g) in a.fibres.iter().zip(&b.fibres) {
            assert!((f - g).norm() < 1e-15, "fibre {f:?} came back as {g:?}");
        }
    }
    // A code-built model is solved by the robust path, which FEBio does not have: the file asks
    // for FEBio's defaults (BFGS, max_ups 10), and so does the model read back.
    assert_eq!(model.control.algorithm, Algorithm::Robust);
    assert_eq!(
        back.control.algorithm,
        Algorithm::Febio(QuasiNewton::default())
    );
    assert!(text.contains("<qn_method type=\"BFGS\">"));
    // Given the same algorithm, the same answer ((μ, λ) differ in the last bit after passing
    // through (E, ν): allow round-off).
    let mut as_febio = model.clone();
    as_febio.control.algorithm = back.control.algorithm;
    assert_same_answer(&run(&as_febio), &run(&back), 1e-9);
    // Writing the read-back model again gives a model with the same solution.
    let again = parse_feb(&write_feb(&back, &[]), "again.feb")
        .unwrap()
        .model;
    assert_same_materials(&again.materials[1], &model.materials[1]);
}

fn assert_same_materials(a: &Material, b: &Material) {
    let (Material::Coupled { parts: pa }, Material::Coupled { parts: pb }) = (a, b) else {
        panic!("expected coupled")
    };
    for (x, y) in pa.iter().zip(pb) {
        match (x, y) {
            (
                CoupledMaterial::NeoHookean { mu: m1, lambda: l1 },
                CoupledMaterial::NeoHookean { mu: m2, lambda: l2 },
            ) => {
                assert!((m1 - m2).abs() < 1e-14 * m1 && (l1 - l2).abs() < 1e-14 * l1);
            }
            _ => assert_eq!(x, y),
        }
    }
}

#[test]
fn vtu_has_every_point_cell_and_field() {
    let model = two_block_model();
    let steps = run(&model);
    let last = steps.last().unwrap();
    let vtu = write_vtu(&model, last);
    let ne = model.element_count();
    assert!(vtu.contains(&format!(
        "NumberOfPoints=\"{}\" NumberOfCells=\"{ne}\"",
        model.nodes.len()
    )));
    for name in [
        "displacement",
        "stress",
        "\"J\"",
        "fibre",
        "connectivity",
        "offsets",
        "types",
    ] {
        assert!(vtu.contains(name), "missing {name}");
    }
    let types = vtu
        .split("Name=\"types\" format=\"ascii\">\n")
        .nth(1)
        .unwrap()
        .split("</DataArray>")
        .next()
        .unwrap();
    let t: Vec<&str> = types.lines().collect();
    assert_eq!(t.len(), ne);
    assert_eq!(
        t.iter().filter(|&&x| x == "12").count(),
        model.blocks[0].connectivity.len()
    );
    assert_eq!(
        t.iter().filter(|&&x| x == "10").count(),
        model.blocks[1].connectivity.len()
    );
}
