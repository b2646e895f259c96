//! `fascicle fibres`: the fibre field of §3.3.3 / §4.3.2 on a user's mesh, by any formulation of
//! `crate::flow` (uniform flux, the 1 / 0 potential, or the Stokes flow), written as a `.vtu`
//! for ParaView and `fascicle tracts`, an FEBio `.feb` whose muscle material reads the field as a
//! per-element fibre map, and a JSON summary.
//!
//! A cell's fibre is the field's direction in its tetrahedron, as it is (TET4), or the volume-weighted mean
//! of the directions in its 24 tetrahedra, normalised (HEX8). The `.feb` carries the passive
//! muscle of Table 4.2 B (`fem::MuscleParams::dissertation`, activation 0, K = 10 MPa) and holds
//! the origin surface's nodes fixed, with no load: it runs as it is (to zero displacement) and is
//! the place to put a study's own material, boundary conditions and loads.

use super::{LabelledMesh, OwnError, INSERTION_LABEL, ORIGIN_LABEL};
use crate::fem::model::{Control, ElementBlock, FixedBc, Model};
use crate::fem::{DevMaterial, Material, MuscleParams};
use crate::flow::{solve_field, FieldSettings, Formulation, SolvedField};
use crate::formats::vtu::FieldFile;
use crate::formats::{Cell, VolumeMesh};
use nalgebra::Vector3;
use std::path::Path;

/// The CG tolerance of the potentials (the MG model's `laplace_tolerance`).
pub const TOLERANCE: f64 = 1e-10;
/// The Brinkman friction of the Stokes formulation (the chapters' `stokes_friction`).
pub const STOKES_FRICTION: f64 = 1e-6;

/// A solved field on a user's mesh.
#[derive(Debug, Clone)]
pub struct FibreRun {
    pub labelled: LabelledMesh,
    pub solved: SolvedField,
    /// Unit fibre per cell of the volume mesh.
    pub cell_fibres: Vec<Vector3<f64>>,
}

/// Solves the field of `formulation` on `labelled` (read from `file`): origin potential 1,
/// insertion 0 where the formulation uses values.
pub fn solve(
    labelled: LabelledMesh,
    formulation: Formulation,
    file: &Path,
) -> Result<FibreRun, OwnError> {
    let settings = FieldSettings {
        formulation,
        tolerance: TOLERANCE,
        origin_potential: 1.0,
        insertion_potential: 0.0,
        stokes_friction: STOKES_FRICTION,
    };
    let mesh = &labelled.split.mesh;
    let solved =
        solve_field(mesh, &[ORIGIN_LABEL], &[INSERTION_LABEL], &settings).map_err(|e| {
            let message = format!("the {} field: {e}", formulation.key());
            if matches!(e, crate::flow::FlowError::UnbalancedPart { .. }) {
                OwnError::input(
                    file,
                    format!(
                        "{message} (a part of the mesh touches only one of '{}' and '{}')",
                        labelled.origin, labelled.insertion
                    ),
                )
            } else {
                OwnError::Failed {
                    file: file.display().to_string(),
                    message,
                }
            }
        })?;
    let directions = solved.field.element_directions();
    let mut sums = vec![Vector3::zeros(); labelled.volume.cells.len()];
    let mut first_tet = vec![usize::MAX; labelled.volume.cells.len()];
    for (t, &cell) in labelled.split.parent.iter().enumerate() {
        sums[cell] += mesh.tet_volume(t) * directions[t];
        first_tet[cell] = first_tet[cell].min(t);
    }
    // A TET4 cell's fibre is its tetrahedron's direction as it is (bit for bit: the chapters'
    // tracts are reproduced from the file exactly).
    let cell_fibres = labelled
        .volume
        .cells
        .iter()
        .zip(&sums)
        .enumerate()
        .map(|(c, (cell, s))| match cell.kind {
            crate::fem::model::ElementKind::Tet4 => directions[first_tet[c]],
            crate::fem::model::ElementKind::Hex8 => {
                s.try_normalize(0.0).unwrap_or_else(Vector3::zeros)
            }
        })
        .collect();
    Ok(FibreRun {
        labelled,
        solved,
        cell_fibres,
    })
}

impl FibreRun {
    /// The mesh with its cells in positive orientation.
    fn oriented(&self) -> VolumeMesh {
        let v = &self.labelled.volume;
        VolumeMesh {
            nodes: v.nodes.clone(),
            cells: v
                .cells
                .iter()
                .zip(&self.labelled.split.cells)
                .map(|(c, nodes)| Cell {
                    kind: c.kind,
                    nodes: nodes.clone(),
                    region: c.region,
                })
                .collect(),
            regions: v.regions.clone(),
            surfaces: Default::default(),
        }
    }

    /// The field as the `.vtu` carries it: the mesh's own nodes and cells, the cell fibres, and
    /// the potential and direction at the mesh's own nodes.
    pub fn field_file(&self) -> FieldFile {
        let n = self.labelled.volume.nodes.len();
        FieldFile {
            mesh: self.oriented(),
            fibre: self.cell_fibres.clone(),
            potential: Some(self.solved.field.phi()[..n].to_vec()),
            direction: Some(self.solved.field.node_directions()[..n].to_vec()),
        }
    }

    /// The FEBio model: one part per region and element kind, the passive Table 4.2 B muscle
    /// with the fibre map, the origin's nodes fixed.
    pub fn model(&self) -> Model {
        let mesh = self.oriented();
        let mut blocks: Vec<ElementBlock> = Vec::new();
        let mut key: Vec<(usize, crate::fem::model::ElementKind)> = Vec::new();
        for (c, cell) in mesh.cells.iter().enumerate() {
            let k = (cell.region, cell.kind);
            let b = match key.iter().position(|x| *x == k) {
                Some(b) => b,
                None => {
                    key.push(k);
                    blocks.push(ElementBlock {
                        name: String::new(),
                        kind: cell.kind,
                        material: 0,
                        connectivity: Vec::new(),
                        fibres: Vec::new(),
                    });
                    blocks.len() - 1
                }
            };
            blocks[b].connectivity.push(cell.nodes.clone());
            blocks[b].fibres.push(self.cell_fibres[c]);
        }
        for (b, (region, kind)) in blocks.iter_mut().zip(&key) {
            let name: String = mesh.regions[*region]
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            let mixed = key.iter().filter(|k| k.0 == *region).count() > 1;
            b.name = if mixed {
                format!("{name}_{}", kind.febio_name())
            } else {
                name
            };
        }
        let mut origin_nodes: Vec<usize> = self.labelled.volume.surfaces[&self.labelled.origin]
            .iter()
            .flatten()
            .copied()
            .collect();
        origin_nodes.sort_unstable();
        origin_nodes.dedup();
        Model {
            nodes: mesh.nodes.clone(),
            blocks,
            materials: vec![Material::Uncoupled {
                k: 10.0,
                parts: vec![DevMaterial::Muscle(MuscleParams::dissertation())],
            }],
            material_names: vec!["muscle".to_string()],
            fixed: vec![FixedBc {
                nodes: origin_nodes,
                dofs: [true; 3],
            }],
            control: Control {
                time_steps: 1,
                step_size: 1.0,
                dtmax: 1.0,
                ..Control::default()
            },
            ..Model::default()
        }
    }

    /// A JSON summary: the mesh, the surfaces, the solve and the fibres.
    pub fn summary_json(&self, file: &Path) -> String {
        let m = &self.labelled.split.mesh;
        let area = |label| m.surface_area(label);
        let mean = self.cell_fibres.iter().sum::<Vector3<f64>>() / self.cell_fibres.len() as f64;
        let value = serde_json::json!({
            "mesh": file.display().to_string(),
            "nodes": self.labelled.volume.nodes.len(),
            "cells": self.labelled.volume.cells.len(),
            "regions": self.labelled.volume.regions,
            "tetrahedra": m.tets.len(),
            "cells_reoriented": self.labelled.split.reoriented,
            "volume_mm3": m.volume(),
            "origin": { "surface": self.labelled.origin, "area_mm2": area(ORIGIN_LABEL) },
            "insertion": { "surface": self.labelled.insertion, "area_mm2": area(INSERTION_LABEL) },
            "formulation": self.solved.formulation.key(),
            "iterations": self.solved.iterations,
            "relative_residual": self.solved.relative_residual,
            "inflow": self.solved.inflow,
            "outflow": self.solved.outflow,
            "mean_cell_fibre": [mean.x, mean.y, mean.z],
            "cells_without_direction": self.cell_fibres.iter().filter(|f| f.norm() == 0.0).count(),
        });
        serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
    }
}
