//! Chapter 4 (chapters/ch4_fe_ultrasound): the inputs load and reject bad values by key, the
//! published numbers cover every ch4 row of the reference CSV with the inconsistency items named,
//! the seeding and zone relabelling are exact on a box, and the chapter's relaxed model keeps its
//! invariants (Table 4.2 A within 2 %, tracts from origin to insertion, lengths ≥ chords, the
//! zone boundary condition only narrows the held surfaces).

use fascicle::chapter::{ChapterEntry, Context};
use fascicle::chapters::ch4_fe_ultrasound::inputs::Inputs;
use fascicle::chapters::ch4_fe_ultrasound::model::{self, mean_sd, DEEP_SLIP, SUPERFICIAL_SLIP};
use fascicle::chapters::ch4_fe_ultrasound::{self as ch4, ENTRY};
use fascicle::geometry::mg::SurfaceLabel;
use fascicle::mesh::samples::pennate_block;
use fascicle::report::Published;
use std::path::Path;

const DIR: &str = "chapters/ch4_fe_ultrasound";

fn inputs_text() -> String {
    std::fs::read_to_string(format!("{DIR}/inputs.toml")).expect("inputs.toml")
}

fn inputs() -> Inputs {
    fascicle::inputs::parse(Path::new("inputs.toml"), &inputs_text()).expect("valid inputs")
}

#[test]
fn the_inputs_load_and_a_bad_value_is_named() {
    let i = inputs();
    assert_eq!(i.geometry.length_mm, 314.24);
    assert_eq!(i.ultrasound.optimal, [15.0, 5.0]);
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
        (
            "pa_change_deg = [1.62, 0.74]",
            "pa_change_deg = [1.62, -0.74]",
            "us_data.pa_change_deg",
        ),
    ] {
        let text = inputs_text();
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err = fascicle::inputs::parse::<Inputs>(Path::new("inputs.toml"), &bad).unwrap_err();
        assert_eq!(err.key, key, "{err:?}");
    }
}

fn csv_rows() -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path("chapters/dissertation-numbers.csv").expect("the CSV");
    r.records()
        .map(|x| x.expect("a row"))
        .filter(|x| x[0].starts_with("ch4."))
        .collect()
}

fn published() -> Published {
    let text = std::fs::read_to_string(format!("{DIR}/published.toml")).expect("published.toml");
    Published::parse(Path::new("published.toml"), &text).expect("valid published.toml")
}

#[test]
fn every_ch4_row_is_published_once_as_printed() {
    let rows = csv_rows();
    let p = published();
    assert_eq!(rows.len(), 200);
    assert_eq!(p.number.len(), rows.len());
    for row in &rows {
        let n: Vec<_> = p.number.iter().filter(|n| n.id == row[0]).collect();
        assert_eq!(n.len(), 1, "{}", &row[0]);
        assert_eq!(n[0].printed, row[1].to_string(), "{}", &row[0]);
        assert_eq!(n[0].decimals.to_string(), row[2].to_string(), "{}", &row[0]);
    }
}

#[test]
fn the_inconsistency_items_touching_ch4_are_named() {
    let p = published();
    let whys: Vec<&str> = p.number.iter().filter_map(|n| n.why.as_deref()).collect();
    for item in [1, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16] {
        let tag = format!("Item {item} of DISSERTATION-INCONSISTENCIES.md");
        assert!(
            whys.iter().any(|w| w.contains(&tag)),
            "item {item} is not named"
        );
    }
    // Every graded result has its band and reason, except exact counts.
    for n in &p.number {
        if let Some(a) = &n.acceptable {
            assert!(
                !a.reason.is_empty() && (a.rel > 0.0 || a.abs > 0.0),
                "{}",
                n.id
            );
        }
    }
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

fn context() -> Context {
    Context {
        chapters_dir: Path::new("chapters").to_path_buf(),
        cache: fascicle::cache::Cache::disabled(),
        quiet: true,
    }
}

#[test]
fn the_chapter_is_registered() {
    let all: &[ChapterEntry] = fascicle::chapters::all();
    assert!(all
        .iter()
        .any(|e| e.id == "ch4" && e.folder == ENTRY.folder));
}

#[test]
fn the_relaxed_model_keeps_its_invariants() {
    let r = ch4::compute(&context(), inputs()).expect("the chapter computes");
    // Table 4.2 A within 2 % (the criterion).
    let d = &r.main.dimensions;
    for (got, printed) in [
        (d.muscle.length_mm, 314.24),
        (d.muscle.max_width_mm, 85.63),
        (d.muscle.thickness_mm, 27.1),
        (d.muscle.volume_mm3 / 1000.0, 240.22),
        (d.superficial.volume_mm3 / 1000.0, 9.11),
        (d.deep.volume_mm3 / 1000.0, 19.70),
    ] {
        assert!(
            (got - printed).abs() <= 0.02 * printed,
            "{got} vs {printed}"
        );
    }
    assert!((r.thin.dimensions.muscle.thickness_mm - 13.0).abs() < 0.05);
    // Three parts sharing nodes: the full mesh has fewer nodes than its parts' meshes together.
    assert_eq!(r.described.full_mesh.parts, 3);
    assert!(r.described.full_mesh.tets > r.described.muscle_mesh.tets);
    for run in [&r.described, &r.zones, &r.described_fine, &r.thin_run] {
        assert!(!run.complete.is_empty());
        assert!(run.complete.len() <= run.seeds);
        for t in &run.complete {
            if let (Some(a), Some(b)) = (t.points.first(), t.points.last()) {
                let chord =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                assert!(t.length_mm >= chord - 1e-9);
            }
            for pa in [t.pa_deep_deg, t.pa_superficial_deg].into_iter().flatten() {
                assert!((0.0..=90.0).contains(&pa));
            }
        }
    }
    // The zones hold less of the interfaces than the text's condition.
    assert!(r.zones.origin_area_mm2 < r.described.origin_area_mm2);
    assert!(r.zones.insertion_area_mm2 < r.described.insertion_area_mm2);
    // The thinner muscle has shorter through-thickness tracts.
    let (thick, _) = ch4::split(&r.described, &r.inputs);
    let (thin, _) = ch4::split(&r.thin_run, &r.inputs);
    assert!(thin.fl_mean_mm < thick.fl_mean_mm);
    // The FE ran on the full mesh and stopped inside the ramp or completed it.
    assert_eq!(r.fe.elements, r.described.full_mesh.hexes);
    assert!((0.0..=1.0).contains(&r.fe.reached_time));
    assert!(r.fe.failure.is_some() || r.fe.reached_time == 1.0);
    // The ultrasound: present fascicles are a subset of those in the FOV, each ≥ 75 % inside.
    assert_eq!(r.us.len(), 2);
    for p in &r.us {
        let rel = &p.table.linearized.relaxed;
        assert!(p.table.three_d.relaxed.n_present <= rel.n_in_fov);
        if let Some(f) = p.table.three_d.relaxed.mean_fraction_in_fov {
            assert!((0.75..=1.0 + 1e-12).contains(&f), "{f}");
        }
    }
    let q = ch4::quantities(&r);
    for name in [
        "ch4.tracts.count",
        "ch4.relaxed.fl_mean_mm",
        "ch4.geometry.muscle_volume_cm3",
        "ch4.mesh.tets",
    ] {
        assert!(q.value(name).is_some_and(f64::is_finite), "{name}");
    }
    // Every result/input quantity published for the computed steps is emitted.
    for n in &published().number {
        if let Some(name) = &n.quantity {
            let computed_here =
                !(name.starts_with("ch4.us.") || name.starts_with("ch4.contracted."));
            // The relaxed ultrasound rows are computed whatever the FE did (their SDs and the
            // 3D pennation only where fascicles are present).
            let relaxed_us = name.starts_with("ch4.us.")
                && name.contains(".relaxed.")
                && !name.contains("pa3d")
                && !name.contains("_sd_");
            if computed_here || relaxed_us {
                assert!(q.get(name).is_some(), "{} → {name} is not emitted", n.id);
            }
        }
    }
}
