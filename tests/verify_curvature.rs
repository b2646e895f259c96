//! Verification of `fascicle::tract::curvature` (Equation 8, §6.2.1) on curves with analytic curvature.

use fascicle::tract::curvature::*;
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::PI;

/// `n + 1` points of a circular arc of radius `r` (mm) and angle `angle`, in a tilted plane
/// and shifted, so that no coordinate is trivially zero.
fn arc(r: f64, angle: f64, n: usize) -> Vec<Vector3<f64>> {
    let rot = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
    let shift = Vector3::new(12.0, -40.0, 7.5);
    (0..=n)
        .map(|i| {
            let s = angle * i as f64 / n as f64;
            rot * Vector3::new(r * s.cos(), r * s.sin(), 0.0) + shift
        })
        .collect()
}

/// Helix `(a cos s, a sin s, b s)`, `s ∈ [0, turns·2π]`.
fn helix(a: f64, b: f64, turns: f64, n: usize) -> Vec<Vector3<f64>> {
    (0..=n)
        .map(|i| {
            let s = turns * 2.0 * PI * i as f64 / n as f64;
            Vector3::new(a * s.cos(), a * s.sin(), b * s)
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn circular_arcs_have_curvature_one_over_radius() {
    // Degree 12 and 200 points: exact to 1e-6 relative for arcs up to 180°.
    for &r in &[20.0, 50.0, 150.0, 1000.0] {
        for &angle in &[0.1, 0.5, PI / 2.0, PI] {
            let c = mean_curvature_per_m(&arc(r, angle, 200), 12, DEFAULT_SAMPLES).unwrap();
            let exact = 1000.0 / r;
            assert!(
                rel(c.mean_per_m, exact) < 1e-6,
                "r {r} angle {angle}: mean {} vs {exact}",
                c.mean_per_m
            );
            assert!(rel(c.max_per_m, exact) < 1e-6, "r {r} angle {angle}: max");
            assert!(
                c.rms_residual_mm < 1e-6 * r,
                "residual {}",
                c.rms_residual_mm
            );
        }
    }
}

#[test]
fn cubic_fit_is_exact_enough_for_mildly_curved_fascicles() {
    // A 50 mm fascicle bent over 20° (r ≈ 143 mm), the MG range: the default cubic gives κ to 1 %.
    let r = 50.0 / 20f64.to_radians();
    let c = mean_curvature_per_m(&arc(r, 20f64.to_radians(), 30), DEFAULT_DEGREE, 100).unwrap();
    assert!(rel(c.mean_per_m, 1000.0 / r) < 1e-2, "{}", c.mean_per_m);
}

#[test]
fn straight_lines_have_zero_curvature() {
    // Far from the origin, as model coordinates are.
    let a = Vector3::new(-103.0, 210.0, -25.0);
    let b = Vector3::new(-96.0, 188.0, 31.0);
    // To 1e-12 1/m up to degree 5; rounding in p̈ grows with the degree (T''_n(±1) ~ n⁴).
    for &(degree, tol) in &[(2, 1e-12), (3, 1e-12), (5, 1e-12), (8, 1e-10), (12, 1e-9)] {
        // Uneven spacing: the chord parameter is still linear along a straight line.
        let pts: Vec<_> = (0..=20)
            .map(|i| {
                let s = (i as f64 / 20.0).powi(2);
                a + (b - a) * s
            })
            .collect();
        let c = mean_curvature_per_m(&pts, degree, 100).unwrap();
        assert!(c.max_per_m < tol, "degree {degree}: {}", c.max_per_m);
        assert!(c.rms_residual_mm < 1e-10);
    }
}

#[test]
fn helix_has_curvature_a_over_a2_plus_b2() {
    for &(a, b) in &[(10.0, 2.0), (30.0, 15.0), (5.0, 20.0)] {
        let c = mean_curvature_per_m(&helix(a, b, 0.5, 300), 14, 100).unwrap();
        let exact = 1000.0 * a / (a * a + b * b);
        assert!(
            rel(c.mean_per_m, exact) < 1e-6,
            "a {a} b {b}: {} vs {exact}",
            c.mean_per_m
        );
    }
}

#[test]
fn curvature_is_unit_converted_and_scale_invariant() {
    // Scaling a curve by s divides κ by s.
    let base = arc(40.0, 1.0, 100);
    let scaled: Vec<_> = base.iter().map(|p| p * 2.5).collect();
    let k1 = mean_curvature_per_m(&base, 10, 100).unwrap().mean_per_m;
    let k2 = mean_curvature_per_m(&scaled, 10, 100).unwrap().mean_per_m;
    assert!(rel(k1, 2.5 * k2) < 1e-9);
    assert!(rel(k1, 25.0) < 1e-6, "40 mm radius is 25 1/m, got {k1}");
}

#[test]
fn fitted_curve_interpolates_and_residual_is_reported() {
    // A cubic through exactly 4 points interpolates them; a noisy line has a residual.
    let pts = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 2.0, 0.5),
        Vector3::new(2.0, 2.5, 1.5),
        Vector3::new(3.0, 2.0, 3.0),
    ];
    let curve = fit_polynomial_curve(&pts, 3).unwrap();
    assert!(curve.rms_residual_mm < 1e-12);
    assert!((curve.point_at(0.0) - pts[0]).norm() < 1e-12);
    assert!((curve.point_at(1.0) - pts[3]).norm() < 1e-12);
    let zigzag: Vec<_> = (0..=10)
        .map(|i| Vector3::new(0.0, if i % 2 == 0 { 0.1 } else { -0.1 }, i as f64))
        .collect();
    let c = fit_polynomial_curve(&zigzag, 2).unwrap();
    assert!(c.rms_residual_mm > 0.05 && c.rms_residual_mm < 0.11);
}

#[test]
fn bad_input_is_an_error() {
    let line: Vec<_> = (0..3).map(|i| Vector3::new(0.0, 0.0, i as f64)).collect();
    assert!(matches!(
        fit_polynomial_curve(&line, 3),
        Err(CurvatureError::TooFewPoints { needed: 4, .. })
    ));
    let same = vec![Vector3::new(1.0, 2.0, 3.0); 10];
    assert!(matches!(
        fit_polynomial_curve(&same, 3),
        Err(CurvatureError::TooFewPoints { distinct: 1, .. })
    ));
    let mut nan = arc(30.0, 1.0, 10);
    nan[4].y = f64::NAN;
    assert_eq!(
        fit_polynomial_curve(&nan, 3),
        Err(CurvatureError::NonFinite { index: 4 })
    );
    assert_eq!(
        fit_polynomial_curve(&arc(30.0, 1.0, 10), 1),
        Err(CurvatureError::BadDegree { degree: 1 })
    );
    assert_eq!(
        mean_curvature_per_m(&arc(30.0, 1.0, 10), 3, 1),
        Err(CurvatureError::BadSamples { samples: 1 })
    );
    assert!(mean_curvature_per_m(&[], 3, 100).is_err());
}

#[test]
fn repeated_runs_are_bitwise_identical() {
    let pts = helix(12.0, 4.0, 0.7, 77);
    let a = mean_curvature_per_m(&pts, 5, 100).unwrap();
    let b = mean_curvature_per_m(&pts, 5, 100).unwrap();
    assert_eq!(a.mean_per_m.to_bits(), b.mean_per_m.to_bits());
    assert_eq!(a.max_per_m.to_bits(), b.max_per_m.to_bits());
}
