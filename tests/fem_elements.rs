//! Element and solver verification: patch test on a distorted mesh, rigid rotation, quadratic
//! Newton convergence, volumetric locking of TET4 and its cure by three-field HEX8.
use fascicle::fem::block::{block_mesh, BlockMesh};
use fascicle::fem::material::{CoupledMaterial, DevMaterial, Material};
use fascicle::fem::{
    solve, ElementBlock, ElementKind, FixedBc, LoadCurve, Model, MuscleParams, NodalLoad, Param,
    PrescribedBc,
};
use nalgebra::{Matrix3, Vector3};

fn model_of(mesh: &BlockMesh, kind: ElementKind, material: Material) -> Model {
    let n = mesh.elements.len();
    Model {
        nodes: mesh.nodes.clone(),
        blocks: vec![ElementBlock {
            name: "block".into(),
            kind,
            material: 0,
            connectivity: mesh.elements.clone(),
            fibres: vec![Vector3::new(1.0, 0.3, 0.2).normalize(); n],
        }],
        materials: vec![material],
        material_names: vec!["m".into()],
        curves: vec![LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)])],
        ..Model::default()
    }
}

/// Prescribes `u = g(X)` on the given nodes (all three dofs), ramped by curve 0.
fn prescribe(model: &mut Model, nodes: &[usize], g: impl Fn(&Vector3<f64>) -> Vector3<f64>) {
    for &n in nodes {
        let u = g(&model.nodes[n]);
        for d in 0..3 {
            model.prescribed.push(PrescribedBc {
                nodes: vec![n],
                dof: d,
                value: Param {
                    value: u[d],
                    curve: Some(0),
                },
            });
        }
    }
}

fn boundary(mesh: &BlockMesh) -> Vec<usize> {
    let [nx, ny, nz] = mesh.cells;
    let mut b = Vec::new();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                if i == 0 || j == 0 || k == 0 || i == nx || j == ny || k == nz {
                    b.push(mesh.node(i, j, k));
                }
            }
        }
    }
    b
}

fn materials() -> Vec<(&'static str, Material)> {
    let muscle = MuscleParams {
        activation: Param {
            value: 0.8,
            curve: Some(0),
        },
        ..MuscleParams::dissertation()
    };
    vec![
        (
            "muscle",
            Material::Uncoupled {
                k: 10.0,
                parts: vec![DevMaterial::Muscle(muscle)],
            },
        ),
        (
            "mooney-rivlin",
            Material::Uncoupled {
                k: 100.0,
                parts: vec![DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.3 }],
            },
        ),
        (
            "neo-hookean",
            Material::Coupled {
                parts: vec![CoupledMaterial::neo_hookean(10.0, 0.3)],
            },
        ),
    ]
}

#[test]
fn patch_test_reproduces_a_homogeneous_deformation_on_a_distorted_mesh() {
    let a = Matrix3::new(0.08, 0.03, -0.02, 0.01, -0.05, 0.04, 0.02, 0.015, 0.06);
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        for (name, mat) in materials() {
            let mut mesh = block_mesh([3, 3, 3], Vector3::new(1.0, 1.2, 0.9), kind);
            // Distort the interior nodes.
            for (idx, (i, j, k)) in [(1, 1, 1), (2, 1, 2), (1, 2, 2), (2, 2, 1)]
                .into_iter()
                .enumerate()
            {
                let n = mesh.node(i, j, k);
                mesh.nodes[n] += Vector3::new(0.07, -0.05, 0.04) * (1.0 - 0.4 * idx as f64);
            }
            let mut model = model_of(&mesh, kind, mat);
            let bnd = boundary(&mesh);
            prescribe(&mut model, &bnd, |x| a * x);
            model.control.time_steps = 4;
            model.control.step_size = 0.25;
            let mut last = None;
            solve(&model, &mut |s| last = Some(s.clone()))
                .unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
            let last = last.unwrap();
            let mut worst = 0.0f64;
            for (n, x) in mesh.nodes.iter().enumerate() {
                worst = worst.max((last.displacements[n] - a * x).norm());
            }
            assert!(
                worst < 1e-9,
                "{name} {kind:?}: interior nodes off the linear field by {worst:.2e}"
            );
            let s0 = last.element_stress[0];
            assert!(
                s0.norm() > 1e-4,
                "{name} {kind:?}: the patch should be stressed"
            );
            for s in &last.element_stress {
                assert!(
                    (s - s0).norm() < 1e-8 * s0.norm().max(1.0),
                    "{name} {kind:?}: stress not uniform"
                );
            }
        }
    }
}

#[test]
fn rigid_rotation_leaves_no_stress() {
    let angle = 1.0f64;
    let rot = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(0.2, 1.0, 0.4)),
        angle,
    )
    .into_inner();
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        for (name, mat) in materials() {
            let mesh = block_mesh([2, 2, 2], Vector3::new(1.0, 1.0, 1.0), kind);
            let mut model = model_of(&mesh, kind, mat);
            // Activation off: an active fibre is stressed even without deformation.
            if let Material::Uncoupled { parts, .. } = &mut model.materials[0] {
                if let DevMaterial::Muscle(m) = &mut parts[0] {
                    m.activation = Param::constant(0.0);
                }
            }
            let bnd = boundary(&mesh);
            prescribe(&mut model, &bnd, |x| rot * x - x);
            model.control.time_steps = 10;
            let mut last = None;
            solve(&model, &mut |s| last = Some(s.clone()))
                .unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
            for s in &last.unwrap().element_stress {
                assert!(
                    s.norm() < 1e-9,
                    "{name} {kind:?}: |σ| = {:.2e} after a rigid rotation",
                    s.norm()
                );
            }
        }
    }
}

/// A clamped block under a lateral end load, one load step, tight tolerances.
fn cantilever(kind: ElementKind, cells: [usize; 3], material: Material, force: f64) -> Model {
    let size = Vector3::new(1.0, 1.0, 4.0);
    let mesh = block_mesh(cells, size, kind);
    let mut model = model_of(&mesh, kind, material);
    model.fixed.push(FixedBc {
        nodes: mesh.nodes_on(2, 0.0),
        dofs: [true; 3],
    });
    let top = mesh.nodes_on(2, size.z);
    let per_node = force / top.len() as f64;
    model.loads.push(NodalLoad {
        nodes: top.clone(),
        force: Vector3::new(per_node, 0.0, 0.0),
        curve: Some(0),
    });
    model.node_sets.insert("top".into(), top);
    model
}

fn tip_displacement(model: &Model) -> f64 {
    let mut last = None;
    solve(model, &mut |s| last = Some(s.clone())).unwrap();
    let last = last.unwrap();
    let top = &model.node_sets["top"];
    top.iter().map(|&n| last.displacements[n].x).sum::<f64>() / top.len() as f64
}

#[test]
fn newton_converges_quadratically() {
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        let mat = Material::Uncoupled {
            k: 50.0,
            parts: vec![DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.2 }],
        };
        let mut model = cantilever(kind, [2, 2, 6], mat, 0.15);
        model.control.time_steps = 1;
        model.control.step_size = 1.0;
        model.control.dtmax = 1.0;
        model.control.dtol = 0.0;
        model.control.etol = 0.0;
        model.control.rtol = 1e-18;
        model.control.min_residual = 0.0;
        model.control.polish_iter = 0;
        model.control.lstol = 0.0;
        let mut hist = Vec::new();
        solve(&model, &mut |s| {
            if s.step == 1 {
                hist = s.history.clone();
            }
        })
        .unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        // Record 0 is the predictor (the applied load before the first update): skip it.
        let r: Vec<f64> = hist
            .iter()
            .skip(1)
            .map(|h| h.residual_norm2.sqrt())
            .collect();
        eprintln!(
            "{kind:?} residual history: {:?}",
            r.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>()
        );
        eprintln!(
            "{kind:?} indefinite: {:?}",
            hist.iter().map(|h| h.indefinite).collect::<Vec<_>>()
        );
        assert!(
            r.len() >= 4,
            "{kind:?}: too few iterations to see the rate: {r:?}"
        );
        // Convergence order p = ln(r_{k+1}/r_k) / ln(r_k/r_{k-1}) over the asymptotic iterations
        // (below 1 % of the largest residual, above the round-off floor): 2 for Newton, 1 for a
        // linear method.
        let rmax = r.iter().copied().fold(0.0, f64::max);
        let asym: Vec<f64> = r
            .iter()
            .copied()
            .filter(|&x| x < 1e-2 * rmax && x > 1e-13 * rmax)
            .collect();
        assert!(
            asym.len() >= 3,
            "{kind:?}: too few asymptotic iterations in {r:?}"
        );
        let orders: Vec<f64> = asym
            .windows(3)
            .map(|w| (w[2] / w[1]).ln() / (w[1] / w[0]).ln())
            .collect();
        let mean = orders.iter().sum::<f64>() / orders.len() as f64;
        eprintln!("{kind:?}: convergence orders {orders:?}");
        assert!(
            mean > 1.7,
            "{kind:?}: mean convergence order {mean:.2} in {r:?}"
        );
    }
}

#[test]
fn tet4_locks_at_k_over_g_2e4_and_three_field_hex8_does_not() {
    let c1 = 0.5; // G = 2 c1 = 1
    let k = 2e4 * 2.0 * c1;
    let mat = || Material::Uncoupled {
        k,
        parts: vec![DevMaterial::MooneyRivlin { c1, c2: 0.0 }],
    };
    let force = 1e-3;
    let hex: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&n| tip_displacement(&cantilever(ElementKind::Hex8, [n, n, 4 * n], mat(), force)))
        .collect();
    let tet: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&n| tip_displacement(&cantilever(ElementKind::Tet4, [n, n, 4 * n], mat(), force)))
        .collect();
    eprintln!("tip displacement, HEX8 three-field: {hex:?}");
    eprintln!("tip displacement, TET4: {tet:?}");
    let finest = hex[2];
    // Timoshenko beam, incompressible (E = 3G, G = 1): δ = FL³/(3EI) + FL/(κGA), κ = 5/6.
    let (l, i, a) = (4.0f64, 1.0 / 12.0, 1.0);
    let beam = force * l.powi(3) / (3.0 * 3.0 * i) + force * l / (5.0 / 6.0 * a);
    assert!(
        (finest - beam).abs() < 0.15 * beam,
        "HEX8 {finest} vs beam theory {beam}"
    );
    // Three-field HEX8: within 10 % of its finest answer already at 2 cells across.
    assert!(
        (hex[1] - finest).abs() < 0.1 * finest,
        "HEX8 not converged: {hex:?}"
    );
    // TET4 displacement-only: far too stiff at every mesh, and refinement barely helps.
    let ratios: Vec<f64> = tet.iter().map(|t| t / finest).collect();
    eprintln!("TET4 / HEX8 tip displacement: {ratios:?} (beam theory {beam})");
    for (r, n) in ratios.iter().zip([1, 2, 4]) {
        assert!(
            *r < 0.2,
            "TET4 with {n} cells across is not locking: ratio {r}"
        );
    }
    assert!(
        ratios[2] < 2.0 * ratios[0],
        "TET4 improves with refinement: {ratios:?}"
    );
}

#[test]
fn element_stiffness_is_the_derivative_of_the_internal_force() {
    use fascicle::fem::element::evaluate;
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        for (name, mat) in materials() {
            let mesh = block_mesh([1, 1, 1], Vector3::new(1.0, 0.8, 1.1), kind);
            let xref: Vec<Vector3<f64>> = mesh.elements[0].iter().map(|&n| mesh.nodes[n]).collect();
            let xcur: Vec<Vector3<f64>> = xref
                .iter()
                .enumerate()
                .map(|(a, x)| {
                    x + Vector3::new(
                        0.05 * (a as f64).sin(),
                        0.04 * (1.3 * a as f64).cos(),
                        0.03 * a as f64 / 8.0,
                    ) + x * 0.1
                })
                .collect();
            let fibre = Vector3::new(1.0, 0.2, 0.1).normalize();
            let r = evaluate(kind, &mat, &xref, &xcur, &fibre, 0.6, true).unwrap();
            let n = xref.len();
            let mut worst = 0.0f64;
            for b in 0..n {
                for k in 0..3 {
                    let h = 1e-6;
                    let mut xp = xcur.clone();
                    xp[b][k] += h;
                    let mut xm = xcur.clone();
                    xm[b][k] -= h;
                    let fp = evaluate(kind, &mat, &xref, &xp, &fibre, 0.6, false)
                        .unwrap()
                        .force;
                    let fm = evaluate(kind, &mat, &xref, &xm, &fibre, 0.6, false)
                        .unwrap()
                        .force;
                    let col = (fp - fm) / (2.0 * h);
                    worst = worst
                        .max((col - r.stiffness.column(3 * b + k)).norm() / r.stiffness.norm());
                }
            }
            assert!(
                worst < 1e-7,
                "{name} {kind:?}: stiffness vs finite differences {worst:.2e}"
            );
        }
    }
}

#[test]
fn points_are_carried_with_the_mesh_and_f_is_reported() {
    use fascicle::fem::locate::PointLocator;
    let a = Matrix3::new(0.08, 0.03, -0.02, 0.01, -0.05, 0.04, 0.02, 0.015, 0.06);
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        let mut mesh = block_mesh([3, 2, 2], Vector3::new(1.5, 1.0, 0.8), kind);
        let n = mesh.node(1, 1, 1);
        mesh.nodes[n] += Vector3::new(0.08, -0.06, 0.05);
        let mat = Material::Uncoupled {
            k: 100.0,
            parts: vec![DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.3 }],
        };
        let mut model = model_of(&mesh, kind, mat);
        let bnd = boundary(&mesh);
        prescribe(&mut model, &bnd, |x| a * x);
        let mut last = None;
        solve(&model, &mut |s| last = Some(s.clone())).unwrap();
        let last = last.unwrap();
        for f in &last.element_deformation {
            assert!(
                (f - (Matrix3::identity() + a)).norm() < 1e-9,
                "{kind:?}: F = {f}"
            );
        }
        let locator = PointLocator::new(&model);
        for k in 0..50 {
            let t = k as f64 / 50.0;
            let x = Vector3::new(
                1.5 * (0.03 + 0.94 * t),
                0.5 + 0.45 * (7.0 * t).sin(),
                0.4 + 0.35 * (5.0 * t).cos(),
            );
            let y = locator
                .deformed_position(&model, &last, &x)
                .unwrap_or_else(|| panic!("{kind:?}: {x} not found"));
            assert!(
                (y - (x + a * x)).norm() < 1e-9,
                "{kind:?}: point {x} carried to {y}"
            );
        }
        assert!(locator
            .locate(&model, &Vector3::new(2.0, 0.5, 0.5))
            .is_none());
    }
}
