//! A simple 3D pennation helper (§4.3.4 and DESIGN.md "Pennation in 3D"): the angle between a
//! fascicle's end tangent and an aponeurosis, given as a plane (its normal) or as a line in the
//! plane (a direction).
//!
//! With the end tangent `t` (the direction of the polyline's first or last segment):
//!
//! ```text
//! angle to a plane with normal n:   θ = asin(|t · n| / (|t| |n|))       ∈ [0, π/2],
//! angle to a line with direction l: θ = atan2(|t × l|, |t · l|)          ∈ [0, π/2].
//! ```
//!
//! (Computed as `atan2` of the sine and cosine parts in both cases, which is accurate near 0 and
//! π/2.)

use super::UltrasoundError;
use nalgebra::Vector3;

/// Which end of a fascicle polyline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FascicleEnd {
    /// The first point (the tangent points from the second point to the first, outwards).
    First,
    /// The last point (the tangent points from the second-to-last point to the last).
    Last,
}

/// The unit tangent at an end of a polyline: the direction of its end segment, pointing out of
/// the fascicle.
pub fn end_tangent(
    fascicle: &[Vector3<f64>],
    end: FascicleEnd,
) -> Result<Vector3<f64>, UltrasoundError> {
    let n = fascicle.len();
    let bad = |reason: &str| UltrasoundError::BadTangent {
        reason: reason.to_string(),
    };
    if n < 2 {
        return Err(bad("an end tangent needs at least 2 points"));
    }
    let v = match end {
        FascicleEnd::First => fascicle[0] - fascicle[1],
        FascicleEnd::Last => fascicle[n - 1] - fascicle[n - 2],
    };
    let norm = v.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(bad("the end segment has zero or non-finite length"));
    }
    Ok(v / norm)
}

fn unit(v: &Vector3<f64>, what: &'static str) -> Result<Vector3<f64>, UltrasoundError> {
    let norm = v.norm();
    if norm.is_finite() && norm > 0.0 {
        Ok(v / norm)
    } else {
        Err(UltrasoundError::InvalidOption {
            field: what,
            expected: format!("a finite non-zero vector, got {v:?}"),
        })
    }
}

/// Angle between the direction `tangent` and the plane with normal `normal`, radians.
pub fn angle_to_plane(
    tangent: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> Result<f64, UltrasoundError> {
    let t = unit(tangent, "tangent")?;
    let n = unit(normal, "normal")?;
    let sin = t.dot(&n).abs();
    let cos = (t - n * t.dot(&n)).norm();
    Ok(sin.atan2(cos))
}

/// Acute angle between the direction `tangent` and a line with direction `line`, radians.
pub fn angle_to_line_3d(
    tangent: &Vector3<f64>,
    line: &Vector3<f64>,
) -> Result<f64, UltrasoundError> {
    let t = unit(tangent, "tangent")?;
    let l = unit(line, "line")?;
    Ok(t.cross(&l).norm().atan2(t.dot(&l).abs()))
}

/// Definition iii of §4.3.4 from the angles at a fascicle's two ends: their mean, or the one
/// angle formed, or `None`.
pub fn mean_of_ends(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(0.5 * (a + b)),
        (a, b) => a.or(b),
    }
}
