//! The pennation of a traced fascicle, measured as the chapters and the own-muscle commands both
//! do (§4.3.4; Handsfield et al. 2017, `compPennation.m`):
//!
//! - at an end: the angle between the tract's end tangent and the tangent plane of the surface it
//!   ends on (the face normal where it leaves the mesh), `atan2(|t·n|, |t − (t·n) n|)`;
//! - by the chord: the angle between the chord (first point to last) and the plane whose normal is
//!   the mean of the area-weighted normals of the origin faces within [`CHORD_NORMAL_RADIUS_MM`]
//!   of the first point and of the insertion faces within it of the last, the insertion's turned
//!   inward so both point the same way.

use super::{Tract, TractEnd};
use crate::flow::FibreField;
use crate::mesh::TetMesh;
use crate::ultrasound::{angle_to_plane, end_tangent, FascicleEnd};
use nalgebra::Vector3;

/// The radius around a tract's ends whose aponeurosis normals are averaged for the chord
/// pennation (Handsfield et al. 2017, `compPennation.m`: 5 mm).
pub const CHORD_NORMAL_RADIUS_MM: f64 = 5.0;

/// The angle (degrees) of the tract's tangent at `end` to the surface `label` it ends on; `None`
/// when that end is not on a face so labelled.
pub fn end_pennation_deg(
    field: &FibreField,
    tract: &Tract,
    end: FascicleEnd,
    label: u32,
) -> Option<f64> {
    let point = match (end, tract.origin_end, tract.insertion_end) {
        (FascicleEnd::First, TractEnd::Surface { point, label: l }, _) if l == label => point,
        (FascicleEnd::Last, _, TractEnd::Surface { point, label: l }) if l == label => point,
        _ => return None,
    };
    let normal = field.surface_normal_at(point, label)?;
    let t = end_tangent(&tract.points, end).ok()?;
    angle_to_plane(&t, &normal).ok().map(f64::to_degrees)
}

/// The chord pennation (degrees) of a tract from `first` to `last`, with the origin faces
/// labelled `origin` and the insertion faces `insertion` (see the module documentation).
pub fn chord_pennation_deg(
    mesh: &TetMesh,
    first: Vector3<f64>,
    last: Vector3<f64>,
    origin: u32,
    insertion: u32,
) -> Option<f64> {
    let r2 = CHORD_NORMAL_RADIUS_MM * CHORD_NORMAL_RADIUS_MM;
    let mut normal = Vector3::zeros();
    for (f, face) in mesh.faces.iter().enumerate() {
        let (end, sign) = if face.label == origin {
            (first, 1.0)
        } else if face.label == insertion {
            (last, -1.0)
        } else {
            continue;
        };
        if (mesh.face_centroid(f) - end).norm_squared() <= r2 {
            normal += sign * mesh.face_area(f) * mesh.face_normal(f);
        }
    }
    let n = normal.try_normalize(0.0)?;
    let chord = (last - first).try_normalize(0.0)?;
    angle_to_plane(&chord, &n).ok().map(f64::to_degrees)
}
