//! Descriptive summary of a sample (§5.3: "mean ± std." of Tables 4.3 and 5 and Appendix 2).
//!
//! For values `v_1 … v_n`:
//!
//! ```text
//! mean = (1/n) Σ v_i,    sd = sqrt( Σ (v_i − mean)² / (n − 1) )   (sample SD, n ≥ 2),
//! median = middle value of the sorted sample (mean of the two middle values for even n).
//! ```
//!
//! The SD of a single value is undefined with the n − 1 denominator, so `sd` is `None` for
//! `n < 2`. (The dissertation prints "± 0.00" for its single-fascicle columns, which is what
//! MATLAB's `std` returns for one value; a caller that wants that convention writes
//! `sd.unwrap_or(0.0)` and says so.) Sums run in the order given, so results are reproducible.

use super::{check_finite, StatsError};

/// n, mean, sample SD, median, min and max of a sample.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (denominator n − 1); `None` when `n < 2`.
    pub sd: Option<f64>,
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

/// Summarises `values` (at least one, all finite).
pub fn summary(values: &[f64]) -> Result<Summary, StatsError> {
    let n = values.len();
    if n == 0 {
        return Err(StatsError::TooFew {
            what: "summary",
            needed: 1,
            got: 0,
        });
    }
    check_finite("summary", values)?;
    let mean = values.iter().sum::<f64>() / n as f64;
    let sd = (n >= 2).then(|| {
        let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
        (ss / (n - 1) as f64).sqrt()
    });
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Ok(Summary {
        n,
        mean,
        sd,
        median,
        min: sorted[0],
        max: sorted[n - 1],
    })
}
