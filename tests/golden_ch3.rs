//! Chapter 3's golden values and published bounds.
//!
//! - Regression goldens: every quantity chapter 3 emits, pinned in `tests/golden/ch3.json` with the
//!   tolerance its numerics allow. `FASCICLE_BLESS=1 cargo test --release --test golden_ch3`
//!   rewrites the file from this run (review the diff before committing).
//! - Published bounds: the chapter's validation claims, which no re-blessing moves.

use fascicle::pipeline::{run_chapters, BuildOptions};
use fascicle::report::golden;
use fascicle::report::Registry;

fn chapter3() -> Registry {
    let opts = BuildOptions {
        out_dir: std::env::temp_dir(),
        chapters: vec!["ch3".into()],
        chapters_dir: fascicle::chapter::default_chapters_dir(),
        quiet: true,
        use_cache: false,
    };
    let mut run = run_chapters(&opts).expect("chapter 3 builds");
    run.reports.remove(0).registry
}

#[test]
fn chapter3_goldens_and_published_bounds() {
    let q = chapter3();
    let v = |name: &str| {
        q.value(name)
            .unwrap_or_else(|| panic!("{name} not emitted"))
    };

    // Published bounds (the dissertation's claims and its Equations 2-3 on Table 1).
    assert!(
        (v("ch3.cadaver.volume_cm3") - 166.41).abs() < 0.005,
        "Eq. 3 volume"
    );
    let pcsa = v("ch3.cadaver.pcsa_cm2");
    assert!(
        (30.455..=30.525).contains(&pcsa),
        "Eq. 2 cadaver PCSA {pcsa} within 30.46-30.52"
    );
    // "Our 3D MG model recapitulated the ex vivo fiber length and PCSA well" (§3.1), on the
    // as-described model.
    let fl = v("ch3.model.fiber_length_mean_mm");
    assert!(
        (51.86 - 5.38..=51.86 + 5.38).contains(&fl),
        "model FL {fl} within the cadaver mean ± SD"
    );
    let model_pcsa = v("ch3.model.pcsa_cm2");
    assert!(
        (model_pcsa - 30.52).abs() <= 0.10 * 30.52,
        "model PCSA {model_pcsa} within 10 % of 30.52"
    );
    // "...but not the pennation angle or volume as closely": the fibres are less pennate than
    // the cadaver's 18.33 ± 2.36°.
    assert!(v("ch3.model.pennation_fibres_deg") < 18.33 - 2.36);
    assert_eq!(
        v("ch3.model.parts"),
        3.0,
        "two cuts divide the model into three parts (§3.3.2)"
    );
    // §3.5: "fibers that span less than 1/5th of the muscle".
    assert!(v("ch3.model.fiber_length_mean_mm") / v("ch3.input.muscle_length_mm") < 0.2);

    // Regression goldens.
    let path = golden::golden_path("ch3");
    if std::env::var("FASCICLE_BLESS").is_ok_and(|s| s == "1") {
        golden::bless(&golden::golden_path("ch3"), &q).expect("write goldens");
        eprintln!("blessed {} quantities into {}", q.len(), path.display());
        return;
    }
    let pinned = golden::read_golden(&path).expect("tests/golden/ch3.json exists (bless it)");
    let drifts = golden::compare(&q, &pinned);
    for d in &drifts {
        eprintln!("drift: {d}");
    }
    assert!(
        drifts.is_empty(),
        "{} quantities of chapter 3 drifted (listed above)",
        drifts.len()
    );
}
