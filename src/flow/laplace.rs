//! The Laplace potential of the fibre field by linear (P1) tetrahedral finite elements
//! (§3.3.3: 1 Pa at the proximal, 0 Pa at the distal aponeurosis, slip elsewhere; §4.3.2 the same
//! on the origin and insertion aponeuroses).
//!
//! Weak form: find `φ` with `φ = g` on the Dirichlet faces such that `∫ ∇φ·∇v dV = 0` for every
//! test function `v` vanishing there; the zero-flux condition on every other face (outer slip walls
//! and the walls of slits) is natural. With barycentric shape functions `λᵢ` of a tetrahedron of
//! volume `V` and `J = [x₁ − x₀, x₂ − x₀, x₃ − x₀]`, `∇λ₁..₃` are the rows of `J⁻¹`,
//! `∇λ₀ = −Σ∇λₖ`, and the element stiffness is `Kᵢⱼ = V ∇λᵢ·∇λⱼ`. P1 elements reproduce linear
//! potentials exactly, on any mesh. The reduced system `K_ff φ_f = −K_fd g_d` is solved by
//! Jacobi-preconditioned conjugate gradients ([`super::sparse`]).

use nalgebra::{Matrix3, Vector3};

use super::sparse::{conjugate_gradient, CsrMatrix};
use super::FlowError;
use crate::mesh::TetMesh;

/// A solved potential: its nodal values, the CG iterations and the final relative residual.
#[derive(Debug, Clone, PartialEq)]
pub struct Potential {
    pub phi: Vec<f64>,
    pub iterations: usize,
    pub relative_residual: f64,
}

/// Gradients of the four barycentric shape functions of tetrahedron `t` (`None` if degenerate).
pub(crate) fn shape_gradients(mesh: &TetMesh, t: usize) -> Option<[Vector3<f64>; 4]> {
    let [a, b, c, d] = mesh.tets[t].map(|n| mesh.nodes[n]);
    let inv = Matrix3::from_columns(&[b - a, c - a, d - a]).try_inverse()?;
    let g1: Vector3<f64> = inv.row(0).transpose();
    let g2: Vector3<f64> = inv.row(1).transpose();
    let g3: Vector3<f64> = inv.row(2).transpose();
    Some([-(g1 + g2 + g3), g1, g2, g3])
}

/// The P1 stiffness matrix of the whole mesh (errors on inverted or flat elements).
pub fn assemble_stiffness(mesh: &TetMesh) -> Result<CsrMatrix, FlowError> {
    let mut k = CsrMatrix::pattern(mesh.nodes.len(), &mesh.tets);
    for (t, tet) in mesh.tets.iter().enumerate() {
        let volume = mesh.tet_volume(t);
        let grads = match shape_gradients(mesh, t) {
            Some(g) if volume > 0.0 => g,
            _ => return Err(FlowError::InvertedElement { tet: t, volume }),
        };
        for i in 0..4 {
            for j in 0..4 {
                k.add(tet[i], tet[j], volume * grads[i].dot(&grads[j]));
            }
        }
    }
    Ok(k)
}

/// Solve −Δφ = 0 with φ = value on faces carrying each label of `dirichlet` (their nodes), zero
/// flux elsewhere (natural BC, also on slit walls), by P1 finite elements, preconditioned CG
/// (Jacobi; deterministic, sequential reductions) to `rel_tol`.
///
/// A node on faces of two Dirichlet labels takes the value of the label listed first. Nodes of no
/// tetrahedron keep φ = 0. CG starts from zero and may take up to `2 n + 100` iterations.
pub fn solve_laplace(
    mesh: &TetMesh,
    dirichlet: &[(u32, f64)],
    rel_tol: f64,
) -> Result<Potential, FlowError> {
    if dirichlet.is_empty() {
        return Err(FlowError::NoDirichlet);
    }
    if !(rel_tol.is_finite() && rel_tol > 0.0 && rel_tol < 1.0) {
        return Err(FlowError::BadTolerance(rel_tol));
    }
    let n = mesh.nodes.len();
    let mut fixed = vec![false; n];
    let mut phi = vec![0.0; n];
    for &(label, value) in dirichlet {
        if !value.is_finite() {
            return Err(FlowError::NotFiniteValue { label, value });
        }
        let mut found = false;
        for face in mesh.faces.iter().filter(|f| f.label == label) {
            found = true;
            for &node in &face.nodes {
                if !fixed[node] {
                    fixed[node] = true;
                    phi[node] = value;
                }
            }
        }
        if !found {
            return Err(FlowError::MissingLabel { label });
        }
    }
    let k = assemble_stiffness(mesh)?;
    // Nodes outside every element have an empty row: hold them at zero.
    for (i, f) in fixed.iter_mut().enumerate() {
        if k.row_start[i] == k.row_start[i + 1] {
            *f = true;
        }
    }
    // b = −K g on the free rows, with g the Dirichlet values (zero elsewhere).
    let mut kg = vec![0.0; n];
    k.mul_into(&phi, &mut kg);
    let b: Vec<f64> = kg
        .iter()
        .zip(&fixed)
        .map(|(&v, &f)| if f { 0.0 } else { -v })
        .collect();
    let free = fixed.iter().filter(|f| !**f).count();
    let report = conjugate_gradient(&k, &b, &fixed, &mut phi, rel_tol, 2 * free + 100);
    if !report.converged {
        return Err(FlowError::NotConverged {
            iterations: report.iterations,
            relative_residual: report.relative_residual,
        });
    }
    Ok(Potential {
        phi,
        iterations: report.iterations,
        relative_residual: report.relative_residual,
    })
}

/// The gradient of the P1 interpolant of `phi` in each tetrahedron (zero in a degenerate one).
pub fn element_gradients(mesh: &TetMesh, phi: &[f64]) -> Vec<Vector3<f64>> {
    (0..mesh.tets.len())
        .map(|t| match shape_gradients(mesh, t) {
            Some(g) => (0..4).map(|i| phi[mesh.tets[t][i]] * g[i]).sum(),
            None => Vector3::zeros(),
        })
        .collect()
}

/// The potential whose gradient best matches a given direction field: `φ` minimising
/// `∫ |∇φ + d|² dV` over P1 functions (so that `−∇φ` follows `d`), that is
/// `∫ ∇φ·∇v dV = −∫ d·∇v dV`, with `φ = 0` at the lowest-numbered node of each connected part
/// (the constant the minimum leaves free). For a field that is a gradient, `d = −∇ψ`, it returns
/// `ψ` up to those constants. Tracts of a field read from a file without a potential measure
/// their progress by it.
pub fn potential_of_directions(
    mesh: &TetMesh,
    directions: &[Vector3<f64>],
) -> Result<Vec<f64>, FlowError> {
    let k = assemble_stiffness(mesh)?;
    let n = mesh.nodes.len();
    let mut b = vec![0.0; n];
    for (t, tet) in mesh.tets.iter().enumerate() {
        let Some(g) = shape_gradients(mesh, t) else {
            continue;
        };
        let v = mesh.tet_volume(t);
        for (i, &node) in tet.iter().enumerate() {
            b[node] -= v * directions[t].dot(&g[i]);
        }
    }
    let (part, parts) = mesh.node_parts();
    let mut fixed = vec![false; n];
    let mut pinned = vec![false; parts];
    for a in 0..n {
        if part[a] == usize::MAX {
            fixed[a] = true;
        } else if !pinned[part[a]] {
            pinned[part[a]] = true;
            fixed[a] = true;
        }
        if fixed[a] {
            b[a] = 0.0;
        }
    }
    let mut phi = vec![0.0; n];
    conjugate_gradient(&k, &b, &fixed, &mut phi, 1e-12, 20 * n + 100);
    Ok(phi)
}
