//! The simulated ultrasound of the shared MG model (§4.3.5-4.3.6, Table 4.3): a probe (60 × 15 mm
//! by default, any offset `[x, z]` from the mid-width, mid-length point of the mesh's bounding box,
//! `crate::ultrasound::reference_point`, and any roll, pitch and yaw) over the relaxed and the
//! contracted model; the aponeurosis lines fitted through the muscle-interface vertices under it
//! (R² ≥ 0.75 or the documented fallback); fascicles clipped to the FOV, projected and linearized;
//! and the rows of Table 4.3 (`crate::ultrasound::summarize`). 3D pennation of a fascicle:
//! definition iii (the mean of its end angles to the two aponeuroses), in each state. The relaxed
//! aponeurosis lines are reused in the contracted image unless the options say otherwise (§4.3.5,
//! §5.3.4).

use super::MgModel;
use crate::ultrasound::{
    image_placement, AponeurosisOptions, ArchitectureTable, ContractedLines, Filters,
    PairMeasurement, PairOptions, Pennation3d, Probe, StateGeometry, UltrasoundError,
};

/// One probe placement's measurement.
#[derive(Debug, Clone)]
pub struct Placement {
    pub probe: Probe,
    pub table: ArchitectureTable,
    /// The per-fascicle measurement of both images.
    pub pair: PairMeasurement,
    /// Whether the contracted state is a computed one (false: the relaxed state stands in and
    /// only the relaxed rows are meaningful).
    pub contracted: bool,
}

impl Placement {
    pub fn offset_mm(&self) -> [f64; 2] {
        self.probe.offset_mm
    }
}

/// How the images are taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagingOptions {
    pub min_r_squared: f64,
    pub contracted_lines: ContractedLines,
    pub filters: Filters,
}

impl MgModel {
    /// The probe of `[probe]` at `offset_mm`, unrotated.
    pub fn probe_at(&self, offset_mm: [f64; 2]) -> Probe {
        Probe {
            length_mm: self.inputs.probe.length_mm,
            width_mm: self.inputs.probe.width_mm,
            offset_mm,
            roll_deg: 0.0,
            pitch_deg: 0.0,
            yaw_deg: 0.0,
        }
    }

    /// The default imaging options: `[probe].min_r_squared`, relaxed lines reused, `[filters]`.
    pub fn imaging_options(&self) -> ImagingOptions {
        ImagingOptions {
            min_r_squared: self.inputs.probe.min_r_squared,
            contracted_lines: ContractedLines::ReuseRelaxed,
            filters: self.inputs.ultrasound_filters(),
        }
    }

    /// Images the relaxed and the contracted model (the relaxed one standing in when the FE did
    /// not reach the evaluation state) with each probe.
    pub fn image(
        &self,
        probes: &[Probe],
        options: &ImagingOptions,
    ) -> Result<Vec<Placement>, UltrasoundError> {
        let relaxed = StateGeometry {
            fascicles: &self.relaxed_fascicles,
            superficial_vertices: &self.superficial,
            deep_vertices: &self.deep,
        };
        let contracted = match &self.contracted {
            Some(c) => StateGeometry {
                fascicles: &c.fascicles,
                superficial_vertices: &c.superficial,
                deep_vertices: &c.deep,
            },
            None => relaxed,
        };
        let pair_options = PairOptions {
            aponeurosis: AponeurosisOptions {
                min_r_squared: options.min_r_squared,
                ..AponeurosisOptions::default()
            },
            contracted_lines: options.contracted_lines,
            ..PairOptions::default()
        };
        let relaxed_pa: Vec<f64> = self.relaxed_pa_deg.iter().map(|a| a.to_radians()).collect();
        let contracted_pa: Vec<f64> = match &self.contracted {
            Some(c) => c.pa_deg.iter().map(|a| a.to_radians()).collect(),
            None => relaxed_pa.clone(),
        };
        probes
            .iter()
            .map(|probe| {
                let (pair, table) = image_placement(
                    probe,
                    self.reference,
                    &relaxed,
                    &contracted,
                    &pair_options,
                    Pennation3d {
                        relaxed: &relaxed_pa,
                        contracted: &contracted_pa,
                    },
                    &options.filters,
                )?;
                Ok(Placement {
                    probe: *probe,
                    table,
                    pair,
                    contracted: self.contracted.is_some(),
                })
            })
            .collect()
    }
}
