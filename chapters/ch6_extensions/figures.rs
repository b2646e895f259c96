//! Chapter 6's figures: maps (site × angle) and curves (against the angle) of the rotation and
//! tilt sweeps, the alignment and probe-size comparisons, the curvature distribution and its
//! relation to the linearization errors, and B-mode-like frames (`crate::ultrasound::bmode`, PNG) beside the
//! line drawing of the same image (SVG). Every figure keeps its plotted series as CSV.

use super::studies::{self, Sweep};
use super::Accessor;
use super::{Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::chapter::ChapterError;
use crate::plot::palette::{self, BLACK, BLUE, GREY, NO_DATA, VERMILLION};
use crate::plot::{colormap, figure, Chart, Colorbar, Mark};
use crate::report::{Figure, Registry, Tolerance};
use crate::ultrasound::bmode::{render, BmodeOptions, ImageWindow, Scene};
use crate::ultrasound::{PairMeasurement, Probe};
use std::fmt::Write;

fn fig(chart: &Chart, id: &str, caption: &str, csv: String) -> Result<Figure, ChapterError> {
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

/// The sweep metrics drawn: (key, label, accessor).
const SWEEP_METRICS: [(&str, &str, Accessor); 3] = [
    ("n75", "fascicles ≥ 75 % in the FOV", |m| {
        Some(m.n_present as f64)
    }),
    ("fl_abs_error", "mean |FL_lin − FL_3D| (mm)", |m| {
        m.fl_abs_error_mm
    }),
    ("pa_error", "mean PA_lin − PA_3D (°)", |m| m.pa_error_deg),
];

pub fn all(r: &Results, q: &mut Registry) -> Result<Vec<Figure>, ChapterError> {
    let mut out = vec![alignment(r)?];
    for s in [&r.rotation, &r.tilt, &r.rotation_tilted] {
        for (key, label, get) in SWEEP_METRICS {
            out.push(curves(s, key, label, get)?);
            if s.base_roll_deg == 0.0 {
                out.push(map(s, key, label, get)?);
            }
        }
    }
    out.push(size_fraction(r)?);
    out.push(curvature_histogram(r)?);
    out.push(curvature_errors(r)?);
    out.extend(bmode(r, q)?);
    Ok(out)
}

fn sweep_title(s: &Sweep) -> String {
    match (s.axis, s.base_roll_deg) {
        (studies::Axis::Rotation, b) if b != 0.0 => format!("rotation (yaw) at {b}° tilt"),
        (studies::Axis::Rotation, _) => "rotation (yaw)".into(),
        (studies::Axis::Tilt, _) => "tilt (roll)".into(),
    }
}

fn site_label(k: usize, site: &[f64; 2]) -> String {
    format!("site {k} [{}, {}]", site[0], site[1])
}

/// One curve per site and their mean, against the angle.
fn curves(s: &Sweep, key: &str, label: &str, get: Accessor) -> Result<Figure, ChapterError> {
    let (lo, hi) = (s.angles_deg[0], *s.angles_deg.last().unwrap_or(&0.0));
    let mut csv = String::from("site,x_mm,z_mm,angle_deg,value\n");
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut marks = Vec::new();
    let n = s.sites.len().max(2);
    for (k, site) in s.sites.iter().enumerate() {
        let pts: Vec<(f64, f64)> = s
            .angles_deg
            .iter()
            .zip(&s.cells[k])
            .filter_map(|(a, c)| Some((*a, get(c.as_ref()?)?)))
            .collect();
        for (a, v) in &pts {
            let _ = writeln!(csv, "{k},{},{},{a},{v:.6}", site[0], site[1]);
            ymin = ymin.min(*v);
            ymax = ymax.max(*v);
        }
        let color = colormap(k as f64 / (n - 1) as f64);
        marks.push(Mark::Polyline {
            points: pts,
            color,
            width: 1,
        });
    }
    let mean: Vec<(f64, f64)> = s
        .angles_deg
        .iter()
        .enumerate()
        .filter_map(|(k, a)| Some((*a, s.angle_mean(k, get)?)))
        .collect();
    for (a, v) in &mean {
        let _ = writeln!(csv, "mean,,,{a},{v:.6}");
    }
    marks.push(Mark::Polyline {
        points: mean,
        color: BLACK,
        width: 3,
    });
    if !ymin.is_finite() {
        (ymin, ymax) = (0.0, 1.0);
    }
    let pad = 0.05 * (ymax - ymin).max(1e-6);
    let mut chart = Chart::new(
        &format!("Probe {}: {label}", sweep_title(s)),
        "angle (°)",
        label,
        (lo, hi),
        (ymin - pad, ymax + pad),
    );
    chart.marks = marks;
    for (k, site) in s.sites.iter().enumerate() {
        chart
            .legend
            .push((site_label(k, site), colormap(k as f64 / (n - 1) as f64)));
    }
    chart.legend.push(("mean of the sites".into(), BLACK));
    fig(
        &chart,
        &format!("ch6_{}_curves_{key}", s.key),
        &format!(
            "{label} against the {} angle at the 9 sites (thin) and their mean (thick); relaxed image.",
            sweep_title(s)
        ),
        csv,
    )
}

/// A site × angle map coloured by the value.
fn map(s: &Sweep, key: &str, label: &str, get: Accessor) -> Result<Figure, ChapterError> {
    let step = if s.angles_deg.len() > 1 {
        s.angles_deg[1] - s.angles_deg[0]
    } else {
        1.0
    };
    let values: Vec<f64> = s
        .cells
        .iter()
        .flatten()
        .filter_map(|c| get(c.as_ref()?))
        .collect();
    let vmin = values.iter().copied().fold(f64::INFINITY, f64::min);
    let vmax = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (vmin, vmax) = if vmin.is_finite() && vmax > vmin {
        (vmin, vmax)
    } else {
        (0.0, 1.0)
    };
    let (lo, hi) = (s.angles_deg[0], *s.angles_deg.last().unwrap_or(&0.0));
    let mut chart = Chart::new(
        &format!("Probe {}: {label}, map", sweep_title(s)),
        "angle (°)",
        "site (0-8: z-major, x from medial to lateral)",
        (lo - 0.5 * step, hi + 0.5 * step),
        (-0.5, s.sites.len() as f64 - 0.5),
    );
    chart.colorbar = Some(Colorbar {
        min: vmin,
        max: vmax,
        label: label.into(),
    });
    let mut csv = String::from("site,x_mm,z_mm,angle_deg,value\n");
    for (k, site) in s.sites.iter().enumerate() {
        for (a, c) in s.angles_deg.iter().zip(&s.cells[k]) {
            let v = c.as_ref().and_then(get);
            let _ = writeln!(
                csv,
                "{k},{},{},{a},{}",
                site[0],
                site[1],
                v.map(|v| format!("{v:.6}")).unwrap_or_default()
            );
            chart.marks.push(Mark::Rect {
                from: (a - 0.5 * step, k as f64 - 0.5),
                to: (a + 0.5 * step, k as f64 + 0.5),
                color: v
                    .map(|v| colormap((v - vmin) / (vmax - vmin)))
                    .unwrap_or(NO_DATA),
                filled: true,
            });
        }
    }
    fig(
        &chart,
        &format!("ch6_{}_map_{key}", s.key),
        &format!(
            "{label} at each site and {} angle (grey: no compared fascicle); relaxed image.",
            sweep_title(s)
        ),
        csv,
    )
}

/// |FL error| and |PA error| of each alignment variant at each site.
fn alignment(r: &Results) -> Result<Figure, ChapterError> {
    let mut chart = Chart::new(
        "Corrective probe alignment: linearization errors (relaxed)",
        "site and probe",
        "mean |error| (mm or °)",
        (-0.5, 1.0),
        (0.0, 1.0),
    );
    let mut csv = String::from("site,variant,pitch_deg,fl_abs_error_mm,pa_abs_error_deg\n");
    let mut ymax: f64 = 1.0;
    let mut i = 0usize;
    for site in &r.alignment {
        for ((variant, _), (pitch, image)) in studies::ALIGNMENTS.iter().zip(&site.images) {
            let m = image.as_ref().map(|x| x.relaxed);
            let fl = m.and_then(|m| m.fl_abs_error_mm);
            let pa = m.and_then(|m| m.pa_abs_error_deg);
            let show = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
            let _ = writeln!(
                csv,
                "{},{variant},{pitch:.6},{},{}",
                site.name,
                show(fl),
                show(pa)
            );
            for (v, color, dx) in [(fl, VERMILLION, -0.2), (pa, BLUE, 0.0)] {
                if let Some(v) = v {
                    ymax = ymax.max(v);
                    chart.marks.push(Mark::Rect {
                        from: (i as f64 + dx, 0.0),
                        to: (i as f64 + dx + 0.2, v),
                        color,
                        filled: true,
                    });
                }
            }
            chart.x_categories.push(format!("{}: {variant}", site.name));
            i += 1;
        }
    }
    chart.x_range = (-0.5, i as f64 - 0.5);
    chart.y_range = (0.0, 1.1 * ymax);
    chart.legend = vec![
        ("|FL error| (mm)".into(), VERMILLION),
        ("|PA error| (°)".into(), BLUE),
    ];
    fig(
        &chart,
        "ch6_alignment_errors",
        "Mean |linearized − 3D| FL and PA of the ≥ 75 % fascicles for the unaligned and pitched probes.",
        csv,
    )
}

/// Histogram (10 % bins) of the fraction in the FOV of each fascicle in the FOV, both probes, at
/// each site.
fn size_fraction(r: &Results) -> Result<Figure, ChapterError> {
    let mut chart = Chart::new(
        "Probe size: percentage of each fascicle in the FOV (relaxed)",
        "% of the fascicle in the FOV",
        "fascicles",
        (0.0, 100.0),
        (0.0, 1.0),
    );
    let mut csv = String::from("site,probe,bin_start_pct,bin_end_pct,count\n");
    let mut ymax: f64 = 1.0;
    let n = r.size.len().max(1);
    let width = 10.0 / n as f64;
    for (j, c) in r.size.iter().enumerate() {
        let mut counts = [0usize; 10];
        for rec in &c.table.relaxed_records {
            if rec.passes_filters && rec.fraction_in_fov > 0.0 {
                counts[((rec.fraction_in_fov * 10.0).floor() as usize).min(9)] += 1;
            }
        }
        let color = palette::categorical(j);
        for (b, k) in counts.iter().enumerate() {
            let e = 10.0 * b as f64;
            let _ = writeln!(csv, "{},{},{e},{},{k}", c.site, c.probe, e + 10.0);
            ymax = ymax.max(*k as f64);
            chart.marks.push(Mark::Rect {
                from: (e + j as f64 * width, 0.0),
                to: (e + (j as f64 + 0.9) * width, *k as f64),
                color,
                filled: true,
            });
        }
        chart.legend.push((
            format!("{}: {} ({} mm)", c.site, c.probe, c.length_mm),
            color,
        ));
    }
    chart.y_range = (0.0, 1.1 * ymax);
    fig(
        &chart,
        "ch6_size_fraction",
        "Fraction of each filtered fascicle's 3D length inside the FOV, 60 mm probe against the two coupled arrays.",
        csv,
    )
}

fn curvature_histogram(r: &Results) -> Result<Figure, ChapterError> {
    let mut states = vec![("relaxed", r.curvature_relaxed.values(), BLUE)];
    if let Some(c) = &r.curvature_contracted {
        states.push(("contracted", c.values(), BLACK));
    }
    let top = states
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .fold(1.0f64, f64::max);
    let bins = 30usize;
    let bin = top / bins as f64;
    let mut chart = Chart::new(
        "Fascicle curvature (Equation 8): mean per fascicle",
        "mean curvature (1/m)",
        "fascicles",
        (0.0, top),
        (0.0, 1.0),
    );
    let mut csv = String::from("state,bin_start_per_m,bin_end_per_m,count\n");
    let mut ymax: f64 = 1.0;
    let w = 1.0 / states.len() as f64;
    for (j, (name, values, color)) in states.iter().enumerate() {
        let mut counts = vec![0usize; bins];
        for v in values {
            counts[((v / bin).floor().max(0.0) as usize).min(bins - 1)] += 1;
        }
        for (b, k) in counts.iter().enumerate() {
            let e = b as f64 * bin;
            let _ = writeln!(csv, "{name},{e:.6},{:.6},{k}", e + bin);
            ymax = ymax.max(*k as f64);
            chart.marks.push(Mark::Rect {
                from: (e + j as f64 * w * bin, 0.0),
                to: (e + (j as f64 + 0.9) * w * bin, *k as f64),
                color: *color,
                filled: true,
            });
        }
        chart.legend.push((name.to_string(), *color));
    }
    chart.y_range = (0.0, 1.1 * ymax);
    fig(
        &chart,
        "ch6_curvature_histogram",
        "Mean Frenet-Serret curvature of each fascicle's polynomial fit (relaxed; contracted when computed).",
        csv,
    )
}

fn curvature_errors(r: &Results) -> Result<Figure, ChapterError> {
    let pts = &r.curvature_relaxed.points;
    let xmax = pts.iter().map(|p| p.0).fold(1.0f64, f64::max);
    let ymax = pts.iter().map(|p| p.1.max(p.2)).fold(1.0f64, f64::max);
    let mut chart = Chart::new(
        "Curvature against the linearization error (relaxed, 9 unrotated sites)",
        "mean curvature (1/m)",
        "|error| (mm or °)",
        (0.0, 1.05 * xmax),
        (0.0, 1.05 * ymax),
    );
    let mut csv = String::from("curvature_per_m,fl_abs_error_mm,pa_abs_error_deg\n");
    for p in pts {
        let _ = writeln!(csv, "{:.6},{:.6},{:.6}", p.0, p.1, p.2);
    }
    chart.marks.push(Mark::Points {
        points: pts.iter().map(|p| (p.0, p.1)).collect(),
        color: VERMILLION,
        size: 2,
    });
    chart.marks.push(Mark::Points {
        points: pts.iter().map(|p| (p.0, p.2)).collect(),
        color: BLUE,
        size: 2,
    });
    chart.legend = vec![
        ("|FL error| (mm)".into(), VERMILLION),
        ("|PA error| (°)".into(), BLUE),
    ];
    fig(
        &chart,
        "ch6_curvature_errors",
        "Per-fascicle |linearized − 3D| FL and PA against the fascicle's mean curvature (≥ 75 % fascicles at the 9 unrotated sites).",
        csv,
    )
}

/// The line drawing of one relaxed image over `window` (the frame's), the gap between coupled
/// arrays filled.
fn drawing(
    pair: &PairMeasurement,
    window: &ImageWindow,
    title: &str,
    gap_mm: f64,
) -> (Chart, String) {
    let (mut chart, csv) = crate::ultrasound::drawing::draw_in(title, window, &pair.relaxed, &[]);
    if gap_mm > 0.0 {
        chart.marks.push(Mark::Rect {
            from: (-0.5 * gap_mm, 0.0),
            to: (0.5 * gap_mm, window.depth_mm),
            color: GREY,
            filled: true,
        });
        chart.legend.push(("gap between the arrays".into(), GREY));
    }
    (chart, csv)
}

/// The B-mode-like frame of one image (gap columns blanked) and its line drawing, as one figure
/// (SVG: drawing; PNG: frame), with the frame's mean grey level and size as quantities.
fn bmode_case(
    r: &Results,
    q: &mut Registry,
    name: &str,
    probe: &Probe,
    pair: &PairMeasurement,
    gap_mm: f64,
) -> Result<Figure, ChapterError> {
    let b = &r.inputs.bmode;
    let curved: Vec<_> = pair
        .relaxed
        .fascicles
        .iter()
        .map(|f| f.curved.clone())
        .collect();
    let scene = Scene::from_probe_image(
        probe,
        &pair.relaxed.lines,
        &curved,
        b.subcutaneous_mm,
        b.depth_mm,
    );
    let options = BmodeOptions {
        pixel_mm: b.pixel_mm,
        seed: b.seed,
        ..BmodeOptions::default()
    };
    let mut image = render(&scene, &options).map_err(|e| ChapterError::compute("ch6/bmode", e))?;
    if gap_mm > 0.0 {
        let (w, h) = (image.grid.width, image.grid.height);
        for col in 0..w {
            if image.grid.centre(col, 0).x.abs() < 0.5 * gap_mm {
                for row in 0..h {
                    image.grey[row * w + col] = 0;
                }
            }
        }
    }
    let mean_grey =
        image.grey.iter().map(|&g| g as f64).sum::<f64>() / image.grey.len().max(1) as f64;
    let p = format!("ch6.bmode.{name}");
    q.add(
        &format!("{p}.mean_grey"),
        "grey level",
        mean_grey,
        "mean grey level of the B-mode-like frame (seeded)",
        Tolerance::SOLVER,
    );
    q.add(
        &format!("{p}.width_px"),
        "px",
        image.grid.width as f64,
        "frame width",
        Tolerance::EXACT,
    );
    q.add(
        &format!("{p}.height_px"),
        "px",
        image.grid.height as f64,
        "frame height",
        Tolerance::EXACT,
    );
    let (chart, csv) = drawing(
        pair,
        &scene.window,
        &format!(
            "Simulated image {name}: offset [{}, {}] mm, yaw {}°, roll {}°, {} mm FOV",
            probe.offset_mm[0], probe.offset_mm[1], probe.yaw_deg, probe.roll_deg, probe.length_mm
        ),
        gap_mm,
    );
    let mut f = fig(
        &chart,
        &format!("ch6_bmode_{name}"),
        &format!("Line drawing (SVG) of the relaxed image over the frame's window. {} Beside it (PNG) the B-mode-like frame of the same window: hyperechoic aponeuroses and perimysium, speckle, depth attenuation (seeded).", crate::ultrasound::drawing::key()),
        csv,
    )?;
    f.png = Some(image.to_png());
    Ok(f)
}

fn bmode(r: &Results, q: &mut Registry) -> Result<Vec<Figure>, ChapterError> {
    let mut out = Vec::new();
    for c in &r.inputs.bmode.cases {
        let probe = studies::probe(&r.model, c.offset_mm, c.roll_deg, 0.0, c.yaw_deg);
        let image = studies::image_one(&r.model, probe, "ch6/bmode")?.ok_or_else(|| {
            ChapterError::compute("ch6/bmode", format!("case {}: no image there", c.name))
        })?;
        out.push(bmode_case(
            r,
            q,
            &c.name,
            &probe,
            &image.placement.pair,
            0.0,
        )?);
    }
    if let Some(c) = r.size.iter().find(|c| c.probe == "coupled") {
        let coupled = studies::coupled_probe(&r.inputs, c.offset_mm);
        out.push(bmode_case(
            r,
            q,
            &format!("coupled_{}", c.site),
            &coupled.envelope(),
            &c.pair,
            coupled.gap_mm,
        )?);
    }
    Ok(out)
}
