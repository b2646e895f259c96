//! The geometry of chapter 4 measured from the reconstructed solid (Table 4.2 A, §4.5 para 10):
//! part dimensions (`MgSolid::dimensions`) and the aponeurosis inclination under the probe.
//!
//! Inclination: the least-squares slope `m = Σ(z−z̄)(y−ȳ) / Σ(z−z̄)²` of the face points
//! `map(u, v, w)` (v = 0 deep face, v = 1 superficial face) that fall under the probe's footprint
//! at the centroid (|x| ≤ width/2, |z| ≤ length/2); the angle from the proximodistal axis is
//! `|atan m|` (the text's "deviation from vertical" of the aponeurosis in the image).

use crate::geometry::mg::{Dimensions, MgSolid};
use nalgebra::Vector3;

/// The measured geometry of one solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    pub dimensions: Dimensions,
    pub deep_angle_deg: f64,
    pub superficial_angle_deg: f64,
}

/// Inclination of face `v` (0 deep, 1 superficial) under a footprint of `length × width` mm at the
/// centroid, degrees (see the module documentation).
pub fn face_angle_deg(solid: &MgSolid, v: f64, length_mm: f64, width_mm: f64) -> f64 {
    let mut points = Vec::new();
    for i in 0..=40 {
        for k in 0..=400 {
            let p = solid.map(Vector3::new(
                -0.4 + 0.8 * i as f64 / 40.0,
                v,
                0.3 + 0.4 * k as f64 / 400.0,
            ));
            if p.x.abs() <= 0.5 * width_mm && p.z.abs() <= 0.5 * length_mm {
                points.push((p.z, p.y));
            }
        }
    }
    let n = points.len() as f64;
    let (mz, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let sxy: f64 = points.iter().map(|p| (p.0 - mz) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mz) * (p.0 - mz)).sum();
    (sxy / sxx).atan().to_degrees().abs()
}

/// Dimensions and aponeurosis inclinations of `solid`.
pub fn measure(solid: &MgSolid, probe_length_mm: f64, probe_width_mm: f64) -> Measured {
    Measured {
        dimensions: solid.dimensions(),
        deep_angle_deg: face_angle_deg(solid, 0.0, probe_length_mm, probe_width_mm),
        superficial_angle_deg: face_angle_deg(solid, 1.0, probe_length_mm, probe_width_mm),
    }
}
