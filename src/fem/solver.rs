//! Newton–Raphson load stepping for quasi-static equilibrium, with FEBio's convergence norms
//! (§4.3.3).
//!
//! Unknowns are the free dofs `u_f`; prescribed dofs follow `u_p = value·lc(t)`, zero-displacement
//! dofs (and those of nodes no element uses) are removed. At a new time the first iteration is the linearised predictor
//! `K_ff Δu = f_ext − f_int − K_fp Δu_p`; then `K_ff Δu = R = f_ext − f_int` with the consistent
//! tangent, each update scaled by a line search on `r(s) = Δu·R(u + sΔu)` (secant steps until
//! `|r(s)| ≤ lstol |r(0)|`). Where the stiffness is not positive definite (Cholesky fails and LU
//! solves; active muscle on the descending limb of its force–length curve softens), the
//! predictor is the previous step's increment scaled to the new step instead of the linearised
//! one, which an almost singular stiffness would blow up.
//!
//! Indefinite stiffness (active stress ≫ shear modulus): when the direction from `LBLᵀ`/LU is not
//! one of descent (`Δu·R ≤ 0`) or the line search collapses (`s < 0.5`, `|r(s)| > lstol |r(0)|`,
//! `|R|²` not halved), the iteration takes the modified Newton direction `Δu = M⁻¹ R`,
//! `M = P L |B| Lᵀ Pᵀ`: the symmetric indefinite factorisation `K = P L B Lᵀ Pᵀ` the Newton
//! direction came from, with the eigenvalues of each 1×1 / 2×2 block of `B` replaced by their
//! absolute values (Cheng & Higham 1998; no second factorisation). `M` is positive definite, so
//! `Δu` descends the potential energy, and along the directions of negative curvature of `K` it
//! goes downhill at the curvature's own scale instead of being damped. Where that factorisation
//! failed its accuracy check (the Newton direction then came from LU), or the modified step is
//! far too long (near-zero eigenvalues: its line search ends below s = 10⁻³), the damped Newton
//! (Levenberg–Marquardt) direction `(K + μ D) Δu = R`, `D = diag|K_ii|`, with the smallest
//! `μ ≥ μ_min` that makes Cholesky succeed, is taken instead (`μ_min` falls tenfold after a full
//! step and rises tenfold otherwise). Both line searches bracket the root of
//! `r(s) = Δu·R(u + sΔu)` on `[0, 1]` (Illinois rule), with residual-only trials after the first.
//! Measured on chapter 4's calibrated contraction (`examples/mg_fe_study.rs g=0.2 rtol=1e-3`,
//! 2-core machine): 98.7 s with the damped Newton direction alone, 41-48 s with the modified one
//! first (199 Newton iterations, no cut-back). Positive definite iterations are untouched
//! (FEBio's path). Two economies leave the path as it is (the same directions and forces, to
//! the bit): after an indefinite stiffness the next is factorised by `LBLᵀ` first, Cholesky only
//! if `B` has no negative eigenvalue (`SparseSystem::solve_with`; in the calibrated run 63 of 79
//! failed Cholesky attempts, ≈ 47 ms each, are skipped, for 16 `LBLᵀ` factorisations, ≈ 99 ms
//! each, that find the stiffness positive definite again), and the search along an indefinite
//! Newton direction, which is usually discarded for the modified one (74 of 79 there), assembles
//! residuals only (123 fewer stiffness assemblies, ≈ 26 ms each, for 160 more residuals, ≈ 9 ms);
//! a trial returned without its stiffness gets it before the next direction.
//!
//! Pseudo-transient continuation (opt-in, `Control::viscosity` = η > 0; beyond FEBio, labelled):
//! every iteration takes the viscously regularised direction `(K + μ_k D) Δu = R`, `D = diag|K_ii|`,
//! with the pseudo-time step growing as the residual falls, `μ_k = η |R_k| / |R_0|` (switched
//! evolution relaxation), raised tenfold until Cholesky succeeds, and the bracketing line search.
//! The regularisation enters only the matrix, never the residual, so it vanishes at convergence
//! (`μ_k → 0`, the converged state is an equilibrium of the unregularised problem); it is the
//! implicit pseudo-time integration of `η D u̇ = R(u)` relaxed to zero within each step, for
//! stiffnesses that are nearly singular and indefinite away from equilibrium (active stress ≫
//! shear modulus). The convergence criteria are FEBio's, below, plus (unless `rtol` is set) the
//! residual criterion `|R1|² ≤ 10⁻³ |R0|²`: damped steps are short and would otherwise pass the
//! displacement and energy criteria before the residual falls.
//!
//! Convergence (FEBio FESolidSolver2): with `R0`, `Δu0` of the first iteration and `s, Δu, R1`
//! of the current one,
//! - residual `|R1|² ≤ rtol |R0|²`,
//! - displacement `s²|Δu|² ≤ dtol² |U|²` (`U` the total free displacement),
//! - energy `s|Δu·R1| ≤ etol |Δu0·R0|`,
//!
//! each active when its tolerance is positive, or `|R1|² < min_residual`. `polish_iter` extra
//! iterations then tighten the answer (full Newton converges quadratically, so this costs little).
//!
//! Must points (beyond FEBio, opt-in): with `Control::must_point_rtol` set, an attempt that ends
//! on a point of the must-point curve uses that residual criterion (and up to
//! `must_point_max_iter` iterations), so the states results are read at are equilibria to a
//! tighter tolerance than the path between them.
//!
//! Step control: `dt` starts at `step_size`, is capped by `dtmax` (or a must-point curve whose
//! points the steps land on), grows when a step needed fewer than `opt_iter` iterations (FEBio's
//! rule `dt += (dtmax − dt)·min(0.2, √(opt/n) − 1)`), and is cut by `cutback` when an attempt
//! diverges, exceeds `max_iter`, meets a singular stiffness or inverts an element (`J ≤ 0`).
//! After `max_retries` cut-backs of one step, or below `dtmin`, the solve stops with
//! [`FemError::NoConvergence`] holding the step, time and residual history. A first step whose
//! every allowed attempt inverts elements at its first full update stops at once, with their
//! count and place, as FEBio's run does (`first_step`).
use super::element::{is_inverted, MAX_NODES};
use super::material::Rounding;
use super::model::{ElementKind, Model};
use super::sparse::{Factorisation, SparseSystem};
use super::{Algorithm, FemError, Material};
use assembly::Layout;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

mod assembly;
mod first_step;
mod quasi_newton;
mod stepper;

/// Most Newton iterations one run of [`solve`] may take over all its steps and retries, so that
/// no input spins forever: ten per step of the largest `time_steps` a file may ask for
/// (`feb::checks::MAX_TIME_STEPS`). Chapter 4's contraction takes about 500; a one-element
/// model takes about 40 µs an iteration (40 s for the bound), a 10⁴-dof model 0.1-0.4 s.
pub const MAX_RUN_ITERATIONS: usize = 1_000_000;

/// Floor of the modified Newton direction's eigenvalues, relative to the largest
/// ([`SparseSystem::solve_modified`]).
const MODIFIED_FLOOR: f64 = 1e-8;

/// The residual criterion `|R1|² ≤ VISCOUS_RTOL |R0|²` required with viscous regularisation.
pub const VISCOUS_RTOL: f64 = 1e-3;

/// One Newton iteration's norms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Iteration number within the step attempt: 0 is the predictor (its `R0` and `Δu0`, before
    /// the update), k ≥ 1 the state after the k-th update.
    pub iteration: usize,
    /// `|R|²` (after the update for k ≥ 1).
    pub residual_norm2: f64,
    /// `s²|Δu|²`.
    pub increment_norm2: f64,
    /// `s|Δu·R|`.
    pub energy: f64,
    /// Line-search factor s.
    pub line_search: f64,
    /// Whether the stiffness that gave this iteration's direction was not positive definite
    /// (solved by LBLᵀ or LU instead of Cholesky): a sign of instability near this state.
    pub indefinite: bool,
}

/// A converged step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// Step number (0 = initial state).
    pub step: usize,
    /// Time reached.
    pub time: f64,
    /// Nodal displacements, mm.
    pub displacements: Vec<Vector3<f64>>,
    /// Element Cauchy stress (mean over integration points), MPa.
    pub element_stress: Vec<Matrix3<f64>>,
    /// Element mean `J`.
    pub element_j: Vec<f64>,
    /// Element mean deformation gradient `F` (the deformed fibre is `F a0`, its stretch `|F a0|`).
    pub element_deformation: Vec<Matrix3<f64>>,
    /// Nodal reactions as FEBio reports them: internal force on prescribed dofs, 0 elsewhere, N.
    pub reactions: Vec<Vector3<f64>>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Residual history of the converged attempt.
    pub history: Vec<IterationRecord>,
}

/// Summary of a finished solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Converged steps (without the initial state).
    pub steps: usize,
    /// Final nodal displacements.
    pub displacements: Vec<Vector3<f64>>,
    /// L2 norm of the final displacement over the free dofs (FEBio's `-task=test` value).
    pub norm: f64,
    /// Cut-backs taken.
    pub cutbacks: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Dof {
    Free(usize),
    Fixed,
    Prescribed(usize),
}

struct Elem {
    kind: ElementKind,
    material: usize,
    nodes: Vec<usize>,
    fibre: Vector3<f64>,
}

pub(super) struct Assembled {
    values: Vec<f64>,
    /// Diagonal of `K_ff`.
    diag: Vec<f64>,
    f_int: Vec<f64>,
    predictor: Vec<f64>,
    stress: Vec<Matrix3<f64>>,
    deformation: Vec<Matrix3<f64>>,
    j: Vec<f64>,
}

/// The predictor's system ([`Problem::predictor`]).
struct Predictor {
    /// External forces at the new time (all dofs).
    f_ext: Vec<f64>,
    /// Prescribed displacements at the new time (all dofs; zero on the others).
    up_new: Vec<f64>,
    /// Assembly at the converged state, with the predictor `K_fp Δu_p`.
    a0: Assembled,
    /// Right-hand side over the free dofs.
    r0: Vec<f64>,
}

pub(super) enum Failure {
    /// An element inverted: the Jacobian found and, where the assembly found it, the element
    /// (zero-based global index).
    Inverted(f64, Option<usize>),
    Diverged(String),
}

impl Failure {
    /// Why the attempt failed, in words.
    pub(super) fn reason(self) -> String {
        match self {
            Failure::Inverted(j, Some(e)) => {
                format!("element {} inverted (J = {j:.3e})", e + 1)
            }
            Failure::Inverted(_, None) => "the trial steps inverted an element".into(),
            Failure::Diverged(m) => m,
        }
    }
}

/// The solver's fixed data: dof map, elements, sparsity pattern, and the materials the elements
/// use (the model's, unless a continuation in material parameters replaces them).
pub(super) struct Problem<'m> {
    model: &'m Model,
    materials: Vec<Material>,
    dofs: Vec<Dof>,
    n_eq: usize,
    elems: Vec<Elem>,
    system: Option<SparseSystem>,
    /// Where each element's forces and stiffness values go in an assembly.
    layout: Layout,
    /// Smallest shift tried by the damped direction (set per iteration by the viscous
    /// continuation; adapted by the Levenberg–Marquardt fallback of the modified direction).
    damping: f64,
    /// The shift of the last damped direction (where its search starts next time).
    last_shift: Option<f64>,
    last_factorisation: Factorisation,
    /// Negative pivots of the last `LDLᵀ` ([`Factorisation::Ldlt`]).
    last_negative_pivots: usize,
    /// The kinematics' rounding: FEBio's for FEBio's algorithm, fascicle's own for the robust
    /// path.
    rounding: Rounding,
}

/// The equation of each of `e`'s degrees of freedom under the dof map `dofs` (x, y, z of node 0,
/// then node 1, ...; `None` where prescribed or fixed): the first `3 × nodes` entries.
fn equations(dofs: &[Dof], e: &Elem) -> [Option<usize>; 3 * MAX_NODES] {
    let mut v = [None; 3 * MAX_NODES];
    for (a, &n) in e.nodes.iter().enumerate() {
        for d in 0..3 {
            v[3 * a + d] = match dofs[3 * n + d] {
                Dof::Free(q) => Some(q),
                _ => None,
            };
        }
    }
    v
}

impl<'m> Problem<'m> {
    pub(super) fn new(model: &'m Model) -> Result<Self, FemError> {
        let nn = model.nodes.len();
        let bad = |what: &str, i: usize| {
            FemError::Model(format!(
                "{what} refers to node {i}, but the model has {nn} nodes"
            ))
        };
        let mut dofs = vec![None; 3 * nn];
        for bc in &model.fixed {
            for &n in &bc.nodes {
                if n >= nn {
                    return Err(bad("a zero-displacement condition", n));
                }
                for d in 0..3 {
                    if bc.dofs[d] {
                        dofs[3 * n + d] = Some(Dof::Fixed);
                    }
                }
            }
        }
        for (k, bc) in model.prescribed.iter().enumerate() {
            if bc.dof > 2 {
                return Err(FemError::Model(format!(
                    "prescribed displacement {k} has dof {}, expected 0..2",
                    bc.dof
                )));
            }
            for &n in &bc.nodes {
                if n >= nn {
                    return Err(bad("a prescribed displacement", n));
                }
                if dofs[3 * n + bc.dof] == Some(Dof::Fixed) {
                    return Err(FemError::Model(format!(
                        "node {} dof {} is both fixed and prescribed",
                        n + 1,
                        bc.dof
                    )));
                }
                dofs[3 * n + bc.dof] = Some(Dof::Prescribed(k));
            }
        }
        for l in &model.loads {
            if let Some(&n) = l.nodes.iter().find(|&&n| n >= nn) {
                return Err(bad("a nodal load", n));
            }
        }
        // Nodes that no element uses carry no stiffness: hold them (their dofs would make K singular).
        let mut used = vec![false; nn];
        for b in &model.blocks {
            for c in &b.connectivity {
                for &n in c {
                    if n < nn {
                        used[n] = true;
                    }
                }
            }
        }
        for (n, u) in used.iter().enumerate() {
            for d in 0..3 {
                if !u && dofs[3 * n + d].is_none() {
                    dofs[3 * n + d] = Some(Dof::Fixed);
                }
            }
        }
        let mut n_eq = 0;
        let dofs: Vec<Dof> = dofs
            .into_iter()
            .map(|d| {
                d.unwrap_or_else(|| {
                    n_eq += 1;
                    Dof::Free(n_eq - 1)
                })
            })
            .collect();
        let mut elems = Vec::new();
        for b in &model.blocks {
            if b.material >= model.materials.len() {
                return Err(FemError::Model(format!(
                    "block {} uses material {} of {}",
                    b.name,
                    b.material,
                    model.materials.len()
                )));
            }
            if b.fibres.len() != b.connectivity.len() {
                return Err(FemError::Model(format!(
                    "block {}: {} fibres for {} elements",
                    b.name,
                    b.fibres.len(),
                    b.connectivity.len()
                )));
            }
            for (c, f) in b.connectivity.iter().zip(&b.fibres) {
                if c.len() != b.kind.nodes() {
                    return Err(FemError::Model(format!(
                        "block {}: element with {} nodes, expected {}",
                        b.name,
                        c.len(),
                        b.kind.nodes()
                    )));
                }
                if let Some(&n) = c.iter().find(|&&n| n >= nn) {
                    return Err(bad("an element", n));
                }
                let norm = f.norm();
                let fibre = if norm > 0.0 { f / norm } else { Vector3::x() };
                elems.push(Elem {
                    kind: b.kind,
                    material: b.material,
                    nodes: c.clone(),
                    fibre,
                });
            }
        }
        let layout = Layout::new(&elems, nn, |e| equations(&dofs, e));
        let mut p = Problem {
            model,
            materials: model.materials.clone(),
            dofs,
            n_eq,
            elems,
            system: None,
            layout,
            damping: 1e-4,
            last_shift: None,
            last_factorisation: Factorisation::Llt,
            last_negative_pivots: 0,
            rounding: match model.control.algorithm {
                Algorithm::Febio(_) => Rounding::Febio,
                Algorithm::Robust => Rounding::Plain,
            },
        };
        if n_eq > 0 {
            let mut entries = Vec::with_capacity(p.layout.element_entries() + n_eq);
            for e in &p.elems {
                let eqs = p.element_eqs(e);
                let eqs = &eqs[..3 * e.nodes.len()];
                for &ri in eqs {
                    if let Some(r) = ri {
                        for &ci in eqs {
                            if let Some(c) = ci {
                                entries.push((r, c));
                            }
                        }
                    }
                }
            }
            // Diagonal entries after the element ones: zero normally, the shift of a damped
            // Newton direction where the stiffness is not positive definite.
            debug_assert_eq!(entries.len(), p.layout.element_entries());
            entries.extend((0..n_eq).map(|q| (q, q)));
            p.system = Some(SparseSystem::new(n_eq, &entries).map_err(FemError::LinearSolve)?);
        }
        Ok(p)
    }

    /// The equation of each of `e`'s degrees of freedom ([`equations`]).
    fn element_eqs(&self, e: &Elem) -> [Option<usize>; 3 * MAX_NODES] {
        equations(&self.dofs, e)
    }

    /// The current positions of the nodes of `e` at the displacements `u`.
    fn current_positions(&self, e: &Elem, u: &[f64]) -> Vec<Vector3<f64>> {
        e.nodes
            .iter()
            .map(|&n| self.model.nodes[n] + Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]))
            .collect()
    }

    /// Whether some element is inverted at `u` ([`is_inverted`]).
    fn any_inverted(&self, u: &[f64]) -> bool {
        self.elems
            .par_iter()
            .any(|e| is_inverted(e.kind, &self.element_positions(e, u).1[..e.nodes.len()]))
    }

    /// Internal forces, stiffness values (pattern order), predictor `K_fp Δu_p` and element stress.
    fn assemble(&self, u: &[f64], du_p: Option<&[f64]>, t: f64) -> Result<Assembled, Failure> {
        self.assemble_with(u, du_p, t, true)
    }

    fn external(&self, t: f64) -> Vec<f64> {
        let cv = self.model.curve_values(t);
        let mut f = vec![0.0; 3 * self.model.nodes.len()];
        for l in &self.model.loads {
            let s = l.curve.map_or(1.0, |c| cv[c]);
            for &n in &l.nodes {
                for d in 0..3 {
                    f[3 * n + d] += l.force[d] * s;
                }
            }
        }
        f
    }

    /// Replaces the materials the elements use (same count and order as the model's).
    pub(super) fn set_materials(&mut self, materials: Vec<Material>) {
        debug_assert_eq!(materials.len(), self.materials.len());
        self.materials = materials;
    }

    pub(super) fn prescribed_values(&self, t: f64) -> Vec<f64> {
        let cv = self.model.curve_values(t);
        let mut u = vec![0.0; 3 * self.model.nodes.len()];
        for (g, d) in self.dofs.iter().enumerate() {
            if let Dof::Prescribed(k) = d {
                u[g] = self.model.prescribed[*k].value.at(&cv);
            }
        }
        u
    }

    fn residual(&self, f_ext: &[f64], a: &Assembled) -> Vec<f64> {
        let mut r = vec![0.0; self.n_eq];
        for (g, d) in self.dofs.iter().enumerate() {
            if let Dof::Free(q) = d {
                r[*q] = f_ext[g] - a.f_int[g];
            }
        }
        r
    }

    fn add_free(&self, u: &mut [f64], du: &[f64], s: f64) {
        for (g, d) in self.dofs.iter().enumerate() {
            if let Dof::Free(q) = d {
                u[g] += s * du[*q];
            }
        }
    }

    fn free_norm2(&self, u: &[f64]) -> f64 {
        self.dofs
            .iter()
            .enumerate()
            .filter(|(_, d)| matches!(d, Dof::Free(_)))
            .map(|(g, _)| u[g] * u[g])
            .sum()
    }

    /// Whether the last factorised stiffness was not positive definite.
    fn indefinite(&self) -> bool {
        match self.last_factorisation {
            Factorisation::Llt => false,
            Factorisation::Ldlt => self.last_negative_pivots > 0,
            Factorisation::Lblt | Factorisation::Lu => true,
        }
    }

    /// `K x = R`; after an indefinite stiffness (an accepted `LBLᵀ`) the next is expected to be
    /// indefinite too, and `LBLᵀ` is tried before Cholesky ([`SparseSystem::solve_with`]).
    fn linear_solve(&mut self, values: &[f64], rhs: &[f64]) -> Result<Vec<f64>, Failure> {
        self.fill(values)?;
        self.linear_solve_filled(rhs)
    }

    /// The stiffness `values` (pattern order) summed into the system's matrix.
    fn fill(&mut self, values: &[f64]) -> Result<(), Failure> {
        match self.system.as_mut() {
            Some(sys) => sys.fill_values(values).map_err(Failure::Diverged),
            None => Ok(()),
        }
    }

    /// [`Problem::linear_solve`] of the stiffness last filled into the system.
    fn linear_solve_filled(&mut self, rhs: &[f64]) -> Result<Vec<f64>, Failure> {
        let indefinite_first = self.last_factorisation == Factorisation::Lblt;
        match self.system.as_mut() {
            Some(sys) => sys
                .solve_with_filled(rhs, indefinite_first)
                .map(|(x, f)| {
                    self.last_factorisation = f;
                    x
                })
                .map_err(Failure::Diverged),
            None => Ok(Vec::new()),
        }
    }

    /// The control of an attempt at time `t`: at a must point, with `must_point_rtol` set, that
    /// residual criterion and at least `must_point_max_iter` iterations.
    fn control_at(&self, t: f64) -> super::Control {
        let mut c = self.model.control.clone();
        if c.must_point_rtol > 0.0 && self.model.on_must_point(t) {
            c.rtol = c.must_point_rtol;
            c.max_iter = c.max_iter.max(c.must_point_max_iter);
        }
        c
    }

    /// The linearised predictor's system at the converged state `u` for the new time `t`:
    /// `K_ff Δu = f_ext − f_int − K_fp Δu_p`, `Δu_p` the prescribed dofs' change to `t`.
    fn predictor(&self, u: &[f64], t: f64) -> Result<Predictor, Failure> {
        let f_ext = self.external(t);
        let up_new = self.prescribed_values(t);
        let du_p: Vec<f64> = self
            .dofs
            .iter()
            .enumerate()
            .map(|(g, d)| {
                if matches!(d, Dof::Prescribed(_)) {
                    up_new[g] - u[g]
                } else {
                    0.0
                }
            })
            .collect();
        // Predictor at the old configuration.
        let a0 = self.assemble(u, Some(&du_p), t)?;
        let r0: Vec<f64> = self
            .residual(&f_ext, &a0)
            .iter()
            .zip(&a0.predictor)
            .map(|(r, p)| r - p)
            .collect();
        Ok(Predictor {
            f_ext,
            up_new,
            a0,
            r0,
        })
    }

    /// Newton iterations to reach time `t` from the converged state `u`.
    /// `extrapolation`: the last converged step's increment scaled to this step, used as the
    /// predictor when the linearised one meets an indefinite stiffness.
    pub(super) fn newton(
        &mut self,
        u: &mut [f64],
        t: f64,
        extrapolation: Option<&[f64]>,
        history: &mut Vec<IterationRecord>,
    ) -> Result<Assembled, Failure> {
        let c = self.control_at(t);
        let path = &self.model.control;
        let (path_rtol, path_max_iter) = (path.rtol, path.max_iter);
        let Predictor {
            f_ext,
            up_new,
            a0,
            r0,
        } = self.predictor(u, t)?;
        for (g, d) in self.dofs.iter().enumerate() {
            if matches!(d, Dof::Prescribed(_)) {
                u[g] = up_new[g];
            }
        }
        if self.n_eq == 0 {
            return self.assemble(u, None, t);
        }
        let norm_ri = dot(&r0, &r0);
        let mut du = self.linear_solve(&a0.values, &r0)?;
        if self.last_factorisation != Factorisation::Llt {
            if let Some(ex) = extrapolation {
                for (g, d) in self.dofs.iter().enumerate() {
                    if let Dof::Free(q) = d {
                        du[*q] = ex[g];
                    }
                }
            }
        }
        let norm_ei = dot(&du, &r0).abs();
        history.push(IterationRecord {
            iteration: 0,
            residual_norm2: norm_ri,
            increment_norm2: dot(&du, &du),
            energy: norm_ei,
            line_search: 0.0,
            indefinite: self.last_factorisation != Factorisation::Llt,
        });
        let mut r_ref = r0;
        let mut state = a0;
        let mut polish = 0;
        let mut converged = false;
        for iter in 0..=c.max_iter {
            // Line search along du from the current u.
            let base = u.to_vec();
            let indefinite = self.last_factorisation != Factorisation::Llt;
            let mut r_start = dot(&du, &r_ref);
            if c.viscosity > 0.0 {
                // Pseudo-transient continuation: (K + μ_k D) Δu = R with the pseudo-time step
                // growing as the residual falls (μ_k = η |R_k|/|R_0|, SER), so μ_k → 0 and the
                // converged state is the unregularised equilibrium.
                let mu =
                    c.viscosity * (dot(&r_ref, &r_ref) / norm_ri.max(f64::MIN_POSITIVE)).sqrt();
                self.damping = mu.clamp(1e-10, 1e3);
                du = self
                    .damped_direction(&state, &r_ref)
                    .ok_or_else(|| Failure::Diverged("no positive definite shift".into()))?;
                r_start = dot(&du, &r_ref);
            }
            // Where the stiffness is indefinite the search along the Newton direction usually
            // stalls and is discarded for the modified direction: its trials are residuals only.
            let mut search = if c.viscosity > 0.0 {
                self.bracketing_line_search(u, &du, r_start, &f_ext, t, &c)
            } else {
                self.line_search(u, &du, r_start, &f_ext, t, &c, !indefinite)
            };
            // An indefinite stiffness can give a direction that is not one of descent or along
            // which the line search stalls: then take the modified Newton direction instead.
            let stalled = match &search {
                Ok((s, _, r1, met)) => {
                    r_start <= 0.0 || (!met && *s < 0.5 && dot(r1, r1) > 0.5 * dot(&r_ref, &r_ref))
                }
                Err(_) => true,
            };
            if indefinite && stalled && c.viscosity <= 0.0 {
                let mut collapsed = true;
                if let Some(modified) = self.modified_direction(&r_ref) {
                    u.copy_from_slice(&base);
                    du = modified;
                    r_start = dot(&du, &r_ref);
                    search = self.bracketing_line_search(u, &du, r_start, &f_ext, t, &c);
                    // Near-zero eigenvalues can make the modified step far too long: its line
                    // search had to halve it ten times (s < 10⁻³) before no element inverted, or
                    // every trial inverts one.
                    collapsed = match &search {
                        Ok((s, _, _, met)) => r_start <= 0.0 || (!met && *s < 1e-3),
                        Err(_) => true,
                    };
                }
                // Then (or without a usable factor) the damped Newton (Levenberg–Marquardt)
                // direction.
                if collapsed {
                    if let Some(damped) = self.damped_direction(&state, &r_ref) {
                        u.copy_from_slice(&base);
                        du = damped;
                        r_start = dot(&du, &r_ref);
                        search = self.bracketing_line_search(u, &du, r_start, &f_ext, t, &c);
                        // More damping after a short step, less after a full one.
                        match &search {
                            Ok((s, ..)) if *s >= 0.999 => {
                                self.damping = (self.damping * 0.1).max(1e-6)
                            }
                            _ => self.damping = (self.damping * 10.0).min(1e3),
                        }
                    }
                }
            }
            let (s, a1, r1, _) = search?;
            let norm_r1 = dot(&r1, &r1);
            let norm_u = s * s * dot(&du, &du);
            let norm_big_u = self.free_norm2(u);
            let norm_e1 = s * dot(&du, &r1).abs();
            history.push(IterationRecord {
                iteration: iter + 1,
                residual_norm2: norm_r1,
                increment_norm2: norm_u,
                energy: norm_e1,
                line_search: s,
                indefinite: self.last_factorisation != Factorisation::Llt,
            });
            if !norm_r1.is_finite() {
                return Err(Failure::Diverged("residual is not finite".into()));
            }
            // Damped steps are short and can pass the displacement and energy criteria while the
            // residual has not fallen: with viscosity the residual criterion is required too.
            let rtol = if c.rtol <= 0.0 && c.viscosity > 0.0 {
                VISCOUS_RTOL
            } else {
                c.rtol
            };
            let ok_r = rtol <= 0.0 || norm_r1 <= rtol * norm_ri;
            let ok_d = c.dtol <= 0.0 || norm_u <= c.dtol * c.dtol * norm_big_u;
            let ok_e = c.etol <= 0.0 || norm_e1 <= c.etol * norm_ei;
            let ok_path = path_rtol <= 0.0 || norm_r1 <= path_rtol * norm_ri;
            if !converged
                && iter + 1 >= path_max_iter
                && c.max_iter > path_max_iter
                && !(ok_path && ok_d && ok_e)
            {
                return Err(Failure::Diverged(format!(
                    "the path's criteria not met in {path_max_iter} iterations (of {} for the \
                     must point's tighter residual criterion)",
                    c.max_iter
                )));
            }
            if converged || (ok_r && ok_d && ok_e) || norm_r1 < c.min_residual {
                converged = true;
                if polish >= c.polish_iter || norm_r1 < c.min_residual {
                    return Ok(a1);
                }
                polish += 1;
            }
            // The trial the search returned may be a residual only: its stiffness, for the next
            // direction (and the damped one, from `state`).
            let a1 = self.with_stiffness(u, a1, t)?;
            if c.viscosity <= 0.0 {
                du = self.linear_solve(&a1.values, &r1)?;
            }
            r_ref = r1;
            state = a1;
        }
        Err(Failure::Diverged(format!(
            "no convergence in {} iterations; {}",
            c.max_iter,
            self.worst_place(&r_ref, &state)
        )))
    }

    /// Where an attempt that did not converge is worst: the node with the largest out-of-balance
    /// force `|R|` (free dofs) and, of the elements around it, the one with the smallest `J`.
    fn worst_place(&self, r: &[f64], a: &Assembled) -> String {
        let mut node_r = vec![0.0f64; self.dofs.len() / 3];
        for (g, d) in self.dofs.iter().enumerate() {
            if let Dof::Free(eq) = d {
                node_r[g / 3] += r[*eq] * r[*eq];
            }
        }
        let Some((node, r2)) = node_r.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1)) else {
            return "no free node".into();
        };
        let element = self
            .elems
            .iter()
            .enumerate()
            .filter(|(_, e)| e.nodes.contains(&node))
            .filter_map(|(k, _)| a.j.get(k).map(|j| (k, *j)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match element {
            Some((k, j)) => format!(
                "the worst place: node {} (|R| = {:.3e}), element {} around it with J = {j:.4}",
                node + 1,
                r2.sqrt(),
                k + 1
            ),
            None => format!(
                "the worst place: node {} (|R| = {:.3e})",
                node + 1,
                r2.sqrt()
            ),
        }
    }

    /// The modified Newton direction `Δu = M⁻¹ R`, `M = P L |B| Lᵀ Pᵀ` from the symmetric
    /// indefinite factorisation `K = P L B Lᵀ Pᵀ` the last Newton direction came from, with the
    /// eigenvalues of `B`'s blocks replaced by their absolute values
    /// ([`SparseSystem::resolve_modified`], no new factorisation): a descent direction of the
    /// potential energy that follows the negative curvature of `K` instead of damping it. `None`
    /// unless that direction came from an accepted `LBLᵀ` factorisation: one that failed its
    /// accuracy check (pivoting within supernodes only, the Newton direction then came from LU)
    /// gives no useful `M`.
    fn modified_direction(&mut self, rhs: &[f64]) -> Option<Vec<f64>> {
        if self.last_factorisation != Factorisation::Lblt {
            return None;
        }
        let sys = self.system.as_mut()?;
        sys.resolve_modified(rhs, MODIFIED_FLOOR).map(|(x, _)| x)
    }

    /// The damped direction `(K + μ D) Δu = R` (pseudo-transient continuation, and the fallback
    /// of the modified Newton direction), `D = diag(|K_ii|)`, with the smallest
    /// shift of the ladder `μ_k = μ_min·10^k` (`μ_min` the adapted [`Problem::damping`],
    /// `μ_k ≤ 10⁴`) for which the shifted stiffness is positive definite (Cholesky succeeds): a
    /// descent direction of the potential energy. `None` if no shift works.
    ///
    /// Positive definiteness is monotone in μ (`D` is positive), so the smallest such shift is
    /// found by a walk on the ladder from the shift that worked last time (down while the next
    /// lower one still factorises, up while the current one does not): the same shift, and the
    /// same direction, as a scan upward from `μ_min`, with fewer failed factorisations when the
    /// needed shift stays put between iterations.
    fn damped_direction(&mut self, a: &Assembled, rhs: &[f64]) -> Option<Vec<f64>> {
        let found = self.last_factorisation;
        let big = a.diag.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let mut ladder = Vec::new();
        let mut mu = self.damping;
        while mu <= 1e4 * (1.0 + 1e-9) {
            ladder.push(mu);
            mu *= 10.0;
        }
        let mut values = a.values.clone();
        let mut attempt = |mu: f64| -> Option<Vec<f64>> {
            for (q, d) in a.diag.iter().enumerate() {
                values[self.layout.element_entries() + q] = mu * d.abs().max(1e-12 * big);
            }
            match self.system.as_mut().map(|s| s.solve_spd(&values, rhs)) {
                Some(Ok(Some(du))) => Some(du),
                _ => None,
            }
        };
        // Start at the rung of the last shift that worked (the lowest rung without one).
        let mut k = self
            .last_shift
            .and_then(|m| ladder.iter().position(|&l| l >= m * (1.0 - 1e-9)))
            .unwrap_or(0);
        let mut best: Option<(usize, Vec<f64>)> = None;
        let mut climbing = false;
        while k < ladder.len() {
            match attempt(ladder[k]) {
                Some(du) => {
                    best = Some((k, du));
                    if k == 0 || climbing {
                        break;
                    }
                    k -= 1;
                }
                None if best.is_some() => break,
                None => {
                    climbing = true;
                    k += 1;
                }
            }
        }
        self.last_factorisation = found;
        let (k, du) = best?;
        self.last_shift = Some(ladder[k]);
        Some(du)
    }

    /// `a`, assembled at `u`, with its stiffness: `a` itself if it has one, else `u` assembled
    /// again (a line-search trial assembled as a residual only).
    fn with_stiffness(&self, u: &[f64], a: Assembled, t: f64) -> Result<Assembled, Failure> {
        if a.values.is_empty() {
            self.assemble(u, None, t)
        } else {
            Ok(a)
        }
    }

    /// Line search for a descent direction (`r(0) > 0`): the full step if `r(1) ≥ 0` (the energy
    /// still falls there) or `|r(1)| ≤ lstol r(0)`; otherwise the root of `r(s)` in the bracket
    /// `[0, 1]` by the Illinois (modified regula falsi) rule, at most 8 evaluations, stopping when
    /// `|r(s)| ≤ lstol r(0)`. Inverted elements halve the trial step. The trials after the first
    /// are residuals only ([`Problem::with_stiffness`] completes the one returned when needed).
    fn bracketing_line_search(
        &self,
        u: &mut [f64],
        du: &[f64],
        r0: f64,
        f_ext: &[f64],
        t: f64,
        c: &super::Control,
    ) -> Result<(f64, Assembled, Vec<f64>, bool), Failure> {
        let base = u.to_vec();
        let tol = if c.lstol > 0.0 { c.lstol } else { 0.9 };
        let eval =
            |u: &mut [f64], s: f64, full: bool| -> Result<(Assembled, Vec<f64>, f64), Failure> {
                u.copy_from_slice(&base);
                self.add_free(u, du, s);
                if !full && self.any_inverted(u) {
                    return Err(Failure::Inverted(0.0, None));
                }
                let a = self.assemble_with(u, None, t, full)?;
                let r = self.residual(f_ext, &a);
                let rs = dot(du, &r);
                Ok((a, r, rs))
            };
        let mut hi = 1.0;
        let mut last = None;
        for k in 0..10 {
            match eval(u, hi, k == 0) {
                Ok(v) => {
                    last = Some(v);
                    break;
                }
                Err(Failure::Inverted(..)) => hi *= 0.5,
                Err(e) => return Err(e),
            }
        }
        let Some((mut a, mut r, mut r_hi)) = last else {
            u.copy_from_slice(&base);
            return Err(Failure::Inverted(0.0, None));
        };
        if r_hi >= 0.0 || r_hi.abs() <= tol * r0 {
            return Ok((hi, a, r, true));
        }
        let (mut lo, mut r_lo) = (0.0, r0);
        let mut s = hi;
        let mut side = 0i8;
        for _ in 0..8 {
            s = (lo * r_hi - hi * r_lo) / (r_hi - r_lo);
            let (a_s, r_s, rs) = eval(u, s, false)?;
            a = a_s;
            r = r_s;
            if rs.abs() <= tol * r0 {
                return Ok((s, a, r, true));
            }
            if rs > 0.0 {
                lo = s;
                r_lo = rs;
                if side == 1 {
                    r_hi *= 0.5;
                }
                side = 1;
            } else {
                hi = s;
                r_hi = rs;
                if side == -1 {
                    r_lo *= 0.5;
                }
                side = -1;
            }
        }
        Ok((s, a, r, false))
    }

    /// FEBio's line search: the full step, then at most one secant step (`s ∈ [0.01, 1]`) if
    /// `|r(1)| > lstol r(0)`; inverted elements halve the trial step (at most five times). The
    /// trials assemble the stiffness only if `with_stiffness` (otherwise residuals only,
    /// [`Problem::with_stiffness`] completes the one returned when needed).
    #[allow(clippy::too_many_arguments)]
    fn line_search(
        &self,
        u: &mut [f64],
        du: &[f64],
        r0: f64,
        f_ext: &[f64],
        t: f64,
        c: &super::Control,
        with_stiffness: bool,
    ) -> Result<(f64, Assembled, Vec<f64>, bool), Failure> {
        let base = u.to_vec();
        let mut s = 1.0;
        let mut halvings = 0;
        let mut best: Option<(f64, Assembled, Vec<f64>)> = None;
        for _ in 0..8 {
            u.copy_from_slice(&base);
            self.add_free(u, du, s);
            match self.assemble_with(u, None, t, with_stiffness) {
                Err(Failure::Inverted(j, e)) => {
                    halvings += 1;
                    if halvings > 5 {
                        u.copy_from_slice(&base);
                        return Err(Failure::Inverted(j, e));
                    }
                    s *= 0.5;
                    continue;
                }
                Err(e) => return Err(e),
                Ok(a) => {
                    let r = self.residual(f_ext, &a);
                    let r1 = dot(du, &r);
                    let met = c.lstol <= 0.0 || r1.abs() <= c.lstol * r0.abs();
                    if met || best.is_some() {
                        return Ok((s, a, r, met));
                    }
                    // One secant step of the line search, s ∈ [0.01, 1].
                    let a_sec = r0 - r1;
                    let s_new = if a_sec != 0.0 {
                        (s * r0 / a_sec).clamp(0.01, 1.0)
                    } else {
                        s
                    };
                    best = Some((s, a, r));
                    if (s_new - s).abs() < 1e-3 {
                        let (s, a, r) = best.take().expect("stored");
                        return Ok((s, a, r, false));
                    }
                    s = s_new;
                }
            }
        }
        u.copy_from_slice(&base);
        Err(Failure::Inverted(0.0, None))
    }

    pub(super) fn step_result(
        &self,
        step: usize,
        time: f64,
        u: &[f64],
        a: &Assembled,
        history: Vec<IterationRecord>,
    ) -> StepResult {
        let nn = self.model.nodes.len();
        let displacements = (0..nn)
            .map(|n| Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]))
            .collect();
        let reactions = (0..nn)
            .map(|n| {
                Vector3::from_fn(|d, _| match self.dofs[3 * n + d] {
                    Dof::Prescribed(_) => a.f_int[3 * n + d],
                    _ => 0.0,
                })
            })
            .collect();
        StepResult {
            step,
            time,
            displacements,
            element_stress: a.stress.clone(),
            element_j: a.j.clone(),
            element_deformation: a.deformation.clone(),
            reactions,
            iterations: history.len().saturating_sub(1),
            history,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The linearised system at one state, for benchmarks and diagnostics: the stiffness `K_ff` on
/// its fixed pattern and the residual `R_f = f_ext − f_int` over the free dofs.
pub struct Linearization {
    /// Pattern and reusable factorisations.
    pub system: SparseSystem,
    /// Stiffness values in pattern order.
    pub values: Vec<f64>,
    /// Residual over the free dofs.
    pub residual: Vec<f64>,
}

/// Assembles `K_ff` and `R_f` at nodal displacements `u` and time `t` (one assembly, no solve).
pub fn linearize(model: &Model, u: &[Vector3<f64>], t: f64) -> Result<Linearization, FemError> {
    let p = Problem::new(model)?;
    let flat: Vec<f64> = u.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    if flat.len() != 3 * model.nodes.len() {
        return Err(FemError::Model(format!(
            "{} displacements for {} nodes",
            u.len(),
            model.nodes.len()
        )));
    }
    let a = p
        .assemble(&flat, None, t)
        .map_err(|f| FemError::Model(f.reason()))?;
    let residual = p.residual(&p.external(t), &a);
    let system = p
        .system
        .ok_or_else(|| FemError::Model("the model has no free dofs".into()))?;
    Ok(Linearization {
        system,
        values: a.values,
        residual,
    })
}

/// Solves the quasi-static problem, calling `on_step` with the initial state (step 0, zero
/// stress and `J = 1`, as FEBio logs it) and every converged step.
pub fn solve(model: &Model, on_step: &mut impl FnMut(&StepResult)) -> Result<Solution, FemError> {
    let mut p = Problem::new(model)?;
    let c = &model.control;
    if c.step_size <= 0.0 || c.time_steps == 0 {
        return Err(FemError::Model(
            "control needs time_steps > 0 and step_size > 0".into(),
        ));
    }
    let nn = model.nodes.len();
    let ne = model.element_count();
    let mut u = vec![0.0; 3 * nn];
    on_step(&StepResult {
        step: 0,
        time: 0.0,
        displacements: vec![Vector3::zeros(); nn],
        element_stress: vec![Matrix3::zeros(); ne],
        element_j: vec![1.0; ne],
        element_deformation: vec![Matrix3::identity(); ne],
        reactions: vec![Vector3::zeros(); nn],
        iterations: 0,
        history: Vec::new(),
    });
    let (steps, cutbacks) = match c.algorithm {
        Algorithm::Robust => robust_steps(&mut p, &mut u, on_step)?,
        Algorithm::Febio(q) => stepper::febio_steps(&mut p, &mut u, &q, on_step)?,
    };
    let norm = p.free_norm2(&u).sqrt();
    Ok(Solution {
        steps,
        displacements: (0..nn)
            .map(|n| Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]))
            .collect(),
        norm,
        cutbacks,
    })
}

/// Steps `model` from the undeformed state `u` to its end time with the robust Newton and its
/// step control (module comment), calling `on_step` with every converged step; the steps and
/// cut-backs taken.
fn robust_steps(
    p: &mut Problem,
    u: &mut Vec<f64>,
    on_step: &mut impl FnMut(&StepResult),
) -> Result<(usize, usize), FemError> {
    let model = p.model;
    let c = &model.control;
    let t_end = model.end_time();
    let eps = 1e-10 * t_end.max(1.0);
    let must_points = model.must_points();
    let (mut t, mut dt, mut step, mut retries, mut cutbacks) =
        (0.0, c.step_size, 0usize, 0usize, 0usize);
    let mut last_increment: Option<(Vec<f64>, f64)> = None;
    let mut run_iterations = 0usize;
    while t < t_end - eps {
        let dtmax = match c.dtmax_curve {
            Some(k) => model.curves[k].value(t),
            None => c.dtmax,
        };
        let mut h = if !c.time_stepper {
            c.step_size
        } else if dtmax > 0.0 {
            dt.min(dtmax)
        } else {
            dt
        };
        if t + h > t_end - eps {
            h = t_end - t;
        }
        if let Some(&m) = must_points.iter().find(|&&m| m > t + eps) {
            if t + h > m - eps {
                h = m - t;
            }
        }
        let saved = u.clone();
        let mut history = Vec::new();
        let extrapolation: Option<Vec<f64>> = last_increment
            .as_ref()
            .map(|(d, h_prev)| d.iter().map(|x| x * h / h_prev).collect());
        if step == 0 && retries == 0 && c.viscosity <= 0.0 {
            // Every attempt the time stepper may make at the first step, largest first.
            let mut dts = vec![h];
            while c.time_stepper && dts.len() <= c.max_retries {
                let next = dts[dts.len() - 1] * c.cutback;
                if next < c.dtmin * (1.0 - 1e-9) {
                    break;
                }
                dts.push(next);
            }
            if let Some(f) = p.first_step_inverts(u, &dts) {
                let last = f.attempts[f.attempts.len() - 1].0;
                return Err(FemError::NoConvergence {
                    step: 1,
                    time: t + last,
                    dt: last,
                    reason: p.first_step_reason(&f, c.time_stepper, "max_retries and dtmin"),
                    history: vec![f.record],
                });
            }
        }
        let attempt = p.newton(u, t + h, extrapolation.as_deref(), &mut history);
        run_iterations += history.len();
        if run_iterations > MAX_RUN_ITERATIONS {
            return Err(FemError::NoConvergence {
                step: step + 1,
                time: t + h,
                dt: h,
                reason: format!(
                    "the run has taken {run_iterations} Newton iterations, more than the \
                     {MAX_RUN_ITERATIONS} one run may take (fem::solver::MAX_RUN_ITERATIONS)"
                ),
                history,
            });
        }
        match attempt {
            Ok(a) => {
                last_increment = Some((
                    u.iter()
                        .zip(&saved)
                        .map(|(a, b)| a - b)
                        .collect::<Vec<f64>>(),
                    h,
                ));
                t += h;
                step += 1;
                retries = 0;
                let res = p.step_result(step, t, u, &a, history);
                let niter = res.iterations.max(1);
                on_step(&res);
                if !c.time_stepper {
                    continue;
                }
                // FEBio's automatic step growth.
                let dtmax = if dtmax > 0.0 { dtmax } else { f64::INFINITY };
                let scale = (c.opt_iter as f64 / niter as f64).sqrt();
                if scale >= 1.0 {
                    dt = (dt
                        + (dtmax.min(5.0 * c.step_size) - dt).max(0.0) * (scale - 1.0).min(0.2))
                    .min(dtmax);
                } else {
                    dt = (dt - (dt - c.dtmin) * (1.0 - scale)).max(c.dtmin);
                }
            }
            Err(fail) => {
                *u = saved;
                let mut reason = fail.reason();
                if !c.time_stepper {
                    reason.push_str(
                        " (the file has no <time_stepper>: as FEBio, steps are exactly step_size \
                         and the first that fails stops the run)",
                    );
                }
                retries += 1;
                cutbacks += 1;
                if !c.time_stepper
                    || retries > c.max_retries
                    || h * c.cutback < c.dtmin * (1.0 - 1e-9)
                {
                    return Err(FemError::NoConvergence {
                        step: step + 1,
                        time: t + h,
                        dt: h,
                        reason,
                        history,
                    });
                }
                dt = h * c.cutback;
            }
        }
    }
    Ok((step, cutbacks))
}
