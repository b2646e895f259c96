//! The file formats of the own-muscle commands (`fascicle fibres`, `tracts`, `probe`), readers and
//! writers side by side, each with its format test:
//!
//! | format | read | write | what it carries |
//! |---|---|---|---|
//! | Gmsh `.msh` 4.1 ASCII ([`msh`]) | yes | yes | volume mesh, physical groups as regions and surfaces |
//! | FEBio `.feb` ([`feb_mesh`]) | yes | via `fem::write_feb` | `<Nodes>`, `<Elements>`, `<Surface>` |
//! | FEBio logfile ([`febio_log`]) | yes | via `fem::logfile` | node data `ux;uy;uz`, last step |
//! | VTK XML `.vtu` ASCII ([`vtu`]) | yes | yes | fibre fields (mesh, per-cell fibres, nodal potential and direction); any grid as a mesh (labelled triangles / quads as surfaces, meshio's `gmsh:physical`); nodal `displacement` |
//! | legacy VTK polydata ([`polydata`]) | yes | yes | tracts as polylines |
//! | legacy VTK unstructured grid, ASCII ([`vtk_legacy`]) | yes | no | volume mesh with labelled surfaces, nodal `displacement` |
//! | MRtrix `.tck` ([`tck`]) | yes | yes | tracts (float32, mm) |
//! | TrackVis `.trk` v2 ([`trk`]) | yes | yes | tracts (float32, voxmm with a RAS affine) |
//! | STL, binary and ASCII ([`stl`]) | yes | yes | surfaces (empty, non-finite and, on request, open ones refused) |
//! | CSV ([`csv_points`]) | yes | yes | points `x,y,z` (seeds, surface samples), tracts `tract,x,y,z` |
//!
//! A mesh is read into a [`VolumeMesh`]: nodes (mm), TET4 / HEX8 cells with a region each, and
//! named surfaces as triangle / quadrilateral facets. Errors name the file, the line where the
//! format has lines, and what was expected.

pub mod csv_points;
pub mod feb_mesh;
pub mod febio_log;
pub mod msh;
pub mod polydata;
pub mod stl;
pub mod tck;
pub mod trk;
pub mod vtk_binary;
pub mod vtk_cells;
pub mod vtk_legacy;
pub mod vtu;

use nalgebra::Vector3;
use std::path::Path;

/// Why a file could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormatError {
    /// The file breaks its format (or asks for what is not supported); `line` is 0 where the
    /// format has no lines.
    #[error("{file}{}: {message}", if *line > 0 { format!(":{line}") } else { String::new() })]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
    /// The file could not be read or written.
    #[error("{file}: {message}")]
    Io { file: String, message: String },
}

impl FormatError {
    pub(crate) fn syntax(file: &str, line: usize, message: impl Into<String>) -> FormatError {
        FormatError::Syntax {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }

    pub(crate) fn io(path: &Path, e: impl std::fmt::Display) -> FormatError {
        FormatError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

pub use crate::mesh::volume::{Cell, VolumeMesh};

/// Reads a volume mesh by its extension: `.msh` (Gmsh 4.1 ASCII) or `.feb` (FEBio 4).
pub fn read_volume_mesh(path: &Path) -> Result<VolumeMesh, FormatError> {
    let shown = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "msh" => {
            let text = read_text(path)?;
            msh::parse(&text, &shown)
        }
        "feb" => feb_mesh::read(path),
        "vtu" => vtu::parse_mesh(&read_text(path)?, &shown),
        "vtk" => vtk_legacy::parse_mesh(&read_text(path)?, &shown),
        _ => Err(FormatError::syntax(
            &shown,
            0,
            "unknown mesh format: expected a Gmsh .msh (4.1, ASCII), an FEBio .feb, a VTK XML .vtu or a legacy VTK .vtk (unstructured grid, ASCII) file",
        )),
    }
}

/// The file as UTF-8 text (a folder, a missing file or bytes that are not UTF-8 are errors).
pub fn read_text(path: &Path) -> Result<String, FormatError> {
    if path.is_dir() {
        return Err(FormatError::io(path, "is a folder, expected a file"));
    }
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        FormatError::syntax(
            &path.display().to_string(),
            line,
            "a byte that is not UTF-8: expected a text (ASCII) file",
        )
    })
}

/// A tract as the formats carry it: its points, mm.
pub type Polyline = Vec<Vector3<f64>>;

/// Reads tracts by extension: `.tck`, `.trk`, `.vtk` (legacy polydata), `.csv` (`tract,x,y,z`).
pub fn read_tracts(path: &Path) -> Result<Vec<Polyline>, FormatError> {
    let shown = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let tracts = match ext.as_str() {
        "tck" => tck::parse(&read_bytes(path)?, &shown)?,
        "trk" => trk::parse(&read_bytes(path)?, &shown)?,
        "vtk" => polydata::parse(&read_text(path)?, &shown)?,
        "csv" => csv_points::parse_tracts(&read_text(path)?, &shown)?,
        _ => {
            return Err(FormatError::syntax(
                &shown,
                0,
                "unknown tract format: expected .tck, .trk, .vtk (legacy polydata) or .csv (tract,x,y,z)",
            ))
        }
    };
    for (i, t) in tracts.iter().enumerate() {
        if let Some(p) = t.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(FormatError::syntax(
                &shown,
                0,
                format!("tract {i} has a point that is not finite ({p:?}): expected finite coordinates in mm"),
            ));
        }
    }
    Ok(tracts)
}

/// Reads points (`x,y,z` rows, mm) from a CSV file.
pub fn read_points(path: &Path) -> Result<Vec<Vector3<f64>>, FormatError> {
    csv_points::parse_points(&read_text(path)?, &path.display().to_string())
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, FormatError> {
    if path.is_dir() {
        return Err(FormatError::io(path, "is a folder, expected a file"));
    }
    std::fs::read(path).map_err(|e| FormatError::io(path, e))
}
