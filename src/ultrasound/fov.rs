//! Step 1 of §4.3.5, "Sample model volume by US field-of-view": the parts of each fascicle inside
//! the probe's field of view, and the percentage of the fascicle (by arc length) they make up.
//!
//! A fascicle is a polyline `p_0 … p_m`. Each segment `p(t) = p_i + t (p_{i+1} − p_i)`,
//! `t ∈ [0, 1]`, is clipped to the FOV slabs `|a(t)| ≤ L/2`, `|c(t)| ≤ W/2` (the probe coordinates
//! are affine in `t`, so this is the Liang-Barsky clip): each bound `k` gives a linear inequality
//! `p_k t ≤ q_k`, and the segment's inside part is `[t_in, t_out]` with
//!
//! ```text
//! t_in = max(0, max_{p_k < 0} q_k / p_k),   t_out = min(1, min_{p_k > 0} q_k / p_k).
//! ```
//!
//! The crossing points `p(t_in)`, `p(t_out)` are therefore exact points of the polyline on the FOV
//! boundary (no snapping to the nearest sample). Consecutive inside parts that join form one
//! *piece*; a curved fascicle that leaves and re-enters the FOV has several pieces, in polyline
//! order. Zero-length contacts (a polyline touching the boundary at a point) are not pieces.
//!
//! ```text
//! fraction in FOV = Σ_pieces arc length / arc length of the whole fascicle.
//! ```

use super::probe::ProbeFrame;
use super::UltrasoundError;
use nalgebra::Vector3;

/// The in-FOV part of one fascicle (world coordinates).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FovClip {
    /// Contiguous inside pieces, each at least two points, in polyline order.
    pub pieces: Vec<Vec<Vector3<f64>>>,
    /// Arc length inside the FOV, mm.
    pub length_in_fov_mm: f64,
    /// Arc length of the whole fascicle (its 3D length), mm.
    pub length_mm: f64,
    /// `length_in_fov_mm / length_mm`, in [0, 1].
    pub fraction_in_fov: f64,
}

/// Arc length of a polyline (the one definition, `crate::arch`).
pub use crate::tract::arch::polyline_length;

/// Checks a fascicle polyline: at least two points, finite, positive length.
pub(crate) fn check_fascicle(id: usize, points: &[Vector3<f64>]) -> Result<f64, UltrasoundError> {
    let bad = |reason: String| UltrasoundError::BadFascicle { id, reason };
    if points.len() < 2 {
        return Err(bad(format!(
            "expected at least 2 points, got {}",
            points.len()
        )));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(bad(format!("point {i} is not finite")));
    }
    let length = polyline_length(points);
    if length <= 0.0 {
        return Err(bad("expected a positive arc length, got 0".to_string()));
    }
    Ok(length)
}

/// The inside parameter interval `[t_in, t_out]` of the segment `q0 → q1` (probe coordinates
/// `(a, c)` at the ends), or `None` when the segment misses the FOV.
fn clip_segment(frame: &ProbeFrame, a: [f64; 2], c: [f64; 2]) -> Option<(f64, f64)> {
    let (da, dc) = (a[1] - a[0], c[1] - c[0]);
    let (hl, hw) = (frame.half_length_mm, frame.half_width_mm);
    let constraints = [
        (-da, a[0] + hl),
        (da, hl - a[0]),
        (-dc, c[0] + hw),
        (dc, hw - c[0]),
    ];
    let (mut t_in, mut t_out) = (0.0f64, 1.0f64);
    for (p, q) in constraints {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t_in = t_in.max(q / p);
        } else {
            t_out = t_out.min(q / p);
        }
    }
    (t_in <= t_out).then_some((t_in, t_out))
}

/// Clips one fascicle (index `id`, for error messages) to the FOV.
pub fn clip_to_fov(
    frame: &ProbeFrame,
    id: usize,
    fascicle: &[Vector3<f64>],
) -> Result<FovClip, UltrasoundError> {
    let length_mm = check_fascicle(id, fascicle)?;
    let coords: Vec<_> = fascicle.iter().map(|p| frame.to_probe(p)).collect();
    let mut pieces: Vec<Vec<Vector3<f64>>> = Vec::new();
    let mut current: Vec<Vector3<f64>> = Vec::new();
    for i in 0..fascicle.len() - 1 {
        let (p0, p1) = (fascicle[i], fascicle[i + 1]);
        let (q0, q1) = (coords[i], coords[i + 1]);
        match clip_segment(frame, [q0.a, q1.a], [q0.c, q1.c]) {
            Some((t_in, t_out)) if t_out > t_in => {
                let start = if t_in == 0.0 {
                    p0
                } else {
                    p0 + (p1 - p0) * t_in
                };
                let end = if t_out == 1.0 {
                    p1
                } else {
                    p0 + (p1 - p0) * t_out
                };
                if current.is_empty() || t_in > 0.0 {
                    flush(&mut pieces, &mut current);
                    current.push(start);
                }
                current.push(end);
                if t_out < 1.0 {
                    flush(&mut pieces, &mut current);
                }
            }
            _ => flush(&mut pieces, &mut current),
        }
    }
    flush(&mut pieces, &mut current);
    let length_in_fov_mm: f64 = pieces.iter().map(|p| polyline_length(p)).sum();
    Ok(FovClip {
        pieces,
        length_in_fov_mm,
        length_mm,
        fraction_in_fov: (length_in_fov_mm / length_mm).clamp(0.0, 1.0),
    })
}

fn flush(pieces: &mut Vec<Vec<Vector3<f64>>>, current: &mut Vec<Vector3<f64>>) {
    if current.len() >= 2 {
        pieces.push(std::mem::take(current));
    } else {
        current.clear();
    }
}

/// Clips every fascicle to the FOV, in order.
pub fn clip_fascicles(
    frame: &ProbeFrame,
    fascicles: &[Vec<Vector3<f64>>],
) -> Result<Vec<FovClip>, UltrasoundError> {
    fascicles
        .iter()
        .enumerate()
        .map(|(id, f)| clip_to_fov(frame, id, f))
        .collect()
}
