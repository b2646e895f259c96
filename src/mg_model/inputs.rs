//! The inputs of the shared MG model (`chapters/mg_model/inputs.toml`), typed per concern and
//! validated on load: the reconstructed geometry of Table 4.2 A (§4.3.2), the mesh, the fibre field
//! and its labelled alternative boundary condition (§4.3.2), the tractography and the filters of
//! §4.3.6, the FE contraction of §4.3.3 with the materials of Table 4.2 B, and the simulated probe
//! of §4.3.5. Chapters 4, 5 and 6 read the same file, so they see one model.

use super::contraction::FeSpec;
use super::relaxed::{Boundary, RunSpec};
use crate::cache::Context;
use crate::flow::Formulation;
use crate::geometry::mg::MgParams;
use crate::inputs::{count_in, in_range, positive, Check, Validate};
use crate::inputs::{read_hashed, InputError};
use serde::{Deserialize, Serialize};

/// The folder under `chapters/` that holds the model's `inputs.toml`.
pub const FOLDER: &str = "mg_model";

/// Everything the shared model is built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInputs {
    pub geometry: MgParams,
    pub mesh: Mesh,
    pub fibres: Fibres,
    pub tracts: Tracts,
    pub filters: Filters,
    pub fe: Fe,
    pub probe: Probe,
}

/// The `[tracts]` table (shared with every chapter that traces fascicles).
pub use crate::tract::TractInputs as Tracts;

/// The simulated linear probe of §4.3.1 and §4.3.5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    pub length_mm: f64,
    pub width_mm: f64,
    pub position_pct: f64,
    pub min_r_squared: f64,
    /// Spacing of the aponeurosis-surface samples the lines are fitted through, mm
    /// (`crate::geometry::mg::sampling`).
    pub surface_sample_mm: f64,
}

impl Validate for Probe {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "length_mm", self.length_mm, 1.0, 500.0)?;
        in_range(p, "width_mm", self.width_mm, 0.5, 200.0)?;
        in_range(p, "position_pct", self.position_pct, 0.0, 100.0)?;
        in_range(p, "min_r_squared", self.min_r_squared, 0.0, 1.0)?;
        in_range(p, "surface_sample_mm", self.surface_sample_mm, 0.05, 10.0)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub cell_mm: f64,
    pub thickness_cells: usize,
    pub aponeurosis_cells: usize,
    pub fine_cell_mm: f64,
    pub fine_thickness_cells: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fibres {
    /// The fibre-field formulation of the model (`crate::flow::Formulation`).
    pub formulation: Formulation,
    pub origin_potential: f64,
    pub insertion_potential: f64,
    pub laplace_tolerance: f64,
    pub stokes_friction: f64,
    pub origin_fraction: f64,
    pub insertion_fraction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filters {
    pub max_fl_mm: f64,
    pub max_pa_deg: f64,
    pub sd_criterion: f64,
    pub presence_pct: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fe {
    /// The element of the contraction (§4.3.2: 4-node tetrahedra).
    pub element: FeElement,
    pub proximal_displacement_mm: f64,
    pub anterior_displacement_mm: f64,
    pub fixed_dofs: u32,
    pub activation_start: f64,
    pub activation_end: f64,
    pub evaluation_activation_pct: f64,
    pub time_steps: usize,
    /// Smallest time step before the solve is declared failed (t ∈ [0, 1]).
    pub min_time_step: f64,
    /// Cut-backs of one step before the solve is declared failed.
    pub max_retries: usize,
    /// Newton iterations of one attempt of a step.
    pub max_iterations: usize,
    /// FEBio's residual criterion `|R1|² ≤ rtol |R0|²` (0 = off, FEBio's default).
    pub residual_tolerance: f64,
    /// The residual criterion at the evaluation activation and at the end of the ramp, where the
    /// report reads the contracted states (`fem::Control::must_point_rtol`).
    pub evaluation_residual_tolerance: f64,
    /// Newton iterations of one attempt there.
    pub evaluation_max_iterations: usize,
    pub muscle: MuscleMaterial,
    pub aponeurosis: AponeurosisMaterial,
    /// The labelled calibration used when the Table 4.2 B run stops before the evaluation
    /// activation (`[fe.calibration]`; absent = none).
    #[serde(default)]
    pub calibration: Option<Calibration>,
}

/// The FE element of the MG contraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeElement {
    /// Linear tetrahedra, the text's element (each grid cell split into six).
    Tet4,
    /// Trilinear hexahedra with the three-field (mean-dilatation) formulation.
    Hex8,
}

impl FeElement {
    /// The name used in inputs.toml and reports.
    pub fn key(self) -> &'static str {
        match self {
            FeElement::Tet4 => "tet4",
            FeElement::Hex8 => "hex8",
        }
    }
}

impl Fe {
    /// The time of the ramp 0 → 1 at which the contracted state is read (§4.4.1): the
    /// evaluation activation as a fraction.
    pub fn evaluation_time(&self) -> f64 {
        self.evaluation_activation_pct / 100.0
    }
}

/// `[fe.calibration]`: beyond the text, labelled. The contraction rerun with the muscle's shear
/// moduli raised (everything else as Table 4.2 B) and its own solver effort; the contracted
/// states of chapters 4-6 come from it only when the Table 4.2 B run did not reach the
/// evaluation activation, and every report says so.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub g1_mpa: f64,
    pub g2_mpa: f64,
    pub min_time_step: f64,
    pub max_retries: usize,
    pub max_iterations: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleMaterial {
    pub bulk_modulus_mpa: f64,
    pub g1_mpa: f64,
    pub g2_mpa: f64,
    pub p1: f64,
    pub p2: f64,
    pub lambda_ofl: f64,
    pub lambda_star: f64,
    pub sigma_max_mpa: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AponeurosisMaterial {
    pub youngs_modulus_mpa: f64,
    pub poisson_ratio: f64,
    pub alpha: f64,
    pub beta: f64,
    pub ksi_mpa: f64,
}

impl AponeurosisMaterial {
    /// The uncoupled Mooney-Rivlin c1 equivalent to the neo-Hookean (E, ν): c1 = μ/2 = E/(4(1+ν)).
    pub fn mooney_rivlin_c1_mpa(&self) -> f64 {
        self.youngs_modulus_mpa / (4.0 * (1.0 + self.poisson_ratio))
    }
}

impl Validate for Mesh {
    fn validate(&self, p: &str) -> Result<(), Check> {
        in_range(p, "cell_mm", self.cell_mm, 0.5, 50.0)?;
        in_range(p, "fine_cell_mm", self.fine_cell_mm, 0.5, 50.0)?;
        for (key, n, lo, hi) in [
            ("thickness_cells", self.thickness_cells, 2, 200),
            ("fine_thickness_cells", self.fine_thickness_cells, 2, 200),
            ("aponeurosis_cells", self.aponeurosis_cells, 1, 20),
        ] {
            count_in(p, key, n, (lo, hi), "a cell count")?;
        }
        Ok(())
    }
}

impl Validate for Fibres {
    fn validate(&self, p: &str) -> Result<(), Check> {
        for (key, v) in [
            ("origin_potential", self.origin_potential),
            ("insertion_potential", self.insertion_potential),
        ] {
            if !v.is_finite() {
                return Err(Check::fail(p, key, format!("a finite potential, got {v}")));
            }
        }
        if self.origin_potential <= self.insertion_potential {
            return Err(Check::fail(
                p,
                "origin_potential",
                "a value above insertion_potential (fibres run from origin to insertion)",
            ));
        }
        in_range(p, "laplace_tolerance", self.laplace_tolerance, 1e-14, 1e-3)?;
        in_range(p, "stokes_friction", self.stokes_friction, 1e-12, 1e-2)?;
        in_range(p, "origin_fraction", self.origin_fraction, 0.05, 1.0)?;
        in_range(p, "insertion_fraction", self.insertion_fraction, 0.05, 1.0)
    }
}

impl Validate for Filters {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "max_fl_mm", self.max_fl_mm)?;
        in_range(p, "max_pa_deg", self.max_pa_deg, 0.0, 180.0)?;
        positive(p, "sd_criterion", self.sd_criterion)?;
        in_range(p, "presence_pct", self.presence_pct, 0.0, 100.0)
    }
}

impl Validate for Fe {
    fn validate(&self, p: &str) -> Result<(), Check> {
        for (key, v) in [
            ("proximal_displacement_mm", self.proximal_displacement_mm),
            ("anterior_displacement_mm", self.anterior_displacement_mm),
        ] {
            in_range(p, key, v, -100.0, 100.0)?;
        }
        if self.fixed_dofs != 3 {
            return Err(Check::fail(
                p,
                "fixed_dofs",
                format!(
                    "3 (all translations of the proximal ends), got {}",
                    self.fixed_dofs
                ),
            ));
        }
        in_range(p, "activation_start", self.activation_start, 0.0, 1.0)?;
        in_range(p, "activation_end", self.activation_end, 0.0, 1.0)?;
        if self.activation_start >= self.activation_end {
            return Err(Check::fail(
                p,
                "activation_start",
                "a value below activation_end",
            ));
        }
        in_range(
            p,
            "evaluation_activation_pct",
            self.evaluation_activation_pct,
            0.0,
            100.0,
        )?;
        count_in(
            p,
            "time_steps",
            self.time_steps,
            (1, 10_000),
            "a step count",
        )?;
        check_effort(p, self.min_time_step, self.max_retries, self.max_iterations)?;
        in_range(p, "residual_tolerance", self.residual_tolerance, 0.0, 0.5)?;
        in_range(
            p,
            "evaluation_residual_tolerance",
            self.evaluation_residual_tolerance,
            0.0,
            0.5,
        )?;
        count_in(
            p,
            "evaluation_max_iterations",
            self.evaluation_max_iterations,
            (1, 1000),
            "an iteration count",
        )?;
        self.muscle.validate(&format!("{p}.muscle"))?;
        self.aponeurosis.validate(&format!("{p}.aponeurosis"))?;
        match &self.calibration {
            Some(c) => c.validate(&format!("{p}.calibration")),
            None => Ok(()),
        }
    }
}

/// The solver-effort checks shared by `[fe]` and `[fe.calibration]`.
fn check_effort(
    p: &str,
    min_time_step: f64,
    retries: usize,
    iterations: usize,
) -> Result<(), Check> {
    crate::inputs::in_range(p, "min_time_step", min_time_step, 1e-8, 0.5)?;
    if retries > 50 {
        return Err(Check::fail(
            p,
            "max_retries",
            format!("at most 50 cut-backs, got {retries}"),
        ));
    }
    count_in(
        p,
        "max_iterations",
        iterations,
        (1, 200),
        "an iteration count",
    )?;
    Ok(())
}

impl Validate for Calibration {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "g1_mpa", self.g1_mpa)?;
        positive(p, "g2_mpa", self.g2_mpa)?;
        check_effort(p, self.min_time_step, self.max_retries, self.max_iterations)
    }
}

impl Validate for MuscleMaterial {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "bulk_modulus_mpa", self.bulk_modulus_mpa)?;
        positive(p, "g1_mpa", self.g1_mpa)?;
        positive(p, "g2_mpa", self.g2_mpa)?;
        positive(p, "p1", self.p1)?;
        positive(p, "p2", self.p2)?;
        positive(p, "lambda_ofl", self.lambda_ofl)?;
        if self.lambda_star <= 1.0 {
            return Err(Check::fail(
                p,
                "lambda_star",
                format!("a stretch above 1, got {}", self.lambda_star),
            ));
        }
        positive(p, "sigma_max_mpa", self.sigma_max_mpa)
    }
}

impl Validate for AponeurosisMaterial {
    fn validate(&self, p: &str) -> Result<(), Check> {
        positive(p, "youngs_modulus_mpa", self.youngs_modulus_mpa)?;
        in_range(p, "poisson_ratio", self.poisson_ratio, -0.99, 0.49)?;
        in_range(p, "alpha", self.alpha, 0.0, 1e3)?;
        in_range(p, "beta", self.beta, 2.0, 1e3)?;
        in_range(p, "ksi_mpa", self.ksi_mpa, 0.0, 1e7)
    }
}

impl Validate for ModelInputs {
    fn validate(&self, _: &str) -> Result<(), Check> {
        self.geometry.validate("geometry")?;
        self.mesh.validate("mesh")?;
        self.fibres.validate("fibres")?;
        self.tracts.validate("tracts")?;
        self.filters.validate("filters")?;
        self.fe.validate("fe")?;
        self.probe.validate("probe")
    }
}

impl ModelInputs {
    /// Loads and checks `chapters/mg_model/inputs.toml`, returning it with its (path, SHA-256)
    /// for the manifest of the chapter that uses it.
    pub fn load(ctx: &Context) -> Result<(ModelInputs, (String, String)), InputError> {
        let (path, text, hash) = read_hashed(&ctx.chapter_dir(FOLDER), "inputs.toml")?;
        Ok((crate::inputs::parse(&path, &text)?, hash))
    }

    /// The alternative (zone) boundary condition of `[fibres]`.
    pub fn zones(&self) -> Boundary {
        Boundary::Zones {
            origin_fraction: self.fibres.origin_fraction,
            insertion_fraction: self.fibres.insertion_fraction,
        }
    }

    /// The relaxed-model spec on `geometry` (the main or the fine mesh of `[mesh]`), with the
    /// fibre boundary condition `boundary`; `keep` keeps the tract polylines.
    pub fn run_spec(
        &self,
        geometry: &MgParams,
        fine: bool,
        boundary: Boundary,
        keep: bool,
    ) -> RunSpec {
        let m = &self.mesh;
        let f = &self.fibres;
        let t = &self.tracts;
        RunSpec {
            geometry: geometry.clone(),
            cell_mm: if fine { m.fine_cell_mm } else { m.cell_mm },
            thickness_cells: if fine {
                m.fine_thickness_cells
            } else {
                m.thickness_cells
            },
            aponeurosis_cells: m.aponeurosis_cells,
            boundary,
            formulation: f.formulation,
            origin_potential: f.origin_potential,
            insertion_potential: f.insertion_potential,
            laplace_tolerance: f.laplace_tolerance,
            stokes_friction: f.stokes_friction,
            seed_spacing_mm: t.seed_spacing_mm,
            initial_step_mm: t.initial_step_mm,
            min_step_mm: t.min_step_mm,
            max_step_mm: t.max_step_mm,
            tolerance_mm: t.tolerance_mm,
            max_length_mm: t.max_length_mm,
            keep_polylines: keep,
        }
    }

    /// The model as described: main mesh, whole interfaces held, polylines kept.
    pub fn described(&self) -> RunSpec {
        self.run_spec(&self.geometry, false, Boundary::AsDescribed, true)
    }

    /// The FE contraction of the described model with aponeurosis Young's modulus `e_mpa`.
    pub fn fe_spec(&self, e_mpa: f64) -> FeSpec {
        FeSpec {
            run: self.described(),
            fe: self.fe.clone(),
            aponeurosis_e_mpa: e_mpa,
            dtmax: 1.0 / self.fe.time_steps as f64,
            end_time: 1.0,
        }
    }

    /// The labelled calibrated contraction (`[fe.calibration]`) with aponeurosis modulus
    /// `e_mpa`: Table 4.2 B with G1, G2 and the solver effort replaced; `None` without one.
    pub fn calibrated_spec(&self, e_mpa: f64) -> Option<FeSpec> {
        let c = self.fe.calibration.as_ref()?;
        let mut spec = self.fe_spec(e_mpa);
        spec.fe.muscle.g1_mpa = c.g1_mpa;
        spec.fe.muscle.g2_mpa = c.g2_mpa;
        spec.fe.min_time_step = c.min_time_step;
        spec.fe.max_retries = c.max_retries;
        spec.fe.max_iterations = c.max_iterations;
        spec.fe.calibration = None;
        Some(spec)
    }

    /// The filters of §4.3.6 in the form the simulated ultrasound takes.
    pub fn ultrasound_filters(&self) -> crate::ultrasound::Filters {
        let f = &self.filters;
        crate::ultrasound::Filters {
            max_length_3d_mm: f.max_fl_mm,
            max_pennation_3d_rad: f.max_pa_deg.to_radians(),
            min_fraction_in_fov: f.presence_pct / 100.0,
        }
    }
}
