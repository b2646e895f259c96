//! One run of the ex vivo model (§3.3.2-3.3.3, §3.4): mesh the solid, solve the Laplace fibre
//! field (φ = 1 on the proximal tendon, 0 on the distal tendon, zero flux elsewhere, the guide
//! walls included), trace streamlines from seeds on the mid-frontal plane, and measure the tracts.
//!
//! A run is a pure function of its [`RunSpec`], so the build caches it by content hash.

use super::inputs::Inputs;
use super::solid::{Solid, SolidSpec, DISTAL_TENDON, PROXIMAL_TENDON};
use crate::flow::{solve_field, FieldSettings};
use crate::tract::arch::angle_to_plane;
use crate::tract::{trace_all, Tract, TractSettings};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Everything that determines a run (and its cache key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub solid: SolidSpec,
    /// Cells across the width and layers through the thickness (the spacing along the muscle
    /// follows from them, see [`Solid::grid`]).
    pub cells: [usize; 2],
    /// The fibre field's formulation and solver settings (`[fibres]`).
    pub fibres: FieldSettings,
    pub seed_spacing_mm: f64,
    pub tract: TractSpec,
    pub region_length_fraction: f64,
    pub region_width_fraction: f64,
    /// Keep polylines (resampled) of the complete tracts, for figures.
    pub keep_polylines: bool,
}

/// The streamline settings (a serialisable mirror of [`TractSettings`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TractSpec {
    pub initial_step_mm: f64,
    pub min_step_mm: f64,
    pub max_step_mm: f64,
    pub tolerance_mm: f64,
    pub max_length_mm: f64,
}

impl TractSpec {
    pub fn from_inputs(inputs: &Inputs) -> TractSpec {
        let t = &inputs.tracts;
        TractSpec {
            initial_step_mm: t.initial_step_mm,
            min_step_mm: t.min_step_mm,
            max_step_mm: t.max_step_mm,
            tolerance_mm: t.tolerance_mm,
            max_length_mm: t.max_length_mm,
        }
    }

    fn settings(&self) -> TractSettings {
        TractSettings {
            initial_step_mm: self.initial_step_mm,
            min_step_mm: self.min_step_mm,
            max_step_mm: self.max_step_mm,
            tolerance_mm: self.tolerance_mm,
            max_length_mm: self.max_length_mm,
        }
    }
}

/// One seeded tract, measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TractRecord {
    pub seed: [f64; 3],
    /// Reached the proximal tendon one way and the distal tendon the other.
    pub complete: bool,
    /// How each end stopped: the label of the surface reached, or 0 when it did not reach one.
    pub end_labels: [u32; 2],
    pub length_mm: f64,
    /// Angle of the origin-to-insertion chord to the coronal face (degrees).
    pub chord_angle_deg: f64,
    /// Length-weighted mean angle of the tract's segments to the coronal face (degrees).
    pub mean_angle_deg: f64,
    /// Index of the sampling region (0 proximal, 1 central, 2 distal) its seed lies in.
    pub region: Option<usize>,
    /// The tract resampled to a few points (figures only; empty unless kept).
    pub polyline: Vec<[f64; 3]>,
}

/// A sampling box on the mid-frontal plane (Figure 3.2B).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionBox {
    pub z_min_mm: f64,
    pub z_max_mm: f64,
    /// Half-width as a fraction of the local outline half-width.
    pub width_fraction: f64,
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub nodes: usize,
    pub tets: usize,
    pub min_tet_quality: f64,
    /// Connected parts of the mesh (tets sharing a face are connected): the cuts divide it.
    pub parts: usize,
    pub outline_area_mm2: f64,
    pub volume_eq4_mm3: f64,
    pub volume_mesh_mm3: f64,
    pub guide_angle_deg: f64,
    pub laplace_iterations: usize,
    pub laplace_residual: f64,
    /// Largest excursion of the discrete potential outside the range it takes on the tendons,
    /// relative to that range (0 when the discrete maximum principle holds).
    pub potential_overshoot: f64,
    pub regions: Vec<RegionBox>,
    pub tracts: Vec<TractRecord>,
    /// Fibre directions sampled on the mid-width sagittal section: (y, z, dy, dz).
    pub sagittal_vectors: Vec<[f64; 4]>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("solid: {0}")]
    Solid(#[from] super::solid::SolidError),
    #[error("Laplace solve: {0}")]
    Flow(#[from] crate::flow::FlowError),
}

/// The three sampling boxes: the middle of each part's tendon-to-tendon band, at mid-thickness.
fn region_boxes(solid: &Solid, length_fraction: f64, width_fraction: f64) -> Vec<RegionBox> {
    let s = &solid.spec;
    let g = s.guides;
    let half_run = 0.5 * g.run_mm;
    let lm = s.muscle_length_mm;
    // Each part's fibres start on its third of the proximal tendon (superficial face) and run
    // parallel to the guides; at mid-thickness they lie half a run distal of their start.
    let proximal_start = lm - s.proximal_tendon_length_mm;
    let parts = [
        (g.first_mid_z_mm, lm - half_run),
        (g.second_mid_z_mm, g.first_mid_z_mm),
        (proximal_start - half_run, g.second_mid_z_mm),
    ];
    parts
        .iter()
        .map(|&(a, b)| {
            let (lo, hi) = (a.max(0.0), b.min(lm));
            let mid = 0.5 * (lo + hi);
            let half = 0.5 * length_fraction * (hi - lo);
            RegionBox {
                z_min_mm: mid - half,
                z_max_mm: mid + half,
                width_fraction,
            }
        })
        .collect()
}

fn region_of(solid: &Solid, boxes: &[RegionBox], seed: Vector3<f64>) -> Option<usize> {
    boxes.iter().position(|b| {
        seed.z >= b.z_min_mm
            && seed.z <= b.z_max_mm
            && seed.x.abs() <= b.width_fraction * 0.5 * solid.width_at(seed.z)
    })
}

/// Seeds on the mid-frontal plane: a regular grid of `spacing`, centred across the width.
fn seeds(solid: &Solid, spacing: f64) -> Vec<Vector3<f64>> {
    let s = &solid.spec;
    let y = 0.5 * s.thickness_mm;
    let mut out = Vec::new();
    let nz = (s.muscle_length_mm / spacing).floor() as usize;
    for k in 0..nz {
        let z = (k as f64 + 0.5) * spacing;
        let w = solid.width_at(z);
        let nx = (w / spacing).floor() as usize;
        for i in 0..nx {
            let x = (i as f64 - 0.5 * (nx as f64 - 1.0)) * spacing;
            out.push(Vector3::new(x, y, z));
        }
    }
    out
}

/// Tract ends within this distance of a tendon face, on a wall, count as reaching the tendon
/// (see [`Solid::end_tendon`]).
pub const END_SNAP_MM: f64 = 0.05;

fn end_label(solid: &Solid, e: &crate::tract::TractEnd) -> u32 {
    match e {
        crate::tract::TractEnd::Surface { label, point } => {
            solid.end_tendon(*label, *point, END_SNAP_MM)
        }
        _ => 0,
    }
}

fn measure(t: &Tract) -> (f64, f64, f64) {
    let coronal_normal = Vector3::y();
    let pts = &t.points;
    let length = t.length();
    if pts.len() < 2 || length == 0.0 {
        return (length, f64::NAN, f64::NAN);
    }
    let chord = angle_to_plane(pts[pts.len() - 1] - pts[0], coronal_normal).to_degrees();
    let mut weighted = 0.0;
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        weighted += d.norm() * angle_to_plane(d, coronal_normal).to_degrees();
    }
    (length, chord, weighted / length)
}

/// Runs the model.
pub fn run(spec: &RunSpec) -> Result<RunResult, RunError> {
    let solid = Solid::new(spec.solid.clone())?;
    let [u, v, w] = solid.grid(spec.cells[0], spec.cells[1]);
    let hex = crate::mesh::mapped_grid(
        &u,
        &v,
        &w,
        |p| solid.map(p),
        |_, c| !solid.in_cut(solid.zeta_of(c)),
        |_, _| 0,
    );
    let mut mesh = hex.to_tets();
    mesh.label_faces(|c, n| solid.face_label(c, n));
    let solved = solve_field(&mesh, &[PROXIMAL_TENDON], &[DISTAL_TENDON], &spec.fibres)?;
    let field = &solved.field;
    let boxes = region_boxes(
        &solid,
        spec.region_length_fraction,
        spec.region_width_fraction,
    );
    let seeds: Vec<Vector3<f64>> = seeds(&solid, spec.seed_spacing_mm)
        .into_iter()
        .filter(|&p| field.locate(p).is_some())
        .collect();
    let tracts = trace_all(field, &seeds, &spec.tract.settings());
    let records = seeds
        .iter()
        .zip(&tracts)
        .map(|(seed, t)| {
            let end_labels = [
                end_label(&solid, &t.origin_end),
                end_label(&solid, &t.insertion_end),
            ];
            let complete = end_labels == [PROXIMAL_TENDON, DISTAL_TENDON];
            let (length_mm, chord_angle_deg, mean_angle_deg) = measure(t);
            TractRecord {
                seed: [seed.x, seed.y, seed.z],
                complete,
                end_labels,
                length_mm,
                chord_angle_deg,
                mean_angle_deg,
                region: region_of(&solid, &boxes, *seed),
                polyline: if spec.keep_polylines {
                    crate::tract::resample(&t.points, 16)
                        .iter()
                        .map(|p| [p.x, p.y, p.z])
                        .collect()
                } else {
                    Vec::new()
                },
            }
        })
        .collect();
    let mut sagittal_vectors = Vec::new();
    let s = &solid.spec;
    for k in 0..=60 {
        let z = s.muscle_length_mm * (k as f64 + 0.5) / 61.0;
        for j in 0..4 {
            let y = s.thickness_mm * (j as f64 + 0.5) / 4.0;
            if let Some(d) = field.direction_at(Vector3::new(0.0, y, z)) {
                sagittal_vectors.push([y, z, d.y, d.z]);
            }
        }
    }
    Ok(RunResult {
        nodes: mesh.nodes.len(),
        tets: mesh.tets.len(),
        min_tet_quality: mesh.min_quality(),
        parts: connected_components(&mesh),
        outline_area_mm2: solid.outline_area_mm2(),
        volume_eq4_mm3: solid.volume_eq4_mm3(),
        volume_mesh_mm3: mesh.volume(),
        guide_angle_deg: s.guides.angle(s.thickness_mm).to_degrees(),
        laplace_iterations: solved.iterations,
        laplace_residual: solved.relative_residual,
        potential_overshoot: overshoot(&mesh, field.phi()),
        regions: boxes,
        tracts: records,
        sagittal_vectors,
    })
}

/// The largest excursion of `phi` outside the range of its values on the tendon faces' nodes,
/// relative to that range.
fn overshoot(mesh: &crate::mesh::TetMesh, phi: &[f64]) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for face in mesh
        .faces
        .iter()
        .filter(|f| f.label == PROXIMAL_TENDON || f.label == DISTAL_TENDON)
    {
        for &n in &face.nodes {
            lo = lo.min(phi[n]);
            hi = hi.max(phi[n]);
        }
    }
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        return 0.0;
    }
    phi.iter()
        .map(|&p| ((p - hi).max(lo - p) / range).max(0.0))
        .fold(0.0, f64::max)
}

/// The headline architecture of a run (§3.4.2's model values and §3.4.1's distribution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Architecture {
    pub complete_tracts: usize,
    /// Mean of the three regional means of fibre length (the text's "average fiber length").
    pub fiber_length_regions_mm: f64,
    pub fiber_length_region_means_mm: [f64; 3],
    pub fiber_length_all_mean_mm: f64,
    pub fiber_length_all_sd_mm: f64,
    pub fiber_length_min_mm: f64,
    pub fiber_length_max_mm: f64,
    pub fiber_length_mode_mm: f64,
    /// Mean of the regional means of the tracts' chord angle to the coronal face.
    pub fiber_angle_regions_deg: f64,
    pub fiber_mean_angle_regions_deg: f64,
    pub guide_angle_deg: f64,
}

impl RunResult {
    /// Lengths of the complete tracts.
    pub fn complete_lengths(&self) -> Vec<f64> {
        self.tracts
            .iter()
            .filter(|t| t.complete)
            .map(|t| t.length_mm)
            .collect()
    }

    pub fn architecture(&self, mode_bin_mm: f64) -> Architecture {
        let complete: Vec<&TractRecord> = self.tracts.iter().filter(|t| t.complete).collect();
        let lengths: Vec<f64> = complete.iter().map(|t| t.length_mm).collect();
        let regional = |f: &dyn Fn(&TractRecord) -> f64| -> [f64; 3] {
            let mut out = [f64::NAN; 3];
            for (r, o) in out.iter_mut().enumerate() {
                let vals: Vec<f64> = complete
                    .iter()
                    .filter(|t| t.region == Some(r))
                    .map(|t| f(t))
                    .collect();
                *o = crate::tract::arch::mean(&vals);
            }
            out
        };
        let fl = regional(&|t| t.length_mm);
        let pa = regional(&|t| t.chord_angle_deg);
        let pa_mean = regional(&|t| t.mean_angle_deg);
        let bins = (200.0 / mode_bin_mm).ceil() as usize;
        Architecture {
            complete_tracts: complete.len(),
            fiber_length_regions_mm: crate::tract::arch::mean(&fl),
            fiber_length_region_means_mm: fl,
            fiber_length_all_mean_mm: crate::tract::arch::mean(&lengths),
            fiber_length_all_sd_mm: crate::tract::arch::sd(&lengths),
            fiber_length_min_mm: lengths.iter().copied().fold(f64::INFINITY, f64::min),
            fiber_length_max_mm: lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            fiber_length_mode_mm: crate::tract::arch::histogram_mode(
                &lengths,
                0.0,
                mode_bin_mm,
                bins,
            ),
            fiber_angle_regions_deg: crate::tract::arch::mean(&pa),
            fiber_mean_angle_regions_deg: crate::tract::arch::mean(&pa_mean),
            guide_angle_deg: self.guide_angle_deg,
        }
    }
}

/// Number of connected components of a tet mesh (tets sharing a face are connected).
pub fn connected_components(mesh: &crate::mesh::TetMesh) -> usize {
    let nb = mesh.neighbours();
    let mut seen = vec![false; mesh.tets.len()];
    let mut count = 0;
    for start in 0..mesh.tets.len() {
        if seen[start] {
            continue;
        }
        count += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(t) = stack.pop() {
            for n in nb[t].iter().flatten() {
                if !seen[*n] {
                    seen[*n] = true;
                    stack.push(*n);
                }
            }
        }
    }
    count
}
