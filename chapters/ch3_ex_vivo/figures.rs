//! Chapter 3's figures: the model (Figure 3.1B), its fibre vectors (3.1C), the tracts coloured
//! by length with the sampling regions (3.2B), the length distribution (3.2C), the cadaver-model
//! comparison (3.3), and the guide-angle trade-off of §3.5 (beyond the text).

use super::solid::{Guides, Solid};
use super::{solid_spec, Results, COMMAND, INPUTS, MODE_BIN_MM};
use crate::chapter::ChapterError;
use crate::plot::palette::{BAND, BLACK, BLUE, GREY, ORANGE, REDDISH_PURPLE, SKY_BLUE, VERMILLION};
use crate::plot::{colormap, figure, Chart, Mark, Rgb};
use crate::report::Figure;
use std::fmt::Write;

pub fn all(r: &Results) -> Result<Vec<Figure>, ChapterError> {
    let solid = Solid::new(solid_spec(&r.inputs, r.guides))
        .map_err(|e| ChapterError::compute("ch3/figures", e))?;
    Ok(vec![
        frontal_model(r, &solid)?,
        sagittal_model(r, &solid)?,
        fibre_vectors_frontal(r, &solid)?,
        fibre_vectors(r)?,
        tracts(r, &solid)?,
        histogram(r)?,
        comparison(r)?,
        tradeoff(r, false)?,
        tradeoff(r, true)?,
    ])
}

fn outline(solid: &Solid, fraction: f64, z0: f64, z1: f64) -> Vec<(f64, f64)> {
    let n = 120;
    let zs: Vec<f64> = (0..=n)
        .map(|k| z0 + (z1 - z0) * k as f64 / n as f64)
        .collect();
    let mut pts: Vec<(f64, f64)> = zs
        .iter()
        .map(|&z| (fraction * 0.5 * solid.width_at(z), z))
        .collect();
    pts.extend(
        zs.iter()
            .rev()
            .map(|&z| (-fraction * 0.5 * solid.width_at(z), z)),
    );
    pts.push(pts[0]);
    pts
}

fn frontal_model(r: &Results, solid: &Solid) -> Result<Figure, ChapterError> {
    let s = &solid.spec;
    let lm = s.muscle_length_mm;
    let f = s.tendon_width_fraction;
    let mut chart = Chart::new(
        "Figure 3.1B (reproduced): the model, frontal view",
        "x, mediolateral (mm)",
        "z, along the muscle (mm)",
        (-45.0, 45.0),
        (-5.0, lm + 5.0),
    );
    chart.equal_aspect = true;
    chart.width_px = 520;
    let mut csv = String::from("series,x_mm,z_mm\n");
    let series = [
        ("outline", outline(solid, 1.0, 0.0, lm), GREY),
        (
            "proximal tendon (superficial face)",
            outline(solid, f, lm - s.proximal_tendon_length_mm, lm),
            REDDISH_PURPLE,
        ),
        (
            "distal tendon (deep face)",
            outline(solid, f, 0.0, s.distal_tendon_length_mm),
            BLUE,
        ),
    ];
    for (name, pts, color) in series {
        for (x, z) in &pts {
            let _ = writeln!(csv, "{name},{x:.4},{z:.4}");
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color,
            width: 2,
        });
        chart.legend.push((name.to_string(), color));
    }
    for (k, mid) in [r.guides.first_mid_z_mm, r.guides.second_mid_z_mm]
        .iter()
        .enumerate()
    {
        let w = 0.5 * solid.width_at(*mid);
        let pts = vec![(-w, *mid), (w, *mid)];
        for (x, z) in &pts {
            let _ = writeln!(csv, "guide {} at mid-thickness,{x:.4},{z:.4}", k + 1);
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: ORANGE,
            width: 3,
        });
    }
    chart
        .legend
        .push(("guides (at mid-thickness)".into(), ORANGE));
    Ok(figure(&chart, "ch3_fig3_1b_model_frontal", "The reconstructed frontal outline (the photograph is not available), the tendons' footprints and the two cuts at mid-thickness.", csv, false, COMMAND, &[INPUTS])?)
}

fn sagittal_model(r: &Results, solid: &Solid) -> Result<Figure, ChapterError> {
    let s = &solid.spec;
    let (lm, t) = (s.muscle_length_mm, s.thickness_mm);
    let mut chart = Chart::new(
        "Figure 3.1B (reproduced): the model, sagittal section",
        "z, along the muscle (mm)",
        "y, through the thickness (mm)",
        (-5.0, lm + 5.0),
        (-1.0, t + 1.0),
    );
    let mut csv = String::from("series,z_mm,y_mm\n");
    let g: Guides = r.guides;
    let mut add = |name: &str, pts: Vec<(f64, f64)>, color: Rgb, width: u32, chart: &mut Chart| {
        for (z, y) in &pts {
            let _ = writeln!(csv, "{name},{z:.4},{y:.4}");
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color,
            width,
        });
    };
    add(
        "outline",
        vec![(0.0, 0.0), (lm, 0.0), (lm, t), (0.0, t), (0.0, 0.0)],
        GREY,
        1,
        &mut chart,
    );
    add(
        "proximal tendon",
        vec![(lm - s.proximal_tendon_length_mm, t), (lm, t)],
        REDDISH_PURPLE,
        4,
        &mut chart,
    );
    add(
        "distal tendon",
        vec![(0.0, 0.0), (s.distal_tendon_length_mm, 0.0)],
        BLUE,
        4,
        &mut chart,
    );
    for mid in [g.first_mid_z_mm, g.second_mid_z_mm] {
        add(
            "guide",
            vec![(mid - 0.5 * g.run_mm, 0.0), (mid + 0.5 * g.run_mm, t)],
            ORANGE,
            3,
            &mut chart,
        );
    }
    chart.legend = vec![
        ("proximal tendon".into(), REDDISH_PURPLE),
        ("distal tendon".into(), BLUE),
        ("guides".into(), ORANGE),
    ];
    Ok(figure(&chart, "ch3_fig3_1b_model_sagittal", "Sagittal section through the model (thickness exaggerated): the proximal tendon on the superficial face, the distal tendon on the deep face, and the two parallel cuts that divide it into three parts.", csv, false, COMMAND, &[INPUTS])?)
}

/// Figure 3.1C: the fibre directions in the frontal view, as the mean direction of the tract
/// segments in each cell of a grid over the frontal plane, projected on it.
fn fibre_vectors_frontal(r: &Results, solid: &Solid) -> Result<Figure, ChapterError> {
    let lm = solid.spec.muscle_length_mm;
    let cell = 6.0;
    let (x0, x1) = (-45.0, 45.0);
    let (nx, nz) = (((x1 - x0) / cell) as usize, (lm / cell).ceil() as usize + 1);
    // Per cell: the sum of the unit directions of the segments whose midpoints fall in it.
    let mut sums = vec![[0.0f64; 4]; nx * nz];
    let complete: Vec<_> = r.main.tracts.iter().filter(|t| t.complete).collect();
    for t in &complete {
        for w in t.polyline.windows(2) {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len <= 0.0 {
                continue;
            }
            let (mx, mz) = (0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][2] + w[1][2]));
            let (i, k) = ((mx - x0) / cell, mz / cell);
            if i < 0.0 || k < 0.0 || i >= nx as f64 || k >= nz as f64 {
                continue;
            }
            let c = &mut sums[k as usize * nx + i as usize];
            for (ca, da) in c.iter_mut().zip(d) {
                *ca += da / len;
            }
            c[3] += 1.0;
        }
    }
    let mut chart = Chart::new(
        "Figure 3.1C (reproduced): fibre vectors, frontal view",
        "x, mediolateral (mm)",
        "z, along the muscle (mm)",
        (x0, x1),
        (-5.0, lm + 5.0),
    );
    chart.equal_aspect = true;
    chart.width_px = 520;
    chart.marks.push(Mark::Polyline {
        points: outline(solid, 1.0, 0.0, lm),
        color: GREY,
        width: 1,
    });
    let mut csv = String::from("x_mm,z_mm,dx,dy,dz,segments\n");
    let len = 0.8 * cell;
    let mut arrows = 0;
    for k in 0..nz {
        for i in 0..nx {
            let c = sums[k * nx + i];
            let norm = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            if c[3] < 1.0 || norm <= 0.0 {
                continue;
            }
            let (dx, dy, dz) = (c[0] / norm, c[1] / norm, c[2] / norm);
            let (x, z) = (x0 + (i as f64 + 0.5) * cell, (k as f64 + 0.5) * cell);
            let _ = writeln!(csv, "{x:.2},{z:.2},{dx:.6},{dy:.6},{dz:.6},{}", c[3]);
            let (a, b) = (
                (x - 0.5 * len * dx, z - 0.5 * len * dz),
                (x + 0.5 * len * dx, z + 0.5 * len * dz),
            );
            chart.marks.push(Mark::Polyline {
                points: vec![a, b],
                color: BLUE,
                width: 1,
            });
            chart.marks.push(Mark::Points {
                points: vec![b],
                color: BLUE,
                size: 2,
            });
            arrows += 1;
        }
    }
    chart.legend.push(("outline".into(), GREY));
    chart
        .legend
        .push(("fibre direction (dot at the head)".into(), BLUE));
    Ok(figure(
        &chart,
        "ch3_fig3_1c_fibre_vectors",
        &format!(
            "Frontal view of the fibre directions: in each {cell} mm cell of the frontal plane ({arrows} cells), the mean unit direction of the segments of the {} complete tracts (the Laplace field's streamlines, each kept as 16 points, so a segment's direction is the field's averaged over it) whose midpoints fall in it, projected on the frontal plane (a shorter arrow: more through-thickness), pointing from origin to insertion. The text draws the CFD's own velocity vectors on its mesh; the field's values are not kept in the results, so its streamlines stand in for them.",
            complete.len()
        ),
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

fn fibre_vectors(r: &Results) -> Result<Figure, ChapterError> {
    let s = &r.inputs;
    let (lm, t) = (s.cadaver.muscle_length_mm, s.model.thickness_mm);
    let mut chart = Chart::new(
        "Fibre vectors, mid-width sagittal section (beside Figure 3.1C)",
        "z, along the muscle (mm)",
        "y, through the thickness (mm)",
        (-5.0, lm + 5.0),
        (-1.0, t + 1.0),
    );
    let mut csv = String::from("y_mm,z_mm,dy,dz\n");
    for &[y, z, dy, dz] in &r.main.sagittal_vectors {
        let _ = writeln!(csv, "{y:.4},{z:.4},{dy:.6},{dz:.6}");
        let len = 3.5;
        chart.marks.push(Mark::Polyline {
            points: vec![(z, y), (z + len * dz, y + len * dy)],
            color: BLUE,
            width: 1,
        });
        chart.marks.push(Mark::Points {
            points: vec![(z + len * dz, y + len * dy)],
            color: BLUE,
            size: 2,
        });
    }
    Ok(figure(&chart, "ch3_fibre_vectors_sagittal", "Beyond the text (its Figure 3.1C is the frontal view, drawn above): unit fibre directions −∇φ/|∇φ| of the Laplace field (the text's 'Laplacian CFD'), sampled on the mid-width sagittal section, pointing from origin to insertion; thickness exaggerated. This section shows the pennation through the thickness that the frontal view cannot.", csv, false, COMMAND, &[INPUTS])?)
}

fn tracts(r: &Results, solid: &Solid) -> Result<Figure, ChapterError> {
    let lm = solid.spec.muscle_length_mm;
    let mut chart = Chart::new(
        "Figure 3.2B (reproduced): fibre tracts coloured by length",
        "x, mediolateral (mm)",
        "z, along the muscle (mm)",
        (-45.0, 45.0),
        (-5.0, lm + 5.0),
    );
    chart.equal_aspect = true;
    chart.width_px = 560;
    chart.colorbar = Some(crate::plot::Colorbar {
        min: 0.0,
        max: 90.0,
        label: "fibre length (mm)".into(),
    });
    let mut csv = String::from("tract,length_mm,x_mm,z_mm\n");
    chart.marks.push(Mark::Polyline {
        points: outline(solid, 1.0, 0.0, lm),
        color: GREY,
        width: 1,
    });
    let complete: Vec<_> = r.main.tracts.iter().filter(|t| t.complete).collect();
    for (k, t) in complete.iter().enumerate().filter(|(k, _)| k % 2 == 0) {
        let pts: Vec<(f64, f64)> = t.polyline.iter().map(|p| (p[0], p[2])).collect();
        for (x, z) in &pts {
            let _ = writeln!(csv, "{k},{:.4},{x:.4},{z:.4}", t.length_mm);
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: colormap(t.length_mm / 90.0),
            width: 1,
        });
    }
    for b in &r.main.regions {
        let w = b.width_fraction * 0.5 * solid.width_at(0.5 * (b.z_min_mm + b.z_max_mm));
        chart.marks.push(Mark::Rect {
            from: (-w, b.z_min_mm),
            to: (w, b.z_max_mm),
            color: VERMILLION,
            filled: false,
        });
    }
    chart.legend.push(("sampling regions".into(), VERMILLION));
    Ok(figure(&chart, "ch3_fig3_2b_tracts", "Every second complete tract, projected on the frontal plane and coloured by its length (0-90 mm, as the text's colour bar), with the three sampling regions (vermillion boxes, reconstructed).", csv, true, COMMAND, &[INPUTS])?)
}

fn histogram(r: &Results) -> Result<Figure, ChapterError> {
    let lengths = r.main.complete_lengths();
    let bins = 24;
    let (edges, counts) = crate::tract::arch::histogram(&lengths, 0.0, MODE_BIN_MM, bins);
    let top = *counts.iter().max().unwrap_or(&1) as f64;
    let mut chart = Chart::new(
        "Figure 3.2C (reproduced): fibre-length distribution",
        "fibre length (mm)",
        "tracts",
        (0.0, 120.0),
        (0.0, top * 1.1 + 1.0),
    );
    let mut csv = String::from("bin_start_mm,bin_end_mm,count\n");
    for (e, c) in edges.iter().zip(&counts) {
        let _ = writeln!(csv, "{e},{},{c}", e + MODE_BIN_MM);
        chart.marks.push(Mark::Rect {
            from: (*e, 0.0),
            to: (e + MODE_BIN_MM, *c as f64),
            color: colormap((e + 0.5 * MODE_BIN_MM) / 90.0),
            filled: true,
        });
    }
    Ok(figure(
        &chart,
        "ch3_fig3_2c_length_histogram",
        "Lengths of all complete tracts in 5 mm bins, coloured as Figure 3.2B.",
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

fn comparison(r: &Results) -> Result<Figure, ChapterError> {
    let c = &r.inputs.cadaver;
    let reg = super::quantities(r);
    let v = |n: &str| reg.value(n).unwrap_or(f64::NAN);
    let rows = [
        (
            "volume (cm³)",
            r.cadaver_volume_cm3,
            153.1,
            v("ch3.model.volume_cm3"),
            v("ch3.model.volume_cm3"),
        ),
        (
            "fibre length (mm)",
            c.fiber_length_mean_mm,
            51.67,
            v("ch3.model.fiber_length_mean_mm"),
            v("ch3.published_angle.fiber_length_mean_mm"),
        ),
        (
            "pennation (°)",
            c.pennation_mean_deg,
            11.96,
            v("ch3.model.pennation_deg"),
            v("ch3.published_angle.guide_angle_deg"),
        ),
        (
            "PCSA (cm²)",
            r.cadaver_pcsa_cm2,
            28.99,
            v("ch3.model.pcsa_cm2"),
            v("ch3.published_angle.pcsa_cm2"),
        ),
    ];
    let mut chart = Chart::new(
        "Figure 3.3 (reproduced): models against the cadaver",
        "",
        "% of the cadaver value",
        (-0.5, 3.5),
        (0.0, 130.0),
    );
    chart.x_categories = rows.iter().map(|r| r.0.to_string()).collect();
    let mut csv =
        String::from("quantity,cadaver,published_model,reproduced_model,guides_at_printed_angle\n");
    for (k, (name, cad, publ, repro, calib)) in rows.iter().enumerate() {
        let _ = writeln!(csv, "{name},{cad:.4},{publ:.4},{repro:.4},{calib:.4}");
        for (j, (val, color)) in [(publ, GREY), (repro, BLUE), (calib, ORANGE)]
            .iter()
            .enumerate()
        {
            let x0 = k as f64 - 0.36 + 0.24 * j as f64;
            chart.marks.push(Mark::Rect {
                from: (x0, 0.0),
                to: (x0 + 0.22, 100.0 * *val / cad),
                color: *color,
                filled: true,
            });
        }
    }
    chart.marks.push(Mark::Polyline {
        points: vec![(-0.5, 100.0), (3.5, 100.0)],
        color: BLACK,
        width: 2,
    });
    chart.legend = vec![
        ("published model".into(), GREY),
        ("reproduced model".into(), BLUE),
        (
            "guides at the printed 11.96° (second reading)".into(),
            ORANGE,
        ),
        ("cadaver = 100 %".into(), BLACK),
    ];
    let mut caption = String::from("Volume, fibre length, pennation (the guides' angle) and PCSA of the published model, the reproduced one and the reproduced one with the guides at the printed 11.96°, as percentages of the cadaver's (Table 1, §3.4.2; the cadaver volume and PCSA from Equations 3 and 2).");
    if let Some(note) = crate::plot::clipped_note(&chart) {
        caption.push(' ');
        caption.push_str(&note);
    }
    Ok(figure(
        &chart,
        "ch3_fig3_3_comparison",
        &caption,
        csv,
        false,
        COMMAND,
        &[INPUTS],
    )?)
}

fn tradeoff(r: &Results, pennation: bool) -> Result<Figure, ChapterError> {
    let c = &r.inputs.cadaver;
    let (title, ylabel, id, mean, sd, published) = if pennation {
        (
            "§3.5's trade-off: fibre pennation against guide angle",
            "fibre pennation (°)",
            "ch3_guide_tradeoff_pennation",
            c.pennation_mean_deg,
            c.pennation_sd_deg,
            11.96,
        )
    } else {
        (
            "§3.5's trade-off: fibre length against guide angle",
            "regional mean fibre length (mm)",
            "ch3_guide_tradeoff_length",
            c.fiber_length_mean_mm,
            c.fiber_length_sd_mm,
            51.67,
        )
    };
    let pick = |a: &super::model::Architecture| {
        if pennation {
            a.fiber_angle_regions_deg
        } else {
            a.fiber_length_regions_mm
        }
    };
    let pts: Vec<(f64, f64)> = r.sweep.iter().map(|(g, a)| (*g, pick(a))).collect();
    let ymax = pts.iter().map(|p| p.1).fold(mean + sd, f64::max) * 1.15;
    let xmax = r
        .inputs
        .sweep
        .guide_angles_deg
        .iter()
        .copied()
        .fold(r.published_angle.guide_angle_deg, f64::max)
        + 2.0;
    let mut chart = Chart::new(
        title,
        "guide angle to the coronal face (°)",
        ylabel,
        (0.0, xmax),
        (0.0, ymax),
    );
    chart.marks.push(Mark::Rect {
        from: (0.0, mean - sd),
        to: (xmax, mean + sd),
        color: BAND,
        filled: true,
    });
    chart.marks.push(Mark::Polyline {
        points: pts.clone(),
        color: SKY_BLUE,
        width: 2,
    });
    chart.marks.push(Mark::Points {
        points: pts.clone(),
        color: SKY_BLUE,
        size: 3,
    });
    chart.marks.push(Mark::Points {
        points: vec![(11.96, published)],
        color: GREY,
        size: 6,
    });
    chart.marks.push(Mark::Points {
        points: vec![(r.arch.guide_angle_deg, pick(&r.arch))],
        color: BLUE,
        size: 6,
    });
    chart.marks.push(Mark::Points {
        points: vec![(
            r.published_angle.guide_angle_deg,
            pick(&r.published_angle_arch),
        )],
        color: ORANGE,
        size: 6,
    });
    chart.legend = vec![
        ("cadaver mean ± SD".into(), BAND),
        ("sweep (coarser mesh)".into(), SKY_BLUE),
        ("published model".into(), GREY),
        ("reproduced, as described".into(), BLUE),
        ("guides at the printed angle".into(), ORANGE),
    ];
    let mut csv = String::from("series,guide_angle_deg,value\n");
    for (g, v) in &pts {
        let _ = writeln!(csv, "sweep,{g:.4},{v:.6}");
    }
    let _ = writeln!(csv, "published,11.96,{published}");
    let _ = writeln!(
        csv,
        "as_described,{:.6},{:.6}",
        r.arch.guide_angle_deg,
        pick(&r.arch)
    );
    let _ = writeln!(
        csv,
        "guides_at_printed_angle,{:.6},{:.6}",
        r.published_angle.guide_angle_deg,
        pick(&r.published_angle_arch)
    );
    Ok(figure(&chart, id, "Beyond the text: at uniform thickness, steeper guides raise the pennation and shorten the fibres (§3.5). The grey band is the cadaver's mean ± SD.", csv, false, COMMAND, &[INPUTS])?)
}
