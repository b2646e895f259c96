//! A pennate slab of muscle between two aponeuroses: the robustness problem of the issue and a
//! stand-in for chapter 4's MG model (§4.3.3).
//!
//! A block `width × thickness × length` (x, y, z; mm) meshed by `block::block_mesh`: the bottom
//! `aponeurosis_cells` element layers (y = 0, anterior, deep side) are the deep aponeurosis, the
//! top ones (y = thickness, superficial side) the superficial aponeurosis, the rest muscle with
//! fibres `(0, sin θ, cos θ)` (pennation θ to the aponeuroses). As §4.3.3: the proximal end
//! (z = length) of the superficial aponeurosis and the muscle is fixed; the distal end (z = 0) of
//! the deep aponeurosis and the muscle is displaced by `distal_displacement` (21.1 mm proximal,
//! 4.1 mm anterior) while the activation ramps 0 → 1 with it over t ∈ [0, 1]. A must-point curve
//! makes the steps land on t = 0.5 and t = 1 (the states chapter 4 reads).
use super::block::block_mesh;
use super::material::{CoupledMaterial, FiberExpPow, Material};
use super::model::{ElementBlock, ElementKind, FixedBc, LoadCurve, Model, Param, PrescribedBc};
use super::muscle::MuscleParams;
use super::DevMaterial;
use nalgebra::Vector3;

/// Geometry, mesh and loading of the slab.
#[derive(Debug, Clone, PartialEq)]
pub struct SlabParams {
    /// Width (x), thickness (y), length (z), mm.
    pub size_mm: Vector3<f64>,
    /// Cells in x, y, z.
    pub cells: [usize; 3],
    /// Element type.
    pub kind: ElementKind,
    /// Element layers of each aponeurosis.
    pub aponeurosis_cells: usize,
    /// Pennation angle θ, radians.
    pub pennation_rad: f64,
    /// Muscle parameters (the activation is set to follow the ramp).
    pub muscle: MuscleParams,
    /// Muscle bulk modulus K, MPa.
    pub muscle_k: f64,
    /// Aponeurosis material.
    pub aponeurosis: Material,
    /// Displacement of the distal end at t = 1, mm.
    pub distal_displacement: Vector3<f64>,
    /// Largest step.
    pub dtmax: f64,
}

impl Default for SlabParams {
    fn default() -> Self {
        SlabParams {
            size_mm: Vector3::new(40.0, 20.0, 120.0),
            cells: [2, 6, 12],
            kind: ElementKind::Hex8,
            aponeurosis_cells: 1,
            pennation_rad: 20f64.to_radians(),
            muscle: MuscleParams::dissertation(),
            muscle_k: 10.0,
            aponeurosis: Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(1000.0, 0.0),
                    CoupledMaterial::FiberExpPow {
                        fiber: FiberExpPow {
                            alpha: 0.0,
                            beta: 2.5,
                            ksi: 50.0,
                        },
                        lam0: 1.0,
                    },
                ],
            },
            distal_displacement: Vector3::new(0.0, -4.1, 21.1),
            dtmax: 0.05,
        }
    }
}

/// Builds the slab model. Blocks: 0 muscle, 1 deep aponeurosis, 2 superficial aponeurosis. Node
/// sets: `proximal` (fixed), `distal` (displaced).
pub fn pennate_slab(p: &SlabParams) -> Model {
    let [nx, ny, _] = p.cells;
    let mesh = block_mesh(p.cells, p.size_mm, p.kind);
    let per_cell = match p.kind {
        ElementKind::Tet4 => 6,
        ElementKind::Hex8 => 1,
    };
    let apo = p.aponeurosis_cells.min(ny / 2);
    let mut conn: [Vec<Vec<usize>>; 3] = Default::default();
    for (e, c) in mesh.elements.iter().enumerate() {
        let j = (e / per_cell / nx) % ny;
        let b = if j < apo {
            1
        } else if j >= ny - apo {
            2
        } else {
            0
        };
        conn[b].push(c.clone());
    }
    let fibre = Vector3::new(0.0, p.pennation_rad.sin(), p.pennation_rad.cos());
    let names = ["muscle", "deep_aponeurosis", "superficial_aponeurosis"];
    let blocks = conn
        .into_iter()
        .enumerate()
        .map(|(b, c)| ElementBlock {
            name: names[b].into(),
            kind: p.kind,
            material: b.min(1),
            fibres: vec![if b == 0 { fibre } else { Vector3::z() }; c.len()],
            connectivity: c,
        })
        .collect();
    let muscle = MuscleParams {
        activation: Param {
            value: 1.0,
            curve: Some(0),
        },
        ..p.muscle.clone()
    };
    let mut model = Model {
        nodes: mesh.nodes.clone(),
        blocks,
        materials: vec![
            Material::Uncoupled {
                k: p.muscle_k,
                parts: vec![DevMaterial::Muscle(muscle)],
            },
            p.aponeurosis.clone(),
        ],
        material_names: vec!["muscle".into(), "aponeurosis".into()],
        curves: vec![
            LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)]),
            LoadCurve::linear(vec![(0.0, p.dtmax), (0.5, p.dtmax), (1.0, p.dtmax)]),
        ],
        ..Model::default()
    };
    let dy = p.size_mm.y / ny as f64;
    let (t, l) = (p.size_mm.y, p.size_mm.z);
    let proximal: Vec<usize> = mesh
        .nodes_on(2, l)
        .into_iter()
        .filter(|&n| mesh.nodes[n].y >= apo as f64 * dy - 1e-9 * t)
        .collect();
    let distal: Vec<usize> = mesh
        .nodes_on(2, 0.0)
        .into_iter()
        .filter(|&n| mesh.nodes[n].y <= t - apo as f64 * dy + 1e-9 * t)
        .collect();
    model.fixed.push(FixedBc {
        nodes: proximal.clone(),
        dofs: [true; 3],
    });
    for d in 0..3 {
        model.prescribed.push(PrescribedBc {
            nodes: distal.clone(),
            dof: d,
            value: Param {
                value: p.distal_displacement[d],
                curve: Some(0),
            },
        });
    }
    model.node_sets.insert("proximal".into(), proximal);
    model.node_sets.insert("distal".into(), distal);
    model.control.time_steps = (1.0 / p.dtmax).round().max(1.0) as usize;
    model.control.step_size = 1.0 / model.control.time_steps as f64;
    model.control.dtmax = p.dtmax;
    model.control.dtmax_curve = Some(1);
    model.control.dtmin = 1e-4;
    model.control.max_retries = 8;
    model
}
