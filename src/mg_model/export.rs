//! Exports of the shared MG model for other tools (issue 4, "Exports"): the FE model as FEBio
//! input (`.feb`, solvable by FEBio: `fem::write_feb`), the mesh with fibres, displacements,
//! stress and `J` as VTK XML unstructured grids (`fem::write_vtu`; relaxed, and contracted at the
//! evaluation activation when the FE reached it; with the labelled calibration, its `.feb` and
//! `mg_model_contracted_calibrated.vtu`), the complete tracts as a legacy-VTK polyline
//! file (relaxed and contracted), the muscle's fibre-field mesh as Gmsh `.msh` (the two
//! interfaces as physical surfaces) with the tract seeds as CSV (what `fascicle fibres` and
//! `fascicle tracts` take), the three regions' closed surfaces as binary STL, and one
//! per-fascicle CSV per probe image (3D and linearized length and pennation to both lines, fraction
//! in the FOV, filters, and the image's aponeurosis lines), each as `(file name, bytes)`.

use super::contraction::{self, Snapshot};
use super::imaging::Placement;
use super::MgModel;
use crate::geometry::mg::surface::write_stl_binary;
use crate::geometry::mg::Region;
use crate::ultrasound::{AponeurosisLine, FallbackRule, LineRule};
use std::fmt::Write;

/// Seed points as CSV rows `x,y,z` (mm, shortest round-trip decimals), with a header.
pub fn seeds_csv(seeds: &[nalgebra::Vector3<f64>]) -> String {
    let mut s = String::from("x_mm,y_mm,z_mm\n");
    for p in seeds {
        let _ = writeln!(s, "{:?},{:?},{:?}", p.x, p.y, p.z);
    }
    s
}

/// Tracts as a legacy VTK polydata file of polylines (`crate::formats::polydata`).
pub use crate::formats::polydata::write as tracts_vtk;

/// The columns of one aponeurosis line in the per-fascicle CSV.
const LINE_COLUMNS: &str = "slope,intercept_mm,r_squared,regression_r_squared,rule,points";

fn line_fields(line: &AponeurosisLine) -> String {
    let rule = match line.rule {
        LineRule::Regression => "regression",
        LineRule::Picks => "picks",
        LineRule::Fallback(FallbackRule::NearestMuscle) => "fallback_nearest_muscle",
        LineRule::Fallback(FallbackRule::MostSuperficial) => "fallback_most_superficial",
    };
    format!(
        "{},{},{},{},{rule},{}",
        line.slope, line.intercept, line.r_squared, line.regression_r_squared, line.n_points
    )
}

/// The per-fascicle CSV of one probe image: one row per fascicle and state, with the linearized
/// pennation to the deep line (the reported angle) and to the superficial line, and the state's
/// two aponeurosis lines (`d = slope · a + intercept` in image coordinates, mm; the R² of the
/// points used and of the regression through every surface sample in the FOV; the rule that made
/// the line; the number of points it was fitted through), repeated on each row so that every row
/// stands alone.
pub fn placement_csv(p: &Placement) -> String {
    let line_header = |side: &str| {
        LINE_COLUMNS
            .split(',')
            .map(|c| format!("{side}_line_{c}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut s = format!(
        "state,fascicle,fraction_in_fov,length_3d_mm,pennation_3d_deg,linearized_length_mm,linearized_pennation_deg,linearized_pennation_superficial_deg,curved_length_2d_mm,passes_filters,present,{},{}\n",
        line_header("superficial"),
        line_header("deep"),
    );
    let opt = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
    for (state, records, image) in [
        ("relaxed", &p.table.relaxed_records, &p.pair.relaxed),
        (
            "contracted",
            &p.table.contracted_records,
            &p.pair.contracted,
        ),
    ] {
        if state == "contracted" && !p.contracted {
            continue;
        }
        let lines = format!(
            "{},{}",
            line_fields(&image.lines.superficial),
            line_fields(&image.lines.deep)
        );
        for r in records {
            let superficial = image
                .fascicles
                .get(r.id)
                .filter(|f| f.id == r.id)
                .and_then(|f| f.linearized.as_ref().ok())
                .map(|l| l.pennation_superficial_rad.to_degrees());
            let _ = writeln!(
                s,
                "{state},{},{},{},{},{},{},{},{},{},{},{lines}",
                r.id,
                r.fraction_in_fov,
                r.length_3d_mm,
                r.pennation_3d_rad.to_degrees(),
                opt(r.linearized_length_mm),
                opt(r.linearized_pennation_rad.map(f64::to_degrees)),
                opt(superficial),
                r.curved_length_2d_mm,
                r.passes_filters,
                r.present
            );
        }
    }
    s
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
    for p in placements {
        let [x, z] = p.probe.offset_mm;
        out.push((
            format!("fascicles_{x}_{z}.csv"),
            placement_csv(p).into_bytes(),
        ));
    }
    Ok(out)
}
