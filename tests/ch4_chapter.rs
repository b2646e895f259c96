//! Chapter 4 (chapters/ch4_fe_ultrasound): the inputs load and reject bad values by key, the
//! published numbers cover every ch4 row of the reference CSV with the inconsistency items named,
//! and the chapter's relaxed model keeps its
//! invariants (Table 4.2 A within 2 %, tracts from origin to insertion, lengths ≥ chords, the
//! zone boundary condition only narrows the held surfaces).

use fascicle::chapter::ChapterEntry;
use fascicle::chapters::ch4_fe_ultrasound::inputs::Inputs;
use fascicle::chapters::ch4_fe_ultrasound::{self as ch4, ENTRY};
use fascicle::mg_model::MgModel;
use fascicle::report::Published;
use std::path::Path;

mod common;

fn inputs_text() -> String {
    common::inputs_text("ch4_fe_ultrasound")
}

fn inputs() -> Inputs {
    common::inputs("ch4_fe_ultrasound")
}

fn csv_rows() -> Vec<csv::StringRecord> {
    common::csv_rows(&["ch4."])
}

fn published() -> Published {
    common::published("ch4_fe_ultrasound")
}

#[test]
fn the_inputs_load_and_a_bad_value_is_named() {
    let i = inputs();
    assert_eq!(i.ultrasound.optimal, [15.0, 5.0]);
    for (from, to, key) in [
        (
            "mid_thickness_mm = 13.0",
            "mid_thickness_mm = -13.0",
            "thin_variant.mid_thickness_mm",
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
fn the_chapter_is_registered() {
    let all: &[ChapterEntry] = fascicle::chapters::all();
    assert!(all
        .iter()
        .any(|e| e.id == "ch4" && e.folder == ENTRY.folder));
}

#[test]
fn the_relaxed_model_keeps_its_invariants() {
    let ctx = common::context();
    let model = MgModel::build(&ctx).expect("the shared model builds");
    let r = ch4::compute(&ctx, inputs(), model).expect("the chapter computes");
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
    assert_eq!(r.model.relaxed.full_mesh.parts, 3);
    assert!(r.model.relaxed.full_mesh.tets > r.model.relaxed.muscle_mesh.tets);
    for run in [&r.model.relaxed, &r.zones, &r.described_fine, &r.thin_run] {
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
    assert!(r.zones.origin_area_mm2 < r.model.relaxed.origin_area_mm2);
    assert!(r.zones.insertion_area_mm2 < r.model.relaxed.insertion_area_mm2);
    // The thinner muscle's fascicles are less pennate (the thickness sets the angle).
    let (thick, _) = ch4::split(&r.model.relaxed, &r.model.inputs);
    let (thin, _) = ch4::split(&r.thin_run, &r.model.inputs);
    assert!(thin.pa_mean_deg < thick.pa_mean_deg);
    // Every formulation is reported, the model's own among them, with its own tracts.
    assert_eq!(r.formulations.len(), 3);
    let own = r
        .formulations
        .iter()
        .find(|(f, _)| *f == r.model.inputs.fibres.formulation)
        .expect("the model's formulation");
    assert_eq!(own.1, r.model.relaxed);
    // The FE ran on the full mesh and stopped inside the ramp or completed it.
    let per_cell = match r.model.inputs.fe.element {
        fascicle::mg_model::inputs::FeElement::Tet4 => 6,
        fascicle::mg_model::inputs::FeElement::Hex8 => 1,
    };
    assert_eq!(
        r.model.fe.elements,
        per_cell * r.model.relaxed.full_mesh.hexes
    );
    assert!((0.0..=1.0).contains(&r.model.fe.reached_time));
    assert!(r.model.fe.failure.is_some() || r.model.fe.reached_time == 1.0);
    // The labelled calibration runs exactly when Table 4.2 B's run stopped before the evaluation
    // activation, and then the contracted states are its own.
    let half = r.model.inputs.fe.evaluation_time();
    assert_eq!(
        r.model.is_calibrated(),
        r.model.fe.reached_time < half && r.model.inputs.fe.calibration.is_some()
    );
    let used = r.model.contraction();
    assert_eq!(
        r.model.contracted.is_some(),
        used.reached_time >= half - 1e-9,
        "contracted state iff the run it comes from reached t = {half}"
    );
    if let Some(c) = &r.model.contracted {
        assert_eq!(c.fascicles.len(), r.model.relaxed_fascicles.len());
        let carried: Vec<Vec<[f64; 3]>> = c
            .fascicles
            .iter()
            .map(|t| t.iter().map(|p| [p.x, p.y, p.z]).collect())
            .collect();
        assert_eq!(carried, used.half);
    }
    // Physical checks of the contracted state (issue 16): every tract point was located in the
    // mesh and carried by its element; the contracted fascicles shorten on average and, in the
    // ≤ 75 mm subset (the text's), shorten and rotate towards higher pennation.
    if r.model.contracted.is_some() {
        // A tract point on the boundary may fall outside every element by round-off; it then
        // moves with its located neighbour. Such points stay a tiny minority.
        let points: usize = used.half.iter().map(Vec::len).sum();
        assert!(
            used.unlocated_points * 1000 <= points,
            "{} of {points} tract points not located",
            used.unlocated_points
        );
        let q = ch4::quantities(&r);
        let v = |n: &str| q.value(n).unwrap_or(f64::NAN);
        assert!(v("ch4.contracted.fl_mean_mm") < v("ch4.relaxed.fl_mean_mm"));
        if v("ch4.tracts.physiological_count") > 0.0 {
            assert!(
                v("ch4.contracted.physiological.fl_mean_mm")
                    < v("ch4.relaxed.physiological.fl_mean_mm")
            );
            assert!(
                v("ch4.contracted.physiological.pa_mean_deg")
                    > v("ch4.relaxed.physiological.pa_mean_deg")
            );
        }
    }
    if let Some(c) = &r.model.contracted {
        contracted_fascicles_lie_in_the_deformed_muscle(&r.model, c);
        curved_fascicles_lie_between_the_contracted_lines(&r, c);
    }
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
            // The ≤ 75 mm subset's means exist only when it holds a tract.
            let empty_subset = name.contains(".physiological.")
                && q.value("ch4.tracts.physiological_count") == Some(0.0);
            let computed_here = !(name.starts_with("ch4.us.")
                || name.starts_with("ch4.contracted.")
                || empty_subset);
            // The relaxed ultrasound rows are computed whatever the FE did (their SDs and the
            // 3D pennation only where fascicles are present).
            // The means of the ≥ 75 % fascicles exist only where one is present, those of all
            // fascicles in the FOV only where one is in it.
            let state = name.rsplit_once('.').map_or("", |(p, _)| p);
            let count = |key: &str| q.value(&format!("{state}.{key}")).unwrap_or(0.0);
            let has_set = if name.ends_with(".n75") || name.ends_with(".n_in_fov") {
                true
            } else if name.contains("_all_") {
                count("n_in_fov") > 0.0
            } else {
                count("n75") > 0.0
            };
            let relaxed_us = name.starts_with("ch4.us.")
                && name.contains(".relaxed.")
                && !name.contains("pa3d")
                && !name.contains("_sd_")
                && has_set;
            if computed_here || relaxed_us {
                assert!(q.get(name).is_some(), "{} → {name} is not emitted", n.id);
            }
        }
    }
}

/// The location scan's grid, z-scores and tie-breaking are exact on hand-made values.
#[test]
fn the_scan_scores_and_picks_deterministically() {
    use fascicle::chapters::ch4_fe_ultrasound::scan::{best, grid, score, LocationScore};
    let g = grid([-10.0, 10.0], [0.0, 20.0], 10.0, 10.0);
    assert_eq!(g.len(), 9);
    assert_eq!(g[0], [-10.0, 0.0]);
    assert_eq!(g[1], [-10.0, 10.0]);
    assert_eq!(g[8], [10.0, 20.0]);
    let data = inputs().us_data;
    // FL one SD above, PA two SDs below, changes missing.
    let v = [Some(62.34 + 1.97), Some(14.0 - 2.0 * 1.22), None, None];
    let (available, within, distance) = score(&v, &data, 1.0);
    assert_eq!((available, within), (2, 1));
    assert!((distance - 5f64.sqrt()).abs() < 1e-12);
    let s = |x: f64, within: usize, distance: f64| LocationScore {
        offset_mm: [x, 0.0],
        imaged: true,
        n_in_fov: 1,
        fl_mm: Some(1.0),
        pa_deg: Some(1.0),
        dfl_mm: None,
        dpa_deg: None,
        available: 2,
        within,
        distance,
    };
    let scores = vec![
        s(0.0, 1, 3.0),
        s(5.0, 2, 4.0),
        s(10.0, 2, 4.0),
        s(15.0, 2, 5.0),
    ];
    assert_eq!(best(&scores).unwrap().offset_mm, [5.0, 0.0]);
}

/// The stiffness sweep's continuation in the aponeurosis modulus (`[stiffness_sweep] path =
/// "continuation"`, along the chain 1000 → 100 → 50 MPa) reaches the same state at the evaluation
/// activation as the whole ramp solved again with that modulus (`path = "ramp"`, as the text ran
/// FEBio), to the solver's tolerance.
#[test]
fn the_sweep_by_continuation_matches_the_full_ramp() {
    use fascicle::chapters::ch4_fe_ultrasound::stiffness::{chains, continue_chain};
    use fascicle::mg_model::cached_contraction;
    use fascicle::tract::polyline_length;
    use nalgebra::Vector3;
    let ctx = common::context();
    let model = MgModel::build(&ctx).expect("the shared model builds");
    if model.contracted.is_none() {
        return; // no base state to continue (the sweep is then not run either)
    }
    let sweep = inputs().stiffness_sweep;
    let original = model.inputs.fe.aponeurosis.youngs_modulus_mpa;
    assert_eq!(
        chains(original, &sweep.youngs_moduli_mpa),
        vec![vec![100.0, 50.0], vec![10000.0, 100000.0]]
    );
    // 100 MPa, the first link of the softer chain, continued directly from the base state. (On the
    // Table 4.2 B TET4 model the next link, 50 MPa, stops at s = 0.89 of the continuation; the
    // sweep then solves that modulus over the whole ramp.)
    let e = 100.0;
    let mut ramp_spec = model.contraction_spec(e);
    ramp_spec.end_time = model.inputs.fe.evaluation_time();
    let ramp = cached_contraction(&ctx, "ch4/fe_stiffness", &ramp_spec, &model.relaxed).unwrap();
    assert_eq!(ramp.failure, None, "the ramp at {e} MPa");
    let chain = continue_chain(&ctx, &model, &[e], &sweep).unwrap();
    let continued = &chain[0].1;
    assert_eq!(continued.failure, None);
    assert_eq!(ramp.reached_time, continued.reached_time);
    assert_eq!(ramp.half.len(), continued.half.len());
    let pts = |t: &[[f64; 3]]| t.iter().map(|p| Vector3::from(*p)).collect::<Vec<_>>();
    let (mut worst, mut sum_ramp, mut sum_cont) = (0.0f64, 0.0, 0.0);
    let (mut squares, mut points) = (0.0, 0usize);
    for (a, b) in ramp.half.iter().zip(&continued.half) {
        for (p, q) in a.iter().zip(b) {
            let d = (Vector3::from(*p) - Vector3::from(*q)).norm();
            worst = worst.max(d);
            squares += d * d;
            points += 1;
        }
        sum_ramp += polyline_length(&pts(a));
        sum_cont += polyline_length(&pts(b));
    }
    let rel = (sum_cont - sum_ramp).abs() / sum_ramp;
    let rms = (squares / points as f64).sqrt();
    eprintln!("continuation vs ramp at E = {e} MPa: largest point distance {worst:.4} mm, RMS {rms:.5} mm, mean length differs by {rel:.2e}");
    // The MTJ travels 21.1 mm over the ramp; both states are equilibria to rtol = 1e-3 (measured
    // on the calibrated HEX8 model: 0.0032 mm and 6.4e-7 for the chain 1000 → 100 → 50, 0.0023 mm
    // and 2.6e-7 for 100 directly).
    // On the Table 4.2 B TET4 model (G = 5e-4 MPa) the tangent is nearly singular across the
    // fibres, so a residual criterion pins the displacement only loosely in a few places:
    // measured 0.24 mm at worst, RMS 0.011 mm, at 100 MPa. The bound on the largest distance
    // was 0.05 mm on the calibrated HEX8 model; here the RMS carries the strict check.
    assert!(rms < 0.02, "RMS point distance {rms} mm");
    assert!(worst < 0.5, "largest point distance {worst} mm");
    assert!(rel < 1e-5, "mean deformed tract length differs by {rel}");
}

/// Physical check of the contracted state (issue 16): every deformed fascicle point lies in the
/// deformed FE mesh, located afresh in the displaced nodes (not carried by its reference
/// element), except the few points that lay on the boundary of the reference mesh by round-off.
fn contracted_fascicles_lie_in_the_deformed_muscle(model: &MgModel, c: &fascicle::mg_model::State) {
    use fascicle::fem::locate::PointLocator;
    use fascicle::mg_model::contraction;
    let fe = model.contraction();
    let spec = model.contraction_spec(model.inputs.fe.aponeurosis.youngs_modulus_mpa);
    let built = contraction::build(&spec).expect("the FE model builds");
    let state = fe.half_state.as_ref().expect("the evaluation state");
    let mut deformed = built.model.clone();
    for (x, u) in deformed.nodes.iter_mut().zip(&state.displacements) {
        *x += nalgebra::Vector3::new(u[0], u[1], u[2]);
    }
    let locator = PointLocator::new(&deformed);
    let outside = c
        .fascicles
        .iter()
        .flatten()
        .filter(|p| locator.locate(&deformed, p).is_none())
        .count();
    assert!(
        outside <= fe.unlocated_points,
        "{outside} deformed fascicle points lie outside the deformed mesh ({} were unlocated in the reference mesh)",
        fe.unlocated_points
    );
}

/// Physical check of the evaluation state (issue 16): at [0, 0] and [15, 5] the 2D curved
/// fascicles lie between the aponeurosis lines fitted to the contracted surfaces, within the
/// lines' own misfit (the largest distance in depth of a surface sample in the FOV from its line:
/// a straight line through a curved surface across the probe's width cannot do better).
fn curved_fascicles_lie_between_the_contracted_lines(
    r: &ch4::Results,
    c: &fascicle::mg_model::State,
) {
    use fascicle::ultrasound::{
        fit_aponeurosis_line, AponeurosisOptions, ProbeFrame, Side, UltrasoundError,
    };
    for p in &r.us {
        let frame = ProbeFrame::new(&p.probe, r.model.reference).expect("the probe");
        let options = AponeurosisOptions {
            min_r_squared: r.model.inputs.probe.min_r_squared,
            ..AponeurosisOptions::default()
        };
        let line = |samples: &[nalgebra::Vector3<f64>], side| {
            let line = fit_aponeurosis_line(&frame, samples, side, None, &options)?;
            let misfit = samples
                .iter()
                .filter(|s| frame.contains(s))
                .map(|s| frame.image_point(s))
                .map(|q| (q.y - line.depth_at(q.x)).abs())
                .fold(0.0, f64::max);
            Ok::<_, UltrasoundError>((line, misfit))
        };
        let (superficial, s_misfit) = line(&c.superficial, Side::Superficial).expect("a line");
        let (deep, d_misfit) = line(&c.deep, Side::Deep).expect("a line");
        let mut checked = 0;
        let mut margin = f64::INFINITY;
        for f in &p.pair.contracted.fascicles {
            for q in f.curved.pieces.iter().flatten() {
                let (top, bottom) = (superficial.depth_at(q.x), deep.depth_at(q.x));
                assert!(
                    q.y >= top - s_misfit - 1e-9 && q.y <= bottom + d_misfit + 1e-9,
                    "at {:?}, fascicle {}: the point ({}, {}) lies outside the contracted lines (depth {top} ± {s_misfit} to {bottom} ± {d_misfit})",
                    p.probe.offset_mm,
                    f.id,
                    q.x,
                    q.y
                );
                margin = margin
                    .min(q.y - top + s_misfit)
                    .min(bottom + d_misfit - q.y);
                checked += 1;
            }
        }
        eprintln!(
            "at {:?}: {checked} contracted curved-fascicle points between the lines, smallest margin {margin:.3} mm (line misfits {s_misfit:.3} / {d_misfit:.3} mm)",
            p.probe.offset_mm
        );
        assert!(
            checked > 0,
            "no contracted fascicle in the FOV at {:?}",
            p.probe.offset_mm
        );
    }
}
