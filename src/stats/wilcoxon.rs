//! Wilcoxon matched-pairs signed-rank test (§5.3.3: window vs fascicle tracking; §5.3.4: relaxed vs
//! contracted aponeurosis).
//!
//! For pairs `(x_i, y_i)` the differences `d_i = x_i − y_i` are formed and the zero differences
//! dropped (Wilcoxon's original treatment, scipy's `zero_method="wilcox"`), leaving `n` non-zero
//! differences. With `zero_rtol > 0` a difference counts as zero when
//! `|d_i| ≤ zero_rtol · max(|x_i|, |y_i|)`: two computed measurements of the same thing differ by
//! round-off, not by zero (default 0, exact zeros only, as scipy). Their absolute values are ranked `1 … n`, tied values getting the mean of the ranks
//! they span. Then
//!
//! ```text
//! W+ = Σ_{d_i > 0} rank_i,   W− = Σ_{d_i < 0} rank_i,   W+ + W− = n(n+1)/2,
//! statistic T = min(W+, W−).
//! ```
//!
//! **Exact p** (no ties and `n ≤ exact_max_n`, default 50 as in scipy): under H0 each rank carries
//! a sign + or − with probability ½, so the null distribution of W+ is the count `c_n(k)` of subsets
//! of `{1, …, n}` summing to `k`, divided by `2ⁿ`. The counts follow from the recursion
//! `c_m(k) = c_{m−1}(k) + c_{m−1}(k − m)`, computed in exact integer arithmetic; the distribution
//! is symmetric, and the two-sided p-value is `p = min(1, 2 Σ_{k ≤ T} c_n(k) / 2ⁿ)`.
//!
//! **Normal approximation** (ties present, or `n > exact_max_n`):
//!
//! ```text
//! μ = n(n+1)/4,   σ² = n(n+1)(2n+1)/24 − Σ_groups (t³ − t)/48,
//! z = −max(|T − μ| − ½, 0) / σ   (continuity correction ½ towards the mean, on by default),
//! p = min(1, 2 Φ(z)),
//! ```
//!
//! where `t` is the size of each group of tied |d|. With the continuity correction switched off the
//! `½` is dropped. This is scipy's `wilcoxon(..., zero_method="wilcox", correction=True,
//! method="approx")`.

use super::{check_finite, StatsError};
use statrs::distribution::{ContinuousCDF, Normal};

/// How the p-value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WilcoxonMethod {
    /// Exact null distribution by enumeration (no ties, small n).
    Exact,
    /// Normal approximation with tie correction; `continuity` says whether the ½ correction was
    /// applied.
    NormalApprox { continuity: bool },
}

/// Options of the test; [`Default`] gives exact p for n ≤ 50 without ties and a continuity
/// correction otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WilcoxonOptions {
    /// Largest n for which the exact distribution is used (capped at 100).
    pub exact_max_n: usize,
    /// Apply the continuity correction in the normal approximation.
    pub continuity_correction: bool,
    /// Differences within this fraction of the larger value count as zero (0: exact zeros only).
    pub zero_rtol: f64,
}

impl Default for WilcoxonOptions {
    fn default() -> Self {
        WilcoxonOptions {
            exact_max_n: 50,
            continuity_correction: true,
            zero_rtol: 0.0,
        }
    }
}

/// Result of the signed-rank test.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wilcoxon {
    /// Pairs left after dropping zero differences.
    pub n_nonzero: usize,
    pub w_plus: f64,
    pub w_minus: f64,
    /// `min(W+, W−)`.
    pub statistic: f64,
    pub p_two_sided: f64,
    /// Whether there were ties among the |differences|.
    pub ties: bool,
    pub method: WilcoxonMethod,
}

/// The signed-rank test of `x` against `y` with the default options.
pub fn wilcoxon_signed_rank(x: &[f64], y: &[f64]) -> Result<Wilcoxon, StatsError> {
    wilcoxon_signed_rank_with(x, y, &WilcoxonOptions::default())
}

/// The signed-rank test of `x` against `y` (matched pairs, equal lengths, finite values, at least
/// one non-zero difference).
pub fn wilcoxon_signed_rank_with(
    x: &[f64],
    y: &[f64],
    options: &WilcoxonOptions,
) -> Result<Wilcoxon, StatsError> {
    const WHAT: &str = "wilcoxon_signed_rank";
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch {
            what: WHAT,
            left: x.len(),
            right: y.len(),
        });
    }
    check_finite(WHAT, x)?;
    check_finite(WHAT, y)?;
    if !(options.zero_rtol.is_finite() && options.zero_rtol >= 0.0) {
        return Err(StatsError::Invalid {
            what: WHAT,
            why: format!(
                "zero_rtol must be finite and ≥ 0, got {}",
                options.zero_rtol
            ),
        });
    }
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| (*a - *b).abs() > options.zero_rtol * a.abs().max(b.abs()))
        .map(|(a, b)| a - b)
        .filter(|d| *d != 0.0)
        .collect();
    let n = d.len();
    if n == 0 {
        return Err(StatsError::TooFew {
            what: "wilcoxon_signed_rank (non-zero differences)",
            needed: 1,
            got: 0,
        });
    }
    let (ranks, tie_sizes) = average_ranks(&d);
    let w_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(di, _)| **di > 0.0)
        .map(|(_, r)| r)
        .sum();
    let w_minus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(di, _)| **di < 0.0)
        .map(|(_, r)| r)
        .sum();
    let statistic = w_plus.min(w_minus);
    let ties = tie_sizes.iter().any(|&t| t > 1);
    let exact_max_n = options.exact_max_n.min(100);
    let (p, method) = if !ties && n <= exact_max_n {
        // Without ties every rank is an integer, so T is an integer.
        (
            exact_p(n, statistic.round() as usize),
            WilcoxonMethod::Exact,
        )
    } else {
        let continuity = options.continuity_correction;
        (
            normal_p(n, statistic, &tie_sizes, continuity),
            WilcoxonMethod::NormalApprox { continuity },
        )
    };
    Ok(Wilcoxon {
        n_nonzero: n,
        w_plus,
        w_minus,
        statistic,
        p_two_sided: p,
        ties,
        method,
    })
}

/// Average ranks of `|d|` (1-based) and the sizes of the groups of equal values, in rank order.
fn average_ranks(d: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let n = d.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()));
    let mut ranks = vec![0.0; n];
    let mut groups = Vec::new();
    let mut start = 0;
    while start < n {
        let value = d[order[start]].abs();
        let mut end = start + 1;
        while end < n && d[order[end]].abs() == value {
            end += 1;
        }
        // Positions start..end hold ranks start+1 ..= end; their mean is (start + 1 + end) / 2.
        let rank = 0.5 * (start + 1 + end) as f64;
        for &i in &order[start..end] {
            ranks[i] = rank;
        }
        groups.push(end - start);
        start = end;
    }
    (ranks, groups)
}

/// Exact two-sided p for `T = t` with `n` untied ranks.
fn exact_p(n: usize, t: usize) -> f64 {
    let max_sum = n * (n + 1) / 2;
    let mut counts = vec![0u128; max_sum + 1];
    counts[0] = 1;
    for m in 1..=n {
        for k in (m..=m * (m + 1) / 2).rev() {
            counts[k] += counts[k - m];
        }
    }
    let tail: u128 = counts[..=t.min(max_sum)].iter().sum();
    let total = 2f64.powi(n as i32);
    (2.0 * tail as f64 / total).min(1.0)
}

/// Two-sided p from the normal approximation with tie (and optional continuity) correction.
fn normal_p(n: usize, t: f64, tie_sizes: &[usize], continuity: bool) -> f64 {
    let nf = n as f64;
    let mu = nf * (nf + 1.0) / 4.0;
    let tie_term: f64 = tie_sizes
        .iter()
        .map(|&g| {
            let g = g as f64;
            g * g * g - g
        })
        .sum::<f64>()
        / 48.0;
    let sigma = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term).sqrt();
    let cc = if continuity { 0.5 } else { 0.0 };
    let z = -((t - mu).abs() - cc).max(0.0) / sigma;
    let std_normal = Normal::new(0.0, 1.0).expect("standard normal parameters are valid");
    (2.0 * std_normal.cdf(z)).min(1.0)
}
