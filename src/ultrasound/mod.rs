//! Simulated 2D ultrasound measurements of a 3D model (§4.3.5), the validation filters of §4.3.6,
//! and the tracking and aponeurosis experiments of chapter 5 (§5.3.3, §5.3.4).
//!
//! A virtual probe (60 mm × 15 mm in the text) is placed over the model at an offset `[x, z]`
//! from the model's mid-width, mid-length point, optionally rotated (roll, pitch, yaw; chapter 6).
//! Its field of view (FOV) is the cuboid of its footprint through the whole depth. The algorithm
//! follows the text's subprocesses (Figure 4.4), each a public function, in order:
//!
//! 1. [`fov::clip_to_fov`]: the parts of each fascicle polyline inside the FOV, with crossing
//!    points interpolated exactly, and the fraction of the fascicle's arc length in the FOV;
//! 2. [`curved::project_to_image`]: the "2D but curved" fascicle in the image plane `(a, d)`
//!    (along the probe, depth), the across-probe coordinate dropped;
//! 3. [`aponeurosis::fit_aponeuroses`]: least-squares lines `d = m a + q` through the superficial
//!    and deep aponeurosis vertices in the FOV, accepted when R² ≥ 0.75, else saved picks or a
//!    documented deterministic rule;
//! 4. [`linearize::linearize`]: the straight line through the endpoints of the in-FOV part,
//!    extended or truncated to both aponeurosis lines; its length and its angles to the lines;
//! 5. [`measure::measure_pair`]: one image per state with the probe fixed in space, the relaxed
//!    aponeurosis lines reused in the contracted image unless asked to refit;
//! 6. [`table::passes_filters`]: 3D length ≤ 75 mm and pennation ≤ 90° (relaxed), and the ≥ 75 %
//!    presence criterion;
//! 7. [`table::summarize`]: the rows of Table 4.3 / Table 5 / Appendix 2 for the 3D and linearized
//!    measurements (counts, presence, mean ± SD FL and PA, window and fascicle tracking changes,
//!    all-fascicle means) and a per-fascicle record.
//!
//! Plus [`pennation3d`]: the 3D angle between a fascicle end tangent and a plane or line.
//!
//! Everything is deterministic: fascicles are processed in input order, sums run in a fixed order,
//! and no step depends on a thread count. The module knows nothing of how the model was built: it
//! takes polylines and vertex lists (world coordinates, mm; axes as the crate's: x lateral,
//! y superficial, z proximal).

pub mod aponeurosis;
pub mod bmode;
pub mod composite;
pub mod curved;
pub mod drawing;
pub mod fov;
pub mod linearize;
pub mod measure;
pub mod pennation3d;
pub mod probe;
pub mod records;
pub mod table;

pub use aponeurosis::{
    fit_aponeuroses, fit_aponeurosis_line, AponeurosisLine, AponeurosisOptions, AponeurosisPair,
    FallbackRule, LinePicks, LineRule, Side,
};
pub use curved::{project_to_image, Curved2d};
pub use fov::{clip_fascicles, clip_to_fov, polyline_length, FovClip};
pub use linearize::{linearize, linearize_segment, EndFit, Linearized, NotLinearized};
pub use measure::{
    measure_pair, measure_state, ContractedLines, FascicleMeasurement, PairMeasurement,
    PairOptions, StateGeometry, StateMeasurement,
};
pub use pennation3d::{angle_to_line_3d, angle_to_plane, end_tangent, FascicleEnd};
pub use probe::{reference_point, Probe, ProbeCoords, ProbeFrame};
pub use records::records_csv;
pub use table::{
    image_placement, passes_filters, summarize, ArchitectureTable, Change, FascicleRecord, Filters,
    MethodTable, Pennation3d, StateRow,
};

/// A rejected input of the ultrasound simulation: what is wrong and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UltrasoundError {
    #[error("probe `{field}`: expected {expected}")]
    InvalidProbe { field: String, expected: String },
    #[error("option `{field}`: expected {expected}")]
    InvalidOption {
        field: &'static str,
        expected: String,
    },
    #[error("fascicle {id}: {reason}")]
    BadFascicle { id: usize, reason: String },
    #[error("end tangent: {reason}")]
    BadTangent { reason: String },
    #[error(
        "expected the same fascicles in both states, got {relaxed} relaxed and {contracted} contracted"
    )]
    StateMismatch { relaxed: usize, contracted: usize },
    #[error(
        "fascicle {id}: expected the same point count in both states, got {relaxed_points} relaxed and {contracted_points} contracted"
    )]
    FascicleMismatch {
        id: usize,
        relaxed_points: usize,
        contracted_points: usize,
    },
    #[error(
        "{side:?} aponeurosis: expected at least 2 vertices in the FOV spanning the probe length, got {in_fov} vertices in {columns} columns"
    )]
    TooFewAponeurosisVertices {
        side: Side,
        in_fov: usize,
        columns: usize,
    },
    #[error("{side:?} aponeurosis picks: expected {expected}")]
    BadPicks { side: Side, expected: String },
    #[error("{state} 3D pennation angles: expected one per fascicle ({fascicles}), got {angles}")]
    PennationCount {
        state: &'static str,
        fascicles: usize,
        angles: usize,
    },
}
