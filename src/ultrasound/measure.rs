//! Step 5 of §4.3.5 and §5.3.3-§5.3.4: one simulated image per state, and the relaxed/contracted
//! pair.
//!
//! For one state and one set of aponeurosis lines, every fascicle `i` is clipped to the FOV
//! (step 1), projected (step 2) and linearized (step 4):
//!
//! ```text
//! record_i = (fraction in FOV, 3D length, curved 2D length, linearized FL and PA or why not).
//! ```
//!
//! The probe stays where it was placed over the relaxed model (a probe held on the skin does not
//! follow the fascicles): one [`ProbeFrame`] serves both states. The aponeurosis lines of the
//! contracted image are by default the relaxed lines, as ultrasound tracking software assumes and
//! §4.3.5 does ("the same aponeuroses were used in the linearization of the fascicles in the
//! contracted state", Figure 4.8); [`ContractedLines::Refit`] fits them again to the contracted
//! surfaces (§5.3.4). The deformed fascicles are the relaxed ones carried by the deformation, so
//! fascicle `i` is the same fascicle in both states, which is what the "fascicle tracking" of
//! §5.3.3 follows (see `table`).

use super::aponeurosis::{fit_aponeuroses, AponeurosisOptions, AponeurosisPair, LinePicks};
use super::curved::{project_to_image, Curved2d};
use super::fov::{clip_to_fov, FovClip};
use super::linearize::{linearize, Linearized, NotLinearized};
use super::probe::{Probe, ProbeFrame};
use super::UltrasoundError;
use nalgebra::Vector3;

/// The model in one state: fascicle polylines and aponeurosis surface vertices (world, mm).
#[derive(Debug, Clone, Copy)]
pub struct StateGeometry<'a> {
    pub fascicles: &'a [Vec<Vector3<f64>>],
    pub superficial_vertices: &'a [Vector3<f64>],
    pub deep_vertices: &'a [Vector3<f64>],
}

/// One fascicle seen by one image.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FascicleMeasurement {
    /// Index of the fascicle in the input.
    pub id: usize,
    pub fraction_in_fov: f64,
    /// Arc length of the whole fascicle (3D length), mm.
    pub length_3d_mm: f64,
    /// The in-FOV part in the image plane.
    pub curved: Curved2d,
    pub linearized: Result<Linearized, NotLinearized>,
}

/// One simulated image: its aponeurosis lines and every fascicle, in input order.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StateMeasurement {
    pub lines: AponeurosisPair,
    pub fascicles: Vec<FascicleMeasurement>,
}

/// Measures every fascicle of one state against given aponeurosis lines.
pub fn measure_state(
    frame: &ProbeFrame,
    fascicles: &[Vec<Vector3<f64>>],
    lines: &AponeurosisPair,
) -> Result<StateMeasurement, UltrasoundError> {
    measure_state_clipped(frame, fascicles, lines, |id, polyline| {
        clip_to_fov(frame, id, polyline)
    })
}

/// [`measure_state`] with the field of view given by `clip` (fascicle id, polyline → its in-FOV
/// part), for fields of view other than the probe's cuboid (e.g. coupled probes, §6.2.2).
pub fn measure_state_clipped(
    frame: &ProbeFrame,
    fascicles: &[Vec<Vector3<f64>>],
    lines: &AponeurosisPair,
    clip: impl Fn(usize, &[Vector3<f64>]) -> Result<FovClip, UltrasoundError>,
) -> Result<StateMeasurement, UltrasoundError> {
    let fascicles = fascicles
        .iter()
        .enumerate()
        .map(|(id, polyline)| {
            let clip = clip(id, polyline)?;
            let curved = project_to_image(frame, &clip);
            let linearized = linearize(&curved, lines);
            Ok(FascicleMeasurement {
                id,
                fraction_in_fov: clip.fraction_in_fov,
                length_3d_mm: clip.length_mm,
                curved,
                linearized,
            })
        })
        .collect::<Result<Vec<_>, UltrasoundError>>()?;
    Ok(StateMeasurement {
        lines: *lines,
        fascicles,
    })
}

/// Which aponeurosis lines the contracted image uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ContractedLines {
    /// The relaxed lines (default; §4.3.5, Figure 4.8).
    #[default]
    ReuseRelaxed,
    /// Lines fitted to the contracted aponeurosis vertices (§5.3.4).
    Refit,
}

/// Options of a relaxed/contracted measurement.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairOptions {
    pub aponeurosis: AponeurosisOptions,
    pub contracted_lines: ContractedLines,
    pub relaxed_picks: LinePicks,
    /// Used only with [`ContractedLines::Refit`].
    pub contracted_picks: LinePicks,
}

/// The relaxed and contracted images at one probe placement.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairMeasurement {
    pub frame: ProbeFrame,
    pub contracted_lines: ContractedLines,
    pub relaxed: StateMeasurement,
    pub contracted: StateMeasurement,
}

/// Checks that the contracted fascicles are the relaxed ones deformed: same count, same point
/// count per fascicle.
fn check_same_fascicles(
    relaxed: &[Vec<Vector3<f64>>],
    contracted: &[Vec<Vector3<f64>>],
) -> Result<(), UltrasoundError> {
    if relaxed.len() != contracted.len() {
        return Err(UltrasoundError::StateMismatch {
            relaxed: relaxed.len(),
            contracted: contracted.len(),
        });
    }
    for (id, (r, c)) in relaxed.iter().zip(contracted).enumerate() {
        if r.len() != c.len() {
            return Err(UltrasoundError::FascicleMismatch {
                id,
                relaxed_points: r.len(),
                contracted_points: c.len(),
            });
        }
    }
    Ok(())
}

/// Places `probe` at `reference` and measures the relaxed and contracted states.
pub fn measure_pair(
    probe: &Probe,
    reference: Vector3<f64>,
    relaxed: &StateGeometry,
    contracted: &StateGeometry,
    options: &PairOptions,
) -> Result<PairMeasurement, UltrasoundError> {
    check_same_fascicles(relaxed.fascicles, contracted.fascicles)?;
    let frame = ProbeFrame::new(probe, reference)?;
    let relaxed_lines = fit_aponeuroses(
        &frame,
        relaxed.superficial_vertices,
        relaxed.deep_vertices,
        &options.relaxed_picks,
        &options.aponeurosis,
    )?;
    let contracted_lines = match options.contracted_lines {
        ContractedLines::ReuseRelaxed => relaxed_lines,
        ContractedLines::Refit => fit_aponeuroses(
            &frame,
            contracted.superficial_vertices,
            contracted.deep_vertices,
            &options.contracted_picks,
            &options.aponeurosis,
        )?,
    };
    Ok(PairMeasurement {
        frame,
        contracted_lines: options.contracted_lines,
        relaxed: measure_state(&frame, relaxed.fascicles, &relaxed_lines)?,
        contracted: measure_state(&frame, contracted.fascicles, &contracted_lines)?,
    })
}
