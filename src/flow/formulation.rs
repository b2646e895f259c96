//! The fibre-field formulation, an input of every model (`[fibres] formulation` in a chapter's
//! inputs.toml), and one entry point that solves any of them on a labelled tetrahedral mesh and
//! returns the continuous fibre field for tractography (§3.3.3, §4.3.2).
//!
//! - `uniform_flux` ([`super::flux`]): a harmonic potential with a uniform normal flux in through
//!   the origin and out through the insertion, zero flux elsewhere (Choi & Blemker 2013, the
//!   Blemker lab's Laplacian method the text cites through Handsfield et al. 2017);
//! - `potential` ([`super::laplace`]): the potential held at 1 on the whole origin and 0 on the
//!   whole insertion, zero flux elsewhere (the reading of the first reproduction; kept, labelled,
//!   as a regression and for comparison);
//! - `stokes` ([`super::stokes`]): the text's literal CFD, a creeping incompressible flow driven by
//!   1 Pa / 0 Pa openings with slip walls.
//!
//! The fibre direction is `−∇φ/|∇φ|` for the potentials and `u/|u|` for the flow, recovered at the
//! nodes and made tangent to the zero-flux walls ([`super::field`]); the origin and insertion
//! faces are not walls.

use serde::{Deserialize, Serialize};

use super::field::FibreField;
use super::flux::solve_uniform_flux;
use super::laplace::solve_laplace;
use super::stokes::{solve_stokes, StokesSettings};
use super::FlowError;
use crate::mesh::TetMesh;

/// How the fibre field is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    UniformFlux,
    Potential,
    Stokes,
}

impl Formulation {
    /// Every formulation, in the order the reports list them.
    pub const ALL: [Formulation; 3] = [
        Formulation::UniformFlux,
        Formulation::Potential,
        Formulation::Stokes,
    ];

    /// The name used in inputs.toml and quantity names.
    pub fn key(self) -> &'static str {
        match self {
            Formulation::UniformFlux => "uniform_flux",
            Formulation::Potential => "potential",
            Formulation::Stokes => "stokes",
        }
    }

    /// A one-line description for reports.
    pub fn description(self) -> &'static str {
        match self {
            Formulation::UniformFlux => {
                "harmonic potential, uniform normal flux in on the origin and out on the insertion \
                 (Choi & Blemker 2013), zero flux elsewhere"
            }
            Formulation::Potential => {
                "harmonic potential held at 1 on the whole origin and 0 on the whole insertion, \
                 zero flux elsewhere"
            }
            Formulation::Stokes => {
                "creeping incompressible flow, 1 Pa / 0 Pa openings on origin / insertion, slip \
                 walls (the text's CFD)"
            }
        }
    }

    /// Parses a key as written in inputs.toml.
    pub fn from_key(key: &str) -> Option<Formulation> {
        Formulation::ALL.into_iter().find(|f| f.key() == key)
    }
}

/// The solver settings of a fibre-field solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldSettings {
    pub formulation: Formulation,
    /// Relative residual of the conjugate gradients (the potentials).
    pub tolerance: f64,
    /// Origin and insertion values of the `potential` formulation (1 and 0 in the text's reading).
    pub origin_potential: f64,
    pub insertion_potential: f64,
    /// The dimensionless Brinkman friction of the `stokes` formulation (`super::stokes`), which
    /// regularises the zero-resistance modes of slip compartments.
    pub stokes_friction: f64,
}

/// The text's CFD viscosity (§3.3.3: 1000 Pa·s).
pub const STOKES_VISCOSITY_PA_S: f64 = 1000.0;

/// A solved fibre field and what the solve reports.
#[derive(Debug, Clone)]
pub struct SolvedField {
    pub formulation: Formulation,
    pub field: FibreField,
    /// CG iterations (potentials) or refinement steps (stokes).
    pub iterations: usize,
    /// CG relative residual (potentials) or componentwise backward error (stokes).
    pub relative_residual: f64,
    /// Flux in through the origin and out through the insertion (1 and 1 for `uniform_flux`; the
    /// discrete fluxes `∫ −∇φ·n dA` for `potential`; volume fluxes for `stokes`).
    pub inflow: f64,
    pub outflow: f64,
}

/// The discrete flux of `−∇φ` out of the faces carrying `labels`, `Σ_f A_f (−∇φ_e)·n_f` with the
/// gradient of the face's tetrahedron.
fn boundary_flux(mesh: &TetMesh, phi: &[f64], labels: &[u32]) -> f64 {
    let gradients = super::laplace::element_gradients(mesh, phi);
    mesh.faces
        .iter()
        .enumerate()
        .filter(|(_, f)| labels.contains(&f.label))
        .map(|(i, f)| -mesh.face_area(i) * gradients[f.tet].dot(&mesh.face_normal(i)))
        .sum()
}

/// Solves the fibre field of `settings.formulation` on `mesh` with the origin faces carrying
/// `origin` labels and the insertion faces `insertion` labels; every other boundary face is a
/// zero-flux (slip) wall.
pub fn solve_field(
    mesh: &TetMesh,
    origin: &[u32],
    insertion: &[u32],
    settings: &FieldSettings,
) -> Result<SolvedField, FlowError> {
    let ends: Vec<u32> = origin.iter().chain(insertion).copied().collect();
    match settings.formulation {
        Formulation::UniformFlux => {
            let p = solve_uniform_flux(mesh, origin, insertion, settings.tolerance)?;
            Ok(SolvedField {
                formulation: settings.formulation,
                field: FibreField::with_walls(mesh, &p.phi, &ends),
                iterations: p.iterations,
                relative_residual: p.relative_residual,
                inflow: p.inflow,
                outflow: p.outflow,
            })
        }
        Formulation::Potential => {
            let dirichlet: Vec<(u32, f64)> = origin
                .iter()
                .map(|&l| (l, settings.origin_potential))
                .chain(insertion.iter().map(|&l| (l, settings.insertion_potential)))
                .collect();
            let p = solve_laplace(mesh, &dirichlet, settings.tolerance)?;
            Ok(SolvedField {
                formulation: settings.formulation,
                field: FibreField::with_walls(mesh, &p.phi, &ends),
                iterations: p.iterations,
                relative_residual: p.relative_residual,
                inflow: -boundary_flux(mesh, &p.phi, origin),
                outflow: boundary_flux(mesh, &p.phi, insertion),
            })
        }
        Formulation::Stokes => {
            let openings: Vec<(u32, f64)> = origin
                .iter()
                .map(|&l| (l, settings.origin_potential))
                .chain(insertion.iter().map(|&l| (l, settings.insertion_potential)))
                .collect();
            let stokes = StokesSettings {
                viscosity: STOKES_VISCOSITY_PA_S,
                friction: settings.stokes_friction,
                ..StokesSettings::default()
            };
            let flow = solve_stokes(mesh, &openings, &[], &stokes)?;
            Ok(SolvedField {
                formulation: settings.formulation,
                field: FibreField::from_flow(
                    mesh,
                    &flow.element_velocity,
                    &flow.node_velocity,
                    &flow.pressure,
                    &ends,
                ),
                iterations: flow.refinement_steps,
                relative_residual: flow.backward_error,
                inflow: flow.inflow,
                outflow: flow.outflow,
            })
        }
    }
}
