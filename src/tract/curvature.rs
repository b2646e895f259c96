//! Fascicle curvature (Equation 8, §6.2.1): a polynomial fit to a 3D fascicle and its Frenet-Serret
//! curvature.
//!
//! §6.2.1 proposes to express fascicle curvature "as 1/radius (m⁻¹) as the mean curvature of 100
//! equidistant points along the polynomial curve of a fascicle, using the Frenet–Serret formula"
//! (Bolsterlee et al., 2017, 2018; Rana et al., 2014):
//!
//! ```text
//! κ(t) = |ṗ(t) × p̈(t)| / |ṗ(t)|³                                   (Equation 8)
//! ```
//!
//! **Parameter.** The points `p_0 … p_{m−1}` of a fascicle polyline (mm) get the normalised
//! chord-length parameter `t_j = s_j / s_{m−1}`, `s_j = Σ_{i<j} |p_{i+1} − p_i|`, so `t ∈ [0, 1]`.
//!
//! **Fit.** Each coordinate is fitted independently by least squares with a polynomial of degree
//! `n` in `t`. For conditioning the basis is the Chebyshev polynomials `T_k(u)` of `u = 2t − 1`
//! (the same polynomial space as the monomials `1, t, …, tⁿ`):
//!
//! ```text
//! p(t) = Σ_{k=0..n} c_k T_k(2t − 1),   c = argmin Σ_j |p(t_j) − p_j|²,
//! ```
//!
//! solved with a Householder QR of the `m × (n+1)` design matrix (deterministic; rank checked).
//! Derivatives use `d/dt = 2 d/du` and the recurrences
//! `T_{k+1} = 2u T_k − T_{k−1}`, `T'_{k+1} = 2T_k + 2u T'_k − T'_{k−1}`,
//! `T''_{k+1} = 4T'_k + 2u T''_k − T''_{k−1}`.
//!
//! **Summary.** κ is evaluated at `samples` (100 in the text) equidistant `t_i = i/(samples−1)`;
//! the mean and the maximum are reported in 1/m (`κ[1/m] = 1000 κ[1/mm]`), with the root-mean-square
//! distance between the fitted curve and the input points (mm).
//!
//! **Degree.** The text does not state the polynomial degree. [`DEFAULT_DEGREE`] = 3 (a cubic, the
//! usual choice in the DTI tractography work the text follows; it is an assumption here). A cubic
//! captures the smooth, mildly curved fascicles of a muscle (a 50 mm fascicle bent by 20°: κ within
//! 0.3 %); a strongly bent analytic curve needs a higher degree for an exact κ. Measured on circular
//! arcs of 0.1–180° (`tests/verify_curvature.rs`), the worst relative error of κ is 0.18 at degree 3,
//! 1e-2 at 5, 6e-4 at 8, 6e-7 at 10 and 7e-8 at 12; rounding in `p̈` grows with the degree (a
//! straight line gives κ ≈ 1e-14 1/m at degree 2, 6e-13 at 5, 4e-10 at 12).

use nalgebra::{DMatrix, Vector3};

/// Polynomial degree used when the caller has no reason to choose another (see the module text).
pub const DEFAULT_DEGREE: usize = 3;
/// Number of equidistant evaluation points of §6.2.1.
pub const DEFAULT_SAMPLES: usize = 100;

/// A rejected curvature input: what is wrong and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CurvatureError {
    #[error("polynomial degree {degree}: expected 2 ≤ degree ≤ 20 (curvature needs a second derivative)")]
    BadDegree { degree: usize },
    #[error("{samples} samples: expected at least 2")]
    BadSamples { samples: usize },
    #[error("fascicle of {points} points with {distinct} distinct positions: expected at least {needed} distinct points for degree {degree}")]
    TooFewPoints {
        points: usize,
        distinct: usize,
        needed: usize,
        degree: usize,
    },
    #[error("point {index} is not finite: expected finite coordinates (mm)")]
    NonFinite { index: usize },
    #[error("rank-deficient least-squares fit: expected points spread along the fascicle")]
    RankDeficient,
    #[error("fitted curve has (near) zero speed at t = {t}: expected a regular curve")]
    ZeroSpeed { t: f64 },
}

/// A fitted polynomial curve `p(t)`, `t ∈ [0, 1]`, in the Chebyshev basis of `u = 2t − 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyCurve {
    /// `coefficients[k]` multiplies `T_k(2t − 1)`; one vector per degree `k = 0..=n` (mm).
    pub coefficients: Vec<Vector3<f64>>,
    /// Root-mean-square distance between the curve at `t_j` and the input points, mm.
    pub rms_residual_mm: f64,
    /// Chord length of the input polyline, mm.
    pub chord_length_mm: f64,
}

/// Curvature summary of one fascicle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Curvature {
    /// Mean of κ over the samples, 1/m.
    pub mean_per_m: f64,
    /// Maximum of κ over the samples, 1/m.
    pub max_per_m: f64,
    /// RMS fit residual, mm.
    pub rms_residual_mm: f64,
}

/// `(T_k(u), T'_k(u), T''_k(u))` for `k = 0..=n` (derivatives with respect to `u`).
fn chebyshev(u: f64, n: usize) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(n + 1);
    out.push([1.0, 0.0, 0.0]);
    if n >= 1 {
        out.push([u, 1.0, 0.0]);
    }
    for k in 1..n {
        let (p, q) = (out[k], out[k - 1]);
        out.push([
            2.0 * u * p[0] - q[0],
            2.0 * p[0] + 2.0 * u * p[1] - q[1],
            4.0 * p[1] + 2.0 * u * p[2] - q[2],
        ]);
    }
    out
}

/// Normalised chord-length parameters of a polyline, and its chord length.
fn chord_parameters(points: &[Vector3<f64>]) -> (Vec<f64>, f64) {
    let mut s = Vec::with_capacity(points.len());
    let mut total = 0.0;
    s.push(0.0);
    for w in points.windows(2) {
        total += (w[1] - w[0]).norm();
        s.push(total);
    }
    if total > 0.0 {
        s.iter_mut().for_each(|v| *v /= total);
    }
    (s, total)
}

/// Least-squares fit of a degree-`degree` polynomial curve to `points` (mm), parameterised by
/// normalised chord length.
pub fn fit_polynomial_curve(
    points: &[Vector3<f64>],
    degree: usize,
) -> Result<PolyCurve, CurvatureError> {
    if !(2..=20).contains(&degree) {
        return Err(CurvatureError::BadDegree { degree });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(CurvatureError::NonFinite { index });
    }
    let (t, chord) = chord_parameters(points);
    let distinct = 1 + t.windows(2).filter(|w| w[1] > w[0]).count();
    let distinct = if chord > 0.0 { distinct } else { 1 };
    if distinct < degree + 1 {
        return Err(CurvatureError::TooFewPoints {
            points: points.len(),
            distinct,
            needed: degree + 1,
            degree,
        });
    }
    let m = points.len();
    let rows: Vec<Vec<[f64; 3]>> = t
        .iter()
        .map(|&tj| chebyshev(2.0 * tj - 1.0, degree))
        .collect();
    let design = DMatrix::from_fn(m, degree + 1, |j, k| rows[j][k][0]);
    // Centred coordinates keep the coefficients (and their rounding) at the fascicle's own scale.
    let centroid = points.iter().sum::<Vector3<f64>>() / m as f64;
    let rhs = DMatrix::from_fn(m, 3, |j, c| points[j][c] - centroid[c]);
    let qr = design.clone().qr();
    let r = qr.r();
    let diag_max = r.diagonal().iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    if r.diagonal().iter().any(|v| v.abs() <= 1e-12 * diag_max) {
        return Err(CurvatureError::RankDeficient);
    }
    let mut qtb = rhs.clone();
    qr.q_tr_mul(&mut qtb);
    let top = qtb.rows(0, degree + 1).into_owned();
    let coef = r
        .solve_upper_triangular(&top)
        .ok_or(CurvatureError::RankDeficient)?;
    let residual = &design * &coef - rhs;
    let rms_residual_mm = (residual.iter().map(|v| v * v).sum::<f64>() / m as f64).sqrt();
    let mut coefficients: Vec<Vector3<f64>> = (0..=degree)
        .map(|k| Vector3::new(coef[(k, 0)], coef[(k, 1)], coef[(k, 2)]))
        .collect();
    coefficients[0] += centroid;
    Ok(PolyCurve {
        coefficients,
        rms_residual_mm,
        chord_length_mm: chord,
    })
}

impl PolyCurve {
    /// Polynomial degree.
    pub fn degree(&self) -> usize {
        self.coefficients.len() - 1
    }

    /// `(p(t), ṗ(t), p̈(t))`, derivatives with respect to `t` (mm, mm, mm).
    pub fn derivatives(&self, t: f64) -> [Vector3<f64>; 3] {
        let basis = chebyshev(2.0 * t - 1.0, self.degree());
        let mut out = [Vector3::zeros(); 3];
        for (c, b) in self.coefficients.iter().zip(&basis) {
            out[0] += c * b[0];
            out[1] += c * (2.0 * b[1]);
            out[2] += c * (4.0 * b[2]);
        }
        out
    }

    /// Point of the curve at `t` (mm).
    pub fn point_at(&self, t: f64) -> Vector3<f64> {
        self.derivatives(t)[0]
    }

    /// Frenet-Serret curvature κ(t) = |ṗ × p̈| / |ṗ|³ (Equation 8), 1/mm; `None` where the
    /// speed is (near) zero relative to the chord length.
    pub fn curvature_at(&self, t: f64) -> Option<f64> {
        let [_, d1, d2] = self.derivatives(t);
        let speed = d1.norm();
        if speed.is_nan() || speed <= 1e-9 * self.chord_length_mm {
            return None;
        }
        Some(d1.cross(&d2).norm() / speed.powi(3))
    }

    /// Mean and max of κ over `samples` equidistant `t` in `[0, 1]`, in 1/m.
    pub fn curvature_summary(&self, samples: usize) -> Result<Curvature, CurvatureError> {
        if samples < 2 {
            return Err(CurvatureError::BadSamples { samples });
        }
        let mut sum = 0.0;
        let mut max = 0.0_f64;
        for i in 0..samples {
            let t = i as f64 / (samples - 1) as f64;
            let k = self
                .curvature_at(t)
                .ok_or(CurvatureError::ZeroSpeed { t })?;
            sum += k;
            max = max.max(k);
        }
        Ok(Curvature {
            mean_per_m: 1000.0 * sum / samples as f64,
            max_per_m: 1000.0 * max,
            rms_residual_mm: self.rms_residual_mm,
        })
    }
}

/// Fits a fascicle polyline (mm) with a degree-`degree` polynomial and returns the mean and max
/// curvature over `samples` equidistant points (1/m) and the fit residual (§6.2.1).
pub fn mean_curvature_per_m(
    points: &[Vector3<f64>],
    degree: usize,
    samples: usize,
) -> Result<Curvature, CurvatureError> {
    if samples < 2 {
        return Err(CurvatureError::BadSamples { samples });
    }
    fit_polynomial_curve(points, degree)?.curvature_summary(samples)
}
