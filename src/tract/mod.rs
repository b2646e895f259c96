//! Tractography: streamlines of the fibre field (§3.3.3: tracts seeded on the mid-frontal plane of
//! the ex vivo model; §4.3.2: fascicle tracts of the MG model, after Bolsterlee et al. 2017),
//! integrated with an adaptive Runge-Kutta scheme until they meet a labelled surface.
//!
//! A tract is the curve `x(s)`, parametrised by arc length `s`, with `dx/ds = ±d(x)`, `d` the unit
//! fibre field −∇φ/|∇φ| of [`crate::flow::FibreField`]. From a seed it is followed down the
//! potential (`+d`, towards the insertion, φ = 0) and up it (`−d`, towards the origin, φ = 1) by
//! [`integrate`] until it leaves the mesh; the two halves are joined so that the points run from
//! the origin end to the insertion end. [`resample`] spaces a polyline evenly in arc length;
//! [`arch`] holds the architecture formulas (volume, PCSA, lengths, angles, the length mode).

pub mod arch;
pub mod curvature;
pub mod inputs;
pub mod integrate;
pub mod measure;
pub mod resample;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::flow::FibreField;

pub use inputs::TractInputs;
pub use integrate::trace_half;
pub use resample::resample;

/// Step control and stopping rules of a trace (lengths in mm). Non-finite or non-positive values
/// are replaced by safe ones (see [`TractSettings::sanitised`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractSettings {
    pub initial_step_mm: f64,
    pub min_step_mm: f64,
    pub max_step_mm: f64,
    /// Largest accepted local error estimate of one step.
    pub tolerance_mm: f64,
    /// Longest length followed from the seed in each direction.
    pub max_length_mm: f64,
}

impl Default for TractSettings {
    fn default() -> Self {
        TractSettings {
            initial_step_mm: 0.5,
            min_step_mm: 1e-3,
            max_step_mm: 2.0,
            tolerance_mm: 1e-5,
            max_length_mm: 1000.0,
        }
    }
}

impl TractSettings {
    /// Settings with every value usable: `0 < min ≤ initial ≤ max`, `tolerance > 0`,
    /// `max_length > 0`; an unusable value is replaced by the default's.
    pub fn sanitised(&self) -> TractSettings {
        let d = TractSettings::default();
        let pick = |v: f64, fallback: f64| {
            if v.is_finite() && v > 0.0 {
                v
            } else {
                fallback
            }
        };
        let min_step_mm = pick(self.min_step_mm, d.min_step_mm);
        let max_step_mm = pick(self.max_step_mm, d.max_step_mm).max(min_step_mm);
        TractSettings {
            initial_step_mm: pick(self.initial_step_mm, d.initial_step_mm)
                .clamp(min_step_mm, max_step_mm),
            min_step_mm,
            max_step_mm,
            tolerance_mm: pick(self.tolerance_mm, d.tolerance_mm),
            max_length_mm: pick(self.max_length_mm, d.max_length_mm),
        }
    }
}

/// How one end of a tract ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TractEnd {
    /// Left the mesh through a boundary face with this label (0 = unlabelled) at this point.
    Surface { label: u32, point: Vector3<f64> },
    /// Left the mesh where no boundary face could be found (for example a seed outside the mesh).
    LeftDomain,
    /// Reached the maximum length.
    MaxLength,
    /// The field vanished, or the step budget ran out.
    Stalled,
}

/// A traced fascicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Tract {
    /// Ordered from the φ = 1 end (origin) to the φ = 0 end (insertion).
    pub points: Vec<Vector3<f64>>,
    pub origin_end: TractEnd,
    pub insertion_end: TractEnd,
}

impl Tract {
    /// Arc length of the polyline. Points are the accepted steps, so on a curve of radius `R` a
    /// step `h` loses `h³/(24 R²)` to its chord: bound `max_step_mm` where that matters (2 mm
    /// steps on a fascicle curved to a 50 mm radius lose 1.3·10⁻⁴ mm each).
    pub fn length(&self) -> f64 {
        polyline_length(&self.points)
    }

    /// Whether the tract runs from a face labelled `origin_label` to one labelled
    /// `insertion_label`.
    pub fn is_complete(&self, origin_label: u32, insertion_label: u32) -> bool {
        matches!(self.origin_end, TractEnd::Surface { label, .. } if label == origin_label)
            && matches!(self.insertion_end, TractEnd::Surface { label, .. } if label == insertion_label)
    }
}

/// Arc length of a polyline (the one definition, `arch`).
pub use arch::polyline_length;

/// Trace from `seed` both ways: up the potential (along +∇φ, to the origin surface) and down it
/// (along −∇φ), with the adaptive Dormand-Prince RK5(4) scheme (error per step ≤ tolerance_mm),
/// until the path leaves the mesh; the exit point and the label of the boundary face it crosses are
/// found exactly (ray/face intersection walked through the last tetrahedra). Points are kept at
/// each accepted step.
pub fn trace(field: &FibreField, seed: Vector3<f64>, settings: &TractSettings) -> Tract {
    let settings = settings.sanitised();
    let Some(location) = field.locate(seed) else {
        return Tract {
            points: vec![seed],
            origin_end: TractEnd::LeftDomain,
            insertion_end: TractEnd::LeftDomain,
        };
    };
    let (up, origin_end) = trace_half(field, seed, location, -1.0, &settings);
    let (down, insertion_end) = trace_half(field, seed, location, 1.0, &settings);
    let mut points = Vec::with_capacity(up.len() + down.len() + 1);
    points.extend(up.iter().rev());
    points.push(seed);
    points.extend(down);
    Tract {
        points,
        origin_end,
        insertion_end,
    }
}

/// [`trace`] for every seed, in parallel; the output is in seed order and identical for any
/// number of threads (each tract is traced sequentially and independently).
pub fn trace_all(
    field: &FibreField,
    seeds: &[Vector3<f64>],
    settings: &TractSettings,
) -> Vec<Tract> {
    seeds
        .par_iter()
        .map(|&s| trace(field, s, settings))
        .collect()
}
