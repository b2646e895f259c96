//! The chapter's figures: Figure 5.1 (per-fascicle 3D, curved 2D and linearized FL and PA at the
//! reference), Figure 5.3 (Eq. 7 error against % in FOV with its least-squares line), Figure 5.4B
//! (the map of differences from the reference), Figures 5.6-5.7 (paired per-location changes with
//! medians, once the contraction is computed) and Appendix 1 (a line drawing of each simulated
//! image: the fascicles' in-FOV parts, their linearized segments, the aponeurosis lines and the FOV
//! box). Each is an SVG with its plotted series as CSV.

use super::quantities::{eq7, paired_changes, visible};
use super::{LocationResult, Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::chapter::ChapterError;
use crate::plot::palette::{BLACK, BLUE, LIGHT_GREY, MID_GREY, ORANGE, SKY_BLUE, VERMILLION};
use crate::plot::{figure, grouped_bars, BarSeries, Chart, Mark};
use crate::report::{Figure, Registry};
use crate::stats::{ols, Summary};
use crate::ultrasound::{bmode, drawing};
use crate::ultrasound::{Change, MethodTable, StateMeasurement, StateRow};
use std::fmt::Write;

fn make(chart: &Chart, id: &str, caption: &str, csv: String) -> Result<Figure, ChapterError> {
    Ok(figure(
        chart,
        id,
        caption,
        csv,
        false,
        COMMAND,
        &[INPUTS, MODEL_INPUTS],
    )?)
}

pub fn all(r: &Results, q: &Registry) -> Result<Vec<Figure>, ChapterError> {
    let mut out = vec![
        fig5_1(r, false)?,
        fig5_1(r, true)?,
        fig5_1_means(r, false)?,
        fig5_1_means(r, true)?,
        fig5_3(r)?,
        fig5_4b(r, q, "relaxed")?,
    ];
    if r.contracted {
        out.push(fig5_4b(r, q, "contracted")?);
        out.push(fig5_2(r, false)?);
        out.push(fig5_2(r, true)?);
        out.push(fig5_5(r, false)?);
        out.push(fig5_5(r, true)?);
        for aponeurosis in [false, true] {
            out.push(paired(r, q, aponeurosis, true)?);
            out.push(paired(r, q, aponeurosis, false)?);
        }
    }
    for (l, why) in &r.failed {
        out.push(appendix1_not_imaged(r, l, why)?);
    }
    for l in &r.locations {
        out.push(appendix1(l, false)?);
        if r.contracted {
            out.push(appendix1(l, true)?);
        }
    }
    Ok(out)
}

/// Figure 5.1 A (lengths) or C (angles): each fascicle in the FOV at the reference.
fn fig5_1(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let refl = r.reference();
    let vis = visible(&refl.reused.table.relaxed_records);
    let (what, unit, id) = if pennation {
        ("pennation angle", "°", "ch5_fig5_1c_pennation")
    } else {
        ("fascicle length", "mm", "ch5_fig5_1a_length")
    };
    let mut csv = String::from(if pennation {
        "fascicle,fraction_in_fov,pa3d_deg,palin_deg\n"
    } else {
        "fascicle,fraction_in_fov,fl3d_mm,fl_curved_mm,fllin_mm\n"
    });
    let mut s3 = Vec::new();
    let mut s2 = Vec::new();
    let mut sl = Vec::new();
    let mut top: f64 = 1.0;
    for (k, f) in vis.iter().enumerate() {
        let x = k as f64 + 1.0;
        if pennation {
            let (a, b) = (
                f.pennation_3d_rad.to_degrees(),
                f.linearized_pennation_rad.unwrap_or(f64::NAN).to_degrees(),
            );
            let _ = writeln!(csv, "{},{:.6},{a:.6},{b:.6}", f.id, f.fraction_in_fov);
            s3.push((x, a));
            sl.push((x, b));
            top = top.max(a).max(b);
        } else {
            let (a, c, b) = (
                f.length_3d_mm,
                f.curved_length_2d_mm,
                f.linearized_length_mm.unwrap_or(f64::NAN),
            );
            let _ = writeln!(
                csv,
                "{},{:.6},{a:.6},{c:.6},{b:.6}",
                f.id, f.fraction_in_fov
            );
            s3.push((x, a));
            s2.push((x, c));
            sl.push((x, b));
            top = top.max(a).max(b).max(c);
        }
    }
    let mut chart = Chart::new(
        &format!(
            "Figure 5.1 (reproduced): relaxed {what} of each fascicle at {}",
            refl.location.bracket()
        ),
        "fascicle (in the FOV, in model order)",
        &format!("{what} ({unit})"),
        (0.0, vis.len() as f64 + 1.0),
        (0.0, top * 1.15),
    );
    chart.marks.push(Mark::Points {
        points: s3,
        color: BLUE,
        size: 4,
    });
    chart.legend.push(("3D".into(), BLUE));
    if !pennation {
        chart.marks.push(Mark::Points {
            points: s2,
            color: SKY_BLUE,
            size: 3,
        });
        chart.legend.push(("2D curved".into(), SKY_BLUE));
    }
    chart.marks.push(Mark::Points {
        points: sl,
        color: ORANGE,
        size: 3,
    });
    chart.legend.push(("linearized".into(), ORANGE));
    make(
        &chart,
        id,
        &format!("Relaxed {what} of the {} fascicles in the FOV at the reference location (3D, 2D curved and linearized).", vis.len()),
        csv,
    )
}

/// `(mean, SD)` of a summary, in degrees for an angle; no SD for a single fascicle.
fn mean_sd(s: &Option<Summary>, angle: bool) -> Option<(f64, Option<f64>)> {
    let f = |x: f64| if angle { x.to_degrees() } else { x };
    s.map(|s| (f(s.mean), s.sd.map(f)))
}

/// The bars of a chart that have no value, as a clause for its caption ("" when none).
fn missing_note(categories: &[String], series: &[BarSeries]) -> String {
    let mut gaps = Vec::new();
    for (label, _, values) in series {
        for (k, v) in values.iter().enumerate() {
            if v.is_none() {
                gaps.push(format!("{label} at {}", categories[k]));
            }
        }
    }
    if gaps.is_empty() {
        String::new()
    } else {
        format!(" No bar (no fascicle in that set): {}.", gaps.join("; "))
    }
}

/// A note written in each group of a bar chart that has no bar at all: `note(k)` for category
/// `k`, just above the zero line.
fn mark_empty_groups(chart: &mut Chart, series: &[BarSeries], note: impl Fn(usize) -> String) {
    let n = series.first().map_or(0, |s| s.2.len());
    let span = chart.y_range.1 - chart.y_range.0;
    for k in 0..n {
        if series.iter().all(|s| s.2[k].is_none()) {
            chart.marks.push(Mark::Text {
                at: (k as f64 - 0.38, 0.1 * span),
                text: note(k),
                color: BLACK,
            });
        }
    }
}

/// Figure 5.1 B (lengths) or D (angles): the relaxed 3D and linearized means ± SD at the
/// reference, over all fascicles in the FOV and over the ≥ 75 % present set (Table 5's rows).
fn fig5_1_means(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let refl = r.reference();
    let t = &refl.reused.table;
    let (what, unit, id, panel) = if pennation {
        ("pennation angle", "°", "ch5_fig5_1d_mean_pennation", "D")
    } else {
        ("fascicle length", "mm", "ch5_fig5_1b_mean_length", "B")
    };
    let pick = |row: &StateRow| {
        if pennation {
            vec![
                mean_sd(&row.all_pennation_rad, true),
                mean_sd(&row.pennation_rad, true),
            ]
        } else {
            vec![
                mean_sd(&row.all_length_mm, false),
                mean_sd(&row.length_mm, false),
            ]
        }
    };
    let categories = vec![
        "all fascicles in the FOV".to_string(),
        "≥ 75 % present".to_string(),
    ];
    let series: Vec<BarSeries> = vec![
        ("3D".into(), BLUE, pick(&t.three_d.relaxed)),
        ("linearized".into(), ORANGE, pick(&t.linearized.relaxed)),
    ];
    let (mut chart, csv) = grouped_bars(
        &format!(
            "Figure 5.1 {panel} (reproduced): relaxed mean {what} at {}, 3D and linearized",
            refl.location.bracket()
        ),
        &format!("mean ± SD {what} ({unit})"),
        &categories,
        &series,
    );
    mark_empty_groups(&mut chart, &series, |_| "no fascicle in this set".into());
    let lin = &t.linearized.relaxed;
    make(
        &chart,
        id,
        &format!(
            "Relaxed mean ± SD (whiskers; none for a single fascicle) of the 3D and linearized {what} at the reference location, over all fascicles in the FOV ({} 3D, {} linearized) and over the ≥ 75 % present ({} 3D, {} linearized; the rows of table ch5.table5). The text draws the two sets as solid and striped bars of one colour per method; here they are two groups.{}",
            t.three_d.relaxed.n_in_fov,
            lin.n_in_fov,
            t.three_d.relaxed.n_present,
            lin.n_present,
            missing_note(&categories, &series)
        ),
        csv,
    )
}

/// Figure 5.2 A (lengths) or B (angles): the change with contraction of the 3D and linearized
/// means at the reference, over all fascicles in the FOV and over the ≥ 75 % present sets.
fn fig5_2(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let refl = r.reference();
    let t = &refl.reused.table;
    let (what, unit, id, panel) = if pennation {
        ("pennation angle", "°", "ch5_fig5_2b_change_pennation", "B")
    } else {
        ("fascicle length", "mm", "ch5_fig5_2a_change_length", "A")
    };
    let pick = |m: &MethodTable| {
        [&m.all_window_change, &m.window_change]
            .iter()
            .map(|c: &&Change| {
                if pennation {
                    c.pennation_rad.map(f64::to_degrees)
                } else {
                    c.length_mm
                }
                .map(|v| (v, None))
            })
            .collect::<Vec<_>>()
    };
    let categories = vec![
        "all fascicles in the FOV".to_string(),
        "≥ 75 % present".to_string(),
    ];
    let series: Vec<BarSeries> = vec![
        ("3D".into(), BLUE, pick(&t.three_d)),
        ("linearized".into(), ORANGE, pick(&t.linearized)),
    ];
    let (mut chart, csv) = grouped_bars(
        &format!(
            "Figure 5.2 {panel} (reproduced): change in mean {what} with contraction at {}",
            refl.location.bracket()
        ),
        &format!("contracted − relaxed mean ({unit})"),
        &categories,
        &series,
    );
    mark_empty_groups(&mut chart, &series, |_| "no fascicle in this set".into());
    let lin = &t.linearized;
    make(
        &chart,
        id,
        &format!(
            "Change in the mean 3D and linearized {what} from relaxed to contracted (50 % activation{}) at the reference location, window tracking: each state's own set, all fascicles in the FOV (linearized: {} relaxed, {} contracted) or the ≥ 75 % present (linearized: {} relaxed, {} contracted; the 3D sets can differ by the fascicles that are not linearized). The text's solid and striped bars are two groups here; the text's colours (blue 3D, green linearized) are the report's blue and orange.{}",
            if r.model.is_calibrated() {
                "; the labelled calibration of chapter 4"
            } else {
                ""
            },
            lin.relaxed.n_in_fov,
            lin.contracted.n_in_fov,
            lin.relaxed.n_present,
            lin.contracted.n_present,
            missing_note(&categories, &series)
        ),
        csv,
    )
}

/// Figure 5.5 B/D (lengths) or C/E (angles): the change with contraction of the mean linearized
/// value at every location, over the ≥ 75 % present sets (B, C) and all fascicles in the FOV (D,
/// E), one group per location.
fn fig5_5(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let (what, unit, id, panels) = if pennation {
        (
            "pennation angle",
            "°",
            "ch5_fig5_5_change_pennation",
            "C, E",
        )
    } else {
        ("fascicle length", "mm", "ch5_fig5_5_change_length", "B, D")
    };
    let pick = |c: &Change| {
        if pennation {
            c.pennation_rad.map(f64::to_degrees)
        } else {
            c.length_mm
        }
        .map(|v| (v, None))
    };
    let all = r.all_locations();
    let mut categories = Vec::new();
    let (mut present, mut any) = (Vec::new(), Vec::new());
    for loc in &all {
        let short = if *loc == r.inputs.reference {
            "ref"
        } else {
            loc.label.as_str()
        };
        categories.push(format!("{short} {}", loc.bracket()));
        let imaged = r.locations.iter().find(|l| l.location == *loc);
        present.push(imaged.and_then(|l| pick(&l.reused.table.linearized.window_change)));
        any.push(imaged.and_then(|l| pick(&l.reused.table.linearized.all_window_change)));
    }
    let series: Vec<BarSeries> = vec![
        ("≥ 75 % present (B, C)".into(), BLUE, present),
        ("all fascicles in the FOV (D, E)".into(), ORANGE, any),
    ];
    let (mut chart, csv) = grouped_bars(
        &format!("Figure 5.5 {panels} (reproduced): change in mean linearized {what} by location"),
        &format!("contracted − relaxed mean ({unit})"),
        &categories,
        &series,
    );
    chart.width_px = 960;
    mark_empty_groups(&mut chart, &series, |k| {
        if r.failed.iter().any(|(l, _)| *l == all[k]) {
            "no image".into()
        } else {
            "none".into()
        }
    });
    let not_imaged: Vec<String> = r
        .failed
        .iter()
        .map(|(l, _)| format!("{} {}", l.label, l.bracket()))
        .collect();
    let imaged_gaps: Vec<BarSeries> = series
        .iter()
        .map(|(label, color, values)| {
            let v = values
                .iter()
                .zip(&all)
                .map(|(v, loc)| {
                    if r.failed.iter().any(|(l, _)| l == loc) {
                        Some((0.0, None))
                    } else {
                        *v
                    }
                })
                .collect();
            (label.clone(), *color, v)
        })
        .collect();
    make(
        &chart,
        id,
        &format!(
            "Change in the mean linearized {what} from relaxed to contracted (window tracking) at the reference and locations A-I, over each state's ≥ 75 % present set (the text's panels {}) and over all fascicles in the FOV (panels {}), on one axis here where the text draws four panels with their own scales; the text colours the bars by location as on its panel A map (Figure 5.4B shows the locations).{}{}",
            if pennation { "C" } else { "B" },
            if pennation { "E" } else { "D" },
            if not_imaged.is_empty() {
                String::new()
            } else {
                format!(
                    " No image at {} (the reconstructed superficial aponeurosis does not reach under the probe there; the text images it), so no bars.",
                    not_imaged.join(", ")
                )
            },
            missing_note(&categories, &imaged_gaps)
        ),
        csv,
    )
}

/// Figure 5.3: Eq. 7 error against the percentage of the fascicle in the FOV, with the OLS line.
fn fig5_3(r: &Results) -> Result<Figure, ChapterError> {
    let refl = r.reference();
    let vis = visible(&refl.reused.table.relaxed_records);
    let mut csv = String::from("fascicle,pct_in_fov,fl_error_pct\n");
    let mut pts = Vec::new();
    for f in &vis {
        if let Some(e) = eq7(f) {
            let x = 100.0 * f.fraction_in_fov;
            let _ = writeln!(csv, "{},{x:.6},{e:.6}", f.id);
            pts.push((x, e));
        }
    }
    let ymax = pts.iter().map(|p| p.1).fold(1.0, f64::max) * 1.15;
    let mut chart = Chart::new(
        "Figure 5.3 (reproduced): FL error (Eq. 7) against % of the fascicle in the FOV",
        "fascicle in the FOV (%)",
        "linearized FL error (%)",
        (0.0, 100.0),
        (0.0, ymax),
    );
    let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
    if let Ok(fit) = ols(&x, &y) {
        chart.marks.push(Mark::Polyline {
            points: vec![
                (0.0, fit.intercept),
                (100.0, fit.intercept + 100.0 * fit.slope),
            ],
            color: MID_GREY,
            width: 2,
        });
        chart.legend.push((
            format!(
                "OLS: slope {:.3} %/%, r {:.3}, p {:.3}",
                fit.slope, fit.r, fit.p_slope
            ),
            MID_GREY,
        ));
    }
    chart.marks.push(Mark::Points {
        points: pts,
        color: BLUE,
        size: 4,
    });
    make(
        &chart,
        "ch5_fig5_3_error_vs_fov",
        "Each point is a fascicle in the FOV at the reference location.",
        csv,
    )
}

/// Figure 5.4B: at each location (x, z), the sign of the FL and PA differences from the
/// reference, a filled dot where within 1 SD.
fn fig5_4b(r: &Results, q: &Registry, st: &str) -> Result<Figure, ChapterError> {
    let mut chart = Chart::new(
        &format!("Figure 5.4B (reproduced): {st} linearized FL | PA minus the reference"),
        "x, mediolateral (mm, + lateral)",
        "z, proximodistal (mm, + proximal)",
        (-30.0, 30.0),
        (-45.0, 45.0),
    );
    chart.equal_aspect = true;
    let mut csv = String::from("location,x_mm,z_mm,dfl_mm,fl_within_sd,dpa_deg,pa_within_sd\n");
    let refl = r.reference();
    chart.marks.push(Mark::Points {
        points: vec![(refl.location.offset_mm[0], refl.location.offset_mm[1])],
        color: VERMILLION,
        size: 6,
    });
    chart.legend.push(("reference".into(), VERMILLION));
    for l in r.others() {
        let [x, z] = l.location.offset_mm;
        let v = |k: &str| q.value(&format!("ch5.fig54.{}.{st}.{k}", l.key));
        let (dfl, wfl, dpa, wpa) = (
            v("dfl_mm"),
            v("fl_within_sd"),
            v("dpa_deg"),
            v("pa_within_sd"),
        );
        let _ = writeln!(
            csv,
            "{},{x},{z},{},{},{},{}",
            l.location.label,
            opt(dfl),
            opt(wfl),
            opt(dpa),
            opt(wpa)
        );
        let sign = |d: Option<f64>| match d {
            Some(d) if d < 0.0 => "−",
            Some(_) => "+",
            None => "·",
        };
        let text = format!("{} {}|{}", l.location.label, sign(dfl), sign(dpa));
        chart.marks.push(Mark::Text {
            at: (x + 1.5, z + 1.5),
            text,
            color: BLACK,
        });
        let filled = wfl == Some(1.0) || wpa == Some(1.0);
        chart.marks.push(Mark::Points {
            points: vec![(x, z)],
            color: if filled { BLACK } else { MID_GREY },
            size: if filled { 5 } else { 2 },
        });
    }
    chart.legend.push(("within 1 SD (FL or PA)".into(), BLACK));
    make(
        &chart,
        &format!("ch5_fig5_4b_map_{st}"),
        "Signs of the FL | PA differences of the ≥ 75 % linearized means from the reference's; large dark dots: within 1 SD of the reference.",
        csv,
    )
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.6}")).unwrap_or_default()
}

/// Figures 5.6 / 5.7 B (FL) and C (PA): the paired per-location changes in the mean linearized
/// FL or PA, with their medians and the Wilcoxon test of the pairs.
fn paired(r: &Results, q: &Registry, aponeurosis: bool, fl: bool) -> Result<Figure, ChapterError> {
    let (fig, group, what, a, b) = if aponeurosis {
        (
            "5.7",
            "aponeurosis",
            "with relaxed against contracted aponeurosis lines",
            "relaxed lines",
            "contracted lines",
        )
    } else {
        (
            "5.6",
            "tracking",
            "by window against fascicle tracking",
            "window",
            "fascicle",
        )
    };
    let (panel, quantity, unit, key) = if fl {
        ("B", "ΔFL", "mm", "fl")
    } else {
        ("C", "ΔPA", "°", "pa")
    };
    let id = match (aponeurosis, fl) {
        (false, true) => "ch5_fig5_6_tracking".to_string(),
        (true, true) => "ch5_fig5_7_aponeurosis".to_string(),
        (false, false) => "ch5_fig5_6_tracking_pennation".to_string(),
        (true, false) => "ch5_fig5_7_aponeurosis_pennation".to_string(),
    };
    let p = paired_changes(r, fl, aponeurosis);
    let mut csv = String::from(if fl {
        "location,a_dfl_mm,b_dfl_mm\n"
    } else {
        "location,a_dpa_deg,b_dpa_deg\n"
    });
    let (mut lo, mut hi) = (-1.0f64, 1.0f64);
    let mut chart = Chart::new(
        &format!("Figure {fig} {panel} (reproduced): {quantity} {what}"),
        "",
        &format!(
            "change in mean linearized {} ({unit})",
            if fl { "FL" } else { "PA" }
        ),
        (-0.5, 1.5),
        (-1.0, 1.0),
    );
    chart.x_categories = vec![a.into(), b.into()];
    for (label, x, y) in &p {
        let _ = writeln!(csv, "{label},{x:.6},{y:.6}");
        lo = lo.min(*x).min(*y);
        hi = hi.max(*x).max(*y);
        chart.marks.push(Mark::Polyline {
            points: vec![(0.0, *x), (1.0, *y)],
            color: MID_GREY,
            width: 1,
        });
        chart.marks.push(Mark::Points {
            points: vec![(0.0, *x), (1.0, *y)],
            color: BLUE,
            size: 4,
        });
        chart.marks.push(Mark::Text {
            at: (1.06, *y),
            text: label.clone(),
            color: BLACK,
        });
    }
    for (k, vals) in [
        p.iter().map(|t| t.1).collect::<Vec<_>>(),
        p.iter().map(|t| t.2).collect(),
    ]
    .iter()
    .enumerate()
    {
        if let Ok(s) = crate::stats::summary(vals) {
            let x = k as f64;
            chart.marks.push(Mark::Polyline {
                points: vec![(x - 0.2, s.median), (x + 0.2, s.median)],
                color: VERMILLION,
                width: 3,
            });
        }
    }
    chart
        .legend
        .push(("location (label beside it)".into(), BLUE));
    chart.legend.push(("median".into(), VERMILLION));
    let w = |k: &str| q.value(&format!("ch5.wilcoxon.{group}.{key}.{k}"));
    let test = match (w("p"), w("n")) {
        (Some(pv), Some(n)) => {
            let entry = format!("Wilcoxon signed-rank: p = {pv:.3}, n = {n:.0}");
            chart.legend.push((entry.clone(), MID_GREY));
            format!(" {entry} (non-zero pairs; table ch5.wilcoxon).")
        }
        _ => " No Wilcoxon test (too few pairs).".into(),
    };
    let span = (hi - lo).max(1.0);
    chart.y_range = (lo - 0.1 * span, hi + 0.1 * span);
    make(
        &chart,
        &id,
        &format!(
            "Each line joins one location's two changes (the {} locations where both exist); vermillion bars are the medians.{test} The text colours each location as on its panel A map and marks the test \"ns\"; here the points are labelled with the location's letter instead, and no map is drawn (Figure 5.4B shows the locations).",
            p.len()
        ),
        csv,
    )
}

/// Appendix 1: the simulated image at one location and state as a line drawing, the ≥ 75 %
/// present fascicles marked (as Figures 4.8-4.9), with the B-mode-like frame of the same window as
/// its PNG.
fn appendix1(l: &LocationResult, contracted: bool) -> Result<Figure, ChapterError> {
    let st = if contracted { "contracted" } else { "relaxed" };
    let (m, records): (&StateMeasurement, _) = if contracted {
        (
            &l.reused.pair.contracted,
            &l.reused.table.contracted_records,
        )
    } else {
        (&l.reused.pair.relaxed, &l.reused.table.relaxed_records)
    };
    let marked: Vec<usize> = records.iter().filter(|f| f.present).map(|f| f.id).collect();
    let (chart, csv) = drawing::draw_image(
        &format!(
            "Appendix 1 (reproduced): {} {}, {st}",
            l.location.label,
            l.location.bracket()
        ),
        &l.reused.pair,
        m,
        &marked,
    );
    let mut fig = make(
        &chart,
        &format!("ch5_app1_{}_{st}", l.key),
        &format!("Simulated image at {} ({st}). {} Marked: the ≥ 75 % present fascicles. The PNG beside it is a B-mode-like rendering of the same window (an illustration).", l.location.bracket(), drawing::key()),
        csv,
    )?;
    fig.png = Some(bmode_png(l, m)?);
    Ok(fig)
}

/// Appendix 1 at a location this model cannot image: the probe footprint there against the
/// relaxed muscle-interface samples the aponeurosis lines are fitted through (frontal plane),
/// with the footprints of the imaged locations for context.
fn appendix1_not_imaged(
    r: &Results,
    loc: &super::inputs::Location,
    why: &str,
) -> Result<Figure, ChapterError> {
    let m = &r.model;
    let mut csv = String::from("kind,label,x_mm,z_mm\n");
    let mut chart = Chart::new(
        &format!(
            "Appendix 1 (reproduced): {} {}, not imaged in this model",
            loc.label,
            loc.bracket()
        ),
        "x, mediolateral (mm, + lateral)",
        "z, proximodistal (mm, + proximal)",
        (-1.0, 1.0),
        (-1.0, 1.0),
    );
    chart.equal_aspect = true;
    chart.width_px = 560;
    let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (kind, samples, color) in [
        ("deep interface", &m.deep, LIGHT_GREY),
        ("superficial interface", &m.superficial, BLACK),
    ] {
        // One sample per 3 mm cell of the frontal plane (the samples are far denser).
        let mut seen = std::collections::BTreeSet::new();
        let pts: Vec<(f64, f64)> = samples
            .iter()
            .map(|p| (p.x, p.z))
            .filter(|(x, z)| seen.insert(((x / 3.0).floor() as i64, (z / 3.0).floor() as i64)))
            .collect();
        for (x, z) in &pts {
            let _ = writeln!(csv, "{kind},,{x:.3},{z:.3}");
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            z0 = z0.min(*z);
            z1 = z1.max(*z);
        }
        chart.marks.push(Mark::Points {
            points: pts,
            color,
            size: 1,
        });
        chart.legend.push((
            format!("{kind} samples (relaxed; one per 3 mm cell)"),
            color,
        ));
    }
    let footprint = |offset: [f64; 2]| -> Option<Vec<(f64, f64)>> {
        let f = crate::ultrasound::ProbeFrame::new(&m.probe_at(offset), m.reference).ok()?;
        let c = |a: f64, b: f64| {
            let p = f.centre + a * f.half_length_mm * f.e_a + b * f.half_width_mm * f.e_c;
            (p.x, p.z)
        };
        Some(vec![
            c(-1.0, -1.0),
            c(1.0, -1.0),
            c(1.0, 1.0),
            c(-1.0, 1.0),
            c(-1.0, -1.0),
        ])
    };
    for l in &r.locations {
        if let Some(pts) = footprint(l.location.offset_mm) {
            for (x, z) in &pts {
                let _ = writeln!(csv, "imaged footprint,{},{x:.3},{z:.3}", l.location.label);
            }
            chart.marks.push(Mark::Polyline {
                points: pts,
                color: SKY_BLUE,
                width: 1,
            });
        }
    }
    chart
        .legend
        .push(("probe footprints of the imaged locations".into(), SKY_BLUE));
    if let Some(pts) = footprint(loc.offset_mm) {
        for (x, z) in &pts {
            let _ = writeln!(csv, "footprint,{},{x:.3},{z:.3}", loc.label);
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            z0 = z0.min(*z);
            z1 = z1.max(*z);
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: VERMILLION,
            width: 3,
        });
        chart.legend.push((
            format!("probe footprint at {} {}", loc.label, loc.bracket()),
            VERMILLION,
        ));
    }
    if x0 <= x1 {
        chart.x_range = (x0 - 10.0, x1 + 10.0);
        chart.y_range = (z0 - 10.0, z1 + 10.0);
    }
    make(
        &chart,
        &format!("ch5_app1_{}_not_imaged", loc.key()),
        &format!(
            "The text images location {} {} (Appendix 2 prints its numbers; the images of its Appendix 1 are not in the available text). This model has no image there: {why}. Drawn instead, in the frontal plane, is why: the 60 × 15 mm probe footprint at {} (vermillion) against the relaxed superficial-interface samples the aponeurosis lines are fitted through (black; the reconstructed superficial aponeurosis tapers distally and its interface does not reach under this footprint) and the deep-interface samples (grey), with the footprints of the imaged locations (sky blue). No image is invented for it.",
            loc.label,
            loc.bracket(),
            loc.bracket()
        ),
        csv,
    )
}

/// The B-mode-like raster of one image (`crate::ultrasound::bmode`) over the line drawing's window.
fn bmode_png(l: &LocationResult, m: &StateMeasurement) -> Result<Vec<u8>, ChapterError> {
    let curved: Vec<_> = m.fascicles.iter().map(|f| f.curved.clone()).collect();
    let window = drawing::window(&l.reused.pair);
    let mut scene = bmode::Scene::from_probe_image(
        &l.reused.probe,
        &m.lines,
        &curved,
        drawing::FACE_ABOVE_SUPERFICIAL_MM,
        window.depth_mm,
    );
    scene.window = window;
    let image = bmode::render(&scene, &bmode::BmodeOptions::default())
        .map_err(|e| ChapterError::compute("ch5/appendix1_bmode", e))?;
    Ok(image.to_png())
}
