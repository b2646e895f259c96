//! The shared MG model (src/mg_model, chapters/mg_model/inputs.toml): its inputs load and reject
//! bad values by the key they name; mean and SD are exact; seeding and the zone relabelling are
//! exact on a box; the deformed pennation of a carried surface patch equals the analytic angle
//! under an affine deformation (`n ∥ F⁻ᵀN`).

use fascicle::geometry::mg::SurfaceLabel;
use fascicle::mesh::samples::pennate_block;
use fascicle::mg_model::contraction::{deformed_end_angle, patch};
use fascicle::mg_model::relaxed::{self as model, mean_sd, DEEP_SLIP, SUPERFICIAL_SLIP};
use fascicle::mg_model::ModelInputs;
use fascicle::ultrasound::FascicleEnd;
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

fn inputs_text() -> String {
    std::fs::read_to_string("chapters/mg_model/inputs.toml").expect("inputs.toml")
}

#[test]
fn the_model_inputs_load_and_a_bad_value_is_named() {
    let i: ModelInputs =
        fascicle::inputs::parse(Path::new("inputs.toml"), &inputs_text()).expect("valid inputs");
    assert_eq!(i.geometry.length_mm, 314.24);
    assert!((i.fe.aponeurosis.mooney_rivlin_c1_mpa() - 250.0).abs() < 1e-12);
    for (from, to, key) in [
        (
            "origin_fraction = 0.5",
            "origin_fraction = 0.0",
            "fibres.origin_fraction",
        ),
        (
            "lambda_star = 1.4",
            "lambda_star = 0.9",
            "fe.muscle.lambda_star",
        ),
        ("fixed_dofs = 3 ", "fixed_dofs = 2 ", "fe.fixed_dofs"),
        (
            "thickness_cells = 6",
            "thickness_cells = 1",
            "mesh.thickness_cells",
        ),
        ("width_mm = 15.0", "width_mm = 0.0", "probe.width_mm"),
        (
            "residual_tolerance = 1e-3",
            "residual_tolerance = 2.0",
            "fe.residual_tolerance",
        ),
        ("g1_mpa = 0.2", "g1_mpa = -0.2", "fe.calibration.g1_mpa"),
        // The fibre-field, element and probe-sampling keys (issue 16).
        (
            "formulation = \"stokes\"",
            "formulation = \"cfd\"",
            "fibres.formulation",
        ),
        (
            "stokes_friction = 1e-6",
            "stokes_friction = 0.0",
            "fibres.stokes_friction",
        ),
        ("element = \"tet4\"", "element = \"hex20\"", "fe.element"),
        (
            "surface_sample_mm = 0.5",
            "surface_sample_mm = 0.0",
            "probe.surface_sample_mm",
        ),
    ] {
        let text = inputs_text();
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err =
            fascicle::inputs::parse::<ModelInputs>(Path::new("inputs.toml"), &bad).unwrap_err();
        assert_eq!(err.key, key, "{err:?}");
    }
}

/// The labelled calibration changes the muscle's shear moduli and the solver effort only; without
/// a `[fe.calibration]` table there is none.
#[test]
fn the_calibrated_spec_differs_from_table_4_2_b_only_where_labelled() {
    let i: ModelInputs =
        fascicle::inputs::parse(Path::new("inputs.toml"), &inputs_text()).expect("valid inputs");
    let e = i.fe.aponeurosis.youngs_modulus_mpa;
    let described = i.fe_spec(e);
    let calibrated = i.calibrated_spec(e).expect("a calibration");
    let c = i.fe.calibration.clone().expect("a calibration");
    assert_eq!(calibrated.fe.muscle.g1_mpa, c.g1_mpa);
    assert_eq!(calibrated.fe.muscle.g2_mpa, c.g2_mpa);
    assert_eq!(calibrated.fe.max_retries, c.max_retries);
    let mut undo = calibrated.clone();
    undo.fe.muscle = described.fe.muscle.clone();
    undo.fe.min_time_step = described.fe.min_time_step;
    undo.fe.max_retries = described.fe.max_retries;
    undo.fe.max_iterations = described.fe.max_iterations;
    undo.fe.calibration = described.fe.calibration.clone();
    assert_eq!(undo, described);
    // The table headers at the start of a line (comments may name the table too).
    let start = inputs_text()
        .find("\n[fe.calibration]\n")
        .expect("the table");
    let end = inputs_text().find("\n[probe]\n").expect("the probe table");
    let text = inputs_text();
    let without = format!("{}{}", &text[..start], &text[end..]);
    let j: ModelInputs =
        fascicle::inputs::parse(Path::new("inputs.toml"), &without).expect("valid inputs");
    assert!(j.calibrated_spec(e).is_none());
}

/// A fascicle ending on the plane y = 0 at 20° to it, and an affine map `F` (shear and stretch):
/// the angle formed from the carried patch equals the angle of `F t` to the plane of `F⁻ᵀ N`.
#[test]
fn the_deformed_pennation_of_a_carried_patch_is_exact() {
    let n = Vector3::y();
    let theta = 20f64.to_radians();
    let t = Vector3::new(0.0, theta.sin(), theta.cos());
    let end = Vector3::new(1.0, 0.0, 2.0);
    let fascicle = vec![end + 10.0 * t, end + 5.0 * t, end];
    let reference = deformed_end_angle(&fascicle, FascicleEnd::Last, &patch(end, n)).unwrap();
    assert!((reference - 20.0).abs() < 1e-10, "{reference}");
    let f = Matrix3::new(1.1, 0.0, 0.0, 0.0, 0.8, 0.3, 0.0, -0.2, 1.2);
    let map = |p: &Vector3<f64>| f * p;
    let carried: Vec<Vector3<f64>> = patch(end, n).iter().map(map).collect();
    let deformed: Vec<Vector3<f64>> = fascicle.iter().map(map).collect();
    let got = deformed_end_angle(&deformed, FascicleEnd::Last, &carried).unwrap();
    let ft = (f * t).normalize();
    let fn_ = (f.try_inverse().unwrap().transpose() * n).normalize();
    let expected = ft.dot(&fn_).abs().asin().to_degrees();
    assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
    assert!((got - 20.0).abs() > 1.0, "the map changes the angle");
}

#[test]
fn mean_and_sample_sd_are_exact() {
    let (m, sd) = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
    assert!((m - 5.0).abs() < 1e-12);
    assert!((sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
    assert_eq!(mean_sd(&[3.0]), (3.0, 0.0));
    assert!(mean_sd(&[]).0.is_nan());
}

/// The sample block (a box): its top face relabelled the superficial interface and its bottom
/// face the deep one; seeds and zones checked against the exact areas.
#[test]
fn seeds_and_zones_on_a_box_are_exact() {
    let mut mesh = pennate_block([4, 4, 8]);
    let (lo, hi) = mesh.bbox();
    let sup = SurfaceLabel::SuperficialInterface.id();
    let deep = SurfaceLabel::DeepInterface.id();
    for f in 0..mesh.faces.len() {
        let c = mesh.face_centroid(f);
        mesh.faces[f].label = if (c.y - hi.y).abs() < 1e-9 {
            sup
        } else if (c.y - lo.y).abs() < 1e-9 {
            deep
        } else {
            3
        };
    }
    let face_area = (hi.x - lo.x) * (hi.z - lo.z);
    assert!((mesh.surface_area(sup) - face_area).abs() < 1e-9 * face_area);
    // Seeds: one per occupied square, all just inside the superficial face.
    let spacing = (hi.x - lo.x) / 4.0;
    let seeds = model::origin_seeds(&mesh, spacing);
    assert!(!seeds.is_empty());
    for s in &seeds {
        assert!((s.y - (hi.y - 1e-3)).abs() < 1e-9, "{s}");
    }
    let mut keys: Vec<(i64, i64)> = seeds
        .iter()
        .map(|s| {
            (
                (s.x / spacing).floor() as i64,
                (s.z / spacing).floor() as i64,
            )
        })
        .collect();
    let n = keys.len();
    keys.dedup();
    assert_eq!(keys.len(), n, "one seed per square");
    // Zones: the held areas are the stated fractions (face rows fall on the cuts).
    let mut zoned = mesh.clone();
    model::relabel_zones(&mut zoned, 0.5, 0.25);
    let held_sup = zoned.surface_area(sup);
    let held_deep = zoned.surface_area(deep);
    assert!((held_sup + zoned.surface_area(SUPERFICIAL_SLIP) - face_area).abs() < 1e-9);
    assert!((held_deep + zoned.surface_area(DEEP_SLIP) - face_area).abs() < 1e-9);
    assert!(
        held_sup > 0.4 * face_area && held_sup < 0.6 * face_area,
        "{held_sup}"
    );
    assert!(
        held_deep > 0.15 * face_area && held_deep < 0.35 * face_area,
        "{held_deep}"
    );
    // The held superficial zone is the proximal (high z) one, the deep zone the distal one.
    let zs = |label: u32| {
        zoned.face_centroids(label).iter().map(|c| c.z).sum::<f64>()
            / zoned.face_centroids(label).len() as f64
    };
    assert!(zs(sup) > zs(SUPERFICIAL_SLIP));
    assert!(zs(deep) < zs(DEEP_SLIP));
}

/// The legacy-VTK tract file lists every point once and every tract as one polyline.
#[test]
fn the_tract_export_is_well_formed() {
    let t = vec![
        vec![Vector3::zeros(), Vector3::x()],
        vec![Vector3::y(), Vector3::z(), Vector3::new(1.0, 1.0, 1.0)],
    ];
    let s = fascicle::mg_model::export::tracts_vtk("t", &t);
    assert!(s.contains("POINTS 5 double\n"));
    assert!(s.contains("LINES 2 7\n2 0 1\n3 2 3 4\n"));
}
