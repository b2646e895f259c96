//! Chapter 5's own inputs (`inputs.toml`): the reference location of §5.3.1, the locations A-I of
//! Table 4 (ch5), the centroid location compared in Table 5, the outlier bound of §5.4.4 and the
//! options of the Wilcoxon tests of §5.3.3-5.3.4. The model (and its ≥ 75 % presence criterion)
//! is the shared MG model's (`chapters/mg_model/inputs.toml`).

use crate::inputs::{in_range, positive, Check, Validate};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    pub reference: Location,
    pub location: Vec<Location>,
    pub centroid: Centroid,
    pub aponeurosis: Aponeurosis,
    pub statistics: Statistics,
}

/// A probe location: a label and its `[x, z]` offset from the model's mid-width, mid-length point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Location {
    pub label: String,
    pub offset_mm: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Centroid {
    /// The label of the location (of `[[location]]`) that is the centroid.
    pub label: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aponeurosis {
    pub outlier_abs_dpa_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Statistics {
    pub exact_max_n: usize,
    pub continuity_correction: bool,
    /// Differences within this fraction of the larger value count as zero (round-off).
    pub zero_difference_rtol: f64,
}

impl Location {
    /// The key of the location in quantity names: `loc15_5`, `loc0_m15` (as the reference CSV).
    pub fn key(&self) -> String {
        let part = |v: f64| format!("{v}").replace('-', "m").replace('.', "p");
        format!("loc{}_{}", part(self.offset_mm[0]), part(self.offset_mm[1]))
    }

    /// `[x,z]` as the dissertation writes it.
    pub fn bracket(&self) -> String {
        format!("[{},{}]", self.offset_mm[0], self.offset_mm[1])
    }
}

impl Validate for Location {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if self.label.trim().is_empty() {
            return Err(Check::fail(p, "label", "a non-empty label"));
        }
        for (k, v) in self.offset_mm.iter().enumerate() {
            in_range(p, &format!("offset_mm[{k}]"), *v, -200.0, 200.0)?;
        }
        Ok(())
    }
}

impl Validate for Aponeurosis {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "outlier_abs_dpa_deg", self.outlier_abs_dpa_deg)
    }
}

impl Validate for Statistics {
    fn validate(&self, p: &str) -> Result<(), Check> {
        if !(1..=100).contains(&self.exact_max_n) {
            return Err(Check::fail(
                p,
                "exact_max_n",
                format!("an n between 1 and 100, got {}", self.exact_max_n),
            ));
        }
        in_range(
            p,
            "zero_difference_rtol",
            self.zero_difference_rtol,
            0.0,
            1e-3,
        )
    }
}

impl Validate for Inputs {
    fn validate(&self, _: &str) -> Result<(), Check> {
        self.reference.validate("reference")?;
        if self.location.is_empty() {
            return Err(Check::fail("", "location", "at least one [[location]]"));
        }
        let mut keys = vec![self.reference.key()];
        let mut labels = vec![self.reference.label.clone()];
        for (i, l) in self.location.iter().enumerate() {
            let p = format!("location[{i}]");
            l.validate(&p)?;
            if keys.contains(&l.key()) {
                return Err(Check::fail(
                    &p,
                    "offset_mm",
                    format!(
                        "an offset not used by another location, got {}",
                        l.bracket()
                    ),
                ));
            }
            if labels.contains(&l.label) {
                return Err(Check::fail(
                    &p,
                    "label",
                    format!("a label not used by another location, got {}", l.label),
                ));
            }
            keys.push(l.key());
            labels.push(l.label.clone());
        }
        if !self.location.iter().any(|l| l.label == self.centroid.label) {
            return Err(Check::fail(
                "centroid",
                "label",
                format!("the label of one [[location]], got {}", self.centroid.label),
            ));
        }
        self.aponeurosis.validate("aponeurosis")?;
        self.statistics.validate("statistics")
    }
}
