//! A smooth, shape-preserving profile `f(s)` through control points `(s_i, f_i)`: the width or
//! thickness of a reconstructed muscle as a function of the normalised position `s` along it
//! (§3.3.2: "interpolated splines" sketched on the photograph; §4.3.2: lofted cross-sections).
//!
//! Between control points the profile is the monotone piecewise-cubic Hermite interpolant of
//! Fritsch and Carlson (1980): on each interval `[s_i, s_{i+1}]` with `h = s_{i+1} − s_i` and
//! `t = (s − s_i)/h`,
//!
//! ```text
//! f(s) = h00(t) f_i + h10(t) h m_i + h01(t) f_{i+1} + h11(t) h m_{i+1},
//! h00 = 2t³ − 3t² + 1,  h10 = t³ − 2t² + t,  h01 = −2t³ + 3t²,  h11 = t³ − t²,
//! ```
//!
//! with slopes `m_i` chosen so that the curve never overshoots the data (no negative widths, no
//! spurious bulges): `m_i = 0` where the secant slopes change sign, otherwise the weighted harmonic
//! mean of the neighbouring secants. The curve is C¹. Integrals are exact (two-point Gauss-Legendre
//! per interval integrates cubics exactly).

/// Why a profile could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error("a profile needs at least two control points, got {0}")]
    TooFewPoints(usize),
    #[error("control point positions must be finite and strictly increasing (point {0})")]
    NotIncreasing(usize),
    #[error("control point value {0} is not finite")]
    NotFinite(usize),
}

/// A monotone cubic Hermite profile (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    s: Vec<f64>,
    f: Vec<f64>,
    m: Vec<f64>,
}

impl Profile {
    /// Builds the profile through `points` (`(s, f)` pairs with strictly increasing `s`).
    pub fn new(points: &[(f64, f64)]) -> Result<Profile, ProfileError> {
        if points.len() < 2 {
            return Err(ProfileError::TooFewPoints(points.len()));
        }
        for (i, &(s, f)) in points.iter().enumerate() {
            if !f.is_finite() {
                return Err(ProfileError::NotFinite(i));
            }
            if !s.is_finite() || (i > 0 && s <= points[i - 1].0) {
                return Err(ProfileError::NotIncreasing(i));
            }
        }
        let s: Vec<f64> = points.iter().map(|p| p.0).collect();
        let f: Vec<f64> = points.iter().map(|p| p.1).collect();
        let n = s.len();
        let h: Vec<f64> = (0..n - 1).map(|i| s[i + 1] - s[i]).collect();
        let d: Vec<f64> = (0..n - 1).map(|i| (f[i + 1] - f[i]) / h[i]).collect();
        let mut m = vec![0.0; n];
        m[0] = end_slope(h[0], h.get(1).copied(), d[0], d.get(1).copied());
        m[n - 1] = end_slope(
            h[n - 2],
            n.checked_sub(3).map(|i| h[i]),
            d[n - 2],
            n.checked_sub(3).map(|i| d[i]),
        );
        for i in 1..n - 1 {
            m[i] = if d[i - 1] * d[i] <= 0.0 {
                0.0
            } else {
                // Fritsch-Butland weighted harmonic mean.
                let w1 = 2.0 * h[i] + h[i - 1];
                let w2 = h[i] + 2.0 * h[i - 1];
                (w1 + w2) / (w1 / d[i - 1] + w2 / d[i])
            };
        }
        Ok(Profile { s, f, m })
    }

    /// The first and last control positions.
    pub fn domain(&self) -> (f64, f64) {
        (self.s[0], self.s[self.s.len() - 1])
    }

    /// `f(s)`; outside the domain the end values are held constant.
    pub fn eval(&self, s: f64) -> f64 {
        let n = self.s.len();
        if s <= self.s[0] {
            return self.f[0];
        }
        if s >= self.s[n - 1] {
            return self.f[n - 1];
        }
        let i = self
            .s
            .partition_point(|&x| x <= s)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.s[i + 1] - self.s[i];
        let t = (s - self.s[i]) / h;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.f[i]
            + (t3 - 2.0 * t2 + t) * h * self.m[i]
            + (-2.0 * t3 + 3.0 * t2) * self.f[i + 1]
            + (t3 - t2) * h * self.m[i + 1]
    }

    /// The largest value of the profile, found on a fine sampling refined by golden-section search.
    pub fn max(&self) -> (f64, f64) {
        let (a, b) = self.domain();
        let n = 2000;
        let mut best = (a, self.eval(a));
        for k in 0..=n {
            let s = a + (b - a) * k as f64 / n as f64;
            let v = self.eval(s);
            if v > best.1 {
                best = (s, v);
            }
        }
        let step = (b - a) / n as f64;
        let (mut lo, mut hi) = ((best.0 - step).max(a), (best.0 + step).min(b));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let x1 = hi - g * (hi - lo);
            let x2 = lo + g * (hi - lo);
            if self.eval(x1) >= self.eval(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let s = 0.5 * (lo + hi);
        (s, self.eval(s))
    }

    /// `∫ₐᵇ f(s) ds`, exact for the piecewise cubic (values outside the domain held constant).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        if b < a {
            return -self.integral(b, a);
        }
        let (lo, hi) = self.domain();
        let mut total = 0.0;
        if a < lo {
            total += (lo.min(b) - a) * self.f[0];
        }
        if b > hi {
            total += (b - hi.max(a)) * self.f[self.f.len() - 1];
        }
        let (a, b) = (a.max(lo), b.min(hi));
        if a >= b {
            return total;
        }
        let mut cuts: Vec<f64> = vec![a];
        cuts.extend(self.s.iter().copied().filter(|&x| x > a && x < b));
        cuts.push(b);
        let g = 0.5 / 3f64.sqrt();
        for w in cuts.windows(2) {
            let (x0, x1) = (w[0], w[1]);
            let mid = 0.5 * (x0 + x1);
            let half = x1 - x0;
            total += 0.5 * half * (self.eval(mid - g * half) + self.eval(mid + g * half));
        }
        total
    }
}

/// One-sided three-point end slope, limited so that the end stays monotone (Fritsch-Carlson).
fn end_slope(h0: f64, h1: Option<f64>, d0: f64, d1: Option<f64>) -> f64 {
    let (Some(h1), Some(d1)) = (h1, d1) else {
        return d0;
    };
    let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if m * d0 <= 0.0 {
        0.0
    } else if d0 * d1 <= 0.0 && m.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_straight_line_exactly() {
        let p = Profile::new(&[(0.0, 1.0), (1.0, 3.0), (3.0, 7.0)]).unwrap();
        for k in 0..=30 {
            let s = 0.1 * k as f64;
            assert!((p.eval(s) - (1.0 + 2.0 * s)).abs() < 1e-12);
        }
        assert!((p.integral(0.0, 3.0) - (3.0 + 9.0)).abs() < 1e-12);
    }

    #[test]
    fn never_overshoots_its_data() {
        let p = Profile::new(&[(0.0, 0.0), (0.2, 10.0), (0.5, 10.0), (1.0, 0.0)]).unwrap();
        for k in 0..=1000 {
            let v = p.eval(k as f64 / 1000.0);
            assert!((-1e-12..=10.0 + 1e-12).contains(&v), "{v}");
        }
    }

    #[test]
    fn rejects_bad_control_points() {
        assert_eq!(
            Profile::new(&[(0.0, 1.0)]),
            Err(ProfileError::TooFewPoints(1))
        );
        assert_eq!(
            Profile::new(&[(0.0, 1.0), (0.0, 2.0)]),
            Err(ProfileError::NotIncreasing(1))
        );
        assert_eq!(
            Profile::new(&[(0.0, 1.0), (1.0, f64::NAN)]),
            Err(ProfileError::NotFinite(1))
        );
    }

    #[test]
    fn finds_the_maximum() {
        let p = Profile::new(&[(0.0, 0.0), (0.4, 8.0), (1.0, 2.0)]).unwrap();
        let (s, v) = p.max();
        assert!((s - 0.4).abs() < 1e-6 && (v - 8.0).abs() < 1e-9);
    }
}
