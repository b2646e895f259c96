//! Typed inputs: every parameter of a chapter lives in its `inputs.toml`, is parsed into a typed
//! struct per concern (geometry, material, mesh, solver, probe) and validated on load.
//!
//! A bad input (a missing, mistyped or wrongly typed key, or a non-physical value) becomes an
//! [`InputError`] that names the file, the key and what was expected.

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// A rejected input: which file, which key (dotted TOML path), and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: key `{key}`: expected {expected}")]
pub struct InputError {
    pub file: PathBuf,
    pub key: String,
    pub expected: String,
}

impl InputError {
    pub fn new(file: &Path, key: impl Into<String>, expected: impl Into<String>) -> Self {
        InputError {
            file: file.to_path_buf(),
            key: key.into(),
            expected: expected.into(),
        }
    }
}

/// A parameter struct that can check its own values for physical sense.
///
/// `prefix` is the dotted TOML path of the struct inside its file (for example `"geometry"`), so
/// that errors name the full key.
pub trait Validate {
    fn validate(&self, prefix: &str) -> Result<(), Check>;
}

/// One failed check, before the file name is attached: the key (relative to the file) and the
/// expectation.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub key: String,
    pub expected: String,
}

impl Check {
    pub fn fail(prefix: &str, key: &str, expected: impl Into<String>) -> Check {
        let key = if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        };
        Check {
            key,
            expected: expected.into(),
        }
    }
}

/// `value > 0` and finite, else a failed check on `prefix.key`.
pub fn positive(prefix: &str, key: &str, value: f64) -> Result<(), Check> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Check::fail(
            prefix,
            key,
            format!("a finite number > 0, got {value}"),
        ))
    }
}

/// `lo <= value <= hi`, else a failed check on `prefix.key`.
pub fn in_range(prefix: &str, key: &str, value: f64, lo: f64, hi: f64) -> Result<(), Check> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Check::fail(
            prefix,
            key,
            format!("a number in [{lo}, {hi}], got {value}"),
        ))
    }
}

/// `lo <= value <= hi` for a count, else a failed check on `prefix.key` expecting "`what` in
/// [lo, hi]" (`what` names the count: "a cell count", "an iteration count").
pub fn count_in(
    prefix: &str,
    key: &str,
    value: usize,
    (lo, hi): (usize, usize),
    what: &str,
) -> Result<(), Check> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Check::fail(
            prefix,
            key,
            format!("{what} in [{lo}, {hi}], got {value}"),
        ))
    }
}

/// Parses `text` (the contents of `file`) into `T`, then validates it. Serde's messages are turned
/// into an [`InputError`] naming the key it stopped at.
pub fn parse<T: DeserializeOwned + Validate>(file: &Path, text: &str) -> Result<T, InputError> {
    let value: T = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
    value
        .validate("")
        .map_err(|c| InputError::new(file, c.key, c.expected))?;
    Ok(value)
}

/// Reads and parses a TOML file into `T` (see [`parse`]).
pub fn load<T: DeserializeOwned + Validate>(file: &Path) -> Result<T, InputError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| InputError::new(file, "", format!("a readable TOML file ({e})")))?;
    parse(file, &text)
}

fn toml_error(file: &Path, text: &str, e: &toml::de::Error) -> InputError {
    // toml reports "missing field `x`", "unknown field `x`, expected one of ..." or
    // "invalid type: ..., expected ..." together with the span of the offending table or value;
    // the key is the backticked name, or the key written on the line the span starts on, under the
    // last `[table]` header above it.
    let message = e.message().to_string();
    let start = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
    let before = &text[..start];
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line = text[line_start..].lines().next().unwrap_or("");
    let header = |l: &str| {
        let l = l.trim();
        (l.starts_with('[') && !l.starts_with("[["))
            .then(|| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
    };
    let table = header(line).or_else(|| before.lines().rev().find_map(header));
    let on_line = line
        .split_once('=')
        .map(|(k, _)| k.trim().to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    // "unknown variant `v`, expected one of ..." backticks the value, not the key.
    let variant = message.starts_with("unknown variant");
    let key = if variant {
        on_line.or_else(|| backticked(&message))
    } else {
        backticked(&message).or(on_line)
    }
    .unwrap_or_default();
    let key = match (table, key.is_empty()) {
        (Some(t), false) => format!("{t}.{key}"),
        (Some(t), true) => t,
        (_, _) => key,
    };
    let line_number = before.matches('\n').count() + 1;
    let expected = if message.starts_with("missing field") {
        format!("a value for this required key, which is missing (table at line {line_number})")
    } else if let (true, Some((_, known))) = (variant, message.split_once("expected one of ")) {
        let got = backticked(&message).unwrap_or_default();
        format!("one of the values {known}, got `{got}` (line {line_number})")
    } else if let Some((_, known)) = message.split_once("expected one of ") {
        format!("one of the known keys {known} (line {line_number})")
    } else if let Some((got, want)) = message.split_once(", expected ") {
        format!(
            "{want}, got {} (line {line_number})",
            got.trim_start_matches("invalid type: ")
        )
    } else {
        format!("{message} (line {line_number})")
    };
    InputError::new(file, key, expected)
}

fn backticked(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}
