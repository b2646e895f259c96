//! Chapter 3's model run (mesh, Laplace solve, tractography, measurement) at three mesh sizes:
//! `cargo bench --bench ch3`. The build's whole-chapter time is in report/timings.json.

use fascicle::chapters::ch3_ex_vivo::{inputs::Inputs, model, run_spec_pub, solid::Guides};

fn inputs() -> Inputs {
    let path = fascicle::chapter::default_chapters_dir().join("ch3_ex_vivo/inputs.toml");
    fascicle::inputs::load(&path).expect("chapter 3 inputs")
}

#[divan::bench(args = [0.6, 1.0, 1.5], sample_count = 3)]
fn model_run(scale: f64) -> model::RunResult {
    let i = inputs();
    let spec = run_spec_pub(&i, Guides::as_described(&i), scale);
    model::run(&spec).expect("model runs")
}

fn main() {
    divan::main();
}
