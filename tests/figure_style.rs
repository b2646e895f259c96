//! Figure style (issue 17): every SVG carries a non-empty `<title>` and `<desc>` right after its
//! root element, XML-escaped; the categorical palette is Okabe-Ito and the figures draw their
//! series with it; legends lie outside the data area; a bar that the axis range clips gets a mark
//! and a note in the description.

use fascicle::plot::{self, palette, Chart, Mark, Rgb};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The text between `<name>` and `</name>`, first occurrence.
fn element<'a>(svg: &'a str, name: &str) -> Option<&'a str> {
    let open = format!("<{name}>");
    let start = svg.find(&open)? + open.len();
    let end = svg[start..].find(&format!("</{name}>"))? + start;
    Some(&svg[start..end])
}

/// The value of attribute `name` in the tag `tag` (the text of one start tag).
fn attr(tag: &str, name: &str) -> Option<f64> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    tag[start..end].parse().ok()
}

/// Each `<text ...>` start tag of `svg` with its content, trimmed.
fn texts(svg: &str) -> Vec<(&str, &str)> {
    tags(svg, "text")
        .into_iter()
        .map(|tag| {
            let start = tag.as_ptr() as usize - svg.as_ptr() as usize + tag.len() + 1;
            let end = svg[start..].find("</text>").unwrap() + start;
            (tag, svg[start..end].trim())
        })
        .collect()
}

/// The start tags `<kind ...>` of `svg`.
fn tags<'a>(svg: &'a str, kind: &str) -> Vec<&'a str> {
    let open = format!("<{kind} ");
    svg.match_indices(&open)
        .map(|(i, _)| &svg[i..i + svg[i..].find('>').unwrap()])
        .collect()
}

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Asserts that `svg` opens with `<title>` and `<desc>`, both non-empty; returns them.
fn title_and_desc(svg: &str, what: &str) -> (String, String) {
    let root_end = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1));
    let root_end = root_end.unwrap_or_else(|| panic!("{what}: no <svg> element"));
    let rest = svg[root_end..].trim_start();
    assert!(
        rest.starts_with("<title>"),
        "{what}: <title> does not follow the root element"
    );
    let title = element(svg, "title").unwrap_or_default().trim().to_string();
    let desc = element(svg, "desc").unwrap_or_default().trim().to_string();
    assert!(!title.is_empty(), "{what}: empty <title>");
    assert!(!desc.is_empty(), "{what}: empty <desc>");
    assert!(
        rest[rest.find("</title>").unwrap() + 8..]
            .trim_start()
            .starts_with("<desc>"),
        "{what}: <desc> does not follow <title>"
    );
    (title, desc)
}

#[test]
fn the_categorical_palette_is_okabe_ito() {
    let want = [
        "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
    ];
    let got: Vec<String> = palette::OKABE_ITO.iter().map(|c| hex(*c)).collect();
    assert_eq!(got, want);
    let cycle: BTreeSet<Rgb> = (0..8).map(palette::categorical).collect();
    let all: BTreeSet<Rgb> = palette::OKABE_ITO.into_iter().collect();
    assert_eq!(
        cycle, all,
        "categorical() cycles through the Okabe-Ito colours"
    );
    assert_eq!(palette::categorical(8), palette::categorical(0));
}

fn two_series_chart() -> Chart {
    let mut chart = Chart::new(
        "Lengths <model> & \"data\"",
        "x (mm)",
        "y (°)",
        (0.0, 10.0),
        (0.0, 5.0),
    );
    chart.legend = vec![
        ("alpha".into(), palette::BLUE),
        ("beta".into(), palette::ORANGE),
    ];
    chart
}

#[test]
fn svg_has_escaped_title_and_desc_after_its_root() {
    let svg = plot::svg(&two_series_chart(), "t").unwrap();
    let (title, desc) = title_and_desc(&svg, "chart");
    assert_eq!(title, "Lengths &lt;model&gt; &amp; &quot;data&quot;");
    for part in ["y (°)", "x (mm)", "alpha", "beta"] {
        assert!(desc.contains(part), "desc names {part}: {desc}");
    }
    assert!(desc.ends_with('.'), "{desc}");
    assert!(!svg.contains("<model>"), "the title is escaped");
    // The PNG backend draws the same chart without error (the title is SVG-only).
    assert!(!plot::png(&two_series_chart(), "t").unwrap().is_empty());
}

#[test]
fn the_legend_lies_outside_the_data_area() {
    // A filled rectangle over the whole data area, in a colour nothing else uses.
    let mut chart = two_series_chart();
    let fill: Rgb = (0x12, 0x34, 0x56);
    chart.marks.push(Mark::Rect {
        from: (0.0, 0.0),
        to: (10.0, 5.0),
        color: fill,
        filled: true,
    });
    let svg = plot::svg(&chart, "t").unwrap();
    let area = tags(&svg, "rect")
        .into_iter()
        .find(|t| {
            t.to_uppercase()
                .contains(&format!("FILL=\"{}\"", hex(fill)))
        })
        .expect("the data-area rectangle");
    let (y, h) = (attr(area, "y").unwrap(), attr(area, "height").unwrap());
    assert!(h > 100.0, "the data area is drawn: {area}");
    for label in ["alpha", "beta"] {
        let (tag, _) = *texts(&svg)
            .iter()
            .find(|(_, t)| *t == label)
            .unwrap_or_else(|| panic!("no legend entry {label}"));
        let ty = attr(tag, "y").unwrap();
        assert!(
            ty > y + h,
            "legend entry {label} at y = {ty} is inside the data area ({y} to {})",
            y + h
        );
    }
}

#[test]
fn a_clipped_bar_gets_a_mark_and_a_note() {
    let mut chart = Chart::new("Bars", "", "%", (-0.5, 1.5), (0.0, 130.0));
    chart.x_categories = vec!["volume".into(), "PCSA".into()];
    for (x, top) in [(0.0, 90.0), (1.0, 180.0)] {
        chart.marks.push(Mark::Rect {
            from: (x - 0.2, 0.0),
            to: (x + 0.2, top),
            color: palette::BLUE,
            filled: true,
        });
    }
    // A band across the whole range is not a bar.
    chart.marks.push(Mark::Rect {
        from: (-0.5, -10.0),
        to: (1.5, 200.0),
        color: palette::BAND,
        filled: true,
    });
    let clipped = plot::clipped_bars(&chart);
    assert_eq!(clipped.len(), 1, "{clipped:?}");
    assert!(clipped[0].above && clipped[0].value == 180.0 && clipped[0].x == 1.0);
    let svg = plot::svg(&chart, "bars").unwrap();
    let (_, desc) = title_and_desc(&svg, "bars");
    assert!(
        desc.contains("PCSA (180, clipped at 130)"),
        "the desc names the clipped bar: {desc}"
    );
    assert!(svg.contains("<polygon"), "a triangle marks the clipped bar");
    assert!(
        texts(&svg).iter().any(|(_, t)| *t == "180"),
        "the bar's value is written"
    );
    chart.y_range = (-20.0, 250.0);
    assert!(plot::clipped_bars(&chart).is_empty());
    assert!(plot::clipped_note(&chart).is_none());
    assert!(!plot::svg(&chart, "bars").unwrap().contains("<polygon"));
}

#[test]
fn lines_leaving_the_data_area_are_cut_at_its_edge() {
    let (x, y) = ((0.0, 10.0), (0.0, 10.0));
    // In, out through the right edge, back in through the top edge.
    let pieces = plot::clip_polyline(&[(5.0, 5.0), (15.0, 5.0), (5.0, 15.0), (5.0, 8.0)], x, y);
    assert_eq!(
        pieces,
        vec![vec![(5.0, 5.0), (10.0, 5.0)], vec![(5.0, 10.0), (5.0, 8.0)]]
    );
    assert!(plot::clip_polyline(&[(-5.0, 1.0), (-1.0, 9.0)], x, y).is_empty());
    assert!(plot::clip_polyline(&[(1.0, f64::NAN), (2.0, 2.0)], x, y).is_empty());
    let through = plot::clip_polyline(&[(-10.0, 5.0), (20.0, 5.0)], x, y);
    assert_eq!(through, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fascicle-style-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The colours of the `fill` and `stroke` attributes of `svg`, upper-case hex.
fn colours(svg: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for key in ["fill=\"#", "stroke=\"#"] {
        for (i, _) in svg.match_indices(key) {
            let start = i + key.len() - 1;
            out.insert(svg[start..start + 7].to_uppercase());
        }
    }
    out
}

fn svgs(dir: &Path) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .map(|p| {
            (
                p.file_stem().unwrap().to_string_lossy().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn chapter_3s_figures_have_titles_descriptions_and_the_palette() {
    let out = scratch("ch3");
    let run = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args([
            "build",
            "--chapter",
            "ch3",
            "--quiet",
            "--no-cache",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let figures = svgs(&out.join("figures"));
    assert!(figures.len() >= 9, "{} SVGs", figures.len());
    for (name, svg) in &figures {
        title_and_desc(svg, name);
    }
    // The figures without a colour scale draw only Okabe-Ito colours, greys and white.
    let mut allowed: BTreeSet<String> = palette::OKABE_ITO.iter().map(|c| hex(*c)).collect();
    allowed.extend(palette::NEUTRAL.iter().map(|c| hex(*c)));
    allowed.insert("#FFFFFF".into());
    for name in [
        "ch3_fig3_1b_model_frontal",
        "ch3_fig3_1b_model_sagittal",
        "ch3_fig3_1c_fibre_vectors",
        "ch3_fibre_vectors_sagittal",
        "ch3_fig3_3_comparison",
        "ch3_guide_tradeoff_length",
        "ch3_guide_tradeoff_pennation",
    ] {
        let svg = &figures.iter().find(|(n, _)| n == name).unwrap().1;
        let stray: Vec<String> = colours(svg).difference(&allowed).cloned().collect();
        assert!(stray.is_empty(), "{name} draws {stray:?}");
    }
    // Figure 3.3 draws percentages of the cadaver on a 0-130 % axis: a bar beyond it is marked and
    // named in the description, and only then.
    let svg = &figures
        .iter()
        .find(|(n, _)| n == "ch3_fig3_3_comparison")
        .unwrap()
        .1;
    let (_, desc) = title_and_desc(svg, "ch3_fig3_3_comparison");
    let csv = std::fs::read_to_string(out.join("figures/ch3_fig3_3_comparison.csv")).unwrap();
    let beyond = csv
        .lines()
        .skip(1)
        .flat_map(|row| {
            let v: Vec<f64> = row
                .rsplit(',')
                .take(4)
                .map(|x| x.parse().unwrap())
                .collect();
            // rsplit: guides, reproduced, published, cadaver.
            (0..3).map(move |k| 100.0 * v[k] / v[3])
        })
        .filter(|pct| *pct > 130.0)
        .count();
    assert_eq!(
        desc.matches("clipped at 130").count(),
        beyond,
        "{beyond} bars beyond 130 %: {desc}"
    );
    assert_eq!(
        svg.matches("<polygon").count(),
        beyond,
        "one mark per clipped bar"
    );
    let _ = std::fs::remove_dir_all(&out);
}
