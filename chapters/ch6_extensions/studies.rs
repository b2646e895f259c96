//! The five studies of §6.2 on the shared MG model, each a function over the core's simulated
//! ultrasound (`crate::mg_model::imaging`, `crate::ultrasound`) and curvature
//! (`crate::tract::curvature`):
//!
//! - **errors of one image** ([`metrics`]): over the compared fascicles `C` of a state (≥ 75 % in
//!   the FOV, passing the 3D filters, linearizable, finite 3D pennation), the mean signed and
//!   absolute errors of the linearized measurement against the 3D truth,
//!   `e_FL = mean_C (FL_lin − FL_3D)`, `|e|_FL = mean_C |FL_lin − FL_3D|`, likewise for PA
//!   (deep linearized angle against 3D pennation iii), and `|e|_FL% = mean_C |FL_lin − FL_3D| /
//!   FL_3D · 100` (Equation 7);
//! - **corrective alignment** ([`alignment`], §4.5, §6.2.2): the signed inclination of each
//!   aponeurosis under the footprint, `θ = atan m` with `m` the least-squares slope of `y` on `z`
//!   of its interface vertices; a pitch `−θ` turns the probe's long axis `e_a = R_x(pitch) ẑ =
//!   (0, −sin pitch, cos pitch)` onto the direction `(0, m, 1)` of that surface;
//! - **rotation and tilt** ([`sweep`], §6.2.2): yaw (rotation about the probe normal) or roll
//!   (tilt about the probe's long axis) over a range of angles at a grid of sites; the error
//!   slope is the least-squares slope of the per-image `|e|_FL` against `|angle|`, pooled over
//!   sites and angles (`crate::stats::ols`);
//! - **probe size** ([`size`], §6.2.2): the 60 mm probe against two coupled arrays
//!   (`crate::ultrasound::composite`);
//! - **curvature** ([`curvatures`], §6.2.1, Equation 8): the mean Frenet-Serret curvature of each
//!   fascicle's polynomial fit, its regional means (thirds of the fascicle midpoints' proximodistal
//!   range; medial and lateral of the reference point) and its relation to the per-fascicle
//!   linearization errors at the unrotated sites.

use super::inputs::Inputs;
use crate::chapter::ChapterError;
use crate::mg_model::imaging::Placement;
use crate::mg_model::MgModel;
use crate::stats::{least_squares_line, ols, Ols};
use crate::tract::curvature::mean_curvature_per_m;
use crate::ultrasound::composite::{measure_pair_composite, CoupledProbe};
use crate::ultrasound::{
    summarize, AponeurosisOptions, ArchitectureTable, FascicleRecord, PairMeasurement, PairOptions,
    Pennation3d, Probe, StateGeometry, UltrasoundError,
};
use nalgebra::Vector3;

/// Errors of one image against the 3D truth (see the module text); `None` where `C` is empty.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Metrics {
    pub n_present: usize,
    pub n_in_fov: usize,
    pub n_compared: usize,
    /// Mean fraction in the FOV of the filtered fascicles in the FOV (fraction > 0).
    pub mean_fraction_in_fov: Option<f64>,
    pub fl3d_mean_mm: Option<f64>,
    pub fllin_mean_mm: Option<f64>,
    pub pa3d_mean_deg: Option<f64>,
    pub palin_mean_deg: Option<f64>,
    pub fl_error_mm: Option<f64>,
    pub fl_abs_error_mm: Option<f64>,
    pub fl_abs_error_pct: Option<f64>,
    pub pa_error_deg: Option<f64>,
    pub pa_abs_error_deg: Option<f64>,
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// A compared fascicle: `(FL_3D, FL_lin, PA_3D°, PA_lin°)`.
pub fn compared(r: &FascicleRecord) -> Option<(f64, f64, f64, f64)> {
    let (l, a) = r.linearized_length_mm.zip(r.linearized_pennation_rad)?;
    (r.present && r.pennation_3d_rad.is_finite()).then(|| {
        (
            r.length_3d_mm,
            l,
            r.pennation_3d_rad.to_degrees(),
            a.to_degrees(),
        )
    })
}

/// The errors of one state's records.
pub fn metrics(records: &[FascicleRecord]) -> Metrics {
    let c: Vec<(f64, f64, f64, f64)> = records.iter().filter_map(compared).collect();
    let in_fov: Vec<&FascicleRecord> = records
        .iter()
        .filter(|r| r.passes_filters && r.fraction_in_fov > 0.0)
        .collect();
    Metrics {
        n_present: records.iter().filter(|r| r.present).count(),
        n_in_fov: in_fov.len(),
        n_compared: c.len(),
        mean_fraction_in_fov: mean(in_fov.iter().map(|r| r.fraction_in_fov)),
        fl3d_mean_mm: mean(c.iter().map(|x| x.0)),
        fllin_mean_mm: mean(c.iter().map(|x| x.1)),
        pa3d_mean_deg: mean(c.iter().map(|x| x.2)),
        palin_mean_deg: mean(c.iter().map(|x| x.3)),
        fl_error_mm: mean(c.iter().map(|x| x.1 - x.0)),
        fl_abs_error_mm: mean(c.iter().map(|x| (x.1 - x.0).abs())),
        fl_abs_error_pct: mean(c.iter().map(|x| 100.0 * (x.1 - x.0).abs() / x.0)),
        pa_error_deg: mean(c.iter().map(|x| x.3 - x.2)),
        pa_abs_error_deg: mean(c.iter().map(|x| (x.3 - x.2).abs())),
    }
}

/// One image of the model: its placement and the errors of each state (`contracted` only where
/// the FE reached the evaluation state).
#[derive(Debug, Clone)]
pub struct Image {
    pub placement: Placement,
    pub relaxed: Metrics,
    pub contracted: Option<Metrics>,
}

impl Image {
    fn of(placement: Placement) -> Image {
        let relaxed = metrics(&placement.table.relaxed_records);
        let contracted = placement
            .contracted
            .then(|| metrics(&placement.table.contracted_records));
        Image {
            placement,
            relaxed,
            contracted,
        }
    }
}

fn ultrasound_error(step: &str, e: UltrasoundError) -> ChapterError {
    ChapterError::compute(step, e)
}

/// Images the model with one probe; `None` when the image has no aponeurosis to fit (a probe
/// turned off the muscle), which is a measurement outcome, not an error.
pub fn image_one(model: &MgModel, probe: Probe, step: &str) -> Result<Option<Image>, ChapterError> {
    match model.image(&[probe], &model.imaging_options()) {
        Ok(mut p) => Ok(p.pop().map(Image::of)),
        Err(UltrasoundError::TooFewAponeurosisVertices { .. }) => Ok(None),
        Err(e) => Err(ultrasound_error(step, e)),
    }
}

/// The probe of the model at `offset` with the given angles.
pub fn probe(model: &MgModel, offset: [f64; 2], roll: f64, pitch: f64, yaw: f64) -> Probe {
    Probe {
        roll_deg: roll,
        pitch_deg: pitch,
        yaw_deg: yaw,
        ..model.probe_at(offset)
    }
}

// ---------------------------------------------------------------- alignment (§4.5, §6.2.2)

/// The signed inclination `atan m` (degrees) of the vertices under a `length × width` footprint
/// centred at world `(x, z)`: `m` is the least-squares slope of `y` on `z`.
pub fn inclination_deg(
    vertices: &[Vector3<f64>],
    centre_xz: [f64; 2],
    length_mm: f64,
    width_mm: f64,
) -> Option<f64> {
    let (z, y): (Vec<f64>, Vec<f64>) = vertices
        .iter()
        .filter(|v| {
            (v.x - centre_xz[0]).abs() <= 0.5 * width_mm
                && (v.z - centre_xz[1]).abs() <= 0.5 * length_mm
        })
        .map(|v| (v.z, v.y))
        .unzip();
    least_squares_line(&z, &y)
        .ok()
        .map(|f| f.slope.atan().to_degrees())
}

/// The pitch that lays the probe's long axis on a surface of inclination `inclination_deg`.
pub fn aligning_pitch_deg(inclination_deg: f64) -> f64 {
    -inclination_deg
}

/// The probe variants of the alignment study.
pub const ALIGNMENTS: [(&str, &str); 3] = [
    ("unaligned", "unaligned (pitch 0°, §4.3.5)"),
    ("superficial", "pitched onto the superficial aponeurosis"),
    ("bisector", "pitched onto the mean of both aponeuroses"),
];

/// One site of the alignment study.
#[derive(Debug, Clone)]
pub struct AlignmentSite {
    pub name: String,
    pub offset_mm: [f64; 2],
    pub superficial_inclination_deg: f64,
    pub deep_inclination_deg: f64,
    /// One image per entry of [`ALIGNMENTS`], with its pitch (`None`: no image).
    pub images: Vec<(f64, Option<Image>)>,
}

/// The alignment study at the sites of `[alignment]`.
pub fn alignment(model: &MgModel, inputs: &Inputs) -> Result<Vec<AlignmentSite>, ChapterError> {
    let (l, w) = (model.inputs.probe.length_mm, model.inputs.probe.width_mm);
    let a = &inputs.alignment;
    a.sites
        .iter()
        .zip(&a.site_names)
        .map(|(offset, name)| {
            let centre = [model.reference.x + offset[0], model.reference.z + offset[1]];
            let incl = |v: &[Vector3<f64>], side: &str| {
                inclination_deg(v, centre, l, w).ok_or_else(|| {
                    ChapterError::compute(
                        "ch6/alignment",
                        format!("no {side} aponeurosis vertices under the probe at {name}"),
                    )
                })
            };
            let sup = incl(&model.superficial, "superficial")?;
            let deep = incl(&model.deep, "deep")?;
            let pitches = [
                0.0,
                aligning_pitch_deg(sup),
                aligning_pitch_deg(0.5 * (sup + deep)),
            ];
            let images = pitches
                .iter()
                .map(|&pitch| {
                    Ok((
                        pitch,
                        image_one(
                            model,
                            probe(model, *offset, 0.0, pitch, 0.0),
                            "ch6/alignment",
                        )?,
                    ))
                })
                .collect::<Result<Vec<_>, ChapterError>>()?;
            Ok(AlignmentSite {
                name: name.clone(),
                offset_mm: *offset,
                superficial_inclination_deg: sup,
                deep_inclination_deg: deep,
                images,
            })
        })
        .collect()
}

// ---------------------------------------------------------------- rotation and tilt (§6.2.2)

/// Which probe angle a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Rotation about the probe normal (yaw).
    Rotation,
    /// Tilt about the probe's long axis (roll).
    Tilt,
}

/// A sweep of one angle at a grid of sites: `cells[site][angle]` (`None`: no image there).
#[derive(Debug, Clone)]
pub struct Sweep {
    pub key: &'static str,
    pub axis: Axis,
    /// A fixed roll under the whole sweep (the tilted rotation sweep), degrees.
    pub base_roll_deg: f64,
    pub angles_deg: Vec<f64>,
    pub sites: Vec<[f64; 2]>,
    pub cells: Vec<Vec<Option<Metrics>>>,
}

/// Runs a sweep (relaxed state: the probe studies of §6.2.2 are of the resting image).
pub fn sweep(
    model: &MgModel,
    key: &'static str,
    axis: Axis,
    base_roll_deg: f64,
    angles_deg: &[f64],
    sites: &[[f64; 2]],
) -> Result<Sweep, ChapterError> {
    let step = format!("ch6/{key}");
    let cells = sites
        .iter()
        .map(|site| {
            angles_deg
                .iter()
                .map(|&angle| {
                    let (roll, yaw) = match axis {
                        Axis::Rotation => (base_roll_deg, angle),
                        Axis::Tilt => (base_roll_deg + angle, 0.0),
                    };
                    Ok(
                        image_one(model, probe(model, *site, roll, 0.0, yaw), &step)?
                            .map(|i| i.relaxed),
                    )
                })
                .collect::<Result<Vec<_>, ChapterError>>()
        })
        .collect::<Result<Vec<_>, ChapterError>>()?;
    Ok(Sweep {
        key,
        axis,
        base_roll_deg,
        angles_deg: angles_deg.to_vec(),
        sites: sites.to_vec(),
        cells,
    })
}

impl Sweep {
    /// `(|angle|, value)` of every image with a value, sites in order.
    fn points(&self, sites: &[usize], f: fn(&Metrics) -> Option<f64>) -> (Vec<f64>, Vec<f64>) {
        sites
            .iter()
            .flat_map(|&s| {
                self.angles_deg
                    .iter()
                    .zip(&self.cells[s])
                    .filter_map(|(a, m)| Some((a.abs(), f(m.as_ref()?)?)))
            })
            .unzip()
    }

    /// Least-squares slope of `f` against `|angle|`, pooled over all sites.
    pub fn slope(&self, f: fn(&Metrics) -> Option<f64>) -> Option<Ols> {
        let all: Vec<usize> = (0..self.sites.len()).collect();
        let (x, y) = self.points(&all, f);
        ols(&x, &y).ok()
    }

    /// The same slope at one site.
    pub fn site_slope(&self, site: usize, f: fn(&Metrics) -> Option<f64>) -> Option<Ols> {
        let (x, y) = self.points(&[site], f);
        ols(&x, &y).ok()
    }

    /// Mean of `f` over the sites with a value at angle index `k`.
    pub fn angle_mean(&self, k: usize, f: fn(&Metrics) -> Option<f64>) -> Option<f64> {
        mean(
            self.cells
                .iter()
                .filter_map(|row| row[k].as_ref().and_then(f)),
        )
    }

    /// Number of sites × angles without an image.
    pub fn missing(&self) -> usize {
        self.cells.iter().flatten().filter(|c| c.is_none()).count()
    }
}

// ---------------------------------------------------------------- probe size (§6.2.2)

/// One probe of the size study at one site.
#[derive(Debug, Clone)]
pub struct SizeCase {
    pub site: String,
    pub offset_mm: [f64; 2],
    pub probe: &'static str,
    pub length_mm: f64,
    pub pair: PairMeasurement,
    pub table: ArchitectureTable,
    pub relaxed: Metrics,
    pub contracted: Option<Metrics>,
}

/// The coupled probe of `[coupled_probe]` at `offset`.
pub fn coupled_probe(inputs: &Inputs, offset: [f64; 2]) -> CoupledProbe {
    let c = &inputs.coupled_probe;
    CoupledProbe {
        element_length_mm: c.element_length_mm,
        gap_mm: c.gap_mm,
        width_mm: c.width_mm,
        depth_mm: c.depth_mm,
        face_above_superficial_mm: c.face_above_superficial_mm,
        offset_mm: offset,
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
    }
}

/// The single and the coupled probe at each site of `[alignment]`.
pub fn size(model: &MgModel, inputs: &Inputs) -> Result<Vec<SizeCase>, ChapterError> {
    let relaxed = StateGeometry {
        fascicles: &model.relaxed_fascicles,
        superficial_vertices: &model.superficial,
        deep_vertices: &model.deep,
    };
    let contracted = match &model.contracted {
        Some(c) => StateGeometry {
            fascicles: &c.fascicles,
            superficial_vertices: &c.superficial,
            deep_vertices: &c.deep,
        },
        None => relaxed,
    };
    let options = PairOptions {
        aponeurosis: AponeurosisOptions {
            min_r_squared: model.inputs.probe.min_r_squared,
            ..AponeurosisOptions::default()
        },
        ..PairOptions::default()
    };
    let relaxed_pa: Vec<f64> = model
        .relaxed_pa_deg
        .iter()
        .map(|a| a.to_radians())
        .collect();
    let contracted_pa: Vec<f64> = match &model.contracted {
        Some(c) => c.pa_deg.iter().map(|a| a.to_radians()).collect(),
        None => relaxed_pa.clone(),
    };
    let filters = model.inputs.ultrasound_filters();
    let step = |e| ultrasound_error("ch6/size", e);
    let mut out = Vec::new();
    for (offset, name) in inputs
        .alignment
        .sites
        .iter()
        .zip(&inputs.alignment.site_names)
    {
        let single = model
            .image(&[model.probe_at(*offset)], &model.imaging_options())
            .map_err(step)?
            .remove(0);
        let coupled = coupled_probe(inputs, *offset);
        let pair =
            measure_pair_composite(&coupled, model.reference, &relaxed, &contracted, &options)
                .map_err(step)?;
        let table = summarize(
            &pair,
            Pennation3d {
                relaxed: &relaxed_pa,
                contracted: &contracted_pa,
            },
            &filters,
        )
        .map_err(step)?;
        for (probe, length_mm, pair, table) in [
            ("single", single.probe.length_mm, single.pair, single.table),
            ("coupled", coupled.total_length_mm(), pair, table),
        ] {
            out.push(SizeCase {
                site: name.clone(),
                offset_mm: *offset,
                probe,
                length_mm,
                relaxed: metrics(&table.relaxed_records),
                contracted: model
                    .contracted
                    .is_some()
                    .then(|| metrics(&table.contracted_records)),
                pair,
                table,
            });
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------- curvature (§6.2.1)

/// The mean curvature (1/m) of each fascicle (`None` where the fit fails, e.g. too few points).
pub fn curvatures(
    fascicles: &[Vec<Vector3<f64>>],
    degree: usize,
    samples: usize,
) -> Vec<Option<f64>> {
    fascicles
        .iter()
        .map(|f| {
            mean_curvature_per_m(f, degree, samples)
                .ok()
                .map(|c| c.mean_per_m)
        })
        .collect()
}

/// The regions of the curvature study, in order.
pub const REGIONS: [&str; 5] = ["distal", "middle", "proximal", "medial", "lateral"];

/// Which regions (indices into [`REGIONS`]) each fascicle belongs to, by its midpoint (the
/// point at half its point count) in the relaxed state: one of the three proximodistal thirds,
/// and medial (`x < x_ref`) or lateral.
pub fn regions(fascicles: &[Vec<Vector3<f64>>], reference: Vector3<f64>) -> Vec<[usize; 2]> {
    let mid: Vec<Vector3<f64>> = fascicles
        .iter()
        .map(|f| f.get(f.len() / 2).copied().unwrap_or(reference))
        .collect();
    let (lo, hi) = mid
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.z), h.max(p.z))
        });
    mid.iter()
        .map(|p| {
            let u = if hi > lo { (p.z - lo) / (hi - lo) } else { 0.5 };
            let third = ((u * 3.0).floor() as usize).min(2);
            [third, if p.x < reference.x { 3 } else { 4 }]
        })
        .collect()
}

/// Mean curvature per region (`None` for an empty region).
pub fn regional_means(kappa: &[Option<f64>], regions: &[[usize; 2]]) -> Vec<Option<f64>> {
    (0..REGIONS.len())
        .map(|r| {
            mean(
                kappa
                    .iter()
                    .zip(regions)
                    .filter(|(_, g)| g.contains(&r))
                    .filter_map(|(k, _)| *k),
            )
        })
        .collect()
}

/// `(κ, |FL_lin − FL_3D|, |PA_lin − PA_3D|°)` of each compared fascicle of each record set.
pub fn curvature_error_points(
    kappa: &[Option<f64>],
    record_sets: &[&[FascicleRecord]],
) -> Vec<(f64, f64, f64)> {
    record_sets
        .iter()
        .flat_map(|records| {
            records.iter().filter_map(|r| {
                let (l3, ll, a3, al) = compared(r)?;
                let k = (*kappa.get(r.id)?)?;
                Some((k, (ll - l3).abs(), (al - a3).abs()))
            })
        })
        .collect()
}

/// The curvature study of one state.
#[derive(Debug, Clone)]
pub struct CurvatureState {
    pub kappa: Vec<Option<f64>>,
    pub regional: Vec<Option<f64>>,
    /// Curvature against the linearization errors at the unrotated sites of the sweep grid.
    pub points: Vec<(f64, f64, f64)>,
}

impl CurvatureState {
    pub fn values(&self) -> Vec<f64> {
        self.kappa.iter().flatten().copied().collect()
    }
}

/// The curvature of the relaxed and (when computed) the contracted fascicles.
pub fn curvature(
    model: &MgModel,
    inputs: &Inputs,
) -> Result<(CurvatureState, Option<CurvatureState>), ChapterError> {
    let c = &inputs.curvature;
    let regions = regions(&model.relaxed_fascicles, model.reference);
    let mut images = Vec::new();
    for site in inputs.sweep.sites() {
        if let Some(i) = image_one(model, model.probe_at(site), "ch6/curvature")? {
            images.push(i.placement);
        }
    }
    let state = |fascicles: &[Vec<Vector3<f64>>], contracted: bool| {
        let kappa = curvatures(fascicles, c.polynomial_degree, c.samples);
        let sets: Vec<&[FascicleRecord]> = images
            .iter()
            .map(|p| {
                if contracted {
                    p.table.contracted_records.as_slice()
                } else {
                    p.table.relaxed_records.as_slice()
                }
            })
            .collect();
        CurvatureState {
            regional: regional_means(&kappa, &regions),
            points: curvature_error_points(&kappa, &sets),
            kappa,
        }
    };
    let relaxed = state(&model.relaxed_fascicles, false);
    let contracted = model.contracted.as_ref().map(|s| state(&s.fascicles, true));
    Ok((relaxed, contracted))
}
