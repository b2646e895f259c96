//! Figures drawn with plotters: a small vocabulary of marks (polylines, points, rectangles, text)
//! on a 2D chart, rendered to SVG (always) and PNG (on request) with the DejaVu Sans font embedded
//! in the binary, so a machine with no fonts renders the same figures. Each figure keeps the
//! plotted series as CSV (DESIGN.md, "The report").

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

/// A chart: axes, marks and legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Keep one data unit the same length on both axes (geometry views).
    pub equal_aspect: bool,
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
            width_px: 800,
            marks: Vec::new(),
            legend: Vec::new(),
            colorbar: None,
            x_categories: Vec::new(),
        }
    }

    fn size(&self) -> (u32, u32) {
        if self.equal_aspect {
            let dx = (self.x_range.1 - self.x_range.0).abs().max(1e-9);
            let dy = (self.y_range.1 - self.y_range.0).abs().max(1e-9);
            let plot_w = self.width_px as f64 - 140.0;
            let h = (plot_w * dy / dx + 110.0).clamp(200.0, 1400.0);
            (self.width_px, h.round() as u32)
        } else {
            (self.width_px, (self.width_px as f64 * 0.62).round() as u32)
        }
    }
}

/// The report's colours, shared by every chapter's figures so a series looks the same in all of
/// them.
pub mod palette {
    use super::Rgb;
    pub const BLUE: Rgb = (40, 90, 200);
    pub const RED: Rgb = (200, 40, 40);
    pub const GREEN: Rgb = (40, 150, 60);
    pub const ORANGE: Rgb = (230, 140, 20);
    pub const PURPLE: Rgb = (130, 60, 170);
    pub const BLACK: Rgb = (0, 0, 0);
    /// Dark grey: published values and outlines.
    pub const GREY: Rgb = (90, 90, 90);
    /// Mid grey: reference lines, other series.
    pub const MID_GREY: Rgb = (120, 120, 120);
    /// Light grey: secondary series.
    pub const LIGHT_GREY: Rgb = (150, 150, 150);
    /// Very light grey: bands (mean ± SD of data).
    pub const BAND: Rgb = (225, 225, 225);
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

fn draw_on<DB: DrawingBackend>(
    chart: &Chart,
    root: DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (main, bar) = if chart.colorbar.is_some() {
        let (w, _) = root.dim_in_pixel();
        root.split_horizontally(w as i32 - 90)
    } else {
        let (w, _) = root.dim_in_pixel();
        root.split_horizontally(w as i32)
    };
    let mut ctx = ChartBuilder::on(&main)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(
            chart.x_range.0..chart.x_range.1,
            chart.y_range.0..chart.y_range.1,
        )
        .map_err(|e| e.to_string())?;
    let categories = chart.x_categories.clone();
    let mut mesh = ctx.configure_mesh();
    mesh.x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&|v| trim_number(*v));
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
                ctx.draw_series(std::iter::once(PathElement::new(
                    points.clone(),
                    rgb(*color).stroke_width(*width),
                )))
                .map_err(|e| e.to_string())?;
            }
            Mark::Points {
                points,
                color,
                size,
            } => {
                let c = rgb(*color);
                ctx.draw_series(points.iter().map(|&p| Circle::new(p, *size, c.filled())))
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
                ctx.draw_series(std::iter::once(Rectangle::new([*from, *to], style)))
                    .map_err(|e| e.to_string())?;
            }
            Mark::Text { at, text, color } => {
                ctx.draw_series(std::iter::once(plotters::element::Text::new(
                    text.clone(),
                    *at,
                    ("sans-serif", 13).into_font().color(&rgb(*color)),
                )))
                .map_err(|e| e.to_string())?;
            }
        }
    }
    if !chart.legend.is_empty() {
        for (label, color) in &chart.legend {
            let c = rgb(*color);
            ctx.draw_series(std::iter::once(Rectangle::new(
                [
                    (chart.x_range.0, chart.y_range.0),
                    (chart.x_range.0, chart.y_range.0),
                ],
                c.filled(),
            )))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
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

/// Renders `chart` as SVG text.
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
    Ok(out)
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
