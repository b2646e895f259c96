//! The uniform-flux potential of the fibre field (Choi & Blemker 2013; the Blemker lab's Laplacian
//! method that §3.3.3 and §4.3.2 cite through Handsfield et al. 2017): a harmonic potential with a
//! uniform normal flux into the muscle through the origin (attachment) surface and out through the
//! insertion surface, and zero flux through every other face, the walls of the flow guides
//! included.
//!
//! Find `φ` with `Δφ = 0` in `Ω`, `−∂φ/∂n = q_o` (inflow) on the origin `Γ_o`, `∂φ/∂n = q_i`
//! (outflow) on the insertion `Γ_i` and `∂φ/∂n = 0` elsewhere, so that the fibre direction
//! `−∇φ/|∇φ|` enters through `Γ_o` and leaves through `Γ_i`. With `q_o = 1/A_o` and `q_i = 1/A_i`
//! the flux through each is one. A pure Neumann problem has a solution only if the load balances,
//! `q_o A_o = q_i A_i`, and then only up to a constant; the weak form
//! `∫ ∇φ·∇v dV = q_o ∫_{Γ_o} v dA − q_i ∫_{Γ_i} v dA` is discretised with the P1 elements of
//! [`super::laplace`], and the consistent face loads (area / 3 to each node of a triangle) are
//! balanced to round-off.
//!
//! The flow guides of chapter 3 are slits that cut the muscle into parts that share no node, and
//! each part is a Neumann problem of its own: its load must balance by itself. The origin flux
//! density is uniform over the whole origin, `q_o = 1/A_o`, so a part takes in `A_o,c / A_o`; its
//! outflow is spread uniformly over its own share of the insertion, `q_i,c = (A_o,c / A_o) / A_i,c`
//! (equal to `1/A_i` when the parts divide both surfaces in the same proportions, as the guides of
//! §3.3.2 do). [`FluxPotential::part_imbalance`] reports how far each part's share of the
//! insertion differs from its share of the origin. Each part's constant is fixed by holding its
//! lowest-numbered insertion node at zero (the equation dropped there is redundant once the load
//! balances, and the round-off left in the balance goes to it); the solve is the Jacobi-preconditioned conjugate gradient of [`super::sparse`].
//! A part that touches the origin but not the insertion (or the reverse) has no solution and is an
//! error; a part that touches neither carries no flow (`φ = 0`).

use super::laplace::assemble_stiffness;
use super::sparse::conjugate_gradient;
use super::FlowError;
use crate::mesh::TetMesh;

/// A solved uniform-flux potential.
#[derive(Debug, Clone, PartialEq)]
pub struct FluxPotential {
    pub phi: Vec<f64>,
    pub iterations: usize,
    pub relative_residual: f64,
    /// Total flux into the origin and out of the insertion (each 1 by construction).
    pub inflow: f64,
    pub outflow: f64,
    /// The origin and insertion areas, mm².
    pub origin_area: f64,
    pub insertion_area: f64,
    /// Connected parts of the mesh that carry flow.
    pub parts: usize,
    /// Largest relative difference, over the parts, between a part's share of the insertion area
    /// and its share of the origin area (0 for one part).
    pub part_imbalance: f64,
}

/// The consistent nodal loads `∫_Γ N_a dA` of the faces carrying one of `labels`, and their area.
fn face_loads(mesh: &TetMesh, labels: &[u32]) -> Result<(Vec<f64>, f64), FlowError> {
    let mut load = vec![0.0; mesh.nodes.len()];
    let mut area = 0.0;
    for &label in labels {
        let mut found = false;
        for (f, face) in mesh.faces.iter().enumerate() {
            if face.label != label {
                continue;
            }
            found = true;
            let a = mesh.face_area(f);
            area += a;
            for &node in &face.nodes {
                load[node] += a / 3.0;
            }
        }
        if !found {
            return Err(FlowError::MissingLabel { label });
        }
    }
    Ok((load, area))
}

/// Solves the uniform-flux potential (see the module documentation) with origin faces carrying
/// `origin` labels and insertion faces `insertion` labels, by P1 finite elements and CG to
/// `rel_tol`.
pub fn solve_uniform_flux(
    mesh: &TetMesh,
    origin: &[u32],
    insertion: &[u32],
    rel_tol: f64,
) -> Result<FluxPotential, FlowError> {
    if origin.is_empty() || insertion.is_empty() {
        return Err(FlowError::NoFluxSurface);
    }
    if !(rel_tol.is_finite() && rel_tol > 0.0 && rel_tol < 1.0) {
        return Err(FlowError::BadTolerance(rel_tol));
    }
    if let Some(&label) = origin.iter().find(|l| insertion.contains(l)) {
        return Err(FlowError::SharedFluxLabel { label });
    }
    let (origin_load, origin_area) = face_loads(mesh, origin)?;
    let (insertion_load, insertion_area) = face_loads(mesh, insertion)?;
    let k = assemble_stiffness(mesh)?;
    let n = mesh.nodes.len();
    let (part, parts) = mesh.node_parts();
    // Each part's origin and insertion areas (a node's load is a third of each face at it).
    let mut part_origin = vec![0.0; parts];
    let mut part_insertion = vec![0.0; parts];
    for a in 0..n {
        if part[a] != usize::MAX {
            part_origin[part[a]] += origin_load[a];
            part_insertion[part[a]] += insertion_load[a];
        }
    }
    let mut flowing = 0;
    let mut part_imbalance: f64 = 0.0;
    for c in 0..parts {
        match (part_origin[c] > 0.0, part_insertion[c] > 0.0) {
            (true, true) => {
                flowing += 1;
                let share_o = part_origin[c] / origin_area;
                let share_i = part_insertion[c] / insertion_area;
                part_imbalance = part_imbalance.max((share_i - share_o).abs() / share_o);
            }
            (false, false) => {}
            _ => return Err(FlowError::UnbalancedPart { part: c }),
        }
    }
    // The load: q_o = 1/A_o in on the origin; each part's inflow out uniformly over its insertion.
    let mut b = vec![0.0; n];
    let mut inflow = 0.0;
    let mut outflow = 0.0;
    for a in 0..n {
        let c = part[a];
        if c == usize::MAX || part_origin[c] == 0.0 {
            continue;
        }
        let q_o = 1.0 / origin_area;
        let q_i = (part_origin[c] / origin_area) / part_insertion[c];
        b[a] = q_o * origin_load[a] - q_i * insertion_load[a];
        inflow += q_o * origin_load[a];
        outflow += q_i * insertion_load[a];
    }
    // Pin one insertion node per flowing part; hold still parts and unused nodes at zero.
    let mut fixed = vec![false; n];
    let mut pinned = vec![false; parts];
    for a in 0..n {
        let c = part[a];
        if c == usize::MAX || part_origin[c] == 0.0 {
            fixed[a] = true;
        } else if !pinned[c] && insertion_load[a] > 0.0 {
            pinned[c] = true;
            fixed[a] = true;
        }
    }
    // The pinned rows are dropped: with a balanced load their equations follow from the others,
    // and the round-off left in a part's balance goes to them.
    for a in 0..n {
        if fixed[a] {
            b[a] = 0.0;
        }
    }
    let mut phi = vec![0.0; n];
    let free = fixed.iter().filter(|f| !**f).count();
    let report = conjugate_gradient(&k, &b, &fixed, &mut phi, rel_tol, 4 * free + 100);
    if !report.converged {
        return Err(FlowError::NotConverged {
            iterations: report.iterations,
            relative_residual: report.relative_residual,
        });
    }
    Ok(FluxPotential {
        phi,
        iterations: report.iterations,
        relative_residual: report.relative_residual,
        inflow,
        outflow,
        origin_area,
        insertion_area,
        parts: flowing,
        part_imbalance,
    })
}
