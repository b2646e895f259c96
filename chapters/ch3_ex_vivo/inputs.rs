//! Chapter 3's inputs (`inputs.toml`), typed per concern and validated on load: the cadaver
//! measurements of Table 1 and §3.3.1, the model construction of §3.3.2 (with the reconstructed
//! outline), the mesh, the tractography of §3.3.3, the sampling regions of Figure 3.2B, and the
//! experiments beyond the text (guide-angle sweep, the guides at the printed angle).

use crate::flow::Formulation;
use crate::inputs::{count_in, in_range, positive, Check, Validate};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    pub cadaver: Cadaver,
    pub model: Model,
    pub mesh: Mesh,
    pub fibres: Fibres,
    pub tracts: Tracts,
    pub regions: Regions,
    pub sweep: Sweep,
    pub published_angle: PublishedAngle,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cadaver {
    pub mass_g: f64,
    pub muscle_length_mm: f64,
    pub proximal_tendon_length_mm: f64,
    pub distal_tendon_length_mm: f64,
    pub density_g_cm3: f64,
    pub fiber_length_mean_mm: f64,
    pub fiber_length_sd_mm: f64,
    pub pennation_mean_deg: f64,
    pub pennation_sd_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub thickness_mm: f64,
    pub guide_width_mm: f64,
    pub guide_tendon_fraction: f64,
    pub outline_width_mm: Vec<[f64; 2]>,
    pub tendon_width_fraction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub cells_across: usize,
    pub cells_through: usize,
    pub convergence_scales: Vec<f64>,
}

/// The `[tracts]` table (shared with every chapter that traces fascicles).
pub use crate::tract::TractInputs as Tracts;

/// The fibre field of §3.3.3 (`crate::flow::formulation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fibres {
    pub formulation: Formulation,
    /// Relative residual of the potential's conjugate gradients.
    pub tolerance: f64,
    /// The stokes formulation's Brinkman friction (dimensionless).
    pub stokes_friction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regions {
    pub length_fraction: f64,
    pub width_fraction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub guide_angles_deg: Vec<f64>,
    pub mesh_scale: f64,
}

/// The second reading of the cut rule: the guides at the printed model pennation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PublishedAngle {
    pub guide_angle_deg: f64,
}

impl Validate for Cadaver {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "mass_g", self.mass_g)?;
        positive(p, "muscle_length_mm", self.muscle_length_mm)?;
        positive(
            p,
            "proximal_tendon_length_mm",
            self.proximal_tendon_length_mm,
        )?;
        positive(p, "distal_tendon_length_mm", self.distal_tendon_length_mm)?;
        for (key, v) in [
            ("proximal_tendon_length_mm", self.proximal_tendon_length_mm),
            ("distal_tendon_length_mm", self.distal_tendon_length_mm),
        ] {
            if v >= self.muscle_length_mm {
                return Err(Check::fail(
                    p,
                    key,
                    format!(
                        "a tendon shorter than the muscle (muscle_length_mm = {}), got {v}",
                        self.muscle_length_mm
                    ),
                ));
            }
        }
        positive(p, "density_g_cm3", self.density_g_cm3)?;
        positive(p, "fiber_length_mean_mm", self.fiber_length_mean_mm)?;
        positive(p, "fiber_length_sd_mm", self.fiber_length_sd_mm)?;
        in_range(p, "pennation_mean_deg", self.pennation_mean_deg, 0.0, 90.0)?;
        positive(p, "pennation_sd_deg", self.pennation_sd_deg)
    }
}

impl Validate for Model {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "thickness_mm", self.thickness_mm)?;
        positive(p, "guide_width_mm", self.guide_width_mm)?;
        if self.guide_width_mm >= self.thickness_mm {
            return Err(Check::fail(
                p,
                "guide_width_mm",
                "a cut narrower than the thickness",
            ));
        }
        in_range(
            p,
            "guide_tendon_fraction",
            self.guide_tendon_fraction,
            0.05,
            0.95,
        )?;
        in_range(
            p,
            "tendon_width_fraction",
            self.tendon_width_fraction,
            0.05,
            1.0,
        )?;
        let w = &self.outline_width_mm;
        if w.len() < 2 {
            return Err(Check::fail(
                p,
                "outline_width_mm",
                "at least two [s, width_mm] points",
            ));
        }
        for (i, [s, width]) in w.iter().enumerate() {
            let key = format!("outline_width_mm[{i}]");
            in_range(p, &key, *s, 0.0, 1.0)?;
            positive(p, &key, *width)?;
            if i > 0 && *s <= w[i - 1][0] {
                return Err(Check::fail(p, &key, "positions s strictly increasing"));
            }
        }
        if w[0][0] != 0.0 || w[w.len() - 1][0] != 1.0 {
            return Err(Check::fail(
                p,
                "outline_width_mm",
                "points spanning s = 0 to s = 1",
            ));
        }
        Ok(())
    }
}

impl Validate for Mesh {
    fn validate(&self, p: &str) -> Result<(), Check> {
        for (key, n, min) in [
            ("cells_across", self.cells_across, 4),
            ("cells_through", self.cells_through, 2),
        ] {
            count_in(p, key, n, (min, 2000), "a cell count")?;
        }
        if self.convergence_scales.len() != 3 {
            return Err(Check::fail(
                p,
                "convergence_scales",
                "three refinement factors",
            ));
        }
        for (i, s) in self.convergence_scales.iter().enumerate() {
            in_range(p, &format!("convergence_scales[{i}]"), *s, 0.2, 3.0)?;
        }
        Ok(())
    }
}

impl Validate for Fibres {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "tolerance", self.tolerance, 1e-14, 1e-3)?;
        in_range(p, "stokes_friction", self.stokes_friction, 1e-12, 1e-2)
    }
}

impl Validate for Regions {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "length_fraction", self.length_fraction, 0.01, 1.0)?;
        in_range(p, "width_fraction", self.width_fraction, 0.01, 1.0)
    }
}

impl Validate for Sweep {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if self.guide_angles_deg.is_empty() {
            return Err(Check::fail(p, "guide_angles_deg", "at least one angle"));
        }
        for (i, a) in self.guide_angles_deg.iter().enumerate() {
            in_range(p, &format!("guide_angles_deg[{i}]"), *a, 1.0, 80.0)?;
        }
        in_range(p, "mesh_scale", self.mesh_scale, 0.2, 3.0)
    }
}

impl Validate for PublishedAngle {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "guide_angle_deg", self.guide_angle_deg, 1.0, 80.0)
    }
}

impl Validate for Inputs {
    fn validate(&self, _: &str) -> Result<(), Check> {
        self.cadaver.validate("cadaver")?;
        self.model.validate("model")?;
        self.mesh.validate("mesh")?;
        self.fibres.validate("fibres")?;
        self.tracts.validate("tracts")?;
        self.regions.validate("regions")?;
        self.sweep.validate("sweep")?;
        self.published_angle.validate("published_angle")?;
        self.resource_bounds()
    }
}

/// Most cells of the mapped grid (before the outline trims it). Measured: the default build's
/// largest grid (2.8·10⁵ cells by this estimate, scale 1.5) peaks at 1.9 GB resident, about
/// [`GB_PER_CELL`]; 2·10⁶ cells (7 times that grid) need about 13 GB of this 24 GiB machine, and a
/// larger grid would abort on allocation instead of failing clearly.
pub const MAX_GRID_CELLS: f64 = 2e6;
/// Resident memory per estimated grid cell, GB (measured on the default build, see above).
pub const GB_PER_CELL: f64 = 6.6e-6;
/// Most seeds on the mid-frontal plane (the default spacing gives about 3,000).
pub const MAX_SEEDS: f64 = 1e6;

impl Inputs {
    /// The sizes the mesh and seed keys ask for, estimated before anything is allocated: the grid
    /// has `cells_across × cells_through × layers` cells at the largest scale it is built at
    /// (layers ≈ muscle length / (thickness / cells_through), the grading's finest spacing), and
    /// the seed grid `muscle length × widest outline / spacing²` points.
    fn resource_bounds(&self) -> Result<(), Check> {
        let scale = self
            .mesh
            .convergence_scales
            .iter()
            .copied()
            .chain([1.0, self.sweep.mesh_scale])
            .fold(0.0, f64::max);
        let across = (self.mesh.cells_across as f64 * scale).round();
        let through = (self.mesh.cells_through as f64 * scale).round();
        let layers = self.cadaver.muscle_length_mm * through / self.model.thickness_mm;
        let cells = across * through * layers;
        if cells > MAX_GRID_CELLS {
            return Err(Check::fail(
                "mesh",
                "cells_across",
                format!(
                    "a grid within {MAX_GRID_CELLS:.0e} cells: cells_across × cells_through × \
                     layers = {across} × {through} × {layers:.0} = {cells:.1e} cells at scale \
                     {scale} (layers ≈ muscle_length_mm / (thickness_mm / cells_through)) would \
                     need about {:.0} GB",
                    cells * GB_PER_CELL
                ),
            ));
        }
        let widest = self
            .model
            .outline_width_mm
            .iter()
            .map(|p| p[1])
            .fold(0.0, f64::max);
        let spacing = self.tracts.seed_spacing_mm;
        let seeds = self.cadaver.muscle_length_mm * widest / (spacing * spacing);
        if seeds > MAX_SEEDS {
            return Err(Check::fail(
                "tracts",
                "seed_spacing_mm",
                format!(
                    "a spacing that gives at most {MAX_SEEDS:.0e} seeds: {spacing} mm gives about \
                     {seeds:.1e} on the {:.0} mm × {widest:.0} mm mid-plane",
                    self.cadaver.muscle_length_mm
                ),
            ));
        }
        Ok(())
    }
}
