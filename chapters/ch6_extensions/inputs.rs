//! Chapter 6's inputs (`inputs.toml`): the sites and angles of the probe studies of §6.2.2, the
//! coupled probe of Bolsterlee et al. (2016a), the curvature fit of §6.2.1 (Equation 8), the
//! B-mode-like frames, and the literature values the results are compared with. The model itself
//! is the shared MG model's (`chapters/mg_model/inputs.toml`).

use crate::inputs::{in_range, positive, Check, Validate};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    pub alignment: Alignment,
    pub sweep: Sweep,
    pub coupled_probe: CoupledProbe,
    pub curvature: Curvature,
    pub bmode: Bmode,
    pub literature: Literature,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alignment {
    pub sites: Vec<[f64; 2]>,
    pub site_names: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub min_deg: f64,
    pub max_deg: f64,
    pub step_deg: f64,
    pub site_spacing_mm: f64,
    pub tilted_rotation_roll_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoupledProbe {
    pub element_length_mm: f64,
    pub gap_mm: f64,
    pub depth_mm: f64,
    pub width_mm: f64,
    pub face_above_superficial_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curvature {
    pub polynomial_degree: usize,
    pub samples: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BmodeCase {
    pub name: String,
    pub offset_mm: [f64; 2],
    pub yaw_deg: f64,
    pub roll_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bmode {
    pub pixel_mm: f64,
    pub seed: u64,
    pub subcutaneous_mm: f64,
    pub depth_mm: f64,
    pub cases: Vec<BmodeCase>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Literature {
    pub deep_inclination_deg: f64,
    pub superficial_inclination_deg: f64,
    pub fl_error_slope_perpendicular_mm_per_deg: f64,
    pub fl_error_slope_tilted_mm_per_deg: f64,
    pub curvature_rest_per_m: f64,
    pub curvature_mvc_per_m: f64,
}

impl Sweep {
    /// The angles `min, min + step, …, max`, degrees.
    pub fn angles_deg(&self) -> Vec<f64> {
        let n = ((self.max_deg - self.min_deg) / self.step_deg).round() as usize;
        (0..=n)
            .map(|k| self.min_deg + k as f64 * self.step_deg)
            .collect()
    }

    /// The 3 × 3 grid of sites around the mid-belly, `[x, z]` mm, z-major (distal to proximal),
    /// then x (medial to lateral).
    pub fn sites(&self) -> Vec<[f64; 2]> {
        let s = self.site_spacing_mm;
        let mut out = Vec::with_capacity(9);
        for kz in [-1.0, 0.0, 1.0] {
            for kx in [-1.0, 0.0, 1.0] {
                out.push([kx * s, kz * s]);
            }
        }
        out
    }
}

fn safe_name(p: &str, key: &str, name: &str) -> Result<(), Check> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    {
        return Err(Check::fail(
            p,
            key,
            format!("a name of lowercase letters, digits and `_`, got {name:?}"),
        ));
    }
    Ok(())
}

impl Validate for Alignment {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if self.sites.is_empty() || self.sites.len() != self.site_names.len() {
            return Err(Check::fail(
                p,
                "site_names",
                format!(
                    "one name per site ({} sites), got {}",
                    self.sites.len(),
                    self.site_names.len()
                ),
            ));
        }
        for (i, s) in self.sites.iter().enumerate() {
            for (k, v) in s.iter().enumerate() {
                in_range(p, &format!("sites[{i}][{k}]"), *v, -200.0, 200.0)?;
            }
        }
        for (i, n) in self.site_names.iter().enumerate() {
            safe_name(p, &format!("site_names[{i}]"), n)?;
        }
        Ok(())
    }
}

impl Validate for Sweep {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "min_deg", self.min_deg, -90.0, 0.0)?;
        in_range(p, "max_deg", self.max_deg, 0.0, 90.0)?;
        positive(p, "step_deg", self.step_deg)?;
        let n = (self.max_deg - self.min_deg) / self.step_deg;
        if (n - n.round()).abs() > 1e-9 || n.round() < 2.0 || n.round() > 400.0 {
            return Err(Check::fail(
                p,
                "step_deg",
                format!(
                    "a step that divides [min_deg, max_deg] into 2 to 400 steps, got {}",
                    self.step_deg
                ),
            ));
        }
        let zero = -self.min_deg / self.step_deg;
        if (zero - zero.round()).abs() > 1e-9 {
            return Err(Check::fail(
                p,
                "min_deg",
                "a range whose steps pass through 0°",
            ));
        }
        in_range(p, "site_spacing_mm", self.site_spacing_mm, 0.0, 100.0)?;
        in_range(
            p,
            "tilted_rotation_roll_deg",
            self.tilted_rotation_roll_deg,
            -90.0,
            90.0,
        )
    }
}

impl Validate for CoupledProbe {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "element_length_mm", self.element_length_mm)?;
        in_range(p, "gap_mm", self.gap_mm, 0.0, 1000.0)?;
        positive(p, "depth_mm", self.depth_mm)?;
        positive(p, "width_mm", self.width_mm)?;
        in_range(
            p,
            "face_above_superficial_mm",
            self.face_above_superficial_mm,
            0.0,
            100.0,
        )
    }
}

impl Validate for Curvature {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if !(2..=20).contains(&self.polynomial_degree) {
            return Err(Check::fail(
                p,
                "polynomial_degree",
                format!(
                    "a degree in [2, 20] (curvature needs a second derivative), got {}",
                    self.polynomial_degree
                ),
            ));
        }
        if self.samples < 2 {
            return Err(Check::fail(
                p,
                "samples",
                format!("at least 2 points, got {}", self.samples),
            ));
        }
        Ok(())
    }
}

impl Validate for Bmode {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "pixel_mm", self.pixel_mm, 0.01, 5.0)?;
        in_range(p, "subcutaneous_mm", self.subcutaneous_mm, 0.0, 50.0)?;
        positive(p, "depth_mm", self.depth_mm)?;
        for (i, c) in self.cases.iter().enumerate() {
            safe_name(p, &format!("cases[{i}].name"), &c.name)?;
            for (k, v) in c.offset_mm.iter().enumerate() {
                in_range(p, &format!("cases[{i}].offset_mm[{k}]"), *v, -200.0, 200.0)?;
            }
            in_range(p, &format!("cases[{i}].yaw_deg"), c.yaw_deg, -90.0, 90.0)?;
            in_range(p, &format!("cases[{i}].roll_deg"), c.roll_deg, -90.0, 90.0)?;
        }
        Ok(())
    }
}

impl Validate for Literature {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(
            p,
            "deep_inclination_deg",
            self.deep_inclination_deg,
            0.0,
            90.0,
        )?;
        in_range(
            p,
            "superficial_inclination_deg",
            self.superficial_inclination_deg,
            0.0,
            90.0,
        )?;
        positive(
            p,
            "fl_error_slope_perpendicular_mm_per_deg",
            self.fl_error_slope_perpendicular_mm_per_deg,
        )?;
        positive(
            p,
            "fl_error_slope_tilted_mm_per_deg",
            self.fl_error_slope_tilted_mm_per_deg,
        )?;
        positive(p, "curvature_rest_per_m", self.curvature_rest_per_m)?;
        positive(p, "curvature_mvc_per_m", self.curvature_mvc_per_m)
    }
}

impl Validate for Inputs {
    fn validate(&self, _: &str) -> Result<(), Check> {
        self.alignment.validate("alignment")?;
        self.sweep.validate("sweep")?;
        self.coupled_probe.validate("coupled_probe")?;
        self.curvature.validate("curvature")?;
        self.bmode.validate("bmode")?;
        self.literature.validate("literature")
    }
}
