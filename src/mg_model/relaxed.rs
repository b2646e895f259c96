//! Chapter 4's relaxed model (§4.3.2, §4.3.4, §4.4.1): the reconstructed MG solid, its mesh, the
//! fibre field and the fascicle tracts with their 3D architecture.
//!
//! - Mesh: the structured mapped hexahedral grid of `crate::geometry::mg`, muscle and both
//!   aponeuroses sharing nodes on the interfaces, split into six tetrahedra per cell.
//! - Fibre field (§4.3.2): on the muscle alone, by the formulation of `[fibres] formulation`
//!   (`crate::flow::solve_field`): a harmonic potential with a uniform flux in through the origin
//!   and out through the insertion (`uniform_flux`), the potential held at `φ_o` / `φ_i` there
//!   (`potential`), or the creeping flow between 1 Pa / 0 Pa openings (`stokes`); zero flux (slip)
//!   elsewhere; fibres along `−∇φ` or `u`, made tangent to the slip walls. Where the origin and
//!   insertion are:
//!   * *as described*: the whole superficial interface is the origin, the whole deep interface the
//!     insertion;
//!   * *origin/insertion zones* (beyond the text, labelled): only the proximal fraction `f_o` of the
//!     superficial interface (by its proximodistal extent) and the distal fraction `f_i` of the deep
//!     interface; the rest of both interfaces are slip walls.
//! - Tracts (§4.3.4): seeded on the origin surface (face centroids thinned to one per square of
//!   `seed_spacing_mm` in the x-z plane, moved 1 µm into the muscle), traced both ways; complete
//!   tracts run from the origin to the insertion surface. Length = arc length `Σ |p_{k+1} − p_k|`.
//! - Pennation (§4.3.4, after Bolsterlee et al.): with unit end tangent `t` and the outward unit
//!   normal `n` of the surface face where the tract ends, the angle to the surface is
//!   `θ = atan2(|t·n|, |t − (t·n) n|)`: i) at the insertion to the deep aponeurosis, ii) at the
//!   origin to the superficial aponeurosis, iii) their mean; and, beside them, Handsfield et al.'s
//!   chord rule (the chord's angle to the mean aponeurosis normal within 5 mm of its ends).

use crate::flow::{solve_field, FibreField, FieldSettings, Formulation};
use crate::geometry::mg::{MgParams, MgSolid, Region, Resolution, SurfaceLabel};
use crate::mesh::TetMesh;
use crate::tract::measure::{chord_pennation_deg, end_pennation_deg};
use crate::tract::{trace_all, TractEnd, TractSettings};
use crate::ultrasound::FascicleEnd;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub use crate::tract::measure::CHORD_NORMAL_RADIUS_MM;

/// Label of the superficial interface outside the origin zone (a slip wall).
pub const SUPERFICIAL_SLIP: u32 = 11;
/// Label of the deep interface outside the insertion zone (a slip wall).
pub const DEEP_SLIP: u32 = 12;

/// Which surfaces carry the potential.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Boundary {
    /// The text's: the whole superficial interface (origin) and the whole deep one (insertion).
    AsDescribed,
    /// Beyond the text: the proximal `origin_fraction` of the superficial interface and the distal
    /// `insertion_fraction` of the deep interface.
    Zones {
        origin_fraction: f64,
        insertion_fraction: f64,
    },
}

/// Everything a relaxed-model run depends on (the cache key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub geometry: MgParams,
    pub cell_mm: f64,
    pub thickness_cells: usize,
    pub aponeurosis_cells: usize,
    pub boundary: Boundary,
    /// The fibre-field formulation (`[fibres] formulation`).
    pub formulation: Formulation,
    pub origin_potential: f64,
    pub insertion_potential: f64,
    pub laplace_tolerance: f64,
    /// The Brinkman friction of the `stokes` formulation (`crate::flow::stokes`).
    pub stokes_friction: f64,
    pub seed_spacing_mm: f64,
    pub initial_step_mm: f64,
    pub min_step_mm: f64,
    pub max_step_mm: f64,
    pub tolerance_mm: f64,
    pub max_length_mm: f64,
    /// Keep the polylines of the complete tracts (for figures and the ultrasound).
    pub keep_polylines: bool,
}

/// The architecture of one complete tract.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TractRecord {
    pub seed: [f64; 3],
    pub length_mm: f64,
    /// Angle at the insertion to the deep aponeurosis, degrees (`None` if no face was found).
    pub pa_deep_deg: Option<f64>,
    /// Angle at the origin to the superficial aponeurosis, degrees.
    pub pa_superficial_deg: Option<f64>,
    /// Handsfield et al.'s chord pennation (`compPennation.m`): the angle between the chord's
    /// direction and the mean aponeurosis normal within [`CHORD_NORMAL_RADIUS_MM`] of the two
    /// ends, as an angle to the surface, degrees.
    pub pa_chord_deg: Option<f64>,
    /// The polyline (origin → insertion), when kept.
    pub points: Vec<[f64; 3]>,
}

impl TractRecord {
    /// Pennation by definition iii: the mean of the two end angles (either alone if one is
    /// missing).
    pub fn pa_mean_deg(&self) -> Option<f64> {
        crate::ultrasound::pennation3d::mean_of_ends(self.pa_deep_deg, self.pa_superficial_deg)
    }
}

/// Mesh counts of one region set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeshCounts {
    pub nodes: usize,
    pub tets: usize,
    pub hexes: usize,
    pub parts: usize,
    pub min_quality: f64,
    pub volume_mm3: f64,
}

/// The result of one relaxed-model run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The full mesh: muscle and both aponeuroses.
    pub full_mesh: MeshCounts,
    /// The muscle mesh the fibre field is solved on.
    pub muscle_mesh: MeshCounts,
    pub laplace_iterations: usize,
    pub laplace_residual: f64,
    pub seeds: usize,
    /// Tracts ending on the origin and insertion surfaces.
    pub complete: Vec<TractRecord>,
    /// How the incomplete tracts ended, counted by kind (sorted keys).
    pub incomplete: BTreeMap<String, usize>,
    /// Superficial and deep interface areas carrying the potential, mm².
    pub origin_area_mm2: f64,
    pub insertion_area_mm2: f64,
}

impl RunResult {
    /// The complete tracts' polylines (origin → insertion; empty where not kept).
    pub fn complete_polylines(&self) -> Vec<Vec<Vector3<f64>>> {
        self.complete
            .iter()
            .map(|t| t.points.iter().map(|p| Vector3::from(*p)).collect())
            .collect()
    }
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("the MG solid: {0}")]
    Solid(#[from] crate::geometry::mg::MgError),
    #[error("the Laplace solve: {0}")]
    Laplace(#[from] crate::flow::FlowError),
    #[error("no origin-surface face to seed on")]
    NoSeeds,
}

fn counts(tets: &TetMesh, hexes: usize) -> MeshCounts {
    let mut used = vec![false; tets.nodes.len()];
    for t in &tets.tets {
        for &n in t {
            used[n] = true;
        }
    }
    let regions: std::collections::BTreeSet<u32> = tets.region.iter().copied().collect();
    MeshCounts {
        nodes: used.iter().filter(|u| **u).count(),
        tets: tets.tets.len(),
        hexes,
        parts: regions.len(),
        min_quality: tets.min_quality(),
        volume_mm3: tets.volume(),
    }
}

/// The resolution of a spec.
pub fn resolution(spec: &RunSpec) -> Resolution {
    Resolution {
        cell_mm: spec.cell_mm,
        thickness_cells: spec.thickness_cells,
        aponeurosis_cells: spec.aponeurosis_cells,
    }
}

/// Relabels the interfaces for the zone boundary condition: a superficial-interface face whose
/// centroid lies below `z_cut_origin` becomes [`SUPERFICIAL_SLIP`], a deep-interface face above
/// `z_cut_insertion` becomes [`DEEP_SLIP`], where the cuts are the fractions of each interface's
/// proximodistal extent (proximal share for the origin, distal share for the insertion).
pub fn relabel_zones(mesh: &mut TetMesh, origin_fraction: f64, insertion_fraction: f64) {
    let sup = SurfaceLabel::SuperficialInterface.id();
    let deep = SurfaceLabel::DeepInterface.id();
    let extent = |mesh: &TetMesh, label: u32| {
        let z: Vec<f64> = mesh.face_centroids(label).iter().map(|c| c.z).collect();
        let lo = z.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (s_lo, s_hi) = extent(mesh, sup);
    let (d_lo, d_hi) = extent(mesh, deep);
    let z_origin = s_hi - origin_fraction * (s_hi - s_lo);
    let z_insertion = d_lo + insertion_fraction * (d_hi - d_lo);
    for f in 0..mesh.faces.len() {
        let z = mesh.face_centroid(f).z;
        let face = &mut mesh.faces[f];
        if face.label == sup && z < z_origin {
            face.label = SUPERFICIAL_SLIP;
        } else if face.label == deep && z > z_insertion {
            face.label = DEEP_SLIP;
        }
    }
}

/// Seeds on the origin surface: candidate points on every origin face (its centroid and the
/// midpoints between the centroid and each corner), one per `spacing` square in x-z (the first
/// candidate in face order falling in each square, squares in sorted order), moved `1e-3` mm
/// inward along the face normal.
pub fn origin_seeds(mesh: &TetMesh, spacing: f64) -> Vec<Vector3<f64>> {
    let label = SurfaceLabel::SuperficialInterface.id();
    let mut chosen: BTreeMap<(i64, i64), Vector3<f64>> = BTreeMap::new();
    for f in 0..mesh.faces.len() {
        if mesh.faces[f].label != label {
            continue;
        }
        let c = mesh.face_centroid(f);
        let inward = -1e-3 * mesh.face_normal(f);
        let corners = mesh.faces[f].nodes.map(|n| mesh.nodes[n]);
        let candidates = [
            c,
            0.5 * (c + corners[0]),
            0.5 * (c + corners[1]),
            0.5 * (c + corners[2]),
        ];
        for p in candidates {
            let key = (
                (p.x / spacing).floor() as i64,
                (p.z / spacing).floor() as i64,
            );
            chosen.entry(key).or_insert(p + inward);
        }
    }
    chosen.into_values().collect()
}

fn end_kind(end: &TractEnd) -> String {
    match end {
        TractEnd::Surface { label, .. } => format!("surface {label}"),
        TractEnd::LeftDomain => "left the domain".into(),
        TractEnd::MaxLength => "maximum length".into(),
        TractEnd::Stalled => "stalled".into(),
    }
}

/// The muscle mesh (faces relabelled for the boundary condition), its potential and fibre field.
pub struct Field {
    pub solid: MgSolid,
    pub tets: TetMesh,
    pub hexes: usize,
    pub iterations: usize,
    pub residual: f64,
    pub field: FibreField,
}

/// The muscle mesh of `spec` with its faces labelled for the boundary condition (origin
/// [`SurfaceLabel::SuperficialInterface`], insertion [`SurfaceLabel::DeepInterface`]), the solid
/// and the number of hexahedra it was split from.
pub fn muscle_mesh(spec: &RunSpec) -> Result<(MgSolid, TetMesh, usize), RunError> {
    let solid = MgSolid::new(&spec.geometry)?;
    let muscle = solid.mesh(resolution(spec), &[Region::Muscle]);
    let mut tets = muscle.labelled_tets(&solid);
    if let Boundary::Zones {
        origin_fraction,
        insertion_fraction,
    } = spec.boundary
    {
        relabel_zones(&mut tets, origin_fraction, insertion_fraction);
    }
    Ok((solid, tets, muscle.hex.hexes.len()))
}

/// The muscle mesh of `spec` as a volume mesh for the own-muscle commands: its tetrahedra, and
/// the origin and insertion faces as the surfaces [`EXPORT_ORIGIN`] and [`EXPORT_INSERTION`].
pub fn muscle_volume(tets: &TetMesh) -> crate::mesh::volume::VolumeMesh {
    use crate::mesh::volume::{Cell, VolumeMesh};
    let mut v = VolumeMesh {
        nodes: tets.nodes.clone(),
        regions: vec!["muscle".to_string()],
        ..VolumeMesh::default()
    };
    v.cells = tets
        .tets
        .iter()
        .map(|t| Cell {
            kind: crate::fem::model::ElementKind::Tet4,
            nodes: t.to_vec(),
            region: 0,
        })
        .collect();
    for (name, label) in [
        (EXPORT_ORIGIN, SurfaceLabel::SuperficialInterface.id()),
        (EXPORT_INSERTION, SurfaceLabel::DeepInterface.id()),
    ] {
        let facets = tets
            .faces
            .iter()
            .filter(|f| f.label == label)
            .map(|f| f.nodes.to_vec())
            .collect();
        v.surfaces.insert(name.to_string(), facets);
    }
    v
}

/// The surface names of [`muscle_volume`].
pub const EXPORT_ORIGIN: &str = "superficial_interface";
pub const EXPORT_INSERTION: &str = "deep_interface";

/// Builds the muscle mesh of `spec` and solves its fibre field.
pub fn fibre_field(spec: &RunSpec) -> Result<Field, RunError> {
    let (solid, tets, hexes) = muscle_mesh(spec)?;
    let solved = solve_field(
        &tets,
        &[SurfaceLabel::SuperficialInterface.id()],
        &[SurfaceLabel::DeepInterface.id()],
        &FieldSettings {
            formulation: spec.formulation,
            tolerance: spec.laplace_tolerance,
            origin_potential: spec.origin_potential,
            insertion_potential: spec.insertion_potential,
            stokes_friction: spec.stokes_friction,
        },
    )?;
    Ok(Field {
        solid,
        hexes,
        tets,
        iterations: solved.iterations,
        residual: solved.relative_residual,
        field: solved.field,
    })
}

/// Builds the meshes, solves the fibre field and traces the tracts.
pub fn run(spec: &RunSpec) -> Result<RunResult, RunError> {
    let Field {
        solid,
        tets,
        hexes,
        iterations,
        residual,
        field,
    } = fibre_field(spec)?;
    let full = solid.mesh(
        resolution(spec),
        &[Region::Muscle, Region::SuperficialApo, Region::DeepApo],
    );
    let full_tets = full.labelled_tets(&solid);
    let full_mesh = counts(&full_tets, full.hex.hexes.len());
    let muscle_mesh = counts(&tets, hexes);
    let origin = SurfaceLabel::SuperficialInterface.id();
    let insertion = SurfaceLabel::DeepInterface.id();
    let seeds = origin_seeds(&tets, spec.seed_spacing_mm);
    if seeds.is_empty() {
        return Err(RunError::NoSeeds);
    }
    let settings = TractSettings {
        initial_step_mm: spec.initial_step_mm,
        min_step_mm: spec.min_step_mm,
        max_step_mm: spec.max_step_mm,
        tolerance_mm: spec.tolerance_mm,
        max_length_mm: spec.max_length_mm,
    };
    let tracts = trace_all(&field, &seeds, &settings);
    let mut complete = Vec::new();
    let mut incomplete = BTreeMap::new();
    for (seed, tract) in seeds.iter().zip(&tracts) {
        if tract.is_complete(origin, insertion) {
            complete.push(TractRecord {
                seed: [seed.x, seed.y, seed.z],
                length_mm: tract.length(),
                pa_deep_deg: end_pennation_deg(&field, tract, FascicleEnd::Last, insertion),
                pa_superficial_deg: end_pennation_deg(&field, tract, FascicleEnd::First, origin),
                pa_chord_deg: match (tract.points.first(), tract.points.last()) {
                    (Some(a), Some(b)) => chord_pennation_deg(&tets, *a, *b, origin, insertion),
                    _ => None,
                },
                points: if spec.keep_polylines {
                    tract.points.iter().map(|p| [p.x, p.y, p.z]).collect()
                } else {
                    Vec::new()
                },
            });
        } else {
            let kind = format!(
                "{} / {}",
                end_kind(&tract.origin_end),
                end_kind(&tract.insertion_end)
            );
            *incomplete.entry(kind).or_insert(0) += 1;
        }
    }
    Ok(RunResult {
        full_mesh,
        muscle_mesh,
        laplace_iterations: iterations,
        laplace_residual: residual,
        seeds: seeds.len(),
        complete,
        incomplete,
        origin_area_mm2: tets.surface_area(origin),
        insertion_area_mm2: tets.surface_area(insertion),
    })
}

/// Mean and sample SD (n − 1; 0 for one value; NaN for none), summed in order.
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
    (mean, (ss / (n - 1) as f64).sqrt())
}

/// The architecture summary of a set of complete tracts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Architecture {
    pub count: usize,
    pub fl_mean_mm: f64,
    pub fl_sd_mm: f64,
    pub fl_min_mm: f64,
    pub fl_max_mm: f64,
    pub pa_deep_mean_deg: f64,
    pub pa_deep_sd_deg: f64,
    pub pa_superficial_mean_deg: f64,
    pub pa_superficial_sd_deg: f64,
    pub pa_mean_deg: f64,
    pub pa_sd_deg: f64,
    /// Handsfield et al.'s chord pennation ([`TractRecord::pa_chord_deg`]).
    pub pa_chord_mean_deg: f64,
    pub pa_chord_sd_deg: f64,
}

/// Summarises `tracts` (pennation by definition iii is the headline `pa_mean_deg`).
pub fn architecture<'a>(tracts: impl Iterator<Item = &'a TractRecord> + Clone) -> Architecture {
    let fl: Vec<f64> = tracts.clone().map(|t| t.length_mm).collect();
    let deep: Vec<f64> = tracts.clone().filter_map(|t| t.pa_deep_deg).collect();
    let sup: Vec<f64> = tracts
        .clone()
        .filter_map(|t| t.pa_superficial_deg)
        .collect();
    let chord: Vec<f64> = tracts.clone().filter_map(|t| t.pa_chord_deg).collect();
    let mean: Vec<f64> = tracts.filter_map(|t| t.pa_mean_deg()).collect();
    let (fl_mean_mm, fl_sd_mm) = mean_sd(&fl);
    let (pa_deep_mean_deg, pa_deep_sd_deg) = mean_sd(&deep);
    let (pa_superficial_mean_deg, pa_superficial_sd_deg) = mean_sd(&sup);
    let (pa_mean_deg, pa_sd_deg) = mean_sd(&mean);
    let (pa_chord_mean_deg, pa_chord_sd_deg) = mean_sd(&chord);
    Architecture {
        count: fl.len(),
        fl_mean_mm,
        fl_sd_mm,
        fl_min_mm: fl.iter().copied().fold(f64::NAN, f64::min),
        fl_max_mm: fl.iter().copied().fold(f64::NAN, f64::max),
        pa_deep_mean_deg,
        pa_deep_sd_deg,
        pa_superficial_mean_deg,
        pa_superficial_sd_deg,
        pa_mean_deg,
        pa_sd_deg,
        pa_chord_mean_deg,
        pa_chord_sd_deg,
    }
}
