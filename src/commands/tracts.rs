//! `fascicle tracts MESH FIBRES --origin SURF --insertion SURF --seeds S --out DIR`: fascicle
//! tracts of a fibre field (`crate::own_muscle::tracts`), written as `tracts.vtk` (legacy VTK
//! polydata, double precision), `tracts.tck` (MRtrix), `tracts.trk` (TrackVis), `tracts.csv`
//! (one row per tract) and `tracts.json` (counts, means and SDs of the complete tracts).

use super::{check_out, fail, write_all};
use crate::formats;
use crate::own_muscle::tracts::{self, Seeds, MAX_SEEDS};
use crate::own_muscle::{self, OwnError, Units};
use std::path::Path;

/// What the command was asked.
pub struct TractsArgs<'a> {
    pub mesh: &'a Path,
    pub fibres: &'a Path,
    pub origin: &'a str,
    pub insertion: &'a str,
    pub seeds: &'a str,
    pub units: Units,
    pub max_step_mm: f64,
    pub max_length_mm: f64,
    pub curvature_degree: usize,
    pub out: &'a Path,
    pub quiet: bool,
}

/// Runs the command; returns the exit code.
pub fn run(a: &TractsArgs) -> i32 {
    if let Err(code) = check_out(a.out) {
        return code;
    }
    match compute(a) {
        Ok(files) => write_all(a.out, &files, a.quiet),
        Err(e) => fail(&e),
    }
}

fn compute(a: &TractsArgs) -> Result<Vec<(&'static str, Vec<u8>)>, OwnError> {
    let usage = |m: String| OwnError::Input {
        file: "command line".into(),
        message: m,
    };
    if !(a.max_step_mm.is_finite() && a.max_step_mm > 0.0 && a.max_step_mm <= 100.0) {
        return Err(usage(format!(
            "--max-step-mm {} is not a step: expected a length in (0, 100] mm",
            a.max_step_mm
        )));
    }
    if !(a.max_length_mm.is_finite() && a.max_length_mm > 0.0 && a.max_length_mm <= 1e5) {
        return Err(usage(format!(
            "--max-length-mm {} is not a length: expected (0, 1e5] mm",
            a.max_length_mm
        )));
    }
    if !(2..=20).contains(&a.curvature_degree) {
        return Err(usage(format!(
            "--curvature-degree {} : expected a degree in [2, 20] (curvature needs a second derivative)",
            a.curvature_degree
        )));
    }
    let seeds = Seeds::parse(a.seeds).map_err(|m| usage(format!("--seeds {m}")))?;
    let labelled = own_muscle::read_mesh(a.mesh, a.units)
        .and_then(|v| own_muscle::label(v, a.mesh, a.origin, a.insertion))?;
    let file = formats::vtu::parse(
        &formats::read_text(a.fibres)?,
        &a.fibres.display().to_string(),
    )?;
    let field = tracts::field_from_file(&labelled, &file, a.fibres)?;
    let estimate = seeds.estimate(&labelled);
    if estimate > MAX_SEEDS as f64 {
        return Err(usage(format!(
            "--seeds {} asks for about {estimate:.3e} seeds; the limit is {MAX_SEEDS:.0e} (each a tract of up to a thousand points): use a larger spacing",
            a.seeds
        )));
    }
    let points = seeds.points(&labelled, &field);
    if points.is_empty() {
        return Err(usage(format!(
            "--seeds {} gives no seed inside the muscle",
            a.seeds
        )));
    }
    if let Some(p) = points.iter().find(|p| field.locate(**p).is_none()) {
        return Err(usage(format!(
            "--seeds: the seed ({}, {}, {}) mm lies outside the muscle mesh",
            p.x, p.y, p.z
        )));
    }
    if !a.quiet {
        eprintln!("tracing {} tracts", points.len());
    }
    let traced = tracts::trace(&field, &points, a.max_step_mm, a.max_length_mm);
    let rows = tracts::measure(&field, &labelled, &points, &traced, a.curvature_degree);
    let lines: Vec<formats::Polyline> = traced.iter().map(|t| t.points.clone()).collect();
    if !a.quiet {
        let complete = rows.iter().filter(|r| r.complete).count();
        eprintln!(
            "{complete} of {} tracts run from '{}' to '{}'",
            rows.len(),
            a.origin,
            a.insertion
        );
    }
    Ok(vec![
        (
            "tracts.vtk",
            formats::polydata::write("fascicle tracts (mm)", &lines).into_bytes(),
        ),
        ("tracts.tck", formats::tck::write(&lines)),
        ("tracts.trk", formats::trk::write(&lines)),
        (
            "tracts.csv",
            tracts::csv(&rows, a.curvature_degree).into_bytes(),
        ),
        (
            "tracts.json",
            tracts::summary_json(&rows, a.mesh, a.fibres).into_bytes(),
        ),
    ])
}
