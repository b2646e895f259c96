//! The simulated ultrasound of chapter 4 (§4.3.5-4.3.6, Table 4.3): a 60 × 15 mm probe over the
//! model at offsets `[x, z]` from the mid-width, mid-length point (the middle of the mesh's
//! bounding box, `crate::ultrasound::reference_point`), the aponeurosis lines fitted through the
//! muscle-interface vertices under it (R² ≥ 0.75), fascicles clipped to the FOV, projected and
//! linearized, and the rows of Table 4.3 (`crate::ultrasound::summarize`). 3D pennation of a
//! fascicle: definition iii (the mean of its end angles to the two aponeuroses). The relaxed
//! aponeurosis lines are reused in the contracted image (§4.3.5).

use super::model::RunResult;
use crate::ultrasound::{
    measure_pair, reference_point, summarize, AponeurosisOptions, ArchitectureTable, Filters,
    PairOptions, Pennation3d, Probe, StateGeometry, UltrasoundError,
};
use nalgebra::Vector3;

/// One probe placement's measurement.
#[derive(Debug, Clone)]
pub struct Placement {
    pub offset_mm: [f64; 2],
    pub table: ArchitectureTable,
    /// Whether the contracted state is a computed one (false: the relaxed state stands in and
    /// only the relaxed rows are reported).
    pub contracted: bool,
}

/// The contracted state: deformed fascicles and interface vertices.
pub struct Contracted {
    pub fascicles: Vec<Vec<Vector3<f64>>>,
    pub superficial: Vec<Vector3<f64>>,
    pub deep: Vec<Vector3<f64>>,
}

/// The model states the probe sees.
pub struct States<'a> {
    pub relaxed: &'a RunResult,
    pub mesh_nodes: &'a [Vector3<f64>],
    pub superficial: &'a [Vector3<f64>],
    pub deep: &'a [Vector3<f64>],
    /// Contracted fascicles and interface vertices, when the FE reached the evaluation state.
    pub contracted: Option<Contracted>,
}

fn to_vec(p: &[[f64; 3]]) -> Vec<Vector3<f64>> {
    p.iter().map(|q| Vector3::new(q[0], q[1], q[2])).collect()
}

/// Measures the states at each offset.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    states: &States,
    offsets: &[[f64; 2]],
    length_mm: f64,
    width_mm: f64,
    min_r_squared: f64,
    filters: Filters,
) -> Result<Vec<Placement>, UltrasoundError> {
    let reference = reference_point(states.mesh_nodes).ok_or(UltrasoundError::InvalidProbe {
        field: "reference".into(),
        expected: "a non-empty, finite mesh".into(),
    })?;
    let relaxed: Vec<Vec<Vector3<f64>>> = states
        .relaxed
        .complete
        .iter()
        .map(|t| to_vec(&t.points))
        .collect();
    let pa: Vec<f64> = states
        .relaxed
        .complete
        .iter()
        .map(|t| t.pa_mean_deg().unwrap_or(90.0).to_radians())
        .collect();
    let relaxed_geometry = StateGeometry {
        fascicles: &relaxed,
        superficial_vertices: states.superficial,
        deep_vertices: states.deep,
    };
    let contracted_geometry = match &states.contracted {
        Some(c) => StateGeometry {
            fascicles: &c.fascicles,
            superficial_vertices: &c.superficial,
            deep_vertices: &c.deep,
        },
        None => relaxed_geometry,
    };
    let options = PairOptions {
        aponeurosis: AponeurosisOptions {
            min_r_squared,
            ..AponeurosisOptions::default()
        },
        ..PairOptions::default()
    };
    offsets
        .iter()
        .map(|&offset_mm| {
            let probe = Probe {
                length_mm,
                width_mm,
                offset_mm,
                roll_deg: 0.0,
                pitch_deg: 0.0,
                yaw_deg: 0.0,
            };
            let pair = measure_pair(
                &probe,
                reference,
                &relaxed_geometry,
                &contracted_geometry,
                &options,
            )?;
            // The contracted 3D pennation is not recomputed (Table 4.3 prints it N/A): the
            // relaxed angles stand in and the contracted 3D PA is not reported.
            let table = summarize(
                &pair,
                Pennation3d {
                    relaxed: &pa,
                    contracted: &pa,
                },
                &filters,
            )?;
            Ok(Placement {
                offset_mm,
                table,
                contracted: states.contracted.is_some(),
            })
        })
        .collect()
}
