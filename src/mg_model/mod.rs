//! The MG model shared by chapters 4, 5 and 6 (§4.3.2-4.3.5): the MRI-style reconstruction
//! (`crate::geometry::mg`), its mesh, Laplace fibre field and tracts (`relaxed`), the FE
//! contraction with the deformed fascicles (`contraction`), the measured geometry (`measure`) and
//! the simulated ultrasound of both states (`imaging`). Its inputs are one file,
//! `chapters/mg_model/inputs.toml` (`inputs::ModelInputs`), so every chapter sees the same model;
//! [`MgModel::build`] builds it through the step cache (steps `mg/relaxed`, `mg/contraction` and,
//! when Table 4.2 B's contraction stops before the evaluation activation, the labelled
//! calibration `mg/contraction_calibrated` of `[fe.calibration]`), so within a run and across runs
//! each expensive step is computed once.

pub mod contraction;
pub mod export;
pub mod imaging;
pub mod inputs;
pub mod measure;
pub mod relaxed;

use crate::cache::Context;
use crate::geometry::mg::{MgSolid, Region, SurfaceLabel, SurfaceSampling};
use contraction::FeResult;
pub use inputs::ModelInputs;
use nalgebra::Vector3;
use relaxed::RunResult;

/// One deformed state of the model.
#[derive(Debug, Clone)]
pub struct State {
    /// The complete tracts, deformed (same order and point count as the relaxed ones).
    pub fascicles: Vec<Vec<Vector3<f64>>>,
    /// Deformed muscle-interface samples (`MgModel::superficial_surface`), superficial and deep.
    pub superficial: Vec<Vector3<f64>>,
    pub deep: Vec<Vector3<f64>>,
    /// 3D pennation (definition iii) of each fascicle, degrees (90° where no angle was formed).
    pub pa_deg: Vec<f64>,
}

/// The built model: relaxed tracts, contraction, and the geometry the probe sees.
pub struct MgModel {
    pub inputs: ModelInputs,
    /// `chapters/mg_model/inputs.toml` and its SHA-256, for the manifest.
    pub input_hash: (String, String),
    pub solid: MgSolid,
    /// The as-described relaxed run (polylines kept).
    pub relaxed: RunResult,
    /// The FE contraction with Table 4.2 B's materials (as described).
    pub fe: FeResult,
    /// The labelled calibrated contraction (`[fe.calibration]`), present only when `fe` stopped
    /// before the evaluation activation (it is solved beside `fe` when `fe` is not cached yet, and
    /// used only then); when present, the contracted states come from it.
    pub calibrated: Option<FeResult>,
    /// The relaxed complete tracts as points, and their 3D pennation (definition iii, degrees;
    /// 90° where no angle was formed).
    pub relaxed_fascicles: Vec<Vec<Vector3<f64>>>,
    pub relaxed_pa_deg: Vec<f64>,
    /// The superficial and deep muscle interfaces, sampled `[probe] surface_sample_mm` apart:
    /// what the probe fits its aponeurosis lines through.
    pub superficial_surface: SurfaceSampling,
    pub deep_surface: SurfaceSampling,
    /// Relaxed muscle-interface samples.
    pub superficial: Vec<Vector3<f64>>,
    pub deep: Vec<Vector3<f64>>,
    /// The probe's reference point: the middle of the full mesh's bounding box.
    pub reference: Vector3<f64>,
    /// The contracted state at the evaluation activation, and at full activation, when the FE
    /// run they come from ([`MgModel::contraction`]) reached them.
    pub contracted: Option<State>,
    pub full: Option<State>,
}

fn points(p: &[[f64; 3]]) -> Vec<Vector3<f64>> {
    p.iter().map(|q| Vector3::new(q[0], q[1], q[2])).collect()
}

fn angles(a: &[Option<f64>]) -> Vec<f64> {
    a.iter().map(|a| a.unwrap_or(90.0)).collect()
}

/// Why the shared model could not be built: a bad input (exit 2) or a failed computation. The
/// chapters take it as their own error (`From` in `chapter.rs`).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Input(#[from] crate::inputs::InputError),
    #[error("{step}: {message}")]
    Compute { step: String, message: String },
}

impl ModelError {
    pub fn compute(step: &str, message: impl std::fmt::Display) -> ModelError {
        ModelError::Compute {
            step: step.into(),
            message: message.to_string(),
        }
    }
}

/// An input error in the model's file, naming `key`.
pub fn input_error(ctx: &Context, key: &str, expected: impl Into<String>) -> ModelError {
    ModelError::Input(crate::inputs::InputError::new(
        &ctx.chapter_dir(inputs::FOLDER).join("inputs.toml"),
        key,
        expected,
    ))
}

/// The relaxed run of `spec` through the cache (a geometry that cannot be built is an input
/// error of `[geometry]`).
pub fn cached_run(
    ctx: &Context,
    step: &str,
    spec: &relaxed::RunSpec,
) -> Result<RunResult, ModelError> {
    ctx.cache
        .get_or_compute(step, spec, || relaxed::run(spec))
        .map_err(|e| match e {
            relaxed::RunError::Solid(s) => {
                input_error(ctx, "geometry", format!("a buildable solid ({step}): {s}"))
            }
            other => ModelError::compute(step, other),
        })
}

/// The FE contraction of `spec` (whose relaxed run is `relaxed`) through the cache.
pub fn cached_contraction(
    ctx: &Context,
    step: &str,
    spec: &contraction::FeSpec,
    relaxed: &RunResult,
) -> Result<FeResult, ModelError> {
    cached_contraction_with(ctx, step, spec, relaxed, &|_, _, _| {})
}

/// Work that needs only a contraction's state at the evaluation activation (a sweep continued
/// from it, §4.3.7), given the run's spec, its result so far and the relaxed run. When a
/// contraction is solved in this build, the work starts as soon as that state is solved, beside
/// the rest of the ramp (`contraction::run_with`), and the build waits for it; it is a prefetch
/// whose results go through the step cache, so the chapter that asked for it reads them back
/// (and computes them itself when the contraction came from the cache). Speculative: it also
/// runs for a contraction that the model ends up not using.
pub type EvaluationWork<'a> = dyn Fn(&contraction::FeSpec, &FeResult, &RunResult) + Sync + 'a;

/// [`cached_contraction`], starting `early` beside the solve when the contraction is computed.
fn cached_contraction_with(
    ctx: &Context,
    step: &str,
    spec: &contraction::FeSpec,
    relaxed: &RunResult,
    early: &EvaluationWork,
) -> Result<FeResult, ModelError> {
    // The step is looked up (and its lock waited for) on the calling thread; only the solve,
    // with the work it starts, runs in the scope.
    ctx.cache
        .get_or_compute(step, spec, || {
            rayon::scope(|scope| {
                let on_evaluation = |so_far: &FeResult| {
                    let so_far = so_far.clone();
                    scope.spawn(move |_| early(spec, &so_far, relaxed));
                };
                contraction::run_with(spec, relaxed, &on_evaluation)
            })
        })
        .map_err(|e| ModelError::compute(step, e))
}

/// The continuation of `base` (the state `spec` continues from: the result of the run
/// `spec.base`, or of the previous link of its chain) to the next aponeurosis modulus of
/// `spec.path_e_mpa` (`contraction::continue_modulus`), computed or taken from the cache under
/// `step`.
pub fn cached_continuation(
    ctx: &Context,
    step: &str,
    spec: &contraction::ContinuedSpec,
    base: &FeResult,
    relaxed: &RunResult,
) -> Result<FeResult, ModelError> {
    ctx.cache
        .get_or_compute(step, spec, || {
            contraction::continue_modulus(spec, base, relaxed)
        })
        .map_err(|e| ModelError::compute(step, e))
}

/// The deformed states of `fe` at the evaluation activation and at t = 1, when it reached them
/// with every one of the `n` fascicles and every node of the two interfaces.
fn deformed_states(
    fe: &FeResult,
    n: usize,
    superficial: &SurfaceSampling,
    deep: &SurfaceSampling,
) -> (Option<State>, Option<State>) {
    let contracted = match (
        superficial.points(&points(&fe.half_superficial)),
        deep.points(&points(&fe.half_deep)),
    ) {
        (Some(superficial), Some(deep)) if fe.half.len() == n => Some(State {
            fascicles: fe.half.iter().map(|t| points(t)).collect(),
            superficial,
            deep,
            pa_deg: angles(&fe.half_pa_deg),
        }),
        _ => None,
    };
    // The interface vertices are recorded at the evaluation activation only; at t = 1 the
    // fascicles and their pennation are what the chapters use.
    let full = (fe.full.len() == n).then(|| State {
        fascicles: fe.full.iter().map(|t| points(t)).collect(),
        superficial: Vec::new(),
        deep: Vec::new(),
        pa_deg: angles(&fe.full_pa_deg),
    });
    (contracted, full)
}

impl MgModel {
    /// The FE run the contracted states come from: the calibrated one when it was run, else
    /// the Table 4.2 B one.
    pub fn contraction(&self) -> &FeResult {
        self.calibrated.as_ref().unwrap_or(&self.fe)
    }

    /// Whether the contracted states come from the labelled calibration.
    pub fn is_calibrated(&self) -> bool {
        self.calibrated.is_some()
    }

    /// The FE spec of [`MgModel::contraction`] with aponeurosis modulus `e_mpa` (for sweeps
    /// that vary it, §4.3.7).
    pub fn contraction_spec(&self, e_mpa: f64) -> contraction::FeSpec {
        match (&self.calibrated, self.inputs.calibrated_spec(e_mpa)) {
            (Some(_), Some(spec)) => spec,
            _ => self.inputs.fe_spec(e_mpa),
        }
    }

    /// The same model contracted by another FE result of the same relaxed run (e.g. a sweep of
    /// a material parameter, §4.3.7); `calibrated` says whether `fe` is a calibrated run.
    pub fn with_contraction(&self, fe: FeResult, calibrated: bool) -> MgModel {
        let (contracted, full) = deformed_states(
            &fe,
            self.relaxed_fascicles.len(),
            &self.superficial_surface,
            &self.deep_surface,
        );
        MgModel {
            inputs: self.inputs.clone(),
            input_hash: self.input_hash.clone(),
            solid: self.solid.clone(),
            relaxed: self.relaxed.clone(),
            fe: if calibrated {
                self.fe.clone()
            } else {
                fe.clone()
            },
            calibrated: calibrated.then_some(fe),
            relaxed_fascicles: self.relaxed_fascicles.clone(),
            relaxed_pa_deg: self.relaxed_pa_deg.clone(),
            superficial_surface: self.superficial_surface.clone(),
            deep_surface: self.deep_surface.clone(),
            superficial: self.superficial.clone(),
            deep: self.deep.clone(),
            reference: self.reference,
            contracted,
            full,
        }
    }

    /// Loads `chapters/mg_model/inputs.toml` and builds the model (cached steps).
    pub fn build(ctx: &Context) -> Result<MgModel, ModelError> {
        MgModel::build_with(ctx, &|_, _, _| {})
    }

    /// [`MgModel::build`], starting `early` as soon as a contraction solved in this build
    /// reaches the evaluation activation ([`EvaluationWork`]).
    pub fn build_with(ctx: &Context, early: &EvaluationWork) -> Result<MgModel, ModelError> {
        let (inputs, input_hash) = ModelInputs::load(ctx)?;
        MgModel::from_inputs(ctx, inputs, input_hash, early)
    }

    /// Builds the model of `inputs` (cached steps), starting `early` as [`MgModel::build_with`].
    pub fn from_inputs(
        ctx: &Context,
        inputs: ModelInputs,
        input_hash: (String, String),
        early: &EvaluationWork,
    ) -> Result<MgModel, ModelError> {
        let solid = MgSolid::new(&inputs.geometry)
            .map_err(|e| input_error(ctx, "geometry", format!("a buildable solid: {e}")))?;
        ctx.say("  the MG model: mesh, fibre field and tracts (as described)");
        let spec = inputs.described();
        let relaxed = cached_run(ctx, "mg/relaxed", &spec)?;
        ctx.say("  the MG model: FE contraction (§4.3.3)");
        let e = inputs.fe.aponeurosis.youngs_modulus_mpa;
        let fe_spec = inputs.fe_spec(e);
        let calibrated_spec = inputs.calibrated_spec(e);
        let calibrate = |spec: &contraction::FeSpec| {
            cached_contraction_with(ctx, "mg/contraction_calibrated", spec, &relaxed, early)
        };
        let fe = cached_contraction_with(ctx, "mg/contraction", &fe_spec, &relaxed, early)?;
        let half = inputs.fe.evaluation_time();
        // The labelled calibration is solved only when Table 4.2 B's run stopped before the
        // evaluation activation.
        let calibrated = match calibrated_spec {
            Some(spec) if fe.reached_time < half => {
                ctx.say(
                    "  the MG model: Table 4.2 B's contraction stopped early; the labelled calibration [fe.calibration]",
                );
                Some(calibrate(&spec)?)
            }
            _ => None,
        };
        let mesh = solid.mesh(
            relaxed::resolution(&spec),
            &[Region::Muscle, Region::SuperficialApo, Region::DeepApo],
        );
        let spacing = inputs.probe.surface_sample_mm;
        let superficial_surface =
            solid.surface_sampling(&mesh.grid, SurfaceLabel::SuperficialInterface, spacing);
        let deep_surface = solid.surface_sampling(&mesh.grid, SurfaceLabel::DeepInterface, spacing);
        let superficial = superficial_surface.relaxed_points();
        let deep = deep_surface.relaxed_points();
        let reference = crate::ultrasound::reference_point(&mesh.hex.nodes)
            .ok_or_else(|| ModelError::compute("mg/reference", "an empty or non-finite mesh"))?;
        let relaxed_fascicles = relaxed.complete_polylines();
        let relaxed_pa_deg = relaxed
            .complete
            .iter()
            .map(|t| t.pa_mean_deg().unwrap_or(90.0))
            .collect();
        let (contracted, full) = deformed_states(
            calibrated.as_ref().unwrap_or(&fe),
            relaxed_fascicles.len(),
            &superficial_surface,
            &deep_surface,
        );
        Ok(MgModel {
            inputs,
            input_hash,
            solid,
            relaxed,
            fe,
            calibrated,
            relaxed_fascicles,
            relaxed_pa_deg,
            superficial_surface,
            deep_surface,
            superficial,
            deep,
            reference,
            contracted,
            full,
        })
    }
}
