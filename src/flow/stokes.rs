//! Creeping incompressible (Stokes) flow on a tetrahedral mesh: the text's literal CFD of §3.3.3
//! and §4.3.2, whose velocity direction `u/|u|` is a fibre field.
//!
//! The dissertation made its fibre fields with Autodesk CFD: a "highly viscous, incompressible,
//! laminar flow" (density 1 g/cm³, viscosity 1000 Pa·s), 1 Pa on the origin surface, 0 Pa on the
//! insertion surface, slip on every other surface, and 0.5 mm slits as "flow guides" (slip walls
//! inside the solid). At that viscosity the Reynolds number is far below one, so inertia is
//! dropped and [`solve_stokes`] computes the creeping flow.
//!
//! # The problem
//!
//! On the mesh `Ω` with boundary `Γ = Γ_open ∪ Γ_wall ∪ Γ_slip` (labelled faces): find the velocity
//! `u` and pressure `p` with
//!
//! ```text
//! −μ Δu + κ u + ∇p = 0,   ∇·u = 0                     in Ω
//! (μ ∇u − p I) n = −p_k n                              on opening k (do-nothing, pressure p_k)
//! u = 0                                                on Γ_wall (no-slip labels, optional)
//! u·n = 0,  (I − n nᵀ) μ (∇u) n = 0                    on Γ_slip (every other face)
//! ```
//!
//! and in weak form, with `V = {v ∈ H¹(Ω)³ : v·n = 0 on Γ_slip, v = 0 on Γ_wall}`:
//!
//! ```text
//! μ ∫ ∇u : ∇v dV + κ ∫ u·v dV − ∫ p ∇·v dV = −Σ_k p_k ∫_{Γ_k} v·n dA    for all v ∈ V
//!                                −∫ q ∇·u dV = 0                          for all q ∈ L²(Ω)
//! ```
//!
//! The viscous term is the Laplacian form `μ ∇u : ∇v`, whose natural condition is the
//! "do-nothing" opening `(μ ∇u − p I) n = −p_k n` (a fully developed outlet, as Autodesk CFD
//! treats one: Poiseuille flow leaves it undisturbed). With `∇·u = 0` it gives the same interior
//! equations as the symmetric form `2μ ε(u) : ε(v)`; on the slip walls its natural condition is a
//! zero tangential `μ (∇u) n`, which equals the physical zero tangential traction on flat walls
//! and differs from it by a curvature term `μ (∂n/∂t) u` on curved ones.
//!
//! # The element
//!
//! MINI (Arnold, Brezzi & Fortin 1984): continuous P1 velocity enriched by the cubic bubble
//! `b = 256 λ₀λ₁λ₂λ₃` per tetrahedron and component, continuous P1 pressure. It is inf-sup stable
//! on any tetrahedral mesh, uses the mesh as it is (no edge nodes, so the 3,850-vertex MG mesh
//! gives 13,698 unknowns, against about 80,000 for Taylor–Hood P2/P1), and the bubble vanishes on
//! every face, so the wall conditions only touch the vertex values. The bubble is condensed
//! statically element by element: its three unknowns couple only to the element's own P1
//! velocities (through the friction mass, `κ ∫ b λ_a = 8κV/105`) and pressures
//! (`∫ b ∂_c λ_a = 32V/105 ∂_c λ_a`); `∫ ∇b·∇λ_a = 0` since `∫ ∇b = 0`. The condensed pressure block
//! is the familiar stabilisation `−(32V/105)² ∇λ_a·∇λ_b / d` (plus, for κ > 0, a rank-one velocity
//! term and a velocity–pressure coupling) with
//! `d = μ ∫|∇b|² + κ ∫ b² = μ (256²·24/9!) V Σ_a |∇λ_a|² + κ (256²·96/11!) V`. The bubble is
//! recovered after the solve, and [`StokesSolution::element_velocity`] is the velocity at each
//! centroid (P1 mean plus bubble, `b = 1` there). Errors: velocity O(h) in H¹ and O(h²) in L²;
//! `tests/verify_stokes.rs` measures O(h²) at the vertices for Poiseuille flow.
//!
//! # Slip walls
//!
//! `u·n = 0` is imposed strongly, vertex by vertex, by a local rotation with constraint
//! elimination (Engelman, Sani & Gresho 1982): each vertex gets an orthonormal frame whose first
//! `k` axes are constrained (their velocity components are not unknowns) and whose others are free.
//! The normals of the slip faces around a vertex are grouped: a face joins the first group whose
//! mean normal is within [`StokesSettings::edge_angle_deg`] of its own (so a faceted curved wall is
//! one wall, and a crease sharper than that angle is an edge between two walls), and
//! - one group (a wall): `k = 1`, the constrained axis is the area-weighted mean normal
//!   `N_i = Σ_f (A_f/3) n_f`, which is `∫_Γslip φ_i n dA`; so `u_i·N_i = 0` makes the discrete
//!   flux through the walls exactly zero, and inflow equals outflow to round-off;
//! - groups whose unit mean normals `m_g` nearly share a tangent `t` (`t` the eigenvector of the
//!   least eigenvalue of `Σ_g m_g m_gᵀ`, that eigenvalue `Σ_g (m_g·t)²` at most the squared sine
//!   of the edge angle): an edge where two walls meet, or the end of a slit; `k = 2`, the velocity
//!   is free only along `t` (made orthogonal to `N_i`, so the flux stays exactly zero);
//! - otherwise (a corner of three walls, a cone tip): `k = 3`, `u_i = 0`.
//!
//! Vertices on a no-slip face have `u_i = 0`; opening faces constrain nothing. The averaged
//! vertex normal keeps the condition consistent on faceted approximations of curved walls (it
//! avoids the Babuška paradox of imposing `u·n_f = 0` for every facet, which pins the velocity to
//! zero at every vertex of a polyhedral wall): on flat walls the exact solution satisfies the
//! discrete constraints exactly, on curved ones the discrete normal is within O(h) of the true one.
//!
//! # The zero-resistance mode, and the friction term
//!
//! With slip walls the viscous form has a null space: in each node-connected part of the mesh, a
//! constant velocity `c` tangent to every wall vertex's constrained axes (plug flow along a
//! straight slip channel, a translation between parallel flow guides) has `∇c = 0` and dissipates
//! nothing. Where the openings' pressures push along it (`Σ_k p_k ∫ c·n ≠ 0`) no steady Stokes
//! flow exists: the system is singular and the pressure-driven flow is unbounded (FIBRE-FIELDS.md:
//! "Stokes with slip guides has a zero-resistance mode in each compartment"). [`solve_stokes`]
//! detects these modes exactly (the null space of `Σ_i Σ_{constrained axes r} r rᵀ` over each
//! part's vertices, relative tolerance 1e-9) and reports them in
//! [`StokesSolution::zero_resistance_modes`]; and it regularises the problem with a small
//! Brinkman (Darcy) friction `κ u`,
//!
//! ```text
//! κ = friction · μ / L²,    L = the diagonal of the mesh's bounding box,
//! ```
//!
//! [`StokesSettings::friction`] being dimensionless. With `κ > 0` the system is definite in the
//! velocity and always solvable; in a straight slip channel the flow is the exact plug
//! `u = Δp / (κ ℓ)` (ℓ the channel length). As `friction → 0` the velocity grows like `1/κ` along
//! an excited mode, but its direction converges: to the mode where one is excited, with a
//! deviation of order `friction`, and to the Stokes flow otherwise, with a relative change of
//! order `friction · (L/ℓ)²` (ℓ the length over which the flow varies). Round-off grows the other
//! way: the viscous rows of a constant field cancel terms `1/friction` larger than the load, so
//! the relative error is about `1e-13 / friction` on the test meshes (more on finer ones). The
//! default 1e-6 balances the two; measured direction changes (max over elements):
//!
//! | mesh | mode | 1e-6 → 1e-5 | 1e-6 → 0 |
//! |---|---|---|---|
//! | parallelogram slab (tests) | yes | 3.2e-9 → 3.2e-8 rad from the exact limit | singular |
//! | MG muscle, 17,496 tets | no | 7e-8 rad | 8e-9 rad |
//! | chapter 3 slab with guides, 211,536 tets | no | 9e-9 rad | 1e-9 rad |
//!
//! `friction = 0` gives pure Stokes and is an error ([`StokesError::ZeroResistanceMode`]) when a
//! mode exists.
//!
//! # The linear solve
//!
//! The condensed system `[A Bᵀ; B −C]` (symmetric indefinite, and assembled exactly symmetric) is
//! built on the vertex graph (each vertex's free velocity components, then its pressure) and
//! factorised by faer's supernodal `LBLᵀ` (Bunch–Kaufman pivoting within supernodes), followed by
//! up to three steps of iterative refinement. The fill-reducing ordering is approximate minimum
//! degree or a nested dissection by recursive coordinate bisection, whichever gives the smaller
//! factor (minimum degree on the MG mesh; dissection on the chapter 3 slab, where it halved the
//! factorisation time). When `LBLᵀ` leaves a componentwise backward error
//! `max_i |b − Kx|_i / (|K||x| + |b|)_i` above 1e-10, sparse LU with partial pivoting (COLAMD) is
//! tried the same way; if neither is accurate the system is reported as
//! [`StokesError::SingularSystem`]. Everything runs sequentially (`Par::Seq`) and every sum is in a
//! fixed order, so the result is the same bytes on every run and any thread count. `LBLᵀ` was six
//! times faster than LU on a 30,000-tetrahedron mesh (1.0 s against 5.9 s on two cores); the MG
//! mesh solves in about 0.4 s, the chapter 3 slab (154,000 unknowns) in about 20 s.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, NumericLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::mesh::TetMesh;

/// Physical and numerical parameters of [`solve_stokes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StokesSettings {
    /// Dynamic viscosity μ (Pa·s, or any unit consistent with the mesh and the pressures:
    /// velocities come out in length / time of those units). Must be finite and positive.
    pub viscosity: f64,
    /// Dimensionless Brinkman friction: `κ = friction · μ / L²` with `L` the bounding-box diagonal
    /// (see the module documentation). Finite and ≥ 0; 0 is pure Stokes (an error when a
    /// zero-resistance mode exists).
    pub friction: f64,
    /// Two slip faces at a vertex whose normals differ by more than this angle (degrees) belong to
    /// different walls (an edge or corner); within it, one faceted wall. In (0, 90).
    pub edge_angle_deg: f64,
}

impl Default for StokesSettings {
    /// The dissertation's viscosity, 1000 Pa·s (§3.3.3), friction 1e-6, edges sharper than 40°.
    fn default() -> Self {
        StokesSettings {
            viscosity: 1000.0,
            friction: 1e-6,
            edge_angle_deg: 40.0,
        }
    }
}

/// A zero-resistance mode: in node-connected part `component` of the mesh, the constant velocity
/// along `direction` (unit) is tangent to every slip wall and dissipates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZeroResistanceMode {
    pub component: usize,
    pub direction: Vector3<f64>,
}

/// The flow field and the solve's diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct StokesSolution {
    /// Velocity at every mesh vertex (the P1 part; zero at vertices of no tetrahedron).
    pub node_velocity: Vec<Vector3<f64>>,
    /// Velocity at each tetrahedron's centroid (the P1 mean plus the bubble).
    pub element_velocity: Vec<Vector3<f64>>,
    /// Pressure at every vertex (zero at vertices of no tetrahedron).
    pub pressure: Vec<f64>,
    /// Volume flux into the domain through the openings whose net flux is inward.
    pub inflow: f64,
    /// Volume flux out of the domain through the openings whose net flux is outward.
    pub outflow: f64,
    /// Net outward flux `∫ u·n dA` through each opening, in the order given.
    pub opening_flux: Vec<(u32, f64)>,
    /// Net outward flux through the slip walls (zero up to round-off by construction).
    pub wall_flux: f64,
    /// The friction coefficient used, `κ = friction · μ / L²` (units of μ / length²).
    pub friction_coefficient: f64,
    /// `L`, the bounding-box diagonal.
    pub reference_length: f64,
    /// Zero-resistance modes found (see the module documentation); the flow along them is set by
    /// the friction alone.
    pub zero_resistance_modes: Vec<ZeroResistanceMode>,
    /// Vertices with 1, 2 and 3 constrained velocity axes (walls, edges, corners and no-slip).
    pub constrained_nodes: [usize; 3],
    /// Unknowns: free velocity components and pressures.
    pub velocity_dofs: usize,
    pub pressure_dofs: usize,
    /// Stored entries of the assembled matrix.
    pub nonzeros: usize,
    /// Componentwise backward error `max_i |b − Kx|_i / (|K||x| + |b|)_i` of the final solution.
    pub backward_error: f64,
    /// Iterative refinement steps taken.
    pub refinement_steps: usize,
    /// The factorisation that solved the system.
    pub factorisation: StokesFactorisation,
}

/// Which sparse factorisation solved the system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StokesFactorisation {
    /// Symmetric indefinite `LBLᵀ` (the usual one).
    Lblt,
    /// LU with partial pivoting (the fallback when `LBLᵀ` is not accurate).
    Lu,
}

impl StokesSolution {
    /// The unit flow direction in each tetrahedron (zero where the velocity is zero).
    pub fn element_directions(&self) -> Vec<Vector3<f64>> {
        unit_vectors(&self.element_velocity)
    }

    /// The unit flow direction at each vertex (zero where the velocity is zero).
    pub fn node_directions(&self) -> Vec<Vector3<f64>> {
        unit_vectors(&self.node_velocity)
    }
}

fn unit_vectors(v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    v.iter()
        .map(|u| u.try_normalize(0.0).unwrap_or_else(Vector3::zeros))
        .collect()
}

/// Why a Stokes solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StokesError {
    #[error("the mesh has no tetrahedra")]
    EmptyMesh,
    #[error("at least one opening (surface label, pressure) is needed, none was given")]
    NoOpening,
    #[error("no boundary face carries the label {label}; label the faces first")]
    MissingLabel { label: u32 },
    #[error("the label {label} is listed more than once among the openings and no-slip walls")]
    DuplicateLabel { label: u32 },
    #[error("the pressure {value} on opening {label} is not finite")]
    NotFinitePressure { label: u32, value: f64 },
    #[error("the viscosity must be finite and positive, got {0}")]
    BadViscosity(f64),
    #[error("the friction must be finite and non-negative, got {0}")]
    BadFriction(f64),
    #[error("the edge angle must be finite and in (0, 90) degrees, got {0}")]
    BadEdgeAngle(f64),
    #[error(
        "tetrahedron {tet} has non-positive volume {volume}; the mesh must be positively oriented"
    )]
    InvertedElement { tet: usize, volume: f64 },
    #[error("part {component} of the mesh (the tetrahedra connected to node {node}) touches no opening, so its pressure is undetermined")]
    ClosedPart { component: usize, node: usize },
    #[error("part {component} of the mesh has a zero-resistance mode along {direction:?} (a constant flow tangent to every slip wall); with friction 0 the system is singular: set a small positive friction")]
    ZeroResistanceMode {
        component: usize,
        direction: [f64; 3],
    },
    #[error("the sparse factorisation failed: {0}")]
    Factorisation(String),
    #[error("the system is singular or ill-conditioned: componentwise backward error {backward_error} after refinement")]
    SingularSystem { backward_error: f64 },
}

/// Solves the creeping flow driven by the opening pressures `openings` (label, pressure), with
/// no-slip walls on the labels `no_slip` and slip walls on every other boundary face (see the
/// module documentation).
pub fn solve_stokes(
    mesh: &TetMesh,
    openings: &[(u32, f64)],
    no_slip: &[u32],
    settings: &StokesSettings,
) -> Result<StokesSolution, StokesError> {
    validate(mesh, openings, no_slip, settings)?;
    let elements = element_geometry(mesh)?;
    let kinds = face_kinds(mesh, openings, no_slip);
    let frames = node_frames(mesh, &kinds, settings.edge_angle_deg.to_radians());
    let (component, parts) = mesh.node_parts();
    check_openings_reach_every_part(mesh, &kinds, &component, parts)?;
    let modes = zero_resistance_modes(&frames, &component, parts);
    if settings.friction == 0.0 {
        if let Some(mode) = modes.first() {
            return Err(StokesError::ZeroResistanceMode {
                component: mode.component,
                direction: mode.direction.into(),
            });
        }
    }
    let (lo, hi) = mesh.bbox();
    let reference_length = (hi - lo).norm();
    let kappa = settings.friction * settings.viscosity / (reference_length * reference_length);
    let dofs = DofMap::new(mesh, &frames);
    let mut system = Pattern::new(mesh, &dofs);
    for (tet, e) in mesh.tets.iter().zip(&elements) {
        let k = element_matrix(e, settings.viscosity, kappa);
        system.add_element(tet, &k, &dofs, &frames);
    }
    let rhs = opening_load(mesh, &kinds, openings, &dofs, &frames);
    let solved = system.solve(&rhs)?;
    let (node_velocity, pressure) = dofs.expand(&solved.x, &frames, mesh.nodes.len());
    let element_velocity = centroid_velocities(
        mesh,
        &elements,
        (settings.viscosity, kappa),
        &node_velocity,
        &pressure,
    );
    let (opening_flux, wall_flux) = boundary_fluxes(mesh, &kinds, openings, &node_velocity);
    let inflow = opening_flux.iter().map(|&(_, q)| (-q).max(0.0)).sum();
    let outflow = opening_flux.iter().map(|&(_, q)| q.max(0.0)).sum();
    let mut constrained_nodes = [0; 3];
    for f in &frames {
        if f.constrained > 0 {
            constrained_nodes[f.constrained - 1] += 1;
        }
    }
    Ok(StokesSolution {
        node_velocity,
        element_velocity,
        pressure,
        inflow,
        outflow,
        opening_flux,
        wall_flux,
        friction_coefficient: kappa,
        reference_length,
        zero_resistance_modes: modes,
        constrained_nodes,
        velocity_dofs: dofs.velocity_dofs,
        pressure_dofs: dofs.pressure_dofs,
        nonzeros: system.row_idx.len(),
        backward_error: solved.backward_error,
        refinement_steps: solved.refinement_steps,
        factorisation: solved.factorisation,
    })
}

// ---------------------------------------------------------------------------------------------
// Input checks and boundary classification

fn validate(
    mesh: &TetMesh,
    openings: &[(u32, f64)],
    no_slip: &[u32],
    settings: &StokesSettings,
) -> Result<(), StokesError> {
    if !(settings.viscosity.is_finite() && settings.viscosity > 0.0) {
        return Err(StokesError::BadViscosity(settings.viscosity));
    }
    if !(settings.friction.is_finite() && settings.friction >= 0.0) {
        return Err(StokesError::BadFriction(settings.friction));
    }
    let angle = settings.edge_angle_deg;
    if !(angle.is_finite() && angle > 0.0 && angle < 90.0) {
        return Err(StokesError::BadEdgeAngle(angle));
    }
    if mesh.tets.is_empty() {
        return Err(StokesError::EmptyMesh);
    }
    if openings.is_empty() {
        return Err(StokesError::NoOpening);
    }
    if let Some(&(label, value)) = openings.iter().find(|(_, p)| !p.is_finite()) {
        return Err(StokesError::NotFinitePressure { label, value });
    }
    let labels: Vec<u32> = openings
        .iter()
        .map(|&(l, _)| l)
        .chain(no_slip.iter().copied())
        .collect();
    for (i, &label) in labels.iter().enumerate() {
        if labels[..i].contains(&label) {
            return Err(StokesError::DuplicateLabel { label });
        }
        if !mesh.faces.iter().any(|f| f.label == label) {
            return Err(StokesError::MissingLabel { label });
        }
    }
    Ok(())
}

/// What a boundary face is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FaceKind {
    /// Opening number `i` of the list.
    Opening(usize),
    NoSlip,
    Slip,
}

fn face_kinds(mesh: &TetMesh, openings: &[(u32, f64)], no_slip: &[u32]) -> Vec<FaceKind> {
    mesh.faces
        .iter()
        .map(|f| {
            if let Some(i) = openings.iter().position(|&(l, _)| l == f.label) {
                FaceKind::Opening(i)
            } else if no_slip.contains(&f.label) {
                FaceKind::NoSlip
            } else {
                FaceKind::Slip
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Element geometry and the condensed MINI element

/// Volume and P1 shape-function gradients of a tetrahedron.
struct Element {
    volume: f64,
    grad: [Vector3<f64>; 4],
}

fn element_geometry(mesh: &TetMesh) -> Result<Vec<Element>, StokesError> {
    (0..mesh.tets.len())
        .map(|t| {
            let volume = mesh.tet_volume(t);
            let p = mesh.tets[t].map(|n| mesh.nodes[n]);
            let jac = Matrix3::from_columns(&[p[1] - p[0], p[2] - p[0], p[3] - p[0]]);
            let inverse = jac
                .try_inverse()
                .filter(|_| volume > 0.0 && volume.is_finite());
            let Some(inv) = inverse else {
                return Err(StokesError::InvertedElement { tet: t, volume });
            };
            // ∇λ_a for a = 1..3 are the rows of J⁻¹; ∇λ₀ = −Σ.
            let g1 = inv.row(0).transpose();
            let g2 = inv.row(1).transpose();
            let g3 = inv.row(2).transpose();
            Ok(Element {
                volume,
                grad: [-(g1 + g2 + g3), g1, g2, g3],
            })
        })
        .collect()
}

/// Local unknowns: velocity component `c` of vertex `a` at `3a + c`, pressure of vertex `a` at
/// `12 + a`.
const LOCAL: usize = 16;

/// `∫ b dV / V`, `∫ b λ_a dV / V`, `∫ b² dV / V` and `∫ |∇b|² dV / (V Σ_a |∇λ_a|²)` for the bubble
/// `b = 256 λ₀λ₁λ₂λ₃` (from `∫ λ^α dV = 6V α! / (|α| + 3)!`).
const BUBBLE_MEAN: f64 = 32.0 / 105.0;
const BUBBLE_P1: f64 = 8.0 / 105.0;
const BUBBLE_SQUARE: f64 = 65536.0 * 96.0 / 39_916_800.0;
const BUBBLE_GRADIENT: f64 = 65536.0 * 24.0 / 362_880.0;

/// The bubble's coupling: its equation for component `c` is `d β_c + w_c · x_local = 0`.
struct Bubble {
    w: [[f64; LOCAL]; 3],
    d: f64,
}

fn bubble(e: &Element, mu: f64, kappa: f64) -> Bubble {
    let v = e.volume;
    let grad_sq: f64 = e.grad.iter().map(|x| x.norm_squared()).sum();
    let d = mu * BUBBLE_GRADIENT * v * grad_sq + kappa * BUBBLE_SQUARE * v;
    let mut w = [[0.0; LOCAL]; 3];
    for (c, wc) in w.iter_mut().enumerate() {
        for a in 0..4 {
            // κ ∫ b λ_a dV, and −∫ λ_a ∂_c b dV = ∫ b ∂_c λ_a dV.
            wc[3 * a + c] = kappa * BUBBLE_P1 * v;
            wc[12 + a] = BUBBLE_MEAN * v * e.grad[a][c];
        }
    }
    Bubble { w, d }
}

/// The element matrix with the bubble condensed (exactly symmetric).
fn element_matrix(e: &Element, mu: f64, kappa: f64) -> [[f64; LOCAL]; LOCAL] {
    let v = e.volume;
    let g = &e.grad;
    let mut k = [[0.0; LOCAL]; LOCAL];
    for a in 0..4 {
        for b in 0..4 {
            let mass = if a == b { v / 10.0 } else { v / 20.0 };
            let stiff = mu * v * g[a].dot(&g[b]) + kappa * mass;
            for c in 0..3 {
                k[3 * a + c][3 * b + c] = stiff;
                // −∫ λ_a ∂_c λ_b dV, and its transpose.
                let div = -0.25 * v * g[b][c];
                k[12 + a][3 * b + c] = div;
                k[3 * b + c][12 + a] = div;
            }
        }
    }
    let Bubble { w, d } = bubble(e, mu, kappa);
    for wc in &w {
        for (i, row) in k.iter_mut().enumerate() {
            if wc[i] == 0.0 {
                continue;
            }
            for (j, kij) in row.iter_mut().enumerate() {
                *kij -= wc[i] * wc[j] / d;
            }
        }
    }
    k
}

// ---------------------------------------------------------------------------------------------
// Vertex frames for the slip and no-slip conditions

/// An orthonormal frame (columns) whose first `constrained` axes carry zero velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    axes: Matrix3<f64>,
    constrained: usize,
}

impl Frame {
    const FREE: Frame = Frame {
        axes: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        constrained: 0,
    };
    const FIXED: Frame = Frame {
        axes: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        constrained: 3,
    };

    fn free_axes(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        (self.constrained..3).map(|i| self.axes.column(i).into_owned())
    }

    fn constrained_axes(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        (0..self.constrained).map(|i| self.axes.column(i).into_owned())
    }
}

fn node_frames(mesh: &TetMesh, kinds: &[FaceKind], edge_angle: f64) -> Vec<Frame> {
    let n = mesh.nodes.len();
    let mut normals: Vec<Vec<(Vector3<f64>, f64)>> = vec![Vec::new(); n];
    let mut fixed = vec![false; n];
    for (f, face) in mesh.faces.iter().enumerate() {
        match kinds[f] {
            FaceKind::Opening(_) => {}
            FaceKind::NoSlip => face.nodes.iter().for_each(|&i| fixed[i] = true),
            FaceKind::Slip => {
                let (normal, area) = (mesh.face_normal(f), mesh.face_area(f));
                if area > 0.0 && normal != Vector3::zeros() {
                    for &i in &face.nodes {
                        normals[i].push((normal, area / 3.0));
                    }
                }
            }
        }
    }
    (0..n)
        .map(|i| {
            if fixed[i] {
                Frame::FIXED
            } else if normals[i].is_empty() {
                Frame::FREE
            } else {
                slip_frame(&normals[i], edge_angle)
            }
        })
        .collect()
}

/// The frame of a vertex on slip faces with the given unit normals and weights (area / 3).
fn slip_frame(normals: &[(Vector3<f64>, f64)], edge_angle: f64) -> Frame {
    let cos_edge = edge_angle.cos();
    let sin_edge = edge_angle.sin();
    // Group the faces into walls.
    let mut groups: Vec<Vector3<f64>> = Vec::new();
    for &(n, w) in normals {
        match groups
            .iter_mut()
            .find(|s| s.normalize().dot(&n) >= cos_edge)
        {
            Some(sum) => *sum += w * n,
            None => groups.push(w * n),
        }
    }
    let total: Vector3<f64> = normals.iter().map(|&(n, w)| w * n).sum();
    let weight: f64 = normals.iter().map(|&(_, w)| w).sum();
    let mean = total.try_normalize(1e-3 * weight);
    if groups.len() == 1 {
        if let Some(n1) = mean {
            return frame_from(n1, None);
        }
    }
    let walls: Vec<Vector3<f64>> = groups.iter().map(|s| s.normalize()).collect();
    let scatter: Matrix3<f64> = walls.iter().map(|m| m * m.transpose()).sum();
    let eigen = SymmetricEigen::new(scatter);
    let smallest = argmin(eigen.eigenvalues.as_slice());
    let largest = argmax(eigen.eigenvalues.as_slice());
    // The walls share a tangent t when their normals all lie within the edge angle of the plane
    // ⊥ t: Σ (m·t)² = λ_min ≤ sin² (a bound on each |m·t| too, and robust when λ_min ≈ λ_mid,
    // as at a corner of three orthogonal walls, where t is arbitrary).
    if eigen.eigenvalues[smallest] > sin_edge * sin_edge {
        return Frame::FIXED;
    }
    let t = eigen.eigenvectors.column(smallest).into_owned();
    // An edge: free along t only, made orthogonal to the mean normal so that u·N = 0.
    let first = mean.unwrap_or_else(|| eigen.eigenvectors.column(largest).into_owned());
    let free = (t - t.dot(&first) * first).try_normalize(1e-6).unwrap_or(t);
    let n1 = (first - first.dot(&free) * free).normalize();
    frame_from(n1, Some(free))
}

/// An orthonormal frame with first axis `n1`; with `free`, the third axis is `free` (⊥ `n1`) and
/// two axes are constrained, otherwise one.
fn frame_from(n1: Vector3<f64>, free: Option<Vector3<f64>>) -> Frame {
    match free {
        Some(t) => {
            let n2 = t.cross(&n1);
            Frame {
                axes: Matrix3::from_columns(&[n1, n2, t]),
                constrained: 2,
            }
        }
        None => {
            // The coordinate axis least aligned with n1 seeds the tangents.
            let abs = n1.abs();
            let seed = Vector3::ith(argmin(abs.as_slice()), 1.0);
            let t1 = seed.cross(&n1).normalize();
            let t2 = n1.cross(&t1);
            Frame {
                axes: Matrix3::from_columns(&[n1, t1, t2]),
                constrained: 1,
            }
        }
    }
}

/// Index of the smallest value (the first on ties).
fn argmin(v: &[f64]) -> usize {
    (1..v.len()).fold(0, |best, i| if v[i] < v[best] { i } else { best })
}

/// Index of the largest value (the first on ties).
fn argmax(v: &[f64]) -> usize {
    (1..v.len()).fold(0, |best, i| if v[i] > v[best] { i } else { best })
}

// ---------------------------------------------------------------------------------------------
// Connected parts and their zero-resistance modes

fn check_openings_reach_every_part(
    mesh: &TetMesh,
    kinds: &[FaceKind],
    component: &[usize],
    parts: usize,
) -> Result<(), StokesError> {
    let mut open = vec![false; parts];
    for (face, kind) in mesh.faces.iter().zip(kinds) {
        if matches!(kind, FaceKind::Opening(_)) {
            open[component[face.nodes[0]]] = true;
        }
    }
    match open.iter().position(|o| !o) {
        None => Ok(()),
        Some(part) => Err(StokesError::ClosedPart {
            component: part,
            node: component.iter().position(|&c| c == part).unwrap_or(0),
        }),
    }
}

/// Constant velocities tangent to every vertex's constrained axes, per part: the null space of
/// `Σ_i Σ_r r rᵀ` (eigenvalues at most 1e-9 of its trace).
fn zero_resistance_modes(
    frames: &[Frame],
    component: &[usize],
    parts: usize,
) -> Vec<ZeroResistanceMode> {
    let mut scatter = vec![Matrix3::<f64>::zeros(); parts];
    for (frame, &c) in frames.iter().zip(component) {
        if c == usize::MAX {
            continue;
        }
        for r in frame.constrained_axes() {
            scatter[c] += r * r.transpose();
        }
    }
    let mut modes = Vec::new();
    for (c, s) in scatter.iter().enumerate() {
        let eigen = SymmetricEigen::new(*s);
        let tol = 1e-9 * s.trace();
        let mut order = [0, 1, 2];
        order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
        for &i in &order {
            if eigen.eigenvalues[i] <= tol {
                let mut direction = eigen.eigenvectors.column(i).into_owned();
                // A fixed sign: the largest component positive.
                if direction[argmax(direction.abs().as_slice())] < 0.0 {
                    direction = -direction;
                }
                modes.push(ZeroResistanceMode {
                    component: c,
                    direction,
                });
            }
        }
    }
    modes
}

// ---------------------------------------------------------------------------------------------
// Unknowns, the sparse pattern, assembly and the solve

/// The unknowns of each vertex, consecutive: its free velocity components, then its pressure.
struct DofMap {
    /// First unknown of each vertex (`usize::MAX` for vertices of no tetrahedron).
    start: Vec<usize>,
    /// Number of unknowns of each vertex (0 for unused vertices).
    count: Vec<usize>,
    total: usize,
    velocity_dofs: usize,
    pressure_dofs: usize,
}

impl DofMap {
    fn new(mesh: &TetMesh, frames: &[Frame]) -> DofMap {
        let n = mesh.nodes.len();
        let mut used = vec![false; n];
        mesh.tets.iter().flatten().for_each(|&i| used[i] = true);
        let mut start = vec![usize::MAX; n];
        let mut count = vec![0; n];
        let (mut total, mut velocity_dofs, mut pressure_dofs) = (0, 0, 0);
        for i in 0..n {
            if used[i] {
                let free = 3 - frames[i].constrained;
                start[i] = total;
                count[i] = free + 1;
                total += free + 1;
                velocity_dofs += free;
                pressure_dofs += 1;
            }
        }
        DofMap {
            start,
            count,
            total,
            velocity_dofs,
            pressure_dofs,
        }
    }

    /// Vertex velocities (global axes) and pressures from the solution vector.
    fn expand(&self, x: &[f64], frames: &[Frame], n: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
        let mut velocity = vec![Vector3::zeros(); n];
        let mut pressure = vec![0.0; n];
        for i in 0..n {
            if self.count[i] == 0 {
                continue;
            }
            let s = self.start[i];
            let mut u = Vector3::zeros();
            for (k, axis) in frames[i].free_axes().enumerate() {
                u += x[s + k] * axis;
            }
            velocity[i] = u;
            pressure[i] = x[s + self.count[i] - 1];
        }
        (velocity, pressure)
    }
}

/// A symmetric pattern on the vertex graph in compressed columns (rows sorted), with the values.
struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// Sorted neighbour vertices (itself included) of each vertex.
    neighbours: Vec<Vec<usize>>,
    /// Offset of each neighbour's unknowns within a column of the vertex.
    offsets: Vec<Vec<usize>>,
    /// A nested-dissection ordering of the unknowns (new position → unknown), and its inverse.
    dissection: (Vec<usize>, Vec<usize>),
}

/// The solution vector and how well it solves the system.
struct Solved {
    x: Vec<f64>,
    backward_error: f64,
    refinement_steps: usize,
    factorisation: StokesFactorisation,
}

impl Pattern {
    fn new(mesh: &TetMesh, dofs: &DofMap) -> Pattern {
        let n = mesh.nodes.len();
        let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); n];
        for tet in &mesh.tets {
            for &a in tet {
                neighbours[a].extend_from_slice(tet);
            }
        }
        for list in &mut neighbours {
            list.sort_unstable();
            list.dedup();
        }
        let offsets: Vec<Vec<usize>> = neighbours
            .iter()
            .map(|list| {
                let mut acc = 0;
                list.iter()
                    .map(|&j| {
                        let o = acc;
                        acc += dofs.count[j];
                        o
                    })
                    .collect()
            })
            .collect();
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for (i, list) in neighbours.iter().enumerate() {
            for _ in 0..dofs.count[i] {
                for &j in list {
                    row_idx.extend(dofs.start[j]..dofs.start[j] + dofs.count[j]);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let values = vec![0.0; row_idx.len()];
        let dissection = dof_permutation(&nested_dissection(mesh, &neighbours), dofs);
        Pattern {
            n: dofs.total,
            col_ptr,
            row_idx,
            values,
            neighbours,
            offsets,
            dissection,
        }
    }

    /// Adds the element matrix (local unknowns in global axes), rotated into the vertex frames and
    /// restricted to the free components. Only one triangle is computed and mirrored, so the
    /// global matrix is exactly symmetric (entries (i, j) and (j, i) receive the same values in
    /// the same order).
    fn add_element(
        &mut self,
        tet: &[usize; 4],
        k: &[[f64; LOCAL]; LOCAL],
        dofs: &DofMap,
        frames: &[Frame],
    ) {
        let (unknowns, size) = element_unknowns(tet, frames);
        let mut rotated = [[0.0; LOCAL]; LOCAL];
        for i in 0..size {
            for j in i..size {
                let mut v = 0.0;
                for &(p, cp) in unknowns[i].support() {
                    for &(q, cq) in unknowns[j].support() {
                        v += cp * k[p][q] * cq;
                    }
                }
                rotated[i][j] = v;
                rotated[j][i] = v;
            }
        }
        // Where the unknowns of vertex a start within a column of vertex b.
        let mut offset = [[0; 4]; 4];
        for (b, &node_b) in tet.iter().enumerate() {
            for (a, &node_a) in tet.iter().enumerate() {
                let pos = self.neighbours[node_b].binary_search(&node_a).unwrap_or(0);
                offset[a][b] = self.offsets[node_b][pos];
            }
        }
        for (j, uj) in unknowns[..size].iter().enumerate() {
            let col_start = self.col_ptr[dofs.start[tet[uj.vertex]] + uj.index];
            for (i, ui) in unknowns[..size].iter().enumerate() {
                self.values[col_start + offset[ui.vertex][uj.vertex] + ui.index] += rotated[i][j];
            }
        }
    }

    fn matrix(&self) -> SparseColMatRef<'_, usize, f64> {
        let symbolic = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        SparseColMatRef::new(symbolic, &self.values)
    }

    /// `b − K x` and the componentwise backward error.
    fn residual(&self, x: &[f64], b: &[f64]) -> (Vec<f64>, f64) {
        let mut r = b.to_vec();
        let mut scale: Vec<f64> = b.iter().map(|v| v.abs()).collect();
        for (j, &xj) in x.iter().enumerate() {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                r[i] -= self.values[p] * xj;
                scale[i] += (self.values[p] * xj).abs();
            }
        }
        let err = r
            .iter()
            .zip(&scale)
            .map(|(ri, si)| if *si > 0.0 { ri.abs() / si } else { 0.0 })
            .fold(0.0, f64::max);
        (r, err)
    }

    /// Symmetric indefinite `LBLᵀ` first, sparse LU if that is not accurate; both sequential and
    /// followed by iterative refinement.
    fn solve(&self, b: &[f64]) -> Result<Solved, StokesError> {
        let mut worst = f64::INFINITY;
        match self.solve_lblt(b) {
            Ok(s) if s.backward_error <= ACCEPTED_BACKWARD_ERROR => return Ok(s),
            Ok(s) => worst = s.backward_error,
            Err(_) => {}
        }
        let s = self.solve_lu(b)?;
        if s.backward_error <= ACCEPTED_BACKWARD_ERROR {
            return Ok(s);
        }
        Err(StokesError::SingularSystem {
            backward_error: worst.min(s.backward_error),
        })
    }

    /// Iterative refinement from `solve`'s first answer: up to three steps, each kept only if it
    /// lowers the backward error.
    fn refine(
        &self,
        b: &[f64],
        factorisation: StokesFactorisation,
        mut solve: impl FnMut(&[f64]) -> Vec<f64>,
    ) -> Solved {
        let mut x = solve(b);
        let (mut r, mut err) = self.residual(&x, b);
        let mut steps = 0;
        while steps < 3 && err > 1e-15 && x.iter().all(|v| v.is_finite()) {
            let dx = solve(&r);
            let candidate: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + d).collect();
            let (r_new, err_new) = self.residual(&candidate, b);
            if err_new.is_nan() || err_new >= err {
                break;
            }
            (x, r, err) = (candidate, r_new, err_new);
            steps += 1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            err = f64::INFINITY;
        }
        Solved {
            x,
            backward_error: err,
            refinement_steps: steps,
            factorisation,
        }
    }

    /// Supernodal `LBLᵀ` (AMD ordering, Bunch–Kaufman pivoting within supernodes).
    fn solve_lblt(&self, b: &[f64]) -> Result<Solved, StokesError> {
        let fail = |e: &dyn std::fmt::Debug| StokesError::Factorisation(format!("{e:?}"));
        let a = self.matrix();
        let symbolic = |ordering| {
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, ordering, Default::default())
                .map_err(|e| fail(&e))
        };
        // Minimum degree or nested dissection, whichever fills less (ties: minimum degree).
        let amd = symbolic(SymmetricOrdering::Amd)?;
        let (fwd, inv) = &self.dissection;
        let nd = symbolic(SymmetricOrdering::Custom(PermRef::new_checked(
            fwd, inv, self.n,
        )))?;
        let sym = if nd.len_val() < amd.len_val() {
            nd
        } else {
            amd
        };
        let par = Par::Seq;
        let req = StackReq::any_of(&[
            sym.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default()),
            sym.solve_in_place_scratch::<f64>(1, par),
        ]);
        let mut mem = MemBuffer::try_new(req).map_err(|e| fail(&e))?;
        let n = self.n;
        let mut l_values = vec![0.0; sym.len_val()];
        let (mut subdiag, mut perm_fwd, mut perm_inv) = (vec![0.0; n], vec![0; n], vec![0; n]);
        let lblt = sym.factorize_numeric_intranode_lblt(
            &mut l_values,
            &mut subdiag,
            &mut perm_fwd,
            &mut perm_inv,
            a,
            Side::Lower,
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        Ok(self.refine(b, StokesFactorisation::Lblt, |rhs| {
            let mut x = Mat::from_fn(rhs.len(), 1, |i, _| rhs[i]);
            lblt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut mem));
            (0..rhs.len()).map(|i| x[(i, 0)]).collect()
        }))
    }

    /// Sparse LU with partial pivoting (COLAMD ordering).
    fn solve_lu(&self, b: &[f64]) -> Result<Solved, StokesError> {
        let fail = |e: &dyn std::fmt::Debug| StokesError::Factorisation(format!("{e:?}"));
        let a = self.matrix();
        let symbolic =
            factorize_symbolic_lu(a.symbolic(), Default::default()).map_err(|e| fail(&e))?;
        let par = Par::Seq;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]);
        let mut mem = MemBuffer::try_new(req).map_err(|e| fail(&e))?;
        let mut numeric = NumericLu::new();
        let lu = symbolic
            .factorize_numeric_lu(
                &mut numeric,
                a,
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| fail(&e))?;
        Ok(self.refine(b, StokesFactorisation::Lu, |rhs| {
            let mut x = Mat::from_fn(rhs.len(), 1, |i, _| rhs[i]);
            lu.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut mem));
            (0..rhs.len()).map(|i| x[(i, 0)]).collect()
        }))
    }
}

/// Vertices in a nested-dissection order (George 1973) by recursive coordinate bisection: a set is
/// split at the median of its longest axis, the vertices of the lower half adjacent to the upper
/// half form the separator, and the halves come first, the separator last. Sets of at most
/// [`DISSECTION_LEAF`] vertices keep their order. Ties are broken by index, so the order is
/// deterministic.
fn nested_dissection(mesh: &TetMesh, neighbours: &[Vec<usize>]) -> Vec<usize> {
    let mut set: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&i| !neighbours[i].is_empty())
        .collect();
    let mut side = vec![0u32; mesh.nodes.len()];
    let mut stamp = 0;
    let mut out = Vec::with_capacity(set.len());
    dissect(&mut set, mesh, neighbours, &mut side, &mut stamp, &mut out);
    out
}

const DISSECTION_LEAF: usize = 48;

fn dissect(
    set: &mut [usize],
    mesh: &TetMesh,
    neighbours: &[Vec<usize>],
    side: &mut [u32],
    stamp: &mut u32,
    out: &mut Vec<usize>,
) {
    if set.len() <= DISSECTION_LEAF {
        out.extend_from_slice(set);
        return;
    }
    let first = mesh.nodes[set[0]];
    let (lo, hi) = set.iter().fold((first, first), |(lo, hi), &i| {
        (lo.inf(&mesh.nodes[i]), hi.sup(&mesh.nodes[i]))
    });
    let axis = argmax((hi - lo).as_slice());
    set.sort_by(|&a, &b| {
        mesh.nodes[a][axis]
            .total_cmp(&mesh.nodes[b][axis])
            .then(a.cmp(&b))
    });
    let (lower, upper) = set.split_at_mut(set.len() / 2);
    *stamp += 1;
    for &i in upper.iter() {
        side[i] = *stamp;
    }
    let (mut separator, mut rest): (Vec<usize>, Vec<usize>) = lower
        .iter()
        .partition(|&&i| neighbours[i].iter().any(|&j| side[j] == *stamp));
    dissect(&mut rest, mesh, neighbours, side, stamp, out);
    dissect(upper, mesh, neighbours, side, stamp, out);
    separator.sort_unstable();
    out.append(&mut separator);
}

/// The unknowns in the order of `vertices` (each vertex's unknowns together): (new position →
/// unknown, unknown → new position).
fn dof_permutation(vertices: &[usize], dofs: &DofMap) -> (Vec<usize>, Vec<usize>) {
    let forward: Vec<usize> = vertices
        .iter()
        .flat_map(|&i| dofs.start[i]..dofs.start[i] + dofs.count[i])
        .collect();
    let mut inverse = vec![0; forward.len()];
    for (new, &old) in forward.iter().enumerate() {
        inverse[old] = new;
    }
    (forward, inverse)
}

/// The largest componentwise backward error a solve may leave.
const ACCEPTED_BACKWARD_ERROR: f64 = 1e-10;

/// One unknown of an element: its local vertex, its index among the vertex's unknowns, and the
/// local entries (index, coefficient) it maps to.
#[derive(Debug, Clone, Copy, Default)]
struct LocalUnknown {
    vertex: usize,
    index: usize,
    entries: [(usize, f64); 3],
    len: usize,
}

impl LocalUnknown {
    fn support(&self) -> &[(usize, f64)] {
        &self.entries[..self.len]
    }
}

/// The unknowns of an element in vertex order: each vertex's free velocity axes (on local entries
/// 3a..3a+3), then its pressure (entry 12 + a).
fn element_unknowns(tet: &[usize; 4], frames: &[Frame]) -> ([LocalUnknown; LOCAL], usize) {
    let mut unknowns = [LocalUnknown::default(); LOCAL];
    let mut size = 0;
    for (a, &node) in tet.iter().enumerate() {
        let mut index = 0;
        for axis in frames[node].free_axes() {
            unknowns[size] = LocalUnknown {
                vertex: a,
                index,
                entries: [(3 * a, axis.x), (3 * a + 1, axis.y), (3 * a + 2, axis.z)],
                len: 3,
            };
            size += 1;
            index += 1;
        }
        unknowns[size] = LocalUnknown {
            vertex: a,
            index,
            entries: [(12 + a, 1.0); 3],
            len: 1,
        };
        size += 1;
    }
    (unknowns, size)
}

fn dot16(a: &[f64; LOCAL], b: &[f64; LOCAL]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The load `−p_k ∫ v·n dA` of the openings on the free velocity unknowns.
fn opening_load(
    mesh: &TetMesh,
    kinds: &[FaceKind],
    openings: &[(u32, f64)],
    dofs: &DofMap,
    frames: &[Frame],
) -> Vec<f64> {
    let mut rhs = vec![0.0; dofs.total];
    for (f, face) in mesh.faces.iter().enumerate() {
        let FaceKind::Opening(k) = kinds[f] else {
            continue;
        };
        let force = -openings[k].1 * mesh.face_area(f) / 3.0 * mesh.face_normal(f);
        for &i in &face.nodes {
            for (a, axis) in frames[i].free_axes().enumerate() {
                rhs[dofs.start[i] + a] += axis.dot(&force);
            }
        }
    }
    rhs
}

// ---------------------------------------------------------------------------------------------
// Post-processing

/// The velocity at each centroid: the vertex mean plus the recovered bubble (`b = 1` there).
fn centroid_velocities(
    mesh: &TetMesh,
    elements: &[Element],
    (mu, kappa): (f64, f64),
    velocity: &[Vector3<f64>],
    pressure: &[f64],
) -> Vec<Vector3<f64>> {
    mesh.tets
        .iter()
        .zip(elements)
        .map(|(tet, e)| {
            let mut x = [0.0; LOCAL];
            for (a, &n) in tet.iter().enumerate() {
                x[3 * a..3 * a + 3].copy_from_slice(velocity[n].as_slice());
                x[12 + a] = pressure[n];
            }
            let Bubble { w, d } = bubble(e, mu, kappa);
            let mean: Vector3<f64> = tet.iter().map(|&n| velocity[n]).sum::<Vector3<f64>>() / 4.0;
            mean + Vector3::from_fn(|c, _| -dot16(&w[c], &x) / d)
        })
        .collect()
}

/// The net outward flux through each opening, and through the slip walls.
fn boundary_fluxes(
    mesh: &TetMesh,
    kinds: &[FaceKind],
    openings: &[(u32, f64)],
    velocity: &[Vector3<f64>],
) -> (Vec<(u32, f64)>, f64) {
    let mut per_opening = vec![0.0; openings.len()];
    let mut wall = 0.0;
    for (f, face) in mesh.faces.iter().enumerate() {
        let sum: Vector3<f64> = face.nodes.iter().map(|&i| velocity[i]).sum();
        let flux = mesh.face_area(f) / 3.0 * mesh.face_normal(f).dot(&sum);
        match kinds[f] {
            FaceKind::Opening(k) => per_opening[k] += flux,
            FaceKind::Slip => wall += flux,
            FaceKind::NoSlip => {}
        }
    }
    let fluxes = openings
        .iter()
        .zip(per_opening)
        .map(|(&(label, _), q)| (label, q))
        .collect();
    (fluxes, wall)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z).normalize()
    }

    #[test]
    fn one_faceted_wall_constrains_the_mean_normal() {
        let normals = [
            (unit(0.1, 0.0, 1.0), 1.0),
            (unit(-0.1, 0.05, 1.0), 2.0),
            (unit(0.0, -0.1, 1.0), 1.0),
        ];
        let frame = slip_frame(&normals, 40f64.to_radians());
        assert_eq!(frame.constrained, 1);
        let mean: Vector3<f64> = normals.iter().map(|&(n, w)| w * n).sum();
        assert!((frame.axes.column(0) - mean.normalize()).norm() < 1e-14);
        assert!((frame.axes.transpose() * frame.axes - Matrix3::identity()).norm() < 1e-14);
    }

    #[test]
    fn two_walls_leave_the_edge_direction_free_and_three_fix_the_vertex() {
        // Unequal weights must not matter: an edge is an edge.
        let edge = [(unit(1.0, 0.0, 0.0), 10.0), (unit(0.0, 1.0, 0.0), 0.1)];
        let frame = slip_frame(&edge, 40f64.to_radians());
        assert_eq!(frame.constrained, 2);
        let free = frame.axes.column(2);
        assert!((free.abs() - Vector3::z()).norm() < 1e-14, "{free:?}");
        let corner = [
            (unit(1.0, 0.0, 0.0), 1.0),
            (unit(0.0, 1.0, 0.0), 1.0),
            (unit(0.0, 0.0, 1.0), 1.0),
        ];
        assert_eq!(slip_frame(&corner, 40f64.to_radians()).constrained, 3);
        // A 30° crease is one wall at 40°, an edge at 20°.
        let crease = [
            (unit(0.0, 0.0, 1.0), 1.0),
            (unit(0.5, 0.0, 0.75f64.sqrt()), 1.0),
        ];
        assert_eq!(slip_frame(&crease, 40f64.to_radians()).constrained, 1);
        assert_eq!(slip_frame(&crease, 20f64.to_radians()).constrained, 2);
    }

    #[test]
    fn the_bubble_integrals_match_the_simplex_formula() {
        // ∫ λ^α dV / V = 6 α! / (|α| + 3)!
        let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
        let simplex = |alpha: [u32; 4]| {
            6.0 * alpha.iter().map(|&a| fact(a)).product::<f64>()
                / fact(alpha.iter().sum::<u32>() + 3)
        };
        assert!((BUBBLE_MEAN - 256.0 * simplex([1, 1, 1, 1])).abs() < 1e-15);
        assert!((BUBBLE_P1 - 256.0 * simplex([2, 1, 1, 1])).abs() < 1e-15);
        assert!((BUBBLE_SQUARE - 65536.0 * simplex([2, 2, 2, 2])).abs() < 1e-15);
        // ∫|∇b|² = 256² Σ_ab g_a·g_b ∫ Π_{c≠a} λ_c Π_{d≠b} λ_d, with Σ_a g_a = 0.
        let diag = simplex([0, 2, 2, 2]);
        let off = simplex([1, 1, 2, 2]);
        assert!((BUBBLE_GRADIENT - 65536.0 * (diag - off)).abs() < 1e-12);
    }
}
