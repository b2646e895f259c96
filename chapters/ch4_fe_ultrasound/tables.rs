//! Chapter 4's tables in the dissertation's rows and columns: Table 4.1 (in vivo, against the
//! model), Table 4.2 A (dimensions) and B (the FE materials, inputs used as printed), the meshes,
//! the tracts and formulations, Table 4.3 (simulated ultrasound), the FE run and the stiffness
//! sweep. A cell is graded where the dissertation prints a number, shows the reproduced value
//! where it prints none, and says "N/A" where the text does and nothing is computed.

use super::validation::{self, QUANTITIES};
use super::{Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::flow::Formulation;
use crate::report::table::Cells;
use crate::report::{Cell, Published, Registry, Table};

fn finish(mut t: Table) -> Table {
    t.command = COMMAND.into();
    t.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    t
}

/// Table 4.1 in its printed rows (FL, PA) and columns (relaxed, contracted, change), against the
/// model at the centroid, at [15, 5] and at the best scanned location, each with its z-score.
fn table4_1(r: &Results) -> Table {
    let locs = validation::locations(r);
    let mut columns = vec![
        "quantity".to_string(),
        "Table 4.1 (in vivo, mean ± SD)".to_string(),
    ];
    for (name, s) in &locs {
        columns.push(format!(
            "model at {name} [{}, {}]",
            s.offset_mm[0], s.offset_mm[1]
        ));
        columns.push("z-score".into());
    }
    let cols: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut t = Table::new(
        "ch4.table4_1",
        "Table 4.1: in vivo ultrasound (Clark & Franz 2018) against the model (§4.3.6, §4.4.4, Figure 4.10)",
        "Model: linearized means over all fascicles in the FOV (the text's 60.75 mm at [15, 5] is this mean); changes by window tracking at 50 % activation, and the contracted means the relaxed ones plus those changes. Each model value has its z-score (model − mean) / SD against Table 4.1. The best location is the scan's (beyond the text: most of the four scored quantities, relaxed FL and PA and their changes, within 1 SD, then the smallest √Σz²); the contracted rows are shown, not scored. Contracted values and changes need the FE contraction; where it did not reach 50 % activation they are absent.",
        &cols,
    );
    let rows = [
        ("FL relaxed (mm)", "fl.relaxed_mm"),
        ("FL contracted (mm)", "fl.contracted_mm"),
        ("FL change (mm)", "fl.change_mm"),
        ("PA relaxed (°)", "pa.relaxed_deg"),
        ("PA contracted (°)", "pa.contracted_deg"),
        ("PA change (°)", "pa.change_deg"),
    ];
    for ((label, id), (key, unit)) in rows.into_iter().zip(QUANTITIES) {
        let absent = if id.contains("relaxed") {
            "no fascicle in the FOV"
        } else {
            "needs the contraction"
        };
        let mut cells = vec![Cell::graded(format!("ch4.table4_1.{id}"))];
        for (name, _) in &locs {
            let q = format!("ch4.validation.{name}.{key}");
            cells.push(Cell::value_or(format!("{q}_{unit}"), 2, absent));
            cells.push(Cell::value_or(format!("{q}_z"), 2, "—"));
        }
        t.row(label, cells);
    }
    for (label, key, decimals) in [
        ("scored quantities within 1 SD (of 4)", "within_sd", 0),
        ("distance √Σz² (scored quantities)", "distance", 2),
    ] {
        let mut cells = vec![Cell::text("")];
        for (name, _) in &locs {
            cells.push(Cell::value(
                format!("ch4.validation.{name}.{key}"),
                decimals,
            ));
            cells.push(Cell::text(""));
        }
        t.row(label, cells);
    }
    finish(t)
}

/// Table 4.2 B as printed: the muscle's parameters beside the aponeuroses' (a neo-Hookean matrix,
/// then fibres with an exponential power law), each an input used as printed; below, what the
/// run derives from them.
fn table4_2b() -> Table {
    let mut t = Table::new(
        "ch4.table4_2b",
        "Table 4.2 B: material properties",
        "The FE materials of §4.3.3 as the run takes them (inputs, used as printed). The aponeuroses' Young's modulus is printed as \"K\" (read as E). The last row is beyond the table: the labelled calibration's muscle shear moduli, where the contracted states come from it (table ch4.fe), and the uncoupled neo-Hookean matrix's c₁ that E and ν give.",
        &["muscle", "value", "aponeuroses", "value"],
    );
    let m = |k: &str| Cell::graded(format!("ch4.table4_2b.muscle.{k}"));
    let a = |k: &str| Cell::graded(format!("ch4.table4_2b.apo.{k}"));
    let blank = || Cell::text("");
    for (label, muscle, apo_label, apo) in [
        (
            "Bulk modulus, K (MPa)",
            m("bulk_modulus_k_mpa"),
            "i) Neo-Hookean",
            blank(),
        ),
        (
            "Along-fibre shear modulus, G₁ (MPa)",
            m("g1_mpa"),
            "Young's modulus, E (MPa)",
            a("neohookean.youngs_modulus_mpa"),
        ),
        (
            "Across-fibre shear modulus, G₂ (MPa)",
            m("g2_mpa"),
            "Poisson's ratio, ν",
            a("neohookean.poisson_ratio"),
        ),
        ("Exponential stress coefficient, P₁", m("p1"), "", blank()),
        (
            "Fibre uncrimping factor, P₂",
            m("p2"),
            "ii) Fibres with exponential power law",
            blank(),
        ),
        (
            "Optimal fibre length, λ_ofl",
            m("lambda_ofl"),
            "Coefficient of exponential, α",
            a("fibers.alpha"),
        ),
        (
            "Stretch for straightened fibres, λ*",
            m("lambda_star"),
            "Power of exponential, β",
            a("fibers.beta"),
        ),
        (
            "Peak isometric stress, σ_max (MPa)",
            m("sigma_max_mpa"),
            "Fibre modulus, ksi (MPa)",
            a("fibers.ksi_mpa"),
        ),
    ] {
        t.row(label, vec![muscle, Cell::text(apo_label), apo]);
    }
    t.row(
        "calibration [fe.calibration]: G₁ = G₂ (MPa)",
        vec![
            Cell::value_or("ch4.fe.calibrated.g_mpa", 3, "not used"),
            Cell::text("matrix as uncoupled Mooney-Rivlin, c₁ = E/(4(1+ν)) (MPa)"),
            Cell::value("ch4.input.fe.aponeurosis.mooney_rivlin_c1_mpa", 1),
        ],
    );
    finish(t)
}

/// Table 4.3 in its printed rows: the 3D rows, then the linearized ones; "N/A" where the text
/// prints it (a relaxed column of a change or of the both-states count).
fn table4_3(c: &Cells) -> Table {
    let mut t = Table::new(
        "ch4.table4_3",
        "Table 4.3: simulated ultrasound at the centroid [0,0] and the optimal location [15,5]",
        "Graded cells against Table 4.3 (as-described model); a mean printed with its SD is shown and graded with its SD. Contracted cells come from the FE contraction of table ch4.fe (the labelled calibration [fe.calibration] when Table 4.2 B's run stops early) and stay missing when no run reaches the evaluation state. Changes are window tracking (contracted mean − relaxed mean of the ≥ 75 % sets).",
        &["row", "[0,0] relaxed", "[0,0] contracted", "[15,5] relaxed", "[15,5] contracted"],
    );
    // (label, printed id after `<loc>.`, quantity after `ch4.us.<loc>.`, decimals, contracted
    // only); `{st}` is the state.
    for (label, key, q, dec, contracted_only) in [
        (
            "3D: # of fascicles ≥ 75 % present in FOV",
            "3d.{st}.n75",
            "{st}.n75",
            0,
            false,
        ),
        (
            "3D: # of fascicles ≥ 75 % present in FOV both relaxed and contracted",
            "3d.{st}.n75_both",
            "n75_both",
            0,
            true,
        ),
        (
            "3D: mean fraction of 3D FL in FOV",
            "3d.{st}.frac_fl_in_fov",
            "{st}.frac_fl_in_fov",
            2,
            false,
        ),
        (
            "3D: mean FL ± SD (mm)",
            "3d.{st}.fl_mean_mm",
            "{st}.fl3d_mean_mm",
            2,
            false,
        ),
        (
            "3D: mean PA ± SD (°)",
            "3d.{st}.pa_mean_deg",
            "{st}.pa3d_mean_deg",
            2,
            false,
        ),
        (
            "linearized: mean FL ± SD (mm)",
            "linearized.{st}.fl_mean_mm",
            "{st}.fllin_mean_mm",
            2,
            false,
        ),
        (
            "linearized: mean PA ± SD (°)",
            "linearized.{st}.pa_mean_deg",
            "{st}.palin_mean_deg",
            2,
            false,
        ),
        (
            "linearized: change in mean FL (mm)",
            "linearized.{st}.dfl_mm",
            "dfllin_mm",
            2,
            true,
        ),
        (
            "linearized: change in mean PA (°)",
            "linearized.{st}.dpa_deg",
            "dpalin_deg",
            2,
            true,
        ),
        (
            "mean FL of all fascicles in FOV (mm)",
            "linearized.{st}.fl_all_mean_mm",
            "{st}.fllin_all_mean_mm",
            2,
            false,
        ),
        (
            "mean PA of all fascicles in FOV (°)",
            "linearized.{st}.pa_all_mean_deg",
            "{st}.palin_all_mean_deg",
            2,
            false,
        ),
    ] {
        let mut cells = Vec::new();
        for loc in ["centroid", "optimal"] {
            for st in ["relaxed", "contracted"] {
                cells.push(if contracted_only && st == "relaxed" {
                    Cell::text("N/A")
                } else {
                    c.cell(
                        &format!("ch4.table4_3.{loc}.{}", key.replace("{st}", st)),
                        &format!("ch4.us.{loc}.{}", q.replace("{st}", st)),
                        dec,
                    )
                });
            }
        }
        t.row(label, cells);
    }
    finish(t)
}

/// Every table of the chapter, in the text's order.
pub(super) fn all(r: &Results, registry: &Registry, published: &Published) -> Vec<Table> {
    let c = &Cells::new(published, registry);
    let formulation = r.model.inputs.fibres.formulation;
    let calibrated = r.model.is_calibrated();
    let mut geo = Table::new(
        "ch4.table4_2a",
        "Table 4.2 A: model dimensions, published against reproduced",
        "Graded cells: the reconstructed solid against the printed value. Last column: the ~13 mm variant of §4.3.2 (item 9).",
        &["quantity", "reproduced (27.1 mm)", "13 mm variant"],
    );
    for (part, label) in [
        ("muscle", "muscle"),
        ("superficial", "superficial_apo"),
        ("deep", "deep_apo"),
    ] {
        for (row, key, csv) in [
            ("length (mm)", "length_mm", "length_mm"),
            ("max. width (mm)", "max_width_mm", "max_width_mm"),
            ("thickness (mm)", "thickness_mm", "thickness_mm"),
            ("volume (cm³)", "volume_cm3", "volume_cm3"),
        ] {
            geo.row(
                &format!("{part}: {row}"),
                vec![
                    Cell::graded(format!("ch4.table4_2a.{label}.{csv}")),
                    Cell::value(format!("ch4.thin.geometry.{part}_{key}"), 2),
                ],
            );
        }
    }
    geo.row(
        "deep aponeurosis inclination at the centroid (°)",
        vec![
            Cell::graded("ch4.s4_5.p10.deep_apo_angle_centroid_deg"),
            Cell::value("ch4.thin.geometry.deep_apo_angle_deg", 2),
        ],
    );
    geo.row(
        "superficial aponeurosis inclination at the centroid (°)",
        vec![
            Cell::graded("ch4.s4_5.p10.superficial_apo_angle_centroid_deg"),
            Cell::value("ch4.thin.geometry.superficial_apo_angle_deg", 2),
        ],
    );
    geo.command = COMMAND.into();
    geo.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];

    let mut mesh = Table::new("ch4.mesh", "The meshes", "Structured mapped hexahedra split into six tetrahedra; muscle and aponeuroses share the interface nodes.", &["mesh", "nodes", "tetrahedra"]);
    mesh.row(
        "main (graded against the text's)",
        vec![
            Cell::graded("ch4.s4_3_2.mesh.n_nodes"),
            Cell::graded("ch4.s4_3_2.mesh.n_elements"),
        ],
    )
    .row(
        "fine",
        vec![
            Cell::value("ch4.mesh.fine.nodes", 0),
            Cell::value("ch4.mesh.fine.tets", 0),
        ],
    );
    mesh.command = COMMAND.into();
    mesh.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];

    let mut tr = Table::new(
        "ch4.tracts",
        "Tracts and relaxed 3D architecture (§4.4.1-4.4.2)",
        "As described: φ held on the whole superficial (origin) and deep (insertion) interfaces. Zones (beyond the text): φ held on the proximal part of the superficial and the distal part of the deep interface only. Pennation: i at the insertion to the deep aponeurosis, ii at the origin to the superficial one, iii their mean.",
        &["quantity", "as described (graded)", "zones (beyond the text)", "as described, fine mesh", "as described, 13 mm", "zones, 13 mm"],
    );
    let cols = ["ch4.zones", "ch4.fine", "ch4.thin", "ch4.thin_zones"];
    let row = |t: &mut Table, label: &str, graded: Cell, key: &str, dec: usize| {
        let mut cells = vec![graded];
        // A variant without tracts ≤ 75 mm has no physiological subset to average.
        cells.extend(cols.iter().map(|c| {
            let q = format!("{c}.{key}");
            if key.starts_with("physiological.") {
                Cell::value_or(q, dec, "— (no tract ≤ 75 mm)")
            } else {
                Cell::value(q, dec)
            }
        }));
        t.row(label, cells);
    };
    row(
        &mut tr,
        "seeds",
        Cell::value("ch4.tracts.seeds", 0),
        "seeds",
        0,
    );
    row(
        &mut tr,
        "complete tracts",
        Cell::graded("ch4.s4_4_1.n_complete_tracts"),
        "count",
        0,
    );
    row(
        &mut tr,
        "tracts ≤ 75 mm",
        Cell::graded("ch4.s4_4_1.n_physiological"),
        "physiological_count",
        0,
    );
    row(
        &mut tr,
        "kept (%)",
        Cell::graded("ch4.s4_4_1.pct_physiological"),
        "physiological_pct",
        1,
    );
    row(
        &mut tr,
        "excluded (%)",
        Cell::graded("ch4.s4_4_1.pct_excluded"),
        "excluded_pct",
        1,
    );
    row(
        &mut tr,
        "FL, all (mm)",
        Cell::graded("ch4.s4_4_1.fl.relaxed_mm"),
        "all.fl_mean_mm",
        2,
    );
    row(
        &mut tr,
        "FL SD, all (mm)",
        Cell::value("ch4.tracts.all.fl_sd_mm", 2),
        "all.fl_sd_mm",
        2,
    );
    row(
        &mut tr,
        "PA iii, all (°)",
        Cell::graded("ch4.s4_4_1.pa.relaxed_deg"),
        "all.pa_mean_deg",
        2,
    );
    row(
        &mut tr,
        "PA i (deep), all (°)",
        Cell::value("ch4.tracts.all.pa_deep_mean_deg", 2),
        "all.pa_deep_mean_deg",
        2,
    );
    row(
        &mut tr,
        "PA ii (superficial), all (°)",
        Cell::value("ch4.tracts.all.pa_superficial_mean_deg", 2),
        "all.pa_superficial_mean_deg",
        2,
    );
    row(
        &mut tr,
        "FL, ≤ 75 mm (mm)",
        Cell::graded("ch4.s4_4_2.fl.relaxed_physiological_mm"),
        "physiological.fl_mean_mm",
        2,
    );
    row(
        &mut tr,
        "PA iii, ≤ 75 mm (°)",
        Cell::graded("ch4.s4_4_2.pa.relaxed_physiological_deg"),
        "physiological.pa_mean_deg",
        2,
    );
    tr.command = COMMAND.into();
    tr.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    let mut forms = Table::new(
        "ch4.formulations",
        "The fibre-field formulations side by side (§4.3.2)",
        "The as-described model (whole interfaces as origin and insertion, main mesh) with each formulation of src/flow; the chosen one is marked. The ≤ 75 mm subset is the one §4.4.1's 57.0 ± 13.5 mm and 15.9 ± 5.3° describe; graded cells compare each formulation with the printed value by the headline rule, and only the chosen formulation's grades count in the chapter's grades.",
        &[
            "formulation",
            "complete tracts",
            "tracts > 75 mm (%)",
            "FL, all (mm)",
            "FL SD, all (mm)",
            "FL, ≤ 75 mm (mm)",
            "FL SD, ≤ 75 mm (mm)",
            "PA iii, ≤ 75 mm (°)",
            "PA SD, ≤ 75 mm (°)",
            "chord PA, ≤ 75 mm (°)",
        ],
    );
    for f in Formulation::ALL {
        let p = format!("ch4.formulation.{}", f.key());
        let label = if f == formulation {
            format!("{} (chosen)", f.key())
        } else {
            f.key().to_string()
        };
        let none = "— (no tract ≤ 75 mm)";
        forms.row(
            &label,
            vec![
                Cell::against(format!("{p}.count"), "ch4.s4_4_1.n_complete_tracts"),
                Cell::against(format!("{p}.long_pct"), "ch4.s4_4_1.pct_excluded"),
                Cell::value(format!("{p}.all.fl_mean_mm"), 2),
                Cell::value(format!("{p}.all.fl_sd_mm"), 2),
                Cell::against(
                    format!("{p}.physiological.fl_mean_mm"),
                    "ch4.s4_4_1.fl.relaxed_mm",
                ),
                Cell::value_or(format!("{p}.physiological.fl_sd_mm"), 2, none),
                Cell::against(
                    format!("{p}.physiological.pa_mean_deg"),
                    "ch4.s4_4_1.pa.relaxed_deg",
                ),
                Cell::value_or(format!("{p}.physiological.pa_sd_deg"), 2, none),
                Cell::value_or(format!("{p}.physiological.pa_chord_mean_deg"), 2, none),
            ],
        );
    }
    forms.command = COMMAND.into();
    forms.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    let t43 = table4_3(c);

    let mut fe = Table::new("ch4.fe", "FE contraction (§4.3.3)", "HEX8 three-field elements on the main mesh, Table 4.2 B materials, activation and MTJ displacement ramped together over t ∈ [0, 1]; every accepted step passes the residual criterion. The calibrated rows (when present) are the labelled calibration [fe.calibration] that the contracted states come from.", &["quantity", "value"]);
    fe.row("nodes", vec![Cell::value("ch4.fe.nodes", 0)])
        .row("elements", vec![Cell::value("ch4.fe.elements", 0)])
        .row(
            "last converged time (1 = complete)",
            vec![Cell::value("ch4.fe.reached_time", 4)],
        )
        .row("converged steps", vec![Cell::value("ch4.fe.steps", 0)]);
    if calibrated {
        fe.row(
            "calibrated run [fe.calibration]: muscle G1 = G2 (MPa)",
            vec![Cell::value("ch4.fe.calibrated.g_mpa", 3)],
        )
        .row(
            "calibrated run: last converged time",
            vec![Cell::value("ch4.fe.calibrated.reached_time", 4)],
        )
        .row(
            "calibrated run: converged steps",
            vec![Cell::value("ch4.fe.calibrated.steps", 0)],
        )
        .row(
            "calibrated run: cut-backs",
            vec![Cell::value("ch4.fe.calibrated.cutbacks", 0)],
        );
    }
    fe.row(
        "contracted FL at 50 % (mm)",
        vec![Cell::graded("ch4.s4_4_1.fl.contracted_mm")],
    )
    .row(
        "contracted PA at 50 % (°)",
        vec![Cell::graded("ch4.s4_4_1.pa.contracted_deg")],
    );
    fe.command = COMMAND.into();
    fe.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    vec![
        table4_1(r),
        geo,
        table4_2b(),
        mesh,
        tr,
        forms,
        t43,
        fe,
        super::stiffness::table(&r.stiffness),
    ]
}
