//! Chapter 6's regression goldens: every quantity chapter 6 emits, pinned in
//! `tests/golden/ch6.json` (`FASCICLE_BLESS=1 cargo test --release --test golden_ch6` rewrites it
//! from this run). While the FE contraction does not reach 50 % activation the contracted results
//! are absent (`ch6.contracted.computed` = 0); when it lands they appear as drifts, to be reviewed
//! and re-blessed.

use fascicle::pipeline::{run_chapters, BuildOptions};
use fascicle::report::golden;

#[test]
fn chapter6_goldens() {
    let opts = BuildOptions {
        // The step cache is shared by the chapter 4-6 tests (keyed by the step hash and the
        // inputs), so the shared MG model is computed once per test run.
        out_dir: std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")),
        chapters: vec!["ch6".into()],
        chapters_dir: fascicle::chapter::default_chapters_dir(),
        quiet: true,
        use_cache: true,
    };
    let mut run = run_chapters(&opts).expect("chapter 6 builds");
    let q = run.reports.remove(0).registry;
    // The names other parts rely on.
    for name in [
        "ch6.rotation.fl_error_slope_mm_per_deg",
        "ch6.curvature.relaxed_mean_per_m",
    ] {
        assert!(
            q.value(name).is_some_and(f64::is_finite),
            "{name} not emitted"
        );
    }
    let computed = q.value("ch6.contracted.computed") == Some(1.0);
    assert_eq!(
        q.value("ch6.curvature.contracted_mean_per_m").is_some(),
        computed,
        "the contracted curvature is emitted exactly when the contraction was computed"
    );
    let path = golden::golden_path("ch6");
    if std::env::var("FASCICLE_BLESS").is_ok_and(|s| s == "1") {
        golden::bless(&golden::golden_path("ch6"), &q).expect("write goldens");
        eprintln!("blessed {} quantities into {}", q.len(), path.display());
        return;
    }
    let pinned = golden::read_golden(&path).expect("tests/golden/ch6.json exists (bless it)");
    let drifts = golden::compare(&q, &pinned);
    for d in &drifts {
        eprintln!("drift: {d}");
    }
    assert!(
        drifts.is_empty(),
        "{} quantities of chapter 6 drifted (listed above)",
        drifts.len()
    );
}
