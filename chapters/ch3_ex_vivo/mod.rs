//! Chapter 3: a 3D model of the medial gastrocnemius built from ex vivo measurements (§3.3-3.4,
//! Table 1, Figures 3.1-3.3), computed in the text's order:
//!
//! 1. the cadaver's volume and PCSA from Table 1 (Equations 3 and 2);
//! 2. the CAD-style solid: the reconstructed outline extruded to 11.43 mm, tendons on opposite
//!    faces, two parallel planar cuts as flow guides (§3.3.2);
//! 3. the fibre field (the formulation of `[fibres]`: by default a uniform flux in through the
//!    proximal tendon and out through the distal one) and streamlines from the mid-frontal plane
//!    (§3.3.3);
//! 4. the model's architecture: fibre lengths in the three sampling regions, pennation (the guides'
//!    angle to the coronal face, and from the fibres), volume (Equation 4), PCSA (Equation 2),
//!    Lf/Lm, range, mode and distribution (§3.4);
//! 5. beyond the text: every fibre-field formulation side by side, the guides placed at the
//!    printed model pennation (11.96°, the second reading of the cut rule), mesh convergence, and
//!    the guide-angle trade-off §3.5 discusses.

mod figures;
pub mod inputs;
pub mod model;
pub mod solid;
mod tables;

use crate::chapter::{ChapterEntry, ChapterError, ChapterFiles, ChapterReport, Context};
use crate::flow::Formulation;
use crate::report::{Registry, Tolerance};
use inputs::Inputs;
use model::{Architecture, RunResult, RunSpec, TractSpec};
use solid::{Guides, SolidSpec};

pub const ENTRY: ChapterEntry = ChapterEntry {
    id: "ch3",
    folder: "ch3_ex_vivo",
    title: "Chapter 3: an ex vivo-based 3D model of the medial gastrocnemius",
    run,
    check,
    contents,
};

const COMMAND: &str = "cargo run --release -- build --chapter ch3";
const INPUTS: &str = "chapters/ch3_ex_vivo/inputs.toml";
/// Histogram bin of the fibre-length distribution (Figure 3.2C) and its mode.
const MODE_BIN_MM: f64 = 5.0;
/// The physiological limit of MG fascicle length (§4.3.6), reported for every formulation.
const LONG_FIBRE_MM: f64 = 75.0;

fn contents() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "table ch3.table1",
            "Table 1: the ex vivo measurements the model is built from (inputs)",
        ),
        (
            "table ch3.fig3_3",
            "Figure 3.3's comparison: cadaver, published model, reproduced model, guides at the printed angle",
        ),
        (
            "table ch3.formulations",
            "the fibre-field formulations side by side",
        ),
        (
            "table ch3.distribution",
            "§3.4.1: range, mode and spread of the fibre lengths",
        ),
        (
            "table ch3.regions",
            "fibre length and angle in the three sampling regions",
        ),
        (
            "table ch3.convergence",
            "headline numbers at three mesh sizes",
        ),
        (
            "table ch3.sweep",
            "fibre length and pennation against the guide angle",
        ),
        (
            "figure ch3_fig3_1b_model",
            "the model: outline, tendons and guides (frontal and sagittal)",
        ),
        (
            "figure ch3_fig3_1c_fibre_vectors",
            "fibre vectors in the frontal view",
        ),
        (
            "figure ch3_fibre_vectors_sagittal",
            "fibre vectors on the mid-width sagittal section (beyond the text)",
        ),
        (
            "figure ch3_fig3_2b_tracts",
            "tracts coloured by length with the sampling regions",
        ),
        (
            "figure ch3_fig3_2c_length_histogram",
            "fibre-length distribution",
        ),
        ("figure ch3_fig3_3_comparison", "cadaver against models"),
        (
            "figure ch3_guide_tradeoff",
            "fibre length and pennation against guide angle (§3.5)",
        ),
    ]
}

/// Everything the chapter computed, before it becomes quantities, tables and figures.
pub struct Results {
    pub inputs: Inputs,
    pub cadaver_volume_cm3: f64,
    pub cadaver_pcsa_cm2: f64,
    pub guides: Guides,
    pub main: RunResult,
    pub arch: Architecture,
    pub parts: usize,
    pub convergence: Vec<(f64, RunResult, Architecture)>,
    pub sweep: Vec<(f64, Architecture)>,
    /// The model with every formulation of [`Formulation::ALL`] (the chosen one included).
    pub formulations: Vec<(Formulation, RunResult, Architecture)>,
    /// The guides turned to the printed model pennation (`[published_angle]`).
    pub published_angle: RunResult,
    pub published_angle_arch: Architecture,
}

fn solid_spec(inputs: &Inputs, guides: Guides) -> SolidSpec {
    let c = &inputs.cadaver;
    let m = &inputs.model;
    SolidSpec {
        muscle_length_mm: c.muscle_length_mm,
        thickness_mm: m.thickness_mm,
        proximal_tendon_length_mm: c.proximal_tendon_length_mm,
        distal_tendon_length_mm: c.distal_tendon_length_mm,
        tendon_width_fraction: m.tendon_width_fraction,
        outline_width_mm: m.outline_width_mm.clone(),
        guide_width_mm: m.guide_width_mm,
        guides,
    }
}

fn run_spec(inputs: &Inputs, guides: Guides, scale: f64, keep_polylines: bool) -> RunSpec {
    run_spec_with(
        inputs,
        guides,
        scale,
        keep_polylines,
        inputs.fibres.formulation,
    )
}

fn run_spec_with(
    inputs: &Inputs,
    guides: Guides,
    scale: f64,
    keep_polylines: bool,
    formulation: Formulation,
) -> RunSpec {
    let m = &inputs.mesh;
    let cells = |n: usize| ((n as f64 * scale).round() as usize).max(2);
    RunSpec {
        solid: solid_spec(inputs, guides),
        cells: [cells(m.cells_across), cells(m.cells_through)],
        fibres: crate::flow::FieldSettings {
            formulation,
            tolerance: inputs.fibres.tolerance,
            origin_potential: 1.0,
            insertion_potential: 0.0,
            stokes_friction: inputs.fibres.stokes_friction,
        },
        seed_spacing_mm: inputs.tracts.seed_spacing_mm,
        tract: TractSpec::from_inputs(inputs),
        region_length_fraction: inputs.regions.length_fraction,
        region_width_fraction: inputs.regions.width_fraction,
        keep_polylines,
    }
}

/// One cached model run; a failure names the step and, for a bad guide, the inputs it came from.
fn cached_run(ctx: &Context, step: &str, spec: &RunSpec) -> Result<RunResult, ChapterError> {
    // The inputs key whose value made the solid: the sweep's and the calibration's angles, or the
    // model itself.
    let key = match step {
        "ch3/sweep" => "sweep.guide_angles_deg",
        "ch3/published_angle" => "published_angle",
        "ch3/formulation" => "fibres",
        _ => "model",
    };
    ctx.cache
        .get_or_compute(step, spec, || model::run(spec))
        .map_err(|e| match e {
            model::RunError::Solid(s) => ChapterError::Input(crate::inputs::InputError::new(
                &ctx.chapter_dir(ENTRY.folder).join("inputs.toml"),
                key,
                format!("a buildable solid ({step}): {s}"),
            )),
            other => ChapterError::compute(step, other),
        })
}

/// Runs the chapter's computations.
pub fn compute(ctx: &Context, inputs: Inputs) -> Result<Results, ChapterError> {
    let c = &inputs.cadaver;
    let cadaver_volume_cm3 = crate::tract::arch::volume_from_mass_cm3(c.mass_g, c.density_g_cm3);
    let cadaver_pcsa_cm2 = crate::tract::arch::pcsa_cm2(
        cadaver_volume_cm3,
        c.pennation_mean_deg.to_radians(),
        c.fiber_length_mean_mm,
    );
    let guides = Guides::as_described(&inputs);
    ctx.say("  the as-described model (mesh, Laplace, tracts)");
    let main = cached_run(ctx, "ch3/model", &run_spec(&inputs, guides, 1.0, true))?;
    let arch = main.architecture(MODE_BIN_MM);
    let parts = main.parts;
    let bar = ctx.progress(
        inputs.mesh.convergence_scales.len() as u64,
        "mesh convergence",
    );
    let mut convergence = Vec::new();
    for &scale in &inputs.mesh.convergence_scales {
        let r = if scale == 1.0 {
            main.clone()
        } else {
            cached_run(
                ctx,
                "ch3/convergence",
                &run_spec(&inputs, guides, scale, false),
            )?
        };
        let a = r.architecture(MODE_BIN_MM);
        convergence.push((scale, r, a));
        bar.inc(1);
    }
    bar.finish_and_clear();
    ctx.say("  guide-angle sweep");
    use rayon::prelude::*;
    let sweep = inputs
        .sweep
        .guide_angles_deg
        .par_iter()
        .map(|&angle| {
            let g = guides.with_angle(inputs.model.thickness_mm, angle);
            let r = cached_run(
                ctx,
                "ch3/sweep",
                &run_spec(&inputs, g, inputs.sweep.mesh_scale, false),
            )?;
            Ok((angle, r.architecture(MODE_BIN_MM)))
        })
        .collect::<Result<Vec<_>, ChapterError>>()?;
    ctx.say("  every fibre-field formulation on the as-described model");
    let formulations = Formulation::ALL
        .par_iter()
        .map(|&f| {
            let r = if f == inputs.fibres.formulation {
                main.clone()
            } else {
                cached_run(
                    ctx,
                    "ch3/formulation",
                    &run_spec_with(&inputs, guides, 1.0, false, f),
                )?
            };
            let a = r.architecture(MODE_BIN_MM);
            Ok((f, r, a))
        })
        .collect::<Result<Vec<_>, ChapterError>>()?;
    ctx.say("  the guides at the printed model pennation");
    let pg = guides.with_angle(
        inputs.model.thickness_mm,
        inputs.published_angle.guide_angle_deg,
    );
    let published_angle = cached_run(
        ctx,
        "ch3/published_angle",
        &run_spec(&inputs, pg, 1.0, false),
    )?;
    let published_angle_arch = published_angle.architecture(MODE_BIN_MM);
    Ok(Results {
        inputs,
        cadaver_volume_cm3,
        cadaver_pcsa_cm2,
        guides,
        main,
        arch,
        parts,
        convergence,
        sweep,
        formulations,
        published_angle,
        published_angle_arch,
    })
}

/// The chapter's named quantities.
pub fn quantities(r: &Results) -> Registry {
    let mut q = Registry::new();
    let i = &r.inputs;
    let c = &i.cadaver;
    let ex = Tolerance::EXACT;
    let sv = Tolerance::SOLVER;
    for (name, unit, v, what) in [
        (
            "ch3.input.mass_g",
            "g",
            c.mass_g,
            "specimen mass without tendon (Table 1)",
        ),
        (
            "ch3.input.muscle_length_mm",
            "mm",
            c.muscle_length_mm,
            "muscle length L_M (Table 1)",
        ),
        (
            "ch3.input.proximal_tendon_length_mm",
            "mm",
            c.proximal_tendon_length_mm,
            "internal proximal tendon length (Table 1)",
        ),
        (
            "ch3.input.distal_tendon_length_mm",
            "mm",
            c.distal_tendon_length_mm,
            "internal distal tendon length (Table 1)",
        ),
        (
            "ch3.input.density_g_cm3",
            "g/cm^3",
            c.density_g_cm3,
            "muscle density (§3.3.1)",
        ),
        (
            "ch3.input.thickness_mm",
            "mm",
            i.model.thickness_mm,
            "model thickness (§3.3.2)",
        ),
        (
            "ch3.input.guide_width_mm",
            "mm",
            i.model.guide_width_mm,
            "width of a cut (§3.3.2)",
        ),
        (
            "ch3.input.guides",
            "cuts",
            2.0,
            "number of planar cuts (§3.3.2)",
        ),
        (
            "ch3.input.guide_tendon_fraction",
            "fraction",
            i.model.guide_tendon_fraction,
            "tendon fraction where the first cut meets the tendons",
        ),
        (
            "ch3.input.remaining_tendon_fraction",
            "fraction",
            1.0 - i.model.guide_tendon_fraction,
            "tendon fraction the second cut halves",
        ),
        (
            "ch3.input.potential_origin",
            "1",
            1.0,
            "the text's 1 Pa inlet at the proximal tendon (the stokes formulation's pressure, the potential formulation's value)",
        ),
        (
            "ch3.input.potential_insertion",
            "1",
            0.0,
            "the text's 0 Pa outlet at the distal tendon (the stokes formulation's pressure, the potential formulation's value)",
        ),
        (
            "ch3.input.regions",
            "regions",
            r.main.regions.len() as f64,
            "sampling regions averaged",
        ),
        (
            "ch3.input.cadaver_fiber_length_mm",
            "mm",
            c.fiber_length_mean_mm,
            "cadaver mean fibre length (§3.4.2)",
        ),
        (
            "ch3.input.cadaver_pennation_deg",
            "deg",
            c.pennation_mean_deg,
            "cadaver pennation (§3.4.2)",
        ),
    ] {
        q.add(name, unit, v, what, ex);
    }
    q.add(
        "ch3.cadaver.volume_cm3",
        "cm^3",
        r.cadaver_volume_cm3,
        "cadaver volume, Eq. 3",
        ex,
    );
    q.add(
        "ch3.cadaver.pcsa_cm2",
        "cm^2",
        r.cadaver_pcsa_cm2,
        "cadaver PCSA, Eq. 2",
        ex,
    );
    q.add(
        "ch3.cadaver.lf_lm",
        "1",
        c.fiber_length_mean_mm / c.muscle_length_mm,
        "cadaver Lf/Lm",
        ex,
    );
    let a = &r.arch;
    let m = &r.main;
    q.add(
        "ch3.model.tendon_width_fraction",
        "1",
        i.model.tendon_width_fraction,
        "fraction of the local width the tendons cover (reconstruction)",
        ex,
    );
    q.add(
        "ch3.model.parts",
        "parts",
        r.parts as f64,
        "connected parts of the solid after the cuts",
        ex,
    );
    q.add(
        "ch3.model.guide_run_mm",
        "mm",
        r.guides.run_mm,
        "distance along the muscle between a guide's ends",
        ex,
    );
    q.add(
        "ch3.model.guide_first_mid_z_mm",
        "mm",
        r.guides.first_mid_z_mm,
        "first guide at mid-thickness, from the distal end",
        ex,
    );
    q.add(
        "ch3.model.guide_second_mid_z_mm",
        "mm",
        r.guides.second_mid_z_mm,
        "second guide at mid-thickness, from the distal end",
        ex,
    );
    q.add(
        "ch3.model.outline_area_cm2",
        "cm^2",
        m.outline_area_mm2 / 100.0,
        "frontal outline area (CSA of Eq. 4)",
        ex,
    );
    q.add(
        "ch3.model.volume_cm3",
        "cm^3",
        m.volume_eq4_mm3 / 1000.0,
        "model volume, Eq. 4 (CSA × thickness)",
        ex,
    );
    q.add(
        "ch3.model.volume_mesh_cm3",
        "cm^3",
        m.volume_mesh_mm3 / 1000.0,
        "meshed volume (the cuts removed)",
        Tolerance {
            rtol: 1e-9,
            atol: 1e-9,
        },
    );
    q.add(
        "ch3.model.pennation_deg",
        "deg",
        m.guide_angle_deg,
        "pennation: the guides' angle to the coronal face (§3.3.3)",
        ex,
    );
    q.add(
        "ch3.model.pennation_fibres_deg",
        "deg",
        a.fiber_angle_regions_deg,
        "pennation from the fibres: regional mean of the tract chords' angle to the coronal face",
        sv,
    );
    q.add(
        "ch3.model.pennation_fibres_tangent_deg",
        "deg",
        a.fiber_mean_angle_regions_deg,
        "pennation from the fibres: regional mean of the tracts' length-weighted tangent angle",
        sv,
    );
    q.add(
        "ch3.model.fiber_length_mean_mm",
        "mm",
        a.fiber_length_regions_mm,
        "mean of the three regional mean fibre lengths (§3.3.3)",
        sv,
    );
    for (k, name) in ["proximal", "central", "distal"].iter().enumerate() {
        q.add(
            &format!("ch3.model.fiber_length_region_{name}_mm"),
            "mm",
            a.fiber_length_region_means_mm[k],
            "regional mean fibre length",
            sv,
        );
        let n = m
            .tracts
            .iter()
            .filter(|t| t.complete && t.region == Some(k))
            .count();
        q.add(
            &format!("ch3.model.tracts_region_{name}"),
            "tracts",
            n as f64,
            "complete tracts seeded in the region",
            ex,
        );
    }
    q.add(
        "ch3.model.fiber_length_all_mean_mm",
        "mm",
        a.fiber_length_all_mean_mm,
        "mean length of all complete tracts",
        sv,
    );
    q.add(
        "ch3.model.fiber_length_all_sd_mm",
        "mm",
        a.fiber_length_all_sd_mm,
        "SD of the lengths of all complete tracts",
        sv,
    );
    q.add(
        "ch3.model.fiber_length_min_mm",
        "mm",
        a.fiber_length_min_mm,
        "shortest complete tract",
        sv,
    );
    q.add(
        "ch3.model.fiber_length_max_mm",
        "mm",
        a.fiber_length_max_mm,
        "longest complete tract",
        sv,
    );
    q.add(
        "ch3.model.fiber_length_mode_mm",
        "mm",
        a.fiber_length_mode_mm,
        "mode of the fibre lengths (centre of the fullest 5 mm bin)",
        ex,
    );
    q.add(
        "ch3.model.complete_tracts",
        "tracts",
        a.complete_tracts as f64,
        "tracts reaching both tendons",
        ex,
    );
    q.add(
        "ch3.model.potential_overshoot",
        "1",
        m.potential_overshoot,
        "largest excursion of the potential outside its range on the tendons, relative to it",
        Tolerance {
            rtol: 1e-6,
            atol: 1e-9,
        },
    );
    q.add(
        "ch3.model.seeds",
        "seeds",
        m.tracts.len() as f64,
        "seeds on the mid-frontal plane inside the solid",
        ex,
    );
    let pcsa = crate::tract::arch::pcsa_cm2(
        m.volume_eq4_mm3 / 1000.0,
        m.guide_angle_deg.to_radians(),
        a.fiber_length_regions_mm,
    );
    q.add(
        "ch3.model.pcsa_cm2",
        "cm^2",
        pcsa,
        "model PCSA, Eq. 2 (Eq. 4 volume, regional fibre length, guide angle)",
        sv,
    );
    q.add(
        "ch3.model.lf_lm",
        "1",
        a.fiber_length_regions_mm / c.muscle_length_mm,
        "model Lf/Lm",
        sv,
    );
    q.add(
        "ch3.mesh.nodes",
        "nodes",
        m.nodes as f64,
        "nodes of the main mesh",
        ex,
    );
    q.add(
        "ch3.mesh.tets",
        "tets",
        m.tets as f64,
        "tetrahedra of the main mesh",
        ex,
    );
    for (k, (scale, run, arch)) in r.convergence.iter().enumerate() {
        let p = format!("ch3.convergence.level{k}");
        q.add(
            &format!("{p}.scale"),
            "1",
            *scale,
            "mesh refinement factor",
            ex,
        );
        q.add(
            &format!("{p}.tets"),
            "tets",
            run.tets as f64,
            "tetrahedra",
            ex,
        );
        q.add(
            &format!("{p}.fiber_length_mean_mm"),
            "mm",
            arch.fiber_length_regions_mm,
            "regional mean fibre length",
            sv,
        );
        q.add(
            &format!("{p}.pennation_fibres_deg"),
            "deg",
            arch.fiber_angle_regions_deg,
            "fibre pennation",
            sv,
        );
        q.add(
            &format!("{p}.volume_mesh_cm3"),
            "cm^3",
            run.volume_mesh_mm3 / 1000.0,
            "meshed volume",
            Tolerance {
                rtol: 1e-9,
                atol: 1e-9,
            },
        );
    }
    for (angle, arch) in &r.sweep {
        let p = format!("ch3.sweep.angle_{:02}", angle.round() as i64);
        q.add(
            &format!("{p}.guide_angle_deg"),
            "deg",
            *angle,
            "guide angle",
            ex,
        );
        q.add(
            &format!("{p}.fiber_length_mean_mm"),
            "mm",
            arch.fiber_length_regions_mm,
            "regional mean fibre length",
            sv,
        );
        q.add(
            &format!("{p}.pennation_fibres_deg"),
            "deg",
            arch.fiber_angle_regions_deg,
            "fibre pennation",
            sv,
        );
    }
    let pa = &r.published_angle_arch;
    q.add(
        "ch3.published_angle.guide_angle_deg",
        "deg",
        r.published_angle.guide_angle_deg,
        "guide angle of the second reading (the printed model pennation, as an input)",
        ex,
    );
    q.add(
        "ch3.published_angle.fiber_length_mean_mm",
        "mm",
        pa.fiber_length_regions_mm,
        "fibre length with the guides at the printed angle",
        sv,
    );
    q.add(
        "ch3.published_angle.pennation_fibres_deg",
        "deg",
        pa.fiber_angle_regions_deg,
        "fibre pennation with the guides at the printed angle",
        sv,
    );
    q.add(
        "ch3.published_angle.pcsa_cm2",
        "cm^2",
        crate::tract::arch::pcsa_cm2(
            r.published_angle.volume_eq4_mm3 / 1000.0,
            r.published_angle.guide_angle_deg.to_radians(),
            pa.fiber_length_regions_mm,
        ),
        "PCSA, Eq. 2, with the guides at the printed angle",
        sv,
    );
    let chosen = i.fibres.formulation;
    q.add(
        "ch3.fibres.formulation",
        "index",
        Formulation::ALL
            .iter()
            .position(|f| *f == chosen)
            .unwrap_or(0) as f64,
        &format!(
            "fibre-field formulation (0 uniform_flux, 1 potential, 2 stokes): {}, {}",
            chosen.key(),
            chosen.description()
        ),
        ex,
    );
    for (f, run, arch) in &r.formulations {
        let p = format!("ch3.formulation.{}", f.key());
        let lengths = run.complete_lengths();
        let over = lengths.iter().filter(|l| **l > LONG_FIBRE_MM).count();
        q.add(
            &format!("{p}.complete_tracts"),
            "tracts",
            arch.complete_tracts as f64,
            "tracts reaching both tendons",
            ex,
        );
        q.add(
            &format!("{p}.fiber_length_mean_mm"),
            "mm",
            arch.fiber_length_regions_mm,
            "mean of the three regional mean fibre lengths",
            sv,
        );
        q.add(
            &format!("{p}.fiber_length_all_mean_mm"),
            "mm",
            arch.fiber_length_all_mean_mm,
            "mean length of all complete tracts",
            sv,
        );
        q.add(
            &format!("{p}.fiber_length_all_sd_mm"),
            "mm",
            arch.fiber_length_all_sd_mm,
            "SD of the lengths of all complete tracts",
            sv,
        );
        q.add(
            &format!("{p}.pennation_fibres_deg"),
            "deg",
            arch.fiber_angle_regions_deg,
            "regional mean of the tract chords' angle to the coronal face",
            sv,
        );
        q.add(
            &format!("{p}.long_fibre_pct"),
            "%",
            100.0 * over as f64 / lengths.len().max(1) as f64,
            "share of the complete tracts longer than 75 mm",
            sv,
        );
        q.add(
            &format!("{p}.pcsa_cm2"),
            "cm^2",
            crate::tract::arch::pcsa_cm2(
                run.volume_eq4_mm3 / 1000.0,
                run.guide_angle_deg.to_radians(),
                arch.fiber_length_regions_mm,
            ),
            "PCSA, Eq. 2",
            sv,
        );
    }
    q
}

/// Loads and checks this chapter's input files (see `ChapterEntry::check`).
fn check(ctx: &Context) -> Result<(), ChapterError> {
    ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    Ok(())
}

fn run(ctx: &Context) -> Result<ChapterReport, ChapterError> {
    let ChapterFiles {
        inputs,
        published,
        narrative,
        hashes,
    } = ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    let settings = serde_json::json!({
        "mesh_cells": [inputs.mesh.cells_across, inputs.mesh.cells_through],
        "fibres": {"formulation": inputs.fibres.formulation.key(), "method": "P1 potential, Jacobi-preconditioned conjugate gradients", "relative_tolerance": inputs.fibres.tolerance},
        "tracts": inputs.tracts,
    });
    let results = compute(ctx, inputs)?;
    let registry = quantities(&results);
    let figures = figures::all(&results)?;
    let mut settings = settings;
    settings["fibres"]["iterations"] = serde_json::json!(results.main.laplace_iterations);
    settings["fibres"]["relative_residual"] = serde_json::json!(results.main.laplace_residual);
    Ok(ChapterReport {
        id: ENTRY.id.into(),
        title: ENTRY.title.into(),
        tables: tables::all(&results),
        registry,
        published,
        figures,
        narrative_template: narrative,
        inputs: hashes,
        settings,
        exports: Vec::new(),
    })
}

/// The run specification of the model at a mesh scale (for examples and benchmarks).
pub fn run_spec_pub(inputs: &Inputs, guides: Guides, scale: f64) -> RunSpec {
    run_spec(inputs, guides, scale, false)
}
