//! A minimal XML tokenizer and tree builder for FEBio input, tracking line numbers (§4.3.3).
//!
//! Supports elements, attributes (single or double quotes), text, comments, the `<?xml ?>`
//! declaration, `<!DOCTYPE>` and the five predefined entities. Enough for `.feb` files; anything
//! else is an error with its line. Bounds that no FEBio file comes near keep a hostile file from
//! exhausting the machine: elements nest at most [`MAX_DEPTH`] levels (FEBio's own files use
//! fewer than 10; the tree is freed recursively, and 10⁵ levels overflow the stack), and a
//! document has one root element (a second `<febio_spec>` would silently replace the first).
//! [`decode_bytes`] turns a file's bytes into text by its declared encoding (UTF-8, or
//! ISO-8859-1 as FEBio Studio writes it), naming the line of a byte that cannot be decoded.

/// An XML element with its 1-based starting line.
#[derive(Debug, Clone, PartialEq)]
pub struct XmlNode {
    /// Tag name.
    pub tag: String,
    /// Attributes in document order.
    pub attrs: Vec<(String, String)>,
    /// Concatenated text content (entities decoded, not trimmed).
    pub text: String,
    /// Child elements.
    pub children: Vec<XmlNode>,
    /// Line of the opening `<`.
    pub line: usize,
}

impl XmlNode {
    /// An attribute's value.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Deepest element nesting accepted.
pub const MAX_DEPTH: usize = 64;

/// A syntax error at a line.
#[derive(Debug, Clone, PartialEq)]
pub struct XmlError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

struct Cursor<'a> {
    s: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Cursor<'a> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }
    fn starts_with(&self, p: &str) -> bool {
        self.s[self.pos..].starts_with(p.as_bytes())
    }
    fn bump(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.pos += 1;
        if c == b'\n' {
            self.line += 1;
        }
        Some(c)
    }
    fn err<T>(&self, message: impl Into<String>) -> Result<T, XmlError> {
        Err(XmlError {
            line: self.line,
            message: message.into(),
        })
    }
    fn skip_until(&mut self, end: &str) -> Result<(), XmlError> {
        let start = self.line;
        while !self.starts_with(end) {
            if self.bump().is_none() {
                return Err(XmlError {
                    line: start,
                    message: format!("unterminated construct, expected '{end}'"),
                });
            }
        }
        for _ in 0..end.len() {
            self.bump();
        }
        Ok(())
    }
    fn skip_ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\r' | b'\n')) {
            self.bump();
        }
    }
    fn name(&mut self) -> Result<String, XmlError> {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.' | b':') {
                self.bump();
            } else {
                break;
            }
        }
        if start == self.pos {
            return self.err("expected a name");
        }
        Ok(String::from_utf8_lossy(&self.s[start..self.pos]).into_owned())
    }
}

fn decode(raw: &str, line: usize) -> Result<String, XmlError> {
    if !raw.contains('&') {
        return Ok(raw.to_string());
    }
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        let end = tail.find(';').ok_or(XmlError {
            line,
            message: "unterminated entity".into(),
        })?;
        out.push(match &tail[..=end] {
            "&lt;" => '<',
            "&gt;" => '>',
            "&amp;" => '&',
            "&quot;" => '"',
            "&apos;" => '\'',
            other => {
                return Err(XmlError {
                    line,
                    message: format!("unknown entity {other}"),
                })
            }
        });
        rest = &tail[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Records the root element; a second one is an error naming both.
fn set_root(root: &mut Option<XmlNode>, node: XmlNode) -> Result<(), XmlError> {
    if let Some(first) = root {
        return Err(XmlError {
            line: node.line,
            message: format!(
                "a second root element <{}>; the document's root <{}> opened on line {} is \
                 complete (an XML document has one root)",
                node.tag, first.tag, first.line
            ),
        });
    }
    *root = Some(node);
    Ok(())
}

/// The encoding an `<?xml ... encoding="..."?>` declaration at the start names.
fn declared_encoding(bytes: &[u8]) -> Option<String> {
    let head = &bytes[..bytes.len().min(200)];
    let head = String::from_utf8_lossy(head);
    let decl = head.trim_start_matches('\u{feff}').trim_start();
    let decl = decl.strip_prefix("<?xml")?;
    let decl = &decl[..decl.find("?>")?];
    let at = decl.find("encoding")?;
    let rest = decl[at + "encoding".len()..]
        .trim_start()
        .strip_prefix('=')?
        .trim_start();
    let q = rest.chars().next().filter(|q| *q == '"' || *q == '\'')?;
    let value = &rest[1..];
    Some(value[..value.find(q)?].to_string())
}

/// The text of a file's bytes, by its declared encoding: UTF-8 (the default), or ISO-8859-1 /
/// Latin-1 as one byte per character. A byte sequence
/// that is not valid in the encoding is an error with its line.
pub fn decode_bytes(bytes: &[u8]) -> Result<String, XmlError> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let declared = declared_encoding(bytes);
    match declared.as_ref().map(|e| e.to_ascii_lowercase()).as_deref() {
        None | Some("utf-8" | "utf8") => match std::str::from_utf8(bytes) {
            Ok(s) => Ok(s.to_string()),
            Err(e) => {
                let at = e.valid_up_to();
                Err(XmlError {
                    line: 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count(),
                    message: format!(
                        "byte 0x{:02x} at offset {at} is not valid UTF-8 (declare \
                         encoding=\"ISO-8859-1\" in <?xml ?> for a Latin-1 file)",
                        bytes[at]
                    ),
                })
            }
        },
        Some("iso-8859-1" | "iso8859-1" | "latin1" | "latin-1" | "us-ascii" | "ascii") => {
            Ok(bytes.iter().map(|&b| char::from(b)).collect())
        }
        Some(_) => Err(XmlError {
            line: 1,
            message: format!(
                "unsupported encoding \"{}\", expected UTF-8 or ISO-8859-1",
                crate::quote::clip(declared.as_deref().unwrap_or_default())
            ),
        }),
    }
}

/// Parses a document and returns its root element.
pub fn parse(src: &str) -> Result<XmlNode, XmlError> {
    let mut c = Cursor {
        s: src.as_bytes(),
        pos: 0,
        line: 1,
    };
    let mut stack: Vec<XmlNode> = Vec::new();
    let mut root: Option<XmlNode> = None;
    loop {
        if c.peek().is_none() {
            break;
        }
        if c.starts_with("<?") {
            c.skip_until("?>")?;
        } else if c.starts_with("<!--") {
            c.skip_until("-->")?;
        } else if c.starts_with("<!") {
            c.skip_until(">")?;
        } else if c.starts_with("</") {
            c.bump();
            c.bump();
            let name = c.name()?;
            c.skip_ws();
            if c.bump() != Some(b'>') {
                return c.err(format!("expected '>' after </{name}"));
            }
            let node = match stack.pop() {
                Some(n) if n.tag == name => n,
                Some(n) => {
                    return c.err(format!(
                        "</{name}> closes <{}> opened on line {}",
                        n.tag, n.line
                    ))
                }
                None => return c.err(format!("</{name}> without an opening tag")),
            };
            match stack.last_mut() {
                Some(parent) => parent.children.push(node),
                None => set_root(&mut root, node)?,
            }
        } else if c.peek() == Some(b'<') {
            let line = c.line;
            c.bump();
            let tag = c.name()?;
            let mut attrs = Vec::new();
            loop {
                c.skip_ws();
                match c.peek() {
                    Some(b'/') => {
                        c.bump();
                        if c.bump() != Some(b'>') {
                            return c.err(format!("expected '/>' in <{tag}>"));
                        }
                        let node = XmlNode {
                            tag,
                            attrs,
                            text: String::new(),
                            children: Vec::new(),
                            line,
                        };
                        match stack.last_mut() {
                            Some(parent) => parent.children.push(node),
                            None => set_root(&mut root, node)?,
                        }
                        break;
                    }
                    Some(b'>') => {
                        c.bump();
                        if stack.len() >= MAX_DEPTH {
                            return Err(XmlError {
                                line,
                                message: format!(
                                    "<{tag}> nests deeper than {MAX_DEPTH} levels (FEBio input \
                                     nests fewer than 10)"
                                ),
                            });
                        }
                        stack.push(XmlNode {
                            tag,
                            attrs,
                            text: String::new(),
                            children: Vec::new(),
                            line,
                        });
                        break;
                    }
                    Some(_) => {
                        let key = c.name()?;
                        c.skip_ws();
                        if c.bump() != Some(b'=') {
                            return c.err(format!("expected '=' after attribute {key} in <{tag}>"));
                        }
                        c.skip_ws();
                        let q = match c.bump() {
                            Some(q @ (b'"' | b'\'')) => q,
                            _ => {
                                return c.err(format!(
                                    "expected a quoted value for attribute {key} in <{tag}>"
                                ))
                            }
                        };
                        let start = c.pos;
                        while c.peek().is_some_and(|x| x != q) {
                            c.bump();
                        }
                        if c.peek().is_none() {
                            return c.err(format!("unterminated attribute {key} in <{tag}>"));
                        }
                        let raw = String::from_utf8_lossy(&c.s[start..c.pos]).into_owned();
                        c.bump();
                        attrs.push((key, decode(&raw, c.line)?));
                    }
                    None => return c.err(format!("unterminated tag <{tag}>")),
                }
            }
        } else {
            let start = c.pos;
            let line = c.line;
            while c.peek().is_some_and(|x| x != b'<') {
                c.bump();
            }
            let raw = String::from_utf8_lossy(&c.s[start..c.pos]).into_owned();
            match stack.last_mut() {
                Some(n) => n.text.push_str(&decode(&raw, line)?),
                None if raw.trim().is_empty() => {}
                None => {
                    return Err(XmlError {
                        line,
                        message: "text outside the root element".into(),
                    })
                }
            }
        }
    }
    if let Some(n) = stack.pop() {
        return Err(XmlError {
            line: n.line,
            message: format!("<{}> is never closed", n.tag),
        });
    }
    root.ok_or(XmlError {
        line: 1,
        message: "no root element".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_elements_with_lines() {
        let doc =
            "<?xml version=\"1.0\"?>\n<!-- c -->\n<a x='1'>\n  <b>t &amp; u</b>\n  <c/>\n</a>\n";
        let r = parse(doc).unwrap();
        assert_eq!(r.tag, "a");
        assert_eq!(r.attr("x"), Some("1"));
        assert_eq!(r.children[0].text, "t & u");
        assert_eq!(r.children[0].line, 4);
        assert_eq!(r.children[1].tag, "c");
    }

    #[test]
    fn nesting_and_second_roots_are_bounded() {
        let deep = "<a>".repeat(100_000);
        let e = parse(&deep).unwrap_err();
        assert!(e.message.contains("deeper than"), "{}", e.message);
        let e = parse("<a/>\n<b></b>").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("second root"), "{}", e.message);
    }

    #[test]
    fn encodings_follow_the_declaration() {
        let latin = b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<a>\xb5m</a>";
        assert_eq!(
            parse(&decode_bytes(latin).unwrap()).unwrap().text,
            "\u{b5}m"
        );
        let bad = b"<?xml version=\"1.0\"?>\n<a>\n1.0\xff</a>";
        let e = decode_bytes(bad).unwrap_err();
        assert_eq!(e.line, 3);
        assert!(decode_bytes("<a>µ</a>".as_bytes()).is_ok());
    }

    #[test]
    fn mismatched_close_is_an_error_with_line() {
        let e = parse("<a>\n<b>\n</a>").unwrap_err();
        assert_eq!(e.line, 3);
    }
}
