//! `fascicle fem FILE.feb [--robust]`: solves an FEBio 4.0 input with the FE core (src/fem), by
//! FEBio's algorithm (or with `--robust` the chapters' robust Newton), writes the logfiles it
//! requests into the output folder, and prints `norm: <value>` on its last line (the L2 norm of
//! the solution over the free degrees of freedom, what `febio4 -task=test` reports).

use std::path::Path;

/// Runs the FE core on `file`, writing its logfiles into `out`; returns the exit code (2 for a bad
/// input file, 1 for a solve that did not converge).
pub fn run(file: &Path, out: &Path, robust: bool) -> i32 {
    if let Err(e) = crate::report::output::check_out_dir(out) {
        eprintln!("error: --out {e}");
        return 2;
    }
    let algorithm = robust.then_some(crate::fem::Algorithm::Robust);
    match crate::fem::run_feb_file_as(file, out, algorithm) {
        Ok(run) => {
            for f in &run.files {
                eprintln!("wrote {}", f.display());
            }
            println!("norm: {}", run.norm);
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                crate::fem::FemError::Input { .. } | crate::fem::FemError::Io { .. } => 2,
                _ => 1,
            }
        }
    }
}
