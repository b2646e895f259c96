//! Step 2 of §4.3.5: the "2D but curved" fascicles. The in-FOV pieces of a fascicle are projected
//! onto the image plane by dropping the across-probe coordinate `c`:
//!
//! ```text
//! (a, d) = (e_a · (p − o), e_d · (p − o)),
//! curved 2D length = Σ_pieces Σ_segments |(a, d)_{j+1} − (a, d)_j|.
//! ```
//!
//! The endpoints of the in-FOV part, used by the linearization (step 4), are the first point of
//! the first piece and the last point of the last piece (in polyline order).

use super::fov::FovClip;
use super::probe::ProbeFrame;
use nalgebra::Vector2;

/// A fascicle's in-FOV part in the image plane: `Vector2 { x: a, y: d }`, mm.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Curved2d {
    pub pieces: Vec<Vec<Vector2<f64>>>,
    /// 2D arc length of all pieces, mm.
    pub length_mm: f64,
}

impl Curved2d {
    /// First and last image points of the in-FOV part, or `None` when nothing is in the FOV.
    pub fn endpoints(&self) -> Option<(Vector2<f64>, Vector2<f64>)> {
        let first = *self.pieces.first()?.first()?;
        let last = *self.pieces.last()?.last()?;
        Some((first, last))
    }
}

/// Projects a clipped fascicle onto the image plane.
pub fn project_to_image(frame: &ProbeFrame, clip: &FovClip) -> Curved2d {
    let pieces: Vec<Vec<Vector2<f64>>> = clip
        .pieces
        .iter()
        .map(|piece| piece.iter().map(|p| frame.image_point(p)).collect())
        .collect();
    let length_mm = pieces
        .iter()
        .map(|piece: &Vec<Vector2<f64>>| {
            piece.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>()
        })
        .sum();
    Curved2d { pieces, length_mm }
}
