//! Quoting user values in error messages: at most [`MAX_QUOTED`] characters of a value are
//! echoed back, so that a 1 MiB attribute or key does not flood the terminal (issue 18).

/// Most characters of an offending value an error message repeats.
pub const MAX_QUOTED: usize = 80;

/// `value` itself when it is at most [`MAX_QUOTED`] characters long, else its first
/// [`MAX_QUOTED`] characters followed by how long it was.
pub fn clip(value: &str) -> String {
    let n = value.chars().count();
    if n <= MAX_QUOTED {
        value.to_string()
    } else {
        let head: String = value.chars().take(MAX_QUOTED).collect();
        format!("{head}... ({n} characters)")
    }
}

/// A message of several lines as at most 12 lines of at most 200 characters each (a parser's
/// report of a long input keeps its first lines).
pub fn clip_lines(message: &str) -> String {
    let lines: Vec<&str> = message.lines().collect();
    let mut out: Vec<String> = lines
        .iter()
        .take(12)
        .map(|l| {
            if l.chars().count() > 200 {
                format!("{}...", l.chars().take(200).collect::<String>())
            } else {
                l.to_string()
            }
        })
        .collect();
    if lines.len() > 12 {
        out.push(format!("... ({} more lines)", lines.len() - 12));
    }
    out.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut() {
        assert_eq!(clip("abc"), "abc");
        let long = "x".repeat(1 << 20);
        let c = clip(&long);
        assert!(c.len() < 120, "{c}");
        assert!(c.ends_with("(1048576 characters)"), "{c}");
    }
}
