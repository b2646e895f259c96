//! Chapter 4's regression goldens: every quantity chapter 4 emits, pinned in
//! `tests/golden/ch4.json` (`FASCICLE_BLESS=1 cargo test --release --test golden_ch4` rewrites it
//! from this run). Chapter 4 is not finished (the FE contraction does not converge yet, see the
//! report); these goldens pin what it computes now so that any drift is seen.

use fascicle::pipeline::{run_chapters, BuildOptions};
use fascicle::report::golden;

#[test]
fn chapter4_goldens() {
    let opts = BuildOptions {
        // The step cache is shared by the chapter 4-6 tests (keyed by the step hash and the
        // inputs), so the shared MG model is computed once per test run.
        out_dir: std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")),
        chapters: vec!["ch4".into()],
        chapters_dir: fascicle::chapter::default_chapters_dir(),
        quiet: true,
        use_cache: true,
    };
    let mut run = run_chapters(&opts).expect("chapter 4 builds");
    let q = run.reports.remove(0).registry;
    // Published bound: Table 4.2 A's muscle dimensions are model inputs, met within 2 %.
    for (name, published) in [
        ("ch4.geometry.muscle_length_mm", 314.24),
        ("ch4.geometry.muscle_max_width_mm", 85.63),
        ("ch4.geometry.muscle_volume_cm3", 240.22),
    ] {
        let v = q
            .value(name)
            .unwrap_or_else(|| panic!("{name} not emitted"));
        assert!(
            (v - published).abs() <= 0.02 * published,
            "{name} = {v}, published {published}"
        );
    }
    let path = golden::golden_path("ch4");
    if std::env::var("FASCICLE_BLESS").is_ok_and(|s| s == "1") {
        golden::bless(&golden::golden_path("ch4"), &q).expect("write goldens");
        eprintln!("blessed {} quantities into {}", q.len(), path.display());
        return;
    }
    let pinned = golden::read_golden(&path).expect("tests/golden/ch4.json exists (bless it)");
    let drifts = golden::compare(&q, &pinned);
    for d in &drifts {
        eprintln!("drift: {d}");
    }
    assert!(
        drifts.is_empty(),
        "{} quantities of chapter 4 drifted (listed above)",
        drifts.len()
    );
}
