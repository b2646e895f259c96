//! The commands that take a user's files (`fascicle fem`, `fibres`, `tracts` and `probe`),
//! each thin over the library: read and check every input, compute, then write every output at
//! once (a staging folder renamed into place, `report::output::Staging`), so a failure leaves
//! nothing half-written. Exit codes: 0 done, 1 a failed computation, 2 a bad input or usage.

pub mod fem;
pub mod fibres;
pub mod probe;
pub mod tracts;

use crate::own_muscle::OwnError;
use crate::report::output::{check_out_dir, Staging};
use std::path::Path;

/// Prints `e` and returns its exit code.
fn fail(e: &OwnError) -> i32 {
    eprintln!("error: {e}");
    if e.is_input() {
        2
    } else {
        1
    }
}

/// Checks `--out` before any work (exit 2 with the path when it cannot be a folder for files).
fn check_out(out: &Path) -> Result<(), i32> {
    check_out_dir(out).map_err(|e| {
        eprintln!("error: --out {e}");
        2
    })
}

/// Writes `files` (name, bytes) into `out` all at once and lists them; exit 1 on a write error.
fn write_all<N: AsRef<str>>(out: &Path, files: &[(N, Vec<u8>)], quiet: bool) -> i32 {
    let result = (|| {
        let mut staging = Staging::new(out)?;
        for (name, bytes) in files {
            staging.write(name.as_ref(), bytes)?;
        }
        staging.commit()
    })();
    match result {
        Ok(written) => {
            if !quiet {
                for w in written {
                    eprintln!("wrote {}", w.display());
                }
            }
            0
        }
        Err(e) => {
            eprintln!("error: writing into {}: {e}", out.display());
            1
        }
    }
}
