//! The robustness case: the TET4 pennate slab at 4 × 8 × 24 cells (1,125 nodes, 4,608
//! elements) under full activation, with FEBio's step setting (dtmax = 0.02). Before the damped
//! Newton fallback the line search stalled on the indefinite stiffness (t ≈ 0.17 with a strict
//! residual criterion; with FEBio's norms it accepted steps with |R|² up to ~10⁵ N²). Measured
//! (2-core machine): FEBio norms 56 steps, no cut-back, ≈ 8 s; `rtol = 1e-12` 61 steps, 4
//! cut-backs, ≈ 20 s, worst accepted |R|² ≈ 1e-9 N².
use fascicle::fem::slab::{pennate_slab, SlabParams};
use fascicle::fem::{solve, ElementKind, Model, StepResult};

fn slab(rtol: f64) -> Model {
    let mut model = pennate_slab(&SlabParams {
        kind: ElementKind::Tet4,
        cells: [4, 8, 24],
        dtmax: 0.02,
        ..SlabParams::default()
    });
    model.control.rtol = rtol;
    model
}

/// Solves and checks: t = 1 reached through t = 0.5, no step above 0.02, the boundary motion
/// applied, and (with `max_r2`) every accepted step a true equilibrium (`|R|² ≤ max_r2`).
fn reaches_full_activation(model: &Model, max_r2: Option<f64>, label: &str) {
    let mut steps: Vec<StepResult> = Vec::new();
    let sol =
        solve(model, &mut |s| steps.push(s.clone())).unwrap_or_else(|e| panic!("{label}: {e}"));
    let last = steps.last().unwrap();
    assert!(
        (last.time - 1.0).abs() < 1e-12,
        "{label}: ended at {}",
        last.time
    );
    assert!(
        steps.iter().any(|s| (s.time - 0.5).abs() < 1e-12),
        "{label}: no step at 0.5"
    );
    let largest = steps
        .windows(2)
        .map(|w| w[1].time - w[0].time)
        .fold(0.0, f64::max);
    assert!(largest <= 0.02 + 1e-12, "{label}: step of {largest}");
    for &n in &model.node_sets["distal"] {
        assert!((last.displacements[n] - SlabParams::default().distal_displacement).norm() < 1e-12);
    }
    let worst = steps
        .iter()
        .skip(1)
        .map(|s| s.history.last().expect("history").residual_norm2)
        .fold(0.0, f64::max);
    eprintln!(
        "{label}: {} steps, {} cut-backs, largest step {largest:.4}, worst accepted |R|² {worst:.3e}",
        sol.steps, sol.cutbacks
    );
    if let Some(max_r2) = max_r2 {
        assert!(worst <= max_r2, "{label}: accepted |R|² = {worst:e}");
    }
}

#[test]
fn tet4_slab_reaches_full_activation_with_febio_norms() {
    // FEBio's norms only (dtol 1e-3, etol 1e-2, no residual criterion). As in FEBio, a step the
    // line search cuts short can pass the displacement and energy norms away from equilibrium
    // (measured: one step near t = 0.53 accepted with |R|² ≈ 2e3 N²), so only the path is checked
    // here; the strict test below checks equilibrium at every step.
    reaches_full_activation(&slab(0.0), None, "FEBio norms");
}

#[test]
fn tet4_slab_reaches_full_activation_with_a_strict_residual() {
    reaches_full_activation(&slab(1e-12), Some(1e-6), "rtol 1e-12");
}
