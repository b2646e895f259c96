//! The chapter's tables in the dissertation's rows and columns: Table 4 (ch5), the §5.4.1 means,
//! Table 5, the Figure 5.3 fit, Figure 5.4A, Figure 5.5, the two method comparisons (Figures
//! 5.6-5.7) and the six tables of Appendix 2. A cell is graded where the dissertation prints a
//! number, shows the reproduced value where it prints none, and says "N/A" where the text does
//! and nothing is computed.

use super::quantities::STATES;
use super::{Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::report::table::Cells;
use crate::report::{Cell, Published, Registry, Table};

fn finish(mut t: Table) -> Table {
    t.command = COMMAND.into();
    t.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    t
}

fn table4(r: &Results, c: &Cells) -> Table {
    let failed: Vec<String> = r
        .failed
        .iter()
        .map(|(l, e)| format!("{} {} could not be imaged: {e}", l.label, l.bracket()))
        .collect();
    let note = if failed.is_empty() {
        String::new()
    } else {
        format!(" Not imaged: {}.", failed.join("; "))
    };
    let mut t = Table::new(
        "ch5.table4",
        "Table 4 (ch5): the probe locations",
        &format!("Offsets of the probe centre from the model's mid-width, mid-length point (x mediolateral, + lateral; z proximodistal, + proximal), as used (inputs, not graded). Items 1-2: the text's direction words disagree; the table's columns are taken.{note}"),
        &["location", "mediolateral x (mm)", "proximodistal z (mm)", "key"],
    );
    let refl = &r.inputs.reference;
    let mut rows = vec![(
        "Reference (red dot)".to_string(),
        "reference".to_string(),
        "ch5.input.reference".to_string(),
        refl.key(),
    )];
    for l in &r.inputs.location {
        rows.push((
            l.label.clone(),
            l.label.clone(),
            format!("ch5.input.loc.{}", l.label),
            l.key(),
        ));
    }
    for (label, id, q, key) in rows {
        t.row(
            &label,
            vec![
                c.cell(
                    &format!("ch5.table4.{id}.mediolateral_mm"),
                    &format!("{q}.x_mm"),
                    0,
                ),
                c.cell(
                    &format!("ch5.table4.{id}.proximodistal_mm"),
                    &format!("{q}.z_mm"),
                    0,
                ),
                Cell::text(key),
            ],
        );
    }
    finish(t)
}

fn s5_4_1(r: &Results, c: &Cells) -> Table {
    let k = &r.reference().key;
    let mut t = Table::new(
        "ch5.s5_4_1",
        "§5.4.1 and Figures 5.1-5.2: 3D against linearized at the reference location",
        "All fascicles in the FOV (passing the 75 mm / 90° filters) and the ≥ 75 % set, relaxed; changes with contraction (window tracking). Items 11, 12, 17-20: the text's numbers disagree with Table 5 in places.",
        &["quantity", "3D", "linearized"],
    );
    for (label, id3, idl, q) in [
        (
            "FL, all in FOV (mm)",
            "all.fl3d_mm",
            "all.fllin_mm",
            "relaxed.fl_all_mean_mm",
        ),
        (
            "PA, all in FOV (°)",
            "all.pa3d_deg",
            "all.palin_deg",
            "relaxed.pa_all_mean_deg",
        ),
        (
            "FL, ≥ 75 % (mm)",
            "ge75.fl3d_mm",
            "ge75.fllin_mm",
            "relaxed.fl_mean_mm",
        ),
        (
            "PA, ≥ 75 % (°)",
            "ge75.pa3d_deg",
            "ge75.palin_deg",
            "relaxed.pa_mean_deg",
        ),
        (
            "change in mean FL, all (mm)",
            "change.all.dfl3d_mm",
            "change.all.dfllin_mm",
            "dfl_all_mm",
        ),
        (
            "change in mean PA, all (°)",
            "change.all.dpa3d_deg",
            "change.all.dpalin_deg",
            "dpa_all_deg",
        ),
        (
            "change in mean FL, ≥ 75 % (mm)",
            "change.ge75.dfl3d_mm",
            "change.ge75.dfllin_mm",
            "dfl_mm",
        ),
        (
            "change in mean PA, ≥ 75 % (°)",
            "change.ge75.dpa3d_deg",
            "change.ge75.dpalin_deg",
            "dpa_deg",
        ),
    ] {
        t.row(
            label,
            vec![
                c.cell(
                    &format!("ch5.s5_4_1.{id3}"),
                    &format!("ch5.loc.{k}.3d.{q}"),
                    2,
                ),
                c.cell(
                    &format!("ch5.s5_4_1.{idl}"),
                    &format!("ch5.loc.{k}.lin.{q}"),
                    2,
                ),
            ],
        );
    }
    t.row(
        "fascicles in the FOV (Figure 5.1)",
        vec![
            Cell::value(format!("ch5.loc.{k}.3d.relaxed.n_in_fov"), 0),
            c.cell(
                "ch5.fig5_1.n_fascicles_present",
                &format!("ch5.loc.{k}.lin.relaxed.n_in_fov"),
                0,
            ),
        ],
    );
    t.row(
        "mean Eq. 7 error over the fascicles in the FOV (%): curved 2D | linearized",
        vec![
            c.value("ch5.ref.curved.fl_error_pct_mean", 2),
            c.value("ch5.ref.linearized.fl_error_pct_mean", 2),
        ],
    );
    finish(t)
}

const T5_ROWS: [(&str, &str, &str, usize, bool); 9] = [
    ("# of fascicles ≥ 75 % present in FOV", "n75", "", 0, false),
    (
        "# ≥ 75 % present both relaxed and contracted",
        "n75_both",
        "",
        0,
        true,
    ),
    (
        "mean fraction of 3D FL in FOV",
        "frac_fl_in_fov",
        "",
        2,
        false,
    ),
    ("mean FL (mm)", "fl_mean_mm", "avg_fl_pct", 2, false),
    ("mean PA (°)", "pa_mean_deg", "avg_pa_pct", 2, false),
    ("change in mean FL (mm)", "dfl_mm", "dfl_pct", 2, true),
    ("change in mean PA (°)", "dpa_deg", "dpa_pct", 2, true),
    (
        "mean FL of all fascicles in FOV (mm)",
        "fl_all_mean_mm",
        "fl_all_pct",
        2,
        false,
    ),
    (
        "mean PA of all fascicles in FOV (°)",
        "pa_all_mean_deg",
        "pa_all_pct",
        2,
        false,
    ),
];

/// The quantity of a measurement row `field` of method `m` ("3d" | "lin") at `key` in state `s`.
fn measurement(key: &str, m: &str, s: usize, field: &str) -> String {
    if field == "dfl_mm" || field == "dpa_deg" {
        format!("ch5.loc.{key}.{m}.{field}")
    } else {
        format!("ch5.loc.{key}.{m}.{}.{field}", STATES[s])
    }
}

/// The quantity of a percentage-error row.
fn pcterr(key: &str, s: usize, field: &str) -> String {
    if field == "dfl_pct" || field == "dpa_pct" {
        format!("ch5.loc.{key}.pcterr.{field}")
    } else {
        format!("ch5.loc.{key}.pcterr.{}.{field}", STATES[s])
    }
}

const IF: [&str; 2] = ["initial", "final"];

fn table5(r: &Results, c: &Cells) -> Table {
    let keys: Vec<(String, String)> = [r.by_label(&r.inputs.centroid.label), Some(r.reference())]
        .into_iter()
        .flatten()
        .map(|l| (l.key.clone(), l.location.bracket()))
        .collect();
    let mut columns = vec!["architecture measurement".to_string()];
    for block in ["3D", "linearized", "% difference"] {
        for (_, b) in &keys {
            for st in IF {
                columns.push(format!("{block} {b} {st}"));
            }
        }
    }
    let cols: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut t = Table::new(
        "ch5.table5",
        "Table 5: the centroid [0,0] and the reference [15,5], 3D, linearized and % difference",
        "≥ 75 % present fascicles except the last two rows (all fascicles in the FOV). Initial = relaxed, final = contracted (50 % activation). % difference = (3D − linearized)/3D × 100, signed as printed (item 22). Item 10: Table 4.3 prints other 3D PA; item 21: the printed 3D ΔPA is not final − initial.",
        &cols,
    );
    for (label, field, pct, dec, final_only) in T5_ROWS {
        let mut cells = Vec::new();
        for (m, block) in [("3d", "3d"), ("lin", "linearized")] {
            for (key, _) in &keys {
                for (s, when) in IF.iter().enumerate() {
                    if final_only && s == 0 {
                        cells.push(Cell::text("N/A"));
                        continue;
                    }
                    let id = format!("ch5.table5.{block}.{key}.{when}.{field}");
                    cells.push(c.cell(&id, &measurement(key, m, s, field), dec));
                }
            }
        }
        for (key, _) in &keys {
            for (s, when) in IF.iter().enumerate() {
                if pct.is_empty() || (final_only && s == 0) {
                    cells.push(Cell::text("N/A"));
                    continue;
                }
                let printed = match pct {
                    "avg_fl_pct" => "fl_mean_pct",
                    "avg_pa_pct" => "pa_mean_pct",
                    "fl_all_pct" => "fl_all_mean_pct",
                    "pa_all_pct" => "pa_all_mean_pct",
                    other => other,
                };
                let id = format!("ch5.table5.pctdiff.{key}.{when}.{printed}");
                cells.push(c.cell(&id, &pcterr(key, s, pct), 0));
            }
        }
        t.row(label, cells);
    }
    finish(t)
}

fn fig5_3(c: &Cells) -> Table {
    let mut t = Table::new(
        "ch5.fig5_3",
        "Figure 5.3 and Equation 7: FL error against the percentage of the fascicle in the FOV",
        "Ordinary least squares of Eq. 7's error (|lin − 3D|/3D × 100) on 100 × fraction in FOV over the fascicles in the FOV at the reference; p is the two-sided t-test of the slope. The text prints no fit; it reports an inverse relation (slope < 0).",
        &["quantity", "value"],
    );
    for (label, q, d) in [
        ("fascicles", "ch5.fig53.n", 0),
        ("slope (% per % in FOV)", "ch5.fig53.slope", 4),
        ("slope standard error", "ch5.fig53.slope_se", 4),
        ("intercept (%)", "ch5.fig53.intercept", 3),
        ("r", "ch5.fig53.r", 4),
        ("r²", "ch5.fig53.r_squared", 4),
        ("p (slope)", "ch5.fig53.p", 4),
        ("inverse relation (1 = yes)", "ch5.fig53.inverse", 0),
    ] {
        t.row(label, vec![c.value(q, d)]);
    }
    t.row(
        "Eq. 7, ≥ 75 % means at the reference, relaxed (%)",
        vec![c.cell(
            "ch5.s5_5.p2.match_overestimate_relaxed_pct",
            "ch5.ref.linearized.fl_error_pct_initial",
            1,
        )],
    );
    t.row(
        "Eq. 7, ≥ 75 % means at the reference, contracted (%)",
        vec![c.value("ch5.ref.linearized.fl_error_pct_final", 1)],
    );
    t.row(
        "contracted over relaxed error at the reference",
        vec![c.cell(
            "ch5.s5_5.p2.match_contracted_multiple",
            "ch5.ref.linearized.fl_error_ratio_final_initial",
            2,
        )],
    );
    t.row(
        "Eq. 7, ≥ 75 % means at the centroid, relaxed (%)",
        vec![c.cell(
            "ch5.s5_5.p2.centroid_underestimate_pct",
            "ch5.centroid.linearized.fl_error_pct_initial",
            1,
        )],
    );
    finish(t)
}

fn map_text(c: &Cells, key: &str, st: &str) -> Cell {
    let mut parts = Vec::new();
    for (name, what) in [("fl", "FL"), ("pa", "PA")] {
        let d = c.registry.value(&format!(
            "ch5.fig54.{key}.{st}.d{name}_{}",
            if name == "fl" { "mm" } else { "deg" }
        ));
        let w = c
            .registry
            .value(&format!("ch5.fig54.{key}.{st}.{name}_within_sd"));
        if let (Some(d), Some(w)) = (d, w) {
            let sign = if d < 0.0 { "−" } else { "+" };
            let fill = if w == 1.0 { "filled" } else { "open" };
            parts.push(format!("{what} {sign} ({fill})"));
        }
    }
    if parts.is_empty() {
        Cell::text("N/A")
    } else {
        Cell::text(parts.join(", "))
    }
}

fn fig5_4a(r: &Results, c: &Cells) -> Table {
    let mut t = Table::new(
        "ch5.fig5_4a",
        "Figure 5.4 A and B: linearized architecture at each location minus the reference [15,5]",
        "Differences of the ≥ 75 % linearized means (location − reference). Map (Figure 5.4B): the sign, filled when within 1 SD of the reference's SD in that state. Item 26: the printed [0,30] contracted PA repeats the [0,15] value.",
        &["location", "relaxed FL (mm)", "relaxed PA (°)", "contracted FL (mm)", "contracted PA (°)", "map, relaxed", "map, contracted"],
    );
    for l in &r.inputs.location {
        let k = &l.key();
        let mut cells = Vec::new();
        for st in STATES {
            for f in ["dfl_mm", "dpa_deg"] {
                cells.push(c.cell(
                    &format!("ch5.fig5_4a.{k}.{st}.{f}"),
                    &format!("ch5.fig54.{k}.{st}.{f}"),
                    2,
                ));
            }
        }
        cells.push(map_text(c, k, "relaxed"));
        cells.push(map_text(c, k, "contracted"));
        t.row(&format!("{} {}", l.label, l.bracket()), cells);
    }
    t.row(
        "largest contracted/relaxed FL difference ratio",
        vec![
            c.cell(
                "ch5.s5_4_2.contracted_vs_relaxed_ratio_max",
                "ch5.fig54.max_ratio_contracted_relaxed_fl",
                2,
            ),
            Cell::text(""),
            Cell::text(""),
            Cell::text(""),
            Cell::text(""),
            Cell::text(""),
        ],
    );
    finish(t)
}

fn fig5_5(r: &Results, c: &Cells) -> Table {
    let mut t = Table::new(
        "ch5.fig5_5",
        "Figure 5.5: change in mean linearized FL and PA with contraction, by location",
        "Window tracking (contracted mean − relaxed mean), relaxed aponeurosis lines reused; graded against Appendix 2 where printed.",
        &["location", "ΔFL, ≥ 75 % (mm)", "ΔPA, ≥ 75 % (°)", "ΔFL, all (mm)", "ΔPA, all (°)"],
    );
    for l in &r.all_locations() {
        let k = &l.key();
        t.row(
            &format!("{} {}", l.label, l.bracket()),
            vec![
                c.cell(
                    &format!("app2.lin.{k}.final.dfl_mm"),
                    &format!("ch5.loc.{k}.lin.dfl_mm"),
                    2,
                ),
                c.cell(
                    &format!("app2.lin.{k}.final.dpa_deg"),
                    &format!("ch5.loc.{k}.lin.dpa_deg"),
                    2,
                ),
                c.value(&format!("ch5.loc.{k}.lin.dfl_all_mm"), 2),
                c.value(&format!("ch5.loc.{k}.lin.dpa_all_deg"), 2),
            ],
        );
    }
    finish(t)
}

/// Figure 5.6 (`aponeurosis = false`) or 5.7.
fn comparison(r: &Results, c: &Cells, aponeurosis: bool) -> Table {
    let (id, title, group, a, b, ids) = if aponeurosis {
        (
            "ch5.aponeurosis",
            "Figure 5.7 (§5.3.4, §5.4.4): relaxed against contracted (refitted) aponeurosis lines",
            "aponeurosis",
            ("relaxed", "refit"),
            ("relaxed lines", "contracted lines"),
            [
                "ch5.s5_4_4.relaxed_apo.dfl_mean_mm",
                "ch5.s5_4_4.contracted_apo.dfl_mean_mm",
                "ch5.s5_4_4.relaxed_apo.dpa_mean_deg",
                "ch5.s5_4_4.contracted_apo.dpa_mean_with_outliers_deg",
            ],
        )
    } else {
        (
            "ch5.tracking",
            "Figure 5.6 (§5.3.3, §5.4.3): window against fascicle tracking",
            "tracking",
            ("", "track"),
            ("window", "fascicle"),
            [
                "ch5.s5_4_3.window.dfl_mean_mm",
                "ch5.s5_4_3.fascicle_tracking.dfl_mean_mm",
                "ch5.s5_4_3.window.dpa_mean_deg",
                "ch5.s5_4_3.fascicle_tracking.dpa_mean_deg",
            ],
        )
    };
    let columns = [
        "location".to_string(),
        format!("ΔFL, {} (mm)", b.0),
        format!("ΔFL, {} (mm)", b.1),
        format!("ΔPA, {} (°)", b.0),
        format!("ΔPA, {} (°)", b.1),
    ];
    let cols: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut t = Table::new(
        id,
        title,
        "Change in mean linearized FL and PA of the ≥ 75 % sets per location, paired across the locations where both exist; group mean ± SD, median, and the Wilcoxon matched-pairs signed-rank test (two-sided p; exact without ties for small n, else normal with tie correction). Items 24-25: the printed group means disagree in sign and SD with Appendix 2.",
        &cols,
    );
    let quantity = |k: &str, which: &str, f: &str| -> String {
        match which {
            "" => format!("ch5.loc.{k}.lin.{f}"),
            "track" => format!("ch5.loc.{k}.lin.track.{f}"),
            "refit" => format!("ch5.loc.{k}.refit.{f}"),
            _ => format!("ch5.loc.{k}.lin.{f}"),
        }
    };
    for l in &r.all_locations() {
        let k = &l.key();
        t.row(
            &format!("{} {}", l.label, l.bracket()),
            vec![
                c.value(&quantity(k, a.0, "dfl_mm"), 2),
                c.value(&quantity(k, a.1, "dfl_mm"), 2),
                c.value(&quantity(k, a.0, "dpa_deg"), 2),
                c.value(&quantity(k, a.1, "dpa_deg"), 2),
            ],
        );
    }
    let (na, nb) = if aponeurosis {
        ("relaxed", "contracted")
    } else {
        ("window", "fascicle")
    };
    let g = |who: &str, f: &str, stat: &str, unit: &str| {
        format!("ch5.{group}.{who}.d{f}_{stat}_{unit}")
    };
    t.row(
        "group mean (graded)",
        vec![
            c.cell(ids[0], &g(na, "fl", "mean", "mm"), 2),
            c.cell(ids[1], &g(nb, "fl", "mean", "mm"), 2),
            c.cell(ids[2], &g(na, "pa", "mean", "deg"), 2),
            c.cell(ids[3], &g(nb, "pa", "mean", "deg"), 2),
        ],
    );
    for stat in ["sd", "median"] {
        t.row(
            &format!("group {stat}"),
            vec![
                c.value(&g(na, "fl", stat, "mm"), 2),
                c.value(&g(nb, "fl", stat, "mm"), 2),
                c.value(&g(na, "pa", stat, "deg"), 2),
                c.value(&g(nb, "pa", stat, "deg"), 2),
            ],
        );
    }
    if aponeurosis {
        t.row(
            "contracted-lines ΔPA without outliers (graded)",
            vec![
                Cell::text(""),
                Cell::text(""),
                Cell::text(""),
                c.cell(
                    "ch5.s5_4_4.contracted_apo.dpa_mean_deg",
                    "ch5.aponeurosis.contracted.dpa_mean_without_outliers_deg",
                    2,
                ),
            ],
        );
    }
    for (label, stat, d) in [
        ("Wilcoxon p (two-sided)", "p", 4),
        ("Wilcoxon W", "w", 1),
        ("pairs (non-zero)", "n", 0),
        ("exact p (1) or normal (0)", "exact", 0),
    ] {
        t.row(
            label,
            vec![
                c.value(&format!("ch5.wilcoxon.{group}.fl.{stat}"), d),
                Cell::text(""),
                c.value(&format!("ch5.wilcoxon.{group}.pa.{stat}"), d),
                Cell::text(""),
            ],
        );
    }
    finish(t)
}

const APP2_MEASUREMENTS: [(&str, &str, usize, bool); 11] = [
    ("# of fascicles ≥ 75 % present in FOV", "n75", 0, false),
    (
        "# ≥ 75 % present both relaxed and contracted",
        "n75_both",
        0,
        true,
    ),
    ("mean fraction of 3D FL in FOV", "frac_fl_in_fov", 5, false),
    ("mean FL (mm)", "fl_mean_mm", 5, false),
    ("SD of FL (mm)", "fl_sd_mm", 5, false),
    ("mean PA (°)", "pa_mean_deg", 5, false),
    ("SD of PA (°)", "pa_sd_deg", 5, false),
    ("change in mean FL (mm)", "dfl_mm", 5, true),
    ("change in mean PA (°)", "dpa_deg", 5, true),
    (
        "mean FL of all fascicles in FOV (mm)",
        "fl_all_mean_mm",
        5,
        false,
    ),
    (
        "mean PA of all fascicles in FOV (°)",
        "pa_all_mean_deg",
        5,
        false,
    ),
];

const APP2_ERRORS: [(&str, &str, bool); 6] = [
    ("ave. FL", "avg_fl_pct", false),
    ("ave. PA", "avg_pa_pct", false),
    ("change in FL", "dfl_pct", true),
    ("change in PA", "dpa_pct", true),
    ("FL (all fascicles)", "fl_all_pct", false),
    ("PA (all fascicles)", "pa_all_pct", false),
];

fn appendix2(r: &Results, c: &Cells) -> Vec<Table> {
    let mut out = Vec::new();
    let all = r.all_locations();
    let chunks: Vec<&[super::Location]> = all.chunks(5).collect();
    for (kind, m, title) in [
        ("lin", "lin", "Linearized fascicle measurements"),
        ("3d", "3d", "3D fascicle measurements"),
        (
            "pcterr",
            "",
            "Percentage error of linearized fascicle measurements",
        ),
    ] {
        for (ci, chunk) in chunks.iter().enumerate() {
            let first = ci * 5 + 1;
            let last = first + chunk.len() - 1;
            let mut columns = vec!["architecture measurement".to_string()];
            // (key, id key, label): a printed duplicate column follows its location.
            let mut cols: Vec<(String, String, String)> = Vec::new();
            for l in chunk.iter() {
                let key = l.key();
                for st in IF {
                    cols.push((key.clone(), key.clone(), format!("{} {st}", l.bracket())));
                }
                let dup = format!("{key}_dupcol");
                if c.ids
                    .contains(format!("app2.{kind}.{dup}.final.n75").as_str())
                {
                    cols.push((
                        key.clone(),
                        dup,
                        format!("{} final, printed again (item 28)", l.bracket()),
                    ));
                }
            }
            columns.extend(cols.iter().map(|c| c.2.clone()));
            let colrefs: Vec<&str> = columns.iter().map(String::as_str).collect();
            let mut t = Table::new(
                &format!("ch5.app2.{kind}.{first}_{last}"),
                &format!("Appendix 2: {title} (locations {first}-{last})"),
                "Initial = relaxed, final = contracted. Rows in the order the reference CSV rebuilt (mean and SD in their own rows). % error = (3D − linearized)/3D × 100, signed as printed (item 22). Items 16, 21, 27, 28: see DISSERTATION-INCONSISTENCIES.md.",
                &colrefs,
            );
            let rows: Vec<(&str, &str, usize, bool)> = if kind == "pcterr" {
                APP2_ERRORS
                    .iter()
                    .map(|(a, b, f)| (*a, *b, 0usize, *f))
                    .collect()
            } else {
                APP2_MEASUREMENTS.to_vec()
            };
            for (label, field, dec, final_only) in rows {
                let cells = cols
                    .iter()
                    .map(|(key, idkey, head)| {
                        let s =
                            usize::from(head.ends_with("final") || head.contains("printed again"));
                        if final_only && s == 0 {
                            return Cell::text("N/A");
                        }
                        let id = format!("app2.{kind}.{idkey}.{}.{field}", IF[s]);
                        let q = if kind == "pcterr" {
                            pcterr(key, s, field)
                        } else {
                            measurement(key, m, s, field)
                        };
                        c.cell(&id, &q, dec)
                    })
                    .collect();
                t.row(label, cells);
            }
            out.push(finish(t));
        }
    }
    out
}

/// Every table of the chapter.
pub fn all(r: &Results, registry: &Registry, published: &Published) -> Vec<Table> {
    let c = Cells::new(published, registry);
    let mut t = vec![
        table4(r, &c),
        s5_4_1(r, &c),
        table5(r, &c),
        fig5_3(&c),
        fig5_4a(r, &c),
        fig5_5(r, &c),
        comparison(r, &c, false),
        comparison(r, &c, true),
    ];
    t.extend(appendix2(r, &c));
    t
}
