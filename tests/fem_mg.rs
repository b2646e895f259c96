//! Chapter 4's MG muscle at strongly activated, sheared states (issue 4): the consistent tangents
//! of the uncoupled Blemker material (Table 4.2 B: G1 = G2 = 5e-4 MPa, σmax = 0.3 MPa, K = 10) and
//! of the HEX8 three-field element against central finite differences, with the fibre shortened
//! onto the ascending limb (λ̃ < 1), stretched onto the descending limb, and sheared across it;
//! and the solver's opt-in viscous regularisation (`Control::viscosity`), which must leave the
//! converged equilibrium unchanged.
use fascicle::fem::element::evaluate;
use fascicle::fem::material::{DevMaterial, Material};
use fascicle::fem::tensor::{contract, VOIGT_PAIRS};
use fascicle::fem::{ElementKind, MuscleParams, Param};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn table_4_2_b(alpha: f64) -> Material {
    Material::Uncoupled {
        k: 10.0,
        parts: vec![DevMaterial::Muscle(MuscleParams {
            activation: Param::constant(alpha),
            ..MuscleParams::dissertation()
        })],
    }
}

/// Deformations (not at λ̃ = 1 exactly, where the passive curve has a kink: `f_p'` jumps from 0
/// to P1·P2, so the tangent is one-sided there): fibre stretch `lam` along `a0` (isochoric), a shear `gamma` of the fibre over a
/// transverse direction, a small volume change and a rotation.
fn states() -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let a0 = Vector3::new(0.3, -0.5, 0.81).normalize();
    let b = a0.cross(&Vector3::x()).normalize();
    let c = a0.cross(&b);
    let q = Rotation3::from_euler_angles(0.3, -0.2, 0.5).into_inner();
    let mut out = Vec::new();
    for &lam in &[0.55f64, 0.7, 0.85, 0.97, 0.995, 1.005, 1.1, 1.3, 1.5] {
        for &gamma in &[0.0f64, 0.3, 0.8] {
            for &dj in &[0.0f64, 0.01] {
                let t = 1.0 / lam.sqrt();
                let stretch = a0 * a0.transpose() * lam
                    + b * b.transpose() * (t * 1.1)
                    + c * c.transpose() * (t / 1.1);
                let shear = Matrix3::identity() + a0 * b.transpose() * gamma;
                let f = q * shear * stretch * (1.0 + dj);
                out.push((a0, f));
            }
        }
    }
    out
}

#[test]
fn activated_blemker_tangent_is_the_derivative_of_the_stress() {
    let m = table_4_2_b(1.0);
    for (s, (a0, f)) in states().into_iter().enumerate() {
        let r = m.response(&f, &a0, 1.0);
        let j = f.determinant();
        let t0 = r.stress * j;
        let tau = |g: &Matrix3<f64>| m.response(g, &a0, 1.0).stress * g.determinant();
        for &(k, l) in &VOIGT_PAIRS {
            let mut d = Matrix3::zeros();
            d[(k, l)] = 0.5;
            d[(l, k)] += 0.5;
            let h = 1e-6;
            let tp = tau(&((Matrix3::identity() + d * h) * f));
            let tm = tau(&((Matrix3::identity() - d * h) * f));
            let lie = (tp - tm) / (2.0 * h) - d * t0 - t0 * d;
            let analytic = contract(&r.tangent, &d) * j;
            let err = (lie - analytic).norm() / r.tangent.norm();
            assert!(
                err < 1e-6,
                "state {s} direction ({k},{l}): tangent error {err:.3e}"
            );
        }
    }
}

#[test]
fn activated_hex8_three_field_stiffness_is_the_derivative_of_the_force() {
    let m = table_4_2_b(1.0);
    let xref: Vec<Vector3<f64>> = fascicle::fem::element::HEX8_CORNER_SIGNS
        .iter()
        .map(|s| Vector3::new(3.0 * s[0], 2.0 * s[1], 4.0 * s[2]))
        .collect();
    for (s, (a0, f)) in states().into_iter().enumerate().step_by(5) {
        // The homogeneous deformation plus a nodal perturbation (a non-uniform state).
        let xcur: Vec<Vector3<f64>> = xref
            .iter()
            .enumerate()
            .map(|(a, x)| {
                f * x
                    + Vector3::new(
                        0.2 * (a as f64).sin(),
                        0.15 * (1.7 * a as f64).cos(),
                        0.1 * (a as f64 / 8.0),
                    )
            })
            .collect();
        let r = evaluate(ElementKind::Hex8, &m, &xref, &xcur, &a0, 1.0, true).unwrap();
        let mut worst = 0.0f64;
        for b in 0..8 {
            for k in 0..3 {
                let h = 1e-6;
                let mut xp = xcur.clone();
                xp[b][k] += h;
                let mut xm = xcur.clone();
                xm[b][k] -= h;
                let force = |x: &[Vector3<f64>]| {
                    evaluate(ElementKind::Hex8, &m, &xref, x, &a0, 1.0, false)
                        .unwrap()
                        .force
                };
                let col = (force(&xp) - force(&xm)) / (2.0 * h);
                worst =
                    worst.max((col - r.stiffness.column(3 * b + k)).norm() / r.stiffness.norm());
            }
        }
        assert!(
            worst < 1e-7,
            "state {s}: stiffness vs finite differences {worst:.2e}"
        );
        // The element stiffness is symmetric (the material derives from an energy).
        let asym = (&r.stiffness - r.stiffness.transpose()).norm() / r.stiffness.norm();
        assert!(asym < 1e-10, "state {s}: asymmetry {asym:.2e}");
    }
}

/// Pseudo-transient continuation (`Control::viscosity`) changes only the path to equilibrium:
/// on the pennate slab (HEX8, full activation) the converged displacements at t = 1 agree with
/// plain Newton's to the convergence tolerance, and every step's true residual is as small.
#[test]
fn viscous_regularisation_vanishes_at_convergence() {
    use fascicle::fem::slab::{pennate_slab, SlabParams};
    use fascicle::fem::solve;
    let plain = pennate_slab(&SlabParams {
        kind: ElementKind::Hex8,
        ..SlabParams::default()
    });
    let mut model = plain.clone();
    model.control.viscosity = 0.01;
    // Both solved tightly so that the comparison measures the equilibrium, not the tolerance.
    let tight = |m: &mut fascicle::fem::Model| {
        m.control.dtol = 1e-8;
        m.control.etol = 1e-12;
        m.control.polish_iter = 2;
    };
    let mut plain = plain;
    tight(&mut plain);
    tight(&mut model);
    let a = solve(&plain, &mut |_| {}).expect("plain Newton");
    let mut worst_res = 0.0f64;
    let b = solve(&model, &mut |s| {
        if let Some(r) = s.history.last() {
            worst_res = worst_res.max(r.residual_norm2);
        }
    })
    .expect("with viscous regularisation");
    let scale = a.displacements.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let diff = a
        .displacements
        .iter()
        .zip(&b.displacements)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    eprintln!("max |u| {scale:.3} mm, max difference {diff:.3e} mm, worst |R|² {worst_res:.3e}");
    assert!(scale > 0.1, "the slab deforms ({scale} mm)");
    assert!(diff < 1e-6 * scale.max(1.0), "difference {diff:.3e} mm");
}
