//! The finite-element model as data: nodes, element blocks, materials, boundary conditions,
//! load curves and solver control (§4.3.3). Buildable from code (chapter 4) or read from an FEBio
//! 4.0 `.feb` file (`feb::read_feb`).
//!
//! Time-dependent values are `value · lc(t)` with piecewise-linear (or step) load curves extended
//! constantly beyond their ends, as FEBio's `<load_controller type="loadcurve">`.
use super::material::Material;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// A scalar that may follow a load curve: `value · lc(t)` (or `value` without a curve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Scale.
    pub value: f64,
    /// Index into `Model::curves`.
    pub curve: Option<usize>,
}

impl Param {
    /// A constant.
    pub fn constant(value: f64) -> Self {
        Param { value, curve: None }
    }

    /// `value · lc(t)` with the curves' values at `t` given.
    pub fn at(&self, curve_values: &[f64]) -> f64 {
        match self.curve {
            Some(c) => self.value * curve_values[c],
            None => self.value,
        }
    }
}

/// Interpolation of a load curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear.
    Linear,
    /// Piecewise constant: the value of the last point at or before t.
    Step,
}

/// A load curve: points `(t, value)` sorted by t, extended constantly.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCurve {
    /// The points, sorted by time.
    pub points: Vec<(f64, f64)>,
    /// Interpolation between points.
    pub interpolation: Interpolation,
}

impl LoadCurve {
    /// Piecewise-linear curve.
    pub fn linear(points: Vec<(f64, f64)>) -> Self {
        LoadCurve {
            points,
            interpolation: Interpolation::Linear,
        }
    }

    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        match p.len() {
            0 => 0.0,
            _ if t <= p[0].0 => p[0].1,
            _ if t >= p[p.len() - 1].0 => p[p.len() - 1].1,
            _ => {
                let k = p.partition_point(|q| q.0 <= t);
                let (t0, v0) = p[k - 1];
                let (t1, v1) = p[k];
                match self.interpolation {
                    Interpolation::Step => v0,
                    Interpolation::Linear => v0 + (v1 - v0) * (t - t0) / (t1 - t0),
                }
            }
        }
    }
}

/// Element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Linear tetrahedron, one integration point, displacement only (FEBio's TET4G1).
    Tet4,
    /// Trilinear hexahedron: three-field (mean dilatation) for uncoupled materials, 2×2×2 Gauss.
    Hex8,
}

impl ElementKind {
    /// Nodes per element.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Tet4 => 4,
            ElementKind::Hex8 => 8,
        }
    }

    /// FEBio's name.
    pub fn febio_name(self) -> &'static str {
        match self {
            ElementKind::Tet4 => "tet4",
            ElementKind::Hex8 => "hex8",
        }
    }
}

/// A block of elements of one type and one material.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementBlock {
    /// Name (FEBio part name).
    pub name: String,
    /// Element type.
    pub kind: ElementKind,
    /// Index into `Model::materials`.
    pub material: usize,
    /// Zero-based node indices, `kind.nodes()` per element, FEBio's node order.
    pub connectivity: Vec<Vec<usize>>,
    /// Unit reference fibre direction per element.
    pub fibres: Vec<Vector3<f64>>,
}

/// Zero displacement of some dofs of a node set.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedBc {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// Which of x, y, z are held.
    pub dofs: [bool; 3],
}

/// Prescribed displacement `u_dof = value·lc(t)` on a node set.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedBc {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// 0, 1, 2 for x, y, z.
    pub dof: usize,
    /// The displacement, mm.
    pub value: Param,
}

/// A nodal force `value · lc(t)` (N) on every node of a set.
#[derive(Debug, Clone, PartialEq)]
pub struct NodalLoad {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// Force vector scale, N.
    pub force: Vector3<f64>,
    /// Load curve index.
    pub curve: Option<usize>,
}

/// Time stepping and Newton control (FEBio's Control section).
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Number of steps (end time = `time_steps · step_size`).
    pub time_steps: usize,
    /// Initial step size.
    pub step_size: f64,
    /// Smallest step before the solve is declared failed.
    pub dtmin: f64,
    /// Largest step; with `dtmax_curve` a must-point curve.
    pub dtmax: f64,
    /// Optional must-point load curve: steps land on its points and `dtmax = lc(t)`.
    pub dtmax_curve: Option<usize>,
    /// Desired Newton iterations per step (step grows when fewer are needed).
    pub opt_iter: usize,
    /// Retries (cut-backs) of one step before failing.
    pub max_retries: usize,
    /// Cut-back factor on a failed step.
    pub cutback: f64,
    /// Relative displacement tolerance (FEBio dtol), 0 = off.
    pub dtol: f64,
    /// Relative energy tolerance (FEBio etol), 0 = off.
    pub etol: f64,
    /// Relative residual tolerance (FEBio rtol), 0 = off.
    pub rtol: f64,
    /// Absolute squared-residual floor for convergence (FEBio min_residual).
    pub min_residual: f64,
    /// Line-search tolerance (FEBio lstol), 0 = off.
    pub lstol: f64,
    /// Most Newton iterations in one attempt of a step.
    pub max_iter: usize,
    /// Extra Newton iterations after FEBio's criteria are met (tightens the answer).
    pub polish_iter: usize,
    /// Pseudo-time viscous regularisation η (0 = off, FEBio's path); see `solver`.
    pub viscosity: f64,
}

impl Default for Control {
    fn default() -> Self {
        Control {
            time_steps: 10,
            step_size: 0.1,
            dtmin: 1e-4,
            dtmax: 0.1,
            dtmax_curve: None,
            opt_iter: 10,
            max_retries: 5,
            cutback: 0.5,
            dtol: 1e-3,
            etol: 1e-2,
            rtol: 0.0,
            min_residual: 1e-20,
            lstol: 0.9,
            max_iter: 30,
            polish_iter: 1,
            viscosity: 0.0,
        }
    }
}

/// A complete quasi-static problem.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    /// Reference node positions, mm.
    pub nodes: Vec<Vector3<f64>>,
    /// Element blocks; global element numbering runs through the blocks in order.
    pub blocks: Vec<ElementBlock>,
    /// Materials referenced by the blocks.
    pub materials: Vec<Material>,
    /// Material names (FEBio `name`), parallel to `materials`.
    pub material_names: Vec<String>,
    /// Named node sets (zero-based indices).
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named element sets (zero-based global element indices).
    pub element_sets: BTreeMap<String, Vec<usize>>,
    /// Zero-displacement conditions.
    pub fixed: Vec<FixedBc>,
    /// Prescribed displacements.
    pub prescribed: Vec<PrescribedBc>,
    /// Nodal forces.
    pub loads: Vec<NodalLoad>,
    /// Load curves.
    pub curves: Vec<LoadCurve>,
    /// Solver control.
    pub control: Control,
}

impl Model {
    /// Number of elements over all blocks.
    pub fn element_count(&self) -> usize {
        self.blocks.iter().map(|b| b.connectivity.len()).sum()
    }

    /// Values of all load curves at time `t`.
    pub fn curve_values(&self, t: f64) -> Vec<f64> {
        self.curves.iter().map(|c| c.value(t)).collect()
    }

    /// End time `time_steps · step_size`.
    pub fn end_time(&self) -> f64 {
        self.control.time_steps as f64 * self.control.step_size
    }
}
