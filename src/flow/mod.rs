//! The fibre field: a Laplace potential solved by P1 finite elements (the "Laplacian CFD" of
//! §3.3.3 and §4.3.2), and the fibre direction −∇φ/|∇φ|.
//!
//! The dissertation's Autodesk CFD runs are Stokes flows at high viscosity (1000 Pa·s) with slip
//! walls and pressures 1 Pa / 0 Pa on the origin and insertion aponeuroses. Such a creeping,
//! irrotational flow is a potential flow, `u ∝ −∇φ` with `Δφ = 0`, `φ = 1` on the origin surface,
//! `φ = 0` on the insertion surface and `∂φ/∂n = 0` elsewhere (slip walls, and the walls of the
//! 0.5 mm slits that served as "flow guides" in chapter 3). [`laplace`] solves that problem;
//! [`field`] turns the potential into a continuous unit direction field for tractography.

pub mod field;
pub mod laplace;
pub mod sparse;

pub use crate::mesh::Location;
pub use field::FibreField;
pub use laplace::{element_gradients, solve_laplace, Potential};

/// Why a fibre-field solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlowError {
    #[error("at least one Dirichlet label (surface label, value) is needed, none was given")]
    NoDirichlet,
    #[error("no boundary face carries the Dirichlet label {label}; label the faces first")]
    MissingLabel { label: u32 },
    #[error("the Dirichlet value {value} on label {label} is not finite")]
    NotFiniteValue { label: u32, value: f64 },
    #[error("the relative tolerance must be finite and in (0, 1), got {0}")]
    BadTolerance(f64),
    #[error(
        "tetrahedron {tet} has non-positive volume {volume}; the mesh must be positively oriented"
    )]
    InvertedElement { tet: usize, volume: f64 },
    #[error("conjugate gradients did not converge: relative residual {relative_residual} after {iterations} iterations")]
    NotConverged {
        iterations: usize,
        relative_residual: f64,
    },
}
