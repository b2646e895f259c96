//! The virtual probe on a user's muscle (`fascicle probe`): the simulated ultrasound of
//! §4.3.5-§4.3.6 (Figure 4.4's subprocesses, `crate::ultrasound`) over tracts and aponeurosis
//! surfaces read from files, in the relaxed and, when given, the contracted state. The chapters
//! image the shared MG model through the same functions (`mg_model::imaging`), so a model
//! exported by the build and fed back here gives chapter 4's Table 4.3 again
//! (tests/own_muscle_round_trip.rs).
//!
//! **Probe file** (`probe.toml`, every key optional but the section):
//!
//! ```toml
//! [probe]
//! length_mm = 60.0              # footprint along the muscle (§4.3.5)
//! width_mm = 15.0               # footprint across it
//! offsets_mm = [[0.0, 0.0], [15.0, 5.0]]   # [x, z] from the reference point, one image each
//! roll_deg = 0.0                # rotations as `ultrasound::probe` defines them
//! pitch_deg = 0.0
//! yaw_deg = 0.0
//! reference_mm = [x, y, z]      # default: the middle of the relaxed surfaces' bounding box
//! [analysis]
//! min_r_squared = 0.75          # aponeurosis regression accepted above this (§4.3.5)
//! fallback = "nearest_muscle"   # or "most_superficial": the rule below it
//! column_width_mm = 2.0         # the fallback's columns
//! min_fraction_in_fov = 0.75    # "present" (§4.4.3)
//! max_length_3d_mm = 75.0       # the filters of §4.3.6, on the relaxed state
//! max_pennation_3d_deg = 90.0
//! surface_sample_mm = 1.0       # STL faces sampled this far apart
//! contracted_lines = "reuse_relaxed"   # or "refit" (§5.3.4)
//! ```
//!
//! **Aponeurosis surfaces.** A closed STL is an aponeurosis as a solid; the probe fits its line
//! through the side that faces the muscle, the faces whose outward normal lies within 60° of the
//! probe's depth direction (downwards for the superficial aponeurosis, upwards for the deep one),
//! sampled `surface_sample_mm` apart (each triangle cut into `n²` similar triangles,
//! `n = ⌈longest edge / spacing⌉`, sampled at their centroids; so the line does not depend on how
//! coarsely the STL was meshed, as `geometry::mg::sampling` argues). A CSV of `x,y,z` points is
//! the muscle interface itself, used as given.
//!
//! **3D pennation** of a tract (for the filters and the 3D rows), unless given per tract by
//! `--pennation` (`tract,relaxed_deg,contracted_deg`): definition iii of §4.3.4, the mean of the
//! angles between the tract's end tangents (`ultrasound::end_tangent`) and the aponeuroses at its
//! ends. Each end is paired with the surface nearer to it (the pairing with the smaller summed
//! distance); the surface's plane there is the least-squares plane through its samples within
//! [`PENNATION_RADIUS_MM`] of the end (its normal the covariance's least eigenvector). An end
//! with fewer than three samples around it, or collinear ones, has no angle; a tract with none
//! is given 90°, as the chapters do.

use crate::formats::{self, stl, Polyline};
use crate::geometry::mg::measure::signed_volume;
use crate::inputs::{in_range, positive, Check, Validate};
use crate::stats::Summary;
use crate::ultrasound::{
    angle_to_plane, end_tangent, image_placement, reference_point, AponeurosisOptions,
    ArchitectureTable, ContractedLines, FallbackRule, FascicleEnd, Filters, PairMeasurement,
    PairOptions, Pennation3d, Probe, StateGeometry, UltrasoundError,
};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::path::Path;

use super::{check_extent, OwnError, Units};

/// The radius around a tract's end whose surface samples make the aponeurosis plane (Handsfield
/// et al. 2017's 5 mm, as `tract::measure::CHORD_NORMAL_RADIUS_MM`).
pub const PENNATION_RADIUS_MM: f64 = crate::tract::measure::CHORD_NORMAL_RADIUS_MM;

/// The most surface samples one surface may have.
pub const MAX_SAMPLES: u64 = 20_000_000;

/// The most probe placements one file may ask for.
pub const MAX_PLACEMENTS: usize = 1000;

/// A face is on the muscle side when its outward normal is within 60° of the depth direction
/// towards the muscle.
const FACING_COS: f64 = 0.5;

/// `probe.toml` (see the module documentation).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeFile {
    pub probe: ProbeSettings,
    #[serde(default)]
    pub analysis: Analysis,
}

fn default_length() -> f64 {
    60.0
}
fn default_width() -> f64 {
    15.0
}
fn default_offsets() -> Vec<[f64; 2]> {
    vec![[0.0, 0.0]]
}

/// `[probe]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSettings {
    #[serde(default = "default_length")]
    pub length_mm: f64,
    #[serde(default = "default_width")]
    pub width_mm: f64,
    #[serde(default = "default_offsets")]
    pub offsets_mm: Vec<[f64; 2]>,
    #[serde(default)]
    pub roll_deg: f64,
    #[serde(default)]
    pub pitch_deg: f64,
    #[serde(default)]
    pub yaw_deg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_mm: Option<[f64; 3]>,
}

impl ProbeSettings {
    /// The probe at each offset.
    pub fn probes(&self) -> Vec<Probe> {
        self.offsets_mm
            .iter()
            .map(|&offset_mm| Probe {
                length_mm: self.length_mm,
                width_mm: self.width_mm,
                offset_mm,
                roll_deg: self.roll_deg,
                pitch_deg: self.pitch_deg,
                yaw_deg: self.yaw_deg,
            })
            .collect()
    }
}

/// The aponeurosis lines of the contracted image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinesKey {
    #[default]
    ReuseRelaxed,
    Refit,
}

/// The aponeurosis fallback rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackKey {
    #[default]
    NearestMuscle,
    MostSuperficial,
}

/// `[analysis]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Analysis {
    pub min_r_squared: f64,
    pub fallback: FallbackKey,
    pub column_width_mm: f64,
    pub min_fraction_in_fov: f64,
    pub max_length_3d_mm: f64,
    pub max_pennation_3d_deg: f64,
    pub surface_sample_mm: f64,
    pub contracted_lines: LinesKey,
}

impl Default for Analysis {
    fn default() -> Self {
        let f = Filters::default();
        let a = AponeurosisOptions::default();
        Analysis {
            min_r_squared: a.min_r_squared,
            fallback: FallbackKey::NearestMuscle,
            column_width_mm: a.column_width_mm,
            min_fraction_in_fov: f.min_fraction_in_fov,
            max_length_3d_mm: f.max_length_3d_mm,
            max_pennation_3d_deg: f.max_pennation_3d_rad.to_degrees(),
            surface_sample_mm: 1.0,
            contracted_lines: LinesKey::ReuseRelaxed,
        }
    }
}

impl Analysis {
    pub fn filters(&self) -> Filters {
        Filters {
            max_length_3d_mm: self.max_length_3d_mm,
            max_pennation_3d_rad: self.max_pennation_3d_deg.to_radians(),
            min_fraction_in_fov: self.min_fraction_in_fov,
        }
    }

    pub fn pair_options(&self) -> PairOptions {
        PairOptions {
            aponeurosis: AponeurosisOptions {
                min_r_squared: self.min_r_squared,
                fallback: match self.fallback {
                    FallbackKey::NearestMuscle => FallbackRule::NearestMuscle,
                    FallbackKey::MostSuperficial => FallbackRule::MostSuperficial,
                },
                column_width_mm: self.column_width_mm,
            },
            contracted_lines: match self.contracted_lines {
                LinesKey::ReuseRelaxed => ContractedLines::ReuseRelaxed,
                LinesKey::Refit => ContractedLines::Refit,
            },
            ..PairOptions::default()
        }
    }
}

impl Validate for ProbeFile {
    fn validate(&self, _: &str) -> Result<(), Check> {
        let p = &self.probe;
        positive("probe", "length_mm", p.length_mm)?;
        positive("probe", "width_mm", p.width_mm)?;
        if p.offsets_mm.is_empty() || p.offsets_mm.len() > MAX_PLACEMENTS {
            return Err(Check::fail(
                "probe",
                "offsets_mm",
                format!(
                    "1 to {MAX_PLACEMENTS} offsets [x, z] in mm, got {}",
                    p.offsets_mm.len()
                ),
            ));
        }
        for (i, o) in p.offsets_mm.iter().enumerate() {
            if !o.iter().all(|v| v.is_finite() && v.abs() <= 1e4) {
                return Err(Check::fail(
                    "probe",
                    &format!("offsets_mm[{i}]"),
                    format!("finite offsets within ±1e4 mm, got {o:?}"),
                ));
            }
        }
        in_range("probe", "roll_deg", p.roll_deg, -180.0, 180.0)?;
        in_range("probe", "pitch_deg", p.pitch_deg, -180.0, 180.0)?;
        in_range("probe", "yaw_deg", p.yaw_deg, -180.0, 180.0)?;
        if let Some(r) = p.reference_mm {
            if !r.iter().all(|v| v.is_finite()) {
                return Err(Check::fail(
                    "probe",
                    "reference_mm",
                    format!("a finite point [x, y, z] in mm, got {r:?}"),
                ));
            }
        }
        let a = &self.analysis;
        in_range("analysis", "min_r_squared", a.min_r_squared, 0.0, 1.0)?;
        in_range(
            "analysis",
            "column_width_mm",
            a.column_width_mm,
            1e-3,
            p.length_mm,
        )?;
        in_range(
            "analysis",
            "min_fraction_in_fov",
            a.min_fraction_in_fov,
            0.0,
            1.0,
        )?;
        positive("analysis", "max_length_3d_mm", a.max_length_3d_mm)?;
        in_range(
            "analysis",
            "max_pennation_3d_deg",
            a.max_pennation_3d_deg,
            0.0,
            180.0,
        )?;
        in_range(
            "analysis",
            "surface_sample_mm",
            a.surface_sample_mm,
            0.01,
            100.0,
        )
    }
}

/// Which aponeurosis a surface is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aponeurosis {
    Superficial,
    Deep,
}

/// The centroids of the `n²` similar sub-triangles of each triangle, `n = ⌈longest edge /
/// spacing⌉` (see the module documentation).
pub fn sample_triangles(triangles: &[stl::Triangle], spacing_mm: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for [a, b, c] in triangles {
        let n = divisions(&[*a, *b, *c], spacing_mm);
        let (u, v) = (b - a, c - a);
        let nf = n as f64;
        for i in 0..n {
            for j in 0..n - i {
                let (i, j) = (i as f64, j as f64);
                out.push(a + u * ((i + 1.0 / 3.0) / nf) + v * ((j + 1.0 / 3.0) / nf));
                if i + j + 1.0 < nf {
                    out.push(a + u * ((i + 2.0 / 3.0) / nf) + v * ((j + 2.0 / 3.0) / nf));
                }
            }
        }
    }
    out
}

fn divisions(t: &[Vector3<f64>; 3], spacing_mm: f64) -> usize {
    let longest = (t[1] - t[0])
        .norm()
        .max((t[2] - t[1]).norm())
        .max((t[0] - t[2]).norm());
    ((longest / spacing_mm).ceil() as usize).max(1)
}

/// The faces of a closed surface on the muscle side of `side` for a probe whose depth direction
/// (into the muscle) is `depth` (see the module documentation); the winding is made outward
/// first (a negative enclosed volume flips it).
pub fn muscle_side(
    triangles: &[stl::Triangle],
    side: Aponeurosis,
    depth: &Vector3<f64>,
) -> Vec<stl::Triangle> {
    let outward = if signed_volume(triangles) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let towards_muscle = match side {
        Aponeurosis::Superficial => *depth,
        Aponeurosis::Deep => -depth,
    };
    triangles
        .iter()
        .filter(|[a, b, c]| {
            (b - a)
                .cross(&(c - a))
                .try_normalize(0.0)
                .is_some_and(|n| outward * n.dot(&towards_muscle) > FACING_COS)
        })
        .copied()
        .collect()
}

/// The points the probe fits one aponeurosis line through, read from `path` (`.stl`: a closed
/// surface, its muscle side sampled; `.csv`: `x,y,z` points as given), scaled to mm.
pub fn read_surface(
    path: &Path,
    side: Aponeurosis,
    depth: &Vector3<f64>,
    spacing_mm: f64,
    units: Units,
) -> Result<Vec<Vector3<f64>>, OwnError> {
    let shown = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let scale = units.to_mm();
    let points = match ext.as_str() {
        "stl" => {
            let mut triangles = stl::parse_closed(&formats::read_bytes(path)?, &shown)?;
            for t in &mut triangles {
                t.iter_mut().for_each(|p| *p *= scale);
            }
            let facing = muscle_side(&triangles, side, depth);
            if facing.is_empty() {
                return Err(OwnError::input(
                    path,
                    format!(
                        "no face of this closed surface faces the muscle (outward normal within 60° of the {} direction): is it the {} aponeurosis?",
                        if side == Aponeurosis::Superficial { "depth" } else { "skin" },
                        if side == Aponeurosis::Superficial { "superficial" } else { "deep" }
                    ),
                ));
            }
            let count: u64 = facing
                .iter()
                .map(|t| (divisions(t, spacing_mm) as u64).pow(2))
                .sum();
            if count > MAX_SAMPLES {
                return Err(OwnError::input(
                    path,
                    format!("analysis.surface_sample_mm = {spacing_mm} asks for {count} samples of this surface; the limit is {MAX_SAMPLES:.0e}: use a larger spacing"),
                ));
            }
            sample_triangles(&facing, spacing_mm)
        }
        "csv" => {
            let mut p = formats::read_points(path)?;
            p.iter_mut().for_each(|q| *q *= scale);
            p
        }
        _ => {
            return Err(OwnError::input(
                path,
                "unknown surface format: expected .stl (a closed aponeurosis) or .csv (x,y,z points of the muscle interface)",
            ))
        }
    };
    check_extent(path, &points, units, "surface")?;
    Ok(points)
}

/// Reads tracts (`formats::read_tracts`) scaled to mm; a tract of fewer than two points, or of
/// zero length, is refused with its index.
pub fn read_tracts(path: &Path, units: Units) -> Result<Vec<Polyline>, OwnError> {
    let mut tracts = formats::read_tracts(path)?;
    if tracts.is_empty() {
        return Err(OwnError::input(path, "no tracts in the file"));
    }
    let scale = units.to_mm();
    for (i, t) in tracts.iter_mut().enumerate() {
        t.iter_mut().for_each(|p| *p *= scale);
        if t.len() < 2 || crate::tract::arch::polyline_length(t) <= 0.0 {
            return Err(OwnError::input(
                path,
                format!("tract {i} has {} points and no length: expected a polyline of at least two distinct points", t.len()),
            ));
        }
    }
    let all: Vec<Vector3<f64>> = tracts.iter().flatten().copied().collect();
    check_extent(path, &all, units, "tract set")?;
    Ok(tracts)
}

/// The per-tract 3D pennation of `--pennation` (rows `tract,relaxed_deg,contracted_deg`, the tract
/// numbered in file order), in degrees.
pub fn read_pennation(path: &Path, tracts: usize) -> Result<(Vec<f64>, Vec<f64>), OwnError> {
    let shown = path.display().to_string();
    let rows = formats::csv_points::numeric_rows(
        &formats::read_text(path)?,
        &shown,
        3,
        "three finite numbers tract,relaxed_deg,contracted_deg",
    )?;
    if rows.len() != tracts {
        return Err(OwnError::input(
            path,
            format!("{} rows: expected one per tract ({tracts})", rows.len()),
        ));
    }
    let mut relaxed = Vec::with_capacity(tracts);
    let mut contracted = Vec::with_capacity(tracts);
    for (k, (line, v)) in rows.iter().enumerate() {
        if v[0] != k as f64 || !(0.0..=180.0).contains(&v[1]) || !(0.0..=180.0).contains(&v[2]) {
            return Err(OwnError::input(
                path,
                format!(
                    "line {line}: expected tract {k} with angles in [0, 180] degrees, got {v:?}"
                ),
            ));
        }
        relaxed.push(v[1]);
        contracted.push(v[2]);
    }
    Ok((relaxed, contracted))
}

/// The normal of the least-squares plane through the `points` within `radius` of `at`; `None`
/// for fewer than three or collinear points.
fn local_plane_normal(points: &[Vector3<f64>], at: &Vector3<f64>) -> Option<Vector3<f64>> {
    let r2 = PENNATION_RADIUS_MM * PENNATION_RADIUS_MM;
    let near: Vec<&Vector3<f64>> = points
        .iter()
        .filter(|p| (*p - at).norm_squared() <= r2)
        .collect();
    if near.len() < 3 {
        return None;
    }
    let centre = near.iter().fold(Vector3::zeros(), |s, p| s + *p) / near.len() as f64;
    let covariance = near.iter().fold(Matrix3::zeros(), |s, p| {
        let d = *p - centre;
        s + d * d.transpose()
    });
    let eigen = SymmetricEigen::new(covariance);
    let mut order = [0, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
    let (least, middle) = (eigen.eigenvalues[order[0]], eigen.eigenvalues[order[1]]);
    // Collinear samples span no plane.
    (middle > 1e-9 * eigen.eigenvalues[order[2]].max(f64::MIN_POSITIVE) && least <= middle)
        .then(|| eigen.eigenvectors.column(order[0]).into_owned())
}

fn nearest(points: &[Vector3<f64>], at: &Vector3<f64>) -> f64 {
    points
        .iter()
        .map(|p| (p - at).norm_squared())
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// Definition iii of a tract against the two surfaces (see the module documentation), degrees;
/// `None` when neither end forms an angle.
pub fn pennation_3d_deg(
    tract: &[Vector3<f64>],
    superficial: &[Vector3<f64>],
    deep: &[Vector3<f64>],
) -> Option<f64> {
    let (first, last) = (tract.first()?, tract.last()?);
    let straight = nearest(superficial, first) + nearest(deep, last);
    let crossed = nearest(deep, first) + nearest(superficial, last);
    let (first_surface, last_surface) = if straight <= crossed {
        (superficial, deep)
    } else {
        (deep, superficial)
    };
    let angle = |end: FascicleEnd, at: &Vector3<f64>, surface: &[Vector3<f64>]| {
        let normal = local_plane_normal(surface, at)?;
        let t = end_tangent(tract, end).ok()?;
        angle_to_plane(&t, &normal).ok().map(f64::to_degrees)
    };
    crate::ultrasound::pennation3d::mean_of_ends(
        angle(FascicleEnd::First, first, first_surface),
        angle(FascicleEnd::Last, last, last_surface),
    )
}

/// The model the probe sees: tracts and aponeurosis samples in each state, the 3D pennation of
/// every tract (degrees), and the reference point of the offsets.
#[derive(Debug, Clone)]
pub struct ProbedModel {
    pub relaxed: Vec<Polyline>,
    /// `None`: no contracted state was given (only the relaxed rows are meaningful).
    pub contracted: Option<Vec<Polyline>>,
    pub superficial: Vec<Vector3<f64>>,
    pub deep: Vec<Vector3<f64>>,
    pub superficial_contracted: Vec<Vector3<f64>>,
    pub deep_contracted: Vec<Vector3<f64>>,
    pub relaxed_pa_deg: Vec<f64>,
    pub contracted_pa_deg: Vec<f64>,
    pub reference: Vector3<f64>,
    /// With a displacement: the tract points and surface samples outside its mesh (carried with
    /// a located neighbour).
    pub unlocated: Option<[usize; 2]>,
    /// With an FEBio logfile as the displacement: the step and time read (its last).
    pub logged_step: Option<(usize, f64)>,
}

/// One probe placement's images and rows.
#[derive(Debug, Clone)]
pub struct ProbeImage {
    pub probe: Probe,
    pub pair: PairMeasurement,
    pub table: ArchitectureTable,
    /// The curved 2D length (§4.3.5 step 2) of the present fascicles, relaxed and contracted.
    pub curved_length_mm: [Option<Summary>; 2],
}

/// The reference point when the file gives none: the middle of the relaxed surfaces' box.
pub fn default_reference(superficial: &[Vector3<f64>], deep: &[Vector3<f64>]) -> Vector3<f64> {
    let all: Vec<Vector3<f64>> = superficial.iter().chain(deep).copied().collect();
    reference_point(&all).expect("checked, finite surfaces")
}

/// Images `model` with every probe of `file`.
pub fn image(model: &ProbedModel, file: &ProbeFile) -> Result<Vec<ProbeImage>, UltrasoundError> {
    let relaxed = StateGeometry {
        fascicles: &model.relaxed,
        superficial_vertices: &model.superficial,
        deep_vertices: &model.deep,
    };
    let contracted = StateGeometry {
        fascicles: model.contracted.as_deref().unwrap_or(&model.relaxed),
        superficial_vertices: &model.superficial_contracted,
        deep_vertices: &model.deep_contracted,
    };
    let options = file.analysis.pair_options();
    let filters = file.analysis.filters();
    let rad = |v: &[f64]| v.iter().map(|a| a.to_radians()).collect::<Vec<f64>>();
    let (relaxed_pa, contracted_pa) = (rad(&model.relaxed_pa_deg), rad(&model.contracted_pa_deg));
    file.probe
        .probes()
        .into_iter()
        .map(|probe| {
            let (pair, table) = image_placement(
                &probe,
                model.reference,
                &relaxed,
                &contracted,
                &options,
                Pennation3d {
                    relaxed: &relaxed_pa,
                    contracted: &contracted_pa,
                },
                &filters,
            )?;
            let curved = |records: &[crate::ultrasound::FascicleRecord]| {
                let v: Vec<f64> = records
                    .iter()
                    .filter(|r| r.present)
                    .map(|r| r.curved_length_2d_mm)
                    .collect();
                crate::stats::summary(&v).ok()
            };
            let curved_length_mm = [
                curved(&table.relaxed_records),
                curved(&table.contracted_records),
            ];
            Ok(ProbeImage {
                probe,
                pair,
                table,
                curved_length_mm,
            })
        })
        .collect()
}
