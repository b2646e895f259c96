//! Chapter 4's own inputs (`inputs.toml`): the ~13 mm thickness variant (§4.3.2), the stiffness
//! sweep of §4.3.7, the probe locations of §4.3.5-4.3.6 and the in vivo data of Table 4.1. The
//! model itself (geometry, mesh, fibres, tracts, filters, FE, probe) is the shared MG model's
//! (`chapters/mg_model/inputs.toml`, `crate::mg_model::ModelInputs`).

use crate::inputs::{in_range, positive, Check, Validate};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    pub thin_variant: ThinVariant,
    pub stiffness_sweep: StiffnessSweep,
    pub ultrasound: Ultrasound,
    pub us_data: UsData,
    pub location_scan: LocationScan,
}

/// Beyond the text: the grid of probe offsets scanned against Table 4.1 (`scan.rs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationScan {
    pub x_mm: [f64; 2],
    pub z_mm: [f64; 2],
    pub step_x_mm: f64,
    pub step_z_mm: f64,
}

impl Validate for LocationScan {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "step_x_mm", self.step_x_mm)?;
        positive(p, "step_z_mm", self.step_z_mm)?;
        for (key, r) in [("x_mm", self.x_mm), ("z_mm", self.z_mm)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
                return Err(Check::fail(
                    p,
                    key,
                    format!("[low, high] with low ≤ high, got {r:?}"),
                ));
            }
        }
        let n = ((self.x_mm[1] - self.x_mm[0]) / self.step_x_mm + 1.0)
            * ((self.z_mm[1] - self.z_mm[0]) / self.step_z_mm + 1.0);
        if n > 5000.0 {
            return Err(Check::fail(
                p,
                "step_x_mm",
                format!("at most 5000 locations, got about {}", n.round()),
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThinVariant {
    pub mid_thickness_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StiffnessSweep {
    pub youngs_moduli_mpa: Vec<f64>,
    /// How each modulus's state at the evaluation activation is reached (`stiffness.rs`).
    pub path: SweepPath,
    /// First and smallest increment of the continuation's blending parameter, in (0, 1].
    pub continuation_step: f64,
    pub continuation_min_step: f64,
}

/// `"continuation"`: the base run's equilibrium at the evaluation activation continued in the
/// aponeurosis modulus; `"ramp"`: the whole load ramp solved again per modulus, as the text did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepPath {
    Continuation,
    Ramp,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ultrasound {
    pub centroid: [f64; 2],
    pub optimal: [f64; 2],
}

/// Table 4.1: each entry `[mean, SD]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UsData {
    pub fl_relaxed_mm: [f64; 2],
    pub fl_contracted_mm: [f64; 2],
    pub fl_change_mm: [f64; 2],
    pub pa_relaxed_deg: [f64; 2],
    pub pa_contracted_deg: [f64; 2],
    pub pa_change_deg: [f64; 2],
}

impl Validate for ThinVariant {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "mid_thickness_mm", self.mid_thickness_mm, 2.0, 100.0)
    }
}

impl Validate for StiffnessSweep {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if self.youngs_moduli_mpa.is_empty() {
            return Err(Check::fail(p, "youngs_moduli_mpa", "at least one modulus"));
        }
        for (i, e) in self.youngs_moduli_mpa.iter().enumerate() {
            positive(p, &format!("youngs_moduli_mpa[{i}]"), *e)?;
        }
        in_range(p, "continuation_step", self.continuation_step, 1e-6, 1.0)?;
        in_range(
            p,
            "continuation_min_step",
            self.continuation_min_step,
            1e-9,
            self.continuation_step,
        )
    }
}

impl Validate for Ultrasound {
    fn validate(&self, p: &str) -> Result<(), Check> {
        for (key, o) in [("centroid", self.centroid), ("optimal", self.optimal)] {
            for (k, v) in o.iter().enumerate() {
                in_range(p, &format!("{key}[{k}]"), *v, -200.0, 200.0)?;
            }
        }
        Ok(())
    }
}

impl Validate for UsData {
    fn validate(&self, p: &str) -> Result<(), Check> {
        for (key, [m, sd]) in [
            ("fl_relaxed_mm", self.fl_relaxed_mm),
            ("fl_contracted_mm", self.fl_contracted_mm),
            ("fl_change_mm", self.fl_change_mm),
            ("pa_relaxed_deg", self.pa_relaxed_deg),
            ("pa_contracted_deg", self.pa_contracted_deg),
            ("pa_change_deg", self.pa_change_deg),
        ] {
            if !m.is_finite() {
                return Err(Check::fail(
                    p,
                    key,
                    format!("[mean, SD] with a finite mean, got {m}"),
                ));
            }
            positive(p, key, sd)?;
        }
        Ok(())
    }
}

impl Validate for Inputs {
    fn validate(&self, _: &str) -> Result<(), Check> {
        self.thin_variant.validate("thin_variant")?;
        self.location_scan.validate("location_scan")?;
        self.stiffness_sweep.validate("stiffness_sweep")?;
        self.ultrasound.validate("ultrasound")?;
        self.us_data.validate("us_data")
    }
}
