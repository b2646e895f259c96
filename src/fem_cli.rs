//! `fascicle fem FILE.feb`: solves an FEBio input with the FE core and prints `norm: <value>`.

use std::path::Path;

/// Runs the FE core on `file`, writing its logfiles into `out`; returns the exit code.
pub fn run(file: &Path, out: &Path) -> i32 {
    let _ = (file, out);
    eprintln!("error: the FE core is not merged into this build yet");
    1
}
