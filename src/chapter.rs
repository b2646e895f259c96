//! What a chapter is to the build: a computation that takes its inputs folder and a context (cache,
//! progress) and returns its report: named quantities, printed numbers, tables, figures and the
//! narrative (DESIGN.md, "Data flow").

use crate::report::{Figure, Published, Registry, Table};
use std::path::{Path, PathBuf};

/// Everything a chapter produced.
#[derive(Debug, Clone)]
pub struct ChapterReport {
    /// `ch3`, `ch4`, ...
    pub id: String,
    pub title: String,
    pub registry: Registry,
    pub published: Published,
    pub tables: Vec<Table>,
    pub figures: Vec<Figure>,
    /// The chapter's narrative (its `chapter.md.tera`), as a tera template; rendered with the live
    /// values of `registry`.
    pub narrative_template: String,
    /// Inputs read, with their SHA-256, for the manifest.
    pub inputs: Vec<(String, String)>,
    /// Solver and mesh settings, for the manifest.
    pub settings: serde_json::Value,
    /// Data files for other tools (FE input, VTK, STL, per-fascicle CSV), by file name; written to
    /// `exports/<chapter id>/`.
    pub exports: Vec<(String, Vec<u8>)>,
}

/// The shared state of a build (`crate::cache::Context`: the chapters folder, the step cache,
/// progress), re-exported where the chapters have always found it.
pub use crate::cache::Context;

/// The chapters folder of the source tree this binary was built from.
pub fn default_chapters_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("chapters")
}

/// Whether `dir` is a chapters folder (it holds `ch3_ex_vivo/inputs.toml`).
fn is_chapters_dir(dir: &Path) -> bool {
    dir.join("ch3_ex_vivo").join("inputs.toml").is_file()
}

/// The chapters folder a command without `--chapters-dir` uses, and where it was found: the
/// working folder's `chapters/` first (so a moved or installed binary run in a checkout of the
/// repository uses that checkout), then the source tree the binary was built from. `Err` lists
/// where it looked.
pub fn find_chapters_dir() -> Result<(PathBuf, &'static str), String> {
    let cwd = std::env::current_dir().unwrap_or_default();
    let here = cwd.join("chapters");
    if is_chapters_dir(&here) {
        return Ok((here, "the working folder's"));
    }
    let built = default_chapters_dir();
    if is_chapters_dir(&built) {
        return Ok((built, "the source tree this binary was built from"));
    }
    Err(format!(
        "no chapters folder: looked for chapters/ch3_ex_vivo/inputs.toml in the working folder ({}) and in the source tree this binary was built from ({}); run fascicle in a checkout of the repository or pass --chapters-dir",
        cwd.display(),
        built.display()
    ))
}

pub use crate::cache::sha256_hex;

/// Why a chapter could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ChapterError {
    /// A bad input file or value (the CLI exits with code 2).
    #[error(transparent)]
    Input(#[from] crate::inputs::InputError),
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A computation that failed (a solve that did not converge, a degenerate geometry).
    #[error("{step}: {message}")]
    Compute { step: String, message: String },
}

impl From<crate::mg_model::ModelError> for ChapterError {
    fn from(e: crate::mg_model::ModelError) -> Self {
        match e {
            crate::mg_model::ModelError::Input(e) => ChapterError::Input(e),
            crate::mg_model::ModelError::Compute { step, message } => {
                ChapterError::Compute { step, message }
            }
        }
    }
}

impl ChapterError {
    pub fn compute(step: &str, message: impl std::fmt::Display) -> ChapterError {
        ChapterError::Compute {
            step: step.into(),
            message: message.to_string(),
        }
    }
}

/// A chapter the build knows: its id, folder, title, and the function that computes it.
pub struct ChapterEntry {
    pub id: &'static str,
    pub folder: &'static str,
    pub title: &'static str,
    pub run: fn(&Context) -> Result<ChapterReport, ChapterError>,
    /// Loads and checks every input file the chapter reads, computing nothing: the build runs it
    /// for every selected chapter before the first computation, so a bad input anywhere fails at
    /// once (exit 2) instead of after the chapters before it.
    pub check: fn(&Context) -> Result<(), ChapterError>,
    /// Table and figure ids with what they show, for `fascicle list`.
    pub contents: fn() -> Vec<(&'static str, &'static str)>,
}

pub use crate::inputs::read_hashed as read_chapter_file;

/// The three files every chapter folder holds, loaded and checked: its typed inputs
/// (`inputs.toml`), its printed numbers (`published.toml`) and its narrative template
/// (`chapter.md.tera`), with each file's (path, SHA-256) for the manifest.
pub struct ChapterFiles<T> {
    pub inputs: T,
    pub published: crate::report::Published,
    pub narrative: String,
    pub hashes: Vec<(String, String)>,
}

impl<T: serde::de::DeserializeOwned + serde::Serialize + crate::inputs::Validate> ChapterFiles<T> {
    /// Loads the files of chapter folder `folder`.
    pub fn load(ctx: &Context, folder: &str) -> Result<ChapterFiles<T>, ChapterError> {
        let dir = ctx.chapter_dir(folder);
        let (inputs_path, inputs_text, inputs_hash) = read_chapter_file(&dir, "inputs.toml")?;
        let inputs: T = crate::inputs::parse(&inputs_path, &inputs_text)?;
        let (published_path, published_text, published_hash) =
            read_chapter_file(&dir, "published.toml")?;
        let published = crate::report::Published::parse(&published_path, &published_text)?;
        let (narrative_path, narrative, narrative_hash) =
            read_chapter_file(&dir, "chapter.md.tera")?;
        crate::report::render::check_template(&narrative_path, &narrative)?;
        Ok(ChapterFiles {
            inputs,
            published,
            narrative,
            hashes: vec![inputs_hash, published_hash, narrative_hash],
        })
    }
}
