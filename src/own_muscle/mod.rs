//! The methods on a user's own muscle (`fascicle fibres`, `fascicle tracts`): the fibre field of
//! §3.3.3 / §4.3.2 and the tractography of §4.3.4 on any TET4 / HEX8 volume mesh with named origin
//! and insertion surfaces, through the same core the chapters use (`crate::flow`,
//! `crate::tract`). [`fibres`] solves and writes the field, [`tracts`] traces and measures the
//! fascicles.
//!
//! A flow guide (§3.3.2) is a slit in the mesh: its walls are boundary faces, and every boundary
//! face that is neither origin nor insertion is a zero-flux (slip) wall, so a mesh with the slit
//! cut needs no option for it.

pub mod displacement;
pub mod fibres;
pub mod probe;
pub mod tracts;

use crate::formats::{self, FormatError};
use crate::mesh::volume::{bounds, tetrahedralise, Tetrahedralised, VolumeError, VolumeMesh};
use nalgebra::Vector3;
use std::path::Path;

/// The label of the origin faces in the split mesh.
pub const ORIGIN_LABEL: u32 = 1;
/// The label of the insertion faces in the split mesh.
pub const INSERTION_LABEL: u32 = 2;

/// The length unit of a mesh file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    Mm,
    Cm,
    M,
    Um,
}

impl Units {
    /// Millimetres per unit.
    pub fn to_mm(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::Cm => 10.0,
            Units::M => 1000.0,
            Units::Um => 1e-3,
        }
    }
}

/// The size a muscle mesh must have after scaling to mm: its largest extent.
pub const EXTENT_MM: std::ops::RangeInclusive<f64> = 1.0..=2000.0;

/// Why an own-muscle command stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OwnError {
    #[error("{0}")]
    Format(#[from] FormatError),
    /// A TOML input (`probe.toml`): the message names the file and the key.
    #[error("{0}")]
    Toml(#[from] crate::inputs::InputError),
    #[error("{file}: {error}")]
    Volume { file: String, error: VolumeError },
    #[error("{file}: {message}")]
    Input { file: String, message: String },
    #[error("{file}: {message}")]
    Failed { file: String, message: String },
}

impl OwnError {
    /// Whether the input is at fault (exit 2) rather than the computation (exit 1).
    pub fn is_input(&self) -> bool {
        !matches!(self, OwnError::Failed { .. })
    }

    pub(crate) fn input(file: &Path, message: impl Into<String>) -> OwnError {
        OwnError::Input {
            file: file.display().to_string(),
            message: message.into(),
        }
    }
}

/// Reads a volume mesh and scales it to mm; a mesh whose largest extent is outside
/// [`EXTENT_MM`] is refused with a hint on `--units`.
pub fn read_mesh(path: &Path, units: Units) -> Result<VolumeMesh, OwnError> {
    let mut mesh = formats::read_volume_mesh(path)?;
    let scale = units.to_mm();
    for p in &mut mesh.nodes {
        *p *= scale;
    }
    check_extent(path, &mesh.nodes, units, "mesh")?;
    Ok(mesh)
}

/// Refuses geometry (the `points` of a `what` read from `path`, already scaled to mm) whose
/// largest extent is outside [`EXTENT_MM`], with a hint on `--units`.
pub fn check_extent(
    path: &Path,
    points: &[Vector3<f64>],
    units: Units,
    what: &str,
) -> Result<(), OwnError> {
    let (lo, hi) = bounds(points);
    let extent = (hi - lo).max();
    if EXTENT_MM.contains(&extent) {
        return Ok(());
    }
    let hint = if extent < *EXTENT_MM.start() {
        format!("a {what} in metres or centimetres? pass --units m or --units cm")
    } else {
        format!("a {what} in micrometres? pass --units um")
    };
    Err(OwnError::input(
        path,
        format!(
            "the {what} is {extent:.4} mm across (with --units {}), expected a muscle of {} to {} mm: {hint}",
            format!("{units:?}").to_lowercase(),
            EXTENT_MM.start(),
            EXTENT_MM.end()
        ),
    ))
}

/// A volume mesh split into tetrahedra with its origin and insertion faces labelled.
#[derive(Debug, Clone)]
pub struct LabelledMesh {
    pub volume: VolumeMesh,
    pub split: Tetrahedralised,
    pub origin: String,
    pub insertion: String,
}

/// Splits `volume` (read from `file`) and labels its surfaces `origin` ([`ORIGIN_LABEL`]) and
/// `insertion` ([`INSERTION_LABEL`]); every other boundary face is a wall (label 0).
pub fn label(
    volume: VolumeMesh,
    file: &Path,
    origin: &str,
    insertion: &str,
) -> Result<LabelledMesh, OwnError> {
    let volume_error = |error| OwnError::Volume {
        file: file.display().to_string(),
        error,
    };
    let named = |name: &str, flag: &str| {
        volume.surfaces.get(name).ok_or_else(|| {
            OwnError::input(
                file,
                format!(
                    "{flag} '{name}' is not a surface of the mesh; its surfaces: {}",
                    volume.surface_names()
                ),
            )
        })
    };
    if origin == insertion {
        return Err(OwnError::input(
            file,
            format!("--origin and --insertion both name '{origin}': expected two surfaces"),
        ));
    }
    let origin_facets = named(origin, "--origin")?;
    let insertion_facets = named(insertion, "--insertion")?;
    let mut split = tetrahedralise(&volume).map_err(volume_error)?;
    let o = split
        .surface_faces(origin, origin_facets)
        .map_err(volume_error)?;
    let i = split
        .surface_faces(insertion, insertion_facets)
        .map_err(volume_error)?;
    if let Some(f) = o.iter().find(|f| i.contains(f)) {
        let nodes = split.mesh.faces[*f].nodes;
        return Err(OwnError::input(
            file,
            format!("surfaces '{origin}' and '{insertion}' share the face with nodes {nodes:?}: expected separate surfaces"),
        ));
    }
    for f in o {
        split.mesh.faces[f].label = ORIGIN_LABEL;
    }
    for f in i {
        split.mesh.faces[f].label = INSERTION_LABEL;
    }
    Ok(LabelledMesh {
        volume,
        split,
        origin: origin.to_string(),
        insertion: insertion.to_string(),
    })
}
