//! Resampling a polyline to points equally spaced in arc length (for the FE deformation of
//! fascicles and for curvature, §4.3.4: "100 equidistant points along … a fascicle").
//!
//! With cumulative lengths `s₀ = 0 < … < s_m = L`, point `k` of `n` is at `σ = k L/(n − 1)`,
//! linearly interpolated on the segment with `s_i ≤ σ ≤ s_{i+1}`; the end points are kept exactly.

use nalgebra::Vector3;

/// Resample a polyline to n points equally spaced in arc length (used by FE deformation,
/// curvature). `n = 0` or no points give no points; `n = 1` gives the first point; a polyline of
/// zero length gives `n` copies of its first point.
pub fn resample(points: &[Vector3<f64>], n: usize) -> Vec<Vector3<f64>> {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return Vec::new();
    };
    if n <= 1 {
        return vec![*first; n];
    }
    let mut cumulative = Vec::with_capacity(points.len());
    let mut s = 0.0;
    cumulative.push(0.0);
    for w in points.windows(2) {
        s += (w[1] - w[0]).norm();
        cumulative.push(s);
    }
    let total = s;
    if total == 0.0 {
        return vec![*first; n];
    }
    let mut out = Vec::with_capacity(n);
    let mut segment = 0;
    for k in 0..n {
        if k == n - 1 {
            out.push(*last);
            break;
        }
        let sigma = total * k as f64 / (n - 1) as f64;
        while segment + 2 < cumulative.len() && cumulative[segment + 1] < sigma {
            segment += 1;
        }
        let (s0, s1) = (cumulative[segment], cumulative[segment + 1]);
        let t = if s1 > s0 {
            ((sigma - s0) / (s1 - s0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(points[segment] + t * (points[segment + 1] - points[segment]));
    }
    out
}
