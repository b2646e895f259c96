//! The `[tracts]` table of a chapter's inputs.toml: seed spacing and the streamline integrator's
//! settings (§3.3.3, §4.3.2), validated on load; shared by every chapter that traces fascicles.

use super::TractSettings;
use crate::inputs::{in_range, positive, Check, Validate};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractInputs {
    pub seed_spacing_mm: f64,
    pub initial_step_mm: f64,
    pub min_step_mm: f64,
    pub max_step_mm: f64,
    pub tolerance_mm: f64,
    pub max_length_mm: f64,
}

impl TractInputs {
    /// The integrator's settings.
    pub fn settings(&self) -> TractSettings {
        TractSettings {
            initial_step_mm: self.initial_step_mm,
            min_step_mm: self.min_step_mm,
            max_step_mm: self.max_step_mm,
            tolerance_mm: self.tolerance_mm,
            max_length_mm: self.max_length_mm,
        }
    }
}

impl Validate for TractInputs {
    fn validate(&self, p: &str) -> Result<(), Check> {
        // A floor on the spacing bounds the seed count (0.1 mm is a fifth of the finest cell any
        // chapter's mesh allows, and gives 10⁵-10⁶ seeds on these muscles' seed surfaces).
        in_range(p, "seed_spacing_mm", self.seed_spacing_mm, 0.1, 100.0)?;
        positive(p, "initial_step_mm", self.initial_step_mm)?;
        positive(p, "min_step_mm", self.min_step_mm)?;
        positive(p, "max_step_mm", self.max_step_mm)?;
        if self.min_step_mm > self.max_step_mm {
            return Err(Check::fail(
                p,
                "min_step_mm",
                "a value no larger than max_step_mm",
            ));
        }
        positive(p, "tolerance_mm", self.tolerance_mm)?;
        positive(p, "max_length_mm", self.max_length_mm)
    }
}
