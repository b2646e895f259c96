//! The FE contraction of chapter 4 (§4.3.3, Table 4.2 B) and the deformed fascicles (§4.3.4).
//!
//! - Mesh: the hexahedral grid of the reconstructed solid (muscle and both aponeuroses sharing
//!   interface nodes), as `[fe] element` says: TET4 (the grid's six Kuhn tetrahedra per cell, the
//!   text's 4-node tetrahedra, FEBio's displacement element) or HEX8 three-field (`crate::fem`).
//! - Muscle: uncoupled Blemker material (K, G1, G2, P1, P2, λofl, λ*, σmax of Table 4.2 B), the
//!   fibre of each element the fibre field at its centroid (`FibreField::direction_at`).
//! - Aponeuroses: FEBio 4's uncoupled equivalent of Table 4.2 B's neo-Hookean + fibre mixture:
//!   Mooney-Rivlin `c1 = E/(4(1+ν))`, `c2 = 0`, plus fiber-exp-pow-uncoupled (α, β, ξ), with the
//!   bulk modulus of the neo-Hookean `K = E/(3(1−2ν))`; fibres along the muscle's long axis,
//!   distally directed (`−z` pitched with the muscle).
//! - Boundary conditions: the `ProximalEnd` faces (superficial aponeurosis + muscle) fixed in x, y,
//!   z; the `DistalEnd` faces (deep aponeurosis + muscle, the MTJ) displaced `(0, −a, p)·t` (p mm
//!   proximal = +z, a mm anterior = −y) while the activation ramps `α = t`, t ∈ [0, 1]; a
//!   must-point curve lands steps on t = 0.5 and t = 1.
//! - Convergence: FEBio's displacement and energy criteria plus the residual criterion
//!   `|R1|² ≤ rtol |R0|²` of `[fe] residual_tolerance` (FEBio's default rtol = 0 accepts steps
//!   whose residual has not fallen at all on this model, so without it a "converged" step need
//!   not be an equilibrium), and at the must points t = 0.5 and 1, where the report reads the
//!   states, the tighter `[fe] evaluation_residual_tolerance` (so those states do not depend on
//!   the solver's path through the steps between).
//! - Deformed fascicles: every tract point `X` is located in its reference element (natural
//!   coordinates ξ) and carried to `X + Σ N_a(ξ) u_a` (`crate::fem::locate`).
//! - Deformed 3D pennation (definition iii, §4.3.4): at each end `X` of a tract, with the reference
//!   outward normal `N` of the aponeurosis face there and two unit tangents `T1 ⊥ N`, `T2 = N × T1`,
//!   the points `X`, `X + εT1`, `X + εT2` (ε = 0.5 mm) are carried like tract points to `x0, x1,
//!   x2`; the deformed normal is `n = (x1 − x0) × (x2 − x0)` (the surface patch moves with the
//!   material, so `n ∥ F⁻ᵀN` to first order in ε) and the angle is that of the deformed end tangent
//!   to the plane of `n`.

use super::inputs::{Fe, FeElement};
use super::relaxed::{fibre_field, resolution, RunError, RunResult, RunSpec};
use crate::fem::locate::{Location, PointLocator};
use crate::fem::{
    continue_materials, solve, ContinuationControl, DevMaterial, ElementBlock, ElementKind,
    FemError, FiberExpPow, FixedBc, LoadCurve, Material, Model, MuscleParams, Param, PrescribedBc,
    StepResult,
};
use crate::geometry::mg::{Region, SurfaceLabel};
use crate::mesh::grid::KUHN_TETS;
use crate::ultrasound::{angle_to_plane, end_tangent, FascicleEnd};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Everything an FE run depends on (the cache key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeSpec {
    /// The relaxed model whose mesh, fibre field and tracts are used.
    pub run: RunSpec,
    pub fe: Fe,
    /// The aponeurosis Young's modulus of this run (the sweep of §4.3.7 changes it).
    pub aponeurosis_e_mpa: f64,
    /// Largest time step (t ∈ [0, 1]).
    pub dtmax: f64,
    /// Where the ramp stops (1 = the whole ramp; a sweep that needs only the evaluation state
    /// stops there).
    pub end_time: f64,
}

/// The result of one FE run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeResult {
    pub nodes: usize,
    pub elements: usize,
    /// Last time reached (1 when the solve completed).
    pub reached_time: f64,
    /// The solver's error, when it stopped early.
    pub failure: Option<String>,
    pub steps: usize,
    pub cutbacks: usize,
    /// Elements whose fibre came from the axis fallback (centroid not located in the field).
    pub fibre_fallbacks: usize,
    /// Tract points not located in the mesh (carried with their neighbour's displacement).
    pub unlocated_points: usize,
    /// Deformed complete tracts at the evaluation activation and at t = 1 (empty if not reached).
    pub half: Vec<Vec<[f64; 3]>>,
    pub full: Vec<Vec<[f64; 3]>>,
    /// Deformed muscle-interface vertices (superficial, deep) at the evaluation activation.
    pub half_superficial: Vec<[f64; 3]>,
    pub half_deep: Vec<[f64; 3]>,
    /// Deformed pennation (definition iii, degrees) of each complete tract at the evaluation
    /// activation and at t = 1 (`None` where an end angle could not be formed).
    pub half_pa_deg: Vec<Option<f64>>,
    pub full_pa_deg: Vec<Option<f64>>,
    /// The solved state at the evaluation activation (for the VTK export), when reached.
    pub half_state: Option<Snapshot>,
}

/// A solved state in serialisable form: nodal displacements (mm), element mean Cauchy stress
/// (MPa, row-major 3 × 3) and element mean `J`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub time: f64,
    pub displacements: Vec<[f64; 3]>,
    pub stress: Vec<[f64; 9]>,
    pub j: Vec<f64>,
}

impl Snapshot {
    fn of(step: &crate::fem::StepResult) -> Snapshot {
        Snapshot {
            time: step.time,
            displacements: step.displacements.iter().map(v3).collect(),
            stress: step
                .element_stress
                .iter()
                .map(|m| {
                    let mut a = [0.0; 9];
                    for r in 0..3 {
                        for c in 0..3 {
                            a[3 * r + c] = m[(r, c)];
                        }
                    }
                    a
                })
                .collect(),
            j: step.element_j.clone(),
        }
    }

    /// The snapshot as a solver step (for `fem::write_vtu`); the reference state when `None`.
    pub fn to_step(snapshot: Option<&Snapshot>, model: &Model) -> crate::fem::StepResult {
        let ne = model.element_count();
        let nn = model.nodes.len();
        crate::fem::StepResult {
            step: 0,
            time: snapshot.map_or(0.0, |s| s.time),
            displacements: match snapshot {
                Some(s) => s
                    .displacements
                    .iter()
                    .map(|u| Vector3::new(u[0], u[1], u[2]))
                    .collect(),
                None => vec![Vector3::zeros(); nn],
            },
            element_stress: match snapshot {
                Some(s) => s
                    .stress
                    .iter()
                    .map(|a| nalgebra::Matrix3::from_row_slice(a))
                    .collect(),
                None => vec![nalgebra::Matrix3::zeros(); ne],
            },
            element_j: snapshot.map_or(vec![1.0; ne], |s| s.j.clone()),
            element_deformation: vec![nalgebra::Matrix3::identity(); ne],
            reactions: vec![Vector3::zeros(); nn],
            iterations: 0,
            history: Vec::new(),
        }
    }
}

/// Offset of the surface patch carried to form the deformed normal, mm.
const PATCH_MM: f64 = 0.5;

/// The reference patch `[X, X + εT1, X + εT2]` at a tract end with outward normal `n`.
pub fn patch(x: Vector3<f64>, n: Vector3<f64>) -> [Vector3<f64>; 3] {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = n.cross(&helper).normalize();
    let t2 = n.cross(&t1);
    [x, x + PATCH_MM * t1, x + PATCH_MM * t2]
}

/// The angle (degrees) of the end tangent of `tract` at `end` to the plane through the carried
/// `patch`.
pub fn deformed_end_angle(
    tract: &[Vector3<f64>],
    end: FascicleEnd,
    patch: &[Vector3<f64>],
) -> Option<f64> {
    let normal = (patch[1] - patch[0]).cross(&(patch[2] - patch[0]));
    let t = end_tangent(tract, end).ok()?;
    angle_to_plane(&t, &normal).ok().map(f64::to_degrees)
}

/// Definition iii (the mean of the two end angles, either alone if one is missing).
fn v3(p: &Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// The FE model with the reference vertices of the superficial and deep muscle interfaces.
pub struct Built {
    pub model: Model,
    /// The relaxed model's fibre field (its surface normals give the pennation patches).
    pub field: super::relaxed::Field,
    pub superficial: Vec<Vector3<f64>>,
    pub deep: Vec<Vector3<f64>>,
    /// Muscle elements whose centroid was not located in the fibre field.
    pub fibre_fallbacks: usize,
}

/// Index of the aponeurosis material in the built model (the muscle is 0).
const APONEUROSIS_MATERIAL: usize = 1;

/// The aponeuroses' material with Young's modulus `e` MPa (see the module documentation).
fn aponeurosis_material(a: &super::inputs::AponeurosisMaterial, e: f64) -> Material {
    let nu = a.poisson_ratio;
    Material::Uncoupled {
        k: e / (3.0 * (1.0 - 2.0 * nu)),
        parts: vec![
            DevMaterial::MooneyRivlin {
                c1: e / (4.0 * (1.0 + nu)),
                c2: 0.0,
            },
            DevMaterial::FiberExpPow(FiberExpPow {
                alpha: a.alpha,
                beta: a.beta,
                ksi: a.ksi_mpa,
            }),
        ],
    }
}

/// Builds the FE model (see the module documentation).
pub fn build(spec: &FeSpec) -> Result<Built, RunError> {
    let field = fibre_field(&spec.run)?;
    let solid = &field.solid;
    let mesh = solid.mesh(
        resolution(&spec.run),
        &[Region::Muscle, Region::SuperficialApo, Region::DeepApo],
    );
    let hex = &mesh.hex;
    let axis = (solid.to_global(-Vector3::z()) - solid.to_global(Vector3::zeros())).normalize();
    let mut muscle = (Vec::new(), Vec::new());
    let mut apo = (Vec::new(), Vec::new());
    let mut fallbacks = 0;
    // Each hexahedron as itself (HEX8) or as its six Kuhn tetrahedra (TET4, the grid's own split).
    let cells: Vec<(usize, Vec<usize>)> = hex
        .hexes
        .iter()
        .enumerate()
        .flat_map(|(h, nodes)| match spec.fe.element {
            FeElement::Hex8 => vec![(h, nodes.to_vec())],
            FeElement::Tet4 => KUHN_TETS
                .iter()
                .map(|t| (h, t.iter().map(|&k| nodes[k]).collect()))
                .collect(),
        })
        .collect();
    for (h, conn) in cells {
        if hex.region[h] == Region::Muscle.id() {
            // The fibre at the element's centroid (§4.3.2: each element's nearest field vector).
            let c = conn.iter().map(|&n| hex.nodes[n]).sum::<Vector3<f64>>() / conn.len() as f64;
            let d = field.field.direction_at(c).unwrap_or_else(|| {
                fallbacks += 1;
                axis
            });
            muscle.0.push(conn);
            muscle.1.push(d);
        } else {
            apo.0.push(conn);
            apo.1.push(axis);
        }
    }
    let kind = match spec.fe.element {
        FeElement::Hex8 => ElementKind::Hex8,
        FeElement::Tet4 => ElementKind::Tet4,
    };
    let fe = &spec.fe;
    let m = &fe.muscle;
    let params = MuscleParams {
        g1: m.g1_mpa,
        g2: m.g2_mpa,
        g3: 0.0,
        p1: m.p1,
        p2: m.p2,
        lofl: m.lambda_ofl,
        smax: m.sigma_max_mpa,
        lam_max: m.lambda_star,
        activation: Param {
            value: 1.0,
            curve: Some(0),
        },
    };
    let apo_material = aponeurosis_material(&fe.aponeurosis, spec.aponeurosis_e_mpa);
    let half = fe.evaluation_time();
    let mut points = vec![0.0, half, 1.0];
    points.dedup();
    let mut model = Model {
        nodes: hex.nodes.clone(),
        blocks: vec![
            ElementBlock {
                name: "muscle".into(),
                kind,
                material: 0,
                connectivity: muscle.0,
                fibres: muscle.1,
            },
            ElementBlock {
                name: "aponeuroses".into(),
                kind,
                material: APONEUROSIS_MATERIAL,
                connectivity: apo.0,
                fibres: apo.1,
            },
        ],
        materials: vec![
            Material::Uncoupled {
                k: m.bulk_modulus_mpa,
                parts: vec![DevMaterial::Muscle(params)],
            },
            apo_material,
        ],
        material_names: vec!["muscle".into(), "aponeurosis".into()],
        curves: vec![
            LoadCurve::linear(vec![(0.0, fe.activation_start), (1.0, fe.activation_end)]),
            LoadCurve::linear(points.iter().map(|&t| (t, spec.dtmax)).collect()),
            LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)]),
        ],
        ..Model::default()
    };
    let faces = mesh.labelled_hex_faces(solid);
    let set = |label: SurfaceLabel| -> Vec<usize> {
        let s: BTreeSet<usize> = faces
            .iter()
            .filter(|f| f.label == label)
            .flat_map(|f| f.nodes)
            .collect();
        s.into_iter().collect()
    };
    let proximal = set(SurfaceLabel::ProximalEnd);
    let distal = set(SurfaceLabel::DistalEnd);
    model.fixed.push(FixedBc {
        nodes: proximal.clone(),
        dofs: [true; 3],
    });
    let u = [
        0.0,
        -fe.anterior_displacement_mm,
        fe.proximal_displacement_mm,
    ];
    for (d, value) in u.iter().enumerate() {
        model.prescribed.push(PrescribedBc {
            nodes: distal.clone(),
            dof: d,
            value: Param {
                value: *value,
                curve: Some(2),
            },
        });
    }
    model.node_sets.insert("proximal".into(), proximal);
    model.node_sets.insert("distal".into(), distal);
    model.control.time_steps = (spec.end_time / spec.dtmax).round().max(1.0) as usize;
    model.control.step_size = spec.end_time / model.control.time_steps as f64;
    model.control.dtmax = spec.dtmax;
    model.control.dtmax_curve = Some(1);
    model.control.dtmin = spec.fe.min_time_step;
    model.control.max_retries = spec.fe.max_retries;
    model.control.max_iter = spec.fe.max_iterations;
    model.control.rtol = spec.fe.residual_tolerance;
    model.control.must_point_rtol = spec.fe.evaluation_residual_tolerance;
    model.control.must_point_max_iter = spec.fe.evaluation_max_iterations;
    let grid = &mesh.grid;
    let sup = solid.labelled_points(grid, SurfaceLabel::SuperficialInterface);
    let deep = solid.labelled_points(grid, SurfaceLabel::DeepInterface);
    Ok(Built {
        model,
        field,
        superficial: sup,
        deep,
        fibre_fallbacks: fallbacks,
    })
}

/// The relaxed model's complete tracts, their end patches and the muscle-interface vertices,
/// located in the FE mesh once, so that any solved state carries them (§4.3.4).
struct Carrier<'a> {
    model: &'a Model,
    locator: PointLocator,
    tracts: Vec<Vec<Vector3<f64>>>,
    tract_locs: Vec<Vec<Option<Location>>>,
    /// Reference patches at the origin (first point, superficial) and insertion (last point,
    /// deep) ends, `None` where no surface face is found there.
    patches: Vec<[Option<[Vector3<f64>; 3]>; 2]>,
    patch_locs: Vec<[Option<Vec<Option<Location>>>; 2]>,
    superficial: Vec<Vector3<f64>>,
    superficial_locs: Vec<Option<Location>>,
    deep: Vec<Vector3<f64>>,
    deep_locs: Vec<Option<Location>>,
}

impl<'a> Carrier<'a> {
    fn new(built: &'a Built, relaxed: &RunResult) -> Self {
        let model = &built.model;
        let locator = PointLocator::new(model);
        let locate_all = |pts: &[Vector3<f64>]| {
            pts.iter()
                .map(|p| locator.locate(model, p))
                .collect::<Vec<_>>()
        };
        let tracts = relaxed.complete_polylines();
        let tract_locs: Vec<_> = tracts.iter().map(|t| locate_all(t)).collect();
        let origin = SurfaceLabel::SuperficialInterface.id();
        let insertion = SurfaceLabel::DeepInterface.id();
        let field = &built.field.field;
        let end_patch =
            |x: Vector3<f64>, label: u32| field.surface_normal_at(x, label).map(|n| patch(x, n));
        let patches: Vec<[Option<[Vector3<f64>; 3]>; 2]> = tracts
            .iter()
            .map(|t| {
                [
                    t.first().and_then(|&x| end_patch(x, origin)),
                    t.last().and_then(|&x| end_patch(x, insertion)),
                ]
            })
            .collect();
        let patch_locs = patches
            .iter()
            .map(|[a, b]| [a.map(|p| locate_all(&p)), b.map(|p| locate_all(&p))])
            .collect();
        let superficial_locs = locate_all(&built.superficial);
        let deep_locs = locate_all(&built.deep);
        Carrier {
            model,
            locator,
            tracts,
            tract_locs,
            patches,
            patch_locs,
            superficial: built.superficial.clone(),
            superficial_locs,
            deep: built.deep.clone(),
            deep_locs,
        }
    }

    fn unlocated_points(&self) -> usize {
        self.tract_locs
            .iter()
            .flatten()
            .filter(|l| l.is_none())
            .count()
    }

    /// The points carried by `step` (an unlocated point moves with its located predecessor).
    fn carry(
        &self,
        pts: &[Vector3<f64>],
        locs: &[Option<Location>],
        step: &StepResult,
    ) -> Vec<[f64; 3]> {
        self.locator
            .carry(pts, locs, &step.displacements)
            .iter()
            .map(v3)
            .collect()
    }

    fn deformed_tracts(&self, step: &StepResult) -> Vec<Vec<[f64; 3]>> {
        self.tracts
            .iter()
            .zip(&self.tract_locs)
            .map(|(t, l)| self.carry(t, l, step))
            .collect()
    }

    /// Definition iii of each deformed tract (see the module documentation).
    fn pennation(&self, deformed: &[Vec<[f64; 3]>], step: &StepResult) -> Vec<Option<f64>> {
        deformed
            .iter()
            .zip(self.patches.iter().zip(&self.patch_locs))
            .map(|(t, (p, l))| {
                let t: Vec<Vector3<f64>> =
                    t.iter().map(|q| Vector3::new(q[0], q[1], q[2])).collect();
                let angle = |k: usize, end: FascicleEnd| {
                    let (p, l) = (p[k].as_ref()?, l[k].as_ref()?);
                    if l.iter().any(|l| l.is_none()) {
                        return None;
                    }
                    let carried: Vec<Vector3<f64>> = self
                        .carry(p, l, step)
                        .iter()
                        .map(|q| Vector3::new(q[0], q[1], q[2]))
                        .collect();
                    deformed_end_angle(&t, end, &carried)
                };
                crate::ultrasound::pennation3d::mean_of_ends(
                    angle(1, FascicleEnd::Last),
                    angle(0, FascicleEnd::First),
                )
            })
            .collect()
    }

    /// Records the state at the evaluation activation in `out`.
    fn record_evaluation(&self, step: &StepResult, out: &mut FeResult) {
        out.half = self.deformed_tracts(step);
        out.half_superficial = self.carry(&self.superficial, &self.superficial_locs, step);
        out.half_deep = self.carry(&self.deep, &self.deep_locs, step);
        out.half_pa_deg = self.pennation(&out.half, step);
        out.half_state = Some(Snapshot::of(step));
    }

    /// Records the state at the end of the ramp (t = 1) in `out`.
    fn record_end(&self, step: &StepResult, out: &mut FeResult) {
        out.full = self.deformed_tracts(step);
        out.full_pa_deg = self.pennation(&out.full, step);
    }

    /// An empty result for this model.
    fn result(&self, fibre_fallbacks: usize) -> FeResult {
        FeResult {
            nodes: self.model.nodes.len(),
            elements: self.model.element_count(),
            reached_time: 0.0,
            failure: None,
            steps: 0,
            cutbacks: 0,
            fibre_fallbacks,
            unlocated_points: self.unlocated_points(),
            half: Vec::new(),
            full: Vec::new(),
            half_superficial: Vec::new(),
            half_deep: Vec::new(),
            half_pa_deg: Vec::new(),
            full_pa_deg: Vec::new(),
            half_state: None,
        }
    }
}

/// The solver's error in one line.
fn failure_text(e: FemError) -> String {
    match e {
        FemError::NoConvergence {
            step,
            time,
            dt,
            reason,
            ..
        } => format!("no convergence at step {step}, time {time} (dt {dt}): {reason}"),
        other => other.to_string(),
    }
}

/// Solves the contraction and carries the complete tracts of `relaxed` (which must hold their
/// polylines) to the evaluation activation and to t = 1.
pub fn run(spec: &FeSpec, relaxed: &RunResult) -> Result<FeResult, RunError> {
    run_with(spec, relaxed, &|_| {})
}

/// [`run`], calling `on_evaluation` with the result so far as soon as the state at the
/// evaluation activation is recorded (the rest of the ramp still to solve), so that work which
/// needs only that state can start beside it.
pub fn run_with(
    spec: &FeSpec,
    relaxed: &RunResult,
    on_evaluation: &(dyn Fn(&FeResult) + Sync),
) -> Result<FeResult, RunError> {
    let built = build(spec)?;
    let carrier = Carrier::new(&built, relaxed);
    let mut out = carrier.result(built.fibre_fallbacks);
    let half_t = spec.fe.evaluation_time();
    let mut reached = 0.0;
    let result = solve(&built.model, &mut |step: &StepResult| {
        reached = step.time;
        let at = |t: f64| (step.time - t).abs() < 1e-9;
        if at(half_t) {
            carrier.record_evaluation(step, &mut out);
            out.reached_time = step.time;
            on_evaluation(&out);
        }
        if at(1.0) {
            carrier.record_end(step, &mut out);
        }
    });
    out.reached_time = reached;
    match result {
        Ok(sol) => {
            out.steps = sol.steps;
            out.cutbacks = sol.cutbacks;
        }
        Err(e) => out.failure = Some(failure_text(e)),
    }
    Ok(out)
}

/// Everything a continued run depends on (the cache key): the run whose state at the
/// evaluation activation is continued, and the aponeurosis moduli it is continued through.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContinuedSpec {
    pub base: FeSpec,
    /// The aponeurosis moduli of the chain, MPa, after the base run's own: the last is the
    /// target; the state is continued from the equilibrium at the one before it (the base run's
    /// when the chain has one modulus).
    pub path_e_mpa: Vec<f64>,
    /// First and smallest increment of the blending parameter (`fem::ContinuationControl`).
    pub initial_step: f64,
    pub min_step: f64,
}

impl ContinuedSpec {
    /// The modulus this link of the chain continues to, MPa.
    pub fn target_e_mpa(&self) -> f64 {
        self.path_e_mpa
            .last()
            .copied()
            .unwrap_or(self.base.aponeurosis_e_mpa)
    }

    /// The modulus this link continues from: the previous one of the chain, or the base run's.
    pub fn from_e_mpa(&self) -> f64 {
        match self.path_e_mpa.len() {
            0 | 1 => self.base.aponeurosis_e_mpa,
            n => self.path_e_mpa[n - 2],
        }
    }
}

/// The state at the evaluation activation with the aponeurosis modulus `spec.target_e_mpa()`,
/// continued in the modulus (`fem::continuation`) from `from`: the result of the run
/// `spec.base` for a chain of one modulus, otherwise the continued state of the chain without
/// its last modulus (`spec.from_e_mpa()`); it must hold the evaluation state. The loads and the
/// activation are held there, so the result holds the evaluation state only (`reached_time` is
/// the evaluation activation when the continuation converged, 0 otherwise; `steps` and
/// `cutbacks` count its increments).
pub fn continue_modulus(
    spec: &ContinuedSpec,
    from: &FeResult,
    relaxed: &RunResult,
) -> Result<FeResult, RunError> {
    let built = build(&spec.base)?;
    let carrier = Carrier::new(&built, relaxed);
    let mut out = carrier.result(built.fibre_fallbacks);
    let half_t = spec.base.fe.evaluation_time();
    let Some(start) = from.half_state.as_ref() else {
        out.failure = Some(format!(
            "the state at E = {} MPa it continues from did not reach the evaluation activation",
            spec.from_e_mpa()
        ));
        return Ok(out);
    };
    let start: Vec<Vector3<f64>> = start
        .displacements
        .iter()
        .map(|u| Vector3::new(u[0], u[1], u[2]))
        .collect();
    let aponeurosis = |e: f64| aponeurosis_material(&spec.base.fe.aponeurosis, e);
    // The model with the modulus this link starts from (the base run's for the first link).
    let mut model = built.model.clone();
    model.materials[APONEUROSIS_MATERIAL] = aponeurosis(spec.from_e_mpa());
    let mut target = model.materials.clone();
    target[APONEUROSIS_MATERIAL] = aponeurosis(spec.target_e_mpa());
    let control = ContinuationControl {
        initial_step: spec.initial_step,
        min_step: spec.min_step,
    };
    match continue_materials(&model, half_t, &start, &target, &control) {
        Ok(done) => {
            carrier.record_evaluation(&done.state, &mut out);
            out.reached_time = half_t;
            out.steps = done.steps;
            out.cutbacks = done.cutbacks;
        }
        Err(e) => out.failure = Some(failure_text(e)),
    }
    Ok(out)
}
