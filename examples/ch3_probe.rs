fn main() {
    use fascicle::chapters::ch3_ex_vivo::*;
    let path = std::path::Path::new("chapters/ch3_ex_vivo/inputs.toml");
    let inputs: inputs::Inputs = fascicle::inputs::load(path).unwrap();
    let scale: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let angle: Option<f64> = std::env::args().nth(2).map(|s| s.parse().unwrap());
    let mut g = solid::Guides::as_described(&inputs);
    if let Some(a) = angle { g = g.with_angle(inputs.model.thickness_mm, a); }
    let mut spec = run_spec_pub(&inputs, g, scale);
    spec.keep_polylines = true;
    let t = std::time::Instant::now();
    let r = model::run(&spec).unwrap();
    eprintln!("run {:.2}s tets {} iters {} overshoot {:e} q {}", t.elapsed().as_secs_f64(), r.tets, r.laplace_iterations, r.potential_overshoot, r.min_tet_quality);
    let mut ends = std::collections::BTreeMap::new();
    for t in &r.tracts { *ends.entry(t.end_labels).or_insert(0) += 1; }
    eprintln!("ends {:?}", ends);
    let mut n = 0;
    for t in &r.tracts { if t.end_labels == [4,2] && n < 12 { n += 1; eprintln!("seed {:?} len {:.1} first {:?} last {:?}", t.seed, t.length_mm, t.polyline.first(), t.polyline.last()); } }
    let a = r.architecture(5.0);
    eprintln!("{:#?}", a);
}
