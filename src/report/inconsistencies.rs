//! The places where the dissertation contradicts itself (`chapters/DISSERTATION-INCONSISTENCIES.md`,
//! numbered items) as a report page with an anchor per item (`inconsistencies.html#item-5`), and
//! the links to them: every "Item N of DISSERTATION-INCONSISTENCIES.md" that a printed number's
//! reason or a chapter's text names becomes a link to item N.

use super::render::{inline, markdown_to_html};

/// The file name of the page, beside the chapter pages in `report/`.
pub const PAGE: &str = "inconsistencies.html";

const SOURCE_NAME: &str = "DISSERTATION-INCONSISTENCIES.md";

/// How a reference to an item is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// HTML text (already escaped): a link.
    Html,
    /// Markdown: a link.
    Markdown,
    /// Plain text (an attribute value): words only.
    Plain,
}

/// The item number of a line "N. text" (N at the start), with the text.
fn numbered(line: &str) -> Option<(u32, &str)> {
    let (n, rest) = line.split_once(". ")?;
    (!n.is_empty() && n.chars().all(|c| c.is_ascii_digit()))
        .then(|| n.parse().ok().map(|n| (n, rest)))
        .flatten()
}

/// The page body: the file's text, each numbered item with its indented sub-points as one block
/// with the id `item-N`.
pub fn page_body(md: &str) -> String {
    let mut html = String::new();
    let mut other = String::new();
    let mut lines = md.lines().peekable();
    while let Some(line) = lines.next() {
        let Some((n, text)) = numbered(line) else {
            other.push_str(line);
            other.push('\n');
            continue;
        };
        html.push_str(&markdown_to_html(&std::mem::take(&mut other)));
        let mut points = Vec::new();
        while let Some(next) = lines.peek() {
            if !next.starts_with(' ') || next.trim().is_empty() {
                break;
            }
            points.push(next.trim().trim_start_matches("- ").to_string());
            lines.next();
        }
        html.push_str(&format!(
            "<div class=\"item\" id=\"item-{n}\"><p><a href=\"#item-{n}\">{n}.</a> {}</p>\n",
            inline(text)
        ));
        if !points.is_empty() {
            html.push_str("<ul>\n");
            for p in &points {
                html.push_str(&format!("<li>{}</li>\n", inline(p)));
            }
            html.push_str("</ul>\n");
        }
        html.push_str("</div>\n");
    }
    html.push_str(&markdown_to_html(&other));
    html
}

/// `text` with every "Item N of DISSERTATION-INCONSISTENCIES.md" (either case of "item") written
/// as `form` asks: a link to the item on the page, or the words "item N of the text's
/// inconsistencies".
pub fn link_items(text: &str, form: Form) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(SOURCE_NAME) {
        let (before, after) = rest.split_at(at);
        rest = &after[SOURCE_NAME.len()..];
        // Walk back over "Item N of ".
        let Some(item) = before
            .strip_suffix(" of ")
            .and_then(|b| b.rsplit_once(' ').or(Some(("", b))))
            .and_then(|(head, n)| {
                let n: u32 = n.parse().ok()?;
                let head = head
                    .strip_suffix("Item")
                    .or_else(|| head.strip_suffix("item"))?;
                Some((head, n))
            })
        else {
            out.push_str(before);
            out.push_str("the list of the text's inconsistencies");
            continue;
        };
        let (head, n) = item;
        out.push_str(head);
        let words = format!("item {n} of the text's inconsistencies");
        match form {
            Form::Html => out.push_str(&format!("<a href=\"{PAGE}#item-{n}\">{words}</a>")),
            Form::Markdown => out.push_str(&format!("[{words}]({PAGE}#item-{n})")),
            Form::Plain => out.push_str(&words),
        }
    }
    out.push_str(rest);
    out
}

/// The length of the number list at the start of `s` ("16, 27 and 28", "24-25"): numbers joined
/// by ", ", "-", "–", " and " or ", and ", each separator followed by a digit.
fn number_list_len(s: &str) -> usize {
    const SEPARATORS: [&str; 5] = [", and ", " and ", ", ", "-", "–"];
    let digits = |t: &str| t.chars().take_while(char::is_ascii_digit).count();
    let mut len = digits(s);
    if len == 0 {
        return 0;
    }
    loop {
        let rest = &s[len..];
        let Some(sep) = SEPARATORS.iter().find(|p| {
            rest.strip_prefix(**p)
                .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()))
        }) else {
            return len;
        };
        len += sep.len();
        len += digits(&s[len..]);
    }
}

/// `text` (a chapter's narrative) with the short references "item 9", "items 16, 27 and 28",
/// "items 24-25" linked number by number to the items (every "item" of a narrative names one).
/// A full reference ("item 5 of DISSERTATION-INCONSISTENCIES.md") is left for [`link_items`].
pub fn link_short_references(text: &str, form: Form) -> String {
    let link = |n: &str| match form {
        Form::Html => format!("<a href=\"{PAGE}#item-{n}\">{n}</a>"),
        Form::Markdown => format!("[{n}]({PAGE}#item-{n})"),
        Form::Plain => n.to_string(),
    };
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("item") {
        let (before, after) = rest.split_at(at);
        out.push_str(before);
        let word = if after.starts_with("items ") {
            "items "
        } else {
            "item "
        };
        let list_len =
            if after.starts_with(word) && !before.ends_with(|c: char| c.is_alphanumeric()) {
                number_list_len(&after[word.len()..])
            } else {
                0
            };
        let list = &after[word.len().min(after.len())..][..list_len];
        let tail = &after[word.len() + list_len..];
        if list_len == 0 || tail.starts_with(" of ") {
            out.push_str("item");
            rest = &after[4..];
            continue;
        }
        out.push_str(word);
        let mut number = String::new();
        for c in list.chars() {
            if c.is_ascii_digit() {
                number.push(c);
            } else {
                if !number.is_empty() {
                    out.push_str(&link(&number));
                    number.clear();
                }
                out.push(c);
            }
        }
        out.push_str(&link(&number));
        rest = tail;
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_become_links_in_each_form() {
        let t = "Item 5 of DISSERTATION-INCONSISTENCIES.md: six; see item 12 of DISSERTATION-INCONSISTENCIES.md.";
        assert_eq!(
            link_items(t, Form::Html),
            "<a href=\"inconsistencies.html#item-5\">item 5 of the text's inconsistencies</a>: six; see <a href=\"inconsistencies.html#item-12\">item 12 of the text's inconsistencies</a>."
        );
        assert_eq!(
            link_items(t, Form::Markdown),
            "[item 5 of the text's inconsistencies](inconsistencies.html#item-5): six; see [item 12 of the text's inconsistencies](inconsistencies.html#item-12)."
        );
        assert_eq!(
            link_items(t, Form::Plain),
            "item 5 of the text's inconsistencies: six; see item 12 of the text's inconsistencies."
        );
        assert_eq!(
            link_items("as DISSERTATION-INCONSISTENCIES.md says", Form::Plain),
            "as the list of the text's inconsistencies says"
        );
        assert_eq!(link_items("no reference", Form::Html), "no reference");
    }

    #[test]
    fn short_references_link_each_number() {
        let t = "(item 9), items 16, 27 and 28; items 24-25; item 5 of DISSERTATION-INCONSISTENCIES.md; items. itemize 3";
        assert_eq!(
            link_short_references(t, Form::Markdown),
            "(item [9](inconsistencies.html#item-9)), items [16](inconsistencies.html#item-16), [27](inconsistencies.html#item-27) and [28](inconsistencies.html#item-28); items [24](inconsistencies.html#item-24)-[25](inconsistencies.html#item-25); item 5 of DISSERTATION-INCONSISTENCIES.md; items. itemize 3"
        );
    }

    #[test]
    fn every_numbered_item_has_its_anchor() {
        let md =
            "# Title\n\nIntro.\n\n1. **First**: a.\n2. **Second**:\n   - one\n   - two\n\nAfter.\n";
        let html = page_body(md);
        assert!(html.contains("<div class=\"item\" id=\"item-1\"><p><a href=\"#item-1\">1.</a> <strong>First</strong>: a.</p>"));
        assert!(html.contains("id=\"item-2\""));
        assert!(html.contains("<li>one</li>\n<li>two</li>"));
        assert!(html.contains("<p>After.</p>"));
        let shipped = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/chapters/DISSERTATION-INCONSISTENCIES.md"
        ))
        .unwrap();
        let page = page_body(&shipped);
        for n in 1..=32 {
            assert!(page.contains(&format!("id=\"item-{n}\"")), "item {n}");
        }
    }
}
