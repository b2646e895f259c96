//! Step 4 of §4.3.5, "Fascicle linearization", and the 2D measurements.
//!
//! The linearized fascicle is the straight line through the endpoints `P0`, `P1` of the fascicle's
//! in-FOV part in the image plane, `p(t) = P0 + t (P1 − P0)`. It meets an aponeurosis line
//! `d = m a + q` where `d0 + t Δd = m (a0 + t Δa) + q`, i.e.
//!
//! ```text
//! t* = (m a0 + q − d0) / (Δd − m Δa)      (no intersection when Δd = m Δa: parallel).
//! ```
//!
//! The fascicle is extended (`t*` outside `[0, 1]`) or truncated (`t*` inside) to both lines, and
//!
//! ```text
//! FL = |t*_deep − t*_superficial| · |P1 − P0|,
//! PA_deep = angle between the fascicle and the deep line = atan2(|u × l|, |u · l|) ∈ [0, π/2],
//! ```
//!
//! with `u = P1 − P0` and `l = (1, m_deep)`; likewise the superficial angle. An angle between two
//! lines has no orientation, so it is the acute one (§4.3.5 reports the deep angle, "in accordance
//! with typical US architecture measurements").

use super::aponeurosis::{AponeurosisLine, AponeurosisPair, Side};
use super::curved::Curved2d;
use nalgebra::Vector2;

/// What was done at one end of the linearized fascicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EndFit {
    /// The in-FOV part stopped short of the line: extrapolated to it.
    Extended,
    /// The in-FOV part crossed the line: cut at the intersection.
    Truncated,
    /// The in-FOV part ended on the line (within 1e-12 of the parameter).
    Exact,
}

/// A linearized fascicle and its 2D architecture.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Linearized {
    /// Intersection with the deep line (image point `(a, d)`, mm).
    pub deep_point: Vector2<f64>,
    /// Intersection with the superficial line.
    pub superficial_point: Vector2<f64>,
    /// Length between the two lines, mm.
    pub length_mm: f64,
    /// Angle to the deep line, radians (the reported pennation angle).
    pub pennation_deep_rad: f64,
    /// Angle to the superficial line, radians.
    pub pennation_superficial_rad: f64,
    pub deep_end: EndFit,
    pub superficial_end: EndFit,
}

/// Why a fascicle present in the FOV could not be linearized (a measurement outcome, not an error).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NotLinearized {
    /// No part of the fascicle is in the FOV.
    NotInFov,
    /// The endpoints of the in-FOV part coincide in the image plane.
    DegenerateEndpoints,
    /// The linearized fascicle is parallel to this aponeurosis line.
    ParallelTo(Side),
}

fn intersect(p0: Vector2<f64>, u: Vector2<f64>, line: &AponeurosisLine) -> Option<f64> {
    let denominator = u.y - line.slope * u.x;
    let t = (line.slope * p0.x + line.intercept - p0.y) / denominator;
    (denominator != 0.0 && t.is_finite()).then_some(t)
}

fn end_fit(t: f64) -> EndFit {
    const EPS: f64 = 1e-12;
    if t.abs() <= EPS || (t - 1.0).abs() <= EPS {
        EndFit::Exact
    } else if (0.0..=1.0).contains(&t) {
        EndFit::Truncated
    } else {
        EndFit::Extended
    }
}

/// The acute angle between the direction `u` and the line `d = m a + q`.
pub fn angle_to_line(u: Vector2<f64>, line: &AponeurosisLine) -> f64 {
    let l = Vector2::new(1.0, line.slope);
    (u.x * l.y - u.y * l.x).abs().atan2(u.dot(&l).abs())
}

/// Linearizes the straight line through `p0` and `p1` between the aponeurosis lines.
pub fn linearize_segment(
    p0: Vector2<f64>,
    p1: Vector2<f64>,
    lines: &AponeurosisPair,
) -> Result<Linearized, NotLinearized> {
    let u = p1 - p0;
    let norm = u.norm();
    if norm == 0.0 || !norm.is_finite() {
        return Err(NotLinearized::DegenerateEndpoints);
    }
    let t_deep = intersect(p0, u, &lines.deep).ok_or(NotLinearized::ParallelTo(Side::Deep))?;
    let t_sup =
        intersect(p0, u, &lines.superficial).ok_or(NotLinearized::ParallelTo(Side::Superficial))?;
    Ok(Linearized {
        deep_point: p0 + u * t_deep,
        superficial_point: p0 + u * t_sup,
        length_mm: (t_deep - t_sup).abs() * norm,
        pennation_deep_rad: angle_to_line(u, &lines.deep),
        pennation_superficial_rad: angle_to_line(u, &lines.superficial),
        deep_end: end_fit(t_deep),
        superficial_end: end_fit(t_sup),
    })
}

/// Linearizes a curved 2D fascicle through the endpoints of its in-FOV part.
pub fn linearize(curved: &Curved2d, lines: &AponeurosisPair) -> Result<Linearized, NotLinearized> {
    let (p0, p1) = curved.endpoints().ok_or(NotLinearized::NotInFov)?;
    linearize_segment(p0, p1, lines)
}
