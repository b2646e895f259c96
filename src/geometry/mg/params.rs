//! The parameters of the reconstructed MG solid (§4.3.2, Table 4.2 A) as they are read from a
//! chapter's `inputs.toml`, and their physical checks.
//!
//! Every length is in mm. Profiles are lists of `[s, value]` points, `s` the normalised position
//! along the part from its distal (`s = 0`) to its proximal (`s = 1`) end; the values are relative
//! (a shape), scaled by the part's stated size:
//!
//! ```text
//! muscle width      W(s) = max_width_mm       · p_W(s) / max p_W
//! muscle thickness  T(s) = mid_thickness_mm   · p_T(s) / p_T(½)
//! aponeurosis width A(s) = max_width_mm (apo) · p_A(s) / max p_A
//! ```
//!
//! so that the stated maximum width and mid-length thickness are the solid's, whatever the shape.

use serde::{Deserialize, Serialize};

use crate::geometry::Profile;
use crate::inputs::{in_range, positive, Check, Validate};

/// An aponeurosis may cover at most this fraction of the muscle width at any position, so that
/// the bare strip of muscle beside it (a row of mesh cells) keeps a finite width.
pub const MAX_COVER_FRACTION: f64 = 0.99;

/// The reconstructed MG muscle with its two aponeuroses (see the module documentation). The
/// reconstruction of Table 4.2 A (every dimension within 0.6 %, tests/verify_mg_geometry.rs):
///
/// ```toml
/// length_mm = 314.24
/// max_width_mm = 85.63
/// mid_thickness_mm = 27.1
/// width_profile = [[0.0, 0.22], [0.1, 0.4], [0.25, 0.7], [0.4, 0.95], [0.55, 1.0], [0.7, 0.95], [0.85, 0.7], [1.0, 0.48]]
/// thickness_profile = [[0.0, 0.05], [0.1, 0.11], [0.25, 0.3], [0.4, 0.948], [0.5, 0.985], [0.6, 1.0], [0.75, 0.44], [0.9, 0.18], [1.0, 0.1]]
/// posterior_fraction = 0.3
/// posterior_exponent = 2.5
/// anterior_exponent = 2.0
/// edge_thickness_fraction = 0.15
/// pitch_deg = 6.05
///
/// [superficial_aponeurosis]
/// length_mm = 213.77
/// max_width_mm = 49.51
/// thickness_mm = 1.5
/// width_profile = [[0.0, 0.08], [0.3, 0.32], [0.7, 1.0], [0.9, 0.72], [1.0, 0.45]]
///
/// [deep_aponeurosis]
/// length_mm = 228.90
/// max_width_mm = 84.65
/// thickness_mm = 1.5
/// width_profile = [[0.0, 0.18], [0.25, 0.45], [0.5, 0.78], [0.755, 1.0], [0.9, 0.65], [1.0, 0.22]]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MgParams {
    /// Proximodistal length of the muscle belly (Table 4.2 A: 314.24 mm).
    pub length_mm: f64,
    /// Largest mediolateral width (Table 4.2 A: 85.63 mm).
    pub max_width_mm: f64,
    /// Anteroposterior thickness at mid-length and mid-width (Table 4.2 A: 27.1 mm; §4.3.2 reads
    /// "~13 mm", see DISSERTATION-INCONSISTENCIES item 9).
    pub mid_thickness_mm: f64,
    /// Shape of the width along the muscle, `[s, relative width]`, `s` from distal (0) to proximal (1).
    pub width_profile: Vec<[f64; 2]>,
    /// Shape of the thickness along the muscle, `[s, relative thickness]`.
    pub thickness_profile: Vec<[f64; 2]>,
    /// Share of the mid-width thickness that lies on the posterior side of `y = 0` (`β`).
    pub posterior_fraction: f64,
    /// Exponent `n_p` of the posterior (superficial) face `1 − |ξ|^n_p`: large is flat.
    pub posterior_exponent: f64,
    /// Exponent `n_a` of the anterior (deep) face: 2 is a parabolic, convex face.
    pub anterior_exponent: f64,
    /// Thickness at the medial and lateral edges as a fraction `e` of the mid-width thickness.
    pub edge_thickness_fraction: f64,
    /// Rotation of the muscle about the mediolateral (x) axis through its centroid, degrees
    /// (0 if absent): positive turns its proximal end anterior (−y), so that its faces descend
    /// proximally in the probe's frame. §4.5 finds the aponeuroses 6.7° (deep) and 5.7°
    /// (superficial) from the probe's axis at the centroid.
    #[serde(default)]
    pub pitch_deg: f64,
    /// The origin (proximal) aponeurosis on the posterior face, from the proximal end distally.
    pub superficial_aponeurosis: AponeurosisParams,
    /// The insertion (distal) aponeurosis on the anterior face, from the distal end (the MTJ)
    /// proximally.
    pub deep_aponeurosis: AponeurosisParams,
}

/// One aponeurosis: a sheet of uniform thickness on the muscle surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AponeurosisParams {
    /// Proximodistal length of its footprint on the muscle.
    pub length_mm: f64,
    /// Largest mediolateral width of its footprint.
    pub max_width_mm: f64,
    /// Thickness along the outward surface normal (uniform, §4.3.2: 1.5 mm after Shan et al. 2019).
    pub thickness_mm: f64,
    /// Shape of its width, `[s, relative width]`, `s` from its distal (0) to its proximal (1) end.
    pub width_profile: Vec<[f64; 2]>,
}

impl MgParams {
    /// The same solid with the thickness profile scaled to `mid_thickness_mm` at mid-length (the
    /// "~13 mm" reading of §4.3.2 against the 27.1 mm of Table 4.2 A).
    pub fn with_mid_thickness(&self, mid_thickness_mm: f64) -> MgParams {
        MgParams {
            mid_thickness_mm,
            ..self.clone()
        }
    }
}

/// Builds the profile of `points` after checking them: at least two, `s` strictly increasing from
/// exactly 0 to exactly 1, every value finite and > 0.
pub(crate) fn shape_profile(
    prefix: &str,
    key: &str,
    points: &[[f64; 2]],
) -> Result<Profile, Check> {
    let expected = "at least two [s, value] points, s strictly increasing from 0 to 1, values > 0";
    let fail = |why: String| Check::fail(prefix, key, format!("{expected} ({why})"));
    if points.len() < 2 {
        return Err(fail(format!("got {} points", points.len())));
    }
    if points[0][0] != 0.0 || points[points.len() - 1][0] != 1.0 {
        return Err(fail(format!(
            "s runs from {} to {}",
            points[0][0],
            points[points.len() - 1][0]
        )));
    }
    for (i, p) in points.iter().enumerate() {
        if !(p[1].is_finite() && p[1] > 0.0) {
            return Err(fail(format!("point {i} has value {}", p[1])));
        }
    }
    let pairs: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
    Profile::new(&pairs).map_err(|e| fail(e.to_string()))
}

fn key(prefix: &str, part: &str) -> String {
    if prefix.is_empty() {
        part.to_string()
    } else {
        format!("{prefix}.{part}")
    }
}

impl Validate for MgParams {
    fn validate(&self, prefix: &str) -> Result<(), Check> {
        positive(prefix, "length_mm", self.length_mm)?;
        positive(prefix, "max_width_mm", self.max_width_mm)?;
        positive(prefix, "mid_thickness_mm", self.mid_thickness_mm)?;
        let width = shape_profile(prefix, "width_profile", &self.width_profile)?;
        shape_profile(prefix, "thickness_profile", &self.thickness_profile)?;
        in_range(
            prefix,
            "posterior_fraction",
            self.posterior_fraction,
            0.0,
            1.0,
        )?;
        in_range(
            prefix,
            "posterior_exponent",
            self.posterior_exponent,
            2.0,
            16.0,
        )?;
        in_range(
            prefix,
            "anterior_exponent",
            self.anterior_exponent,
            2.0,
            16.0,
        )?;
        positive(
            prefix,
            "edge_thickness_fraction",
            self.edge_thickness_fraction,
        )?;
        in_range(
            prefix,
            "edge_thickness_fraction",
            self.edge_thickness_fraction,
            0.0,
            1.0,
        )?;
        let width_peak = width.max().1;
        let muscle_width = |s: f64| self.max_width_mm * width.eval(s) / width_peak;
        for (name, apo, proximal) in [
            (
                "superficial_aponeurosis",
                &self.superficial_aponeurosis,
                true,
            ),
            ("deep_aponeurosis", &self.deep_aponeurosis, false),
        ] {
            let p = key(prefix, name);
            apo.validate(&p)?;
            if apo.length_mm > self.length_mm {
                return Err(Check::fail(
                    &p,
                    "length_mm",
                    format!(
                        "at most the muscle length {} mm, got {}",
                        self.length_mm, apo.length_mm
                    ),
                ));
            }
            if apo.thickness_mm >= 0.5 * self.mid_thickness_mm {
                return Err(Check::fail(
                    &p,
                    "thickness_mm",
                    format!(
                        "less than half the muscle's mid thickness ({} mm), got {}",
                        0.5 * self.mid_thickness_mm,
                        apo.thickness_mm
                    ),
                ));
            }
            // The footprint must leave a bare strip of muscle at each side.
            let profile = shape_profile(&p, "width_profile", &apo.width_profile)?;
            let peak = profile.max().1;
            let span = apo.length_mm / self.length_mm;
            for k in 0..=1000 {
                let s_apo = k as f64 / 1000.0;
                let s = if proximal {
                    1.0 - span + span * s_apo
                } else {
                    span * s_apo
                };
                let a = apo.max_width_mm * profile.eval(s_apo) / peak;
                let m = muscle_width(s);
                if a > MAX_COVER_FRACTION * m {
                    return Err(Check::fail(
                        &p,
                        "max_width_mm",
                        format!(
                            "an aponeurosis at most {MAX_COVER_FRACTION} of the muscle width at \
                             every position along it; at {:.1} mm from the muscle's distal end it \
                             is {a:.2} mm wide, the muscle {m:.2} mm",
                            s * self.length_mm
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Validate for AponeurosisParams {
    fn validate(&self, prefix: &str) -> Result<(), Check> {
        positive(prefix, "length_mm", self.length_mm)?;
        positive(prefix, "max_width_mm", self.max_width_mm)?;
        positive(prefix, "thickness_mm", self.thickness_mm)?;
        shape_profile(prefix, "width_profile", &self.width_profile)?;
        Ok(())
    }
}
