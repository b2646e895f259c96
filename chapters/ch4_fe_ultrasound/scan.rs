//! Beyond the text (§4.3.6, Table 4.1, Figure 4.10): a scan of probe locations over the muscle.
//! The text tried a few locations by hand and called [15, 5] the one that best matched the in
//! vivo data; here every offset `[x, z]` of a regular grid is imaged, relaxed and contracted, and
//! scored against Table 4.1 (Clark & Franz 2018).
//!
//! At each location the model's four quantities are the linearized means over all fascicles in
//! the FOV (the ≥ 75 % sets hold one or two fascicles at most locations, Table 4.3): relaxed FL,
//! relaxed PA, and their window-tracking changes (contracted mean − relaxed mean). Each is within
//! 1 SD when `|model − mean| ≤ k·SD` (k = `[filters].sd_criterion`); the distance is
//! `√(Σ ((model − mean)/SD)²)` over the quantities available (the changes need the contraction).
//! The best location has the most quantities within 1 SD, then the smallest distance, then the
//! first in grid order (x, then z, ascending), so the choice is deterministic. A location whose
//! image cannot be formed (the probe off the muscle, no aponeurosis line) is recorded as not
//! imaged.

use super::inputs::UsData;
use crate::mg_model::imaging::ImagingOptions;
use crate::mg_model::MgModel;
use crate::ultrasound::ArchitectureTable;
use serde::{Deserialize, Serialize};

/// One scanned location.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocationScore {
    pub offset_mm: [f64; 2],
    pub imaged: bool,
    pub n_in_fov: usize,
    /// Relaxed linearized FL (mm) and PA (degrees), all fascicles in the FOV.
    pub fl_mm: Option<f64>,
    pub pa_deg: Option<f64>,
    /// Window-tracking changes with contraction (None while the contraction is missing).
    pub dfl_mm: Option<f64>,
    pub dpa_deg: Option<f64>,
    /// Quantities available and within `k` SD of Table 4.1.
    pub available: usize,
    pub within: usize,
    pub distance: f64,
}

/// The model's four quantities of one image (see the module documentation).
pub fn quantities(table: &ArchitectureTable, contracted: bool) -> [Option<f64>; 4] {
    let lin = &table.linearized;
    let fl = lin.relaxed.all_length_mm.map(|s| s.mean);
    let pa = lin.relaxed.all_pennation_rad.map(|s| s.mean.to_degrees());
    let change = &lin.all_window_change;
    let (dfl, dpa) = if contracted {
        (change.length_mm, change.pennation_rad.map(f64::to_degrees))
    } else {
        (None, None)
    };
    [fl, pa, dfl, dpa]
}

/// Scores `values` against Table 4.1: (available, within k SD, distance).
pub fn score(values: &[Option<f64>; 4], data: &UsData, k: f64) -> (usize, usize, f64) {
    let targets = [
        data.fl_relaxed_mm,
        data.pa_relaxed_deg,
        data.fl_change_mm,
        data.pa_change_deg,
    ];
    let mut available = 0;
    let mut within = 0;
    let mut sum = 0.0;
    for (v, [mean, sd]) in values.iter().zip(targets) {
        if let Some(v) = v {
            let z = (v - mean) / sd;
            available += 1;
            if z.abs() <= k {
                within += 1;
            }
            sum += z * z;
        }
    }
    (available, within, sum.sqrt())
}

/// The grid offsets `x0, x0 + dx, …, ≤ x1` × `z0, …, ≤ z1`, x outer.
pub fn grid(x: [f64; 2], z: [f64; 2], dx: f64, dz: f64) -> Vec<[f64; 2]> {
    let steps = |lo: f64, hi: f64, d: f64| ((hi - lo) / d + 1e-9).floor() as usize + 1;
    let mut out = Vec::new();
    for i in 0..steps(x[0], x[1], dx) {
        for j in 0..steps(z[0], z[1], dz) {
            out.push([x[0] + i as f64 * dx, z[0] + j as f64 * dz]);
        }
    }
    out
}

/// Images and scores every offset.
pub fn scan(
    model: &MgModel,
    offsets: &[[f64; 2]],
    options: &ImagingOptions,
    data: &UsData,
    k: f64,
) -> Vec<LocationScore> {
    offsets
        .iter()
        .map(|&offset_mm| {
            let placed = model
                .image(&[model.probe_at(offset_mm)], options)
                .ok()
                .and_then(|mut p| p.pop());
            match placed {
                Some(p) => {
                    let v = quantities(&p.table, p.contracted);
                    let (available, within, distance) = score(&v, data, k);
                    LocationScore {
                        offset_mm,
                        imaged: true,
                        n_in_fov: p.table.linearized.relaxed.n_in_fov,
                        fl_mm: v[0],
                        pa_deg: v[1],
                        dfl_mm: v[2],
                        dpa_deg: v[3],
                        available,
                        within,
                        distance,
                    }
                }
                None => LocationScore {
                    offset_mm,
                    imaged: false,
                    n_in_fov: 0,
                    fl_mm: None,
                    pa_deg: None,
                    dfl_mm: None,
                    dpa_deg: None,
                    available: 0,
                    within: 0,
                    distance: f64::INFINITY,
                },
            }
        })
        .collect()
}

/// The best imaged location with at least one quantity (see the module documentation).
pub fn best(scores: &[LocationScore]) -> Option<&LocationScore> {
    let mut best: Option<&LocationScore> = None;
    for s in scores.iter().filter(|s| s.imaged && s.available > 0) {
        let better = match best {
            None => true,
            Some(b) => s.within > b.within || (s.within == b.within && s.distance < b.distance),
        };
        if better {
            best = Some(s);
        }
    }
    best
}
