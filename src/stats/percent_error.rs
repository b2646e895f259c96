//! Percentage error of a linearized (2D) measurement against the 3D one (§5.3.1, Equation 7, and
//! Table 5 / Appendix 2).
//!
//! Equation 7 defines the absolute error
//!
//! ```text
//! E_abs = | (FL_Lin − FL_3D) / FL_3D | × 100 %,
//! ```
//!
//! but Table 5 and Appendix 2 print a signed value equal to
//!
//! ```text
//! E_signed = (FL_3D − FL_Lin) / FL_3D × 100 %
//! ```
//!
//! (positive when the linearized value underestimates the 3D one; see
//! `reference/DISSERTATION-INCONSISTENCIES.md`, item 22). Both are provided, so that a chapter
//! reproduces the tables with the second and states Equation 7 with the first. They apply to
//! pennation angles as well as lengths.

use super::StatsError;

fn check_reference(what: &'static str, three_d: f64, lin: f64) -> Result<(), StatsError> {
    super::check_finite(what, &[three_d, lin])?;
    if three_d == 0.0 {
        return Err(StatsError::ZeroReference {
            what,
            value: three_d,
        });
    }
    Ok(())
}

/// Equation 7: `|lin − three_d| / |three_d| × 100`.
pub fn percent_error_abs(lin: f64, three_d: f64) -> Result<f64, StatsError> {
    check_reference("percent_error_abs", three_d, lin)?;
    Ok(((lin - three_d) / three_d).abs() * 100.0)
}

/// The signed percentage difference Table 5 prints: `(three_d − lin) / three_d × 100`.
pub fn percent_error_signed_table5(lin: f64, three_d: f64) -> Result<f64, StatsError> {
    check_reference("percent_error_signed_table5", three_d, lin)?;
    Ok((three_d - lin) / three_d * 100.0)
}
