//! The contracted state from an FE solution (`fascicle probe --displacement FILE.vtu`, or an FEBio
//! logfile with `--displacement-mesh FILE.feb`): the
//! relaxed tracts and aponeurosis samples carried by the nodal displacements of a solved mesh,
//! as §4.3.4 deforms the fascicles with the FE solution (chapter 4 through `mg_model::contraction`,
//! with the same [`PointLocator`]): each point is located in its reference element (TET4
//! barycentric, HEX8 by Newton on the trilinear map) and moved by the displacement interpolated
//! with the element's shape functions; a point just outside the mesh moves with its nearest
//! located predecessor on the tract. A tract none of whose points lies in the mesh is refused:
//! the file is not the mesh of these tracts.

use super::{check_extent, OwnError, Units};
use crate::fem::locate::PointLocator;
use crate::formats::{self, Polyline};
use nalgebra::Vector3;
use std::path::Path;

/// A solved mesh: reference nodes, cells and nodal displacements, in mm.
pub struct Displacement {
    nodes: Vec<Vector3<f64>>,
    u: Vec<Vector3<f64>>,
    locator: PointLocator,
    file: String,
    /// The logged step and time read (FEBio logfile), for the report.
    pub step: Option<(usize, f64)>,
}

/// What carrying a point set did.
#[derive(Debug, Clone, PartialEq)]
pub struct Carried {
    pub points: Vec<Vector3<f64>>,
    /// Points outside the mesh, moved with a located predecessor (or not moved).
    pub unlocated: usize,
}

impl Displacement {
    /// Reads the solved state: a `.vtu` with point data `displacement`
    /// (`formats::vtu::parse_displacement`), or an FEBio logfile of node data `ux;uy;uz`
    /// (`formats::febio_log`, its last step) with the `.feb` it was solved from as `mesh`;
    /// positions and displacements scaled to mm.
    pub fn read(path: &Path, mesh: Option<&Path>, units: Units) -> Result<Displacement, OwnError> {
        let shown = path.display().to_string();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let (mesh, mut u, step) = match (ext.as_deref(), mesh) {
            (Some("vtu"), None) => {
                let (mesh, u) =
                    formats::vtu::parse_displacement(&formats::read_text(path)?, &shown)?;
                (mesh, u, None)
            }
            (Some("vtk"), None) => {
                let (mesh, u) =
                    formats::vtk_legacy::parse_displacement(&formats::read_text(path)?, &shown)?;
                (mesh, u, None)
            }
            (Some("vtu" | "vtk"), Some(_)) => {
                return Err(OwnError::input(
                    path,
                    "a .vtu / .vtk carries its own mesh: drop --displacement-mesh",
                ))
            }
            (_, Some(feb)) => {
                if feb.extension().map(|e| e.to_ascii_lowercase()) != Some("feb".into()) {
                    return Err(OwnError::input(
                        feb,
                        "--displacement-mesh: expected the .feb the logfile was solved from (its node ids number the logfile's rows)",
                    ));
                }
                let mesh = formats::read_volume_mesh(feb)?;
                let log = formats::febio_log::parse_displacement(
                    &formats::read_text(path)?,
                    &shown,
                    mesh.nodes.len(),
                )?;
                let mut in_cells = vec![false; mesh.nodes.len()];
                mesh.cells
                    .iter()
                    .flat_map(|c| &c.nodes)
                    .for_each(|&n| in_cells[n] = true);
                let mut u = Vec::with_capacity(mesh.nodes.len());
                for (n, v) in log.u.iter().enumerate() {
                    match v {
                        Some(v) => u.push(*v),
                        None if in_cells[n] => {
                            return Err(OwnError::input(
                                path,
                                format!("node {} of the mesh {} has no displacement in the last step: expected node_data for every node of the cells", n + 1, feb.display()),
                            ))
                        }
                        None => u.push(Vector3::zeros()),
                    }
                }
                (mesh, u, Some((log.step, log.time)))
            }
            (_, None) => {
                return Err(OwnError::input(
                    path,
                    "unknown displacement format: expected a .vtu or legacy .vtk unstructured grid with point data 'displacement', or an FEBio logfile of node_data ux;uy;uz with --displacement-mesh FILE.feb",
                ))
            }
        };
        if mesh.cells.is_empty() {
            return Err(OwnError::input(path, "no cells: expected a volume mesh"));
        }
        let scale = units.to_mm();
        let mut nodes = mesh.nodes;
        nodes.iter_mut().for_each(|p| *p *= scale);
        u.iter_mut().for_each(|v| *v *= scale);
        check_extent(path, &nodes, units, "mesh")?;
        let locator = PointLocator::of_cells(
            &nodes,
            mesh.cells.into_iter().map(|c| (c.kind, c.nodes)).collect(),
        );
        Ok(Displacement {
            nodes,
            u,
            locator,
            file: shown,
            step,
        })
    }

    /// `points` carried by the displacement (see the module documentation).
    pub fn carry(&self, points: &[Vector3<f64>]) -> Carried {
        let locations: Vec<_> = points
            .iter()
            .map(|p| self.locator.locate_in(&self.nodes, p))
            .collect();
        Carried {
            points: self.locator.carry(points, &locations, &self.u),
            unlocated: locations.iter().filter(|l| l.is_none()).count(),
        }
    }

    /// Every tract carried; a tract with no point in the mesh is refused with its index.
    pub fn carry_tracts(&self, tracts: &[Polyline]) -> Result<(Vec<Polyline>, usize), OwnError> {
        let mut out = Vec::with_capacity(tracts.len());
        let mut unlocated = 0;
        for (i, t) in tracts.iter().enumerate() {
            let c = self.carry(t);
            if c.unlocated == t.len() {
                return Err(OwnError::Input {
                    file: self.file.clone(),
                    message: format!(
                        "tract {i} has no point inside this mesh (its first at [{:.3}, {:.3}, {:.3}] mm): expected the solved mesh of the relaxed tracts, in the same units",
                        t[0].x, t[0].y, t[0].z
                    ),
                });
            }
            unlocated += c.unlocated;
            out.push(c.points);
        }
        Ok((out, unlocated))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::model::ElementKind;

    /// A unit cube of one HEX8 under the homogeneous stretch u = (0, 0, 0.1 z): a point at
    /// (0.5, 0.5, 0.5) moves to (0.5, 0.5, 0.55); one outside moves with its predecessor.
    #[test]
    fn a_homogeneous_stretch_carries_points_exactly() {
        let nodes: Vec<Vector3<f64>> = crate::mesh::grid::CORNERS
            .iter()
            .map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        let u: Vec<Vector3<f64>> = nodes
            .iter()
            .map(|p| Vector3::new(0.0, 0.0, 0.1 * p.z))
            .collect();
        let locator = PointLocator::of_cells(&nodes, vec![(ElementKind::Hex8, (0..8).collect())]);
        let d = Displacement {
            nodes,
            u,
            locator,
            file: "cube.vtu".into(),
            step: None,
        };
        let c = d.carry(&[Vector3::new(0.5, 0.5, 0.5), Vector3::new(0.5, 0.5, 3.0)]);
        assert!((c.points[0] - Vector3::new(0.5, 0.5, 0.55)).norm() < 1e-12);
        assert!((c.points[1] - Vector3::new(0.5, 0.5, 3.05)).norm() < 1e-12);
        assert_eq!(c.unlocated, 1);
        let far = vec![vec![
            Vector3::new(5.0, 5.0, 5.0),
            Vector3::new(6.0, 5.0, 5.0),
        ]];
        let e = d.carry_tracts(&far).unwrap_err().to_string();
        assert!(
            e.contains("cube.vtu") && e.contains("tract 0 has no point inside"),
            "{e}"
        );
    }
}
