//! A volume mesh from an FEBio 4 `.feb` file: its `<Nodes>`, its `<Elements>` parts (TET4 and
//! HEX8; each part is a region) and its `<Surface>`s (tri3 and quad4 facets), read by the FE
//! core's reader (`crate::fem::read_feb`), so a file `fascicle fem` refuses is refused here with the
//! same message.

use super::{Cell, FormatError, VolumeMesh};
use std::path::Path;

/// Reads the mesh of a `.feb` file.
pub fn read(path: &Path) -> Result<VolumeMesh, FormatError> {
    let shown = path.display().to_string();
    let feb = crate::fem::read_feb(path).map_err(|e| same_place(&shown, &e.to_string()))?;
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

/// The FE reader's message as a format error at the same file and line (its text already starts
/// `file:line:`, which is not repeated).
fn same_place(file: &str, message: &str) -> FormatError {
    let rest = message
        .strip_prefix(file)
        .and_then(|r| r.strip_prefix(':'))
        .unwrap_or(message);
    let (line, text) = match rest.split_once(':') {
        Some((n, text)) if n.trim().parse::<usize>().is_ok() => {
            (n.trim().parse().unwrap_or(0), text.trim_start())
        }
        _ => (0, rest.trim_start()),
    };
    FormatError::syntax(file, line, text)
}
