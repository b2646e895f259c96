//! A volume mesh from an FEBio 4 `.feb` file: its `<Nodes>`, its `<Elements>` parts (TET4 and
//! HEX8; each part is a region) and its `<Surface>`s (tri3 and quad4 facets), read by the FE
//! core's reader (`crate::fem::read_feb`), so a file `fascicle fem` refuses is refused here with the
//! same message.

use super::{Cell, FormatError, VolumeMesh};
use std::path::Path;

/// Reads the mesh of a `.feb` file.
pub fn read(path: &Path) -> Result<VolumeMesh, FormatError> {
    let shown = path.display().to_string();
    let feb = crate::fem::read_feb(path).map_err(|e| match e {
        // The FE reader's place and words, as a format error (the file and line said once).
        crate::fem::FemError::Input {
            file,
            line,
            tag,
            message,
        } => FormatError::syntax(&file, line, format!("<{tag}>: {message}")),
        crate::fem::FemError::Io { path, message } => FormatError::Io {
            file: path,
            message,
        },
        other => FormatError::syntax(&shown, 0, other.to_string()),
    })?;
    let mut mesh = VolumeMesh {
        nodes: feb.model.nodes.clone(),
        ..VolumeMesh::default()
    };
    for block in &feb.model.blocks {
        let region = mesh.region_index(&block.name);
        for c in &block.connectivity {
            mesh.cells.push(Cell {
                kind: block.kind,
                nodes: c.clone(),
                region,
            });
        }
    }
    for (name, facets) in feb.surfaces {
        if let Some(f) = facets.iter().find(|f| f.len() != 3 && f.len() != 4) {
            return Err(FormatError::syntax(
                &shown,
                0,
                format!(
                    "surface '{name}' has a {}-node facet: expected tri3 or quad4 facets (first-order)",
                    f.len()
                ),
            ));
        }
        mesh.surfaces.insert(name, facets);
    }
    Ok(mesh)
}
