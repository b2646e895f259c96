//! Nonlinear quasi-static finite elements for muscle and aponeurosis (§4.3.3), FEBio-compatible.
//!
//! Equilibrium `R(u) = f_ext(t) − f_int(u) = 0` is solved by Newton–Raphson with the consistent
//! tangent, load stepping along load curves with automatic cut-back, and FEBio's convergence
//! norms. Materials (`material`, `muscle`) follow FEBio 4's equations exactly; TET4 is FEBio's
//! one-point displacement element and HEX8 its three-field (mean dilatation) element for
//! uncoupled materials (`element`). `feb` reads FEBio 4.0 input, `logfile` writes FEBio-format
//! logfiles, `writer` writes `.feb` and VTK `.vtu`.
//!
//! Entry points: build a [`Model`] and call [`solve`], or [`run_feb_file`] for an FEBio file.

pub mod block;
pub mod element;
pub mod feb;
pub mod invariants;
pub mod locate;
pub mod logfile;
pub mod material;
pub mod model;
pub mod muscle;
pub mod slab;
pub mod solver;
pub mod sparse;
pub mod tensor;
pub mod writer;
mod xml;

pub use feb::{parse_feb, read_feb, FebFile, LogRequest, LogTarget};
pub use logfile::{run_feb_file, FebRun, StepSummary};
pub use material::{CoupledMaterial, DevMaterial, FiberExpPow, Material};
pub use model::{
    Control, ElementBlock, ElementKind, FixedBc, Interpolation, LoadCurve, Model, NodalLoad, Param,
    PrescribedBc,
};
pub use muscle::MuscleParams;
pub use solver::{linearize, solve, IterationRecord, Linearization, Solution, StepResult};
pub use writer::{write_feb, write_vtu};

/// Errors of the finite-element core.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    /// A bad `.feb` input: what, where.
    #[error("{file}:{line}: <{tag}>: {message}")]
    Input {
        /// File (or "<string>").
        file: String,
        /// 1-based line.
        line: usize,
        /// The tag concerned.
        tag: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// An inconsistent model built from code.
    #[error("invalid model: {0}")]
    Model(String),
    /// The load stepping found no equilibrium path.
    #[error(
        "no convergence at step {step}, time {time} (dt {dt}): {reason}\n{}",
        format_history(history)
    )]
    NoConvergence {
        /// The step that failed (1-based).
        step: usize,
        /// The time it tried to reach.
        time: f64,
        /// The last step size tried.
        dt: f64,
        /// Why the last attempt failed.
        reason: String,
        /// Residual history of the last attempt.
        history: Vec<IterationRecord>,
    },
    /// A linear-algebra failure.
    #[error("linear solve failed: {0}")]
    LinearSolve(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS message.
        message: String,
    },
}

fn format_history(h: &[IterationRecord]) -> String {
    let mut s = String::from("iter  |R|^2  |du|^2  |E|  s  K\n");
    for r in h {
        s.push_str(&format!(
            "{:4}  {:.6e}  {:.6e}  {:.6e}  {:.3}  {}\n",
            r.iteration,
            r.residual_norm2,
            r.increment_norm2,
            r.energy,
            r.line_search,
            if r.indefinite { "indefinite" } else { "SPD" }
        ));
    }
    s
}
