//! `fascicle tracts`: the fascicle tracts of §4.3.4 on a user's fibre field (streamlines of the
//! field from seeds, by `crate::tract`, the chapters' tracer) and what each one measures:
//! length; pennation three ways, as chapter 4 measures its tracts (`crate::tract::measure`: the
//! end tangent against the origin surface's tangent plane at the origin end, the same at the
//! insertion end, and the chord, end to end, against the mean surface normal near its ends:
//! Handsfield et al.'s `compPennation.m`);
//! curvature by Eq. 8 on a polynomial fit of the stated degree (`crate::tract::curvature`, §6.2.1);
//! and whether it runs from the origin to the insertion (complete).
//!
//! The field is read back from the `.vtu` of `fascicle fibres`: the element directions are the
//! cells' fibres; the nodal directions and the potential (that the tracer measures its progress
//! by) are the file's at the mesh's nodes, and the means of their corners at the centre nodes of
//! a HEX8 split. A `.vtu` without a potential gets the one whose gradient best matches the
//! fibres (`flow::potential_of_directions`); without nodal directions, the volume-weighted mean
//! of the cells' fibres at each node.

use super::{LabelledMesh, OwnError, INSERTION_LABEL, ORIGIN_LABEL};
use crate::flow::{potential_of_directions, FibreField};
use crate::formats::vtu::FieldFile;
use crate::tract::curvature::mean_curvature_per_m;
use crate::tract::measure::{chord_pennation_deg, end_pennation_deg};
use crate::tract::{trace_all, Tract, TractEnd, TractSettings};
use crate::ultrasound::FascicleEnd;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// The fibre field of `file` on the split mesh of `labelled` (the same mesh: node count, cell
/// count and each cell's nodes, up to orientation, must match).
pub fn field_from_file(
    labelled: &LabelledMesh,
    file: &FieldFile,
    path: &Path,
) -> Result<FibreField, OwnError> {
    let volume = &labelled.volume;
    let same_cells = file.mesh.cells.len() == volume.cells.len()
        && file.mesh.cells.iter().zip(&volume.cells).all(|(a, b)| {
            let (mut x, mut y) = (a.nodes.clone(), b.nodes.clone());
            x.sort_unstable();
            y.sort_unstable();
            x == y
        });
    if file.mesh.nodes.len() != volume.nodes.len() || !same_cells {
        return Err(OwnError::input(
            path,
            format!(
                "the field's mesh ({} nodes, {} cells) is not the mesh given ({} nodes, {} cells): expected the .vtu that `fascicle fibres` wrote for this mesh",
                file.mesh.nodes.len(),
                file.mesh.cells.len(),
                volume.nodes.len(),
                volume.cells.len()
            ),
        ));
    }
    let split = &labelled.split;
    let mesh = &split.mesh;
    let element: Vec<Vector3<f64>> = split.parent.iter().map(|&c| file.fibre[c]).collect();
    let unit = |d: &Vector3<f64>| d.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
    let nodal: Vec<Vector3<f64>> = match &file.direction {
        // The file's own values as they are (bit for bit), the centre nodes' means made unit.
        Some(d) => {
            let mut all = split.extend_nodal(d);
            all[d.len()..].iter_mut().for_each(|v| *v = unit(v));
            all
        }
        None => {
            let mut sum = vec![Vector3::zeros(); mesh.nodes.len()];
            for (t, tet) in mesh.tets.iter().enumerate() {
                for &n in tet {
                    sum[n] += mesh.tet_volume(t) * element[t];
                }
            }
            sum.iter().map(unit).collect()
        }
    };
    let phi = match &file.potential {
        Some(p) => split.extend_nodal(p),
        None => potential_of_directions(mesh, &element).map_err(|e| OwnError::Failed {
            file: path.display().to_string(),
            message: format!("the potential of the fibres: {e}"),
        })?,
    };
    Ok(FibreField::from_parts(mesh, &phi, &element, &nodal))
}

/// Where tracts start.
#[derive(Debug, Clone, PartialEq)]
pub enum Seeds {
    /// Every origin face's centroid (after a HEX8 split: four per quadrilateral), or with a
    /// spacing the first of them in each cube of that edge; moved 1 µm into the muscle.
    Origin(Option<f64>),
    /// A cubic lattice of this spacing (mm) over the mesh's box, the points inside the muscle.
    Grid(f64),
    /// Given points (mm).
    Points(Vec<Vector3<f64>>),
}

/// The largest number of seeds (each a tract of up to a thousand points).
pub const MAX_SEEDS: usize = 1_000_000;

impl Seeds {
    /// Parses `origin`, `origin:SPACING` or `grid:SPACING`; anything else is a CSV file of
    /// `x,y,z` rows (a header row allowed).
    pub fn parse(text: &str) -> Result<Seeds, String> {
        let spacing = |s: &str| -> Result<f64, String> {
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                _ => Err(format!(
                    "'{s}' is not a spacing: expected a positive length in mm"
                )),
            }
        };
        if text == "origin" {
            return Ok(Seeds::Origin(None));
        }
        if let Some(s) = text.strip_prefix("origin:") {
            return Ok(Seeds::Origin(Some(spacing(s)?)));
        }
        if let Some(s) = text.strip_prefix("grid:") {
            return Ok(Seeds::Grid(spacing(s)?));
        }
        let path = Path::new(text);
        if !path.is_file() {
            return Err(format!(
                "'{}' is not origin, origin:SPACING, grid:SPACING or a readable CSV file of x,y,z seeds",
                crate::quote::clip(text)
            ));
        }
        let points = crate::formats::read_points(path).map_err(|e| e.to_string())?;
        Ok(Seeds::Points(points))
    }

    /// The seed points on `labelled`'s mesh.
    pub fn points(&self, labelled: &LabelledMesh, field: &FibreField) -> Vec<Vector3<f64>> {
        let mesh = &labelled.split.mesh;
        match self {
            Seeds::Origin(spacing) => {
                let mut chosen: BTreeMap<(i64, i64, i64), Vector3<f64>> = BTreeMap::new();
                let mut all = Vec::new();
                for (f, face) in mesh.faces.iter().enumerate() {
                    if face.label != ORIGIN_LABEL {
                        continue;
                    }
                    let p = mesh.face_centroid(f) - 1e-3 * mesh.face_normal(f);
                    match spacing {
                        None => all.push(p),
                        Some(s) => {
                            let key = (
                                (p.x / s).floor() as i64,
                                (p.y / s).floor() as i64,
                                (p.z / s).floor() as i64,
                            );
                            chosen.entry(key).or_insert(p);
                        }
                    }
                }
                if spacing.is_some() {
                    chosen.into_values().collect()
                } else {
                    all
                }
            }
            Seeds::Grid(s) => {
                let (lo, hi) = labelled.volume.bbox();
                let n = ((hi - lo) / *s).map(|v| v.floor() as usize + 1);
                let mut out = Vec::new();
                for i in 0..n.x {
                    for j in 0..n.y {
                        for k in 0..n.z {
                            let p = lo + Vector3::new(i as f64, j as f64, k as f64) * *s;
                            if field.locate(p).is_some() {
                                out.push(p);
                            }
                        }
                    }
                }
                out
            }
            Seeds::Points(p) => p.clone(),
        }
    }

    /// The number of points [`Seeds::points`] would make, without making them (for the bound).
    pub fn estimate(&self, labelled: &LabelledMesh) -> f64 {
        match self {
            Seeds::Origin(_) => labelled.split.mesh.faces.len() as f64,
            Seeds::Grid(s) => {
                let (lo, hi) = labelled.volume.bbox();
                ((hi - lo) / *s).iter().map(|v| v.floor() + 1.0).product()
            }
            Seeds::Points(p) => p.len() as f64,
        }
    }
}

/// What one tract measures (angles in degrees, NaN where undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct TractRow {
    pub seed: Vector3<f64>,
    pub points: usize,
    pub complete: bool,
    pub origin_end: String,
    pub insertion_end: String,
    pub length_mm: f64,
    pub pennation_origin_deg: f64,
    pub pennation_insertion_deg: f64,
    pub pennation_chord_deg: f64,
    pub curvature_mean_per_m: f64,
    pub curvature_max_per_m: f64,
}

fn end_name(end: &TractEnd, labelled: &LabelledMesh) -> String {
    match end {
        TractEnd::Surface { label, .. } if *label == ORIGIN_LABEL => labelled.origin.clone(),
        TractEnd::Surface { label, .. } if *label == INSERTION_LABEL => labelled.insertion.clone(),
        TractEnd::Surface { .. } => "wall".into(),
        TractEnd::LeftDomain => "outside the mesh".into(),
        TractEnd::MaxLength => "maximum length".into(),
        TractEnd::Stalled => "stalled".into(),
    }
}

/// Measures each tract (see the module documentation); curvature by a fit of `degree` over 100
/// samples.
pub fn measure(
    field: &FibreField,
    labelled: &LabelledMesh,
    seeds: &[Vector3<f64>],
    tracts: &[Tract],
    degree: usize,
) -> Vec<TractRow> {
    seeds
        .iter()
        .zip(tracts)
        .map(|(seed, t)| {
            let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
            let (first, last) = (t.points[0], t.points[t.points.len() - 1]);
            let mesh = &labelled.split.mesh;
            let curvature = mean_curvature_per_m(&t.points, degree, 100).ok();
            TractRow {
                seed: *seed,
                points: t.points.len(),
                complete: t.is_complete(ORIGIN_LABEL, INSERTION_LABEL),
                origin_end: end_name(&t.origin_end, labelled),
                insertion_end: end_name(&t.insertion_end, labelled),
                length_mm: t.length(),
                pennation_origin_deg: nan(end_pennation_deg(
                    field,
                    t,
                    FascicleEnd::First,
                    ORIGIN_LABEL,
                )),
                pennation_insertion_deg: nan(end_pennation_deg(
                    field,
                    t,
                    FascicleEnd::Last,
                    INSERTION_LABEL,
                )),
                pennation_chord_deg: nan(chord_pennation_deg(
                    mesh,
                    first,
                    last,
                    ORIGIN_LABEL,
                    INSERTION_LABEL,
                )),
                curvature_mean_per_m: curvature.map_or(f64::NAN, |c| c.mean_per_m),
                curvature_max_per_m: curvature.map_or(f64::NAN, |c| c.max_per_m),
            }
        })
        .collect()
}

/// Traces from every seed with the chapters' tracer (its default settings, with the largest step
/// and the longest length followed from a seed each way given).
pub fn trace(
    field: &FibreField,
    seeds: &[Vector3<f64>],
    max_step_mm: f64,
    max_length_mm: f64,
) -> Vec<Tract> {
    let settings = TractSettings {
        max_step_mm,
        max_length_mm,
        ..TractSettings::default()
    };
    trace_all(field, seeds, &settings)
}

fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// The per-tract CSV (`curvature_degree` named in the header).
pub fn csv(rows: &[TractRow], degree: usize) -> String {
    let mut s = format!("tract,seed_x_mm,seed_y_mm,seed_z_mm,points,complete,origin_end,insertion_end,length_mm,pennation_origin_deg,pennation_insertion_deg,pennation_chord_deg,curvature_mean_per_m_degree{degree},curvature_max_per_m_degree{degree}\n");
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "{i},{:?},{:?},{:?},{},{},{},{},{},{},{},{},{},{}",
            r.seed.x,
            r.seed.y,
            r.seed.z,
            r.points,
            r.complete,
            csv_text(&r.origin_end),
            csv_text(&r.insertion_end),
            cell(r.length_mm),
            cell(r.pennation_origin_deg),
            cell(r.pennation_insertion_deg),
            cell(r.pennation_chord_deg),
            cell(r.curvature_mean_per_m),
            cell(r.curvature_max_per_m),
        );
    }
    s
}

fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A JSON summary: counts and the mean ± SD of the complete tracts' measures.
pub fn summary_json(rows: &[TractRow], mesh: &Path, fibres: &Path) -> String {
    let complete: Vec<&TractRow> = rows.iter().filter(|r| r.complete).collect();
    let stat = |f: &dyn Fn(&TractRow) -> f64| {
        let v: Vec<f64> = complete
            .iter()
            .map(|r| f(r))
            .filter(|v| v.is_finite())
            .collect();
        serde_json::json!({
            "n": v.len(),
            "mean": if v.is_empty() { None } else { Some(crate::tract::arch::mean(&v)) },
            "sd": if v.len() < 2 { None } else { Some(crate::tract::arch::sd(&v)) },
        })
    };
    let value = serde_json::json!({
        "mesh": mesh.display().to_string(),
        "fibres": fibres.display().to_string(),
        "tracts": rows.len(),
        "complete": complete.len(),
        "length_mm": stat(&|r| r.length_mm),
        "pennation_origin_deg": stat(&|r| r.pennation_origin_deg),
        "pennation_insertion_deg": stat(&|r| r.pennation_insertion_deg),
        "pennation_chord_deg": stat(&|r| r.pennation_chord_deg),
        "curvature_mean_per_m": stat(&|r| r.curvature_mean_per_m),
    });
    serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
}
