//! Typed inputs: every parameter of a chapter lives in its `inputs.toml`, is parsed into a typed
//! struct per concern (geometry, material, mesh, solver, probe) and validated on load.
//!
//! A bad input (a missing, mistyped or wrongly typed key, or a non-physical value) becomes an
//! [`InputError`] that names the file, the key and what was expected.

use crate::quote::clip;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A rejected input: which file, which key (dotted TOML path), and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: expected {expected}", file.display(), if key.is_empty() { String::new() } else { format!(": key `{key}`") })]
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

/// Parses `text` (the contents of `file`) into `T`, then validates it. A TOML syntax error names
/// its line; a value serde refuses names the key by its path as written in the file
/// (`serde_path_to_error`: `mesh.cells_across`, `tracts.seed_spacing_mm`, `outline[3]`).
pub fn parse<T: DeserializeOwned + Serialize + Validate>(
    file: &Path,
    text: &str,
) -> Result<T, InputError> {
    let de = toml::de::Deserializer::parse(text).map_err(|e| syntax_error(file, text, &e))?;
    let value: T = serde_path_to_error::deserialize(de).map_err(|e| value_error(file, text, &e))?;
    same_array_lengths(file, text, &value)?;
    value
        .validate("")
        .map_err(|c| InputError::new(file, c.key, c.expected))?;
    Ok(value)
}

/// Reads and parses a TOML file into `T` (see [`parse`]).
pub fn load<T: DeserializeOwned + Serialize + Validate>(file: &Path) -> Result<T, InputError> {
    parse(file, &read_text(file)?)
}

/// The text of an input file, or an error saying why it cannot be read (missing, a folder,
/// unreadable, not UTF-8).
pub fn read_text(file: &Path) -> Result<String, InputError> {
    if file.is_dir() {
        return Err(InputError::new(file, "", "a TOML file, found a folder"));
    }
    std::fs::read_to_string(file).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => "the file does not exist".to_string(),
            std::io::ErrorKind::InvalidData => "UTF-8 text, found bytes that are not".to_string(),
            _ => e.to_string(),
        };
        InputError::new(file, "", format!("a readable file ({why})"))
    })
}

/// Serde reads a fixed-size array (`[f64; 2]`) from the first elements of a longer TOML array
/// and drops the rest without a word; the value written back must hold every array of the file
/// at its length, or the key is named with the lengths.
fn same_array_lengths<T: Serialize>(file: &Path, text: &str, value: &T) -> Result<(), InputError> {
    let (Ok(written), Ok(read)) = (toml::Table::try_from(value), text.parse::<toml::Table>())
    else {
        return Ok(());
    };
    fn walk(
        path: &str,
        read: &toml::Value,
        written: &toml::Value,
    ) -> Option<(String, usize, usize)> {
        use toml::Value;
        match (read, written) {
            (Value::Array(a), Value::Array(b)) => {
                if a.len() != b.len() {
                    return Some((path.to_string(), a.len(), b.len()));
                }
                a.iter()
                    .zip(b)
                    .enumerate()
                    .find_map(|(i, (x, y))| walk(&format!("{path}[{i}]"), x, y))
            }
            (Value::Table(a), Value::Table(b)) => a.iter().find_map(|(k, x)| {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                b.get(k).and_then(|y| walk(&p, x, y))
            }),
            _ => None,
        }
    }
    match walk("", &toml::Value::Table(read), &toml::Value::Table(written)) {
        Some((key, given, kept)) => Err(InputError::new(
            file,
            key,
            format!("an array of {kept} values, got {given}"),
        )),
        None => Ok(()),
    }
}

/// The 1-based line of byte offset `at` of `text`.
fn line_at(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

/// A TOML syntax error: no key can be trusted, so the line and what the parser expected.
fn syntax_error(file: &Path, text: &str, e: &toml::de::Error) -> InputError {
    let line = line_at(text, e.span().map(|s| s.start).unwrap_or(0));
    let message = e.message().trim().replace('\n', " ");
    InputError::new(
        file,
        "",
        format!("valid TOML at line {line}: {}", clip(&message)),
    )
}

/// A value serde refused, at the key path `serde_path_to_error` tracked.
fn value_error(
    file: &Path,
    text: &str,
    e: &serde_path_to_error::Error<toml::de::Error>,
) -> InputError {
    let inner = e.inner();
    let message = inner.message().trim().replace('\n', " ");
    let line = line_at(text, inner.span().map(|s| s.start).unwrap_or(0));
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let join = |name: &str| {
        if path == name || path.ends_with(&format!(".{name}")) {
            path.clone()
        } else if path.is_empty() {
            name.to_string()
        } else {
            format!("{path}.{name}")
        }
    };
    let named = backticked(&message).map(|n| clip(&n));
    let (key, expected) = if message.starts_with("missing field") {
        (
            join(&named.unwrap_or_default()),
            format!("a value for this required key, which is missing (table at line {line})"),
        )
    } else if message.starts_with("unknown field") {
        let known = message
            .split_once("expected one of ")
            .map(|(_, k)| k.to_string())
            .or_else(|| {
                message
                    .split_once("there are no fields")
                    .map(|_| "none".into())
            })
            .unwrap_or_default();
        (
            join(&named.unwrap_or_default()),
            format!("one of the known keys {known} (line {line}); this key is not one"),
        )
    } else if let (true, Some((_, known))) = (
        message.starts_with("unknown variant"),
        message.split_once("expected one of "),
    ) {
        (
            path.clone(),
            format!(
                "one of the values {known}, got `{}` (line {line})",
                named.unwrap_or_default()
            ),
        )
    } else if let Some((got, want)) = message.split_once(", expected ") {
        (
            path.clone(),
            format!(
                "{}, got {} (line {line})",
                plain_type(want),
                clip(got.trim_start_matches("invalid type: "))
            ),
        )
    } else {
        (path.clone(), format!("{} (line {line})", clip(&message)))
    };
    InputError::new(file, key, expected)
}

/// Serde's names of Rust types in words.
fn plain_type(want: &str) -> String {
    match want.trim() {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a non-negative integer".into(),
        "i64" | "i32" => "an integer".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" | "bool" => "true or false".into(),
        o => o.to_string(),
    }
}

fn backticked(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}

/// Reads the input file `name` of a chapter's folder `dir`, returning its path, its text and its
/// (path as the manifest shows it, SHA-256).
pub fn read_hashed(
    dir: &Path,
    name: &str,
) -> Result<(PathBuf, String, (String, String)), InputError> {
    let path = dir.join(name);
    let text = read_text(&path)?;
    let shown = format!(
        "chapters/{}/{}",
        dir.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        name
    );
    let hash = crate::cache::sha256_hex(text.as_bytes());
    Ok((path, text, (shown, hash)))
}
