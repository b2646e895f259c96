//! Chapter 4 with its FE solves cached (the "a probe change reruns in seconds"): the MG
//! model from the step cache, one probe placement imaged relaxed and contracted (§4.3.5), and the
//! whole chapter computed from the cache (the location scan included). The first call fills the
//! cache under `target/tmp/` (every FE solve, minutes); the build's from-scratch times are in
//! report/timings.json. `cargo bench --bench ch4`.
use fascicle::chapter::Context;
use fascicle::chapters::ch4_fe_ultrasound::{self as ch4, inputs::Inputs};
use fascicle::mg_model::MgModel;
use std::path::PathBuf;

fn context() -> Context {
    Context {
        chapters_dir: fascicle::chapter::default_chapters_dir(),
        cache: fascicle::cache::Cache::new(
            PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(".fascicle-cache"),
        ),
        quiet: true,
    }
}

fn inputs() -> Inputs {
    let path = fascicle::chapter::default_chapters_dir().join("ch4_fe_ultrasound/inputs.toml");
    fascicle::inputs::load(&path).expect("chapter 4 inputs")
}

/// The model with its FE from the cache, computed (once) if absent.
fn model() -> MgModel {
    MgModel::build(&context()).expect("the MG model builds")
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn probe_placement(bencher: divan::Bencher) {
    let model = model();
    let probe = model.probe_at([10.0, -20.0]);
    let options = model.imaging_options();
    bencher.bench_local(|| model.image(&[probe], &options).expect("images").len());
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn chapter_from_cache(bencher: divan::Bencher) {
    let ctx = context();
    // Fill the cache (the chapter's own steps too) before timing.
    ch4::compute(&ctx, inputs(), model()).expect("the chapter computes");
    bencher.bench_local(|| {
        let model = MgModel::build(&ctx).expect("the MG model builds");
        ch4::compute(&ctx, inputs(), model)
            .expect("the chapter computes")
            .stiffness
            .len()
    });
}

fn main() {
    divan::main();
}
