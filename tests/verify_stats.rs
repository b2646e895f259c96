//! Verification of `fascicle::stats` against published worked examples and hand-computed formulas.

use approx::assert_abs_diff_eq;
use fascicle::stats::*;

#[test]
fn summary_of_a_small_sample() {
    // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, Σ(v − 5)² = 32, sample SD sqrt(32/7), median (4 + 5)/2.
    let s = summary(&[9.0, 2.0, 4.0, 4.0, 5.0, 4.0, 5.0, 7.0]).unwrap();
    assert_eq!(s.n, 8);
    assert_abs_diff_eq!(s.mean, 5.0, epsilon = 1e-15);
    assert_abs_diff_eq!(s.sd.unwrap(), (32.0f64 / 7.0).sqrt(), epsilon = 1e-15);
    assert_abs_diff_eq!(s.median, 4.5, epsilon = 1e-15);
    assert_eq!((s.min, s.max), (2.0, 9.0));
    let odd = summary(&[3.0, 1.0, 2.0]).unwrap();
    assert_eq!(odd.median, 2.0);
}

#[test]
fn summary_of_one_value_has_no_sd_and_empty_is_an_error() {
    let s = summary(&[76.79]).unwrap();
    assert_eq!(s.sd, None);
    assert_eq!(
        (s.mean, s.median, s.min, s.max),
        (76.79, 76.79, 76.79, 76.79)
    );
    assert!(matches!(summary(&[]), Err(StatsError::TooFew { .. })));
    assert!(matches!(
        summary(&[1.0, f64::NAN]),
        Err(StatsError::NotFinite { index: 1, .. })
    ));
}

/// scipy.stats.wilcoxon documentation example (Cushny & Peebles differences, as used by Fisher):
/// W = min(W+, W−) = 24, exact two-sided p = 0.041259765625.
#[test]
fn wilcoxon_scipy_documented_example_exact() {
    let d = [
        6.0, 8.0, 14.0, 16.0, 23.0, 24.0, 28.0, 29.0, 41.0, -48.0, 49.0, 56.0, 60.0, -67.0, 75.0,
    ];
    let zeros = vec![0.0; d.len()];
    let w = wilcoxon_signed_rank(&d, &zeros).unwrap();
    assert_eq!(w.n_nonzero, 15);
    assert_eq!(w.method, WilcoxonMethod::Exact);
    assert_eq!(w.w_minus, 24.0);
    assert_eq!(w.w_plus, 96.0);
    assert_eq!(w.statistic, 24.0);
    assert_abs_diff_eq!(w.p_two_sided, 0.041259765625, epsilon = 1e-15);
    // Swapping the samples swaps W+ and W− but not the statistic or p.
    let sw = wilcoxon_signed_rank(&zeros, &d).unwrap();
    assert_eq!((sw.w_plus, sw.w_minus), (24.0, 96.0));
    assert_eq!(sw.p_two_sided, w.p_two_sided);
}

#[test]
fn wilcoxon_exact_small_cases_by_enumeration() {
    // n = 3, all positive: W− = 0; P(W+ ≤ 0) = 1/8, two-sided 1/4.
    let w = wilcoxon_signed_rank(&[1.0, 2.0, 3.0], &[0.0; 3]).unwrap();
    assert_eq!(w.statistic, 0.0);
    assert_eq!(w.p_two_sided, 0.25);
    // n = 4 with ranks {1} negative: T = 1; subsets of {1,2,3,4} with sum ≤ 1: {}, {1} → 2/16,
    // two-sided 4/16.
    let w = wilcoxon_signed_rank(&[-1.0, 2.0, 3.0, 4.0], &[0.0; 4]).unwrap();
    assert_eq!(w.statistic, 1.0);
    assert_eq!(w.p_two_sided, 0.25);
    // n = 8, W+ = 2 + 4 + 5 + 8 = 19, T = W− = 17, one below the mean 18: by symmetry
    // p = 2 P(W ≤ 17) = 1 − P(W = 18) = 1 − 14/256 (14 subsets of {1..8} sum to 18).
    let w = wilcoxon_signed_rank(&[-1.0, 2.0, -3.0, 4.0, 5.0, -6.0, -7.0, 8.0], &[0.0; 8]).unwrap();
    assert_eq!((w.w_plus, w.statistic), (19.0, 17.0));
    assert_eq!(w.p_two_sided, 1.0 - 14.0 / 256.0);
    // Balanced, n = 3, W+ = W− = 3: 2 P(W ≤ 3) = 2·5/8 is capped at 1.
    let w = wilcoxon_signed_rank(&[1.0, 2.0, -3.0], &[0.0; 3]).unwrap();
    assert_eq!(w.p_two_sided, 1.0);
}

/// A tied case with one zero difference, against the normal-approximation formula by hand.
///
/// Pairs give d = x − y = [0, 1, 2, −2, 3, 3, 3, −4, 5]. The zero is dropped: n = 8.
/// |d| ranks: 1 → 1; 2, 2 → 2.5 each; 3, 3, 3 → 5 each; 4 → 7; 5 → 8.
/// W− = 2.5 + 7 = 9.5, W+ = 36 − 9.5 = 26.5, T = 9.5.
/// μ = 8·9/4 = 18; σ² = 8·9·17/24 − ((2³−2) + (3³−3))/48 = 51 − 30/48 = 50.375.
/// z = −(|9.5 − 18| − 0.5)/√50.375 = −8/√50.375 = −1.1271519…; p = 2Φ(z) = 0.2596783 (Φ from a
/// table: Φ(−1.127) ≈ 0.12985).
#[test]
fn wilcoxon_tied_case_normal_approximation_by_hand() {
    let x = [10.0, 11.0, 12.0, 8.0, 13.0, 13.0, 13.0, 6.0, 15.0];
    let y = [10.0; 9];
    let w = wilcoxon_signed_rank(&x, &y).unwrap();
    assert_eq!(w.n_nonzero, 8);
    assert!(w.ties);
    assert_eq!(w.method, WilcoxonMethod::NormalApprox { continuity: true });
    assert_eq!((w.w_plus, w.w_minus, w.statistic), (26.5, 9.5, 9.5));
    assert_abs_diff_eq!(w.p_two_sided, 0.2596782522097899, epsilon = 1e-9);

    // Without continuity correction: z = −8.5/√50.375.
    let opts = WilcoxonOptions {
        continuity_correction: false,
        ..WilcoxonOptions::default()
    };
    let w = wilcoxon_signed_rank_with(&x, &y, &opts).unwrap();
    assert_eq!(w.method, WilcoxonMethod::NormalApprox { continuity: false });
    let z: f64 = 8.5 / 50.375f64.sqrt();
    // 2(1 − Φ(z)) = erfc(z/√2); statrs' erfc is independent of its normal CDF path.
    let expected = statrs::function::erf::erfc(z / std::f64::consts::SQRT_2);
    assert_abs_diff_eq!(w.p_two_sided, expected, epsilon = 1e-12);
    assert!(w.p_two_sided < 0.2596782522097899);
}

#[test]
fn wilcoxon_large_n_uses_the_normal_approximation_and_matches_exact_closely() {
    // 30 untied differences: exact by default, normal when exact_max_n is lowered.
    let d: Vec<f64> = (1..=30)
        .map(|k| if k % 3 == 0 { -(k as f64) } else { k as f64 })
        .collect();
    let zeros = vec![0.0; d.len()];
    let exact = wilcoxon_signed_rank(&d, &zeros).unwrap();
    let approx = wilcoxon_signed_rank_with(
        &d,
        &zeros,
        &WilcoxonOptions {
            exact_max_n: 10,
            ..WilcoxonOptions::default()
        },
    )
    .unwrap();
    assert_eq!(exact.method, WilcoxonMethod::Exact);
    assert_eq!(
        approx.method,
        WilcoxonMethod::NormalApprox { continuity: true }
    );
    assert_eq!(exact.statistic, approx.statistic);
    assert!((exact.p_two_sided - approx.p_two_sided).abs() < 0.01);
}

#[test]
fn wilcoxon_rejects_bad_input() {
    assert!(matches!(
        wilcoxon_signed_rank(&[1.0, 2.0], &[1.0]),
        Err(StatsError::LengthMismatch { .. })
    ));
    assert!(matches!(
        wilcoxon_signed_rank(&[1.0, 2.0], &[1.0, 2.0]),
        Err(StatsError::TooFew { .. })
    ));
}

/// Anscombe's quartet, data set I: y = 3.0001 + 0.5001 x, r² = 0.6665, se(slope) = 0.1179,
/// se(intercept) = 1.1247, t = 4.24 on 9 df, p = 0.00217 (Anscombe 1973; R's `summary(lm(y1 ~ x1))`).
#[test]
fn ols_anscombe_quartet_one() {
    let x = [10.0, 8.0, 13.0, 9.0, 11.0, 14.0, 6.0, 4.0, 12.0, 7.0, 5.0];
    let y = [
        8.04, 6.95, 7.58, 8.81, 8.33, 9.96, 7.24, 4.26, 10.84, 4.82, 5.68,
    ];
    let fit = ols(&x, &y).unwrap();
    assert_eq!(fit.n, 11);
    assert_abs_diff_eq!(fit.slope, 0.5001, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.intercept, 3.0001, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.r_squared, 0.6665, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.r, 0.8164, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.slope_se, 0.1179, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.intercept_se, 1.1247, epsilon = 5e-5);
    assert_abs_diff_eq!(fit.p_slope, 0.00217, epsilon = 5e-6);
}

#[test]
fn ols_exact_line() {
    let x = [-2.0, 0.0, 1.0, 3.5, 7.0];
    let y: Vec<f64> = x.iter().map(|v| 1.5 - 0.25 * v).collect();
    let fit = ols(&x, &y).unwrap();
    assert_abs_diff_eq!(fit.slope, -0.25, epsilon = 1e-14);
    assert_abs_diff_eq!(fit.intercept, 1.5, epsilon = 1e-14);
    assert_abs_diff_eq!(fit.r, -1.0, epsilon = 1e-14);
    assert_abs_diff_eq!(fit.r_squared, 1.0, epsilon = 1e-14);
    assert!(fit.slope_se < 1e-14 && fit.intercept_se < 1e-13);
    assert!(fit.p_slope < 1e-10);
}

#[test]
fn ols_corner_cases() {
    // Constant y: exact horizontal line, R² = 1 by convention, r undefined.
    let fit = ols(&[1.0, 2.0, 3.0], &[4.0, 4.0, 4.0]).unwrap();
    assert_eq!((fit.slope, fit.intercept, fit.r_squared), (0.0, 4.0, 1.0));
    assert!(fit.r.is_nan());
    assert_eq!(fit.p_slope, 1.0);
    assert!(matches!(
        ols(&[2.0, 2.0, 2.0], &[1.0, 2.0, 3.0]),
        Err(StatsError::ConstantX { .. })
    ));
    assert!(matches!(
        ols(&[1.0, 2.0], &[1.0, 2.0]),
        Err(StatsError::TooFew { needed: 3, .. })
    ));
    let line = least_squares_line(&[1.0, 2.0], &[1.0, 3.0]).unwrap();
    assert_eq!((line.slope, line.intercept), (2.0, -1.0));
}

#[test]
fn percentage_errors_of_equation_7_and_table_5() {
    // Table 5, [15,5] relaxed: 3D 68.96, linearized 64.88 → signed (3D − Lin)/3D = +5.9 % ("6%").
    assert_abs_diff_eq!(
        percent_error_signed_table5(64.88, 68.96).unwrap(),
        (68.96 - 64.88) / 68.96 * 100.0,
        epsilon = 1e-12
    );
    assert_eq!(
        percent_error_signed_table5(64.88, 68.96).unwrap().round(),
        6.0
    );
    // [0,0] relaxed: 55.30 vs 58.88 → −6 %.
    assert_eq!(
        percent_error_signed_table5(58.88, 55.30).unwrap().round(),
        -6.0
    );
    // Equation 7 is the absolute value of the same quantity.
    assert_abs_diff_eq!(
        percent_error_abs(58.88, 55.30).unwrap(),
        (58.88 - 55.30) / 55.30 * 100.0,
        epsilon = 1e-12
    );
    assert!(matches!(
        percent_error_abs(1.0, 0.0),
        Err(StatsError::ZeroReference { .. })
    ));
}

#[test]
fn wilcoxon_can_count_round_off_differences_as_zeros() {
    // Two pairs agree up to round-off: exact zeros only keeps them (n = 5), a relative tolerance
    // of 1e-9 drops them with the exact zero (n = 3).
    let x = [10.0, 20.0 + 1e-14, 30.0, 4.0, -7.0 * (1.0 + 1e-15), 5.0];
    let y = [12.0, 20.0, 31.5, 3.0, -7.0, 5.0];
    let exact = wilcoxon_signed_rank(&x, &y).unwrap();
    assert_eq!(exact.n_nonzero, 5);
    let tolerant = WilcoxonOptions {
        zero_rtol: 1e-9,
        ..WilcoxonOptions::default()
    };
    let w = wilcoxon_signed_rank_with(&x, &y, &tolerant).unwrap();
    assert_eq!(w.n_nonzero, 3);
    let plain = wilcoxon_signed_rank(&[10.0, 30.0, 4.0], &[12.0, 31.5, 3.0]).unwrap();
    assert_eq!(
        (w.statistic, w.p_two_sided),
        (plain.statistic, plain.p_two_sided)
    );
    let bad = WilcoxonOptions {
        zero_rtol: -1.0,
        ..WilcoxonOptions::default()
    };
    let err = wilcoxon_signed_rank_with(&x, &y, &bad).unwrap_err();
    assert!(err.to_string().contains("zero_rtol"), "{err}");
}
