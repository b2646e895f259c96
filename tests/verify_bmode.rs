//! Verification of `fascicle::ultrasound::bmode`: image geometry, determinism, contrast of the structures,
//! the speckle statistics and the depth attenuation law, and input errors.

use fascicle::ultrasound::bmode::*;
use fascicle::ultrasound::Probe;
use nalgebra::Vector2;

fn p(a: f64, d: f64) -> Vector2<f64> {
    Vector2::new(a, d)
}

const SUPERFICIAL_D: f64 = 5.0;
const DEEP_D: f64 = 25.0;

/// A 60 mm probe imaging 40 mm from the face at d = 0; flat aponeuroses at d = 5 and 25 mm.
fn scene(fascicles: Vec<Vec<Vector2<f64>>>) -> Scene {
    Scene {
        window: ImageWindow {
            length_mm: 60.0,
            top_mm: 0.0,
            depth_mm: 40.0,
        },
        superficial: vec![p(-31.0, SUPERFICIAL_D), p(31.0, SUPERFICIAL_D)],
        deep: vec![p(-31.0, DEEP_D), p(31.0, DEEP_D)],
        fascicles,
    }
}

fn no_attenuation() -> BmodeOptions {
    BmodeOptions {
        attenuation_per_mm: 0.0,
        ..BmodeOptions::default()
    }
}

/// Mean grey value along the straight segment `a → b` (one sample per 0.1 mm).
fn mean_along(img: &BmodeImage, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let n = ((b - a).norm() / 0.1) as usize;
    let vals: Vec<f64> = (0..=n)
        .filter_map(|i| img.grid.pixel_of(a + (b - a) * (i as f64 / n as f64)))
        .map(|(c, r)| img.at(c, r) as f64)
        .collect();
    vals.iter().sum::<f64>() / vals.len() as f64
}

/// Mean and standard deviation of the amplitude over rows whose centre depth lies in `[d0, d1)`.
fn band_stats(map: &AmplitudeMap, d0: f64, d1: f64) -> (f64, f64) {
    let g = map.grid;
    let vals: Vec<f64> = (0..g.height)
        .filter(|&r| (d0..d1).contains(&g.centre(0, r).y))
        .flat_map(|r| (0..g.width).map(move |c| r * g.width + c))
        .map(|i| map.amplitude[i])
        .collect();
    let n = vals.len() as f64;
    let mean = vals.iter().sum::<f64>() / n;
    let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[test]
fn image_size_matches_window_over_pixel_size() {
    for &(pixel, w, h) in &[(0.2, 300, 200), (0.5, 120, 80), (0.25, 240, 160)] {
        let opts = BmodeOptions {
            pixel_mm: pixel,
            ..BmodeOptions::default()
        };
        let img = render(&scene(vec![]), &opts).unwrap();
        assert_eq!((img.grid.width, img.grid.height), (w, h));
        assert_eq!(img.grey.len(), w * h);
        assert_eq!(img.to_rgb().len(), 3 * w * h);
        let png = img.to_png();
        assert_eq!(&png[1..4], b"PNG");
        // IHDR width and height, big-endian, at bytes 16..24.
        assert_eq!(
            u32::from_be_bytes(png[16..20].try_into().unwrap()),
            w as u32
        );
        assert_eq!(
            u32::from_be_bytes(png[20..24].try_into().unwrap()),
            h as u32
        );
        // Pixel centres: first column at −L/2 + h/2, last row at D − h/2.
        assert!((img.grid.centre(0, 0).x - (-30.0 + pixel / 2.0)).abs() < 1e-12);
        assert!((img.grid.centre(0, h - 1).y - (40.0 - pixel / 2.0)).abs() < 1e-12);
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_speckle() {
    let s = scene(vec![vec![p(-20.0, 8.0), p(20.0, 22.0)]]);
    let a = render(&s, &BmodeOptions::default()).unwrap();
    let b = render(&s, &BmodeOptions::default()).unwrap();
    assert_eq!(a.grey, b.grey);
    assert_eq!(a.to_png(), b.to_png());
    let other = BmodeOptions {
        seed: 2,
        ..BmodeOptions::default()
    };
    let c = render(&s, &other).unwrap();
    let differing = a.grey.iter().zip(&c.grey).filter(|(x, y)| x != y).count();
    assert!(
        differing > a.grey.len() / 2,
        "only {differing} pixels differ"
    );
}

#[test]
fn aponeuroses_are_brighter_than_the_muscle_between_them() {
    let img = render(&scene(vec![]), &BmodeOptions::default()).unwrap();
    for d in [SUPERFICIAL_D, DEEP_D] {
        let line = mean_along(&img, p(-29.0, d), p(29.0, d));
        let mid = 0.5 * (SUPERFICIAL_D + DEEP_D);
        let muscle = mean_along(&img, p(-29.0, mid), p(29.0, mid));
        assert!(
            line > 2.0 * muscle,
            "aponeurosis at {d}: {line} vs muscle {muscle}"
        );
    }
}

#[test]
fn a_fascicle_line_is_brighter_than_its_surroundings() {
    let (a, b) = (p(-20.0, 8.0), p(20.0, 22.0));
    let img = render(&scene(vec![vec![a, b]]), &no_attenuation()).unwrap();
    let on = mean_along(&img, a, b);
    let shift = p(0.0, 1.5);
    let off =
        0.5 * (mean_along(&img, a + shift, b + shift) + mean_along(&img, a - shift, b - shift));
    assert!(on > 1.5 * off, "on line {on}, beside {off}");
}

#[test]
fn speckle_is_unit_mean_rayleigh() {
    // Uniform muscle between the aponeuroses, no attenuation: A / E_muscle is the speckle S.
    let opts = no_attenuation();
    let map = render_amplitude(&scene(vec![]), &opts).unwrap();
    let (mean, sd) = band_stats(&map, SUPERFICIAL_D + 3.0, DEEP_D - 3.0);
    let e = opts.echo.muscle;
    let rayleigh_cv = (4.0 / std::f64::consts::PI - 1.0).sqrt();
    assert!((mean / e - 1.0).abs() < 0.03, "mean speckle {}", mean / e);
    assert!(
        (sd / mean / rayleigh_cv - 1.0).abs() < 0.05,
        "std/mean {}",
        sd / mean
    );
}

#[test]
fn attenuation_follows_exp_minus_alpha_depth_and_tgc_cancels_it() {
    let s = scene(vec![]);
    let alpha = 0.03;
    let att = BmodeOptions {
        attenuation_per_mm: alpha,
        ..BmodeOptions::default()
    };
    let tgc = BmodeOptions { tgc: true, ..att };
    let attenuated = render_amplitude(&s, &att).unwrap();
    let compensated = render_amplitude(&s, &tgc).unwrap();
    // Same seed, same speckle: pixel by pixel the ratio is exp(−α z), z the depth below the face.
    let g = attenuated.grid;
    for row in 0..g.height {
        let z = g.centre(0, row).y - s.window.top_mm;
        for col in 0..g.width {
            let i = row * g.width + col;
            let ratio = attenuated.amplitude[i] / compensated.amplitude[i];
            assert!(
                (ratio / (-alpha * z).exp() - 1.0).abs() < 1e-12,
                "row {row} col {col}"
            );
        }
    }
    // With TGC the muscle is as bright deep as shallow (band means within speckle noise).
    let (upper, _) = band_stats(&compensated, 8.0, 12.0);
    let (lower, _) = band_stats(&compensated, 18.0, 22.0);
    assert!(
        (lower / upper - 1.0).abs() < 0.05,
        "TGC ratio {}",
        lower / upper
    );
    // Without TGC the displayed muscle darkens with depth.
    let img = render(&s, &att).unwrap();
    let grey_upper = mean_along(&img, p(-29.0, 9.0), p(29.0, 9.0));
    let grey_lower = mean_along(&img, p(-29.0, 21.0), p(29.0, 21.0));
    assert!(
        grey_lower < 0.9 * grey_upper,
        "{grey_lower} vs {grey_upper}"
    );
}

#[test]
fn window_above_the_superficial_aponeurosis() {
    let probe = Probe::clark_franz([0.0, 0.0]);
    let sup = vec![p(-30.0, -12.0), p(30.0, -9.0)];
    let w = ImageWindow::above(&probe, &sup, 4.0, 35.0);
    assert_eq!(w.length_mm, 60.0);
    assert!((w.top_mm - (-16.0)).abs() < 1e-12);
    assert_eq!(w.depth_mm, 35.0);
}

#[test]
fn bad_input_is_an_error() {
    let s = scene(vec![]);
    let zero_pixel = BmodeOptions {
        pixel_mm: 0.0,
        ..BmodeOptions::default()
    };
    assert!(matches!(
        render(&s, &zero_pixel),
        Err(BmodeError::InvalidOption {
            field: "pixel_mm",
            ..
        })
    ));
    let tiny_pixel = BmodeOptions {
        pixel_mm: 1e-4,
        ..BmodeOptions::default()
    };
    assert!(matches!(
        render(&s, &tiny_pixel),
        Err(BmodeError::TooLarge { .. })
    ));
    let mut one_point = scene(vec![vec![p(0.0, 10.0)]]);
    assert!(matches!(
        render(&one_point, &BmodeOptions::default()),
        Err(BmodeError::BadPolyline { .. })
    ));
    one_point.fascicles.clear();
    one_point.deep[1].y = f64::NAN;
    assert!(matches!(
        render(&one_point, &BmodeOptions::default()),
        Err(BmodeError::BadPolyline { .. })
    ));
}

#[test]
fn renders_a_simulated_probe_image_end_to_end() {
    use fascicle::ultrasound::*;
    use nalgebra::Vector3;
    // Aponeurosis planes y = +10 (superficial) and y = −10 (deep) around the reference point at
    // the origin, i.e. image depths d = −10 and d = +10; one straight fascicle at 25° between them.
    let probe = Probe::clark_franz([0.0, 0.0]);
    let frame = ProbeFrame::new(&probe, Vector3::zeros()).unwrap();
    let theta = 25f64.to_radians();
    let half = 10.0 / theta.tan();
    let fascicle: Vec<_> = (0..=20)
        .map(|i| {
            let s = i as f64 / 20.0;
            Vector3::new(0.0, -10.0 + 20.0 * s, -half + 2.0 * half * s)
        })
        .collect();
    let curved = project_to_image(&frame, &clip_to_fov(&frame, 0, &fascicle).unwrap());
    let line = |side, d| AponeurosisLine {
        side,
        slope: 0.0,
        intercept: d,
        r_squared: 1.0,
        n_points: 2,
        regression_r_squared: 1.0,
        rule: LineRule::Regression,
    };
    let lines = AponeurosisPair {
        superficial: line(Side::Superficial, -10.0),
        deep: line(Side::Deep, 10.0),
    };
    let scene = Scene::from_probe_image(&probe, &lines, std::slice::from_ref(&curved), 4.0, 30.0);
    assert!((scene.window.top_mm - (-14.0)).abs() < 1e-12);
    let img = render(&scene, &no_attenuation()).unwrap();
    assert_eq!((img.grid.width, img.grid.height), (300, 150));
    let (a, b) = curved.endpoints().unwrap();
    let on = mean_along(&img, a, b);
    let muscle = mean_along(&img, p(-29.0, 0.0), p(-15.0, 0.0));
    let apo = mean_along(&img, p(-29.0, -10.0), p(29.0, -10.0));
    assert!(
        on > 1.5 * muscle && apo > 2.0 * muscle,
        "fascicle {on}, aponeurosis {apo}, muscle {muscle}"
    );
}
