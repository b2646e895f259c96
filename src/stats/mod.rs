//! Statistics for the comparisons of chapter 5 (§5.3): descriptive summaries of fascicle
//! lengths and pennation angles, the Wilcoxon matched-pairs signed-rank test used in §5.3.3 and
//! §5.3.4 (window vs fascicle tracking, relaxed vs contracted aponeurosis), ordinary least squares
//! (the percentage error against the fraction of a fascicle in the field of view, Figure 5.3), and
//! the percentage errors of Equation 7 (§5.3.1) and Table 5.
//!
//! statrs 0.19 supplies the distributions (normal, Student's t); the tests and the regression are
//! written here, each in its own module with its maths in the module comment:
//!
//! - [`mod@summary`]: n, mean, sample SD (n − 1), median, min, max;
//! - [`wilcoxon`]: the signed-rank test, exact for small samples without ties, normal
//!   approximation with tie and continuity corrections otherwise;
//! - [`mod@ols`]: the least-squares line `y = a + b x` with standard errors, r, r² and the t-test of
//!   the slope;
//! - [`percent_error`]: Equation 7 (absolute) and the signed convention Table 5 prints.

pub mod ols;
pub mod percent_error;
pub mod summary;
pub mod wilcoxon;

pub use ols::{least_squares_line, ols, LineFit, Ols};
pub use percent_error::{percent_error_abs, percent_error_signed_table5};
pub use summary::{summary, Summary};
pub use wilcoxon::{
    wilcoxon_signed_rank, wilcoxon_signed_rank_with, Wilcoxon, WilcoxonMethod, WilcoxonOptions,
};

/// Why a statistic could not be computed from the data given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("{what}: expected at least {needed} values, got {got}")]
    TooFew {
        what: &'static str,
        needed: usize,
        got: usize,
    },
    #[error("{what}: expected samples of equal length, got {left} and {right}")]
    LengthMismatch {
        what: &'static str,
        left: usize,
        right: usize,
    },
    #[error("{what}: value {index} is not finite ({value})")]
    NotFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{what}: expected x values that are not all equal (the slope is undefined)")]
    ConstantX { what: &'static str },
    #[error("{what}: expected a non-zero reference (3D) value, got {value}")]
    ZeroReference { what: &'static str, value: f64 },
    #[error("{what}: {why}")]
    Invalid { what: &'static str, why: String },
}

/// Checks that every value is finite, naming the first that is not.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), StatsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StatsError::NotFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
