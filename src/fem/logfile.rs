//! Logfile (placeholder).
/// Run.
pub struct FebRun;
/// Run.
pub fn run_feb_file() {}
