//! The built report as a reader's browser shows it (issue 17). The whole report is built with the
//! command line (`fascicle build`, every chapter) into `target/browser/site/`, reusing the step
//! cache the chapter 4-6 tests share (`target/tmp/.fascicle-cache`), so in a full
//! `cargo test --release` it costs little beyond rendering, in whatever order the tests run.
//!
//! Without a browser, on every HTML page of the report: every internal link resolves (`#id` to an
//! element of the page, a relative link to a file of the report or, as the report built into the
//! repository sees it, to a file of the repository, `page.html#id` to an element of that page;
//! `#` and `#top` are the top of the page), every `<img>` names a file that exists (or
//! a data URI) and decodes with a non-zero size, every `<figure>` has a title (a non-empty
//! `<figcaption>`, or an inline SVG's `<title>`) and something to show (an SVG with a size and a
//! drawing, an image, a table), and every inline SVG outside a figure has a `<title>`. A copy of
//! the page with one link broken must fail the checks.
//!
//! With headless Chromium (`/usr/bin/chromium`; skipped, saying so, when it is absent): the same
//! link and figure checks on the DOM Chromium parsed (`--dump-dom`); then a probe page written by
//! this test (not part of the report, which stays script-free) loads the landing page in an
//! iframe and reads what was rendered: the size of every inline SVG and of its drawing, and the
//! natural size of every image; and a screenshot of the top of the page is written to
//! `target/browser/top.png`. The page's size and its load time (the landing page's
//! `performance.timing`, and the wall time of one `--dump-dom`) are measurements, printed and
//! written to `target/browser/measurements.json`, not asserted: the tests of this project never
//! assert wall-clock times (issue 17's target is under 1 MB and under 2 s).

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
/// A hang guard for one Chromium run (not a performance bound).
const CHROMIUM_LIMIT: Duration = Duration::from_secs(180);

// ---------------------------------------------------------------------------------------------
// A small HTML reader: enough for the report's generated markup and for Chromium's serialisation.

/// One element: its tag name (lower case), attributes, parent and children, and its own text.
#[derive(Debug, Default)]
struct Element {
    name: String,
    attrs: BTreeMap<String, String>,
    parent: Option<usize>,
    children: Vec<usize>,
    text: String,
}

/// A parsed page; element 0 is the document.
#[derive(Debug)]
struct Page {
    elements: Vec<Element>,
}

const VOID: [&str; 14] = [
    "area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "param", "source",
    "track", "wbr",
];
/// Elements whose content is text, not markup.
const RAW_TEXT: [&str; 4] = ["script", "style", "textarea", "title"];

fn decode_entities(s: &str) -> String {
    if !s.contains('&') {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        let end = rest.find(';').filter(|&e| e <= 10);
        let decoded = end.and_then(|e| {
            let name = &rest[1..e];
            match name {
                "amp" => Some('&'),
                "lt" => Some('<'),
                "gt" => Some('>'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                "nbsp" => Some('\u{a0}'),
                _ => name
                    .strip_prefix("#x")
                    .or_else(|| name.strip_prefix("#X"))
                    .and_then(|h| u32::from_str_radix(h, 16).ok())
                    .or_else(|| name.strip_prefix('#').and_then(|d| d.parse().ok()))
                    .and_then(char::from_u32),
            }
        });
        match (decoded, end) {
            (Some(c), Some(e)) => {
                out.push(c);
                rest = &rest[e + 1..];
            }
            _ => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The attributes of a start tag's inside (after the name, before `>`).
fn parse_attrs(s: &str) -> BTreeMap<String, String> {
    let mut attrs = BTreeMap::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        while i < b.len() && (b[i].is_ascii_whitespace() || b[i] == b'/') {
            i += 1;
        }
        let start = i;
        while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b'=' && b[i] != b'/' {
            i += 1;
        }
        if start == i {
            break;
        }
        let name = s[start..i].to_ascii_lowercase();
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let mut value = String::new();
        if i < b.len() && b[i] == b'=' {
            i += 1;
            while i < b.len() && b[i].is_ascii_whitespace() {
                i += 1;
            }
            if i < b.len() && (b[i] == b'"' || b[i] == b'\'') {
                let q = b[i];
                let v0 = i + 1;
                i = v0;
                while i < b.len() && b[i] != q {
                    i += 1;
                }
                value = decode_entities(&s[v0..i.min(b.len())]);
                i += 1;
            } else {
                let v0 = i;
                while i < b.len() && !b[i].is_ascii_whitespace() {
                    i += 1;
                }
                value = decode_entities(&s[v0..i]);
            }
        }
        attrs.entry(name).or_insert(value);
    }
    attrs
}

/// The end of a tag that starts at `from` (the index of its `>`), quotes honoured.
fn tag_end(html: &str, from: usize) -> Option<usize> {
    let mut quote = None;
    for (i, c) in html[from..].char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(from + i),
            _ => {}
        }
    }
    None
}

/// Where the end tag `</name` of a raw-text element starts, searching from `from`.
fn close_tag(html: &str, from: usize, name: &str) -> usize {
    let mut at = from;
    while let Some(i) = html[at..].find("</") {
        let start = at + i;
        let tag = html.as_bytes().get(start + 2..start + 2 + name.len());
        if tag.is_some_and(|t| t.eq_ignore_ascii_case(name.as_bytes())) {
            return start;
        }
        at = start + 2;
    }
    html.len()
}

impl Page {
    fn parse(html: &str) -> Page {
        let mut elements = vec![Element::default()];
        let mut open: Vec<usize> = vec![0];
        let mut at = 0;
        while at < html.len() {
            let Some(lt) = html[at..].find('<').map(|i| at + i) else {
                elements[*open.last().unwrap()]
                    .text
                    .push_str(&decode_entities(&html[at..]));
                break;
            };
            elements[*open.last().unwrap()]
                .text
                .push_str(&decode_entities(&html[at..lt]));
            let rest = &html[lt..];
            if rest.starts_with("<!--") {
                at = rest.find("-->").map_or(html.len(), |e| lt + e + 3);
                continue;
            }
            if rest.starts_with("<!") || rest.starts_with("<?") {
                at = rest.find('>').map_or(html.len(), |e| lt + e + 1);
                continue;
            }
            let Some(gt) = tag_end(html, lt) else { break };
            let inside = &html[lt + 1..gt];
            at = gt + 1;
            if let Some(name) = inside.strip_prefix('/') {
                let name = name.trim().to_ascii_lowercase();
                if let Some(pos) = open.iter().rposition(|&e| elements[e].name == name) {
                    if pos > 0 {
                        open.truncate(pos);
                    }
                }
                continue;
            }
            let name_end = inside
                .find(|c: char| c.is_ascii_whitespace() || c == '/')
                .unwrap_or(inside.len());
            let name = inside[..name_end].to_ascii_lowercase();
            if name.is_empty() {
                elements[*open.last().unwrap()].text.push('<');
                at = lt + 1;
                continue;
            }
            let self_closing = inside.trim_end().ends_with('/');
            let parent = *open.last().unwrap();
            let id = elements.len();
            elements.push(Element {
                name: name.clone(),
                attrs: parse_attrs(&inside[name_end..]),
                parent: Some(parent),
                ..Default::default()
            });
            elements[parent].children.push(id);
            if self_closing || VOID.contains(&name.as_str()) {
                continue;
            }
            if RAW_TEXT.contains(&name.as_str()) {
                let end = close_tag(html, at, &name);
                elements[id].text = decode_entities(&html[at..end]);
                at = html[end..].find('>').map_or(html.len(), |e| end + e + 1);
                continue;
            }
            open.push(id);
        }
        Page { elements }
    }

    fn all(&self, name: &str) -> impl Iterator<Item = usize> + '_ {
        let name = name.to_string();
        (0..self.elements.len()).filter(move |&e| self.elements[e].name == name)
    }

    fn attr(&self, e: usize, name: &str) -> Option<&str> {
        self.elements[e].attrs.get(name).map(String::as_str)
    }

    fn descendants(&self, e: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack: Vec<usize> = self.elements[e].children.iter().rev().copied().collect();
        while let Some(d) = stack.pop() {
            out.push(d);
            stack.extend(self.elements[d].children.iter().rev());
        }
        out
    }

    /// The text of `e` and its descendants, whitespace collapsed.
    fn text(&self, e: usize) -> String {
        let mut s = self.elements[e].text.clone();
        for d in self.descendants(e) {
            s.push(' ');
            s.push_str(&self.elements[d].text);
        }
        s.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    fn ancestor(&self, e: usize, name: &str) -> Option<usize> {
        let mut at = self.elements[e].parent;
        while let Some(p) = at {
            if self.elements[p].name == name {
                return Some(p);
            }
            at = self.elements[p].parent;
        }
        None
    }

    /// Every `id` (and `<a name>`) of the page.
    fn ids(&self) -> BTreeSet<String> {
        let mut ids = BTreeSet::new();
        for (i, e) in self.elements.iter().enumerate() {
            if let Some(id) = e.attrs.get("id") {
                ids.insert(id.clone());
            }
            if e.name == "a" {
                if let Some(n) = self.attr(i, "name") {
                    ids.insert(n.to_string());
                }
            }
        }
        ids
    }

    /// A name for `e` in a failure message: its id, or its nearest figure's, or its position.
    fn describe(&self, e: usize) -> String {
        let id = self
            .attr(e, "id")
            .or_else(|| self.ancestor(e, "figure").and_then(|f| self.attr(f, "id")));
        match id {
            Some(id) => format!("<{}> #{id}", self.elements[e].name),
            None => format!("<{}> number {e}", self.elements[e].name),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The checks.

/// Percent-decodes a URL path.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            if let Ok(v) = u8::from_str_radix(s.get(i + 1..i + 3).unwrap_or("zz"), 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether a URL leaves the report (a scheme such as `https:` or `mailto:`); `data:` is inline.
fn has_scheme(url: &str) -> bool {
    url.split_once(':').is_some_and(|(scheme, _)| {
        !scheme.is_empty()
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
            && !scheme.contains('/')
    })
}

/// Whether `target`, linked from a page of a report folder (`<out>/report/page.html`), is a file
/// of the repository when the report is built into the repository (the default `--out .`), other
/// than a built output (`report/`, `figures/`, `target/`): the report may link the repository's
/// files (issue 17), which a report built elsewhere, as this test builds it, does not hold.
fn repository_file(page_path: &Path, target: &str) -> bool {
    let in_report = page_path
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|n| n == "report");
    let mut at = PathBuf::from("report");
    for c in Path::new(target).components() {
        match c {
            std::path::Component::ParentDir if at.pop() => {}
            std::path::Component::Normal(n) => at.push(n),
            std::path::Component::CurDir => {}
            _ => return false, // above the repository, or absolute
        }
    }
    let built = ["report", "figures", "target"]
        .iter()
        .any(|b| at.starts_with(b));
    in_report && !built && Path::new(env!("CARGO_MANIFEST_DIR")).join(&at).is_file()
}

/// What is wrong with the links of `page` (a page of the report at `page_path`, which may be
/// absent for a page given as text): one line each.
fn link_problems(page: &Page, page_path: &Path) -> Vec<String> {
    let ids = page.ids();
    let dir = page_path.parent().unwrap_or(Path::new("."));
    let mut others: BTreeMap<PathBuf, BTreeSet<String>> = BTreeMap::new();
    let mut out = Vec::new();
    for e in 0..page.elements.len() {
        let Some(href) = page.attr(e, "href").or_else(|| page.attr(e, "xlink:href")) else {
            continue;
        };
        let href = href.trim();
        if has_scheme(href) {
            continue; // leaves the report (or a data URI): not an internal link
        }
        let (target, fragment) = match href.split_once('#') {
            Some((t, f)) => (t, Some(percent_decode(f))),
            None => (href, None),
        };
        let target = target.split('?').next().unwrap_or("");
        if target.is_empty() {
            match fragment {
                Some(f) if f.is_empty() || f.eq_ignore_ascii_case("top") => {}
                Some(f) if ids.contains(&f) => {}
                Some(f) => out.push(format!(
                    "{}: href=\"{href}\": no element with id \"{f}\" on the page",
                    page.describe(e)
                )),
                None => out.push(format!("{}: an empty href", page.describe(e))),
            }
            continue;
        }
        let file = dir.join(percent_decode(target));
        if !file.exists() && !repository_file(page_path, &percent_decode(target)) {
            out.push(format!(
                "{}: href=\"{href}\": {} does not exist",
                page.describe(e),
                file.display()
            ));
            continue;
        }
        let is_html = file.extension().is_some_and(|x| x == "html" || x == "htm");
        if let (Some(f), true) = (fragment, is_html) {
            if f.is_empty() || f.eq_ignore_ascii_case("top") {
                continue;
            }
            let their = others.entry(file.clone()).or_insert_with(|| {
                std::fs::read_to_string(&file)
                    .map(|t| Page::parse(&t).ids())
                    .unwrap_or_default()
            });
            if !their.contains(&f) {
                out.push(format!(
                    "{}: href=\"{href}\": no element with id \"{f}\" in {}",
                    page.describe(e),
                    file.display()
                ));
            }
        }
    }
    out
}

/// The width and height of a PNG, read from its header; `None` when it is not a PNG.
fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().ok()?;
    let info = reader.info();
    Some((info.width, info.height))
}

/// Whether an image file decodes to a non-empty picture: a PNG with a size, an SVG with an
/// `<svg>` element, or (other formats) a non-empty file.
fn image_ok(bytes: &[u8], name: &str) -> Result<(), String> {
    if bytes.is_empty() {
        return Err("is empty".into());
    }
    if name.ends_with(".png") || bytes.starts_with(b"\x89PNG") {
        return match png_size(bytes) {
            Some((w, h)) if w > 0 && h > 0 => Ok(()),
            Some((w, h)) => Err(format!("is a {w}x{h} PNG")),
            None => Err("does not decode as a PNG".into()),
        };
    }
    if name.ends_with(".svg") && !String::from_utf8_lossy(bytes).contains("<svg") {
        return Err("has no <svg> element".into());
    }
    Ok(())
}

/// Bytes of a `data:` URI (base64 or percent-encoded).
fn data_uri_bytes(uri: &str) -> Option<Vec<u8>> {
    let (meta, data) = uri.strip_prefix("data:")?.split_once(',')?;
    if meta.ends_with(";base64") {
        base64_decode(data)
    } else {
        Some(percent_decode(data).into_bytes())
    }
}

fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|c| !c.is_ascii_whitespace() && *c != b'=') {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

/// The drawing elements an SVG is made of.
const SVG_DRAWING: [&str; 10] = [
    "path", "rect", "line", "polyline", "polygon", "circle", "ellipse", "text", "image", "use",
];

/// A positive number from an SVG length (`800`, `800px`, `100%`).
fn positive_length(s: Option<&str>) -> bool {
    s.map(|v| v.trim_end_matches(|c: char| c.is_ascii_alphabetic() || c == '%'))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .is_some_and(|v| v > 0.0)
}

/// What is wrong with an inline SVG's rendering, statically: no size, or nothing drawn beyond one
/// background rectangle.
fn svg_problem(page: &Page, svg: usize) -> Option<String> {
    let a = |n| page.attr(svg, n);
    let viewbox_ok = a("viewbox").is_some_and(|v| {
        let n: Vec<f64> = v
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter_map(|x| x.parse().ok())
            .collect();
        n.len() == 4 && n[2] > 0.0 && n[3] > 0.0
    });
    if !(viewbox_ok || (positive_length(a("width")) && positive_length(a("height")))) {
        return Some(format!(
            "{}: neither a positive width and height nor a viewBox",
            page.describe(svg)
        ));
    }
    let drawn = page
        .descendants(svg)
        .into_iter()
        .filter(|&d| SVG_DRAWING.contains(&page.elements[d].name.as_str()))
        .count();
    (drawn < 2).then(|| {
        format!(
            "{}: draws {drawn} element(s), nothing beyond a background",
            page.describe(svg)
        )
    })
}

/// An inline SVG's own title: the text of a `<title>` child.
fn svg_title(page: &Page, svg: usize) -> Option<String> {
    page.elements[svg]
        .children
        .iter()
        .find(|&&c| page.elements[c].name == "title")
        .map(|&c| page.text(c))
        .filter(|t| !t.is_empty())
}

/// The inline SVGs that are not inside another SVG.
fn outer_svgs(page: &Page) -> Vec<usize> {
    page.all("svg")
        .filter(|&s| page.ancestor(s, "svg").is_none())
        .collect()
}

/// What is wrong with the figures and images of `page` (at `page_path`): one line each.
fn figure_problems(page: &Page, page_path: &Path) -> Vec<String> {
    let dir = page_path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for fig in page.all("figure") {
        let inside = page.descendants(fig);
        let caption = inside
            .iter()
            .find(|&&d| page.elements[d].name == "figcaption")
            .map(|&d| page.text(d))
            .filter(|t| !t.is_empty());
        let svgs: Vec<usize> = inside
            .iter()
            .copied()
            .filter(|&d| page.elements[d].name == "svg" && page.ancestor(d, "svg").is_none())
            .collect();
        let shows = inside.iter().any(|&d| {
            ["svg", "img", "table", "picture", "object", "pre"]
                .contains(&page.elements[d].name.as_str())
        });
        if caption.is_none() && !svgs.iter().any(|&s| svg_title(page, s).is_some()) {
            out.push(format!(
                "{}: no title (no figcaption, no SVG <title>)",
                page.describe(fig)
            ));
        }
        if !shows {
            out.push(format!(
                "{}: nothing to show (no SVG, image or table)",
                page.describe(fig)
            ));
        }
    }
    for svg in outer_svgs(page) {
        if let Some(p) = svg_problem(page, svg) {
            out.push(p);
        }
        if page.ancestor(svg, "figure").is_none() && svg_title(page, svg).is_none() {
            out.push(format!(
                "{}: an SVG outside a figure without a <title>",
                page.describe(svg)
            ));
        }
    }
    for img in page.all("img") {
        let src = page.attr(img, "src").unwrap_or("").trim();
        let alt = page.attr(img, "alt").unwrap_or("").trim();
        if page.ancestor(img, "figure").is_none() && alt.is_empty() {
            out.push(format!(
                "{}: an image outside a figure without alt text",
                page.describe(img)
            ));
        }
        let bytes = if src.starts_with("data:") {
            data_uri_bytes(src).ok_or_else(|| "an unreadable data URI".to_string())
        } else if src.is_empty() || has_scheme(src) {
            Err(format!("src=\"{src}\" is not a file of the report"))
        } else {
            let file = dir.join(percent_decode(src.split(['#', '?']).next().unwrap_or("")));
            std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))
        };
        let name = src.split(['#', '?']).next().unwrap_or("");
        if let Err(why) = bytes.and_then(|b| image_ok(&b, name)) {
            out.push(format!(
                "{}: src=\"{}\" {why}",
                page.describe(img),
                name.chars().take(80).collect::<String>()
            ));
        }
    }
    out
}

/// Every problem of a page: links, then figures.
fn page_problems(page: &Page, page_path: &Path) -> Vec<String> {
    let mut p = link_problems(page, page_path);
    p.extend(figure_problems(page, page_path));
    p
}

fn assert_no_problems(what: &str, problems: &[String]) {
    for p in problems {
        eprintln!("{what}: {p}");
    }
    assert!(
        problems.is_empty(),
        "{what}: {} problem(s), listed above",
        problems.len()
    );
}

// ---------------------------------------------------------------------------------------------
// The report, built once per test binary.

/// `target/` (the parent of `CARGO_TARGET_TMPDIR`, `target/tmp`).
fn target_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("target/tmp has a parent")
        .to_path_buf()
}

/// `target/browser/`, where this test writes.
fn browser_dir() -> PathBuf {
    target_dir().join("browser")
}

/// Builds the whole report into `target/browser/site` with the command line, its step cache
/// being the one the chapter tests share; returns the site folder and the build's seconds.
fn site() -> &'static (PathBuf, f64) {
    static SITE: OnceLock<(PathBuf, f64)> = OnceLock::new();
    SITE.get_or_init(|| {
        let site = browser_dir().join("site");
        let _ = std::fs::remove_dir_all(&site);
        std::fs::create_dir_all(&site).expect("target/browser/site");
        let shared = Path::new(env!("CARGO_TARGET_TMPDIR")).join(".fascicle-cache");
        std::fs::create_dir_all(&shared).expect("the shared step cache folder");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&shared, site.join(".fascicle-cache"))
            .expect("link the shared step cache");
        let start = Instant::now();
        let run = Command::new(env!("CARGO_BIN_EXE_fascicle"))
            .args(["build", "--quiet", "--out"])
            .arg(&site)
            .output()
            .expect("run fascicle build");
        let seconds = start.elapsed().as_secs_f64();
        assert!(
            run.status.success(),
            "fascicle build failed: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        eprintln!(
            "built the whole report into {} in {seconds:.1} s",
            site.display()
        );
        (site, seconds)
    })
}

/// The report's HTML pages.
fn html_pages(site: &Path) -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(site.join("report"))
        .expect("the report folder")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "html"))
        .collect();
    pages.sort();
    pages
}

#[test]
fn every_page_of_the_built_report_has_working_links_and_titled_figures() {
    let (site, _) = site();
    let pages = html_pages(site);
    let index = site.join("report").join("index.html");
    assert!(pages.contains(&index), "the report has index.html");
    for path in &pages {
        let html = std::fs::read_to_string(path).expect("a report page");
        assert!(
            !html.to_ascii_lowercase().contains("<script"),
            "{}: the report is script-free",
            path.display()
        );
        let page = Page::parse(&html);
        assert_no_problems(&path.display().to_string(), &page_problems(&page, path));
    }
    // The checks can fail: the landing page with one internal link pointed nowhere.
    let html = std::fs::read_to_string(&index).expect("index.html");
    let first = html
        .find("href=\"#")
        .expect("the landing page links within itself");
    let broken = format!(
        "{}href=\"#no-such-anchor-{}",
        &html[..first],
        &html[first + "href=\"#".len()..]
    );
    let problems = link_problems(&Page::parse(&broken), &index);
    assert_eq!(problems.len(), 1, "one broken link caught: {problems:?}");
}

// ---------------------------------------------------------------------------------------------
// Chromium.

/// Runs headless Chromium with a fresh profile on `args`; returns its stdout and the wall time.
fn chromium(args: &[String]) -> (String, f64) {
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUN.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let profile = browser_dir().join(format!("profile-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&profile);
    std::fs::create_dir_all(&profile).expect("a Chromium profile folder");
    let stdout_path = profile.with_extension("stdout");
    let stdout = std::fs::File::create(&stdout_path).expect("Chromium's stdout file");
    let start = Instant::now();
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::null())
        .spawn()
        .expect("start Chromium");
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for Chromium") {
            break status;
        }
        if start.elapsed() > CHROMIUM_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("Chromium {args:?} did not finish in {CHROMIUM_LIMIT:?} (hung?)");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let seconds = start.elapsed().as_secs_f64();
    let out = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&profile);
    let _ = std::fs::remove_file(&stdout_path);
    assert!(status.success(), "Chromium {args:?} failed: {status}");
    (out, seconds)
}

fn file_url(path: &Path) -> String {
    let abs = std::path::absolute(path).expect("an absolute path");
    let mut url = String::from("file://");
    for b in abs.to_string_lossy().bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                url.push(b as char)
            }
            _ => url.push_str(&format!("%{b:02X}")),
        }
    }
    url
}

/// The probe page: loads the landing page in an iframe and writes into `<pre id="out">`, as
/// JSON, the page's load timing, the rendered size of every inline SVG (details opened first)
/// and of its drawing, and the natural size of a fresh copy of every image.
const PROBE: &str = r#"<!doctype html>
<html><head><meta charset="utf-8"><title>fascicle browser-test probe</title></head><body>
<iframe id="page" src="PAGE_URL" style="width:1280px;height:1024px"></iframe>
<pre id="out">the page did not load</pre>
<script>
const frame = document.getElementById('page');
const result = {};
const copies = [];
frame.addEventListener('load', () => {
  try {
    const d = frame.contentDocument, w = frame.contentWindow, t = w.performance.timing;
    result.dom_content_loaded_ms = t.domContentLoadedEventEnd - t.navigationStart;
    result.load_ms = t.loadEventStart - t.navigationStart;
    d.querySelectorAll('details').forEach(x => { x.open = true; });
    result.svgs = [...d.querySelectorAll('svg')].filter(s => !s.parentElement.closest('svg'))
      .map(s => {
        const r = s.getBoundingClientRect();
        let b = { width: 0, height: 0 };
        try { b = s.getBBox(); } catch (e) {}
        const f = s.closest('figure');
        return { id: f ? f.id : '', width: r.width, height: r.height,
                 drawing_width: b.width, drawing_height: b.height };
      });
    result.imgs = [...d.images].map(i => {
      const c = new Image();
      c.src = i.src;
      document.body.appendChild(c);
      copies.push(c);
      return { src: i.getAttribute('src').slice(0, 80) };
    });
    document.getElementById('out').textContent = JSON.stringify(result);
  } catch (e) {
    document.getElementById('out').textContent = 'error: ' + e;
  }
});
window.addEventListener('load', () => {
  if (!result.imgs) return;
  copies.forEach((c, k) => {
    result.imgs[k].complete = c.complete;
    result.imgs[k].natural_width = c.naturalWidth;
    result.imgs[k].natural_height = c.naturalHeight;
  });
  document.getElementById('out').textContent = JSON.stringify(result);
});
</script></body></html>
"#;

/// The probe's JSON out of Chromium's dump of the probe page.
fn probe_result(dom: &str) -> Value {
    let page = Page::parse(dom);
    let out = (0..page.elements.len())
        .find(|&e| page.attr(e, "id") == Some("out"))
        .expect("the probe's output element");
    let text = page.elements[out].text.trim().to_string();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("the probe says {text:?} ({e})"))
}

/// What is wrong with the rendering the probe read: an SVG or its drawing with no size, an image
/// that did not load or has no natural size.
fn rendering_problems(probe: &Value) -> Vec<String> {
    let num = |v: &Value, k: &str| v[k].as_f64().unwrap_or(0.0);
    let mut out = Vec::new();
    for s in probe["svgs"].as_array().expect("the probe lists the SVGs") {
        if num(s, "width") <= 0.0 || num(s, "height") <= 0.0 {
            out.push(format!(
                "SVG #{}: rendered {}x{}",
                s["id"], s["width"], s["height"]
            ));
        }
        if num(s, "drawing_width") <= 0.0 || num(s, "drawing_height") <= 0.0 {
            out.push(format!(
                "SVG #{}: its drawing is {}x{}",
                s["id"], s["drawing_width"], s["drawing_height"]
            ));
        }
    }
    for i in probe["imgs"]
        .as_array()
        .expect("the probe lists the images")
    {
        if i["complete"] != Value::Bool(true)
            || num(i, "natural_width") <= 0.0
            || num(i, "natural_height") <= 0.0
        {
            out.push(format!(
                "image {}: loaded {}, natural size {}x{}",
                i["src"], i["complete"], i["natural_width"], i["natural_height"]
            ));
        }
    }
    out
}

#[test]
fn the_landing_and_chapter_pages_render_in_headless_chromium() {
    if !Path::new(CHROMIUM).is_file() {
        eprintln!(
            "SKIPPED: chromium not found at {CHROMIUM} (.ci/run installs it with `apt-get \
             install -y chromium`); the rendering checks did not run"
        );
        return;
    }
    let (site, build_s) = site();
    let index = site.join("report").join("index.html");
    let url = file_url(&index);
    let dir = browser_dir();

    // The landing page and every chapter page (where the figures are), as Chromium parses and
    // renders them.
    let mut pages = vec![index.clone()];
    let mut chapters: Vec<PathBuf> = std::fs::read_dir(site.join("report"))
        .expect("report/")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            name.starts_with("ch") && name.ends_with(".html") && !name.contains("-numbers")
        })
        .collect();
    chapters.sort();
    pages.extend(chapters);
    let mut dump_s = 0.0;
    let mut images = 0;
    let mut probe = serde_json::Value::Null;
    for page in &pages {
        let name = page.file_name().unwrap().to_string_lossy().to_string();
        let page_url = file_url(page);
        // The DOM Chromium parsed: the same link and figure checks.
        let (dom, s) = chromium(&["--dump-dom".to_string(), page_url.clone()]);
        if page == &index {
            dump_s = s;
        }
        let parsed = Page::parse(&dom);
        let source = Page::parse(&std::fs::read_to_string(page).expect("the page"));
        assert_eq!(
            outer_svgs(&parsed).len(),
            outer_svgs(&source).len(),
            "Chromium's DOM of {name} has the page's SVGs"
        );
        assert_no_problems(
            &format!("{name} as Chromium parsed it"),
            &page_problems(&parsed, page),
        );
        // What Chromium rendered, read by the probe page.
        let probe_path = dir.join("probe.html");
        std::fs::write(&probe_path, PROBE.replace("PAGE_URL", &page_url)).expect("the probe page");
        let (probe_dom, _) = chromium(&[
            "--allow-file-access-from-files".to_string(),
            "--dump-dom".to_string(),
            file_url(&probe_path),
        ]);
        let rendered = probe_result(&probe_dom);
        assert_eq!(
            rendered["svgs"].as_array().map(Vec::len),
            Some(outer_svgs(&parsed).len()),
            "the probe saw every SVG of {name}"
        );
        images += rendered["imgs"].as_array().map_or(0, Vec::len);
        assert_no_problems(
            &format!("{name} as Chromium rendered it"),
            &rendering_problems(&rendered),
        );
        if page == &index {
            probe = rendered;
        }
    }
    assert!(images > 0, "the chapter pages show their figures as images");

    // A screenshot of the top of the page.
    let shot = dir.join("top.png");
    let _ = std::fs::remove_file(&shot);
    chromium(&[
        format!("--screenshot={}", shot.display()),
        "--window-size=1280,1600".to_string(),
        url.clone(),
    ]);
    let png = std::fs::read(&shot).expect("Chromium wrote the screenshot");
    let (w, h) = png_size(&png).expect("the screenshot is a PNG");
    assert!(w > 0 && h > 0, "the screenshot is {w}x{h}");

    // Measurements, not assertions.
    let bytes = std::fs::metadata(&index).expect("index.html").len();
    let measurements = serde_json::json!({
        "page": index.display().to_string(),
        "index_html_bytes": bytes,
        "report_bytes": std::fs::read_dir(site.join("report")).unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len()).sum::<u64>(),
        "load_ms": probe["load_ms"],
        "dom_content_loaded_ms": probe["dom_content_loaded_ms"],
        "dump_dom_wall_s": dump_s,
        "svgs": probe["svgs"].as_array().map(Vec::len),
        "imgs": probe["imgs"].as_array().map(Vec::len),
        "screenshot": shot.display().to_string(),
        "build_s": build_s,
        "target": "landing page under 1 MB, loaded in under 2 s (issue 17)",
    });
    let m = dir.join("measurements.json");
    std::fs::write(
        &m,
        serde_json::to_string_pretty(&measurements).unwrap() + "\n",
    )
    .expect("the measurements file");
    eprintln!(
        "index.html: {:.2} MB, loaded in {} ms (DOMContentLoaded {} ms; `chromium --dump-dom` \
         {dump_s:.1} s wall), {} SVGs, {} images; screenshot {}; written to {}",
        bytes as f64 / 1e6,
        probe["load_ms"],
        probe["dom_content_loaded_ms"],
        measurements["svgs"],
        measurements["imgs"],
        shot.display(),
        m.display()
    );
}

// ---------------------------------------------------------------------------------------------
// The checkers on small pages: they pass what they should and catch what they should.

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fascicle-browser-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GOOD_SVG: &str = r#"<svg width="10" height="10" viewBox="0 0 10 10"><rect width="10" height="10"/><path d="M0 0L5 5"/></svg>"#;

#[test]
fn the_link_checker_catches_broken_anchors_and_missing_files() {
    let dir = scratch("links");
    std::fs::write(dir.join("other.html"), r#"<p id="there">x</p>"#).unwrap();
    std::fs::write(dir.join("data.csv"), "a\n").unwrap();
    let page_path = dir.join("index.html");
    let good = r##"<h1 id="top-heading">t</h1><a href="#top-heading">a</a><a href="#">b</a>
        <a href="#top">c</a><a href="other.html">d</a><a href="other.html#there">e</a>
        <a href="data.csv">f</a><a href="https://example.org/x">g</a><a name="n"></a>
        <a href="#n">h</a><svg><a href="#top-heading"><text>i</text></a></svg>"##;
    assert_eq!(
        link_problems(&Page::parse(good), &page_path),
        Vec::<String>::new()
    );
    let bad = r##"<h1 id="x">t</h1><a href="#y">a</a><a href="gone.html">b</a>
        <a href="other.html#nowhere">c</a><a href="figures/none.csv">d</a>"##;
    let problems = link_problems(&Page::parse(bad), &page_path);
    assert_eq!(problems.len(), 4, "{problems:?}");
    assert!(problems[0].contains("\"y\""), "{problems:?}");
}

#[test]
fn a_link_from_the_report_to_a_file_of_the_repository_resolves() {
    let report = scratch("repository").join("report");
    std::fs::create_dir_all(&report).unwrap();
    let page_path = report.join("index.html");
    let good = r#"<a href="../chapters/DISSERTATION-INCONSISTENCIES.md">a</a><a href="../Cargo.toml">b</a>"#;
    assert_eq!(
        link_problems(&Page::parse(good), &page_path),
        Vec::<String>::new()
    );
    // Built outputs must be in the built report; a file the repository lacks is missing.
    let bad = r#"<a href="../figures/none.csv">a</a><a href="../no-such-file.md">b</a>
        <a href="../../outside">c</a><a href="../report/index.html">d</a>"#;
    let problems = link_problems(&Page::parse(bad), &page_path);
    assert_eq!(problems.len(), 4, "{problems:?}");
}

#[test]
fn the_figure_checker_catches_untitled_empty_and_broken_figures() {
    let dir = scratch("figures");
    let page_path = dir.join("index.html");
    // A 2x1 PNG, written with the png crate.
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, 2, 1);
        enc.set_color(png::ColorType::Grayscale);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[0, 255]).unwrap();
    }
    std::fs::write(dir.join("ok.png"), &png_bytes).unwrap();
    std::fs::write(dir.join("bad.png"), b"not a png").unwrap();
    let good = format!(
        r#"<figure id="a">{GOOD_SVG}<figcaption>Figure 1</figcaption></figure>
        <figure id="b"><svg width="4" height="4"><title>Figure 2</title><rect/><line/></svg></figure>
        <figure id="c"><img src="ok.png" alt=""><figcaption>Figure 3</figcaption></figure>
        <figure id="d" class="table"><figcaption>Table 1</figcaption><table><tr><td>1</td></tr></table></figure>
        <img src="ok.png" alt="a picture">"#
    );
    assert_eq!(
        figure_problems(&Page::parse(&good), &page_path),
        Vec::<String>::new()
    );
    let bad = format!(
        r#"<figure id="untitled">{GOOD_SVG}</figure>
        <figure id="empty-caption">{GOOD_SVG}<figcaption> </figcaption></figure>
        <figure id="blank"><svg width="10" height="10"><rect/></svg><figcaption>F</figcaption></figure>
        <figure id="sizeless"><svg><rect/><path/></svg><figcaption>F</figcaption></figure>
        <figure id="missing"><img src="none.png"><figcaption>F</figcaption></figure>
        <figure id="broken"><img src="bad.png"><figcaption>F</figcaption></figure>
        <figure id="nothing"><figcaption>F</figcaption></figure>
        {GOOD_SVG}"#
    );
    let problems = figure_problems(&Page::parse(&bad), &page_path);
    for id in [
        "#untitled",
        "#empty-caption",
        "#blank",
        "#sizeless",
        "#missing",
        "#broken",
        "#nothing",
        "number",
    ] {
        assert!(
            problems.iter().any(|p| p.contains(id)),
            "{id} caught: {problems:?}"
        );
    }
    assert_eq!(problems.len(), 8, "{problems:?}");
}

#[test]
fn the_rendering_check_catches_an_empty_svg_and_an_unloaded_image() {
    let good = serde_json::json!({
        "svgs": [{"id": "a", "width": 800.0, "height": 500.0, "drawing_width": 800.0, "drawing_height": 500.0}],
        "imgs": [{"src": "x.png", "complete": true, "natural_width": 2, "natural_height": 1}],
    });
    assert!(rendering_problems(&good).is_empty());
    let bad = serde_json::json!({
        "svgs": [{"id": "a", "width": 0.0, "height": 500.0, "drawing_width": 0.0, "drawing_height": 0.0}],
        "imgs": [{"src": "x.png", "complete": true, "natural_width": 0, "natural_height": 0}],
    });
    assert_eq!(rendering_problems(&bad).len(), 3);
}

#[test]
fn the_html_reader_reads_attributes_text_and_nesting() {
    let page = Page::parse(
        "<!doctype html><html><head><style>a > b { x: '<' }</style></head><body>\
         <!-- <a href=\"#c\"> --><p id='p1' class=x data-v=\"a&gt;b\">one <b>two</b></p>\
         <svg><title>T &amp; U</title><g><rect/></g></svg><br><img src=\"a.png\"></body></html>",
    );
    let p = page.all("p").next().unwrap();
    assert_eq!(page.attr(p, "id"), Some("p1"));
    assert_eq!(page.attr(p, "class"), Some("x"));
    assert_eq!(page.attr(p, "data-v"), Some("a>b"));
    assert_eq!(page.text(p), "one two");
    assert_eq!(page.all("a").count(), 0, "comments are skipped");
    let svg = outer_svgs(&page)[0];
    assert_eq!(svg_title(&page, svg).as_deref(), Some("T & U"));
    let img = page.all("img").next().unwrap();
    assert_eq!(page.ancestor(img, "body"), page.all("body").next());
    assert_eq!(decode_entities("&#39;&#x41;&bogus"), "'A&bogus");
    assert_eq!(base64_decode("aGk=").unwrap(), b"hi");
}
