//! Build script: embeds the git commit and two hashes of the Rust sources (src/, chapters/): the
//! source hash of every file, which the manifest prints to name the code that made a report, and
//! the step hash, which keys the step cache (`src/cache.rs`) so that a cached result is reused
//! only when the code that computes it is unchanged.
//!
//! The step hash leaves out the presentation code, listed in [`PRESENTATION`]: the report's
//! grading, tables and rendering, the plots (the simulated images' line drawings included), the
//! chapters' figures and tables, and the command line. No cached step (the chapter 3 model runs,
//! the MG model's relaxed run, contraction and modulus continuation) calls into them, so editing a
//! table's layout or a figure's palette re-renders the report from the cached steps in seconds
//! instead of recomputing the models. A module that a cached step calls must not be listed here.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Presentation code, by path prefix (folders end in `/`) or file name within a chapter folder
/// (`chapters/*/NAME`): outside the step hash (see the top comment).
const PRESENTATION: &[&str] = &[
    "src/report/",
    "src/plot.rs",
    "src/ultrasound/drawing.rs",
    "src/commands/",
    "src/cli.rs",
    "src/main.rs",
    "src/own_muscle/",
    "chapters/*/figures.rs",
    "chapters/*/tables.rs",
];

fn is_presentation(path: &str) -> bool {
    PRESENTATION
        .iter()
        .any(|p| match p.strip_prefix("chapters/*/") {
            Some(name) => {
                path.starts_with("chapters/")
                    && path.matches('/').count() == 2
                    && path.ends_with(name)
            }
            None => path.starts_with(p),
        })
}

/// The first 12 bytes of SHA-256 over the paths and contents of `files`, as hex.
fn hash(files: &[(String, Vec<u8>)]) -> String {
    let mut h = Sha256::new();
    for (path, bytes) in files {
        h.update(path.as_bytes());
        h.update(bytes);
    }
    h.finalize()
        .iter()
        .take(12)
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn main() {
    let mut paths = Vec::new();
    rust_files(Path::new("src"), &mut paths);
    rust_files(Path::new("chapters"), &mut paths);
    paths.sort();
    let files: Vec<(String, Vec<u8>)> = paths
        .iter()
        .map(|f| {
            let path = f.to_string_lossy().replace('\\', "/");
            (path, std::fs::read(f).unwrap_or_default())
        })
        .collect();
    let steps: Vec<(String, Vec<u8>)> = files
        .iter()
        .filter(|(path, _)| !is_presentation(path))
        .cloned()
        .collect();
    println!("cargo:rustc-env=FASCICLE_SOURCE_HASH={}", hash(&files));
    println!("cargo:rustc-env=FASCICLE_STEP_HASH={}", hash(&steps));
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=FASCICLE_GIT_COMMIT={commit}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=chapters");
    // The commit changes with HEAD and the branch refs; in a git worktree `.git` is a file, so
    // ask git where its folder is, and watch only paths that exist (cargo reruns the script on
    // every build for a watched path that is missing).
    let git_dir = std::process::Command::new("git")
        .args(["rev-parse", "--git-dir"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    if let Some(dir) = git_dir {
        for watched in [dir.join("HEAD"), dir.join("refs/heads")] {
            if watched.exists() {
                println!("cargo:rerun-if-changed={}", watched.display());
            }
        }
    }
}
