//! Writing a build's files so that nothing half-written is ever left in the output folders: every
//! file is first written into a staging folder beside them, and only when the whole build has
//! succeeded is each one renamed into place (a rename within one file system is atomic). A build
//! that fails removes its staging folder and leaves the previous outputs untouched.

use std::path::{Path, PathBuf};

/// Checks an output folder before anything is computed: it may not exist yet (it is created
/// when the first file is written), but it may not be an existing file, lie under `/proc` or
/// `/sys`, or sit below a file; an existing folder must be writable. The error names the path.
pub fn check_out_dir(out: &Path) -> Result<(), String> {
    let shown = out.display();
    let absolute = std::path::absolute(out).unwrap_or_else(|_| out.to_path_buf());
    if absolute.starts_with("/proc") || absolute.starts_with("/sys") {
        return Err(format!(
            "{shown}: lies in a kernel file system (/proc, /sys), expected a folder for files"
        ));
    }
    if out.exists() && !out.is_dir() {
        return Err(format!(
            "{shown}: is an existing file, expected a folder (or a path to create one at)"
        ));
    }
    // The nearest existing ancestor must be a folder (not a file) that can be written.
    let mut at = absolute.as_path();
    while !at.exists() {
        match at.parent() {
            Some(p) => at = p,
            None => break,
        }
    }
    if at.exists() && !at.is_dir() {
        return Err(format!(
            "{shown}: {} is a file, so no folder can be created below it",
            at.display()
        ));
    }
    if at.exists() {
        let probe = at.join(format!(".fascicle-write-probe-{}", std::process::id()));
        match std::fs::write(&probe, b"") {
            Ok(()) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) => return Err(format!("{shown}: {} cannot be written ({e})", at.display())),
        }
    }
    Ok(())
}

/// A set of files being written under `root`.
#[derive(Debug)]
pub struct Staging {
    root: PathBuf,
    staging: PathBuf,
    files: Vec<PathBuf>,
    committed: bool,
}

impl Staging {
    /// Starts a staging folder `root/.fascicle-staging` (removing a stale one).
    pub fn new(root: &Path) -> std::io::Result<Staging> {
        std::fs::create_dir_all(root)?;
        let staging = root.join(".fascicle-staging");
        if staging.exists() {
            std::fs::remove_dir_all(&staging)?;
        }
        std::fs::create_dir_all(&staging)?;
        Ok(Staging {
            root: root.to_path_buf(),
            staging,
            files: Vec::new(),
            committed: false,
        })
    }

    /// Stages `bytes` as `relative` (for example `report/index.html`).
    pub fn write(
        &mut self,
        relative: impl AsRef<Path>,
        bytes: impl AsRef<[u8]>,
    ) -> std::io::Result<()> {
        let relative = relative.as_ref().to_path_buf();
        let path = self.staging.join(&relative);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&path, bytes)?;
        if !self.files.contains(&relative) {
            self.files.push(relative);
        }
        Ok(())
    }

    /// Moves every staged file into place and removes the staging folder.
    pub fn commit(mut self) -> std::io::Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        for relative in &self.files {
            let target = self.root.join(relative);
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent)?;
            }
            std::fs::rename(self.staging.join(relative), &target)?;
            written.push(target);
        }
        std::fs::remove_dir_all(&self.staging)?;
        self.committed = true;
        Ok(written)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Writes one file atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Unique per write (process and a counter), so that two threads writing one path never
    // share a temporary file.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
