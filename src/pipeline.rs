//! The build: runs the chosen chapters through the shared context, renders the report and writes
//! every file atomically (staged, then renamed into place only when all succeeded), plus
//! `timings.json`, the one output that differs between runs.

use crate::cache::Cache;
use crate::chapter::{ChapterEntry, ChapterError, ChapterReport, Context};
use crate::report::output::Staging;
use std::path::PathBuf;
use std::time::Instant;

/// What to build and where.
#[derive(Debug, Clone)]
pub struct BuildOptions {
    /// Writes `figures/` and `report/` here.
    pub out_dir: PathBuf,
    /// Chapter ids to build (`ch3`); all when empty.
    pub chapters: Vec<String>,
    pub chapters_dir: PathBuf,
    pub quiet: bool,
    /// Reuse cached expensive steps (in `out_dir/.fascicle-cache`).
    pub use_cache: bool,
}

/// Why a build failed.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("unknown chapter `{0}` (known: {1})")]
    UnknownChapter(String, String),
    #[error("chapter {chapter}: {source}")]
    Chapter {
        chapter: String,
        #[source]
        source: ChapterError,
    },
    #[error(transparent)]
    Render(#[from] crate::report::render::RenderError),
    #[error("writing the outputs: {0}")]
    Io(#[from] std::io::Error),
    /// `--out` cannot hold the outputs (an existing file, unwritable, in /proc).
    #[error("--out {0}")]
    OutDir(String),
}

impl BuildError {
    /// True when the failure is a bad input (exit code 2).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            BuildError::Chapter {
                source: ChapterError::Input(_),
                ..
            } | BuildError::UnknownChapter(..)
                | BuildError::OutDir(_)
        )
    }
}

/// The chapters to run, in order.
pub fn select(chapters: &[String]) -> Result<Vec<&'static ChapterEntry>, BuildError> {
    let all = crate::chapters::all();
    if chapters.is_empty() {
        return Ok(all.iter().collect());
    }
    chapters
        .iter()
        .map(|id| {
            all.iter().find(|c| c.id == id).ok_or_else(|| {
                BuildError::UnknownChapter(
                    id.clone(),
                    all.iter().map(|c| c.id).collect::<Vec<_>>().join(", "),
                )
            })
        })
        .collect()
}

/// What running the chapters gave: their reports, the seconds each took, and the cache's log.
#[derive(Debug)]
pub struct ChapterRun {
    pub reports: Vec<ChapterReport>,
    pub seconds: Vec<(String, f64)>,
    pub cache_log: Vec<String>,
    /// The wall seconds of every step computed (not reused) in this build.
    pub step_seconds: Vec<(String, f64)>,
}

/// Checks what a build needs before it computes anything: the output folder, and every input
/// file of every selected chapter (each chapter's `check`).
pub fn check_inputs(opts: &BuildOptions) -> Result<(), BuildError> {
    crate::report::output::check_out_dir(&opts.out_dir).map_err(BuildError::OutDir)?;
    let ctx = Context {
        chapters_dir: opts.chapters_dir.clone(),
        cache: Cache::disabled(),
        quiet: true,
    };
    for entry in select(&opts.chapters)? {
        (entry.check)(&ctx).map_err(|source| BuildError::Chapter {
            chapter: entry.id.to_string(),
            source,
        })?;
    }
    Ok(())
}

/// Runs the chapters.
pub fn run_chapters(opts: &BuildOptions) -> Result<ChapterRun, BuildError> {
    check_inputs(opts)?;
    let entries = select(&opts.chapters)?;
    let cache = if opts.use_cache {
        Cache::new(opts.out_dir.join(".fascicle-cache"))
    } else {
        Cache::disabled()
    };
    let ctx = Context {
        chapters_dir: opts.chapters_dir.clone(),
        cache,
        quiet: opts.quiet,
    };
    let mut reports = Vec::new();
    let mut timings = Vec::new();
    for entry in entries {
        ctx.say(&format!("{}: {}", entry.id, entry.title));
        let start = Instant::now();
        let report = (entry.run)(&ctx).map_err(|source| BuildError::Chapter {
            chapter: entry.id.to_string(),
            source,
        })?;
        timings.push((entry.id.to_string(), start.elapsed().as_secs_f64()));
        reports.push(report);
    }
    Ok(ChapterRun {
        reports,
        seconds: timings,
        cache_log: ctx.cache.log(),
        step_seconds: ctx.cache.seconds(),
    })
}

/// Builds the report: run, render, write. Returns the reports (for `check`) and the files written.
/// A build that fails leaves no output folder it created itself (the cache in it included); an
/// output folder that existed keeps its previous outputs.
pub fn build(opts: &BuildOptions) -> Result<(Vec<ChapterReport>, Vec<PathBuf>), BuildError> {
    let existed = opts.out_dir.exists();
    let result = build_into(opts);
    if result.is_err() && !existed && opts.out_dir.is_dir() {
        let _ = std::fs::remove_dir_all(&opts.out_dir);
    }
    result
}

fn build_into(opts: &BuildOptions) -> Result<(Vec<ChapterReport>, Vec<PathBuf>), BuildError> {
    let start = Instant::now();
    let ChapterRun {
        reports,
        seconds: timings,
        cache_log,
        step_seconds,
    } = run_chapters(opts)?;
    let files = crate::report::render::render(&reports)?;
    let mut staging = Staging::new(&opts.out_dir)?;
    for (path, bytes) in &files {
        staging.write(path, bytes)?;
    }
    let timing_json = serde_json::json!({
        "chapters_s": timings.iter().map(|(c, s)| (c.clone(), serde_json::json!(s))).collect::<serde_json::Map<_, _>>(),
        "total_s": start.elapsed().as_secs_f64(),
        "cache": cache_log,
        "steps_s": step_seconds.iter().map(|(s, t)| serde_json::json!({"step": s, "seconds": t})).collect::<Vec<_>>(),
    });
    staging.write(
        "report/timings.json",
        serde_json::to_string_pretty(&timing_json).expect("json") + "\n",
    )?;
    let written = staging.commit()?;
    if !opts.quiet {
        for line in &cache_log {
            eprintln!("  cache: {line}");
        }
    }
    Ok((reports, written))
}
