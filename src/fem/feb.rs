//! FEBio 4.0 reader (placeholder).
use super::{FemError, Model};
/// Reads a file.
pub fn read_feb(_p: &std::path::Path) -> Result<Model, FemError> { todo!() }
/// Parses text.
pub fn parse_feb(_s: &str, _f: &str) -> Result<Model, FemError> { todo!() }
