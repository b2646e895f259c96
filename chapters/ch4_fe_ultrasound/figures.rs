//! Chapter 4's figures: the tracts in the sagittal and frontal views (Figure 4.2D) for both
//! boundary conditions, and the relaxed fascicle-length and pennation distributions (Figure 4.6).

use super::{Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::chapter::ChapterError;
use crate::geometry::mg::{MgSolid, Region};
use crate::mg_model::relaxed::RunResult;
use crate::plot::palette::{
    BAND, BLACK, BLUE, LIGHT_GREY, MID_GREY, NO_DATA, ORANGE, REDDISH_PURPLE, SKY_BLUE, VERMILLION,
};
use crate::plot::{colormap, figure, Chart, Colorbar, Mark, Oblique, Rgb};
use crate::report::Figure;
use nalgebra::Vector3;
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
        stiffness_strains(r)?,
        geometry_view(r)?,
        fibre_vectors_view(r)?,
        tracts_view(r, false)?,
        tracts_view(r, true)?,
        location_view(r)?,
    ])
}

/// The view of every 3D figure of the chapter: from posterior, medial and a little proximal.
const VIEW: Oblique = Oblique {
    azimuth_deg: -50.0,
    elevation_deg: 25.0,
};

/// The names of the model axes at the triad's tips.
const AXES: [&str; 3] = ["x lateral", "y posterior", "z proximal"];

/// The colours of a wireframe: muscle, superficial and deep aponeurosis.
type Wire = [Rgb; 3];
const WIRE_COLOURED: Wire = [LIGHT_GREY, REDDISH_PURPLE, BLUE];
const WIRE_GREY: Wire = [BAND, MID_GREY, MID_GREY];

/// The solid as a wireframe in [`VIEW`]: eleven cross-sections and five lines along each muscle
/// face, and the outline of each aponeurosis's outer face with five cross lines (all mapped from
/// parameter lines of `MgSolid::map`, so they lie on the solid's surfaces); no hidden lines are
/// removed. Appends `wire,<part>,x,y,z` rows to `csv`.
fn wireframe(solid: &MgSolid, colours: Wire, csv: &mut String) -> Vec<Mark> {
    let mut marks = Vec::new();
    let mut line = |part: &str, params: Vec<Vector3<f64>>, color: Rgb, width: u32| {
        let pts: Vec<[f64; 3]> = params
            .iter()
            .map(|p| {
                let q = solid.map(*p);
                [q.x, q.y, q.z]
            })
            .collect();
        for p in &pts {
            let _ = writeln!(csv, "wire,{part},{:.3},{:.3},{:.3},", p[0], p[1], p[2]);
        }
        marks.push(Mark::Polyline {
            points: pts.iter().map(|p| VIEW.project(*p)).collect(),
            color,
            width,
        });
    };
    let n = 48;
    let steps = |a: f64, b: f64| -> Vec<f64> {
        (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
    };
    let at = |lo: f64, hi: f64, t: f64| lo + (hi - lo) * t;
    if let Some(b) = solid.region_box(Region::Muscle) {
        let (u0, u1, v0, v1) = (b.lo.x, b.hi.x, b.lo.y, b.hi.y);
        for k in 0..=10 {
            let w = at(b.lo.z, b.hi.z, k as f64 / 10.0);
            let ring = rectangle_loop(n, (u0, u1), (v1, v0), |u, v| Vector3::new(u, v, w));
            line("muscle", ring, colours[0], 1);
        }
        for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let u = at(u0, u1, t);
            for v in [v0, v1] {
                let along = steps(b.lo.z, b.hi.z)
                    .into_iter()
                    .map(|w| Vector3::new(u, v, w))
                    .collect();
                line("muscle", along, colours[0], 1);
            }
        }
    }
    for (region, part, color) in [
        (
            Region::SuperficialApo,
            "superficial aponeurosis",
            colours[1],
        ),
        (Region::DeepApo, "deep aponeurosis", colours[2]),
    ] {
        let Some(b) = solid.region_box(region) else {
            continue;
        };
        let v = if region == Region::SuperficialApo {
            b.hi.y
        } else {
            b.lo.y
        };
        let (u0, u1, w0, w1) = (b.lo.x, b.hi.x, b.lo.z, b.hi.z);
        let edge = rectangle_loop(n, (u0, u1), (w0, w1), |u, w| Vector3::new(u, v, w));
        line(part, edge, color, 2);
        for k in 1..=5 {
            let w = at(w0, w1, k as f64 / 6.0);
            let cross = steps(u0, u1)
                .into_iter()
                .map(|u| Vector3::new(u, v, w))
                .collect();
            line(part, cross, color, 1);
        }
    }
    marks
}

/// The closed loop around the rectangle `[a0, a1] × [b0, b1]` in `n` segments a side: `a0 → a1`
/// at `b0`, `b0 → b1` at `a1`, back at `b1` and at `a0`, each parameter pair mapped by `point`.
fn rectangle_loop(
    n: usize,
    (a0, a1): (f64, f64),
    (b0, b1): (f64, f64),
    point: impl Fn(f64, f64) -> Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let side = |from: f64, to: f64| (0..=n).map(move |k| from + (to - from) * k as f64 / n as f64);
    side(a0, a1)
        .map(|a| point(a, b0))
        .chain(side(b0, b1).map(|b| point(a1, b)))
        .chain(side(a1, a0).map(|a| point(a, b1)))
        .chain(side(b1, b0).map(|b| point(a0, b)))
        .collect()
}

/// The page points of `marks`' polylines (to size a chart).
fn mark_points(marks: &[Mark]) -> Vec<(f64, f64)> {
    marks
        .iter()
        .flat_map(|m| match m {
            Mark::Polyline { points, .. } | Mark::Points { points, .. } => points.clone(),
            _ => Vec::new(),
        })
        .collect()
}

/// A chart in [`VIEW`] around `marks`, with the axis triad below the solid's lowest point.
fn view_chart(title: &str, marks: Vec<Mark>, width_px: u32) -> Chart {
    let pts = mark_points(&marks);
    let mut chart = VIEW.chart(title, &pts, 12.0, width_px);
    let length = 20.0;
    let tips: Vec<(f64, f64)> = (0..3)
        .map(|k| {
            let mut e = [0.0; 3];
            e[k] = length;
            VIEW.project(e)
        })
        .collect();
    let lo = |f: fn(&(f64, f64)) -> f64| tips.iter().map(f).fold(0.0, f64::min);
    let hi = |f: fn(&(f64, f64)) -> f64| tips.iter().map(f).fold(0.0, f64::max);
    let (min_dx, min_dy, max_dy) = (lo(|t| t.0), lo(|t| t.1), hi(|t| t.1));
    chart.y_range.0 -= max_dy - min_dy + 16.0;
    let (px, py) = (
        chart.x_range.0 + 8.0 - min_dx,
        chart.y_range.0 + 8.0 - min_dy,
    );
    // The model point [a, 0, c] that projects to (px, py).
    let (r, u) = (VIEW.project([1.0, 0.0, 0.0]), VIEW.project([0.0, 0.0, 1.0]));
    let det = r.0 * u.1 - r.1 * u.0;
    let a = (px * u.1 - py * u.0) / det;
    let c = (r.0 * py - r.1 * px) / det;
    chart.marks = marks;
    chart.marks.extend(VIEW.triad([a, 0.0, c], length, AXES));
    chart
}

fn wire_legend(chart: &mut Chart, colours: Wire) {
    chart
        .legend
        .push(("muscle surface lines".into(), colours[0]));
    if colours[1] == colours[2] {
        chart.legend.push(("aponeuroses".into(), colours[1]));
    } else {
        chart
            .legend
            .push(("superficial (proximal) aponeurosis".into(), colours[1]));
        chart
            .legend
            .push(("deep (distal) aponeurosis".into(), colours[2]));
    }
}

fn view_caption() -> String {
    format!(
        "Oblique orthographic view (azimuth {}°, elevation {}°: from posterior, medial and a little proximal; the triad gives the model axes, 20 mm each); the solid as lines on its surfaces mapped from the reconstruction's parameter lines, no hidden lines removed.",
        VIEW.azimuth_deg, VIEW.elevation_deg
    )
}

/// Figure 4.2 B: the reconstructed muscle and its two aponeuroses.
fn geometry_view(r: &Results) -> Result<Figure, ChapterError> {
    let mut csv = String::from("kind,part,x_mm,y_mm,z_mm,value\n");
    let marks = wireframe(&r.model.solid, WIRE_COLOURED, &mut csv);
    let mut chart = view_chart(
        "Figure 4.2 B (reproduced): muscle and aponeurosis geometry",
        marks,
        520,
    );
    wire_legend(&mut chart, WIRE_COLOURED);
    Ok(figure(
        &chart,
        "ch4_fig4_2b_geometry_view",
        &format!(
            "The reconstructed muscle volume and its superficial (proximal) and deep (distal) aponeurosis layers. {} The text lofts the MR segmentations (green contours) in CAD; no MR images are available, so this is the reconstruction of chapter 4's table ch4.table4_2a, and the contours drawn are its own cross-sections.",
            view_caption()
        ),
        csv,
        false,
        COMMAND,
        &[INPUTS, MODEL_INPUTS],
    )?)
}

/// Points every `spacing` mm of arc length along `points`, with the unit tangent there.
fn tangents(points: &[[f64; 3]], spacing: f64) -> Vec<([f64; 3], [f64; 3])> {
    let mut out = Vec::new();
    let mut next = 0.5 * spacing;
    let mut s = 0.0;
    for w in points.windows(2) {
        let d = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len <= 0.0 {
            continue;
        }
        while next <= s + len {
            let t = (next - s) / len;
            out.push((
                [w[0][0] + t * d[0], w[0][1] + t * d[1], w[0][2] + t * d[2]],
                [d[0] / len, d[1] / len, d[2] / len],
            ));
            next += spacing;
        }
        s += len;
    }
    out
}

/// Figure 4.2 C: the fibre directions in the muscle, as short segments along the tracts.
fn fibre_vectors_view(r: &Results) -> Result<Figure, ChapterError> {
    let mut csv = String::from("kind,part,x_mm,y_mm,z_mm,value\n");
    let mut marks = wireframe(&r.model.solid, WIRE_GREY, &mut csv);
    let run = &r.model.relaxed;
    let stride = (run.complete.len() / 60).max(1);
    let (spacing, half) = (12.0, 3.0);
    let mut n = 0;
    for (k, t) in run.complete.iter().enumerate().step_by(stride) {
        for (p, d) in tangents(&t.points, spacing) {
            let a = [p[0] - half * d[0], p[1] - half * d[1], p[2] - half * d[2]];
            let b = [p[0] + half * d[0], p[1] + half * d[1], p[2] + half * d[2]];
            let _ = writeln!(
                csv,
                "vector,{k},{:.3},{:.3},{:.3},{:.5} {:.5} {:.5}",
                p[0], p[1], p[2], d[0], d[1], d[2]
            );
            marks.push(Mark::Polyline {
                points: vec![VIEW.project(a), VIEW.project(b)],
                color: BLUE,
                width: 1,
            });
            marks.push(Mark::Points {
                points: vec![VIEW.project(b)],
                color: BLUE,
                size: 1,
            });
            n += 1;
        }
    }
    let mut chart = view_chart(
        "Figure 4.2 C (reproduced): fibre directions in the muscle, oblique view",
        marks,
        520,
    );
    wire_legend(&mut chart, WIRE_GREY);
    chart
        .legend
        .push(("fibre direction (6 mm, dot at the head)".into(), BLUE));
    Ok(figure(
        &chart,
        "ch4_fig4_2c_fibre_vectors_view",
        &format!(
            "{n} unit fibre directions of the Laplace field (the text's Laplacian flow), drawn as 6 mm segments every {spacing} mm along {} of the {} complete tracts (the field's streamlines, so each tangent is the field's direction there; origin to insertion, the dot at the head). The text draws one vector per mesh element, assigned by nearest neighbour; the per-element field is not kept in the results, so it is sampled along the tracts here. The aponeuroses' own fibre directions (the text: distally directed in each element) are not drawn. {}",
            run.complete.len().div_ceil(stride),
            run.complete.len(),
            view_caption()
        ),
        csv,
        false,
        COMMAND,
        &[INPUTS, MODEL_INPUTS],
    )?)
}

/// Figure 4.6 A (relaxed) or D (contracted, over the relaxed geometry): the physiological
/// (≤ 75 mm, ≤ 90°) tracts coloured by their 3D length.
fn tracts_view(r: &Results, contracted: bool) -> Result<Figure, ChapterError> {
    let run = &r.model.relaxed;
    let mask = super::physiological_mask(run, &r.model.inputs);
    let state = if contracted {
        r.model.contracted.as_ref()
    } else {
        None
    };
    let mut csv = String::from("kind,part,x_mm,y_mm,z_mm,value\n");
    let mut marks = wireframe(&r.model.solid, WIRE_GREY, &mut csv);
    let phys: Vec<usize> = (0..run.complete.len()).filter(|&k| mask[k]).collect();
    let stride = (phys.len() / 150).max(1);
    let top = 100.0;
    let mut drawn = 0;
    for &k in phys.iter().step_by(stride) {
        let pts: Vec<[f64; 3]> = match state {
            Some(s) => match s.fascicles.get(k) {
                Some(f) => f.iter().map(|p| [p.x, p.y, p.z]).collect(),
                None => continue,
            },
            None if contracted => continue,
            None => run.complete[k].points.clone(),
        };
        let length = crate::tract::polyline_length(
            &pts.iter()
                .map(|p| Vector3::new(p[0], p[1], p[2]))
                .collect::<Vec<_>>(),
        );
        for p in &pts {
            let _ = writeln!(
                csv,
                "tract,{k},{:.3},{:.3},{:.3},{length:.3}",
                p[0], p[1], p[2]
            );
        }
        marks.push(Mark::Polyline {
            points: pts.iter().map(|p| VIEW.project(*p)).collect(),
            color: colormap(length / top),
            width: 1,
        });
        drawn += 1;
    }
    let (panel, label, id) = if contracted {
        (
            "D",
            "at 50 % activation",
            "ch4_fig4_6d_tracts_contracted_view",
        )
    } else {
        ("A", "relaxed", "ch4_fig4_6a_tracts_relaxed_view")
    };
    let mut chart = view_chart(
        &format!("Figure 4.6 {panel} (reproduced): physiological tracts {label}"),
        marks,
        600,
    );
    chart.colorbar = Some(Colorbar {
        min: 0.0,
        max: top,
        label: "3D length (mm)".into(),
    });
    wire_legend(&mut chart, WIRE_GREY);
    let f = &r.model.inputs.filters;
    let which = format!(
        "the {} complete tracts of ≤ {} mm and ≤ {}° when relaxed (of {}){}",
        phys.len(),
        f.max_fl_mm,
        f.max_pa_deg,
        run.complete.len(),
        match stride {
            1 => String::new(),
            k => format!(", one in {k} drawn"),
        }
    );
    let caption = if contracted && state.is_none() {
        format!("No contracted state: the FE contraction did not reach 50 % activation (table ch4.fe), so no tract is drawn. {}", view_caption())
    } else if contracted {
        format!(
            "{which}, deformed to 50 % activation{} and coloured by their contracted 3D length (0-{top} mm), over the relaxed geometry, as the text overlays them to show how the fascicles moved; {drawn} drawn. {}",
            if r.model.is_calibrated() {
                " (the labelled calibration of table ch4.fe)"
            } else {
                ""
            },
            view_caption()
        )
    } else {
        format!(
            "{which}, coloured by their relaxed 3D length (0-{top} mm), in the relaxed geometry (the text draws it as a dotted volume). {}",
            view_caption()
        )
    };
    Ok(figure(
        &chart,
        id,
        &caption,
        csv,
        false,
        COMMAND,
        &[INPUTS, MODEL_INPUTS],
    )?)
}

/// Figure 4.10 A: where the simulated images are taken, the probe footprints on the superficial
/// face of the muscle.
fn location_view(r: &Results) -> Result<Figure, ChapterError> {
    let mut csv = String::from("kind,part,x_mm,y_mm,z_mm,value\n");
    let mut marks = wireframe(&r.model.solid, WIRE_COLOURED, &mut csv);
    let surface = &r.model.superficial;
    // The superficial-face height under (x, z): the nearest interface sample's y.
    let lift = |x: f64, z: f64| -> f64 {
        surface
            .iter()
            .min_by(|a, b| {
                let da = (a.x - x).powi(2) + (a.z - z).powi(2);
                let db = (b.x - x).powi(2) + (b.z - z).powi(2);
                da.total_cmp(&db)
            })
            .map_or(0.0, |p| p.y)
    };
    let mut legend = Vec::new();
    for (p, name, color) in [
        (&r.us[0], "centroid", ORANGE),
        (&r.us[1], "optimal location", VERMILLION),
    ] {
        let f = &p.pair.frame;
        let corner = |sa: f64, sc: f64| {
            f.centre + sa * f.half_length_mm * f.e_a + sc * f.half_width_mm * f.e_c
        };
        let k = 24;
        let mut ring = Vec::new();
        for (a0, c0, a1, c1) in [
            (-1.0, -1.0, 1.0, -1.0),
            (1.0, -1.0, 1.0, 1.0),
            (1.0, 1.0, -1.0, 1.0),
            (-1.0, 1.0, -1.0, -1.0),
        ] {
            for i in 0..k {
                let t = i as f64 / k as f64;
                let q = corner(a0 + (a1 - a0) * t, c0 + (c1 - c0) * t);
                ring.push([q.x, lift(q.x, q.z), q.z]);
            }
        }
        ring.push(ring[0]);
        let [ox, oz] = p.probe.offset_mm;
        let label = format!("probe at [{ox}, {oz}] ({name})");
        for q in &ring {
            let _ = writeln!(
                csv,
                "probe,{},{:.3},{:.3},{:.3},",
                crate::plot::csv_field(&label),
                q[0],
                q[1],
                q[2]
            );
        }
        let c = [f.centre.x, lift(f.centre.x, f.centre.z), f.centre.z];
        marks.push(Mark::Polyline {
            points: ring.iter().map(|q| VIEW.project(*q)).collect(),
            color,
            width: 3,
        });
        marks.push(Mark::Points {
            points: vec![VIEW.project(c)],
            color,
            size: 5,
        });
        legend.push((label, color));
    }
    let mut chart = view_chart(
        "Figure 4.10 A (reproduced): where the simulated images are taken",
        marks,
        520,
    );
    wire_legend(&mut chart, WIRE_COLOURED);
    chart.legend.extend(legend);
    Ok(figure(
        &chart,
        "ch4_fig4_10a_location_view",
        &format!(
            "The 60 × 15 mm probe footprints (outline; dot at the centre) at the optimal location [15, 5] (vermillion, the text's red dot) and at the centroid [0, 0] (orange), laid on the superficial face of the muscle (each outline point at the height of the nearest interface sample). The text shows only the red dot on its model. {}",
            view_caption()
        ),
        csv,
        false,
        COMMAND,
        &[INPUTS, MODEL_INPUTS],
    )?)
}

/// Figure 4.11: the mean fascicle strain (Equation 6) at [15, 5] against the aponeurosis Young's
/// modulus (log scale), for the 3D, 2D curved and linearized lengths: the text's window strains
/// as lines, the tracked ones (beyond the text) as thin lines (`stiffness::sweep`).
fn stiffness_strains(r: &Results) -> Result<Figure, ChapterError> {
    use super::stiffness::{MeanStrain, Strains, SweepPoint};
    let sweep = &r.stiffness;
    let mut sorted: Vec<&SweepPoint> = sweep.iter().collect();
    sorted.sort_by(|a, b| a.youngs_modulus_mpa.total_cmp(&b.youngs_modulus_mpa));
    let logs: Vec<f64> = sorted
        .iter()
        .map(|p| p.youngs_modulus_mpa.log10())
        .collect();
    let (x0, x1) = (
        logs.iter().copied().fold(1.0, f64::min).floor() - 0.3,
        logs.iter().copied().fold(5.0, f64::max).ceil() + 0.3,
    );
    let mut chart = Chart::new(
        "Figure 4.11 (reproduced): mean fascicle strain at [15, 5] against aponeurosis stiffness",
        "aponeurosis Young's modulus, log10 of E in MPa",
        "mean fascicle strain, Eq. 6 (%)",
        (x0, x1),
        (-1.0, 1.0),
    );
    let mut csv = String::from("youngs_modulus_mpa,reached_time");
    for prefix in ["", "tracked_"] {
        for (name, _) in Strains::default().named() {
            let _ = write!(
                csv,
                ",{prefix}strain_{name}_pct,{prefix}n_{name}_relaxed,{prefix}n_{name}_contracted"
            );
        }
    }
    csv.push('\n');
    let cell = |v: Option<MeanStrain>| match v {
        Some(m) => format!("{:.6},{},{}", 100.0 * m.strain, m.n_relaxed, m.n_contracted),
        None => ",,".into(),
    };
    for p in &sorted {
        let _ = write!(csv, "{},{}", p.youngs_modulus_mpa, p.reached_time);
        for strains in [&p.window, &p.tracked] {
            for (_, v) in strains.named() {
                let _ = write!(csv, ",{}", cell(v));
            }
        }
        csv.push('\n');
    }
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    let colours = [BLUE, SKY_BLUE, ORANGE];
    let labels = ["3D", "2D curved", "linearized"];
    for (tracked, width, size) in [(false, 2, 4), (true, 1, 2)] {
        for (k, (colour, label)) in colours.into_iter().zip(labels).enumerate() {
            let pts: Vec<(f64, f64)> = sorted
                .iter()
                .zip(&logs)
                .filter_map(|(p, x)| {
                    let strains = if tracked { &p.tracked } else { &p.window };
                    strains.named()[k].1.map(|m| (*x, 100.0 * m.strain))
                })
                .collect();
            for (_, y) in &pts {
                lo = lo.min(*y);
                hi = hi.max(*y);
            }
            chart.marks.push(Mark::Polyline {
                points: pts.clone(),
                color: colour,
                width,
            });
            chart.marks.push(Mark::Points {
                points: pts,
                color: colour,
                size,
            });
            let name = if tracked {
                format!("{label}, tracked (beyond the text)")
            } else {
                label.to_string()
            };
            chart.legend.push((name, colour));
        }
    }
    chart.marks.push(Mark::Polyline {
        points: vec![(x0, 0.0), (x1, 0.0)],
        color: LIGHT_GREY,
        width: 1,
    });
    let span = (hi - lo).max(1.0);
    chart.y_range = (lo - 0.12 * span, hi + 0.12 * span);
    let original = r.model.inputs.fe.aponeurosis.youngs_modulus_mpa;
    let caption = if sweep.is_empty() {
        chart.marks.push(Mark::Text {
            at: (x0 + 0.2, 0.0),
            text: "not run: the base contraction did not reach 50 % activation".into(),
            color: BLACK,
        });
        "The sweep is not run: the base contraction did not reach 50 % activation (chapter 4's table ch4.fe).".to_string()
    } else {
        let unreached: Vec<String> = sorted
            .iter()
            .filter(|p| p.window.three_d.is_none())
            .map(|p| {
                format!(
                    "{} MPa (FE time reached {})",
                    p.youngs_modulus_mpa, p.reached_time
                )
            })
            .collect();
        let unreached = if unreached.is_empty() {
            String::new()
        } else {
            format!(
                " No strain, so no point: {}, short of the evaluation activation.",
                unreached.join(", ")
            )
        };
        let counts = sorted
            .iter()
            .find(|p| p.youngs_modulus_mpa == original)
            .and_then(|p| p.window.three_d)
            .map_or(String::new(), |m| {
                format!(
                    " (at {original} MPa {} relaxed and {} contracted fascicles)",
                    m.n_relaxed, m.n_contracted
                )
            });
        format!(
            "Mean strain at 50 % activation{} for the {} moduli of table ch4.stiffness ({original} MPa is the model's own). Thick lines: the text's definition (§4.5), Eq. 6 on each state's mean length over the fascicles of ≤ 75 mm relaxed length in that state's FOV{counts}, not the same fascicles in the two states. Thin lines, beyond the text: the mean of each relaxed in-FOV fascicle's own strain, followed into the contracted image. The text's colours are blue, red and green; here blue, sky blue and orange. The text also plots the mean lengths; table ch4.stiffness gives the strains, so only they are drawn.{unreached}",
            if r.model.is_calibrated() {
                ", on the labelled calibration's muscle"
            } else {
                ""
            },
            sorted.len()
        )
    };
    Ok(figure(
        &chart,
        "ch4_fig4_11_stiffness_strain",
        &caption,
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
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
