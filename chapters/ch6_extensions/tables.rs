//! Chapter 6's tables: one per study, every number a `Cell::value` of a named quantity (a dash
//! where an image had no compared fascicle), the literature values as text beside them
//! (comparisons, not grades), and the contracted columns "not computed" until the FE reaches the
//! evaluation state.

use super::{angle_key, studies, Results, COMMAND, INPUTS, MODEL_INPUTS, NOT_COMPUTED};
use crate::report::{Cell, Registry, Table};

fn val(q: &Registry, name: &str, decimals: usize) -> Cell {
    if q.get(name).is_some() {
        Cell::value(name, decimals)
    } else {
        Cell::text("—")
    }
}

fn finish(mut t: Table) -> Table {
    t.command = COMMAND.into();
    t.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    t
}

/// The rows shared by the alignment and size tables: (label, key, decimals).
const ROWS: [(&str, &str, usize); 10] = [
    ("fascicles ≥ 75 % in the FOV", "n75", 0),
    ("compared fascicles", "n_compared", 0),
    (
        "mean % of each fascicle in the FOV",
        "fraction_in_fov_pct",
        1,
    ),
    ("mean FL, 3D (mm)", "fl3d_mean_mm", 2),
    ("mean FL, linearized (mm)", "fllin_mean_mm", 2),
    ("mean |FL error| (mm)", "fl_abs_error_mm", 2),
    ("mean |FL error| (%)", "fl_abs_error_pct", 2),
    ("mean PA, 3D (°)", "pa3d_mean_deg", 2),
    ("mean PA, linearized (°)", "palin_mean_deg", 2),
    ("mean PA error (°)", "pa_error_deg", 2),
];

pub fn all(r: &Results, q: &Registry) -> Vec<Table> {
    let mut out = vec![inclinations(r, q), alignment(r, q)];
    for s in [&r.rotation, &r.tilt, &r.rotation_tilted] {
        out.push(sweep(s, q));
    }
    out.push(slopes(r, q));
    out.push(size(r, q));
    out.push(curvature(r, q));
    out.push(bmode(r, q));
    out
}

fn bmode(r: &Results, q: &Registry) -> Table {
    let mut t = Table::new(
        "ch6.bmode",
        "B-mode-like frames (beyond the text)",
        &format!(
            "the B-mode-like renderer (src/ultrasound/bmode.rs), seed {}, {} mm pixels: figures ch6_bmode_* (PNG frame beside the SVG line drawing).",
            r.inputs.bmode.seed, r.inputs.bmode.pixel_mm
        ),
        &["frame", "width (px)", "height (px)", "mean grey level"],
    );
    let mut names: Vec<String> = r
        .inputs
        .bmode
        .cases
        .iter()
        .map(|c| c.name.clone())
        .collect();
    if let Some(c) = r.size.iter().find(|c| c.probe == "coupled") {
        names.push(format!("coupled_{}", c.site));
    }
    for n in names {
        let p = format!("ch6.bmode.{n}");
        t.row(
            &n,
            vec![
                val(q, &format!("{p}.width_px"), 0),
                val(q, &format!("{p}.height_px"), 0),
                val(q, &format!("{p}.mean_grey"), 2),
            ],
        );
    }
    finish(t)
}

fn inclinations(r: &Results, q: &Registry) -> Table {
    let lit = &r.inputs.literature;
    let mut t = Table::new(
        "ch6.inclinations",
        "Aponeurosis inclination under the probe (§4.5)",
        "Signed: atan of the least-squares slope dy/dz of the interface vertices under the footprint (negative: the surface falls towards proximal). Solid: chapter 4's unsigned measure on the reconstructed solid at the centroid. §4.5: the dissertation's model, a comparison, not a grade (graded in chapter 4).",
        &["aponeurosis", "signed, each site (°)", "solid, centroid (°)", "§4.5, centroid (°)"],
    );
    for (side, printed) in [
        ("deep", lit.deep_inclination_deg),
        ("superficial", lit.superficial_inclination_deg),
    ] {
        let sites: Vec<String> = r
            .alignment
            .iter()
            .map(|s| {
                q.value(&format!("ch6.alignment.{}.{side}_inclination_deg", s.name))
                    .map(|v| format!("{}: {}", s.name, crate::report::table::fixed(v, 2)))
                    .unwrap_or_default()
            })
            .collect();
        t.row(
            side,
            vec![
                Cell::text(sites.join("; ")),
                val(q, &format!("ch6.alignment.solid.{side}_inclination_deg"), 2),
                Cell::text(format!("{printed}")),
            ],
        );
    }
    finish(t)
}

fn alignment(r: &Results, q: &Registry) -> Table {
    let mut columns = vec!["quantity".to_string()];
    for s in &r.alignment {
        for (_, label) in studies::ALIGNMENTS {
            columns.push(format!("{}: {label}", s.name));
        }
    }
    let cols: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
    let mut t = Table::new(
        "ch6.alignment",
        "Corrective probe alignment (§4.5, §6.2.2): relaxed image",
        "The probe pitched so that its long axis follows the superficial aponeurosis, or the mean of both, under the footprint, against the unaligned probe of §4.3.5. Errors: linearized against 3D for the ≥ 75 % fascicles.",
        &cols,
    );
    let cells = |key: &str, d: usize| -> Vec<Cell> {
        r.alignment
            .iter()
            .flat_map(|s| {
                studies::ALIGNMENTS
                    .iter()
                    .map(move |(v, _)| (s.name.clone(), *v))
            })
            .map(|(site, v)| val(q, &format!("ch6.alignment.{site}.{v}.{key}"), d))
            .collect()
    };
    t.row("probe pitch (°)", cells("pitch_deg", 2));
    for (label, key, d) in ROWS {
        t.row(label, cells(&format!("relaxed.{key}"), d));
    }
    let contracted = r.model.contracted.is_some();
    for (label, key, d) in [
        ("contracted: mean |FL error| (mm)", "fl_abs_error_mm", 2),
        ("contracted: mean PA error (°)", "pa_error_deg", 2),
    ] {
        if contracted {
            t.row(label, cells(&format!("contracted.{key}"), d));
        } else {
            let n = t.columns.len() - 1;
            t.row(label, vec![Cell::text(NOT_COMPUTED); n]);
        }
    }
    finish(t)
}

fn sweep(s: &studies::Sweep, q: &Registry) -> Table {
    let (what, axis) = match s.axis {
        studies::Axis::Rotation => ("rotation about the probe normal (yaw)", "rotation"),
        studies::Axis::Tilt => ("tilt about the probe's long axis (roll)", "tilt"),
    };
    let title = if s.base_roll_deg != 0.0 {
        format!(
            "Probe {what} under a fixed {}° tilt, 9 sites (§6.2.2)",
            s.base_roll_deg
        )
    } else {
        format!("Probe {what}, 9 sites (§6.2.2)")
    };
    let mut t = Table::new(
        &format!("ch6.{}", s.key),
        &title,
        "Relaxed image; each value is the mean over the 9 sites of the per-image value (errors: linearized − 3D over the ≥ 75 % fascicles). Per-site values: the figures' CSV.",
        &[
            &format!("{axis} angle (°)"),
            "≥ 75 % fascicles",
            "FL error (mm)",
            "|FL error| (mm)",
            "PA error (°)",
            "|PA error| (°)",
        ],
    );
    for a in &s.angles_deg {
        let p = format!("ch6.{}.at_{}deg", s.key, angle_key(*a));
        t.row(
            &format!("{a}"),
            vec![
                val(q, &format!("{p}.n75_mean"), 1),
                val(q, &format!("{p}.fl_error_mean_mm"), 2),
                val(q, &format!("{p}.fl_abs_error_mean_mm"), 2),
                val(q, &format!("{p}.pa_error_mean_deg"), 2),
                val(q, &format!("{p}.pa_abs_error_mean_deg"), 2),
            ],
        );
    }
    finish(t)
}

fn slopes(r: &Results, q: &Registry) -> Table {
    let lit = &r.inputs.literature;
    let mut t = Table::new(
        "ch6.slopes",
        "Error slopes against the misalignment angle, compared with Bolsterlee et al. (2016a)",
        "Least-squares slope of the per-image mean |error| against |angle|, pooled over the 9 sites and all angles. The literature column is a comparison with a different subject and method (DTI, dual-probe virtual ultrasound), not a grade.",
        &[
            "sweep",
            "|FL error| slope (mm/°)",
            "R²",
            "|PA error| slope (°/°)",
            "signed PA error slope (°/°)",
            "≥ 75 % count slope (1/°)",
            "Bolsterlee et al. 2016a",
        ],
    );
    for (s, lit_text) in [
        (
            &r.rotation,
            format!(
                "FL error ≈ {} mm/° with the probe perpendicular to the skin",
                lit.fl_error_slope_perpendicular_mm_per_deg
            ),
        ),
        (
            &r.tilt,
            "PA overestimated when the image is not perpendicular to the aponeurosis".to_string(),
        ),
        (
            &r.rotation_tilted,
            format!(
                "FL error ≈ {} mm/° when tilted 20°",
                lit.fl_error_slope_tilted_mm_per_deg
            ),
        ),
    ] {
        let p = format!("ch6.{}", s.key);
        t.row(
            s.key,
            vec![
                val(q, &format!("{p}.fl_error_slope_mm_per_deg"), 3),
                val(q, &format!("{p}.fl_error_slope_r2"), 3),
                val(q, &format!("{p}.pa_error_slope_deg_per_deg"), 3),
                val(q, &format!("{p}.pa_signed_error_slope_deg_per_deg"), 3),
                val(q, &format!("{p}.n75_slope_per_deg"), 3),
                Cell::text(lit_text),
            ],
        );
    }
    finish(t)
}

fn size(r: &Results, q: &Registry) -> Table {
    let columns: Vec<String> = std::iter::once("quantity".to_string())
        .chain(r.size.iter().map(|c| {
            format!(
                "{}: {} ({} mm)",
                c.site,
                if c.probe == "single" {
                    "60 mm probe"
                } else {
                    "two coupled arrays"
                },
                c.length_mm
            )
        }))
        .collect();
    let cols: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
    let cp = &r.inputs.coupled_probe;
    let mut t = Table::new(
        "ch6.size",
        "Probe size (§6.2.2): two coupled arrays against the 60 mm probe, relaxed image",
        &format!(
            "Coupled: 2 × {} mm arrays, {} mm gap (not imaged), {} mm deep from a face {} mm above the superficial aponeurosis (Bolsterlee et al. 2016a's setup).",
            cp.element_length_mm, cp.gap_mm, cp.depth_mm, cp.face_above_superficial_mm
        ),
        &cols,
    );
    for (label, key, d) in ROWS {
        t.row(
            label,
            r.size
                .iter()
                .map(|c| {
                    val(
                        q,
                        &format!("ch6.size.{}.{}.relaxed.{key}", c.site, c.probe),
                        d,
                    )
                })
                .collect(),
        );
    }
    let n = r.size.len();
    if r.model.contracted.is_some() {
        for (label, key) in [
            ("contracted: mean |FL error| (mm)", "fl_abs_error_mm"),
            ("contracted: mean PA error (°)", "pa_error_deg"),
        ] {
            t.row(
                label,
                r.size
                    .iter()
                    .map(|c| {
                        val(
                            q,
                            &format!("ch6.size.{}.{}.contracted.{key}", c.site, c.probe),
                            2,
                        )
                    })
                    .collect(),
            );
        }
    } else {
        t.row("contracted", vec![Cell::text(NOT_COMPUTED); n]);
    }
    finish(t)
}

fn curvature(r: &Results, q: &Registry) -> Table {
    let lit = &r.inputs.literature;
    let c = &r.inputs.curvature;
    let mut t = Table::new(
        "ch6.curvature",
        "Fascicle curvature (§6.2.1, Equation 8), compared with Muramatsu et al. (2002)",
        &format!(
            "Each 3D fascicle fitted with a degree-{} polynomial, κ = |ṗ × p̈| / |ṗ|³ at {} equidistant points, mean per fascicle; then mean over fascicles. Regions by the fascicle midpoint. Error relation: per-fascicle linearization errors at the 9 unrotated sites.",
            c.polynomial_degree, c.samples
        ),
        &["quantity", "relaxed", "contracted (50 %)", "Muramatsu et al. 2002"],
    );
    let contracted = r.curvature_contracted.is_some();
    let mut row = |label: &str, key: &str, d: usize, lit: Cell| {
        let name = |state: &str| {
            if key.is_empty() {
                format!("ch6.curvature.{state}_mean_per_m")
            } else {
                format!("ch6.curvature.{state}.{key}")
            }
        };
        t.row(
            label,
            vec![
                val(q, &name("relaxed"), d),
                if contracted {
                    val(q, &name("contracted"), d)
                } else {
                    Cell::text(NOT_COMPUTED)
                },
                lit,
            ],
        );
    };
    row(
        "mean curvature (1/m)",
        "",
        3,
        Cell::text(format!(
            "{} at rest, {} at MVC (ultrasound)",
            lit.curvature_rest_per_m, lit.curvature_mvc_per_m
        )),
    );
    row("SD over fascicles (1/m)", "sd_per_m", 3, Cell::text(""));
    row("median (1/m)", "median_per_m", 3, Cell::text(""));
    row("fitted fascicles", "n_fitted", 0, Cell::text(""));
    for region in studies::REGIONS {
        row(
            &format!("{region} mean (1/m)"),
            &format!("{region}_mean_per_m"),
            3,
            Cell::text(""),
        );
    }
    row(
        "|FL error| against κ: slope (mm per 1/m)",
        "fl_abs_error_vs_curvature_slope_mm_per_per_m",
        3,
        Cell::text(""),
    );
    row(
        "|FL error| against κ: r",
        "fl_abs_error_vs_curvature_r",
        3,
        Cell::text(""),
    );
    row(
        "|FL error| against κ: p",
        "fl_abs_error_vs_curvature_p",
        4,
        Cell::text(""),
    );
    row(
        "|PA error| against κ: slope (° per 1/m)",
        "pa_abs_error_vs_curvature_slope_deg_per_per_m",
        3,
        Cell::text(""),
    );
    row(
        "|PA error| against κ: r",
        "pa_abs_error_vs_curvature_r",
        3,
        Cell::text(""),
    );
    row(
        "|PA error| against κ: p",
        "pa_abs_error_vs_curvature_p",
        4,
        Cell::text(""),
    );
    finish(t)
}
