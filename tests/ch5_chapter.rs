//! Chapter 5 (chapters/ch5_error_study): the inputs load and reject bad values by key; every ch5
//! and app2 row of the reference CSV is published once, as printed, with the inconsistency items
//! that touch it named; the relaxed path emits only relaxed numbers while the FE contraction is
//! missing (and every missing published number needs the contraction or a location without an
//! image); and the contracted path, driven by stand-in contracted states built here (the identity,
//! and an affine shortening along z), gives the changes those maps imply.

use fascicle::chapter::ChapterEntry;
use fascicle::chapters::ch5_error_study::inputs::Inputs;
use fascicle::chapters::ch5_error_study::{self as ch5, needs_contraction, ENTRY};
use fascicle::mg_model::{MgModel, State};
use fascicle::report::{Published, Role};
use fascicle::ultrasound::polyline_length;
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

mod common;

fn inputs_text() -> String {
    common::inputs_text("ch5_error_study")
}

fn inputs() -> Inputs {
    common::inputs("ch5_error_study")
}

fn csv_rows() -> Vec<csv::StringRecord> {
    common::csv_rows(&["ch5.", "app2."])
}

fn published() -> Published {
    common::published("ch5_error_study")
}

#[test]
fn the_inputs_load_and_a_bad_value_is_named() {
    let i = inputs();
    assert_eq!(i.reference.offset_mm, [15.0, 5.0]);
    assert_eq!(i.location.len(), 9);
    assert_eq!(i.reference.key(), "loc15_5");
    assert_eq!(i.location[7].key(), "locm15_m30");
    for (from, to, key) in [
        (
            "offset_mm = [0.0, 30.0]",
            "offset_mm = [0.0, 3000.0]",
            "location[0].offset_mm[1]",
        ),
        (
            "offset_mm = [15.0, 30.0]",
            "offset_mm = [0.0, 30.0]",
            "location[1].offset_mm",
        ),
        ("label = \"C\"", "label = \"A\"", "location[2].label"),
        (
            "[centroid]\n# §5.4.1 / Table 5 / §5.5: the centroid location E, [0, 0], compared with the reference.\nlabel = \"E\"",
            "[centroid]\nlabel = \"Z\"",
            "centroid.label",
        ),
        (
            "outlier_abs_dpa_deg = 20.0",
            "outlier_abs_dpa_deg = -1.0",
            "aponeurosis.outlier_abs_dpa_deg",
        ),
        ("exact_max_n = 50", "exact_max_n = 0", "statistics.exact_max_n"),
    ] {
        let text = inputs_text();
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err = fascicle::inputs::parse::<Inputs>(Path::new("inputs.toml"), &bad).unwrap_err();
        assert_eq!(err.key, key, "{err:?}");
    }
}

#[test]
fn every_ch5_and_app2_row_is_published_once_as_printed() {
    let rows = csv_rows();
    let p = published();
    assert_eq!(
        rows.iter().filter(|r| r[0].starts_with("ch5.")).count(),
        184
    );
    assert_eq!(
        rows.iter().filter(|r| r[0].starts_with("app2.")).count(),
        435 // with the row "mean PA (all fascicles in FOV)" of locations 6-10 (877 rows in all)
    );
    assert_eq!(p.number.len(), rows.len());
    for row in &rows {
        let n: Vec<_> = p.number.iter().filter(|n| n.id == row[0]).collect();
        assert_eq!(n.len(), 1, "{}", &row[0]);
        assert_eq!(n[0].printed, row[1].to_string(), "{}", &row[0]);
        assert_eq!(n[0].decimals.to_string(), row[2].to_string(), "{}", &row[0]);
    }
    // The names other parts rely on are the ones published rows are keyed to.
    for name in [
        "ch5.ref.linearized.fl_error_pct_initial",
        "ch5.tracking.window.dfl_mean_mm",
        "ch5.aponeurosis.relaxed.dfl_mean_mm",
    ] {
        assert!(p.for_quantity(name).next().is_some(), "{name}");
    }
}

#[test]
fn the_inconsistency_items_touching_ch5_are_named() {
    let p = published();
    let whys: Vec<&str> = p.number.iter().filter_map(|n| n.why.as_deref()).collect();
    for item in [
        1, 2, 10, 11, 12, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32,
    ] {
        let tag = format!("Item {item} of DISSERTATION-INCONSISTENCIES.md");
        assert!(
            whys.iter().any(|w| w.contains(&tag)),
            "item {item} is not named"
        );
    }
    for n in &p.number {
        if let Some(a) = &n.acceptable {
            assert!(
                !a.reason.is_empty() && (a.rel > 0.0 || a.abs > 0.0),
                "{}",
                n.id
            );
        }
        if n.role == Role::Context {
            assert!(n.why.as_deref().is_some_and(|w| !w.is_empty()), "{}", n.id);
        }
    }
}

#[test]
fn the_chapter_is_registered() {
    let all: &[ChapterEntry] = fascicle::chapters::all();
    assert!(all
        .iter()
        .any(|e| e.id == "ch5" && e.folder == ENTRY.folder));
}

#[test]
fn contracted_names_are_recognised() {
    for name in [
        "ch5.loc.loc15_5.lin.contracted.n75",
        "ch5.loc.loc15_5.lin.dfl_mm",
        "ch5.loc.loc15_5.lin.track.dfl_mm",
        "ch5.loc.loc15_5.pcterr.dfl_pct",
        "ch5.fig54.loc0_0.contracted.dfl_mm",
        "ch5.wilcoxon.tracking.fl.p",
        "ch5.aponeurosis.relaxed.dfl_mean_mm",
        "ch5.ref.linearized.fl_error_pct_final",
    ] {
        assert!(needs_contraction(name), "{name}");
    }
    for name in [
        "ch5.loc.loc15_5.lin.relaxed.n75",
        "ch5.loc.loc15_5.pcterr.relaxed.avg_fl_pct",
        "ch5.fig54.loc0_0.relaxed.dfl_mm",
        "ch5.ref.linearized.fl_error_pct_initial",
        "ch5.fig53.slope",
    ] {
        assert!(!needs_contraction(name), "{name}");
    }
}

/// The relaxed model mapped by `p ↦ c + A (p − c)` about the model's reference point, as a
/// stand-in contracted state (3D pennation kept from the relaxed state).
/// The relaxed state mapped by `p ↦ c + a (p − c)` about the probe's reference point `c`; the
/// identity gives the relaxed points bit for bit (`c + (p − c)` can differ from `p` by round-off,
/// which is not what the identity case is meant to test).
fn affine_state(model: &MgModel, a: Matrix3<f64>) -> State {
    let c = model.reference;
    let identity = a == Matrix3::identity();
    let map = |p: &Vector3<f64>| if identity { *p } else { c + a * (p - c) };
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

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn the_relaxed_path_and_the_contracted_path_on_stand_in_states() {
    let ctx = common::context();
    let p = published();

    // 1. As the model is: the relaxed numbers only, while the FE contraction is missing.
    let model = MgModel::build(&ctx).expect("the shared model builds");
    let had_contraction = model.contracted.is_some();
    let r = ch5::compute(&ctx, inputs(), model).expect("the chapter computes");
    let q = ch5::quantities(&r);
    let reference = r.reference();
    assert_eq!(reference.key, "loc15_5");
    if !had_contraction {
        assert!(!r.contracted);
        for quantity in q.iter() {
            assert!(
                !needs_contraction(&quantity.name) || quantity.name == "ch5.contracted_available",
                "{} emitted without a contraction",
                quantity.name
            );
        }
    }
    // Every published result is emitted, or needs the contraction, or its set is empty here.
    let failed: Vec<String> = r.failed.iter().map(|(l, _)| l.key()).collect();
    for n in &p.number {
        let Some(name) = &n.quantity else { continue };
        if q.get(name).is_some() || (!r.contracted && needs_contraction(name)) {
            continue;
        }
        let at_failed = failed.iter().any(|k| name.contains(&format!(".{k}.")));
        let empty_set = name.contains(".loc.")
            && (name.contains("_mean_")
                || name.contains("_sd_")
                || name.contains("frac")
                || name.contains("pcterr")
                || name.contains(".dfl")
                || name.contains(".dpa"))
            || name.starts_with("ch5.fig54.")
            // Eq. 7 at the reference needs its ≥ 75 % fascicles.
            || (name.starts_with("ch5.ref.")
                && q.get("ch5.loc.loc15_5.3d.relaxed.fl_mean_mm").is_none());
        assert!(at_failed || empty_set, "{} → {name} is not emitted", n.id);
    }
    // Eq. 7 of the reference's ≥ 75 % means, recomputed from the emitted means.
    let k = "ch5.loc.loc15_5";
    if let (Some(lin), Some(d3)) = (
        q.value(&format!("{k}.lin.relaxed.fl_mean_mm")),
        q.value(&format!("{k}.3d.relaxed.fl_mean_mm")),
    ) {
        let e = q.value("ch5.ref.linearized.fl_error_pct_initial").unwrap();
        assert!(close(e, ((lin - d3) / d3).abs() * 100.0, 1e-12));
        let s = q.value(&format!("{k}.pcterr.relaxed.avg_fl_pct")).unwrap();
        assert!(close(s, (d3 - lin) / d3 * 100.0, 1e-12));
        assert!(close(s.abs(), e, 1e-12));
    }
    // Figure 5.3's slope against an independent least-squares computation.
    let pts: Vec<(f64, f64)> = reference
        .reused
        .table
        .relaxed_records
        .iter()
        .filter(|f| f.passes_filters && f.fraction_in_fov > 0.0)
        .filter_map(|f| {
            let l = f.linearized_length_mm?;
            Some((
                100.0 * f.fraction_in_fov,
                ((l - f.length_3d_mm) / f.length_3d_mm).abs() * 100.0,
            ))
        })
        .collect();
    if pts.len() >= 3 {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        assert!(close(q.value("ch5.fig53.slope").unwrap(), sxy / sxx, 1e-9));
        assert_eq!(q.value("ch5.fig53.n"), Some(n));
    }
    // Presence is a subset of the FOV at every location.
    for l in &r.locations {
        let t = &l.reused.table;
        assert!(t.linearized.relaxed.n_present <= t.linearized.relaxed.n_in_fov);
    }

    // 2. The identity as the contracted state: every change is zero, and window tracking equals
    //    fascicle tracking and the refitted lines equal the reused ones.
    let mut model = MgModel::build(&ctx).expect("the shared model builds (cached)");
    model.contracted = Some(affine_state(&model, Matrix3::identity()));
    let r = ch5::compute(&ctx, inputs(), model).expect("the chapter computes");
    assert!(r.contracted);
    let q = ch5::quantities(&r);
    for l in &r.locations {
        let k = &l.key;
        for m in ["3d", "lin"] {
            assert_eq!(
                q.value(&format!("ch5.loc.{k}.{m}.relaxed.n75")),
                q.value(&format!("ch5.loc.{k}.{m}.contracted.n75")),
                "{k}"
            );
            for d in [
                "dfl_mm",
                "dpa_deg",
                "track.dfl_mm",
                "track.dpa_deg",
                "dfl_all_mm",
            ] {
                if let Some(v) = q.value(&format!("ch5.loc.{k}.{m}.{d}")) {
                    assert!(v.abs() < 1e-9, "{k} {m} {d} = {v}");
                }
            }
            assert_eq!(
                q.value(&format!("ch5.loc.{k}.{m}.contracted.n75_both")),
                q.value(&format!("ch5.loc.{k}.{m}.relaxed.n75")),
                "{k}"
            );
        }
        if let Some(v) = q.value(&format!("ch5.loc.{k}.refit.dfl_mm")) {
            assert!(v.abs() < 1e-9, "{k} refit {v}");
        }
    }
    // Under the identity every pair is zero, so the signed-rank test has no non-zero pair and is
    // not defined: nothing is emitted.
    assert_eq!(
        q.value("ch5.wilcoxon.tracking.fl.p"),
        None,
        "a Wilcoxon p under the identity ({:?} non-zero pairs)",
        q.value("ch5.wilcoxon.tracking.fl.n")
    );
    if let Some(m) = q.value("ch5.tracking.window.dfl_mean_mm") {
        assert!(m.abs() < 1e-9);
    }

    // 3. A 10 % shortening along z (proximodistal), the depth kept: the 3D fascicle-tracking change
    //    at the reference is the mean change of the mapped polylines' lengths, recomputed here.
    let mut model = MgModel::build(&ctx).expect("the shared model builds (cached)");
    let a = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.9));
    let state = affine_state(&model, a);
    let expected_changes: Vec<f64> = model
        .relaxed_fascicles
        .iter()
        .zip(&state.fascicles)
        .map(|(r0, r1)| polyline_length(r1) - polyline_length(r0))
        .collect();
    model.contracted = Some(state);
    let r = ch5::compute(&ctx, inputs(), model).expect("the chapter computes");
    let q = ch5::quantities(&r);
    let reference = r.reference();
    let present: Vec<usize> = reference
        .reused
        .table
        .relaxed_records
        .iter()
        .filter(|f| f.present)
        .map(|f| f.id)
        .collect();
    if !present.is_empty() {
        let want = present.iter().map(|&i| expected_changes[i]).sum::<f64>() / present.len() as f64;
        let got = q
            .value("ch5.loc.loc15_5.3d.track.dfl_mm")
            .expect("3D fascicle tracking");
        assert!(close(got, want, 1e-9), "{got} vs {want}");
        assert!(got < 0.0, "a shortening map shortens the tracked fascicles");
        assert_eq!(
            q.value("ch5.loc.loc15_5.3d.track.n"),
            Some(present.len() as f64)
        );
    }
    // The contracted numbers are now emitted, the names others rely on included.
    for name in [
        "ch5.ref.linearized.fl_error_pct_initial",
        "ch5.fig53.slope",
        "ch5.fig53.r",
        "ch5.wilcoxon.tracking.fl.p",
        "ch5.wilcoxon.aponeurosis.fl.p",
        "ch5.tracking.window.dfl_mean_mm",
        "ch5.tracking.fascicle.dfl_mean_mm",
        "ch5.aponeurosis.contracted.dfl_mean_mm",
        "ch5.discussion.n_locations_more_contracted",
    ] {
        // Eq. 7 at the reference needs fascicles ≥ 75 % present there.
        let reference_empty = q.get("ch5.loc.loc15_5.3d.relaxed.fl_mean_mm").is_none();
        if name.starts_with("ch5.ref.") && reference_empty {
            continue;
        }
        assert!(q.value(name).is_some_and(f64::is_finite), "{name}");
    }
    for g in ["tracking", "aponeurosis"] {
        for f in ["fl", "pa"] {
            if let Some(pv) = q.value(&format!("ch5.wilcoxon.{g}.{f}.p")) {
                assert!(pv > 0.0 && pv <= 1.0, "{g} {f} p = {pv}");
            }
        }
    }
    // The tables and figures of the contracted path render: no cell names a missing quantity, and
    // the contracted-only figures (Figure 5.4B contracted, 5.6, 5.7, Appendix 1 contracted) exist.
    for t in ch5::tables(&r, &q, &p) {
        let rt = fascicle::report::table::render_table(&t, &q, &p);
        for row in &rt.rows {
            for c in &row.cells {
                assert!(
                    !c.text.starts_with("missing quantity"),
                    "{}: {}",
                    t.id,
                    c.text
                );
                assert!(
                    !c.text.starts_with("unknown printed number"),
                    "{}: {}",
                    t.id,
                    c.text
                );
            }
        }
    }
    let figs = ch5::figures(&r, &q).expect("the figures render");
    for id in [
        "ch5_fig5_4b_map_contracted",
        "ch5_fig5_6_tracking",
        "ch5_fig5_7_aponeurosis",
        "ch5_app1_loc15_5_contracted",
    ] {
        assert!(figs.iter().any(|f| f.id == id), "{id}");
    }
    // The window change is the difference of the two states' emitted means.
    if let (Some(c), Some(r0), Some(d)) = (
        q.value("ch5.loc.loc15_5.lin.contracted.fl_mean_mm"),
        q.value("ch5.loc.loc15_5.lin.relaxed.fl_mean_mm"),
        q.value("ch5.loc.loc15_5.lin.dfl_mm"),
    ) {
        assert!(close(d, c - r0, 1e-9));
    }
}
