//! Renders a build's chapter reports into the files a reader opens: the HTML report (a landing
//! page with the grading rules, the scorecard and the lists of tables and figures; a page per
//! chapter with its figures linked from `../figures/`; a page per chapter of every printed number;
//! the text's inconsistencies; offline and script-free, `pages.rs` numbers and links them), one
//! Markdown file per chapter, `results.json` (every named quantity with its published value and
//! grade), `grades.json` and `manifest.json` (versions, input hashes, settings, output hashes).
//! Nothing rendered here holds a timestamp, so two builds give the same bytes.

use super::grade::{grade, GradeSummary};
use super::inconsistencies::{self, link_items, link_short_references, Form};
use super::pages::{self, Heading, ScoreLine};
use super::published::Role;
use super::table::{fixed, render_table, shown_deviation, RenderedTable};
use crate::chapter::{sha256_hex, ChapterReport};
use crate::inputs::InputError;
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;

const PAGE_HTML: &str = include_str!("../../templates/page.html.tera");
const REPORT_HTML: &str = include_str!("../../templates/report.html.tera");
const CHAPTER_HTML: &str = include_str!("../../templates/chapter.html.tera");
const NUMBERS_HTML: &str = include_str!("../../templates/numbers.html.tera");
const INCONSISTENCIES_HTML: &str = include_str!("../../templates/inconsistencies.html.tera");
const INCONSISTENCIES_MD: &str = include_str!("../../chapters/DISSERTATION-INCONSISTENCIES.md");
const CHAPTER_MD: &str = include_str!("../../templates/chapter.md.tera");
const TABLE_HTML: &str = include_str!("../../templates/table.html.tera");
const TABLE_MD: &str = include_str!("../../templates/table.md.tera");

/// A rendering failure (a template error names the template and the line).
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("template {name}: {message}")]
    Template { name: String, message: String },
}

/// One printed number with its verdict, for the "every printed number" table.
#[derive(Debug, Clone, Serialize)]
struct NumberRow {
    id: String,
    description: String,
    source: String,
    unit: String,
    printed: String,
    reproduced: String,
    deviation: String,
    grade: Option<u8>,
    role: String,
    /// Why this grade, with the text's inconsistencies as Markdown links (the .md file).
    why: String,
    /// The same as HTML (escaped, the inconsistencies linked).
    why_html: String,
}

/// A chapter ready for the templates.
#[derive(Debug, Clone, Serialize)]
struct RenderedChapter {
    id: String,
    title: String,
    /// "Chapter 3", for the navigation bar.
    short: String,
    /// Its page ("ch3.html") and its every-number page ("ch3-numbers.html").
    page: String,
    numbers_page: String,
    /// The narrative's numbered headings, then the three sections every chapter page ends with.
    headings: Vec<Heading>,
    closing: [Heading; 3],
    scorecard: Vec<ScoreLine>,
    summary: String,
    narrative_md: String,
    narrative_html: String,
    tables: Vec<RenderedTable>,
    tables_md: Vec<String>,
    tables_html: Vec<String>,
    figures: Vec<RenderedFigure>,
    numbers: Vec<NumberRow>,
}

#[derive(Debug, Clone, Serialize)]
struct RenderedFigure {
    id: String,
    title: String,
    caption: String,
    has_png: bool,
    command: String,
    inputs: Vec<String>,
}

fn tera() -> tera::Tera {
    let mut t = tera::Tera::default();
    t.register_filter(
        "fixed",
        |x: tera::Value, kwargs: tera::Kwargs, _: &tera::State| -> tera::TeraResult<String> {
            let n = kwargs.get::<i64>("n")?.unwrap_or(2).max(0) as usize;
            // A quantity this run did not emit is none (see `narrative_values`).
            Ok(x.as_f64()
                .map_or_else(|| "n/a".to_string(), |x| fixed(x, n)))
        },
    );
    t.register_filter(
        "mdcell",
        |x: &str, _: tera::Kwargs, _: &tera::State| -> String {
            x.replace('|', "\\|").replace('\n', " ")
        },
    );
    t
}

/// Renders one page from `template` (named `name`, whose extension sets the escaping) with the
/// report's filters (for pages outside the report, e.g. `fascicle probe`'s).
pub fn render_page(
    name: &str,
    template: &str,
    context: &tera::Context,
) -> Result<String, RenderError> {
    render_one(name, template, context)
}

fn render_one(name: &str, template: &str, context: &tera::Context) -> Result<String, RenderError> {
    render_with(&[(name, template)], name, context)
}

/// Renders `name`, one of `templates` (which may extend or include the others).
fn render_with(
    templates: &[(&str, &str)],
    name: &str,
    context: &tera::Context,
) -> Result<String, RenderError> {
    let mut t = tera();
    t.add_raw_templates(templates.iter().copied())
        .and_then(|_| t.render(name, context))
        .map_err(|e| RenderError::Template {
            name: name.to_string(),
            message: error_chain(&e),
        })
}

/// A tera error and its causes, one line each (tera's Debug form dumps the whole template).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(&format!("; {c}"));
        cause = c.source();
    }
    crate::quote::clip_lines(&out)
}

/// Parses a chapter's narrative template (`path`) at load, before anything is computed, so a
/// syntax error is an input error naming the file (and tera's line and column), not a failure
/// after the whole computation.
pub fn check_template(path: &std::path::Path, template: &str) -> Result<(), InputError> {
    let mut t = tera();
    t.add_raw_template("narrative", template)
        .map(|_| ())
        .map_err(|e| {
            InputError::new(
                path,
                "",
                format!("a valid tera template: {}", error_chain(&e)),
            )
        })
}

/// The values of every quantity by name, for narrative templates (`{{ v["ch3.x"] | fixed(n=2) }}`).
fn values(ch: &ChapterReport) -> BTreeMap<String, f64> {
    ch.registry
        .iter()
        .map(|q| (q.name.clone(), q.value))
        .collect()
}

/// The every-number page that lists printed number `id`: this chapter's when it prints it, else the
/// chapter its id names (`ch4.…` → `ch4-numbers.html`; Appendix 2 is chapter 5's).
fn numbers_page_of(ch: &ChapterReport, id: &str) -> String {
    let chapter = if ch.published.by_id(id).is_some() {
        ch.id.as_str()
    } else if id.starts_with("app2.") {
        "ch5"
    } else {
        id.split('.').next().unwrap_or(&ch.id)
    };
    format!("{chapter}-numbers.html")
}

fn number_rows(ch: &ChapterReport, summary: &mut GradeSummary) -> Vec<NumberRow> {
    ch.published
        .graded()
        .iter()
        .map(|n| {
            let reproduced = n.quantity.as_deref().and_then(|q| ch.registry.value(q));
            let v = grade(n, reproduced);
            if n.same_as.is_some() {
                summary.repeats += 1;
            } else {
                summary.add(&v);
            }
            let d = n.shown_decimals();
            NumberRow {
                id: n.id.clone(),
                description: n.description.clone(),
                source: n.source.clone(),
                unit: shown_unit(&n.unit),
                printed: n.printed_with_sd(),
                reproduced: v
                    .reproduced
                    .map(|r| fixed(r, d))
                    .unwrap_or_else(|| "—".into()),
                deviation: shown_deviation(&v, d)
                    .map(|x| format!("{}{}", if x >= 0.0 { "+" } else { "" }, fixed(x, d)))
                    .unwrap_or_default(),
                grade: v.grade.map(|g| g.number()),
                role: match n.role {
                    Role::Result => "result",
                    Role::Input => "input",
                    Role::Context => "context",
                }
                .to_string(),
                why: n.same_as.as_ref().map_or(String::new(), |first| {
                    format!("Repeats `{first}`, graded by the same rule and counted there. ")
                }) + &link_items(&v.why, Form::Markdown),
                why_html: n.same_as.as_ref().map_or(String::new(), |first| {
                    format!(
                        "Repeats <a href=\"{}#{first}\"><code>{first}</code></a>, graded by the same rule and counted there. ",
                        numbers_page_of(ch, first)
                    )
                }) + &link_items(&escape_html(&v.why), Form::Html),
            }
        })
        .collect()
}

/// The quantity names a narrative template reads (`v["name"]`), in order, without repeats.
pub fn narrative_references(template: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut rest = template;
    while let Some(start) = rest.find("v[\"") {
        rest = &rest[start + 3..];
        let Some(end) = rest.find("\"]") else { break };
        let name = rest[..end].to_string();
        if !names.contains(&name) {
            names.push(name);
        }
        rest = &rest[end..];
    }
    names
}

/// The narrative values with every name the template reads: a quantity this run did not emit
/// (an empty subset, a state the FE did not reach) is none, shown as "n/a", and listed.
fn narrative_values(ch: &ChapterReport) -> (BTreeMap<String, Option<f64>>, Vec<String>) {
    let mut v: BTreeMap<String, Option<f64>> =
        values(ch).into_iter().map(|(k, x)| (k, Some(x))).collect();
    let mut missing = Vec::new();
    for name in narrative_references(&ch.narrative_template) {
        if !v.contains_key(&name) {
            v.insert(name.clone(), None);
            missing.push(name);
        }
    }
    (v, missing)
}

/// A unit as a reader writes it ("deg" → "°", "cm^2" → "cm²").
fn shown_unit(unit: &str) -> String {
    match unit {
        "deg" => "°".into(),
        "ratio" => String::new(),
        u => u.replace("^2", "²").replace("^3", "³"),
    }
}

/// "51.67 mm", "11.96°" (no space before a degree sign).
fn with_unit(value: &str, unit: &str) -> String {
    match unit {
        "°" => format!("{value}°"),
        "" => value.to_string(),
        u => format!("{value} {u}"),
    }
}

/// The scorecard of `ch`: each `[[headline]]` claim with its number's row.
fn scorecard(ch: &ChapterReport, numbers: &[NumberRow]) -> Vec<ScoreLine> {
    ch.published
        .headline
        .iter()
        .filter_map(|h| {
            let row = numbers.iter().find(|r| r.id == h.number)?;
            let verdict = match row.grade {
                Some(3) => "3: reproduced",
                Some(2) => "2: acceptable difference",
                Some(1) => "1: unacceptable difference",
                Some(_) => "0: not reproduced",
                None => "not graded",
            };
            Some(ScoreLine {
                claim: h.claim.clone(),
                id: row.id.clone(),
                published: with_unit(&row.printed, &row.unit),
                reproduced: with_unit(&row.reproduced, &row.unit),
                grade: row.grade,
                verdict: verdict.to_string(),
            })
        })
        .collect()
}

fn render_chapter(ch: &ChapterReport) -> Result<RenderedChapter, RenderError> {
    let mut ctx = tera::Context::new();
    let (v, missing) = narrative_values(ch);
    ctx.insert("v", &v);
    let mut narrative = render_one(
        &format!("{}/chapter.md", ch.id),
        &ch.narrative_template,
        &ctx,
    )?;
    if !missing.is_empty() {
        narrative.push_str(&format!(
            "\n*Named by this chapter's text but not computed in this run (where the text shows one, it reads n/a):* {}.\n",
            missing
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let number = pages::chapter_number(&ch.id);
    let (narrative, headings) = pages::number_headings(&narrative, &number);
    let sections = headings.iter().filter(|h| h.level == 2).count();
    let mut summary = GradeSummary::default();
    let numbers = number_rows(ch, &mut summary);
    let mut tables: Vec<RenderedTable> = ch
        .tables
        .iter()
        .map(|t| render_table(t, &ch.registry, &ch.published))
        .collect();
    for cell in tables
        .iter_mut()
        .flat_map(|t| t.rows.iter_mut())
        .flat_map(|r| r.cells.iter_mut())
    {
        cell.why = cell.why.as_deref().map(|w| link_items(w, Form::Plain));
        if let Some(sd) = cell.sd.as_mut() {
            sd.why = sd.why.as_deref().map(|w| link_items(w, Form::Plain));
        }
    }
    let mut tables_md = Vec::new();
    let mut tables_html = Vec::new();
    for t in &tables {
        let mut c = tera::Context::new();
        c.insert("t", t);
        tables_md.push(render_one("table.md", TABLE_MD, &c)?);
        tables_html.push(render_one("table.html", TABLE_HTML, &c)?);
    }
    Ok(RenderedChapter {
        id: ch.id.clone(),
        title: ch.title.clone(),
        short: format!("Chapter {number}"),
        page: format!("{}.html", ch.id),
        numbers_page: format!("{}-numbers.html", ch.id),
        closing: pages::closing_sections(&number, sections),
        headings,
        scorecard: scorecard(ch, &numbers),
        summary: summary.line(),
        narrative_html: pages::with_top_links(&link_items(
            &link_short_references(&markdown_to_html(&narrative), Form::Html),
            Form::Html,
        )),
        narrative_md: link_items(
            &link_short_references(&narrative, Form::Markdown),
            Form::Markdown,
        ),
        tables,
        tables_md,
        tables_html,
        figures: ch
            .figures
            .iter()
            .map(|f| RenderedFigure {
                id: f.id.clone(),
                title: f.title.clone(),
                caption: f.caption.clone(),
                has_png: f.png.is_some(),
                command: f.command.clone(),
                inputs: f.inputs.clone(),
            })
            .collect(),
        numbers,
    })
}

/// Renders the report page `template` (which extends `page.html`) with `context` and the pages
/// every navigation bar links.
fn render_report_page(
    name: &str,
    template: &str,
    context: &mut tera::Context,
    chapters: &[RenderedChapter],
) -> Result<String, RenderError> {
    context.insert("pages", chapters);
    context.insert("version", env!("CARGO_PKG_VERSION"));
    render_with(&[("page.html", PAGE_HTML), (name, template)], name, context)
}

/// The rendered files of a build, by path relative to the output folder.
pub fn render(chapters: &[ChapterReport]) -> Result<BTreeMap<String, Vec<u8>>, RenderError> {
    let mut files: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let rendered: Vec<RenderedChapter> = chapters
        .iter()
        .map(render_chapter)
        .collect::<Result<_, _>>()?;
    for (ch, r) in chapters.iter().zip(&rendered) {
        for f in &ch.figures {
            files.insert(format!("figures/{}.svg", f.id), f.svg.clone().into_bytes());
            files.insert(
                format!("figures/{}.csv", f.id),
                f.series_csv.clone().into_bytes(),
            );
            if let Some(png) = &f.png {
                files.insert(format!("figures/{}.png", f.id), png.clone());
            }
        }
        for (name, bytes) in &ch.exports {
            files.insert(format!("exports/{}/{name}", ch.id), bytes.clone());
        }
        let mut c = tera::Context::new();
        c.insert("ch", r);
        files.insert(
            format!("report/{}.md", ch.id),
            render_one("chapter.md", CHAPTER_MD, &c)?.into_bytes(),
        );
    }
    for r in &rendered {
        let mut c = tera::Context::new();
        c.insert("ch", r);
        let page = render_report_page("chapter.html", CHAPTER_HTML, &mut c, &rendered)?;
        files.insert(format!("report/{}", r.page), page.into_bytes());
        let page = render_report_page("numbers.html", NUMBERS_HTML, &mut c, &rendered)?;
        files.insert(format!("report/{}", r.numbers_page), page.into_bytes());
    }
    let mut c = tera::Context::new();
    c.insert("chapters", &rendered);
    files.insert(
        "report/index.html".into(),
        render_report_page("report.html", REPORT_HTML, &mut c, &rendered)?.into_bytes(),
    );
    let mut c = tera::Context::new();
    c.insert("body", &inconsistencies::page_body(INCONSISTENCIES_MD));
    files.insert(
        format!("report/{}", inconsistencies::PAGE),
        render_report_page(
            "inconsistencies.html",
            INCONSISTENCIES_HTML,
            &mut c,
            &rendered,
        )?
        .into_bytes(),
    );
    files.insert(
        "report/results.json".into(),
        results_json(chapters).into_bytes(),
    );
    files.insert(
        "report/grades.json".into(),
        grades_json(chapters).into_bytes(),
    );
    let manifest = manifest_json(chapters, &files);
    files.insert("report/manifest.json".into(), manifest.into_bytes());
    Ok(files)
}

/// `grades.json`: per chapter, every printed number with its grade, and the counts the report's
/// header prints, both from the one grading pass the header uses (`number_rows`), so a reader
/// can recount them.
pub fn grades_json(chapters: &[ChapterReport]) -> String {
    let mut out = serde_json::Map::new();
    for ch in chapters {
        let mut summary = GradeSummary::default();
        let rows = number_rows(ch, &mut summary);
        let numbers: serde_json::Map<String, serde_json::Value> = ch
            .published
            .graded()
            .iter()
            .zip(&rows)
            .map(|(n, r)| {
                (
                    n.id.clone(),
                    json!({
                        "quantity": n.quantity,
                        "printed": n.printed,
                        "reproduced": n.quantity.as_deref().and_then(|q| ch.registry.value(q)).map(finite_or_null),
                        "grade": r.grade,
                        "role": r.role,
                        "repeat_of": n.same_as,
                    }),
                )
            })
            .collect();
        out.insert(
            ch.id.clone(),
            json!({
                "summary": {
                    "grade_3": summary.reproduced,
                    "grade_2": summary.acceptable,
                    "grade_1": summary.unacceptable,
                    "grade_0": summary.not_reproduced,
                    "inputs": summary.inputs,
                    "context": summary.context,
                    "repeats": summary.repeats,
                    "line": summary.line(),
                },
                "numbers": numbers,
            }),
        );
    }
    serde_json::to_string_pretty(&serde_json::Value::Object(out)).expect("serialisable") + "\n"
}

/// `results.json`: every named quantity → value, unit, published (or null), grade (or null).
pub fn results_json(chapters: &[ChapterReport]) -> String {
    let mut out = serde_json::Map::new();
    for ch in chapters {
        for q in ch.registry.iter() {
            let numbers: Vec<_> = ch.published.for_quantity(&q.name).collect();
            let first = numbers
                .iter()
                .find(|n| n.role == Role::Result)
                .or(numbers.first());
            let verdict = first.map(|n| grade(n, Some(q.value)));
            out.insert(
                q.name.clone(),
                json!({
                    "value": finite_or_null(q.value),
                    "unit": q.unit,
                    "description": q.description,
                    "published": first.and_then(|n| n.value()),
                    "published_ids": numbers.iter().map(|n| n.id.clone()).collect::<Vec<_>>(),
                    "grade": verdict.and_then(|v| v.grade.map(|g| g.number())),
                }),
            );
        }
    }
    serde_json::to_string_pretty(&serde_json::Value::Object(out)).expect("serialisable") + "\n"
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() {
        json!(v)
    } else {
        serde_json::Value::Null
    }
}

fn manifest_json(chapters: &[ChapterReport], files: &BTreeMap<String, Vec<u8>>) -> String {
    let chapters_json: serde_json::Map<String, serde_json::Value> = chapters
        .iter()
        .map(|ch| {
            (
                ch.id.clone(),
                json!({
                    "inputs": ch.inputs.iter().map(|(p, h)| json!({"path": p, "sha256": h})).collect::<Vec<_>>(),
                    "settings": ch.settings,
                    "quantities": ch.registry.len(),
                }),
            )
        })
        .collect();
    let outputs: BTreeMap<&String, String> =
        files.iter().map(|(k, v)| (k, sha256_hex(v))).collect();
    let m = json!({
        "program": "fascicle",
        "version": env!("CARGO_PKG_VERSION"),
        "git_commit": env!("FASCICLE_GIT_COMMIT"),
        "source_hash": env!("FASCICLE_SOURCE_HASH"),
        "step_hash": env!("FASCICLE_STEP_HASH"),
        "chapters": chapters_json,
        "outputs_sha256": outputs,
        "note": "timings are in timings.json, the one output that differs between runs",
    });
    serde_json::to_string_pretty(&m).expect("serialisable") + "\n"
}

/// A small Markdown-to-HTML converter for the narratives: `#` headings, paragraphs, `- ` lists,
/// `**bold**`, `*italic*` and `` `code` ``. Text is HTML-escaped first.
pub fn markdown_to_html(md: &str) -> String {
    let mut html = String::new();
    let mut paragraph: Vec<String> = Vec::new();
    let mut item: Option<Vec<String>> = None;
    let mut in_list = false;
    let flush_paragraph = |paragraph: &mut Vec<String>, html: &mut String| {
        if !paragraph.is_empty() {
            html.push_str(&format!("<p>{}</p>\n", inline(&paragraph.join(" "))));
            paragraph.clear();
        }
    };
    let flush_item = |item: &mut Option<Vec<String>>, html: &mut String| {
        if let Some(lines) = item.take() {
            html.push_str(&format!("<li>{}</li>\n", inline(&lines.join(" "))));
        }
    };
    for line in md.lines() {
        let t = line.trim_end();
        if let Some(text) = t.strip_prefix("- ") {
            flush_paragraph(&mut paragraph, &mut html);
            flush_item(&mut item, &mut html);
            if !in_list {
                html.push_str("<ul>\n");
                in_list = true;
            }
            item = Some(vec![text.trim().to_string()]);
            continue;
        }
        if let (Some(lines), true) = (item.as_mut(), t.starts_with("  ") && !t.trim().is_empty()) {
            lines.push(t.trim().to_string());
            continue;
        }
        if in_list {
            flush_item(&mut item, &mut html);
            html.push_str("</ul>\n");
            in_list = false;
        }
        if t.is_empty() {
            flush_paragraph(&mut paragraph, &mut html);
        } else if let Some(level) = heading_level(t) {
            flush_paragraph(&mut paragraph, &mut html);
            let text = t[level..].trim();
            let l = level.min(6);
            // A numbered heading ("3.2 Results", `pages::number_headings`) gets its anchor.
            let id = text
                .split_once(' ')
                .map(|(n, _)| n)
                .filter(|n| n.contains('.') && n.chars().all(|c| c.is_ascii_digit() || c == '.'))
                .map(|n| format!(" id=\"{}\"", pages::anchor(n)))
                .unwrap_or_default();
            html.push_str(&format!("<h{l}{id}>{}</h{l}>\n", inline(text)));
        } else {
            paragraph.push(t.trim().to_string());
        }
    }
    flush_paragraph(&mut paragraph, &mut html);
    flush_item(&mut item, &mut html);
    if in_list {
        html.push_str("</ul>\n");
    }
    html
}

fn heading_level(line: &str) -> Option<usize> {
    let n = line.chars().take_while(|&c| c == '#').count();
    (n > 0 && line[n..].starts_with(' ')).then_some(n)
}

/// The inline Markdown of one paragraph (`**bold**`, `*italic*`, `` `code` ``), escaped, as HTML.
pub fn inline(text: &str) -> String {
    let escaped = escape_html(text);
    let mut out = String::new();
    let mut rest = escaped.as_str();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**") {
            if let Some(end) = r.find("**") {
                out.push_str(&format!("<strong>{}</strong>", &r[..end]));
                rest = &r[end + 2..];
                continue;
            }
        }
        if let Some(r) = rest.strip_prefix('`') {
            if let Some(end) = r.find('`') {
                out.push_str(&format!("<code>{}</code>", &r[..end]));
                rest = &r[end + 1..];
                continue;
            }
        }
        if let Some(r) = rest.strip_prefix('*') {
            if let Some(end) = r.find('*') {
                if end > 0 {
                    out.push_str(&format!("<em>{}</em>", &r[..end]));
                    rest = &r[end + 1..];
                    continue;
                }
            }
        }
        let c = rest.chars().next().expect("non-empty");
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// Escapes the five HTML-special characters (as the figures' SVG text is escaped).
pub fn escape_html(text: &str) -> String {
    crate::plot::xml_escape(text)
}

#[cfg(test)]
mod tests {
    use super::{markdown_to_html, narrative_references, render_one};

    #[test]
    fn a_quantity_the_run_did_not_emit_renders_as_not_available() {
        let template = "a {{ v[\"x.a\"] | fixed(n=1) }} b {{ v[\"x.b\"] | fixed(n=1) }}";
        assert_eq!(narrative_references(template), vec!["x.a", "x.b"]);
        let mut v = std::collections::BTreeMap::new();
        v.insert("x.a".to_string(), Some(1.25));
        v.insert("x.b".to_string(), None::<f64>);
        let mut ctx = tera::Context::new();
        ctx.insert("v", &v);
        assert_eq!(render_one("t", template, &ctx).unwrap(), "a 1.2 b n/a");
        // A condition on a missing quantity is an error, never silently true or false.
        assert!(render_one("t", "{% if v[\"x.b\"] > 0 %}yes{% endif %}", &ctx).is_err());
    }

    #[test]
    fn list_items_keep_their_continuation_lines() {
        let html =
            markdown_to_html("Intro **bold**.\n\n- first line\n  continued\n- second\n\nAfter.\n");
        assert_eq!(
            html,
            "<p>Intro <strong>bold</strong>.</p>\n<ul>\n<li>first line continued</li>\n<li>second</li>\n</ul>\n<p>After.</p>\n"
        );
    }
}
