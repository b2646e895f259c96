//! Appendix 2 of the dissertation against the reference CSV (issue 17): every numeric cell of the
//! six Appendix 2 tables, as printed in the dissertation text, is a row of
//! `chapters/dissertation-numbers.csv` with the same table, printed column and printed row label,
//! and the same value written to the same number of decimals; and every Appendix 2 row of the CSV
//! is such a cell (nothing in the CSV that the text does not print).
//!
//! The text is `tests/reference/appendix2.txt`, a verbatim excerpt of the dissertation text (its
//! first line names the source; when the project's shared seed is next to the repository the test
//! also checks the excerpt against it). The text's tables are as the PDF extraction left them:
//! row labels split over several lines (3D tables), labels printed one row off their values and a
//! second "# of ..." pair of labels for the all-fascicle rows ("(repeated label)" in the CSV), the
//! 3D locations 6-10 columns shifted against their header, the first percentage-error table's
//! title printed after it. The CSV names each cell by the header and label *as printed*, which is
//! what this test matches; it does not reinterpret the shifts.

use std::collections::{BTreeMap, BTreeSet};

const FIXTURE: &str = "tests/reference/appendix2.txt";
const CSV: &str = "chapters/dissertation-numbers.csv";
/// Where the project's shared copy of the dissertation text lives, when it is there.
const SEED: &str = "../shared/seed/000_0267a58caacd2816.txt";

/// The tables in the order the text prints them, with the index into [`LOCATIONS`] of their five
/// column locations (each an Initial and a Final column).
const TABLES: [(&str, usize); 6] = [
    ("Linearized fascicle measurements (locations 1-5)", 0),
    ("Linearized fascicle measurements (locations 6-10)", 1),
    ("3D fascicle measurements (locations 1-5)", 0),
    ("3D fascicle measurements (locations 6-10)", 1),
    (
        "Percentage error of linearized fascicle measurements (locations 1-5)",
        0,
    ),
    (
        "Percentage error of linearized fascicle measurements (locations 6-10)",
        1,
    ),
];
const LOCATIONS: [[&str; 5]; 2] = [
    ["[0,30]", "[15,30]", "[0,15]", "[-15,0]", "[0,0]"],
    ["[15,0]", "[0,-15]", "[-15,-30]", "[0,-30]", "[15,5]"],
];
const STATES: [&str; 2] = ["Initial", "Final"];

/// A cell's name: table title, printed column (`[0,30] Initial`), printed row label.
type Key = (String, String, String);

/// A row label as the CSV writes it: TeX markup resolved, whitespace collapsed, `≥75%`.
fn normalise_label(s: &str) -> String {
    let s = s
        .replace('$', "")
        .replace("\\pm", "±")
        .replace("\\geq", "≥");
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace("≥ ", "≥")
}

/// Every value cell of the tables in `text` (the excerpt, header line included), by name, as
/// printed (`N/A` cells too). Panics on a table row that does not have ten value cells.
fn text_cells(text: &str) -> BTreeMap<Key, String> {
    let mut cells = BTreeMap::new();
    let mut table: Option<usize> = None;
    let mut pending: Vec<&str> = Vec::new();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    for line in text.lines() {
        let c: Vec<&str> = line.split('\t').collect();
        if c[0].starts_with("Architecture measurement") {
            table = Some(table.map_or(0, |t| t + 1));
            assert!(table.unwrap() < TABLES.len(), "more than six tables");
            pending.clear();
            seen.clear();
            continue;
        }
        let Some(t) = table else { continue };
        if line.trim().is_empty() {
            pending.clear();
            continue;
        }
        if c[0].trim().is_empty() {
            continue; // the Initial / Final line
        }
        let mut values = c[1..].to_vec();
        while values.last().is_some_and(|v| v.trim().is_empty()) {
            values.pop();
        }
        if values.is_empty() {
            pending.push(c[0]); // a label continued on the next line, or a title
            continue;
        }
        pending.push(c[0]);
        let mut label = normalise_label(&pending.join(" "));
        pending.clear();
        if !seen.insert(label.clone()) {
            label.push_str(" (repeated label)");
        }
        let (title, locations) = TABLES[t];
        assert_eq!(
            values.len(),
            10,
            "{title}, row {label:?}: ten value cells, got {values:?}"
        );
        for (k, v) in values.iter().enumerate() {
            let column = format!("{} {}", LOCATIONS[locations][k / 2], STATES[k % 2]);
            cells.insert(
                (title.to_string(), column, label.clone()),
                v.trim().to_string(),
            );
        }
    }
    assert_eq!(
        table,
        Some(TABLES.len() - 1),
        "the excerpt has the six tables"
    );
    cells
}

/// A printed cell as a number: `-16%` → `-16`; `None` for a cell that is not one (`N/A`).
fn numeric(cell: &str) -> Option<&str> {
    let t = cell.strip_suffix('%').unwrap_or(cell);
    t.parse::<f64>().ok().map(|_| t)
}

/// The decimals a token is printed with.
fn decimals(token: &str) -> usize {
    token.split_once('.').map_or(0, |(_, d)| d.len())
}

/// The cell a CSV source names: `Appendix 2, "<title>", col [0,30] location / Initial, printed
/// row label "<label>"` (or `..., row "<label>"`, or `printed under header col [15,0] Initial
/// (reconstructed: ...), printed row label "<label>"`): the column is the header as printed.
fn source_key(source: &str) -> Option<Key> {
    let title = source.split('"').nth(1)?;
    let col = source.find("col ")? + 4;
    let end = col + source[col..].find(']')? + 1;
    let rest = &source[end..];
    let state = match (rest.find("Initial"), rest.find("Final")) {
        (Some(i), Some(f)) => STATES[usize::from(f < i)],
        (Some(_), None) => STATES[0],
        (None, Some(_)) => STATES[1],
        (None, None) => return None,
    };
    let label_at = source
        .rfind("row label \"")
        .map(|i| i + "row label \"".len())
        .or_else(|| source.rfind("row \"").map(|i| i + "row \"".len()))?;
    let label = source[label_at..].strip_suffix('"')?;
    Some((
        title.to_string(),
        format!("{} {state}", &source[col..end]),
        label.to_string(),
    ))
}

/// One Appendix 2 row of the CSV.
struct CsvRow {
    id: String,
    value: String,
    decimals: usize,
}

/// The CSV's Appendix 2 rows (id `app2.*`) by the cell their source names; panics on a source
/// it cannot read and on two rows naming one cell.
fn csv_cells(path: &str) -> BTreeMap<Key, CsvRow> {
    let mut reader = csv::Reader::from_path(path).expect("the reference CSV");
    let header = reader.headers().expect("a header").clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("the CSV has a `{name}` column"))
    };
    let (id, value, dec, source) = (
        column("id"),
        column("value"),
        column("decimals"),
        column("source"),
    );
    let mut out = BTreeMap::new();
    for record in reader.records() {
        let r = record.expect("a CSV row");
        if !r[id].starts_with("app2.") {
            continue;
        }
        let key = source_key(&r[source])
            .unwrap_or_else(|| panic!("{}: cannot read its source {:?}", &r[id], &r[source]));
        let row = CsvRow {
            id: r[id].to_string(),
            value: r[value].to_string(),
            decimals: r[dec].parse().expect("decimals is an integer"),
        };
        if let Some(other) = out.insert(key.clone(), row) {
            panic!("{} and another row both name {key:?}", other.id);
        }
    }
    out
}

/// What is wrong between the text's cells and the CSV's rows, one line each.
fn mismatches(text: &BTreeMap<Key, String>, csv: &BTreeMap<Key, CsvRow>) -> Vec<String> {
    let mut out = Vec::new();
    for (key, cell) in text {
        let Some(token) = numeric(cell) else { continue };
        match csv.get(key) {
            None => out.push(format!(
                "{key:?}: the text prints {cell}, the CSV has no row"
            )),
            Some(row) if row.value != token || row.decimals != decimals(token) => {
                out.push(format!(
                    "{key:?}: the text prints {cell}, the CSV's {} has {} ({} decimals)",
                    row.id, row.value, row.decimals
                ))
            }
            Some(_) => {}
        }
    }
    for (key, row) in csv {
        if text.get(key).is_none_or(|c| numeric(c).is_none()) {
            out.push(format!(
                "{}: names {key:?}, which the text does not print as a number ({:?})",
                row.id,
                text.get(key)
            ));
        }
    }
    out
}

#[test]
fn every_appendix2_number_of_the_text_is_in_the_csv() {
    let text = std::fs::read_to_string(FIXTURE).expect("the Appendix 2 excerpt");
    let cells = text_cells(&text);
    let numbers = cells.values().filter(|c| numeric(c).is_some()).count();
    // Six tables of ten columns; most of the 560 cells are numbers, the rest N/A.
    assert_eq!(cells.len(), 560, "cells of the six tables");
    assert!(numbers > 400, "{numbers} numeric cells");
    let csv = csv_cells(CSV);
    let wrong = mismatches(&cells, &csv);
    for w in &wrong {
        eprintln!("{w}");
    }
    assert!(
        wrong.is_empty(),
        "{} of the {numbers} numbers of Appendix 2 and the {} Appendix 2 rows of the CSV disagree \
         (listed above)",
        wrong.len(),
        csv.len()
    );
    // The row of the transcription gap (issue 17): mean PA of all fascicles, locations 6-10.
    let gap: Vec<&str> = csv
        .iter()
        .filter(|((t, _, l), _)| t == TABLES[5].0 && l == "mean PA (all fascicles in FOV)")
        .map(|(_, r)| r.value.as_str())
        .collect();
    assert_eq!(gap.len(), 10, "the ten cells of the once-missing row");
}

#[test]
fn the_excerpt_is_verbatim_from_the_seed_when_it_is_there() {
    let Ok(seed) = std::fs::read_to_string(SEED) else {
        eprintln!("SKIPPED: {SEED} is not there (a clone without the shared folder)");
        return;
    };
    let text = std::fs::read_to_string(FIXTURE).expect("the Appendix 2 excerpt");
    let (_, body) = text.split_once('\n').expect("a header line");
    let start = seed
        .find("\nAppendix 2: Percentage difference")
        .expect("the seed has Appendix 2's title");
    assert_eq!(
        body.trim_end(),
        seed[start + 1..].trim_end(),
        "the excerpt is the seed's text from Appendix 2's title to its end"
    );
}

#[test]
fn a_wrong_missing_or_extra_number_is_caught() {
    let text = std::fs::read_to_string(FIXTURE).expect("the Appendix 2 excerpt");
    let csv = csv_cells(CSV);
    // A number changed in the text.
    let changed = text_cells(&text.replacen("\t-184%\t", "\t-185%\t", 1));
    assert_eq!(mismatches(&changed, &csv).len(), 1);
    // The same number with another printed precision.
    let precision = text_cells(&text.replace("\t0.85347\t", "\t0.853470\t"));
    assert_eq!(mismatches(&precision, &csv).len(), 2, "two cells print it");
    // The row of the transcription gap missing from the CSV.
    let mut gap = csv_cells(CSV);
    gap.retain(|(t, _, l), _| !(t == TABLES[5].0 && l == "mean PA (all fascicles in FOV)"));
    assert_eq!(mismatches(&text_cells(&text), &gap).len(), 10);
    // A CSV row for a cell the text prints as N/A.
    let na = text_cells(&text.replacen("\t-88%\t", "\tN/A\t", 1));
    assert_eq!(mismatches(&na, &csv).len(), 1);
}

#[test]
fn labels_and_sources_are_read_as_the_csv_writes_them() {
    assert_eq!(
        normalise_label("# of 3D fascicles \\geq 75% present in FOV"),
        "# of 3D fascicles ≥75% present in FOV"
    );
    assert_eq!(normalise_label("mean $FL \\pm std$."), "mean FL ± std.");
    let key = source_key(
        "Appendix 2, \"3D fascicle measurements (locations 6-10)\", printed under header col \
         [0,-30] Final (reconstructed: [15,0] (duplicate column) Final), printed row label \
         \"mean PA ± std.\"",
    );
    assert_eq!(
        key,
        Some((
            TABLES[3].0.to_string(),
            "[0,-30] Final".to_string(),
            "mean PA ± std.".to_string()
        ))
    );
    assert_eq!(numeric("-16%"), Some("-16"));
    assert_eq!(numeric("N/A!"), None);
}
