//! What the chapter tests share: a chapter's own files read and parsed, the reference CSV's rows
//! for a chapter, and a build context whose step cache is shared by every test binary of a run
//! (`target/tmp/.fascicle-cache`, keyed by the source hash and the inputs), so the shared MG model
//! is computed once per test run.
#![allow(dead_code)]

use fascicle::chapter::Context;
use fascicle::report::Published;
use std::path::Path;

/// The text of `chapters/<folder>/inputs.toml`.
pub fn inputs_text(folder: &str) -> String {
    std::fs::read_to_string(format!("chapters/{folder}/inputs.toml")).expect("inputs.toml")
}

/// `chapters/<folder>/inputs.toml`, parsed and validated.
pub fn inputs<T: serde::de::DeserializeOwned + serde::Serialize + fascicle::inputs::Validate>(
    folder: &str,
) -> T {
    fascicle::inputs::parse(Path::new("inputs.toml"), &inputs_text(folder)).expect("valid inputs")
}

/// `chapters/<folder>/published.toml`, parsed.
pub fn published(folder: &str) -> Published {
    let text = std::fs::read_to_string(format!("chapters/{folder}/published.toml"))
        .expect("published.toml");
    Published::parse(Path::new("published.toml"), &text).expect("valid published.toml")
}

/// The rows of `chapters/dissertation-numbers.csv` whose id starts with one of `prefixes`.
pub fn csv_rows(prefixes: &[&str]) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path("chapters/dissertation-numbers.csv").expect("the CSV");
    r.records()
        .map(|x| x.expect("a row"))
        .filter(|x| prefixes.iter().any(|p| x[0].starts_with(p)))
        .collect()
}

/// A quiet build context over `chapters/` with the test run's shared step cache.
pub fn context() -> Context {
    Context {
        chapters_dir: Path::new("chapters").to_path_buf(),
        cache: fascicle::cache::Cache::new(
            std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(".fascicle-cache"),
        ),
        quiet: true,
    }
}

/// A fresh, empty scratch folder `<temp>/fascicle-<what>-<pid>-<name>`.
pub fn scratch(what: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("fascicle-{what}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `fascicle` binary with `args` on `threads` worker threads.
pub fn fascicle(args: &[&str], threads: &str) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

/// A path as the `&str` a command line takes.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
