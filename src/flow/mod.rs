//! The fibre field of a muscle (the "Laplacian flow" of §3.3.3 and §4.3.2): a field solved on
//! the muscle mesh whose streamlines run from the fibres' origin surface to their insertion
//! surface, with the fibre direction −∇φ/|∇φ| (potentials) or u/|u| (flow).
//!
//! The boundary conditions decide the field. The text ran Autodesk CFD: a creeping flow with
//! 1 Pa / 0 Pa on the origin / insertion aponeuroses and slip walls elsewhere. A Stokes flow
//! driven by pressures is not a potential flow (for `u = −∇φ` with harmonic `φ`, Stokes gives
//! `∇p = 0`), and a potential held at 1 / 0 on the whole aponeuroses short-circuits through the
//! thickness where they face each other, giving non-pennate fibres. The Blemker lab's Laplacian
//! method (Choi & Blemker 2013) prescribes a uniform flux on the attachment areas instead. All
//! three are here, chosen per model by [`Formulation`] ([`formulation`]): [`flux`] (uniform
//! flux), [`laplace`] (1 / 0 values) and [`stokes`] (the flow); [`field`] turns any of them into
//! a continuous unit direction field for tractography.

pub mod field;
pub mod flux;
pub mod formulation;
pub mod laplace;
pub mod sparse;
pub mod stokes;

pub use crate::mesh::Location;
pub use field::FibreField;
pub use flux::{solve_uniform_flux, FluxPotential};
pub use formulation::{solve_field, FieldSettings, Formulation, SolvedField};
pub use laplace::{element_gradients, potential_of_directions, solve_laplace, Potential};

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
    #[error("the uniform-flux formulation needs at least one origin and one insertion label")]
    NoFluxSurface,
    #[error("label {label} is listed both as origin and as insertion")]
    SharedFluxLabel { label: u32 },
    #[error(
        "connected part {part} of the mesh touches only one of the origin and insertion surfaces, \
         so no flow can pass through it (a flow guide or cut isolates it)"
    )]
    UnbalancedPart { part: usize },
    #[error("the Stokes flow: {0}")]
    Stokes(#[from] stokes::StokesError),
    #[error("conjugate gradients did not converge: relative residual {relative_residual} after {iterations} iterations")]
    NotConverged {
        iterations: usize,
        relative_residual: f64,
    },
}
