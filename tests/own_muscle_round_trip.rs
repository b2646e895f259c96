//! The own-muscle commands are chapter 4's own methods: the MG model's fibre-field mesh and tract
//! seeds, exported as chapter 4 exports them (`exports/ch4/mg_muscle.msh`,
//! `exports/ch4/tract_seeds.csv`), fed through `fascicle fibres` (Stokes, as the chapter) and
//! `fascicle tracts` give the chapter's relaxed tracts again: the same complete tracts from the
//! same seeds, with length and the three pennation angles equal to 1e-9 relative. The state the
//! probe sees, exported the same way (the tracts as VTK, the interface samples and each tract's
//! 3D pennation as CSV, `probe.toml`), fed through `fascicle probe` gives chapter 4's Table 4.3
//! rows again at both of its probe placements, 3D and linearized, to 1e-9 relative.

mod common;

use fascicle::mg_model::export::{model_exports, seeds_csv};
use fascicle::mg_model::inputs::ModelInputs;
use fascicle::mg_model::relaxed::{self, EXPORT_INSERTION, EXPORT_ORIGIN};
use fascicle::mg_model::MgModel;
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

/// Every number in `a` equals the one at the same place in `b` to 1e-9 relative (nulls, counts
/// and strings exactly).
fn same_numbers(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, v) in x {
                same_numbers(v, &y[k], &format!("{at}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                same_numbers(u, v, &format!("{at}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (u, v) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (u - v).abs() <= 1e-9 * v.abs().max(1.0),
                "{at}: {u} against {v}"
            );
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn chapter_4_s_table_4_3_comes_back_through_fascicle_probe() {
    let ctx = common::context();
    let model = MgModel::build(&ctx).expect("the shared model builds");
    let inputs: toml::Value = toml::from_str(
        &std::fs::read_to_string(ctx.chapters_dir.join("ch4_fe_ultrasound/inputs.toml")).unwrap(),
    )
    .unwrap();
    let offset = |key: &str| -> [f64; 2] {
        let v = inputs["ultrasound"][key].as_array().unwrap();
        [v[0].as_float().unwrap(), v[1].as_float().unwrap()]
    };
    let probes = [
        model.probe_at(offset("centroid")),
        model.probe_at(offset("optimal")),
    ];
    let chapter = model
        .image(&probes, &model.imaging_options())
        .expect("the chapter's images");

    let dir = std::env::temp_dir().join(format!("fascicle-probe-trip-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in model_exports(&model, &chapter).unwrap() {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let out = dir.join("probe");
    let mut args = vec![
        "probe".to_string(),
        "--tracts".into(),
        p("tracts_relaxed.vtk"),
        "--superficial".into(),
        p("superficial_interface.csv"),
        "--deep".into(),
        p("deep_interface.csv"),
        "--pennation".into(),
        p("tracts_pennation.csv"),
        "--probe".into(),
        p("probe.toml"),
        "--out".into(),
        out.to_str().unwrap().into(),
        "--quiet".into(),
    ];
    if model.contracted.is_some() {
        for (flag, name) in [
            ("--tracts-contracted", "tracts_contracted.vtk"),
            (
                "--superficial-contracted",
                "superficial_interface_contracted.csv",
            ),
            ("--deep-contracted", "deep_interface_contracted.csv"),
        ] {
            args.push(flag.into());
            args.push(p(name));
        }
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    fascicle(&refs);
    let read_table = |out: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("table.json")).unwrap()).unwrap()
    };
    let table = read_table(&out);
    // The contracted state as the FE solution instead: the relaxed tracts and interfaces carried
    // by the exported displacement give the same table (the chapter carries them the same way).
    if model.contracted.is_some() {
        let solved = if model.is_calibrated() {
            "mg_model_contracted_calibrated.vtu"
        } else {
            "mg_model_contracted.vtu"
        };
        let carried = dir.join("probe_displacement");
        let by_fe = vec![
            "probe".to_string(),
            "--tracts".into(),
            p("tracts_relaxed.vtk"),
            "--displacement".into(),
            p(solved),
            "--superficial".into(),
            p("superficial_interface.csv"),
            "--deep".into(),
            p("deep_interface.csv"),
            "--pennation".into(),
            p("tracts_pennation.csv"),
            "--probe".into(),
            p("probe.toml"),
            "--out".into(),
            carried.to_str().unwrap().into(),
            "--quiet".into(),
        ];
        let refs: Vec<&str> = by_fe.iter().map(String::as_str).collect();
        fascicle(&refs);
        let by_displacement = read_table(&carried);
        assert!(by_displacement["unlocated_points"]["tracts"].is_u64());
        same_numbers(
            &by_displacement["placements"],
            &table["placements"],
            "carried by the displacement",
        );
    }
    let placements = table["placements"].as_array().unwrap();
    assert_eq!(placements.len(), chapter.len());
    for (got, want) in placements.iter().zip(&chapter) {
        let at = format!("placement {:?}", want.probe.offset_mm);
        for (key, value) in [
            ("three_d", serde_json::to_value(want.table.three_d).unwrap()),
            (
                "linearized",
                serde_json::to_value(want.table.linearized).unwrap(),
            ),
        ] {
            let (relaxed, contracted) = (&got[key]["relaxed"], &value["relaxed"]);
            same_numbers(relaxed, contracted, &format!("{at} {key} relaxed"));
            if model.contracted.is_some() {
                same_numbers(&got[key], &value, &format!("{at} {key}"));
            }
        }
        // The per-fascicle CSV is the chapter's export, line for line.
        let [x, z] = want.probe.offset_mm;
        let name = format!("fascicles_{x}_{z}.csv");
        assert_eq!(
            std::fs::read_to_string(out.join(&name)).unwrap(),
            std::fs::read_to_string(dir.join(&name)).unwrap(),
            "{name}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
