//! Chapter 4's figures: the tracts in the sagittal and frontal views (Figure 4.2D) for both
//! boundary conditions, and the relaxed fascicle-length and pennation distributions (Figure 4.6).

use super::{Results, COMMAND, INPUTS};
use crate::chapter::ChapterError;
use crate::mg_model::relaxed::RunResult;
use crate::plot::{colormap, figure, Chart, Colorbar, Mark, Rgb};
use crate::report::Figure;
use std::fmt::Write;

const RED: Rgb = (200, 40, 40);
const BLUE: Rgb = (40, 90, 200);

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
    ])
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
        &format!("Complete tracts ({what}), every {stride}th, coloured by 3D length."),
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

/// Histograms of the relaxed 3D length (5 mm bins) or pennation iii (2° bins), both boundary
/// conditions.
fn distribution(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let (bin, top, label, id) = if pennation {
        (2.0, 90.0, "pennation iii (°)", "ch4_fig4_6_pennation")
    } else {
        (5.0, 150.0, "3D fascicle length (mm)", "ch4_fig4_6_length")
    };
    let n = (top / bin) as usize;
    let mut chart = Chart::new(
        &format!("Figure 4.6 (reproduced): relaxed {label}"),
        label,
        "tracts",
        (0.0, top),
        (0.0, 1.0),
    );
    let mut csv = String::from("boundary,bin_start,bin_end,count\n");
    let mut ymax: f64 = 1.0;
    for (name, run, color, offset) in [
        ("as described", &r.model.relaxed, RED, 0.0),
        ("zones (beyond the text)", &r.zones, BLUE, 0.5),
    ] {
        let values: Vec<f64> = run
            .complete
            .iter()
            .filter_map(|t| {
                if pennation {
                    t.pa_mean_deg()
                } else {
                    Some(t.length_mm)
                }
            })
            .collect();
        let mut counts = vec![0usize; n];
        for v in values {
            let k = ((v / bin).floor().max(0.0) as usize).min(n - 1);
            counts[k] += 1;
        }
        for (k, c) in counts.iter().enumerate() {
            let e = k as f64 * bin;
            let _ = writeln!(csv, "{name},{e},{},{c}", e + bin);
            ymax = ymax.max(*c as f64);
            chart.marks.push(Mark::Rect {
                from: (e + offset * bin, 0.0),
                to: (e + (offset + 0.5) * bin, *c as f64),
                color,
                filled: true,
            });
        }
        chart.legend.push((name.to_string(), color));
    }
    chart.y_range = (0.0, ymax * 1.1);
    Ok(figure(
        &chart,
        id,
        &format!("Relaxed {label} of the complete tracts, both boundary conditions."),
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}
