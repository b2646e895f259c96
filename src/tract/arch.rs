//! Muscle architecture from geometry and fascicles: volume from mass (Equation 3), physiological
//! cross-sectional area (Equation 2, Wickiewicz et al. 1983), polyline length, the angle of a
//! fascicle to a plane, and the mode of a length distribution (§3.3.1, §3.3.3, §3.4).
//!
//! ```text
//! volume (cm³) = mass (g) / density (g/cm³)                       (Equation 3)
//! PCSA (cm²)   = volume (cm³) · cos θ / fibre length (cm)          (Equation 2)
//! ```

use nalgebra::Vector3;

/// Equation 3: muscle volume (cm³) from mass (g) and density (g/cm³).
pub fn volume_from_mass_cm3(mass_g: f64, density_g_cm3: f64) -> f64 {
    mass_g / density_g_cm3
}

/// Equation 2: PCSA (cm²) from volume (cm³), pennation (radians) and fibre length (mm).
pub fn pcsa_cm2(volume_cm3: f64, pennation_rad: f64, fiber_length_mm: f64) -> f64 {
    volume_cm3 * pennation_rad.cos() / (fiber_length_mm / 10.0)
}

/// Arc length of a polyline.
pub fn polyline_length(points: &[Vector3<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The angle (radians, in [0, π/2]) between the direction `d` and the plane with normal `n`.
pub fn angle_to_plane(d: Vector3<f64>, n: Vector3<f64>) -> f64 {
    let (dn, nn) = (d.norm(), n.norm());
    if dn == 0.0 || nn == 0.0 {
        return f64::NAN;
    }
    (d.dot(&n).abs() / (dn * nn)).clamp(0.0, 1.0).asin()
}

/// Counts of `values` in bins of `width` starting at `start`: `(bin lower edges, counts)`.
pub fn histogram(values: &[f64], start: f64, width: f64, bins: usize) -> (Vec<f64>, Vec<usize>) {
    let edges: Vec<f64> = (0..bins).map(|i| start + width * i as f64).collect();
    let mut counts = vec![0usize; bins];
    for &v in values {
        let i = ((v - start) / width).floor();
        if i >= 0.0 && (i as usize) < bins {
            counts[i as usize] += 1;
        }
    }
    (edges, counts)
}

/// The mode of a distribution as the centre of its fullest histogram bin (the first on ties).
pub fn histogram_mode(values: &[f64], start: f64, width: f64, bins: usize) -> f64 {
    let (edges, counts) = histogram(values, start, width, bins);
    let mut best = 0;
    for (i, &c) in counts.iter().enumerate() {
        if c > counts[best] {
            best = i;
        }
    }
    edges[best] + 0.5 * width
}

/// Mean of a slice (NaN when empty).
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// Sample standard deviation (n − 1; NaN when fewer than two values).
pub fn sd(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return f64::NAN;
    }
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (values.len() - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equations_2_and_3_on_the_cadaver_of_table_1() {
        let v = volume_from_mass_cm3(175.73, 1.056);
        assert!((v - 166.41).abs() < 0.005, "{v}");
        let p = pcsa_cm2(v, 18.33f64.to_radians(), 51.86);
        // The text prints 30.52; Eq. 2 on its own inputs gives 30.46 (inconsistency 3).
        assert!((p - 30.46).abs() < 0.005, "{p}");
    }

    #[test]
    fn angle_to_plane_of_a_slanted_line() {
        let a = angle_to_plane(Vector3::new(0.0, 1.0, 3f64.sqrt()), Vector3::y());
        assert!((a - 30f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn histogram_mode_is_the_fullest_bin() {
        let m = histogram_mode(&[1.0, 6.0, 7.0, 8.0, 12.0], 0.0, 5.0, 4);
        assert_eq!(m, 7.5);
    }
}
