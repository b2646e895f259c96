//! Chapter 4: the MRI-style 3D model of the medial gastrocnemius, its contraction and simulated
//! ultrasound (§4.3-4.4, Tables 4.1-4.3), computed in the text's order:
//!
//! 1. the reconstructed solid (MR images unavailable) and Table 4.2 A measured from it, with the
//!    ~13 mm thickness variant of §4.3.2 (item 9 of DISSERTATION-INCONSISTENCIES.md);
//! 2. the mesh: muscle and both aponeuroses sharing interface nodes (§4.3.2), at the main and a
//!    fine resolution;
//! 3. the fibre field (Laplace, §4.3.2) and the tracts seeded on the origin aponeurosis, their 3D
//!    length and three pennation definitions, the ≤ 75 mm filter (§4.3.4, §4.3.6, §4.4.1): as
//!    described, and with one labelled alternative boundary condition (origin/insertion zones);
//! 4. the FE contraction (§4.3.3) and the simulated ultrasound at the centroid and the optimal
//!    location (§4.3.5, Table 4.3), both of the shared model (`crate::mg_model`);
//! 5. the validation against Table 4.1 and a scan of probe locations (`validation`, `scan`), and
//!    the aponeurosis stiffness sweep (§4.3.7, `stiffness`).
//!
//! The tables, in the dissertation's rows and columns, are built in `tables`.
//!
//! The model (geometry, mesh, fibres, tracts, FE, probe) is the shared MG model of chapters 4-6
//! (`chapters/mg_model/inputs.toml`); this folder's `inputs.toml` holds the chapter's studies.

mod figures;
pub mod inputs;
pub mod scan;
pub mod stiffness;
mod tables;
mod validation;

use crate::chapter::{ChapterEntry, ChapterError, ChapterFiles, ChapterReport, Context};
use crate::flow::Formulation;
use crate::geometry::mg::{MgParams, MgSolid, PartDimensions};
use crate::mg_model::imaging::Placement;
use crate::mg_model::measure::{self as geometry};
use crate::mg_model::relaxed::{self as model, Architecture, Boundary, RunResult};
use crate::mg_model::{cached_run, MgModel, ModelInputs};
use crate::report::{Registry, Tolerance};
use inputs::Inputs;

pub const ENTRY: ChapterEntry = ChapterEntry {
    id: "ch4",
    folder: "ch4_fe_ultrasound",
    title: "Chapter 4: an MRI-based FE model of the medial gastrocnemius and simulated ultrasound",
    run,
    check,
    contents,
};

const COMMAND: &str = "cargo run --release -- build --chapter ch4";
const INPUTS: &str = "chapters/ch4_fe_ultrasound/inputs.toml";
const MODEL_INPUTS: &str = "chapters/mg_model/inputs.toml";

fn contents() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "table ch4.table4_1",
            "Table 4.1 (relaxed, contracted, change) against the model at the centroid, [15, 5] and the best scanned location",
        ),
        (
            "table ch4.table4_2a",
            "Table 4.2 A: published against reproduced dimensions, and the 13 mm variant",
        ),
        (
            "table ch4.table4_2b",
            "Table 4.2 B: the FE material properties, inputs used as printed",
        ),
        (
            "table ch4.mesh",
            "the meshes (main, fine) against the text's",
        ),
        (
            "table ch4.tracts",
            "tract counts and relaxed 3D architecture, both boundary conditions",
        ),
        (
            "table ch4.formulations",
            "the fibre-field formulations side by side",
        ),
        (
            "figure ch4_fig4_2b_geometry_view, ch4_fig4_2c_fibre_vectors_view",
            "oblique views of the geometry and the fibre directions",
        ),
        (
            "figure ch4_fig4_2d_tracts",
            "tracts in the sagittal and frontal views, both boundary conditions",
        ),
        (
            "figure ch4_fig4_6_distributions",
            "relaxed fascicle length and pennation distributions",
        ),
        (
            "figure ch4_fig4_6a_tracts_relaxed_view, ch4_fig4_6d_tracts_contracted_view",
            "oblique views of the physiological tracts, relaxed and contracted",
        ),
        (
            "figure ch4_fig4_10a_location_view",
            "oblique view of the probe footprints at [0, 0] and [15, 5]",
        ),
        (
            "table ch4.table4_3",
            "Table 4.3: simulated ultrasound at the centroid and [15, 5], every printed row",
        ),
        (
            "table ch4.fe",
            "the FE contraction: mesh, steps reached, calibration",
        ),
        (
            "table ch4.stiffness",
            "aponeurosis stiffness sweep and fascicle strain (Figure 4.11)",
        ),
        (
            "figure ch4_fig4_11_stiffness_strain",
            "Figure 4.11: mean fascicle strain against the aponeurosis modulus",
        ),
        (
            "figure ch4_fig4_8_image_*, ch4_fig4_9_image_*",
            "simulated images at the centroid and [15, 5], relaxed and contracted",
        ),
        (
            "figure ch4_scan_locations",
            "probe locations scored against Table 4.1 (beyond the text)",
        ),
        (
            "exports/ch4/",
            "mg_model.feb, VTK (mesh, fibres, tracts), STL surfaces, per-fascicle CSV per probe",
        ),
    ]
}

/// Everything the chapter computed.
pub struct Results {
    pub inputs: Inputs,
    /// The shared model: its inputs, the as-described relaxed run and the FE contraction.
    pub model: MgModel,
    pub main: geometry::Measured,
    pub thin: geometry::Measured,
    /// Beyond the text: origin/insertion zones.
    pub zones: RunResult,
    /// The as-described run on the fine mesh.
    pub described_fine: RunResult,
    /// The as-described run on the 13 mm variant.
    pub thin_run: RunResult,
    /// The zones run on the 13 mm variant.
    pub thin_zones: RunResult,
    /// The as-described model with every fibre-field formulation (the chosen one included).
    pub formulations: Vec<(Formulation, RunResult)>,
    /// The simulated ultrasound at the centroid and the optimal location.
    pub us: Vec<Placement>,
    /// Beyond the text: every location of the scan, scored against Table 4.1.
    pub scan: Vec<scan::LocationScore>,
    /// The aponeurosis stiffness sweep (§4.3.7); empty when the base contraction is missing.
    pub stiffness: Vec<stiffness::SweepPoint>,
}

fn solid(ctx: &Context, params: &MgParams) -> Result<MgSolid, ChapterError> {
    MgSolid::new(params).map_err(|e| {
        crate::mg_model::input_error(ctx, "geometry", format!("a buildable solid: {e}")).into()
    })
}

/// Runs the chapter's computations on the shared model `model`.
pub fn compute(ctx: &Context, inputs: Inputs, model: MgModel) -> Result<Results, ChapterError> {
    let mi: &ModelInputs = &model.inputs;
    let probe = &mi.probe;
    ctx.say("  the reconstructed solid and its 13 mm variant (Table 4.2 A)");
    let thin_params = mi
        .geometry
        .with_mid_thickness(inputs.thin_variant.mid_thickness_mm);
    let thin_solid = solid(ctx, &thin_params)?;
    let (main, thin) = rayon::join(
        || geometry::measure(&model.solid, probe.length_mm, probe.width_mm),
        || geometry::measure(&thin_solid, probe.length_mm, probe.width_mm),
    );
    ctx.say("  mesh, fibre field and tracts, origin/insertion zones (beyond the text)");
    let zones_bc = mi.zones();
    let zones = cached_run(
        ctx,
        "ch4/tracts_zones",
        &mi.run_spec(&mi.geometry, false, zones_bc, true),
    )?;
    ctx.say("  the fine mesh and the 13 mm variant");
    let described_fine = cached_run(
        ctx,
        "ch4/tracts_fine",
        &mi.run_spec(&mi.geometry, true, Boundary::AsDescribed, false),
    )?;
    let thin_run = cached_run(
        ctx,
        "ch4/tracts_thin",
        &mi.run_spec(&thin_params, false, Boundary::AsDescribed, false),
    )?;
    let thin_zones = cached_run(
        ctx,
        "ch4/tracts_thin_zones",
        &mi.run_spec(&thin_params, false, zones_bc, false),
    )?;
    ctx.say("  every fibre-field formulation on the as-described model");
    let formulations = Formulation::ALL
        .iter()
        .map(|&f| {
            if f == mi.fibres.formulation {
                return Ok((f, model.relaxed.clone()));
            }
            let mut spec = mi.run_spec(&mi.geometry, false, Boundary::AsDescribed, false);
            spec.formulation = f;
            Ok((f, cached_run(ctx, "ch4/tracts_formulation", &spec)?))
        })
        .collect::<Result<Vec<_>, ChapterError>>()?;
    ctx.say("  simulated ultrasound at the centroid and the optimal location (§4.3.5)");
    let u = &inputs.ultrasound;
    let us = model
        .image(
            &[model.probe_at(u.centroid), model.probe_at(u.optimal)],
            &model.imaging_options(),
        )
        .map_err(|e| ChapterError::compute("ch4/ultrasound", e))?;
    ctx.say("  scan of probe locations against Table 4.1 (beyond the text)");
    let ls = &inputs.location_scan;
    let offsets = scan::grid(ls.x_mm, ls.z_mm, ls.step_x_mm, ls.step_z_mm);
    let scan = scan::scan(
        &model,
        &offsets,
        &model.imaging_options(),
        &inputs.us_data,
        mi.filters.sd_criterion,
    );
    ctx.say("  aponeurosis stiffness sweep (§4.3.7)");
    let stiffness = stiffness::sweep(ctx, &model, &us[1], &inputs.stiffness_sweep)?;
    Ok(Results {
        inputs,
        model,
        main,
        thin,
        zones,
        described_fine,
        thin_run,
        thin_zones,
        formulations,
        us,
        scan,
        stiffness,
    })
}

/// Which complete tracts are physiological (≤ max FL, ≤ max PA; §4.3.6).
pub fn physiological_mask(run: &RunResult, inputs: &ModelInputs) -> Vec<bool> {
    let f = &inputs.filters;
    run.complete
        .iter()
        .map(|t| t.length_mm <= f.max_fl_mm && t.pa_mean_deg().is_none_or(|a| a <= f.max_pa_deg))
        .collect()
}

/// The architecture of all complete tracts and of the physiological (≤ max FL, ≤ max PA) subset.
pub fn split(run: &RunResult, inputs: &ModelInputs) -> (Architecture, Architecture) {
    let all = model::architecture(run.complete.iter());
    let mask = physiological_mask(run, inputs);
    let phys = model::architecture(
        run.complete
            .iter()
            .zip(&mask)
            .filter(|(_, keep)| **keep)
            .map(|(t, _)| t),
    );
    (all, phys)
}

fn add_geometry(q: &mut Registry, prefix: &str, m: &geometry::Measured) {
    let ex = Tolerance {
        rtol: 1e-9,
        atol: 1e-9,
    };
    let d = &m.dimensions;
    for (part, p) in [
        ("muscle", &d.muscle),
        ("superficial", &d.superficial),
        ("deep", &d.deep),
    ] {
        let p: &PartDimensions = p;
        q.add(
            &format!("{prefix}.{part}_length_mm"),
            "mm",
            p.length_mm,
            "proximodistal extent",
            ex,
        );
        q.add(
            &format!("{prefix}.{part}_max_width_mm"),
            "mm",
            p.max_width_mm,
            "largest mediolateral extent",
            ex,
        );
        q.add(
            &format!("{prefix}.{part}_thickness_mm"),
            "mm",
            p.thickness_mm,
            "thickness (muscle: at mid-length; aponeurosis: nominal normal thickness)",
            ex,
        );
        q.add(
            &format!("{prefix}.{part}_volume_cm3"),
            "cm^3",
            p.volume_mm3 / 1000.0,
            "volume by Gauss quadrature of the map's Jacobian",
            ex,
        );
        q.add(
            &format!("{prefix}.{part}_volume_surface_cm3"),
            "cm^3",
            p.volume_surface_mm3 / 1000.0,
            "volume by the divergence theorem on the triangulated boundary",
            ex,
        );
    }
    q.add(
        &format!("{prefix}.deep_apo_angle_deg"),
        "deg",
        m.deep_angle_deg,
        "deep aponeurosis inclination under the probe at the centroid",
        ex,
    );
    q.add(
        &format!("{prefix}.superficial_apo_angle_deg"),
        "deg",
        m.superficial_angle_deg,
        "superficial aponeurosis inclination under the probe at the centroid",
        ex,
    );
}

fn add_run(q: &mut Registry, prefix: &str, run: &RunResult, inputs: &ModelInputs) {
    let ex = Tolerance::EXACT;
    let sv = Tolerance {
        rtol: 1e-6,
        atol: 1e-6,
    };
    let (all, phys) = split(run, inputs);
    q.add(
        &format!("{prefix}.seeds"),
        "seeds",
        run.seeds as f64,
        "seeds on the origin surface",
        ex,
    );
    q.add(
        &format!("{prefix}.count"),
        "tracts",
        all.count as f64,
        "complete tracts (origin to insertion)",
        ex,
    );
    q.add(
        &format!("{prefix}.physiological_count"),
        "tracts",
        phys.count as f64,
        "complete tracts ≤ 75 mm (and ≤ 90°)",
        ex,
    );
    let pct = 100.0 * phys.count as f64 / (all.count.max(1)) as f64;
    q.add(
        &format!("{prefix}.physiological_pct"),
        "%",
        pct,
        "share of complete tracts kept",
        ex,
    );
    q.add(
        &format!("{prefix}.excluded_pct"),
        "%",
        100.0 - pct,
        "share of complete tracts excluded (100 % − kept)",
        ex,
    );
    for (set, a) in [("all", &all), ("physiological", &phys)] {
        if a.count == 0 {
            continue;
        }
        let p = format!("{prefix}.{set}");
        q.add(
            &format!("{p}.fl_mean_mm"),
            "mm",
            a.fl_mean_mm,
            "mean 3D tract length",
            sv,
        );
        q.add(
            &format!("{p}.fl_sd_mm"),
            "mm",
            a.fl_sd_mm,
            "SD of the 3D tract length",
            sv,
        );
        q.add(
            &format!("{p}.fl_min_mm"),
            "mm",
            a.fl_min_mm,
            "shortest tract",
            sv,
        );
        q.add(
            &format!("{p}.fl_max_mm"),
            "mm",
            a.fl_max_mm,
            "longest tract",
            sv,
        );
        q.add(
            &format!("{p}.pa_deep_mean_deg"),
            "deg",
            a.pa_deep_mean_deg,
            "pennation i: angle at the insertion to the deep aponeurosis, mean",
            sv,
        );
        q.add(
            &format!("{p}.pa_deep_sd_deg"),
            "deg",
            a.pa_deep_sd_deg,
            "pennation i, SD",
            sv,
        );
        q.add(
            &format!("{p}.pa_superficial_mean_deg"),
            "deg",
            a.pa_superficial_mean_deg,
            "pennation ii: angle at the origin to the superficial aponeurosis, mean",
            sv,
        );
        q.add(
            &format!("{p}.pa_superficial_sd_deg"),
            "deg",
            a.pa_superficial_sd_deg,
            "pennation ii, SD",
            sv,
        );
        q.add(
            &format!("{p}.pa_mean_deg"),
            "deg",
            a.pa_mean_deg,
            "pennation iii: mean of i and ii, mean",
            sv,
        );
        q.add(
            &format!("{p}.pa_sd_deg"),
            "deg",
            a.pa_sd_deg,
            "pennation iii, SD",
            sv,
        );
        q.add(
            &format!("{p}.pa_chord_mean_deg"),
            "deg",
            a.pa_chord_mean_deg,
            "chord pennation (Handsfield et al.: chord against the mean aponeurosis normal within 5 mm of the ends), mean",
            sv,
        );
        q.add(
            &format!("{p}.pa_chord_sd_deg"),
            "deg",
            a.pa_chord_sd_deg,
            "chord pennation, SD",
            sv,
        );
    }
    q.add(
        &format!("{prefix}.mesh.nodes"),
        "nodes",
        run.full_mesh.nodes as f64,
        "nodes of the full mesh (muscle + aponeuroses)",
        ex,
    );
    q.add(
        &format!("{prefix}.mesh.tets"),
        "tets",
        run.full_mesh.tets as f64,
        "tetrahedra of the full mesh",
        ex,
    );
    q.add(
        &format!("{prefix}.mesh.muscle_tets"),
        "tets",
        run.muscle_mesh.tets as f64,
        "tetrahedra of the muscle mesh (fibre field)",
        ex,
    );
    q.add(
        &format!("{prefix}.laplace_iterations"),
        "iterations",
        run.laplace_iterations as f64,
        "CG iterations of the Laplace solve",
        ex,
    );
}

/// The chapter's named quantities.
pub fn quantities(r: &Results) -> Registry {
    let mut q = Registry::new();
    let c = &r.inputs;
    let i = &r.model.inputs;
    let ex = Tolerance::EXACT;
    let fe = &i.fe;
    let d = &c.us_data;
    let sweep = &c.stiffness_sweep.youngs_moduli_mpa;
    let mut inputs: Vec<(String, &str, f64, &str)> = vec![
        (
            "ch4.input.thin_variant.mid_thickness_mm".into(),
            "mm",
            c.thin_variant.mid_thickness_mm,
            "mid-length thickness of the ~13 mm variant (§4.3.2)",
        ),
        (
            "ch4.input.geometry.aponeurosis_thickness_mm".into(),
            "mm",
            i.geometry.superficial_aponeurosis.thickness_mm,
            "aponeurosis thickness (§4.3.2)",
        ),
        (
            "ch4.input.mesh.nodes_per_element".into(),
            "nodes",
            4.0,
            "nodes per tetrahedron",
        ),
        (
            "ch4.input.fibres.origin_potential".into(),
            "1",
            i.fibres.origin_potential,
            "potential on the origin surface",
        ),
        (
            "ch4.input.fibres.insertion_potential".into(),
            "1",
            i.fibres.insertion_potential,
            "potential on the insertion surface",
        ),
        (
            "ch4.input.fibres.origin_fraction".into(),
            "1",
            i.fibres.origin_fraction,
            "origin zone: proximal share of the superficial interface (alternative BC)",
        ),
        (
            "ch4.input.fibres.insertion_fraction".into(),
            "1",
            i.fibres.insertion_fraction,
            "insertion zone: distal share of the deep interface (alternative BC)",
        ),
        (
            "ch4.input.fe.muscle.bulk_modulus_mpa".into(),
            "MPa",
            fe.muscle.bulk_modulus_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.g1_mpa".into(),
            "MPa",
            fe.muscle.g1_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.g2_mpa".into(),
            "MPa",
            fe.muscle.g2_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.p1".into(),
            "1",
            fe.muscle.p1,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.p2".into(),
            "1",
            fe.muscle.p2,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.lambda_ofl".into(),
            "1",
            fe.muscle.lambda_ofl,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.lambda_star".into(),
            "1",
            fe.muscle.lambda_star,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.muscle.sigma_max_mpa".into(),
            "MPa",
            fe.muscle.sigma_max_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.aponeurosis.youngs_modulus_mpa".into(),
            "MPa",
            fe.aponeurosis.youngs_modulus_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.aponeurosis.poisson_ratio".into(),
            "1",
            fe.aponeurosis.poisson_ratio,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.aponeurosis.mooney_rivlin_c1_mpa".into(),
            "MPa",
            fe.aponeurosis.mooney_rivlin_c1_mpa(),
            "uncoupled equivalent c1 = E/(4(1+ν))",
        ),
        (
            "ch4.input.fe.aponeurosis.alpha".into(),
            "1",
            fe.aponeurosis.alpha,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.aponeurosis.beta".into(),
            "1",
            fe.aponeurosis.beta,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.aponeurosis.ksi_mpa".into(),
            "MPa",
            fe.aponeurosis.ksi_mpa,
            "Table 4.2 B",
        ),
        (
            "ch4.input.fe.fixed_dofs".into(),
            "DOF",
            fe.fixed_dofs as f64,
            "§4.3.3",
        ),
        (
            "ch4.input.fe.proximal_displacement_mm".into(),
            "mm",
            fe.proximal_displacement_mm,
            "§4.3.3",
        ),
        (
            "ch4.input.fe.anterior_displacement_mm".into(),
            "mm",
            fe.anterior_displacement_mm,
            "§4.3.3",
        ),
        (
            "ch4.input.fe.activation_start".into(),
            "1",
            fe.activation_start,
            "§4.3.3",
        ),
        (
            "ch4.input.fe.activation_end".into(),
            "1",
            fe.activation_end,
            "§4.3.3",
        ),
        (
            "ch4.input.fe.evaluation_activation_pct".into(),
            "%",
            fe.evaluation_activation_pct,
            "§4.4.1",
        ),
        (
            "ch4.input.stiffness_sweep.count".into(),
            "levels",
            (sweep.len() + 1) as f64,
            "moduli tested, the original included (§4.3.7)",
        ),
        (
            "ch4.input.us.probe_length_mm".into(),
            "mm",
            i.probe.length_mm,
            "§4.3.5",
        ),
        (
            "ch4.input.us.probe_width_mm".into(),
            "mm",
            i.probe.width_mm,
            "§4.3.5",
        ),
        (
            "ch4.input.us.probe_position_pct".into(),
            "%",
            i.probe.position_pct,
            "§4.3.1",
        ),
        (
            "ch4.input.us.min_r_squared".into(),
            "1",
            i.probe.min_r_squared,
            "§4.3.5",
        ),
        (
            "ch4.input.us.surface_sample_mm".into(),
            "mm",
            i.probe.surface_sample_mm,
            "spacing of the interface samples the aponeurosis lines are fitted through",
        ),
        (
            "ch4.input.us.centroid_x_mm".into(),
            "mm",
            c.ultrasound.centroid[0],
            "§4.4.3",
        ),
        (
            "ch4.input.us.centroid_z_mm".into(),
            "mm",
            c.ultrasound.centroid[1],
            "§4.4.3",
        ),
        (
            "ch4.input.us.optimal_x_mm".into(),
            "mm",
            c.ultrasound.optimal[0],
            "§4.4.3",
        ),
        (
            "ch4.input.us.optimal_z_mm".into(),
            "mm",
            c.ultrasound.optimal[1],
            "§4.4.3",
        ),
        (
            "ch4.input.filters.max_fl_mm".into(),
            "mm",
            i.filters.max_fl_mm,
            "§4.3.6",
        ),
        (
            "ch4.input.filters.max_pa_deg".into(),
            "deg",
            i.filters.max_pa_deg,
            "§4.3.6",
        ),
        (
            "ch4.input.filters.sd_criterion".into(),
            "SD",
            i.filters.sd_criterion,
            "§4.3.6",
        ),
        (
            "ch4.input.filters.presence_pct".into(),
            "%",
            i.filters.presence_pct,
            "Table 4.3 footnote",
        ),
        (
            "ch4.input.us_data.fl_relaxed_mm".into(),
            "mm",
            d.fl_relaxed_mm[0],
            "Table 4.1",
        ),
        (
            "ch4.input.us_data.fl_contracted_mm".into(),
            "mm",
            d.fl_contracted_mm[0],
            "Table 4.1",
        ),
        (
            "ch4.input.us_data.fl_change_mm".into(),
            "mm",
            d.fl_change_mm[0],
            "Table 4.1",
        ),
        (
            "ch4.input.us_data.pa_relaxed_deg".into(),
            "deg",
            d.pa_relaxed_deg[0],
            "Table 4.1",
        ),
        (
            "ch4.input.us_data.pa_contracted_deg".into(),
            "deg",
            d.pa_contracted_deg[0],
            "Table 4.1",
        ),
        (
            "ch4.input.us_data.pa_change_deg".into(),
            "deg",
            d.pa_change_deg[0],
            "Table 4.1",
        ),
    ];
    for (k, e) in sweep.iter().enumerate() {
        inputs.push((
            format!("ch4.input.stiffness_sweep.e{}_mpa", k + 1),
            "MPa",
            *e,
            "§4.3.7",
        ));
    }
    for (name, unit, v, what) in &inputs {
        q.add(name, unit, *v, what, ex);
    }
    add_geometry(&mut q, "ch4.geometry", &r.main);
    add_geometry(&mut q, "ch4.thin.geometry", &r.thin);
    add_run(&mut q, "ch4.tracts", &r.model.relaxed, i);
    add_run(&mut q, "ch4.zones", &r.zones, i);
    for (f, run) in &r.formulations {
        add_run(&mut q, &format!("ch4.formulation.{}", f.key()), run, i);
        let long = run
            .complete
            .iter()
            .filter(|t| t.length_mm > i.filters.max_fl_mm)
            .count();
        q.add(
            &format!("ch4.formulation.{}.long_pct", f.key()),
            "%",
            100.0 * long as f64 / run.complete.len().max(1) as f64,
            "share of the complete tracts longer than 75 mm",
            Tolerance::EXACT,
        );
    }
    let chosen = i.fibres.formulation;
    q.add(
        "ch4.fibres.formulation",
        "index",
        Formulation::ALL.iter().position(|f| *f == chosen).unwrap_or(0) as f64,
        &format!(
            "fibre-field formulation of the shared MG model (0 uniform_flux, 1 potential, 2 stokes): {}, {}",
            chosen.key(),
            chosen.description()
        ),
        Tolerance::EXACT,
    );
    add_run(&mut q, "ch4.fine", &r.described_fine, i);
    add_run(&mut q, "ch4.thin", &r.thin_run, i);
    add_run(&mut q, "ch4.thin_zones", &r.thin_zones, i);
    let m = &r.model.relaxed.full_mesh;
    q.add(
        "ch4.mesh.nodes",
        "nodes",
        m.nodes as f64,
        "nodes of the main mesh (muscle + aponeuroses)",
        ex,
    );
    q.add(
        "ch4.mesh.tets",
        "tets",
        m.tets as f64,
        "tetrahedra of the main mesh",
        ex,
    );
    q.add(
        "ch4.mesh.hexes",
        "hexes",
        m.hexes as f64,
        "hexahedra of the main mesh (before the split)",
        ex,
    );
    q.add(
        "ch4.mesh.parts",
        "parts",
        m.parts as f64,
        "regions of the main mesh (muscle, two aponeuroses)",
        ex,
    );
    q.add(
        "ch4.mesh.min_quality",
        "1",
        m.min_quality,
        "smallest tetrahedron quality of the main mesh",
        Tolerance {
            rtol: 1e-9,
            atol: 1e-12,
        },
    );
    let f = &r.described_fine.full_mesh;
    q.add(
        "ch4.mesh.fine.nodes",
        "nodes",
        f.nodes as f64,
        "nodes of the fine mesh",
        ex,
    );
    q.add(
        "ch4.mesh.fine.tets",
        "tets",
        f.tets as f64,
        "tetrahedra of the fine mesh",
        ex,
    );
    // The relaxed architecture as the text reports it (§4.4.1-4.4.2), from the as-described run.
    let (all, phys) = split(&r.model.relaxed, i);
    let sv = Tolerance {
        rtol: 1e-6,
        atol: 1e-6,
    };
    q.add(
        "ch4.relaxed.fl_mean_mm",
        "mm",
        all.fl_mean_mm,
        "relaxed mean 3D fascicle length, all complete tracts (as described)",
        sv,
    );
    q.add("ch4.relaxed.fl_sd_mm", "mm", all.fl_sd_mm, "its SD", sv);
    q.add(
        "ch4.relaxed.pa_mean_deg",
        "deg",
        all.pa_mean_deg,
        "relaxed mean 3D pennation (definition iii), all complete tracts (as described)",
        sv,
    );
    q.add("ch4.relaxed.pa_sd_deg", "deg", all.pa_sd_deg, "its SD", sv);
    // The ≤ 75 mm subset's means exist only where it holds a tract.
    if phys.count > 0 {
        q.add(
            "ch4.relaxed.physiological.fl_mean_mm",
            "mm",
            phys.fl_mean_mm,
            "relaxed mean 3D length of the ≤ 75 mm tracts (as described)",
            sv,
        );
        q.add(
            "ch4.relaxed.physiological.fl_sd_mm",
            "mm",
            phys.fl_sd_mm,
            "its SD",
            sv,
        );
        q.add(
            "ch4.relaxed.physiological.pa_mean_deg",
            "deg",
            phys.pa_mean_deg,
            "relaxed mean pennation (iii) of the ≤ 75 mm tracts (as described)",
            sv,
        );
        q.add(
            "ch4.relaxed.physiological.pa_sd_deg",
            "deg",
            phys.pa_sd_deg,
            "its SD",
            sv,
        );
    }
    let fe = &r.model.fe;
    q.add(
        "ch4.fe.nodes",
        "nodes",
        fe.nodes as f64,
        "nodes of the FE mesh",
        ex,
    );
    q.add(
        "ch4.fe.elements",
        "elements",
        fe.elements as f64,
        "elements of the FE mesh",
        ex,
    );
    q.add(
        "ch4.fe.tet4",
        "1",
        f64::from(u8::from(
            r.model.inputs.fe.element == crate::mg_model::inputs::FeElement::Tet4,
        )),
        "1 for the text's TET4 (six per grid cell), 0 for HEX8 three-field",
        ex,
    );
    q.add(
        "ch4.fe.cutbacks",
        "cut-backs",
        fe.cutbacks as f64,
        "cut-backs of the Table 4.2 B run",
        ex,
    );
    q.add(
        "ch4.fe.reached_time",
        "1",
        fe.reached_time,
        "last converged time of the 0 → 1 ramp (1 = complete)",
        sv,
    );
    q.add(
        "ch4.fe.steps",
        "steps",
        fe.steps as f64,
        "converged steps (0 when the solve stopped)",
        ex,
    );
    q.add(
        "ch4.fe.fibre_fallbacks",
        "elements",
        fe.fibre_fallbacks as f64,
        "muscle elements without a located fibre direction",
        ex,
    );
    q.add(
        "ch4.fe.calibrated",
        "1",
        if r.model.is_calibrated() { 1.0 } else { 0.0 },
        "1 when the contracted states come from the labelled calibration [fe.calibration]",
        ex,
    );
    if let (Some(c), Some(cal)) = (&r.model.calibrated, &r.model.inputs.fe.calibration) {
        q.add(
            "ch4.fe.calibrated.g_mpa",
            "MPa",
            cal.g1_mpa,
            "calibrated G1 (= G2 here) of the muscle (Table 4.2 B: 5e-4)",
            ex,
        );
        q.add(
            "ch4.fe.calibrated.reached_time",
            "1",
            c.reached_time,
            "last converged time of the calibrated run (1 = complete)",
            sv,
        );
        q.add(
            "ch4.fe.calibrated.steps",
            "steps",
            c.steps as f64,
            "converged steps of the calibrated run",
            ex,
        );
        q.add(
            "ch4.fe.calibrated.cutbacks",
            "cut-backs",
            c.cutbacks as f64,
            "cut-backs of the calibrated run",
            ex,
        );
    }
    add_contracted(&mut q, r);
    add_us(&mut q, "ch4.us", &r.us);
    validation::add_quantities(&mut q, r);
    stiffness::add_quantities(&mut q, &r.stiffness, &r.inputs.stiffness_sweep);

    q
}

fn add_contracted(q: &mut Registry, r: &Results) {
    let sv = Tolerance {
        rtol: 1e-6,
        atol: 1e-6,
    };
    let fe = r.model.contraction();
    for (name, tracts, angles) in [
        ("contracted", &fe.half, &fe.half_pa_deg),
        ("contracted_full", &fe.full, &fe.full_pa_deg),
    ] {
        if tracts.is_empty() {
            continue;
        }
        let lengths: Vec<f64> = tracts
            .iter()
            .map(|t| {
                let points: Vec<nalgebra::Vector3<f64>> =
                    t.iter().map(|p| nalgebra::Vector3::from(*p)).collect();
                crate::tract::arch::polyline_length(&points)
            })
            .collect();
        // The physiological subset is the relaxed one (≤ 75 mm, ≤ 90° when relaxed), followed
        // into the contracted state (the same fascicles, as §4.4.1 compares them).
        let kept = physiological_mask(&r.model.relaxed, &r.model.inputs);
        for (set, keep) in [("", None), (".physiological", Some(&kept))] {
            let chosen = |k: usize| keep.is_none_or(|m| m.get(k).copied().unwrap_or(false));
            let l: Vec<f64> = (0..lengths.len())
                .filter(|&k| chosen(k))
                .map(|k| lengths[k])
                .collect();
            if l.is_empty() {
                continue;
            }
            let (m, sd) = model::mean_sd(&l);
            q.add(
                &format!("ch4.{name}{set}.fl_mean_mm"),
                "mm",
                m,
                "mean 3D length of the deformed complete tracts",
                sv,
            );
            q.add(&format!("ch4.{name}{set}.fl_sd_mm"), "mm", sd, "its SD", sv);
            // Definition iii over the tracts where both or one end angle formed, as relaxed.
            let formed: Vec<f64> = (0..angles.len())
                .filter(|&k| chosen(k))
                .filter_map(|k| angles[k])
                .collect();
            let (m, sd) = model::mean_sd(&formed);
            q.add(
                &format!("ch4.{name}{set}.pa_mean_deg"),
                "deg",
                m,
                "mean 3D pennation (definition iii) of the deformed complete tracts",
                sv,
            );
            q.add(
                &format!("ch4.{name}{set}.pa_sd_deg"),
                "deg",
                sd,
                "its SD",
                sv,
            );
        }
    }
}

fn add_us(q: &mut Registry, prefix: &str, placements: &[Placement]) {
    let sv = Tolerance {
        rtol: 1e-6,
        atol: 1e-6,
    };
    let ex = Tolerance::EXACT;
    for (loc, p) in ["centroid", "optimal"].iter().zip(placements) {
        let states: Vec<(
            &str,
            &crate::ultrasound::StateRow,
            &crate::ultrasound::StateRow,
        )> = if p.contracted {
            vec![
                (
                    "relaxed",
                    &p.table.three_d.relaxed,
                    &p.table.linearized.relaxed,
                ),
                (
                    "contracted",
                    &p.table.three_d.contracted,
                    &p.table.linearized.contracted,
                ),
            ]
        } else {
            vec![(
                "relaxed",
                &p.table.three_d.relaxed,
                &p.table.linearized.relaxed,
            )]
        };
        for (st, d3, lin) in states {
            let pre = format!("{prefix}.{loc}.{st}");
            let image = if st == "relaxed" {
                &p.pair.relaxed
            } else {
                &p.pair.contracted
            };
            for line in [&image.lines.superficial, &image.lines.deep] {
                let side = match line.side {
                    crate::ultrasound::Side::Superficial => "superficial",
                    crate::ultrasound::Side::Deep => "deep",
                };
                q.add(
                    &format!("{pre}.{side}_line_deg"),
                    "deg",
                    line.slope.atan().to_degrees(),
                    "inclination of the aponeurosis line to the probe (positive: deeper distally)",
                    sv,
                );
                q.add(
                    &format!("{pre}.{side}_line_r2"),
                    "1",
                    line.regression_r_squared,
                    "R² of the regression through the surface samples in the FOV",
                    sv,
                );
                q.add(
                    &format!("{pre}.{side}_line_points"),
                    "points",
                    line.n_points as f64,
                    "points the line was fitted through",
                    ex,
                );
                q.add(
                    &format!("{pre}.{side}_line_regression"),
                    "1",
                    f64::from(u8::from(
                        line.rule == crate::ultrasound::LineRule::Regression,
                    )),
                    "1 when the regression was accepted (R² ≥ 0.75), 0 for the fallback rule",
                    ex,
                );
            }
            q.add(
                &format!("{pre}.n75"),
                "fascicles",
                d3.n_present as f64,
                "fascicles ≥ 75 % in the FOV",
                ex,
            );
            q.add(
                &format!("{pre}.n_in_fov"),
                "fascicles",
                lin.n_in_fov as f64,
                "fascicles in the FOV",
                ex,
            );
            if let Some(f) = d3.mean_fraction_in_fov {
                q.add(
                    &format!("{pre}.frac_fl_in_fov"),
                    "1",
                    f,
                    "mean fraction of the 3D length in the FOV (≥ 75 % fascicles)",
                    sv,
                );
            }
            let deg = |x: f64| x.to_degrees();
            let mut put =
                |key: &str, s: &Option<crate::stats::Summary>, angle: bool, what: &str| {
                    if let Some(s) = s {
                        let f = |x: f64| if angle { deg(x) } else { x };
                        let unit = if angle { "deg" } else { "mm" };
                        q.add(
                            &format!("{pre}.{key}_mean_{unit}"),
                            unit,
                            f(s.mean),
                            what,
                            sv,
                        );
                        if let Some(sd) = s.sd {
                            q.add(&format!("{pre}.{key}_sd_{unit}"), unit, f(sd), "its SD", sv);
                        }
                    }
                };
            put(
                "fl3d",
                &d3.length_mm,
                false,
                "mean 3D length of the ≥ 75 % fascicles",
            );
            put(
                "pa3d",
                &d3.pennation_rad,
                true,
                "mean 3D pennation (iii) of the ≥ 75 % fascicles",
            );
            put(
                "fllin",
                &lin.length_mm,
                false,
                "mean linearized length of the ≥ 75 % fascicles",
            );
            put(
                "palin",
                &lin.pennation_rad,
                true,
                "mean linearized pennation of the ≥ 75 % fascicles",
            );
            put(
                "fllin_all",
                &lin.all_length_mm,
                false,
                "mean linearized length of all fascicles in the FOV",
            );
            put(
                "palin_all",
                &lin.all_pennation_rad,
                true,
                "mean linearized pennation of all fascicles in the FOV",
            );
        }
        if p.contracted {
            let pre = format!("{prefix}.{loc}");
            if let Some(n) = p.table.three_d.contracted.n_present_both {
                q.add(
                    &format!("{pre}.n75_both"),
                    "fascicles",
                    n as f64,
                    "fascicles ≥ 75 % in the FOV in both states",
                    ex,
                );
            }
            let l = &p.table.linearized;
            for (key, c) in [("", &l.window_change), ("_all", &l.all_window_change)] {
                if let Some(d) = c.length_mm {
                    q.add(
                        &format!("{pre}.dfllin{key}_mm"),
                        "mm",
                        d,
                        "change in mean linearized FL (contracted − relaxed)",
                        sv,
                    );
                }
                if let Some(d) = c.pennation_rad {
                    q.add(
                        &format!("{pre}.dpalin{key}_deg"),
                        "deg",
                        d.to_degrees(),
                        "change in mean linearized PA",
                        sv,
                    );
                }
            }
        }
    }
}

/// Loads and checks this chapter's input files (see `ChapterEntry::check`).
fn check(ctx: &Context) -> Result<(), ChapterError> {
    ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    crate::mg_model::ModelInputs::load(ctx)?;
    Ok(())
}

fn run(ctx: &Context) -> Result<ChapterReport, ChapterError> {
    let ChapterFiles {
        inputs,
        published,
        narrative,
        mut hashes,
    } = ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    // The stiffness sweep's continuations start from the contracted state at 50 % activation as
    // soon as it is solved, beside the rest of the ramp (when the contraction is not cached).
    let model = MgModel::build_with(ctx, &|base, so_far, relaxed| {
        stiffness::prefetch(ctx, &inputs.stiffness_sweep, base, so_far, relaxed)
    })?;
    hashes.push(model.input_hash.clone());
    let mi = &model.inputs;
    let mut settings = serde_json::json!({
        "mesh": mi.mesh,
        "fibres": mi.fibres,
        "tracts": mi.tracts,
        "fe": mi.fe,
        "laplace": {"method": "Jacobi-preconditioned conjugate gradients"},
    });
    let results = compute(ctx, inputs, model)?;
    settings["laplace"]["iterations_described"] =
        serde_json::json!(results.model.relaxed.laplace_iterations);
    settings["laplace"]["iterations_zones"] = serde_json::json!(results.zones.laplace_iterations);
    settings["incomplete_tracts_described"] = serde_json::json!(results.model.relaxed.incomplete);
    settings["incomplete_tracts_zones"] = serde_json::json!(results.zones.incomplete);
    let registry = quantities(&results);
    let figures = figures::all(&results)?;
    ctx.say("  exports: .feb, VTK, STL, per-fascicle CSV");
    let exports = crate::mg_model::export::model_exports(&results.model, &results.us)
        .map_err(|e| ChapterError::compute("ch4/exports", e))?;
    Ok(ChapterReport {
        id: ENTRY.id.into(),
        title: ENTRY.title.into(),
        tables: tables::all(&results, &registry, &published),
        registry,
        published,
        figures,
        narrative_template: narrative,
        inputs: hashes,
        settings,
        exports,
    })
}
