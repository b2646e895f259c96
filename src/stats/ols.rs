//! Ordinary least squares: the straight line `y = a + b x` through paired data (§5.3.1, the
//! percentage error in fascicle length against the percentage of the fascicle in the field of
//! view, Figure 5.3; also the aponeurosis lines of §4.3.5).
//!
//! With means `x̄, ȳ` and the centred sums
//! `Sxx = Σ (x_i − x̄)²`, `Syy = Σ (y_i − ȳ)²`, `Sxy = Σ (x_i − x̄)(y_i − ȳ)`:
//!
//! ```text
//! b = Sxy / Sxx,   a = ȳ − b x̄,
//! SSE = Σ (y_i − a − b x_i)²,   R² = 1 − SSE / Syy,   r = Sxy / sqrt(Sxx Syy),
//! s² = SSE / (n − 2),
//! se(b) = sqrt(s² / Sxx),   se(a) = sqrt(s² (1/n + x̄² / Sxx)),
//! t = b / se(b) with n − 2 degrees of freedom,   p = 2 P(T_{n−2} ≥ |t|).
//! ```
//!
//! Conventions for the corner cases (documented, not errors): when all `y` are equal the line
//! `y = ȳ` fits exactly, so SSE = 0 and R² is taken as 1, while the correlation `r` is undefined
//! and reported as NaN. When SSE = 0 the standard errors are 0 and `p_slope` is 0 for a non-zero
//! slope (1 for a zero slope). All x equal is an error: the slope is undefined.
//! [`least_squares_line`] needs n ≥ 2; [`ols`] needs n ≥ 3 (the standard errors use n − 2).

use super::{check_finite, StatsError};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The least-squares line and its fit quality.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LineFit {
    pub n: usize,
    pub slope: f64,
    pub intercept: f64,
    /// Coefficient of determination `1 − SSE/Syy` (1 when all y are equal).
    pub r_squared: f64,
    /// Sum of squared residuals.
    pub sse: f64,
}

/// Ordinary least squares with inference on the coefficients.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ols {
    pub n: usize,
    pub slope: f64,
    pub intercept: f64,
    pub slope_se: f64,
    pub intercept_se: f64,
    /// Pearson correlation (NaN when all y are equal).
    pub r: f64,
    pub r_squared: f64,
    /// Two-sided p-value of the t-test of slope = 0, with n − 2 degrees of freedom.
    pub p_slope: f64,
}

struct Moments {
    n: usize,
    mean_x: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
}

fn moments(what: &'static str, x: &[f64], y: &[f64], needed: usize) -> Result<Moments, StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch {
            what,
            left: x.len(),
            right: y.len(),
        });
    }
    let n = x.len();
    if n < needed {
        return Err(StatsError::TooFew {
            what,
            needed,
            got: n,
        });
    }
    check_finite(what, x)?;
    check_finite(what, y)?;
    let mean_x = x.iter().sum::<f64>() / n as f64;
    let mean_y = y.iter().sum::<f64>() / n as f64;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (xi, yi) in x.iter().zip(y) {
        let (dx, dy) = (xi - mean_x, yi - mean_y);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    if sxx == 0.0 {
        return Err(StatsError::ConstantX { what });
    }
    Ok(Moments {
        n,
        mean_x,
        sxx,
        syy,
        sxy,
    })
}

fn fit_from(m: &Moments, x: &[f64], y: &[f64]) -> LineFit {
    let slope = m.sxy / m.sxx;
    let mean_y = y.iter().sum::<f64>() / m.n as f64;
    let intercept = mean_y - slope * m.mean_x;
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| (yi - intercept - slope * xi).powi(2))
        .sum();
    let r_squared = if m.syy == 0.0 {
        1.0
    } else {
        (1.0 - sse / m.syy).clamp(0.0, 1.0)
    };
    LineFit {
        n: m.n,
        slope,
        intercept,
        r_squared,
        sse,
    }
}

/// The least-squares line `y = intercept + slope·x` (n ≥ 2, x not all equal).
pub fn least_squares_line(x: &[f64], y: &[f64]) -> Result<LineFit, StatsError> {
    let m = moments("least_squares_line", x, y, 2)?;
    Ok(fit_from(&m, x, y))
}

/// Ordinary least squares with standard errors, correlation and the slope's t-test (n ≥ 3).
pub fn ols(x: &[f64], y: &[f64]) -> Result<Ols, StatsError> {
    let m = moments("ols", x, y, 3)?;
    let fit = fit_from(&m, x, y);
    let n = m.n as f64;
    let s2 = fit.sse / (n - 2.0);
    let slope_se = (s2 / m.sxx).sqrt();
    let intercept_se = (s2 * (1.0 / n + m.mean_x * m.mean_x / m.sxx)).sqrt();
    let r = if m.syy == 0.0 {
        f64::NAN
    } else {
        m.sxy / (m.sxx * m.syy).sqrt()
    };
    let p_slope = if slope_se == 0.0 {
        if fit.slope == 0.0 {
            1.0
        } else {
            0.0
        }
    } else {
        let t = (fit.slope / slope_se).abs();
        // Degrees of freedom n − 2 ≥ 1 and scale 1 are always valid parameters.
        let dist = StudentsT::new(0.0, 1.0, n - 2.0).expect("valid Student's t parameters");
        (2.0 * dist.sf(t)).min(1.0)
    };
    Ok(Ols {
        n: m.n,
        slope: fit.slope,
        intercept: fit.intercept,
        slope_se,
        intercept_se,
        r,
        r_squared: fit.r_squared,
        p_slope,
    })
}
