//! The own-muscle commands are chapter 4's own methods: the MG model's fibre-field mesh and tract
//! seeds, exported as chapter 4 exports them (`exports/ch4/mg_muscle.msh`,
//! `exports/ch4/tract_seeds.csv`), fed through `fascicle fibres` (Stokes, as the chapter) and
//! `fascicle tracts` give the chapter's relaxed tracts again: the same complete tracts from the
//! same seeds, with length and the three pennation angles equal to 1e-9 relative.

use fascicle::mg_model::export::seeds_csv;
use fascicle::mg_model::inputs::ModelInputs;
use fascicle::mg_model::relaxed::{self, EXPORT_INSERTION, EXPORT_ORIGIN};
use fascicle::tract::TractSettings;
use std::process::Command;

fn fascicle(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn chapter_4_s_relaxed_tracts_come_back_through_the_commands() {
    let path = fascicle::chapter::default_chapters_dir().join("mg_model/inputs.toml");
    let inputs: ModelInputs = fascicle::inputs::load(&path).unwrap();
    let spec = inputs.described();
    // The commands' fixed settings are the model's (else the comparison would not be like for like).
    assert_eq!(spec.formulation, fascicle::flow::Formulation::Stokes);
    assert_eq!(
        (spec.origin_potential, spec.insertion_potential),
        (1.0, 0.0)
    );
    assert_eq!(
        spec.stokes_friction,
        fascicle::own_muscle::fibres::STOKES_FRICTION
    );
    let d = TractSettings::default();
    assert_eq!(
        (spec.initial_step_mm, spec.min_step_mm, spec.tolerance_mm),
        (d.initial_step_mm, d.min_step_mm, d.tolerance_mm)
    );
    let chapter = relaxed::run(&spec).unwrap();

    let dir = std::env::temp_dir().join(format!("fascicle-round-trip-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (_, tets, _) = relaxed::muscle_mesh(&spec).unwrap();
    let mesh = dir.join("mg_muscle.msh");
    let seeds = dir.join("tract_seeds.csv");
    std::fs::write(
        &mesh,
        fascicle::formats::msh::write(&relaxed::muscle_volume(&tets)),
    )
    .unwrap();
    std::fs::write(
        &seeds,
        seeds_csv(&relaxed::origin_seeds(&tets, spec.seed_spacing_mm)),
    )
    .unwrap();
    let m = mesh.to_str().unwrap();
    let f = dir.join("fibres");
    fascicle(&[
        "fibres",
        m,
        "--origin",
        EXPORT_ORIGIN,
        "--insertion",
        EXPORT_INSERTION,
        "--formulation",
        "stokes",
        "--out",
        f.to_str().unwrap(),
        "--quiet",
    ]);
    let t = dir.join("tracts");
    let (step, length) = (spec.max_step_mm.to_string(), spec.max_length_mm.to_string());
    fascicle(&[
        "tracts",
        m,
        f.join("fibres.vtu").to_str().unwrap(),
        "--origin",
        EXPORT_ORIGIN,
        "--insertion",
        EXPORT_INSERTION,
        "--seeds",
        seeds.to_str().unwrap(),
        "--max-step-mm",
        &step,
        "--max-length-mm",
        &length,
        "--out",
        t.to_str().unwrap(),
        "--quiet",
    ]);
    let csv = std::fs::read_to_string(t.join("tracts.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c_complete, c_len) = (col("complete"), col("length_mm"));
    let (c_o, c_i, c_c) = (
        col("pennation_origin_deg"),
        col("pennation_insertion_deg"),
        col("pennation_chord_deg"),
    );
    let commands: Vec<Vec<String>> = rows
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .filter(|r| r[c_complete] == "true")
        .collect();
    assert_eq!(commands.len(), chapter.complete.len(), "complete tracts");
    assert!(commands.len() > 100);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    for (r, c) in commands.iter().zip(&chapter.complete) {
        let v = |k: usize| r[k].parse::<f64>().unwrap();
        assert!(
            close(v(c_len), c.length_mm),
            "length {} against {}",
            v(c_len),
            c.length_mm
        );
        assert!(close(v(c_o), c.pa_superficial_deg.unwrap()));
        assert!(close(v(c_i), c.pa_deep_deg.unwrap()));
        assert!(close(v(c_c), c.pa_chord_deg.unwrap()));
        let seed: Vec<f64> = (1..4).map(v).collect();
        assert_eq!(seed, c.seed.to_vec());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
