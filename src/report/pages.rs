//! The report's pages and how a reader moves between them: numbered section headings with anchors
//! ("3.2 What is reconstructed, and how" → `#s3-2`), each chapter's contents, the scorecard of the
//! dissertation's main claims (from each chapter's `[[headline]]` list in `published.toml`), and
//! the lists of tables and figures that link into the chapter pages. The pages themselves are the
//! templates `templates/*.html.tera`; `render.rs` fills them.

use serde::Serialize;

/// One numbered heading of a chapter page.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Heading {
    /// 2 for a section (`## ` in the narrative), 3 for a subsection (`### `).
    pub level: usize,
    /// "3.2", "3.2.1".
    pub number: String,
    pub title: String,
    /// The element id: "s3-2".
    pub anchor: String,
}

impl Heading {
    fn new(level: usize, number: String, title: &str) -> Heading {
        Heading {
            level,
            anchor: anchor(&number),
            number,
            title: title.to_string(),
        }
    }
}

/// The element id of section `number` ("3.2.1" → "s3-2-1").
pub fn anchor(number: &str) -> String {
    format!("s{}", number.replace('.', "-"))
}

/// The chapter number of a chapter id ("ch3" → "3").
pub fn chapter_number(id: &str) -> String {
    id.trim_start_matches(|c: char| !c.is_ascii_digit())
        .to_string()
}

/// Numbers the `## ` and `### ` headings of a chapter's narrative Markdown (`chapter` is its
/// number): "## Results" becomes "## 3.3 Results", "### Length" under it "### 3.3.1 Length".
/// Returns the numbered Markdown and its headings in order. A heading of another level is left
/// as it is; a `### ` before any `## ` is numbered under section 0 so that nothing is dropped.
pub fn number_headings(md: &str, chapter: &str) -> (String, Vec<Heading>) {
    let mut out = String::with_capacity(md.len() + 256);
    let mut headings = Vec::new();
    let (mut section, mut subsection) = (0usize, 0usize);
    for line in md.split_inclusive('\n') {
        let text = line.trim_end_matches(['\n', '\r']);
        let ending = &line[text.len()..];
        if let Some(title) = text.strip_prefix("## ") {
            section += 1;
            subsection = 0;
            let h = Heading::new(2, format!("{chapter}.{section}"), title.trim());
            out.push_str(&format!("## {} {}{ending}", h.number, h.title));
            headings.push(h);
        } else if let Some(title) = text.strip_prefix("### ") {
            subsection += 1;
            let h = Heading::new(3, format!("{chapter}.{section}.{subsection}"), title.trim());
            out.push_str(&format!("### {} {}{ending}", h.number, h.title));
            headings.push(h);
        } else {
            out.push_str(line);
        }
    }
    (out, headings)
}

/// The sections a chapter page adds after its narrative (tables, figures, every printed number),
/// numbered on from the narrative's `sections` sections.
pub fn closing_sections(chapter: &str, sections: usize) -> [Heading; 3] {
    let n = |k: usize| format!("{chapter}.{}", sections + k);
    [
        Heading::new(2, n(1), "Tables"),
        Heading::new(2, n(2), "Figures"),
        Heading::new(2, n(3), "Every printed number of this chapter"),
    ]
}

/// One line of the scorecard: a main claim, its printed and reproduced values, the verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreLine {
    pub claim: String,
    /// The printed number's id (for the link to the every-number page).
    pub id: String,
    pub published: String,
    pub reproduced: String,
    /// 0-3, or none when the number is not graded.
    pub grade: Option<u8>,
    pub verdict: String,
}

/// One entry of the list of tables or of figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ListEntry {
    /// The page it is on ("ch3.html") and its element id.
    pub page: String,
    pub id: String,
    pub title: String,
}

/// Inserts a back-to-top link before every `<h2` of `html` but the first, and at the end, so
/// each section ends with one.
pub fn with_top_links(html: &str) -> String {
    const LINK: &str = "<p class=\"top\"><a href=\"#top\">back to top</a></p>\n";
    let mut out = String::with_capacity(html.len() + 1024);
    for (i, part) in html.split("<h2").enumerate() {
        if i > 0 {
            if i > 1 {
                out.push_str(LINK);
            }
            out.push_str("<h2");
        }
        out.push_str(part);
    }
    if html.contains("<h2") {
        out.push_str(LINK);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_and_subsections_are_numbered_in_order() {
        let md = "Intro.\n## What\ntext\n### Part\n### Other\n## Next\r\n# Title kept\n";
        let (out, h) = number_headings(md, "4");
        assert_eq!(
            out,
            "Intro.\n## 4.1 What\ntext\n### 4.1.1 Part\n### 4.1.2 Other\n## 4.2 Next\r\n# Title kept\n"
        );
        let numbers: Vec<_> = h.iter().map(|h| (h.level, h.number.as_str())).collect();
        assert_eq!(
            numbers,
            [(2, "4.1"), (3, "4.1.1"), (3, "4.1.2"), (2, "4.2")]
        );
        assert_eq!(h[1].anchor, "s4-1-1");
        assert_eq!(h[3].title, "Next");
        let closing = closing_sections("4", 2);
        assert_eq!(closing[0].number, "4.3");
        assert_eq!(closing[2].anchor, "s4-5");
        assert_eq!(chapter_number("ch12"), "12");
    }

    #[test]
    fn every_section_ends_with_a_link_to_the_top() {
        let html = "<p>a</p><h2 id=\"x\">X</h2><p>b</p><h2>Y</h2><p>c</p>";
        let out = with_top_links(html);
        assert_eq!(out.matches("href=\"#top\"").count(), 2);
        assert!(out.starts_with("<p>a</p><h2 id=\"x\">X</h2><p>b</p><p class=\"top\">"));
        assert_eq!(with_top_links("<p>no sections</p>"), "<p>no sections</p>");
    }
}
