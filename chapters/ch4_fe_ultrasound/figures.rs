//! Chapter 4's figures: the tracts in the sagittal and frontal views (Figure 4.2D) for both
//! boundary conditions, and the relaxed fascicle-length and pennation distributions (Figure 4.6).

use super::{Results, COMMAND, INPUTS};
use crate::chapter::ChapterError;
use crate::mg_model::relaxed::RunResult;
use crate::plot::palette::{BLACK, BLUE, LIGHT_GREY, NO_DATA, ORANGE, REDDISH_PURPLE, VERMILLION};
use crate::plot::{colormap, figure, Chart, Colorbar, Mark, Rgb};
use crate::report::Figure;
use std::fmt::Write;

pub fn all(r: &Results) -> Result<Vec<Figure>, ChapterError> {
    Ok(vec![
        tracts(
            r,
            &r.model.relaxed,
            "described",
            "as described (whole interfaces held)",
            false,
        )?,
        tracts(
            r,
            &r.model.relaxed,
            "described",
            "as described (whole interfaces held)",
            true,
        )?,
        tracts(
            r,
            &r.zones,
            "zones",
            "origin/insertion zones (beyond the text)",
            false,
        )?,
        tracts(
            r,
            &r.zones,
            "zones",
            "origin/insertion zones (beyond the text)",
            true,
        )?,
        distribution(r, false)?,
        distribution(r, true)?,
        image(r, 0, false)?,
        image(r, 0, true)?,
        image(r, 1, false)?,
        image(r, 1, true)?,
        scan_map(r)?,
        linearization_steps(r)?,
        dti(r)?,
        validation_bars(r, false)?,
        validation_bars(r, true)?,
    ])
}

/// Figure 4.7: relaxed 3D architecture of the ≤ 75 mm fascicles against the text's DTI values
/// (§4.4.2), as described and with the zone boundary condition.
fn dti(r: &Results) -> Result<Figure, ChapterError> {
    let (_, phys) = super::split(&r.model.relaxed, &r.model.inputs);
    let (_, zones) = super::split(&r.zones, &r.model.inputs);
    let (zones_all, _) = super::split(&r.zones, &r.model.inputs);
    let pick = |a: &crate::mg_model::relaxed::Architecture| {
        if a.count == 0 {
            vec![None, None]
        } else {
            vec![
                Some((a.fl_mean_mm, Some(a.fl_sd_mm))),
                Some((a.pa_mean_deg, Some(a.pa_sd_deg))),
            ]
        }
    };
    let series: Vec<crate::plot::BarSeries> = vec![
        (
            "DTI (the text, §4.4.2)".into(),
            LIGHT_GREY,
            vec![Some((52.03, Some(13.48))), Some((19.56, Some(9.22)))],
        ),
        ("model as described, ≤ 75 mm".into(), BLUE, pick(&phys)),
        (
            "zones (beyond the text), ≤ 75 mm".into(),
            ORANGE,
            pick(&zones),
        ),
        ("zones, all".into(), REDDISH_PURPLE, pick(&zones_all)),
    ];
    let (chart, csv) = crate::plot::grouped_bars(
        "Figure 4.7 (reproduced): relaxed 3D architecture against DTI",
        "mean ± SD (mm or °)",
        &["fascicle length (mm)".into(), "pennation iii (°)".into()],
        &series,
    );
    Ok(figure(
        &chart,
        "ch4_fig4_7_dti",
        "Mean ± SD of the relaxed 3D fascicle length and pennation (definition iii) of the physiological (≤ 75 mm) tracts, against the DTI values the text quotes; a missing bar: no tract passes the filter.",
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Figure 4.10 B/C: relaxed value and change of the linearized FL (or PA) at [15, 5] and at the
/// best scanned location against Table 4.1.
fn validation_bars(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let d = &r.inputs.us_data;
    let (rel, chg, what, unit) = if pennation {
        (d.pa_relaxed_deg, d.pa_change_deg, "pennation", "°")
    } else {
        (d.fl_relaxed_mm, d.fl_change_mm, "fascicle length", "mm")
    };
    let model = |s: &super::scan::LocationScore| {
        let (a, b) = if pennation {
            (s.pa_deg, s.dpa_deg)
        } else {
            (s.fl_mm, s.dfl_mm)
        };
        vec![a.map(|v| (v, None)), b.map(|v| (v, None))]
    };
    let locations = super::validation::locations(r);
    let at_optimal = locations
        .iter()
        .find(|(n, _)| *n == "optimal")
        .map(|(_, s)| s);
    let mut series: Vec<crate::plot::BarSeries> = vec![(
        "in vivo (Table 4.1)".into(),
        LIGHT_GREY,
        vec![Some((rel[0], Some(rel[1]))), Some((chg[0], Some(chg[1])))],
    )];
    if let Some(s) = at_optimal {
        series.push(("model at [15, 5]".into(), REDDISH_PURPLE, model(s)));
    }
    if let Some(b) = super::scan::best(&r.scan) {
        series.push((
            format!(
                "model at the best location [{}, {}]",
                b.offset_mm[0], b.offset_mm[1]
            ),
            BLUE,
            model(b),
        ));
    }
    let (chart, csv) = crate::plot::grouped_bars(
        &format!("Figure 4.10 (reproduced): {what} against in vivo ultrasound"),
        &format!("{what} ({unit})"),
        &["relaxed".into(), "change with contraction".into()],
        &series,
    );
    let id = if pennation {
        "ch4_fig4_10c_pennation"
    } else {
        "ch4_fig4_10b_fascicle_length"
    };
    Ok(figure(
        &chart,
        id,
        "Linearized means over all fascicles in the FOV (the change at 50 % activation, from the contracted state of table ch4.fe, the labelled calibration where that table shows one; absent when no FE run reached it), against Table 4.1 (mean ± SD).",
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Figures 4.8 (centroid, placement 0) and 4.9 ([15, 5], placement 1): the simulated image,
/// relaxed or contracted, with the ≥ 75 % present fascicles marked.
fn image(r: &Results, placement: usize, contracted: bool) -> Result<Figure, ChapterError> {
    let p = &r.us[placement];
    let (state, records, label) = if contracted {
        (
            &p.pair.contracted,
            &p.table.contracted_records,
            "contracted (50 %)",
        )
    } else {
        (&p.pair.relaxed, &p.table.relaxed_records, "relaxed")
    };
    let marked: Vec<usize> = records.iter().filter(|f| f.present).map(|f| f.id).collect();
    let [x, z] = p.probe.offset_mm;
    let fig = if placement == 0 { "4.8" } else { "4.9" };
    let standin = contracted && !p.contracted;
    let title = format!(
        "Figure {fig} (reproduced): simulated image at [{x}, {z}], {label}{}",
        if standin {
            " — FE not reached: relaxed shown"
        } else {
            ""
        }
    );
    let (chart, csv) = crate::ultrasound::drawing::draw_image(&title, &p.pair, state, &marked);
    let id = format!(
        "ch4_fig{}_image_{}_{}",
        if placement == 0 { "4_8" } else { "4_9" },
        if placement == 0 {
            "centroid"
        } else {
            "optimal"
        },
        if contracted { "contracted" } else { "relaxed" }
    );
    Ok(figure(
        &chart,
        &id,
        &format!(
            "{} Marked: the ≥ 75 % present and physiological fascicles; {} fascicles in the FOV.",
            crate::ultrasound::drawing::key(),
            state
                .fascicles
                .iter()
                .filter(|f| f.fraction_in_fov > 0.0)
                .count()
        ),
        csv,
        true,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Figure 4.5: the linearization steps on one fascicle of the centroid image: its in-FOV part as a
/// 2D curve, the line through the in-FOV endpoints, extended or truncated to both aponeurosis
/// lines. The fascicle shown is the linearized one whose share in the FOV is nearest 50 % (a
/// partly imaged fascicle, so the extension is visible); ties go to the first.
fn linearization_steps(r: &Results) -> Result<Figure, ChapterError> {
    let p = &r.us[0];
    let state = &p.pair.relaxed;
    let chosen = state
        .fascicles
        .iter()
        .filter(|f| f.fraction_in_fov > 0.0 && f.linearized.is_ok())
        .fold(
            None::<&crate::ultrasound::FascicleMeasurement>,
            |best, f| match best {
                Some(b) if (b.fraction_in_fov - 0.5).abs() <= (f.fraction_in_fov - 0.5).abs() => {
                    Some(b)
                }
                _ => Some(f),
            },
        );
    let mut one = state.clone();
    one.fascicles = chosen.into_iter().cloned().collect();
    let marked: Vec<usize> = one.fascicles.iter().map(|f| f.id).collect();
    let share = one
        .fascicles
        .first()
        .map_or(0.0, |f| 100.0 * f.fraction_in_fov);
    let (chart, csv) = crate::ultrasound::drawing::draw_image(
        "Figure 4.5 (reproduced): linearizing one fascicle at [0, 0]",
        &p.pair,
        &one,
        &marked,
    );
    Ok(figure(
        &chart,
        "ch4_fig4_5_linearization",
        &format!("Steps of §4.3.5 on one fascicle ({share:.0} % of its 3D length in the FOV): the in-FOV part projected on the image plane (sky blue), the aponeurosis lines fitted through the interface vertices in the FOV (black), and the straight line through the in-FOV endpoints extended or truncated to both lines (reddish purple); its length and its angle to the deep line are the linearized FL and PA. {}", crate::ultrasound::drawing::axes()),
        csv,
        true,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Beyond the text: the location scan as a map of quantities within 1 SD of Table 4.1 (colour),
/// with the centroid, [15, 5] and the best location marked.
fn scan_map(r: &Results) -> Result<Figure, ChapterError> {
    let (mut x0, mut x1, mut z0, mut z1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for s in &r.scan {
        x0 = x0.min(s.offset_mm[0]);
        x1 = x1.max(s.offset_mm[0]);
        z0 = z0.min(s.offset_mm[1]);
        z1 = z1.max(s.offset_mm[1]);
    }
    let ls = &r.inputs.location_scan;
    let (hx, hz) = (0.5 * ls.step_x_mm, 0.5 * ls.step_z_mm);
    let mut chart = Chart::new(
        "Probe locations scored against Table 4.1 (beyond the text)",
        "x, mediolateral offset (mm)",
        "z, proximodistal offset (mm)",
        (x0 - hx - 5.0, x1 + hx + 5.0),
        (z0 - hz - 5.0, z1 + hz + 5.0),
    );
    chart.colorbar = Some(Colorbar {
        min: 0.0,
        max: 4.0,
        label: "quantities within 1 SD".into(),
    });
    let mut csv =
        String::from("x_mm,z_mm,imaged,n_in_fov,fl_mm,pa_deg,dfl_mm,dpa_deg,within,distance\n");
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_default();
    for s in &r.scan {
        let [x, z] = s.offset_mm;
        let _ = writeln!(
            csv,
            "{x},{z},{},{},{},{},{},{},{},{:.4}",
            s.imaged,
            s.n_in_fov,
            opt(s.fl_mm),
            opt(s.pa_deg),
            opt(s.dfl_mm),
            opt(s.dpa_deg),
            s.within,
            s.distance
        );
        chart.marks.push(Mark::Rect {
            from: (x - hx, z - hz),
            to: (x + hx, z + hz),
            color: if s.imaged && s.available > 0 {
                colormap(s.within as f64 / 4.0)
            } else {
                NO_DATA
            },
            filled: true,
        });
    }
    let mut mark = |at: [f64; 2], text: &str, color: Rgb| {
        chart.marks.push(Mark::Points {
            points: vec![(at[0], at[1])],
            color,
            size: 5,
        });
        chart.marks.push(Mark::Text {
            at: (at[0] + 2.0, at[1] + 2.0),
            text: text.into(),
            color,
        });
    };
    mark(r.inputs.ultrasound.centroid, "[0,0]", VERMILLION);
    mark(r.inputs.ultrasound.optimal, "[15,5]", REDDISH_PURPLE);
    if let Some(b) = super::scan::best(&r.scan) {
        mark(b.offset_mm, "best", BLACK);
    }
    Ok(figure(
        &chart,
        "ch4_scan_locations",
        "Each cell is one probe location (offset of the probe centre from the centroid); colour: how many of relaxed FL, relaxed PA, ΔFL, ΔPA (linearized, all fascicles in the FOV) are within 1 SD of Table 4.1 (grey: no image). Without a contracted state only the two relaxed quantities count; the changes come from the contracted state of table ch4.fe (the labelled calibration where that table shows one).",
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Every `stride`-th complete tract, projected on the sagittal (z, y) or frontal (x, z) plane,
/// coloured by 3D length (0-150 mm).
fn tracts(
    r: &Results,
    run: &RunResult,
    key: &str,
    what: &str,
    frontal: bool,
) -> Result<Figure, ChapterError> {
    let half = 0.5 * r.model.inputs.geometry.length_mm + 10.0;
    let (title, xl, yl, xr, yr) = if frontal {
        (
            "frontal view",
            "x, mediolateral (mm)",
            "z, proximodistal (mm)",
            (-50.0, 50.0),
            (-half, half),
        )
    } else {
        (
            "sagittal view",
            "z, proximodistal (mm)",
            "y, anteroposterior (mm)",
            (-half, half),
            (-40.0, 40.0),
        )
    };
    let mut chart = Chart::new(
        &format!("Figure 4.2D (reproduced): tracts, {what}, {title}"),
        xl,
        yl,
        xr,
        yr,
    );
    chart.equal_aspect = true;
    chart.colorbar = Some(Colorbar {
        min: 0.0,
        max: 150.0,
        label: "3D length (mm)".into(),
    });
    let mut csv = String::from("tract,length_mm,x_mm,y_mm,z_mm\n");
    let stride = (run.complete.len() / 150).max(1);
    for (k, t) in run.complete.iter().enumerate().step_by(stride) {
        let pts: Vec<(f64, f64)> = t
            .points
            .iter()
            .map(|p| if frontal { (p[0], p[2]) } else { (p[2], p[1]) })
            .collect();
        for p in &t.points {
            let _ = writeln!(
                csv,
                "{k},{:.3},{:.4},{:.4},{:.4}",
                t.length_mm, p[0], p[1], p[2]
            );
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: colormap(t.length_mm / 150.0),
            width: 1,
        });
    }
    let id = format!(
        "ch4_fig4_2d_tracts_{key}_{}",
        if frontal { "frontal" } else { "sagittal" }
    );
    Ok(figure(
        &chart,
        &id,
        &format!(
            "Complete tracts ({what}){}, coloured by 3D length.",
            match stride {
                1 => String::new(),
                2 => ", every second one".to_string(),
                3 => ", every third one".to_string(),
                k => format!(", one in {k}"),
            }
        ),
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Histograms of the 3D length (5 mm bins) or pennation iii (2° bins) of the complete tracts:
/// relaxed for both boundary conditions, and contracted (50 % activation) for the model when the
/// FE reached it (Figure 4.6 B).
fn distribution(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let (bin, top, label, id) = if pennation {
        (2.0, 90.0, "pennation iii (°)", "ch4_fig4_6_pennation")
    } else {
        (5.0, 150.0, "3D fascicle length (mm)", "ch4_fig4_6_length")
    };
    let n = (top / bin) as usize;
    let mut chart = Chart::new(
        &format!("Figure 4.6 (reproduced): {label}, relaxed and contracted"),
        label,
        "tracts",
        (0.0, top),
        (0.0, 1.0),
    );
    let relaxed = |run: &RunResult| -> Vec<f64> {
        run.complete
            .iter()
            .filter_map(|t| {
                if pennation {
                    t.pa_mean_deg()
                } else {
                    Some(t.length_mm)
                }
            })
            .collect()
    };
    let mut series = vec![
        (
            "relaxed (as described)".to_string(),
            relaxed(&r.model.relaxed),
            BLUE,
        ),
        (
            "relaxed (zones; beyond the text)".to_string(),
            relaxed(&r.zones),
            ORANGE,
        ),
    ];
    if let Some(c) = &r.model.contracted {
        let values = if pennation {
            // 90° marks a tract whose end angles could not be formed; left out, as relaxed.
            let fe = r.model.contraction();
            fe.half_pa_deg.iter().flatten().copied().collect()
        } else {
            c.fascicles
                .iter()
                .map(|t| crate::tract::polyline_length(t))
                .collect()
        };
        let name = if r.model.is_calibrated() {
            "contracted 50 % (as described; calibrated FE)"
        } else {
            "contracted 50 % (as described)"
        };
        series.push((name.to_string(), values, BLACK));
    }
    let width = 1.0 / series.len() as f64;
    let mut csv = String::from("boundary,bin_start,bin_end,count\n");
    let mut ymax: f64 = 1.0;
    for (i, (name, values, color)) in series.iter().enumerate() {
        let offset = i as f64 * width;
        let mut counts = vec![0usize; n];
        for &v in values {
            let k = ((v / bin).floor().max(0.0) as usize).min(n - 1);
            counts[k] += 1;
        }
        for (k, c) in counts.iter().enumerate() {
            let e = k as f64 * bin;
            let _ = writeln!(csv, "{},{e},{},{c}", crate::plot::csv_field(name), e + bin);
            ymax = ymax.max(*c as f64);
            chart.marks.push(Mark::Rect {
                from: (e + offset * bin, 0.0),
                to: (e + (offset + width) * bin, *c as f64),
                color: *color,
                filled: true,
            });
        }
        chart.legend.push((name.clone(), *color));
    }
    chart.y_range = (0.0, ymax * 1.1);
    Ok(figure(
        &chart,
        id,
        &format!("{label} of the complete tracts: relaxed for both boundary conditions, and contracted at 50 % activation for the model (from the labelled calibration when table ch4.fe shows one; absent when no FE run reached it)."),
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}
