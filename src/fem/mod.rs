//! Nonlinear quasi-static finite elements for muscle and aponeurosis (§4.3.3), FEBio-compatible.
//!
//! Equilibrium `R(u) = f_ext(t) − f_int(u) = 0` is solved, per `Control::algorithm`, by the
//! robust Newton–Raphson with the consistent tangent and automatic cut-back that the chapters use
//! (`solver`), or by FEBio's quasi-Newton and time stepper as FEBio 4 runs a `.feb` file
//! (`solver::quasi_newton`, `solver::stepper`), both with FEBio's convergence norms. Materials (`material`, `muscle`, `invariants`, `tensor`) follow FEBio 4's
//! equations exactly; TET4 is FEBio's one-point displacement element and HEX8 its three-field
//! (mean dilatation) element for uncoupled materials, plain 2×2×2 Gauss for coupled ones
//! (`element`). The stiffness lives on a fixed sparse pattern with reused symbolic
//! factorisations, Cholesky first, symmetric indefinite `LBLᵀ` and LU as fallbacks (`sparse`).
//! `feb` reads FEBio 4.0 input, `logfile` writes FEBio-format logfiles and runs `.feb` files,
//! `continuation` moves a converged state to other material parameters at a fixed time (the
//! stiffness sweep of §4.3.7), `writer` writes `.feb` and VTK `.vtu`, `locate` carries points with the mesh, `block` and
//! `slab` build verification meshes and the pennate slab.
//!
//! Use from code (chapter 4):
//!
//! ```no_run
//! use fascicle::fem::slab::{pennate_slab, SlabParams};
//! use fascicle::fem::solve;
//! let model = pennate_slab(&SlabParams::default()); // or build a `Model` field by field
//! let mut half = None;
//! let solution = solve(&model, &mut |step| {
//!     if (step.time - 0.5).abs() < 1e-12 {
//!         half = Some(step.clone()); // displacements, element stress, J and F at 50 % activation
//!     }
//! });
//! ```
//!
//! From an FEBio file: [`run_feb_file`]`(path, out_dir)` writes the requested logfiles and returns
//! the solution norm that `febio4 -task=test` prints.

pub mod block;
pub mod continuation;
pub mod element;
pub mod feb;
pub mod invariants;
pub mod locate;
pub mod logfile;
pub mod material;
pub mod model;
pub mod muscle;
pub mod ogden;
pub mod slab;
pub mod solver;
pub mod sparse;
pub mod tensor;
pub mod writer;
pub(crate) mod xml;

pub use continuation::{continue_materials, ContinuationControl, Continued};
pub use feb::{decode_feb, parse_feb, read_feb, FebFile, LogRequest, LogTarget};
pub use logfile::{run_feb_file, run_feb_file_as, FebRun, StepSummary};
pub use material::{
    ActiveShape, CoupledMaterial, DevMaterial, FiberExpLinear, FiberExpPow, Material,
    PrescribedActive,
};
pub use model::{
    Algorithm, Control, ElementBlock, ElementKind, Extend, FixedBc, Interpolation, LoadCurve,
    Model, NodalLoad, OutputLevel, Param, PrescribedBc, QuasiNewton, Strategy,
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
