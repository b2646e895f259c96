//! A line drawing of one simulated ultrasound image (Figures 4.8, 4.9, Appendix 1 of the
//! dissertation): in the image plane `(a, −d)` (along the probe, up = towards the skin) the FOV
//! box (the probe length by the depth the aponeurosis lines span), the two aponeurosis lines
//! `d = m a + q` across the FOV, every fascicle's in-FOV part as a 2D curve (§4.3.5 step 2), and
//! its linearized line between the aponeurosis lines (step 4), highlighted for the fascicles a
//! caller marks (for example the ≥ 75 % present ones). Also the drawing's data as CSV rows.

use super::measure::{PairMeasurement, StateMeasurement};
use crate::plot::{Chart, Mark, Rgb};
use std::fmt::Write;

const LINE: Rgb = (20, 20, 20);
const CURVED: Rgb = (90, 110, 200);
const LINEARIZED: Rgb = (230, 150, 30);
const MARKED: Rgb = (200, 30, 30);
const BOX: Rgb = (120, 120, 120);

/// Draws `state` as imaged by the probe of `pair`; fascicles whose id is in `marked` are drawn
/// in red (linearized) and the others in orange. Returns the chart and its CSV series
/// (`kind,fascicle,a_mm,depth_mm`).
pub fn draw_image(
    title: &str,
    pair: &PairMeasurement,
    state: &StateMeasurement,
    marked: &[usize],
) -> (Chart, String) {
    let half = pair.frame.half_length_mm;
    let lines = [state.lines.superficial, state.lines.deep];
    let depths: Vec<f64> = lines
        .iter()
        .flat_map(|l| [l.depth_at(-half), l.depth_at(half)])
        .collect();
    let top = depths.iter().copied().fold(f64::INFINITY, f64::min) - 3.0;
    let bottom = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 3.0;
    let mut chart = Chart::new(
        title,
        "along the probe, a (mm)",
        "towards the skin, −depth (mm)",
        (-half - 5.0, half + 5.0),
        (-bottom - 2.0, -top + 2.0),
    );
    chart.equal_aspect = true;
    let mut csv = String::from("kind,fascicle,a_mm,depth_mm\n");
    chart.marks.push(Mark::Rect {
        from: (-half, -bottom),
        to: (half, -top),
        color: BOX,
        filled: false,
    });
    for line in lines {
        let pts = vec![(-half, -line.depth_at(-half)), (half, -line.depth_at(half))];
        for p in &pts {
            let _ = writeln!(csv, "aponeurosis,,{:.4},{:.4}", p.0, -p.1);
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: LINE,
            width: 3,
        });
    }
    for f in &state.fascicles {
        for piece in &f.curved.pieces {
            for p in piece {
                let _ = writeln!(csv, "curved,{},{:.4},{:.4}", f.id, p.x, p.y);
            }
            chart.marks.push(Mark::Polyline {
                points: piece.iter().map(|p| (p.x, -p.y)).collect(),
                color: CURVED,
                width: 1,
            });
        }
        if let Ok(lin) = &f.linearized {
            let ends = [lin.deep_point, lin.superficial_point];
            for p in &ends {
                let _ = writeln!(csv, "linearized,{},{:.4},{:.4}", f.id, p.x, p.y);
            }
            let is_marked = marked.contains(&f.id);
            chart.marks.push(Mark::Polyline {
                points: ends.iter().map(|p| (p.x, -p.y)).collect(),
                color: if is_marked { MARKED } else { LINEARIZED },
                width: if is_marked { 2 } else { 1 },
            });
        }
    }
    chart.legend = vec![
        ("aponeurosis lines".into(), LINE),
        ("2D curved fascicles".into(), CURVED),
        ("linearized".into(), LINEARIZED),
        ("linearized, marked".into(), MARKED),
    ];
    (chart, csv)
}
