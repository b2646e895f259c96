//! Verification of the P1 Laplace solve and the fibre field against exact potentials.

use fascicle::flow::{element_gradients, solve_laplace, FibreField, FlowError};
use fascicle::mesh::grid::linspace;
use fascicle::mesh::{mapped_grid, TetMesh};
use nalgebra::Vector3;
use std::f64::consts::PI;

const HEIGHT: f64 = 6.0;

/// A sheared prism with a bubble distortion inside: its side faces stay parallel to z and its
/// ends are the planes z = 0 and z = HEIGHT, so φ = z/HEIGHT solves the problem exactly.
fn distorted_prism() -> TetMesh {
    let u = [0.0, 0.1, 0.35, 0.5, 0.8, 1.0];
    let v = linspace(0.0, 1.0, 4);
    let w = [0.0, 0.2, 0.3, 0.55, 0.7, 0.9, 1.0];
    let mut mesh = mapped_grid(
        &u,
        &v,
        &w,
        |p| {
            let bubble = (PI * p.x).sin() * (PI * p.y).sin() * (PI * p.z).sin();
            Vector3::new(
                4.0 * p.x + 1.5 * p.y + 0.3 * bubble,
                2.0 * p.y - 0.2 * bubble,
                HEIGHT * p.z + 0.4 * bubble,
            )
        },
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|_, n| {
        if n.z > 0.99 {
            1
        } else if n.z < -0.99 {
            2
        } else {
            3
        }
    });
    mesh
}

#[test]
fn linear_potential_is_exact_on_a_distorted_mesh() {
    let mesh = distorted_prism();
    assert!(mesh.min_quality() > 0.0);
    let solution = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-13).unwrap();
    assert!(solution.iterations > 0);
    assert!(
        solution.relative_residual < 1e-12,
        "residual {}",
        solution.relative_residual
    );
    let worst = mesh
        .nodes
        .iter()
        .zip(&solution.phi)
        .map(|(p, phi)| (phi - p.z / HEIGHT).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "max nodal error {worst}");
    for g in element_gradients(&mesh, &solution.phi) {
        assert!(
            (g - Vector3::new(0.0, 0.0, 1.0 / HEIGHT)).norm() < 1e-10,
            "gradient {g:?}"
        );
    }
    let field = FibreField::new(&mesh, &solution.phi);
    for d in field.element_directions() {
        assert!((d - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9);
    }
    for p in [
        Vector3::new(2.0, 1.0, 3.0),
        Vector3::new(3.4, 1.9, 0.01),
        Vector3::new(0.9, 0.5, 5.9),
    ] {
        let d = field.direction_at(p).expect("inside");
        assert!((d - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9);
        assert!((field.potential_at(p).unwrap() - p.z / HEIGHT).abs() < 1e-10);
    }
    assert!(field.direction_at(Vector3::new(-1.0, 1.0, 3.0)).is_none());
    // Walls parallel to the flow: making the field tangent to them changes nothing.
    let tangent = FibreField::with_walls(&mesh, &solution.phi, &[1, 2]);
    for d in tangent.node_directions() {
        assert!((d - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9);
    }
}

/// A slice of a quarter of a cylindrical shell, radii `a` < `b`, φ = 1 on r = a and 0 on r = b:
/// φ = ln(r/b)/ln(a/b).
fn quarter_shell(n: usize, a: f64, b: f64) -> TetMesh {
    let r = linspace(a, b, n);
    let theta = linspace(0.0, PI / 2.0, 2 * n);
    // One layer, as thick as the radial spacing, so the cells keep their shape as they are refined
    // (the solution does not depend on z).
    let z = linspace(0.0, (b - a) / n as f64, 1);
    let mut mesh = mapped_grid(
        &r,
        &theta,
        &z,
        |p| Vector3::new(p.x * p.y.cos(), p.x * p.y.sin(), p.z),
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    let mid = 0.5 * (a + b);
    mesh.label_faces(|c, n| {
        let radial = Vector3::new(c.x, c.y, 0.0).normalize();
        let along = n.dot(&radial);
        if along < -0.9 && c.xy().norm() < mid {
            1
        } else if along > 0.9 && c.xy().norm() > mid {
            2
        } else {
            3
        }
    });
    mesh
}

#[test]
fn radial_potential_converges_at_second_order() {
    let (a, b) = (1.0, 3.0);
    let exact = |p: &Vector3<f64>| (p.xy().norm() / b).ln() / (a / b).ln();
    let mut errors = Vec::new();
    for n in [4, 8, 16, 32] {
        let mesh = quarter_shell(n, a, b);
        let solution = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-12).unwrap();
        let worst = mesh
            .nodes
            .iter()
            .zip(&solution.phi)
            .map(|(p, phi)| (phi - exact(p)).abs())
            .fold(0.0, f64::max);
        errors.push(worst);
    }
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("max nodal errors {errors:?}, observed orders {orders:?}");
    assert!(errors[3] < 1e-3);
    for order in &orders[1..] {
        assert!(*order > 1.8 && *order < 2.3, "observed order {order}");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let mesh = distorted_prism();
    assert_eq!(solve_laplace(&mesh, &[], 1e-8), Err(FlowError::NoDirichlet));
    assert_eq!(
        solve_laplace(&mesh, &[(1, 1.0), (7, 0.0)], 1e-8),
        Err(FlowError::MissingLabel { label: 7 })
    );
    assert_eq!(
        solve_laplace(&mesh, &[(1, 1.0)], 0.0),
        Err(FlowError::BadTolerance(0.0))
    );
    assert!(matches!(
        solve_laplace(&mesh, &[(1, f64::NAN), (2, 0.0)], 1e-8),
        Err(FlowError::NotFiniteValue { label: 1, .. })
    ));
    // A tolerance below round-off cannot be met.
    assert!(matches!(
        solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-300),
        Err(FlowError::NotConverged { .. })
    ));
    // An inverted element is reported.
    let mut inverted = mesh.clone();
    inverted.tets[5].swap(0, 1);
    assert!(matches!(
        solve_laplace(&inverted, &[(1, 1.0), (2, 0.0)], 1e-8),
        Err(FlowError::InvertedElement { tet: 5, .. })
    ));
}

#[test]
fn equal_dirichlet_values_give_a_constant_and_solves_repeat_exactly() {
    let mesh = distorted_prism();
    let constant = solve_laplace(&mesh, &[(1, 0.7), (2, 0.7)], 1e-12).unwrap();
    assert!(constant.phi.iter().all(|&p| (p - 0.7).abs() < 1e-10));
    let first = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-10).unwrap();
    let second = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-10).unwrap();
    assert!(first
        .phi
        .iter()
        .zip(&second.phi)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}
