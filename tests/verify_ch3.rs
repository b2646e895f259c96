//! Closed-form checks of chapter 3's geometry: the guides' placement from Table 1, and the outline
//! area of an ellipse.

use fascicle::chapters::ch3_ex_vivo::{inputs::Inputs, solid::Guides};
use fascicle::geometry::Profile;

fn inputs() -> Inputs {
    let path = fascicle::chapter::default_chapters_dir().join("ch3_ex_vivo/inputs.toml");
    fascicle::inputs::load(&path).unwrap()
}

#[test]
fn guides_as_described_from_table_1() {
    let i = inputs();
    let g = Guides::as_described(&i);
    // First cut: superficial end L_M − L_TIP/3, deep end L_TID − L_TID/3.
    let sup = 276.73 - 210.80 / 3.0;
    let deep = 211.35 * 2.0 / 3.0;
    assert!((g.run_mm - (sup - deep)).abs() < 1e-12);
    assert!((g.first_mid_z_mm - 0.5 * (sup + deep)).abs() < 1e-12);
    let angle = g.angle(11.43).to_degrees();
    assert!((angle - (11.43f64 / (sup - deep)).atan().to_degrees()).abs() < 1e-12);
    assert!((angle - 9.889).abs() < 1e-3, "{angle}");
    // The second cut is parallel, through the middle of the proximal tendon's remaining two thirds.
    let second_sup = 0.5 * ((276.73 - 210.80) + sup);
    assert!((g.second_mid_z_mm + 0.5 * g.run_mm - second_sup).abs() < 1e-12);
}

#[test]
fn outline_area_of_an_ellipse_converges() {
    // Width profile of an ellipse with semi-axes a (across) and b (along): w(s) = 2a·sqrt(1 − (2s−1)²).
    let (a, b) = (30.0f64, 138.0f64);
    let mut errors = Vec::new();
    for n in [40usize, 80, 160] {
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let s = k as f64 / n as f64;
                (s, 2.0 * a * (1.0 - (2.0 * s - 1.0).powi(2)).max(0.0).sqrt())
            })
            .collect();
        let p = Profile::new(&pts).unwrap();
        let area = 2.0 * b * p.integral(0.0, 1.0);
        errors.push((area - std::f64::consts::PI * a * b).abs() / (std::f64::consts::PI * a * b));
    }
    assert!(errors[2] < 2e-3, "{errors:?}");
    assert!(errors[2] < errors[1] && errors[1] < errors[0], "{errors:?}");
}
