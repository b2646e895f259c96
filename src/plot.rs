//! Figures drawn with plotters: a small vocabulary of marks (polylines, points, rectangles, text)
//! on a 2D chart, rendered to SVG (always) and PNG (on request) with the DejaVu Sans font embedded
//! in the binary, so a machine with no fonts renders the same figures. Each figure keeps the
//! plotted series as CSV, and each SVG carries a `<title>` and a `<desc>` (what is plotted).

use crate::report::Figure;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::fmt::Write as _;
use std::sync::Once;

static FONTS: Once = Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once per process).
pub fn register_fonts() {
    FONTS.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// One mark on a chart, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    Polyline {
        points: Vec<(f64, f64)>,
        color: Rgb,
        width: u32,
    },
    Points {
        points: Vec<(f64, f64)>,
        color: Rgb,
        size: u32,
    },
    /// Filled rectangle between two corners.
    Rect {
        from: (f64, f64),
        to: (f64, f64),
        color: Rgb,
        filled: bool,
    },
    Text {
        at: (f64, f64),
        text: String,
        color: Rgb,
    },
}

/// A colour scale drawn as a bar on the right.
#[derive(Debug, Clone, PartialEq)]
pub struct Colorbar {
    pub min: f64,
    pub max: f64,
    pub label: String,
}

/// A chart: axes, marks and legend. The legend is drawn below the plotting area, in a margin of its
/// own, so that it never covers data.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Keep one data unit the same length on both axes (geometry views).
    pub equal_aspect: bool,
    /// The y axis points down (a depth): marks and `y_range` are in data units that grow
    /// downward, and the tick labels read them so.
    pub y_down: bool,
    pub width_px: u32,
    pub marks: Vec<Mark>,
    pub legend: Vec<(String, Rgb)>,
    pub colorbar: Option<Colorbar>,
    /// Category labels under the x axis at integer positions 0, 1, ... (bar charts).
    pub x_categories: Vec<String>,
}

impl Chart {
    pub fn new(
        title: &str,
        x_label: &str,
        y_label: &str,
        x_range: (f64, f64),
        y_range: (f64, f64),
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range,
            y_range,
            equal_aspect: false,
            y_down: false,
            width_px: 800,
            marks: Vec::new(),
            legend: Vec::new(),
            colorbar: None,
            x_categories: Vec::new(),
        }
    }

    /// The whole figure's size: the chart, then the legend's rows below it.
    fn size(&self) -> (u32, u32) {
        let chart_h = if self.equal_aspect {
            let dx = (self.x_range.1 - self.x_range.0).abs().max(1e-9);
            let dy = (self.y_range.1 - self.y_range.0).abs().max(1e-9);
            let plot_w = self.width_px as f64 - 140.0;
            (plot_w * dy / dx + 110.0).clamp(200.0, 1400.0).round() as u32
        } else {
            (self.width_px as f64 * 0.62).round() as u32
        };
        (self.width_px, chart_h + legend_height(self))
    }
}

const LEGEND_FONT: u32 = 13;
const LEGEND_ROW_PX: u32 = 20;
const LEGEND_MARGIN_PX: i32 = 12;
const SWATCH_PX: i32 = 12;
const ENTRY_GAP_PX: i32 = 22;

fn legend_text_width(text: &str) -> i32 {
    register_fonts();
    ("sans-serif", LEGEND_FONT)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as i32)
        .unwrap_or(8 * text.chars().count() as i32)
}

/// The legend's entries (indices into `chart.legend`) by row, left to right, wrapped to the
/// figure's width.
fn legend_rows(chart: &Chart) -> Vec<Vec<usize>> {
    let avail = chart.width_px as i32 - 2 * LEGEND_MARGIN_PX;
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = avail;
    for (k, (label, _)) in chart.legend.iter().enumerate() {
        let w = SWATCH_PX + 6 + legend_text_width(label);
        match rows.last_mut() {
            Some(row) if used + ENTRY_GAP_PX + w <= avail => {
                row.push(k);
                used += ENTRY_GAP_PX + w;
            }
            _ => {
                rows.push(vec![k]);
                used = w;
            }
        }
    }
    rows
}

fn legend_height(chart: &Chart) -> u32 {
    match legend_rows(chart).len() as u32 {
        0 => 0,
        n => n * LEGEND_ROW_PX + 8,
    }
}

/// The report's colours, shared by every chapter's figures so a series looks the same in all of
/// them. Categorical series take the Okabe-Ito palette (Okabe & Ito 2008, "Color Universal
/// Design"), which stays distinguishable with the common colour-vision deficiencies; there is no
/// red or green in it to pair. Neutral greys mark published values, references and bands.
pub mod palette {
    use super::Rgb;
    pub const ORANGE: Rgb = (0xE6, 0x9F, 0x00);
    pub const SKY_BLUE: Rgb = (0x56, 0xB4, 0xE9);
    pub const BLUISH_GREEN: Rgb = (0x00, 0x9E, 0x73);
    pub const YELLOW: Rgb = (0xF0, 0xE4, 0x42);
    pub const BLUE: Rgb = (0x00, 0x72, 0xB2);
    pub const VERMILLION: Rgb = (0xD5, 0x5E, 0x00);
    pub const REDDISH_PURPLE: Rgb = (0xCC, 0x79, 0xA7);
    pub const BLACK: Rgb = (0x00, 0x00, 0x00);
    /// The categorical palette, in Okabe and Ito's order.
    pub const OKABE_ITO: [Rgb; 8] = [
        ORANGE,
        SKY_BLUE,
        BLUISH_GREEN,
        YELLOW,
        BLUE,
        VERMILLION,
        REDDISH_PURPLE,
        BLACK,
    ];
    /// Dark grey: published values and outlines.
    pub const GREY: Rgb = (90, 90, 90);
    /// Mid grey: reference lines, other series.
    pub const MID_GREY: Rgb = (120, 120, 120);
    /// Light grey: secondary series.
    pub const LIGHT_GREY: Rgb = (150, 150, 150);
    /// Very light grey: bands (mean ± SD of data).
    pub const BAND: Rgb = (225, 225, 225);
    /// Cells without a value in a map.
    pub const NO_DATA: Rgb = (230, 230, 230);
    /// The neutral colours (not categorical).
    pub const NEUTRAL: [Rgb; 5] = [GREY, MID_GREY, LIGHT_GREY, BAND, NO_DATA];

    /// The `k`-th colour of a list of categories (cyclic), ordered so that neighbours contrast:
    /// blue, orange, sky blue, vermillion, bluish green, reddish purple, yellow, black.
    pub fn categorical(k: usize) -> Rgb {
        const ORDER: [Rgb; 8] = [
            BLUE,
            ORANGE,
            SKY_BLUE,
            VERMILLION,
            BLUISH_GREEN,
            REDDISH_PURPLE,
            YELLOW,
            BLACK,
        ];
        ORDER[k % ORDER.len()]
    }
}

/// The viridis-like colour of `t` in [0, 1] (plotters' colormap, clamped).
pub fn colormap(t: f64) -> Rgb {
    use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
    let c: RGBColor = ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32);
    (c.0, c.1, c.2)
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A plotting failure (a backend error, as text).
#[derive(Debug, thiserror::Error)]
#[error("drawing figure {figure}: {message}")]
pub struct PlotError {
    pub figure: String,
    pub message: String,
}

/// A filled bar that the y range cuts: its centre, its end beyond the range, and whether that end
/// is above the range (else below).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClippedBar {
    pub x: f64,
    pub value: f64,
    pub above: bool,
}

/// The filled rectangles of `chart` with one end inside the y range and the other beyond it
/// (bars, not bands that span the whole range); each is drawn with a mark at the edge it crosses.
pub fn clipped_bars(chart: &Chart) -> Vec<ClippedBar> {
    let (lo, hi) = chart.y_range;
    let inside = |y: f64| (lo..=hi).contains(&y);
    chart
        .marks
        .iter()
        .filter_map(|m| match m {
            Mark::Rect {
                from,
                to,
                filled: true,
                ..
            } => {
                let (y0, y1) = (from.1.min(to.1), from.1.max(to.1));
                let x = 0.5 * (from.0 + to.0);
                if inside(y0) && y1 > hi {
                    Some(ClippedBar {
                        x,
                        value: y1,
                        above: true,
                    })
                } else if inside(y1) && y0 < lo {
                    Some(ClippedBar {
                        x,
                        value: y0,
                        above: false,
                    })
                } else {
                    None
                }
            }
            _ => None,
        })
        .collect()
}

/// A bar's value for its clip mark, to three significant figures or so.
fn short_number(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        trim_number(v)
    }
}

/// Where a clipped bar is: its category when the chart has categories, else its x.
fn bar_place(chart: &Chart, x: f64) -> String {
    let k = x.round();
    match chart.x_categories.get(k.max(0.0) as usize) {
        Some(c) if k >= 0.0 && !c.is_empty() => c.clone(),
        _ => format!("x = {}", trim_number(x)),
    }
}

/// A sentence on the clipped bars of `chart` (for its caption and description), if it has any.
pub fn clipped_note(chart: &Chart) -> Option<String> {
    let bars = clipped_bars(chart);
    if bars.is_empty() {
        return None;
    }
    let list: Vec<String> = bars
        .iter()
        .map(|b| {
            format!(
                "{} ({}, clipped at {})",
                bar_place(chart, b.x),
                short_number(b.value),
                trim_number(if b.above {
                    chart.y_range.1
                } else {
                    chart.y_range.0
                })
            )
        })
        .collect();
    let n = bars.len();
    Some(format!(
        "{} beyond the y axis, marked with a triangle and {} value at the edge: {}.",
        if n == 1 {
            "One bar reaches".to_string()
        } else {
            format!("{n} bars reach")
        },
        if n == 1 { "its" } else { "their" },
        list.join("; ")
    ))
}

fn range_text(r: (f64, f64)) -> String {
    format!("{} to {}", trim_number(r.0), trim_number(r.1))
}

/// One sentence on what `chart` plots: its axes and ranges, its categories, colour scale and
/// series (the SVG's `<desc>`), then the clipped bars if any.
pub fn description(chart: &Chart) -> String {
    let axis = |label: &str, fallback: &str| {
        if label.is_empty() {
            fallback.to_string()
        } else {
            label.to_string()
        }
    };
    let x = if chart.x_categories.is_empty() {
        format!(
            "{} on the x axis ({})",
            axis(&chart.x_label, "x"),
            range_text(chart.x_range)
        )
    } else {
        format!("the categories {}", chart.x_categories.join(", "))
    };
    let mut s = format!(
        "{} on the y axis ({}{}) against {x}",
        axis(&chart.y_label, "y"),
        range_text(chart.y_range),
        if chart.y_down {
            ", increasing downward"
        } else {
            ""
        },
    );
    if let Some(cb) = &chart.colorbar {
        let _ = write!(
            s,
            "; colour: {} from {}",
            cb.label,
            range_text((cb.min, cb.max))
        );
    }
    if !chart.legend.is_empty() {
        let names: Vec<&str> = chart.legend.iter().map(|(l, _)| l.as_str()).collect();
        let _ = write!(s, "; series: {}", names.join(", "));
    }
    s.push('.');
    if let Some(note) = clipped_note(chart) {
        s.push(' ');
        s.push_str(&note);
    }
    s
}

/// `s` with the XML special characters escaped.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// `svg` with `<title>` and `<desc>` right after its root element's start tag.
fn with_title(svg: &str, title: &str, desc: &str) -> String {
    let at = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
        .unwrap_or(0);
    format!(
        "{}\n<title>{}</title>\n<desc>{}</desc>{}",
        &svg[..at],
        xml_escape(title),
        xml_escape(desc),
        &svg[at..]
    )
}

fn draw_legend<DB: DrawingBackend>(
    chart: &Chart,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", LEGEND_FONT).into_font().color(&BLACK);
    for (r, row) in legend_rows(chart).iter().enumerate() {
        let y = 4 + (r as u32 * LEGEND_ROW_PX) as i32 + LEGEND_ROW_PX as i32 / 2;
        let mut x = LEGEND_MARGIN_PX;
        for &k in row {
            let (label, color) = &chart.legend[k];
            area.draw(&Rectangle::new(
                [(x, y - 5), (x + SWATCH_PX, y + 5)],
                rgb(*color).filled(),
            ))
            .map_err(|e| e.to_string())?;
            area.draw(&Rectangle::new(
                [(x, y - 5), (x + SWATCH_PX, y + 5)],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
            let text_x = x + SWATCH_PX + 6;
            area.draw(&plotters::element::Text::new(
                label.clone(),
                (text_x, y),
                font.pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
            ))
            .map_err(|e| e.to_string())?;
            x = text_x + legend_text_width(label) + ENTRY_GAP_PX;
        }
    }
    Ok(())
}

fn within(v: f64, (a, b): (f64, f64)) -> bool {
    a.min(b) <= v && v <= a.max(b)
}

/// The part of the segment `a`-`b` inside the rectangle `x` × `y` (Liang-Barsky), if any; an end
/// inside is returned as is.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0.min(x.1)),
        (dx, x.0.max(x.1) - a.0),
        (-dy, a.1 - y.0.min(y.1)),
        (dy, y.0.max(y.1) - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    if t0 >= t1 {
        return None;
    }
    let at = |t: f64| {
        if t <= 0.0 {
            a
        } else if t >= 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// The pieces of the polyline `points` inside the rectangle `x` × `y`. (Plotters would move the
/// points outside onto the nearest edge, bending a line that leaves the data area.)
pub fn clip_polyline(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = Vec::new();
    let mut piece: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        match clip_segment(w[0], w[1], x, y) {
            Some((p, q)) => {
                if piece.last() != Some(&p) {
                    if piece.len() > 1 {
                        pieces.push(std::mem::take(&mut piece));
                    }
                    piece = vec![p];
                }
                piece.push(q);
            }
            None => {
                if piece.len() > 1 {
                    pieces.push(std::mem::take(&mut piece));
                }
                piece.clear();
            }
        }
    }
    if piece.len() > 1 {
        pieces.push(piece);
    }
    pieces
}

fn draw_on<DB: DrawingBackend>(
    chart: &Chart,
    root: DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (w, h) = root.dim_in_pixel();
    let (upper, legend_area) = root.split_vertically(h as i32 - legend_height(chart) as i32);
    let (main, bar) = if chart.colorbar.is_some() {
        upper.split_horizontally(w as i32 - 90)
    } else {
        upper.split_horizontally(w as i32)
    };
    // With the y axis down, plot -y: depth grows downward and the labels print it positive.
    let sy = if chart.y_down { -1.0 } else { 1.0 };
    let fy = |(x, y): (f64, f64)| (x, sy * y);
    let (y0, y1) = if chart.y_down {
        (-chart.y_range.1, -chart.y_range.0)
    } else {
        chart.y_range
    };
    let mut ctx = ChartBuilder::on(&main)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(chart.x_range.0..chart.x_range.1, y0..y1)
        .map_err(|e| e.to_string())?;
    let categories = chart.x_categories.clone();
    let y_fmt = |v: &f64| trim_number(sy * *v);
    let mut mesh = ctx.configure_mesh();
    mesh.x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&y_fmt);
    let cat_fmt = move |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < categories.len() {
            categories[i as usize].clone()
        } else {
            String::new()
        }
    };
    if chart.x_categories.is_empty() {
        mesh.x_label_formatter(&|v| trim_number(*v));
        mesh.draw().map_err(|e| e.to_string())?;
    } else {
        mesh.x_labels(chart.x_categories.len() * 2 + 1)
            .x_label_formatter(&cat_fmt)
            .disable_x_mesh();
        mesh.draw().map_err(|e| e.to_string())?;
    }
    for m in &chart.marks {
        match m {
            Mark::Polyline {
                points,
                color,
                width,
            } => {
                let style = rgb(*color).stroke_width(*width);
                ctx.draw_series(
                    clip_polyline(points, chart.x_range, chart.y_range)
                        .into_iter()
                        .map(|piece| {
                            PathElement::new(piece.into_iter().map(fy).collect::<Vec<_>>(), style)
                        }),
                )
                .map_err(|e| e.to_string())?;
            }
            Mark::Points {
                points,
                color,
                size,
            } => {
                let c = rgb(*color);
                let inside =
                    |p: &&(f64, f64)| within(p.0, chart.x_range) && within(p.1, chart.y_range);
                ctx.draw_series(
                    points
                        .iter()
                        .filter(inside)
                        .map(|&p| Circle::new(fy(p), *size, c.filled())),
                )
                .map_err(|e| e.to_string())?;
            }
            Mark::Rect {
                from,
                to,
                color,
                filled,
            } => {
                let style = if *filled {
                    rgb(*color).filled()
                } else {
                    rgb(*color).stroke_width(2)
                };
                ctx.draw_series(std::iter::once(Rectangle::new([fy(*from), fy(*to)], style)))
                    .map_err(|e| e.to_string())?;
            }
            Mark::Text { at, text, color } => {
                ctx.draw_series(std::iter::once(plotters::element::Text::new(
                    text.clone(),
                    fy(*at),
                    ("sans-serif", 13).into_font().color(&rgb(*color)),
                )))
                .map_err(|e| e.to_string())?;
            }
        }
    }
    if !chart.y_down {
        draw_clip_marks(chart, &mut ctx)?;
    }
    draw_legend(chart, &legend_area)?;
    if let Some(cb) = &chart.colorbar {
        let mut bar_ctx = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(57)
            .margin_right(40)
            .y_label_area_size(0)
            .right_y_label_area_size(40)
            .build_cartesian_2d(0.0..1.0, cb.min..cb.max)
            .map_err(|e| e.to_string())?;
        bar_ctx
            .configure_mesh()
            .disable_x_axis()
            .disable_mesh()
            .y_desc(cb.label.as_str())
            .label_style(("sans-serif", 12))
            .y_label_formatter(&|v| trim_number(*v))
            .draw()
            .map_err(|e| e.to_string())?;
        let n = 100;
        bar_ctx
            .draw_series((0..n).map(|i| {
                let a = cb.min + (cb.max - cb.min) * i as f64 / n as f64;
                let b = cb.min + (cb.max - cb.min) * (i + 1) as f64 / n as f64;
                let c = colormap((i as f64 + 0.5) / n as f64);
                Rectangle::new([(0.0, a), (1.0, b)], rgb(c).filled())
            }))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// At the edge a clipped bar crosses: a black triangle pointing beyond it, and the bar's value
/// on a white label just inside.
fn draw_clip_marks<DB: DrawingBackend>(
    chart: &Chart,
    ctx: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 12).into_font().color(&BLACK);
    for b in clipped_bars(chart) {
        let (edge, s) = if b.above {
            (chart.y_range.1, 1)
        } else {
            (chart.y_range.0, -1)
        };
        let text = short_number(b.value);
        let half_w = legend_text_width(&text) / 2 + 3;
        // Pixel offsets from the edge (y grows downward on the canvas, so `s` points inward):
        // the tip on the edge, the base and the label inside.
        let (tip, base, label) = (0, 10 * s, (12 * s, 28 * s));
        let element = EmptyElement::at((b.x, edge))
            + Polygon::new(vec![(-6, base), (6, base), (0, tip)], BLACK.filled())
            + Rectangle::new(
                [
                    (-half_w, label.0.min(label.1)),
                    (half_w, label.0.max(label.1)),
                ],
                WHITE.filled(),
            )
            + plotters::element::Text::new(
                text,
                (0, (label.0 + label.1) / 2),
                font.pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
            );
        ctx.draw_series(std::iter::once(element))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A tick label without a needless ".0".
pub fn trim_number(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Renders `chart` as SVG text, with the chart's title as `<title>` and [`description`] as
/// `<desc>`.
pub fn svg(chart: &Chart, id: &str) -> Result<String, PlotError> {
    register_fonts();
    let mut out = String::new();
    {
        let backend = SVGBackend::with_string(&mut out, chart.size());
        draw_on(chart, backend.into_drawing_area()).map_err(|message| PlotError {
            figure: id.into(),
            message,
        })?;
    }
    Ok(with_title(&out, &chart.title, &description(chart)))
}

/// Renders `chart` as PNG bytes (RGB, deterministic).
pub fn png(chart: &Chart, id: &str) -> Result<Vec<u8>, PlotError> {
    register_fonts();
    let (w, h) = chart.size();
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let backend = BitMapBackend::with_buffer(&mut buffer, (w, h));
        draw_on(chart, backend.into_drawing_area()).map_err(|message| PlotError {
            figure: id.into(),
            message,
        })?;
    }
    Ok(crate::report::png::encode_rgb(w, h, &buffer))
}

/// A figure from a chart and its series CSV.
pub fn figure(
    chart: &Chart,
    id: &str,
    caption: &str,
    series_csv: String,
    with_png: bool,
    command: &str,
    inputs: &[&str],
) -> Result<Figure, PlotError> {
    Ok(Figure {
        id: id.into(),
        title: chart.title.clone(),
        caption: caption.into(),
        svg: svg(chart, id)?,
        png: if with_png {
            Some(png(chart, id)?)
        } else {
            None
        },
        series_csv,
        command: command.into(),
        inputs: inputs.iter().map(|s| s.to_string()).collect(),
    })
}

/// An oblique (orthographic, axonometric) view of 3D model coordinates for a 2D chart: `x`
/// mediolateral, `y` anteroposterior, `z` proximodistal (up on the page), seen from the direction
/// `c = (cos e sin a, cos e cos a, sin e)` (azimuth `a` from +y about z, elevation `e` above the
/// x-y plane). A point maps to its coordinates along the view's right and up directions, so
/// lengths parallel to the page keep their scale and nothing is mirrored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oblique {
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl Oblique {
    fn basis(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let (a, e) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        let c = [e.cos() * a.sin(), e.cos() * a.cos(), e.sin()];
        // right = (−c) × ẑ, normalised; up = right × (−c).
        let right = {
            let r = [-c[1], c[0], 0.0];
            let n = (r[0] * r[0] + r[1] * r[1]).sqrt().max(1e-12);
            [r[0] / n, r[1] / n, 0.0]
        };
        let f = [-c[0], -c[1], -c[2]];
        let up = [
            right[1] * f[2] - right[2] * f[1],
            right[2] * f[0] - right[0] * f[2],
            right[0] * f[1] - right[1] * f[0],
        ];
        (right, up, c)
    }

    /// The page coordinates (right, up) of `p`, mm.
    pub fn project(&self, p: [f64; 3]) -> (f64, f64) {
        let (r, u, _) = self.basis();
        let dot = |a: [f64; 3]| a[0] * p[0] + a[1] * p[1] + a[2] * p[2];
        (dot(r), dot(u))
    }

    /// The axis labels of a chart in this view.
    pub fn labels(&self) -> (String, String) {
        (
            format!(
                "across the view (mm; oblique view, azimuth {}°, elevation {}°)",
                trim_number(self.azimuth_deg),
                trim_number(self.elevation_deg)
            ),
            "up the view (mm)".to_string(),
        )
    }

    /// A triad of the model axes, `length` mm long from `origin`, each labelled at its tip
    /// with `names` (x, y, z).
    pub fn triad(&self, origin: [f64; 3], length: f64, names: [&str; 3]) -> Vec<Mark> {
        let o = self.project(origin);
        let mut marks = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let mut tip = origin;
            tip[k] += length;
            let t = self.project(tip);
            marks.push(Mark::Polyline {
                points: vec![o, t],
                color: palette::BLACK,
                width: 2,
            });
            marks.push(Mark::Text {
                at: t,
                text: (*name).to_string(),
                color: palette::BLACK,
            });
        }
        marks
    }

    /// A chart showing `points` (page coordinates) in this view with equal aspect and a margin of
    /// `pad` mm, `width_px` wide.
    pub fn chart(&self, title: &str, points: &[(f64, f64)], pad: f64, width_px: u32) -> Chart {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
        }
        let (xl, yl) = self.labels();
        let mut chart = Chart::new(title, &xl, &yl, (x0 - pad, x1 + pad), (y0 - pad, y1 + pad));
        chart.equal_aspect = true;
        chart.width_px = width_px;
        chart
    }
}

/// One series of a grouped bar chart: its label, colour and one optional `(mean, SD)` per category.
pub type BarSeries = (String, Rgb, Vec<Option<(f64, Option<f64>)>>);

/// A CSV field (RFC 4180): quoted, with inner quotes doubled, when it holds a comma, a quote or a
/// line break; as is otherwise.
pub fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// A grouped bar chart: one group per category, one bar per series (mean, with an SD whisker
/// where given), a zero line; returns the chart and its CSV (`category,series,mean,sd`).
pub fn grouped_bars(
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[BarSeries],
) -> (Chart, String) {
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 0.0;
    for (_, _, values) in series {
        for (m, sd) in values.iter().flatten() {
            let s = sd.unwrap_or(0.0);
            lo = lo.min(m - s);
            hi = hi.max(m + s);
        }
    }
    let pad = 0.1 * (hi - lo).max(1e-9);
    let n = categories.len() as f64;
    let mut chart = Chart::new(title, "", y_label, (-0.5, n - 0.5), (lo - pad, hi + pad));
    chart.x_categories = categories.to_vec();
    let width = 0.8 / series.len().max(1) as f64;
    let mut csv = String::from("category,series,mean,sd\n");
    for (j, (label, color, values)) in series.iter().enumerate() {
        for (k, v) in values.iter().enumerate() {
            let Some((m, sd)) = v else { continue };
            let _ = writeln!(
                csv,
                "{},{},{m},{}",
                csv_field(&categories[k]),
                csv_field(label),
                sd.map(|s| s.to_string()).unwrap_or_default()
            );
            let x0 = k as f64 - 0.4 + width * j as f64;
            chart.marks.push(Mark::Rect {
                from: (x0 + 0.05 * width, 0.0),
                to: (x0 + 0.95 * width, *m),
                color: *color,
                filled: true,
            });
            if let Some(s) = sd {
                let xc = x0 + 0.5 * width;
                chart.marks.push(Mark::Polyline {
                    points: vec![(xc, m - s), (xc, m + s)],
                    color: (0, 0, 0),
                    width: 1,
                });
            }
        }
        chart.legend.push((label.clone(), *color));
    }
    chart.marks.push(Mark::Polyline {
        points: vec![(-0.5, 0.0), (n - 0.5, 0.0)],
        color: (0, 0, 0),
        width: 1,
    });
    (chart, csv)
}

#[cfg(test)]
mod tests {
    use super::csv_field;

    #[test]
    fn csv_fields_with_commas_or_quotes_are_quoted() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        let line = format!("{},1\n", csv_field("DTI (the text, §4.4.2)"));
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes());
        let row = r.records().next().unwrap().unwrap();
        assert_eq!(&row[0], "DTI (the text, §4.4.2)");
        assert_eq!(row.len(), 2);
    }
}
