//! The composite field of view of two coupled probes (`fascicle::ultrasound::composite`, §6.2.2)
//! on known geometry: a straight fascicle along the probe loses exactly the gap, a fascicle through
//! the depth keeps exactly the imaged depth, one inside the gap is not seen, a zero gap with an
//! unlimited depth is the single probe, and straight fascicles between two flat aponeuroses are
//! linearized exactly across the gap.

use approx::assert_abs_diff_eq;
use fascicle::ultrasound::composite::{measure_pair_composite, CompositeFov, CoupledProbe};
use fascicle::ultrasound::{clip_to_fov, PairOptions, ProbeFrame, StateGeometry};
use nalgebra::Vector3;

fn coupled(gap_mm: f64, depth_mm: f64) -> CoupledProbe {
    CoupledProbe {
        element_length_mm: 46.0,
        gap_mm,
        width_mm: 15.0,
        depth_mm,
        face_above_superficial_mm: 3.0,
        offset_mm: [0.0, 0.0],
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
    }
}

/// A flat sheet of vertices at height `y` (x in [-20, 20], z in [-100, 100], 2 mm apart).
fn sheet(y: f64) -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for i in -10..=10 {
        for k in -50..=50 {
            v.push(Vector3::new(2.0 * i as f64, y, 2.0 * k as f64));
        }
    }
    v
}

fn line(a: Vector3<f64>, b: Vector3<f64>, n: usize) -> Vec<Vector3<f64>> {
    (0..=n)
        .map(|i| a + (b - a) * (i as f64 / n as f64))
        .collect()
}

#[test]
fn the_field_of_view_is_two_boxes_with_a_gap_and_a_depth_limit() {
    let probe = coupled(18.0, 40.0);
    assert_eq!(probe.total_length_mm(), 110.0);
    // Superficial aponeurosis at y = 10 (d = −10): the face is at d = −13, the image ends at 27.
    let fov = CompositeFov::new(&probe, Vector3::zeros(), &sheet(10.0)).unwrap();
    assert_abs_diff_eq!(fov.face_depth_mm, -13.0, epsilon = 1e-12);
    assert!(fov.contains(&Vector3::new(0.0, 0.0, 30.0)));
    assert!(!fov.contains(&Vector3::new(0.0, 0.0, 5.0)), "in the gap");
    assert!(
        !fov.contains(&Vector3::new(0.0, 0.0, 60.0)),
        "beyond the end"
    );
    assert!(
        !fov.contains(&Vector3::new(0.0, -30.0, 30.0)),
        "below the imaged depth"
    );
    assert!(
        !fov.contains(&Vector3::new(0.0, 14.0, 30.0)),
        "above the face"
    );
    assert!(
        !fov.contains(&Vector3::new(8.0, 0.0, 30.0)),
        "beside the footprint"
    );

    // Along the probe: 160 mm, of which 2 × 46 mm are imaged, in two pieces.
    let along = line(
        Vector3::new(0.0, 0.0, -80.0),
        Vector3::new(0.0, 0.0, 80.0),
        7,
    );
    let clip = fov.clip(0, &along).unwrap();
    assert_eq!(clip.pieces.len(), 2);
    assert_abs_diff_eq!(clip.length_in_fov_mm, 92.0, epsilon = 1e-9);
    assert_abs_diff_eq!(clip.fraction_in_fov, 92.0 / 160.0, epsilon = 1e-12);
    assert_abs_diff_eq!(clip.pieces[0][0].z, -55.0, epsilon = 1e-9);
    assert_abs_diff_eq!(clip.pieces[0].last().unwrap().z, -9.0, epsilon = 1e-9);
    assert_abs_diff_eq!(clip.pieces[1][0].z, 9.0, epsilon = 1e-9);

    // Through the depth at z = 20: d from −20 to 60, of which [−13, 27] is imaged.
    let down = line(
        Vector3::new(0.0, 20.0, 20.0),
        Vector3::new(0.0, -60.0, 20.0),
        9,
    );
    let clip = fov.clip(1, &down).unwrap();
    assert_eq!(clip.pieces.len(), 1);
    assert_abs_diff_eq!(clip.length_in_fov_mm, 40.0, epsilon = 1e-9);
    assert_abs_diff_eq!(clip.fraction_in_fov, 0.5, epsilon = 1e-12);

    // Inside the gap nothing is seen.
    let gap = line(
        Vector3::new(0.0, 5.0, 3.0),
        Vector3::new(0.0, -5.0, -3.0),
        4,
    );
    let clip = fov.clip(2, &gap).unwrap();
    assert!(clip.pieces.is_empty());
    assert_eq!(clip.fraction_in_fov, 0.0);
}

#[test]
fn no_gap_and_an_unlimited_depth_is_the_single_probe() {
    let mut probe = coupled(0.0, 1e6);
    probe.yaw_deg = 17.0;
    probe.roll_deg = -8.0;
    probe.offset_mm = [3.0, -4.0];
    let fov = CompositeFov::new(&probe, Vector3::zeros(), &sheet(10.0)).unwrap();
    let single = ProbeFrame::new(&probe.envelope(), Vector3::zeros()).unwrap();
    // A helix-like curved fascicle that leaves and re-enters the footprint.
    let f: Vec<Vector3<f64>> = (0..=200)
        .map(|i| {
            let t = i as f64 / 200.0;
            Vector3::new(20.0 * (15.0 * t).sin(), -10.0 + 20.0 * t, -70.0 + 140.0 * t)
        })
        .collect();
    let a = fov.clip(0, &f).unwrap();
    let b = clip_to_fov(&single, 0, &f).unwrap();
    assert_abs_diff_eq!(a.length_in_fov_mm, b.length_in_fov_mm, epsilon = 1e-9);
    assert_abs_diff_eq!(a.fraction_in_fov, b.fraction_in_fov, epsilon = 1e-12);
    assert!(
        b.pieces.len() >= 2,
        "the test fascicle leaves the FOV: {} pieces",
        b.pieces.len()
    );
}

#[test]
fn straight_fascicles_are_linearized_exactly_across_the_gap() {
    let (superficial, deep) = (sheet(10.0), sheet(-10.0));
    // Straight fascicles from the deep (y = −10) to the superficial (y = 10) sheet over 40 mm of
    // z: length √(20² + 40²), pennation atan(20 / 40) to the flat aponeuroses.
    let fascicles: Vec<Vec<Vector3<f64>>> = (-6..=6)
        .map(|k| {
            let z0 = 8.0 * k as f64 - 20.0;
            line(
                Vector3::new(0.0, -10.0, z0),
                Vector3::new(0.0, 10.0, z0 + 40.0),
                40,
            )
        })
        .collect();
    let state = StateGeometry {
        fascicles: &fascicles,
        superficial_vertices: &superficial,
        deep_vertices: &deep,
    };
    let pair = measure_pair_composite(
        &coupled(18.0, 40.0),
        Vector3::zeros(),
        &state,
        &state,
        &PairOptions::default(),
    )
    .unwrap();
    let mut across_gap = 0;
    for f in &pair.relaxed.fascicles {
        if f.curved.pieces.len() == 2 {
            across_gap += 1;
        }
        if let Ok(l) = &f.linearized {
            assert_abs_diff_eq!(
                l.length_mm,
                (20f64.powi(2) + 40f64.powi(2)).sqrt(),
                epsilon = 1e-9
            );
            assert_abs_diff_eq!(l.pennation_deep_rad, 0.5f64.atan(), epsilon = 1e-12);
        }
    }
    assert!(across_gap > 0, "some fascicles span the gap");
    // A fascicle wholly under one array is wholly in the image.
    assert!(pair
        .relaxed
        .fascicles
        .iter()
        .any(|f| f.fraction_in_fov == 1.0));
}

#[test]
fn bad_coupled_probes_are_rejected_by_field() {
    let mut p = coupled(18.0, 40.0);
    p.depth_mm = 0.0;
    let e = CompositeFov::new(&p, Vector3::zeros(), &sheet(10.0)).unwrap_err();
    assert!(e.to_string().contains("depth_mm"), "{e}");
    let mut p = coupled(-1.0, 40.0);
    p.gap_mm = -1.0;
    let e = CompositeFov::new(&p, Vector3::zeros(), &sheet(10.0)).unwrap_err();
    assert!(e.to_string().contains("gap_mm"), "{e}");
}
