//! The chapter's figures: Figure 5.1 (per-fascicle 3D, curved 2D and linearized FL and PA at the
//! reference), Figure 5.3 (Eq. 7 error against % in FOV with its least-squares line), Figure 5.4B
//! (the map of differences from the reference), Figures 5.6-5.7 (paired per-location changes with
//! medians, once the contraction is computed) and Appendix 1 (a line drawing of each simulated
//! image: the fascicles' in-FOV parts, their linearized segments, the aponeurosis lines and the FOV
//! box). Each is an SVG with its plotted series as CSV.

use super::quantities::{eq7, paired_changes, visible};
use super::{LocationResult, Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::chapter::ChapterError;
use crate::plot::palette::{BLACK, BLUE, MID_GREY, ORANGE, SKY_BLUE, VERMILLION};
use crate::plot::{figure, Chart, Mark};
use crate::report::{Figure, Registry};
use crate::stats::ols;
use crate::ultrasound::StateMeasurement;
use crate::ultrasound::{bmode, drawing};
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
        fig5_3(r)?,
        fig5_4b(r, q, "relaxed")?,
    ];
    if r.contracted {
        out.push(fig5_4b(r, q, "contracted")?);
        out.push(paired(r, false)?);
        out.push(paired(r, true)?);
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

/// Figures 5.6 / 5.7: the paired per-location changes in mean linearized FL, with their medians.
fn paired(r: &Results, aponeurosis: bool) -> Result<Figure, ChapterError> {
    let (id, title, a, b) = if aponeurosis {
        (
            "ch5_fig5_7_aponeurosis",
            "Figure 5.7 (reproduced): ΔFL with relaxed against contracted aponeurosis lines",
            "relaxed lines",
            "contracted lines",
        )
    } else {
        (
            "ch5_fig5_6_tracking",
            "Figure 5.6 (reproduced): ΔFL by window against fascicle tracking",
            "window",
            "fascicle",
        )
    };
    let p = paired_changes(r, true, aponeurosis);
    let mut csv = String::from("location,a_dfl_mm,b_dfl_mm\n");
    let (mut lo, mut hi) = (-1.0f64, 1.0f64);
    let mut chart = Chart::new(
        title,
        "",
        "change in mean linearized FL (mm)",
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
    chart.legend.push(("median".into(), VERMILLION));
    chart.y_range = (lo - 2.0, hi + 2.0);
    make(
        &chart,
        id,
        "Each line joins one location's two changes; vermillion bars are the medians.",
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
