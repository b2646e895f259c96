//! Chapter 3's tables in the dissertation's rows and columns: Table 1 (the cadaver measurements
//! the model is built from, inputs used as printed), Figure 3.3 as a table, the §3.4.1
//! distribution and, beyond the text, the formulations, regions, mesh convergence and guide-angle
//! sweep.

use super::{Results, COMMAND, INPUTS};
use crate::flow::Formulation;
use crate::report::{Cell, Table};

/// Table 1 as printed: the ex vivo measurements of Ward et al. (2009), each against the value the
/// model was built with.
fn table1() -> Table {
    let mut t = Table::new(
        "ch3.table1",
        "Table 1: physical measurements of the ex vivo medial gastrocnemius",
        "The measurements the simple model is built from (inputs, used as printed: the outline is scaled to L_M and the tendon lengths, the volume and PCSA of table ch3.fig3_3 come from the mass). L_M = muscle length, L_TIP = length of the internal proximal tendon, L_TID = length of the internal distal tendon.",
        &["architectural property", "measurement"],
    );
    for (label, id) in [
        ("Mass, no tendon (g)", "mass_notendon_g"),
        ("L_M (mm)", "lm_mm"),
        ("L_TIP (mm)", "ltip_mm"),
        ("L_TID (mm)", "ltid_mm"),
    ] {
        t.row(label, vec![Cell::graded(format!("ch3.table1.{id}"))]);
    }
    t.command = COMMAND.into();
    t.inputs = vec![INPUTS.into()];
    t
}

/// Every table of the chapter, in the text's order.
pub(super) fn all(r: &Results) -> Vec<Table> {
    let table1 = table1();
    let mut fig33 = Table::new(
        "ch3.fig3_3",
        "Figure 3.3 as a table: cadaver against models",
        "Each graded cell: reproduced against the published model value. The cadaver column holds the printed specimen values; the reproduced cadaver values come from Equations 2 and 3.",
        &["quantity", "cadaver (printed)", "cadaver (Eq. 2-3)", "model (reproduced)", "guides at the printed 11.96° (second reading)"],
    );
    fig33
        .row(
            "Volume (cm³)",
            vec![
                Cell::text("166.41"),
                Cell::graded("ch3.s3_4_2.volume.cadaver_cm3"),
                Cell::graded("ch3.s3_4_2.volume.model_cm3"),
                Cell::value("ch3.model.volume_cm3", 2),
            ],
        )
        .row(
            "Fibre length (mm)",
            vec![
                Cell::text("51.86 ± 5.38"),
                Cell::text("(input)"),
                Cell::graded("ch3.s3_4_2.fiber_length.model_mm"),
                Cell::value("ch3.published_angle.fiber_length_mean_mm", 2),
            ],
        )
        .row(
            "Pennation (°), guides' angle",
            vec![
                Cell::text("18.33 ± 2.36"),
                Cell::text("(input)"),
                Cell::graded("ch3.s3_4_2.pennation.model_deg"),
                Cell::value("ch3.published_angle.guide_angle_deg", 2),
            ],
        )
        .row(
            "Pennation (°), from the fibres",
            vec![
                Cell::text(""),
                Cell::text(""),
                Cell::value("ch3.model.pennation_fibres_deg", 2),
                Cell::value("ch3.published_angle.pennation_fibres_deg", 2),
            ],
        )
        .row(
            "PCSA (cm²)",
            vec![
                Cell::text("30.52"),
                Cell::graded("ch3.s3_4_2.pcsa.cadaver_cm2"),
                Cell::graded("ch3.s3_4_2.pcsa.model_cm2"),
                Cell::value("ch3.published_angle.pcsa_cm2", 2),
            ],
        )
        .row(
            "Lf/Lm",
            vec![
                Cell::text("0.19"),
                Cell::value("ch3.cadaver.lf_lm", 3),
                Cell::graded("ch3.s3_5.lf_lm_ratio"),
                Cell::text(""),
            ],
        );
    fig33.command = COMMAND.into();
    fig33.inputs = vec![INPUTS.into()];

    let mut dist = Table::new(
        "ch3.distribution",
        "§3.4.1: the fibre-length distribution",
        "All complete tracts of the model.",
        &["quantity", "model"],
    );
    dist.row(
        "shortest fibre (mm)",
        vec![Cell::graded("ch3.s3_4_1.fiber_length_range_min_mm")],
    )
    .row(
        "longest fibre (mm)",
        vec![Cell::graded("ch3.s3_4_1.fiber_length_range_max_mm")],
    )
    .row(
        "mode (mm)",
        vec![Cell::graded("ch3.s3_4_1.fiber_length_mode_mm")],
    )
    .row(
        "mean ± SD, all tracts (mm)",
        vec![Cell::value("ch3.model.fiber_length_all_mean_mm", 2)],
    )
    .row(
        "SD, all tracts (mm)",
        vec![Cell::value("ch3.model.fiber_length_all_sd_mm", 2)],
    )
    .row(
        "complete tracts",
        vec![Cell::value("ch3.model.complete_tracts", 0)],
    )
    .row(
        "parts after the cuts",
        vec![Cell::graded("ch3.s3_3_2.n_model_parts")],
    );
    dist.command = COMMAND.into();
    dist.inputs = vec![INPUTS.into()];

    let mut regions = Table::new(
        "ch3.regions",
        "The three sampling regions (Figure 3.2B)",
        "Regional means of the complete tracts seeded in each box.",
        &["region", "tracts", "mean fibre length (mm)"],
    );
    for name in ["proximal", "central", "distal"] {
        regions.row(
            name,
            vec![
                Cell::value(format!("ch3.model.tracts_region_{name}"), 0),
                Cell::value(format!("ch3.model.fiber_length_region_{name}_mm"), 2),
            ],
        );
    }
    regions.command = COMMAND.into();
    regions.inputs = vec![INPUTS.into()];

    let mut conv = Table::new("ch3.convergence", "Mesh convergence", "The headline numbers at three mesh sizes (each factor multiplies the cell counts of [mesh]).", &["level", "factor", "tetrahedra", "fibre length (mm)", "fibre pennation (°)", "meshed volume (cm³)"]);
    for k in 0..r.convergence.len() {
        let p = format!("ch3.convergence.level{k}");
        conv.row(
            &format!("{k}"),
            vec![
                Cell::value(format!("{p}.scale"), 2),
                Cell::value(format!("{p}.tets"), 0),
                Cell::value(format!("{p}.fiber_length_mean_mm"), 3),
                Cell::value(format!("{p}.pennation_fibres_deg"), 3),
                Cell::value(format!("{p}.volume_mesh_cm3"), 3),
            ],
        );
    }
    conv.command = COMMAND.into();
    conv.inputs = vec![INPUTS.into()];

    let mut sweep = Table::new(
        "ch3.sweep",
        "The trade-off of §3.5: guide angle against fibre length and pennation",
        "Beyond the text: the guides turned about their mid-thickness lines.",
        &[
            "guide angle (°)",
            "fibre length (mm)",
            "fibre pennation (°)",
        ],
    );
    for (angle, _) in &r.sweep {
        let p = format!("ch3.sweep.angle_{:02}", angle.round() as i64);
        sweep.row(
            &format!("{angle}"),
            vec![
                Cell::value(format!("{p}.fiber_length_mean_mm"), 2),
                Cell::value(format!("{p}.pennation_fibres_deg"), 2),
            ],
        );
    }
    sweep.command = COMMAND.into();
    sweep.inputs = vec![INPUTS.into()];
    let mut forms = Table::new(
        "ch3.formulations",
        "The fibre-field formulations side by side",
        "The as-described model (guides as read, main mesh) with each formulation of src/flow; the chosen one is marked. Fibre length and the chords' pennation are regional means (the text's definitions); graded cells compare each with the printed model value by the same rule as the headline table, but only the chosen formulation's grade counts in the chapter's grades.",
        &[
            "formulation",
            "complete tracts",
            "fibre length (mm)",
            "all tracts: mean (mm)",
            "all tracts: SD (mm)",
            "fibre pennation (°)",
            "tracts > 75 mm (%)",
            "PCSA (cm²)",
        ],
    );
    for f in Formulation::ALL {
        let p = format!("ch3.formulation.{}", f.key());
        let label = if f == r.inputs.fibres.formulation {
            format!("{} (chosen)", f.key())
        } else {
            f.key().to_string()
        };
        forms.row(
            &label,
            vec![
                Cell::value(format!("{p}.complete_tracts"), 0),
                Cell::against(
                    format!("{p}.fiber_length_mean_mm"),
                    "ch3.s3_4_2.fiber_length.model_mm",
                ),
                Cell::value(format!("{p}.fiber_length_all_mean_mm"), 2),
                Cell::value(format!("{p}.fiber_length_all_sd_mm"), 2),
                Cell::value(format!("{p}.pennation_fibres_deg"), 2),
                Cell::value(format!("{p}.long_fibre_pct"), 1),
                Cell::against(format!("{p}.pcsa_cm2"), "ch3.s3_4_2.pcsa.model_cm2"),
            ],
        );
    }
    forms.command = COMMAND.into();
    forms.inputs = vec![INPUTS.into()];
    vec![table1, fig33, forms, dist, regions, conv, sweep]
}
