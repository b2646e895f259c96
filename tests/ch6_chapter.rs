//! Chapter 6 (chapters/ch6_extensions): the inputs load and reject bad values by key; the sweep
//! grid is what the text describes; the image errors are computed as defined on hand-made
//! records; curvature is 1/r on an arc and 0 on a line through the chapter's settings; and on the
//! model: a 0° rotation or tilt is the unrotated probe, a rotation by θ and by θ − 180° image the
//! same plane (same fascicles, lengths and angles), and the contracted code path, fed a stand-in
//! state (the relaxed model scaled by s about its reference point), fills every contracted result,
//! with the curvature scaled by 1/s.

use approx::assert_relative_eq;
use fascicle::chapter::ChapterEntry;
use fascicle::chapters::ch6_extensions::inputs::Inputs;
use fascicle::chapters::ch6_extensions::{self as ch6, studies, ENTRY};
use fascicle::mg_model::{MgModel, State};
use fascicle::ultrasound::FascicleRecord;
use nalgebra::Vector3;
use std::path::Path;

mod common;

fn inputs_text() -> String {
    common::inputs_text("ch6_extensions")
}

fn inputs() -> Inputs {
    common::inputs("ch6_extensions")
}

#[test]
fn the_inputs_load_and_a_bad_value_is_named() {
    let i = inputs();
    assert_eq!(i.coupled_probe.element_length_mm, 46.0);
    assert_eq!(i.curvature.samples, 100);
    for (from, to, key) in [
        ("step_deg = 5.0", "step_deg = 7.0", "sweep.step_deg"),
        ("min_deg = -40.0", "min_deg = 10.0", "sweep.min_deg"),
        ("gap_mm = 18.0", "gap_mm = -18.0", "coupled_probe.gap_mm"),
        (
            "depth_mm = 40.0\nwidth_mm",
            "depth_mm = 0.0\nwidth_mm",
            "coupled_probe.depth_mm",
        ),
        (
            "polynomial_degree = 3",
            "polynomial_degree = 1",
            "curvature.polynomial_degree",
        ),
        ("samples = 100", "samples = 1", "curvature.samples"),
        ("pixel_mm = 0.2", "pixel_mm = 0.0", "bmode.pixel_mm"),
        (
            "site_names = [\"centroid\", \"optimal\"]",
            "site_names = [\"centroid\"]",
            "alignment.site_names",
        ),
        (
            "curvature_mvc_per_m = 5.2",
            "curvature_mvc_per_m = -5.2",
            "literature.curvature_mvc_per_m",
        ),
        ("seed = 6", "seed = \"six\"", "bmode.seed"),
    ] {
        let text = inputs_text();
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err = fascicle::inputs::parse::<Inputs>(Path::new("inputs.toml"), &bad).unwrap_err();
        assert_eq!(err.key, key, "{err:?}");
    }
}

#[test]
fn the_sweep_is_minus_40_to_40_at_9_equidistant_sites() {
    let s = inputs().sweep;
    let a = s.angles_deg();
    assert_eq!(a.len(), 17);
    assert_eq!((a[0], a[8], a[16]), (-40.0, 0.0, 40.0));
    let sites = s.sites();
    assert_eq!(sites.len(), 9);
    assert_eq!(sites[4], [0.0, 0.0], "the mid-belly is the centre");
    // Neighbours on the grid are one spacing apart, in x and in z.
    for (k, site) in sites.iter().enumerate() {
        let (i, j) = (k % 3, k / 3);
        if i < 2 {
            assert_eq!(sites[k + 1][0] - site[0], s.site_spacing_mm);
        }
        if j < 2 {
            assert_eq!(sites[k + 3][1] - site[1], s.site_spacing_mm);
        }
    }
    assert_eq!(ch6::angle_key(-40.0), "m40");
    assert_eq!(ch6::angle_key(5.0), "p5");
    assert_eq!(ch6::angle_key(0.0), "0");
}

fn record(
    id: usize,
    fl3d: f64,
    fllin: Option<f64>,
    pa3d: f64,
    palin: f64,
    frac: f64,
) -> FascicleRecord {
    FascicleRecord {
        id,
        fraction_in_fov: frac,
        length_3d_mm: fl3d,
        pennation_3d_rad: pa3d.to_radians(),
        linearized_length_mm: fllin,
        linearized_pennation_rad: fllin.map(|_| palin.to_radians()),
        curved_length_2d_mm: 0.0,
        passes_filters: true,
        present: frac >= 0.75,
    }
}

#[test]
fn image_errors_are_means_over_the_compared_fascicles() {
    let records = [
        record(0, 50.0, Some(52.0), 20.0, 23.0, 1.0),
        record(1, 40.0, Some(36.0), 10.0, 9.0, 0.8),
        // Present but not linearizable: counted present, not compared.
        record(2, 45.0, None, 15.0, 0.0, 0.9),
        // In the FOV but not present.
        record(3, 30.0, Some(10.0), 15.0, 40.0, 0.5),
        // Outside the FOV.
        record(4, 30.0, None, 15.0, 0.0, 0.0),
    ];
    let m = studies::metrics(&records);
    assert_eq!((m.n_present, m.n_in_fov, m.n_compared), (3, 4, 2));
    assert_relative_eq!(m.fl_error_mm.unwrap(), (2.0 - 4.0) / 2.0);
    assert_relative_eq!(m.fl_abs_error_mm.unwrap(), 3.0);
    assert_relative_eq!(
        m.fl_abs_error_pct.unwrap(),
        (4.0 + 10.0) / 2.0,
        epsilon = 1e-12
    );
    assert_relative_eq!(m.pa_error_deg.unwrap(), (3.0 - 1.0) / 2.0, epsilon = 1e-12);
    assert_relative_eq!(m.pa_abs_error_deg.unwrap(), 2.0, epsilon = 1e-12);
    assert_relative_eq!(m.fl3d_mean_mm.unwrap(), 45.0);
    assert_relative_eq!(
        m.mean_fraction_in_fov.unwrap(),
        (1.0 + 0.8 + 0.9 + 0.5) / 4.0
    );
    // Nothing compared: no errors, counts still.
    let none = studies::metrics(&records[3..]);
    assert_eq!(none.n_compared, 0);
    assert!(none.fl_error_mm.is_none() && none.pa_abs_error_deg.is_none());
}

#[test]
fn curvature_with_the_chapters_settings_is_one_over_r_on_an_arc_and_zero_on_a_line() {
    let c = inputs().curvature;
    // A 52 mm arc of radius 150 mm bent by 20° (a mildly curved fascicle): κ = 6.67 1/m, which
    // a cubic captures within 0.3 % (crate::tract::curvature's measured accuracy).
    let r = 150.0;
    let arc: Vec<Vector3<f64>> = (0..=60)
        .map(|i| {
            let t = 20f64.to_radians() * i as f64 / 60.0;
            Vector3::new(r * t.cos(), 3.0, r * t.sin())
        })
        .collect();
    let straight: Vec<Vector3<f64>> = (0..=30)
        .map(|i| Vector3::new(1.0, 2.0, 3.0) + Vector3::new(0.3, -0.2, 1.0) * i as f64)
        .collect();
    let k = studies::curvatures(&[arc, straight], c.polynomial_degree, c.samples);
    assert_relative_eq!(k[0].unwrap(), 1000.0 / r, max_relative = 3e-3);
    assert!(k[1].unwrap().abs() < 1e-9, "{:?}", k[1]);
    // The aligning pitch lays the probe on the surface: e_a ∥ (0, m, 1).
    let m: f64 = 0.12;
    let pitch = studies::aligning_pitch_deg(m.atan().to_degrees());
    let p = fascicle::ultrasound::Probe {
        pitch_deg: pitch,
        ..fascicle::ultrasound::Probe::clark_franz([0.0, 0.0])
    };
    let e_a = p.rotation() * Vector3::z();
    assert_relative_eq!(e_a.y / e_a.z, m, epsilon = 1e-12);
}

#[test]
fn the_chapter_is_registered_and_prints_no_numbers() {
    let all: &[ChapterEntry] = fascicle::chapters::all();
    assert!(all
        .iter()
        .any(|e| e.id == "ch6" && e.folder == ENTRY.folder));
    let p = common::published("ch6_extensions");
    assert!(p.number.is_empty());
    let mut r = csv::Reader::from_path("chapters/dissertation-numbers.csv").expect("the CSV");
    assert_eq!(
        r.records()
            .filter(|x| x.as_ref().is_ok_and(|x| x[0].starts_with("ch6.")))
            .count(),
        0
    );
}

fn same(a: &studies::Metrics, b: &studies::Metrics, tol: f64) {
    assert_eq!(
        (a.n_present, a.n_in_fov, a.n_compared),
        (b.n_present, b.n_in_fov, b.n_compared)
    );
    for (x, y) in [
        (a.fl3d_mean_mm, b.fl3d_mean_mm),
        (a.fllin_mean_mm, b.fllin_mean_mm),
        (a.palin_mean_deg, b.palin_mean_deg),
        (a.mean_fraction_in_fov, b.mean_fraction_in_fov),
    ] {
        assert_eq!(x.is_some(), y.is_some());
        if let (Some(x), Some(y)) = (x, y) {
            assert!((x - y).abs() <= tol * (1.0 + x.abs()), "{x} vs {y}");
        }
    }
}

/// The relaxed model scaled by `s` about its reference point, as a stand-in contracted state.
fn scaled_state(model: &MgModel, s: f64) -> State {
    let map = |p: &Vector3<f64>| model.reference + (p - model.reference) * s;
    State {
        fascicles: model
            .relaxed_fascicles
            .iter()
            .map(|f| f.iter().map(map).collect())
            .collect(),
        superficial: model.superficial.iter().map(map).collect(),
        deep: model.deep.iter().map(map).collect(),
        pa_deg: model.relaxed_pa_deg.clone(),
    }
}

#[test]
fn on_the_model_rotations_and_the_contracted_path_behave() {
    let ctx = common::context();
    let mut model = MgModel::build(&ctx).expect("the shared model builds");
    let image = |m: &MgModel, site: [f64; 2], roll: f64, yaw: f64| {
        studies::image_one(m, studies::probe(m, site, roll, 0.0, yaw), "test")
            .expect("images")
            .expect("an image there")
            .relaxed
    };
    let centroid = [0.0, 0.0];
    let plain = studies::image_one(&model, model.probe_at(centroid), "test")
        .unwrap()
        .unwrap()
        .relaxed;
    assert!(
        plain.n_present > 0,
        "fascicles under the probe at the centroid"
    );
    // Rotation by θ and by θ − 180° image the same plane, mirrored along the probe.
    for theta in [0.0, 20.0, 40.0] {
        let a = image(&model, centroid, 0.0, theta);
        let b = image(&model, centroid, 0.0, theta - 180.0);
        same(&a, &b, 1e-9);
        if theta == 0.0 {
            same(&a, &plain, 0.0);
        }
    }

    // The stand-in contraction: the relaxed model scaled by s about the reference point.
    let s = 1.1;
    model.contracted = Some(scaled_state(&model, s));
    let r = ch6::compute(&ctx, inputs(), model).expect("the chapter computes");
    // The sweeps' 0° entries are the unrotated probe at each site.
    let k0 = r
        .rotation
        .angles_deg
        .iter()
        .position(|a| *a == 0.0)
        .unwrap();
    for (k, site) in r.rotation.sites.iter().enumerate() {
        let direct = studies::image_one(&r.model, r.model.probe_at(*site), "test").unwrap();
        match (direct, r.rotation.cells[k][k0], r.tilt.cells[k][k0]) {
            (Some(d), Some(a), Some(b)) => {
                same(&d.relaxed, &a, 0.0);
                same(&d.relaxed, &b, 0.0);
            }
            (None, None, None) => {}
            other => panic!("site {k}: {other:?}"),
        }
    }
    let q = ch6::quantities(&r);
    assert_eq!(q.value("ch6.contracted.computed"), Some(1.0));
    let relaxed = q.value("ch6.curvature.relaxed_mean_per_m").unwrap();
    let contracted = q.value("ch6.curvature.contracted_mean_per_m").unwrap();
    assert_relative_eq!(contracted, relaxed / s, max_relative = 1e-9);
    for name in [
        "ch6.rotation.fl_error_slope_mm_per_deg",
        "ch6.tilt.fl_error_slope_mm_per_deg",
        "ch6.alignment.centroid.unaligned.contracted.n75",
        "ch6.size.centroid.coupled.contracted.n75",
    ] {
        assert!(q.value(name).is_some_and(f64::is_finite), "{name}");
    }
    // Scaling about the reference point grows every fascicle by s: the contracted 3D lengths of
    // the compared fascicles are s times theirs when relaxed wherever the same set is compared.
    let u = &r.alignment[0].images[0].1.as_ref().unwrap();
    let (rel, con) = (u.relaxed, u.contracted.unwrap());
    if rel.n_compared == con.n_compared && rel.n_compared > 0 {
        let t = &u.placement.table;
        let same_set = t
            .relaxed_records
            .iter()
            .zip(&t.contracted_records)
            .all(|(a, b)| studies::compared(a).is_some() == studies::compared(b).is_some());
        if same_set {
            assert_relative_eq!(
                con.fl3d_mean_mm.unwrap(),
                s * rel.fl3d_mean_mm.unwrap(),
                max_relative = 1e-9
            );
        }
    }
}
