//! A line drawing of one simulated ultrasound image (Figures 4.5, 4.8, 4.9, Appendix 1 of the
//! dissertation, and chapter 6's frames), in one convention for all of them: the image plane
//! `(a, depth)`, `a` along the probe and the depth in mm below the probe face (the skin), positive
//! downward, over the imaged window (the probe length by [`DEPTH_MM`]), the face
//! [`FACE_ABOVE_SUPERFICIAL_MM`] above the relaxed superficial aponeurosis line, as the B-mode-like
//! frames ([`super::bmode`]) place it. Drawn: the window box, the two aponeurosis lines
//! `d = m a + q` across the FOV, every fascicle's in-FOV part as a 2D curve (§4.3.5 step 2), and
//! its linearized line between the aponeurosis lines (step 4), highlighted for the fascicles a
//! caller marks (for example the ≥ 75 % present ones). Also the drawing's data as CSV rows.

use super::bmode::{line_polyline, ImageWindow};
use super::measure::{PairMeasurement, StateMeasurement};
use crate::plot::palette::{BLACK, MID_GREY, ORANGE, REDDISH_PURPLE, SKY_BLUE};
use crate::plot::{Chart, Mark};
use std::fmt::Write;

/// The probe face lies this far above the shallowest point of the relaxed superficial aponeurosis
/// line across the probe (chapter 6's B-mode frames, `[bmode] subcutaneous_mm`, use the same).
pub const FACE_ABOVE_SUPERFICIAL_MM: f64 = 4.0;
/// The imaged depth below the face that every drawing shows (chapter 6's `[bmode] depth_mm`).
pub const DEPTH_MM: f64 = 40.0;
/// The depth axis' label, the same on every image.
pub const DEPTH_LABEL: &str = "depth (mm)";
/// The along-probe axis' label.
pub const ALONG_LABEL: &str = "along the probe, a (mm)";

/// The drawings' shared axes, as a sentence for captions.
pub fn axes() -> String {
    format!(
        "Axes as in every simulated image: a along the probe, and the depth below the probe face (the skin, {FACE_ABOVE_SUPERFICIAL_MM} mm above the relaxed superficial aponeurosis), positive downward, over a window {DEPTH_MM} mm deep."
    )
}

/// The drawings' key and axes, as a sentence for captions.
pub fn key() -> String {
    format!(
        "The fitted aponeurosis lines (black), the fascicles' in-FOV parts as 2D curves (sky blue) and their linearized lines (orange; thicker, reddish purple: marked) in the imaged window (grey). {}",
        axes()
    )
}

/// The imaged window of `pair`'s probe: the face [`FACE_ABOVE_SUPERFICIAL_MM`] above the relaxed
/// superficial line (the probe stays on the skin when the muscle contracts), [`DEPTH_MM`] deep.
pub fn window(pair: &PairMeasurement) -> ImageWindow {
    let length_mm = 2.0 * pair.frame.half_length_mm;
    let shallowest = line_polyline(&pair.relaxed.lines.superficial, length_mm)
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    ImageWindow {
        length_mm,
        top_mm: shallowest - FACE_ABOVE_SUPERFICIAL_MM,
        depth_mm: DEPTH_MM,
    }
}

/// Draws `state` as imaged by the probe of `pair`, in [`window`]`(pair)`; see [`draw_in`].
pub fn draw_image(
    title: &str,
    pair: &PairMeasurement,
    state: &StateMeasurement,
    marked: &[usize],
) -> (Chart, String) {
    draw_in(title, &window(pair), state, marked)
}

/// Draws `state` in `window`: the linearized lines of the fascicles whose id is in `marked` are
/// drawn thicker, in reddish purple, the others in orange. Returns the chart and its CSV series
/// (`kind,fascicle,a_mm,depth_mm`, the depth below the face).
pub fn draw_in(
    title: &str,
    window: &ImageWindow,
    state: &StateMeasurement,
    marked: &[usize],
) -> (Chart, String) {
    let half = 0.5 * window.length_mm;
    let depth = |d: f64| d - window.top_mm;
    let mut chart = Chart::new(
        title,
        ALONG_LABEL,
        DEPTH_LABEL,
        (-half - 5.0, half + 5.0),
        (0.0, window.depth_mm),
    );
    chart.equal_aspect = true;
    chart.y_down = true;
    let mut csv = String::from("kind,fascicle,a_mm,depth_mm\n");
    chart.marks.push(Mark::Rect {
        from: (-half, 0.0),
        to: (half, window.depth_mm),
        color: MID_GREY,
        filled: false,
    });
    for line in [state.lines.superficial, state.lines.deep] {
        let pts = vec![
            (-half, depth(line.depth_at(-half))),
            (half, depth(line.depth_at(half))),
        ];
        for p in &pts {
            let _ = writeln!(csv, "aponeurosis,,{:.4},{:.4}", p.0, p.1);
        }
        chart.marks.push(Mark::Polyline {
            points: pts,
            color: BLACK,
            width: 3,
        });
    }
    // Whether an unmarked and a marked linearized line are drawn (their legend entries).
    let mut drawn = [false; 2];
    for f in &state.fascicles {
        for piece in &f.curved.pieces {
            let pts: Vec<(f64, f64)> = piece.iter().map(|p| (p.x, depth(p.y))).collect();
            for p in &pts {
                let _ = writeln!(csv, "curved,{},{:.4},{:.4}", f.id, p.0, p.1);
            }
            chart.marks.push(Mark::Polyline {
                points: pts,
                color: SKY_BLUE,
                width: 1,
            });
        }
        if let Ok(lin) = &f.linearized {
            let ends: Vec<(f64, f64)> = [lin.deep_point, lin.superficial_point]
                .iter()
                .map(|p| (p.x, depth(p.y)))
                .collect();
            for p in &ends {
                let _ = writeln!(csv, "linearized,{},{:.4},{:.4}", f.id, p.0, p.1);
            }
            let is_marked = marked.contains(&f.id);
            drawn[usize::from(is_marked)] = true;
            chart.marks.push(Mark::Polyline {
                points: ends,
                color: if is_marked { REDDISH_PURPLE } else { ORANGE },
                width: if is_marked { 2 } else { 1 },
            });
        }
    }
    chart.legend = vec![
        ("aponeurosis lines".into(), BLACK),
        ("2D curved fascicles".into(), SKY_BLUE),
    ];
    let linearized = [
        ("linearized", ORANGE),
        ("linearized (marked)", REDDISH_PURPLE),
    ];
    for ((name, color), _) in linearized.into_iter().zip(drawn).filter(|(_, d)| *d) {
        chart.legend.push((name.into(), color));
    }
    chart.legend.push(("imaged window".into(), MID_GREY));
    (chart, csv)
}
