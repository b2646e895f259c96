//! Exports of the shared MG model for other tools (issue 4, "Exports"): the FE model as FEBio
//! input (`.feb`, solvable by FEBio: `fem::write_feb`), the mesh with fibres, displacements,
//! stress and `J` as VTK XML unstructured grids (`fem::write_vtu`; relaxed, and contracted at the
//! evaluation activation when the FE reached it; with the labelled calibration, its `.feb` and
//! `mg_model_contracted_calibrated.vtu`), the complete tracts as a legacy-VTK polyline
//! file (relaxed and contracted), the muscle's fibre-field mesh as Gmsh `.msh` (the two
//! interfaces as physical surfaces) with the tract seeds as CSV (what `fascicle fibres` and
//! `fascicle tracts` take), the three regions' closed surfaces as binary STL, the state the probe
//! sees (interface samples relaxed and contracted as CSV, each tract's 3D pennation, and
//! `probe.toml`: what `fascicle probe` takes with `tracts_relaxed.vtk` and
//! `tracts_contracted.vtk`), and one
//! per-fascicle CSV per probe image (3D and linearized length and pennation to both lines, fraction
//! in the FOV, filters, and the image's aponeurosis lines), each as `(file name, bytes)`.

use super::contraction::{self, Snapshot};
use super::imaging::Placement;
use super::MgModel;
use crate::formats::csv_points::write_points;
use crate::geometry::mg::surface::write_stl_binary;
use crate::geometry::mg::Region;
use crate::ultrasound::records_csv;
use std::fmt::Write;

/// Seed points as CSV rows `x,y,z` (mm, shortest round-trip decimals), with a header.
pub use crate::formats::csv_points::write_points as seeds_csv;

/// Tracts as a legacy VTK polydata file of polylines (`crate::formats::polydata`).
pub use crate::formats::polydata::write as tracts_vtk;

/// The per-fascicle CSV of one probe image (`crate::ultrasound::records`); the contracted rows
/// only when the FE reached the evaluation state.
pub fn placement_csv(p: &Placement) -> String {
    records_csv(&p.pair, &p.table, p.contracted)
}

/// Each complete tract's 3D pennation (definition iii, degrees; 90° where no angle was formed)
/// relaxed and contracted, rows `tract,relaxed_deg,contracted_deg` (what `fascicle probe
/// --pennation` reads); the relaxed angle stands in for the contracted one when the contraction
/// did not reach the evaluation state.
pub fn pennation_csv(model: &MgModel) -> String {
    let mut s = String::from("tract,relaxed_deg,contracted_deg\n");
    let contracted = model.contracted.as_ref().map(|c| &c.pa_deg);
    for (i, r) in model.relaxed_pa_deg.iter().enumerate() {
        let c = contracted.and_then(|c| c.get(i)).unwrap_or(r);
        let _ = writeln!(s, "{i},{r:?},{c:?}");
    }
    s
}

/// The probe of the chapter's placements as `fascicle probe` reads it (`own_muscle::probe`): the
/// `[probe]` footprint, the placements' offsets, the model's reference point, and the analysis
/// settings of `[probe]` and `[filters]`.
pub fn probe_toml(model: &MgModel, placements: &[Placement]) -> String {
    let p = &model.inputs.probe;
    let f = model.inputs.ultrasound_filters();
    let r = model.reference;
    let offsets: Vec<String> = placements
        .iter()
        .map(|q| format!("[{:?}, {:?}]", q.probe.offset_mm[0], q.probe.offset_mm[1]))
        .collect();
    format!(
        "# The probe of chapter 4's Table 4.3, for `fascicle probe` (written by the build).\n[probe]\nlength_mm = {:?}\nwidth_mm = {:?}\noffsets_mm = [{}]\nreference_mm = [{:?}, {:?}, {:?}]\n\n[analysis]\nmin_r_squared = {:?}\nmin_fraction_in_fov = {:?}\nmax_length_3d_mm = {:?}\nmax_pennation_3d_deg = {:?}\nsurface_sample_mm = {:?}\n",
        p.length_mm,
        p.width_mm,
        offsets.join(", "),
        r.x,
        r.y,
        r.z,
        p.min_r_squared,
        f.min_fraction_in_fov,
        f.max_length_3d_mm,
        f.max_pennation_3d_rad.to_degrees(),
        p.surface_sample_mm,
    )
}

/// Every model export (see the module documentation) and one CSV per placement, named
/// `fascicles_<x>_<z>.csv`.
pub fn model_exports(
    model: &MgModel,
    placements: &[Placement],
) -> Result<Vec<(String, Vec<u8>)>, super::relaxed::RunError> {
    let spec = model
        .inputs
        .fe_spec(model.inputs.fe.aponeurosis.youngs_modulus_mpa);
    let built = contraction::build(&spec)?;
    let fe = &built.model;
    let mut out: Vec<(String, Vec<u8>)> = vec![
        (
            "mg_model.feb".into(),
            crate::fem::write_feb(fe, &[]).into_bytes(),
        ),
        (
            "mg_model_relaxed.vtu".into(),
            crate::fem::write_vtu(fe, &Snapshot::to_step(None, fe)).into_bytes(),
        ),
        (
            "tracts_relaxed.vtk".into(),
            tracts_vtk(
                "fascicle: relaxed complete tracts (mm)",
                &model.relaxed_fascicles,
            )
            .into_bytes(),
        ),
    ];
    if model.is_calibrated() {
        let spec = model.contraction_spec(model.inputs.fe.aponeurosis.youngs_modulus_mpa);
        out.push((
            "mg_model_calibrated.feb".into(),
            crate::fem::write_feb(&contraction::build(&spec)?.model, &[]).into_bytes(),
        ));
    }
    if let Some(state) = &model.contraction().half_state {
        let name = if model.is_calibrated() {
            "mg_model_contracted_calibrated.vtu"
        } else {
            "mg_model_contracted.vtu"
        };
        out.push((
            name.into(),
            crate::fem::write_vtu(fe, &Snapshot::to_step(Some(state), fe)).into_bytes(),
        ));
    }
    if let Some(c) = &model.contracted {
        out.push((
            "tracts_contracted.vtk".into(),
            tracts_vtk("fascicle: contracted complete tracts (mm)", &c.fascicles).into_bytes(),
        ));
    }
    // The fibre-field mesh and the tract seeds, for `fascicle fibres` and `fascicle tracts`
    // (tests/own_muscle_round_trip.rs feeds them back and gets chapter 4's tracts).
    let run = &model.inputs.described();
    let (_, tets, _) = super::relaxed::muscle_mesh(run)?;
    out.push((
        "mg_muscle.msh".into(),
        crate::formats::msh::write(&super::relaxed::muscle_volume(&tets)).into_bytes(),
    ));
    out.push((
        "tract_seeds.csv".into(),
        seeds_csv(&super::relaxed::origin_seeds(&tets, run.seed_spacing_mm)).into_bytes(),
    ));
    for (region, name) in [
        (Region::Muscle, "muscle"),
        (Region::SuperficialApo, "superficial_aponeurosis"),
        (Region::DeepApo, "deep_aponeurosis"),
    ] {
        let mut bytes = Vec::new();
        write_stl_binary(
            &mut bytes,
            &format!("fascicle MG {name} (mm)"),
            &model.solid.boundary_triangles(region, 8),
        )
        .expect("writing to memory");
        out.push((format!("{name}.stl"), bytes));
    }
    // The state the probe sees, for `fascicle probe` (tests/own_muscle_round_trip.rs feeds it back
    // and gets Table 4.3): the interface samples the aponeurosis lines are fitted through, each
    // tract's 3D pennation, and the probe.
    out.push((
        "superficial_interface.csv".into(),
        write_points(&model.superficial).into_bytes(),
    ));
    out.push((
        "deep_interface.csv".into(),
        write_points(&model.deep).into_bytes(),
    ));
    if let Some(c) = &model.contracted {
        out.push((
            "superficial_interface_contracted.csv".into(),
            write_points(&c.superficial).into_bytes(),
        ));
        out.push((
            "deep_interface_contracted.csv".into(),
            write_points(&c.deep).into_bytes(),
        ));
    }
    out.push((
        "tracts_pennation.csv".into(),
        pennation_csv(model).into_bytes(),
    ));
    out.push((
        "probe.toml".into(),
        probe_toml(model, placements).into_bytes(),
    ));
    for p in placements {
        let [x, z] = p.probe.offset_mm;
        out.push((
            format!("fascicles_{x}_{z}.csv"),
            placement_csv(p).into_bytes(),
        ));
    }
    Ok(out)
}
