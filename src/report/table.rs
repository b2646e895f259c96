//! One table model for HTML and Markdown: the dissertation's rows and columns, each cell either
//! text or a graded comparison (reproduced against published) resolved at render time from the
//! registry and the chapter's printed numbers, so that a table cannot disagree with
//! `results.json`. A printed mean whose SD is graded too (`sd_quantity`) shows both: the
//! reproduced mean ± SD against the printed one, the mean's grade and the SD's grade (the row
//! `<id>.sd` of the every-number page, by the same rule).

use super::grade::{grade, Grade, Verdict};
use super::published::{Published, Role};
use super::quantity::Registry;
use serde::Serialize;
use std::collections::BTreeSet;

/// A cell as a chapter describes it.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Text(String),
    /// The printed number with this reference id, against the quantity it is keyed to.
    Graded {
        id: String,
    },
    /// Another quantity (an alternative beside the one graded, for example another formulation)
    /// graded against the printed number `id` by the same rule; shown, not counted in the
    /// chapter's grades.
    Against {
        quantity: String,
        id: String,
    },
    /// A reproduced quantity with no printed counterpart (shown with `decimals`); `absent` is
    /// shown when the run legitimately emits no such quantity (an empty subset), otherwise a
    /// missing quantity is flagged as one.
    Value {
        quantity: String,
        decimals: usize,
        absent: Option<String>,
    },
}

impl Cell {
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }
    pub fn graded(id: impl Into<String>) -> Cell {
        Cell::Graded { id: id.into() }
    }
    /// [`Cell::Against`]: `quantity` graded against the printed number `id`.
    pub fn against(quantity: impl Into<String>, id: impl Into<String>) -> Cell {
        Cell::Against {
            quantity: quantity.into(),
            id: id.into(),
        }
    }
    pub fn value(quantity: impl Into<String>, decimals: usize) -> Cell {
        Cell::Value {
            quantity: quantity.into(),
            decimals,
            absent: None,
        }
    }
    /// [`Cell::value`], showing `absent` where the quantity is not emitted.
    pub fn value_or(quantity: impl Into<String>, decimals: usize, absent: &str) -> Cell {
        Cell::Value {
            quantity: quantity.into(),
            decimals,
            absent: Some(absent.into()),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub label: String,
    pub cells: Vec<Cell>,
}

/// A table of a chapter.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Stable id, e.g. `ch3.fig3_3`.
    pub id: String,
    pub title: String,
    pub caption: String,
    /// Column headers (the first header names the row-label column).
    pub columns: Vec<String>,
    pub rows: Vec<Row>,
    /// The command that regenerates it, and the inputs it used.
    pub command: String,
    pub inputs: Vec<String>,
}

impl Table {
    pub fn new(id: &str, title: &str, caption: &str, columns: &[&str]) -> Table {
        Table {
            id: id.into(),
            title: title.into(),
            caption: caption.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
            command: String::new(),
            inputs: Vec::new(),
        }
    }

    pub fn row(&mut self, label: &str, cells: Vec<Cell>) -> &mut Table {
        self.rows.push(Row {
            label: label.into(),
            cells,
        });
        self
    }
}

/// The dissertation's rule for a cell of a table it prints: graded where it prints the number,
/// the reproduced value where it prints none, and "N/A" (as the text says) where neither exists.
pub struct Cells<'a> {
    /// The ids of the chapter's printed numbers.
    pub ids: BTreeSet<&'a str>,
    pub registry: &'a Registry,
}

impl<'a> Cells<'a> {
    pub fn new(published: &'a Published, registry: &'a Registry) -> Cells<'a> {
        Cells {
            ids: published.number.iter().map(|n| n.id.as_str()).collect(),
            registry,
        }
    }

    /// Graded when `id` is printed; else the value of `quantity` when emitted; else "N/A".
    pub fn cell(&self, id: &str, quantity: &str, decimals: usize) -> Cell {
        if self.ids.contains(id) {
            Cell::graded(id)
        } else if self.registry.get(quantity).is_some() {
            Cell::value(quantity, decimals)
        } else {
            Cell::text("N/A")
        }
    }

    /// The value of `quantity`, or "N/A".
    pub fn value(&self, quantity: &str, decimals: usize) -> Cell {
        self.cell("", quantity, decimals)
    }
}

/// A cell ready for a template.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderedCell {
    /// Plain text, or the reproduced value.
    pub text: String,
    /// The printed value (graded cells only).
    pub published: Option<String>,
    /// "+1.2 (+2.3 %)" (graded cells only).
    pub deviation: Option<String>,
    /// 0-3, or `None` (text, values, inputs).
    pub grade: Option<u8>,
    pub grade_label: Option<String>,
    pub why: Option<String>,
    /// The printed SD's own verdict, where it is graded (`sd_quantity`).
    pub sd: Option<Box<RenderedCell>>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderedRow {
    pub label: String,
    pub cells: Vec<RenderedCell>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderedTable {
    pub id: String,
    pub title: String,
    pub caption: String,
    pub columns: Vec<String>,
    pub rows: Vec<RenderedRow>,
    pub command: String,
    pub inputs: Vec<String>,
}

/// Formats `v` with `decimals` decimals (a count, at 0 decimals, as an integer), never as a
/// negative zero, and a value too small for the precision in scientific notation.
pub fn fixed(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        return "n/a".into();
    }
    // A value too small for the precision (a shear modulus of 5e-4 MPa at one decimal) in
    // scientific notation instead of a misleading 0.0.
    // Below 1e-12 it is round-off of a difference, printed as zero.
    if v.abs() >= 1e-12 && v.is_finite() && v.abs() < 0.5 * 10f64.powi(-(decimals as i32)) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The deviation of `v` to show at `decimals`: none for an input used as printed (it would read
/// "+0 (+0.0 %)").
pub fn shown_deviation(v: &Verdict, decimals: usize) -> Option<f64> {
    v.deviation
        .filter(|d| v.role != Role::Input || d.abs() >= 0.5 * 10f64.powi(-(decimals as i32)))
}

/// Resolves one cell against the registry and the printed numbers.
pub fn render_cell(cell: &Cell, registry: &Registry, published: &Published) -> RenderedCell {
    match cell {
        Cell::Text(t) => RenderedCell {
            text: t.clone(),
            published: None,
            deviation: None,
            grade: None,
            grade_label: None,
            why: None,
            sd: None,
        },
        Cell::Value {
            quantity,
            decimals,
            absent,
        } => RenderedCell {
            text: registry
                .value(quantity)
                .map(|v| fixed(v, *decimals))
                .or_else(|| absent.clone())
                .unwrap_or_else(|| format!("missing quantity {quantity}")),
            published: None,
            deviation: None,
            grade: None,
            grade_label: None,
            why: None,
            sd: None,
        },
        Cell::Graded { id } => graded_cell(id, None, registry, published),
        Cell::Against { quantity, id } => graded_cell(id, Some(quantity), registry, published),
    }
}

/// The printed number `id` graded against `quantity`, or against the quantity it is keyed to.
fn graded_cell(
    id: &str,
    quantity: Option<&str>,
    registry: &Registry,
    published: &Published,
) -> RenderedCell {
    match published.by_id(id) {
        None => RenderedCell {
            text: format!("unknown printed number {id}"),
            published: None,
            deviation: None,
            grade: Some(0),
            grade_label: Some(Grade::NotReproduced.label().into()),
            why: Some("the table names a number published.toml lacks".into()),
            sd: None,
        },
        Some(n) => {
            let reproduced = quantity
                .or(n.quantity.as_deref())
                .and_then(|q| registry.value(q));
            // The SD is the keyed quantity's: another quantity graded against the mean has none.
            let sd = n.sd_number().filter(|_| quantity.is_none()).map(|s| {
                let r = s.quantity.as_deref().and_then(|q| registry.value(q));
                let shown = n.printed_sd().unwrap_or_default();
                Box::new(rendered_verdict(&grade(&s, r), s.shown_decimals(), &shown))
            });
            RenderedCell {
                sd,
                ..rendered_verdict(
                    &grade(n, reproduced),
                    n.shown_decimals(),
                    &n.printed_with_sd(),
                )
            }
        }
    }
}

/// `+1.2 (+2.3 %)`: the deviation shown at `decimals`, relative to a non-zero printed value.
fn deviation_text(v: &Verdict, decimals: usize) -> Option<String> {
    let sign = |x: f64| if x >= 0.0 { "+" } else { "" };
    match (shown_deviation(v, decimals), v.published) {
        (Some(d), Some(p)) if p != 0.0 => Some(format!(
            "{}{} ({}{} %)",
            sign(d),
            fixed(d, decimals),
            sign(d),
            fixed(100.0 * d / p.abs(), 1)
        )),
        (Some(d), _) => Some(format!("{}{}", sign(d), fixed(d, decimals))),
        _ => None,
    }
}

fn rendered_verdict(v: &Verdict, decimals: usize, published: &str) -> RenderedCell {
    RenderedCell {
        text: v
            .reproduced
            .map(|r| fixed(r, decimals))
            .unwrap_or_else(|| "—".into()),
        published: Some(published.to_string()),
        deviation: deviation_text(v, decimals),
        grade: v.grade.map(|g| g.number()),
        grade_label: Some(match (v.grade, v.role) {
            (Some(g), _) => g.label().to_string(),
            (None, Role::Context) => "context".into(),
            (None, _) => "input".into(),
        }),
        why: Some(v.why.clone()),
        sd: None,
    }
}

/// Resolves a whole table.
pub fn render_table(table: &Table, registry: &Registry, published: &Published) -> RenderedTable {
    RenderedTable {
        id: table.id.clone(),
        title: table.title.clone(),
        caption: table.caption.clone(),
        columns: table.columns.clone(),
        rows: table
            .rows
            .iter()
            .map(|r| RenderedRow {
                label: r.label.clone(),
                cells: r
                    .cells
                    .iter()
                    .map(|c| render_cell(c, registry, published))
                    .collect(),
            })
            .collect(),
        command: table.command.clone(),
        inputs: table.inputs.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Tolerance;

    #[test]
    fn small_values_keep_their_magnitude_and_zeros_lose_their_sign() {
        assert_eq!(fixed(5e-4, 1), "5.0e-4");
        assert_eq!(fixed(1.0 / 3.0, 1), "0.3");
        assert_eq!(fixed(-0.01, 1), "-1.0e-2");
        assert_eq!(fixed(-0.04, 1), "-4.0e-2");
        assert_eq!(fixed(-0.06, 1), "-0.1");
        assert_eq!(fixed(-3e-15, 2), "0.00");
        assert_eq!(fixed(0.0, 2), "0.00");
    }

    #[test]
    fn a_mean_with_a_graded_sd_shows_both_verdicts() {
        let toml = "[[number]]\nid = \"t.fl\"\nprinted = \"55.30\"\ndecimals = 2\nsd = 6.4\nunit = \"mm\"\nsource = \"s\"\ndescription = \"d\"\nrole = \"result\"\nquantity = \"fl\"\nsd_quantity = \"fl_sd\"\n[number.acceptable]\nrel = 0.1\nreason = \"r\"\n";
        let published = Published::parse(std::path::Path::new("p.toml"), toml).unwrap();
        let mut registry = Registry::new();
        registry.add("fl", "mm", 55.301, "", Tolerance::EXACT);
        registry.add("fl_sd", "mm", 4.0, "", Tolerance::EXACT);
        registry.add("other", "mm", 50.0, "", Tolerance::EXACT);
        let c = render_cell(&Cell::graded("t.fl"), &registry, &published);
        let sd = c.sd.as_deref().expect("the SD's verdict");
        assert_eq!((c.text.as_str(), sd.text.as_str()), ("55.30", "4.00"));
        assert_eq!(c.published.as_deref(), Some("55.30 ± 6.40"));
        assert_eq!(sd.published.as_deref(), Some("6.40"));
        // The grades are those of the every-number page: the mean's and the row `t.fl.sd`.
        let graded = published.graded();
        assert_eq!(
            c.grade,
            grade(&graded[0], Some(55.301)).grade.map(Grade::number)
        );
        assert_eq!(
            sd.grade,
            grade(&graded[1], Some(4.0)).grade.map(Grade::number)
        );
        assert_eq!((c.grade, sd.grade), (Some(3), Some(2)));
        // Another quantity against the mean has no SD of its own to show.
        let other = render_cell(&Cell::against("other", "t.fl"), &registry, &published);
        assert!(other.sd.is_none());
        assert_eq!(other.published.as_deref(), Some("55.30 ± 6.40"));
    }

    #[test]
    fn a_value_cell_flags_a_missing_quantity_unless_its_absence_is_expected() {
        let mut registry = Registry::new();
        registry.add("a.b", "mm", 1.23456, "", Tolerance::EXACT);
        let published = Published::default();
        let text = |cell: Cell| render_cell(&cell, &registry, &published).text;
        assert_eq!(text(Cell::value("a.b", 2)), "1.23");
        assert_eq!(text(Cell::value("a.c", 2)), "missing quantity a.c");
        assert_eq!(text(Cell::value_or("a.c", 2, "none")), "none");
        assert_eq!(text(Cell::value_or("a.b", 1, "none")), "1.2");
    }
}
