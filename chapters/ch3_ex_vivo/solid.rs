//! The ex vivo model's solid (§3.3.2): the reconstructed frontal outline of the MG extruded to a
//! uniform thickness, the proximal tendon on the superficial face from the proximal end over
//! L_TIP, the distal tendon on the deep face from the distal end over L_TID, and two parallel
//! planar cuts through the whole thickness and width (the "flow guides").
//!
//! Coordinates: x mediolateral (the outline's width), y through the thickness (0 deep, T
//! superficial), z along the muscle (0 distal, L_M proximal). A guide is the plane
//! `z = ζ_g + s (y − T/2)` with slope `s = run / T`, where `run` is the distance along the muscle
//! between the guide's ends on the two faces; its angle to the coronal face is `atan(T / run)`.
//!
//! The mesh is a structured grid in parameters `(ξ, η, ζ) ∈ [−1, 1] × [0, 1] × [0, L_M]`, sheared
//! so that the guides are grid planes:
//!
//! ```text
//! y = η T,   z = ζ + s b(ζ) (y − T/2),   x = ξ w(z / L_M) / 2,
//! ```
//!
//! with `b = 1` across both guides and tapering linearly to 0 at the ends, so the end faces stay
//! planar (`z = 0`, `z = L_M`). The map is injective while `1 − s (T/2) |b'| > 0`; the solid checks
//! it.
//!
//! The grid is chosen so that P1 keeps the discrete maximum principle (no spurious extrema of φ,
//! which would trap streamlines): with `n` layers through the thickness (`Δy = T/n`), the spacing
//! along the muscle is `Δζ = max(s b(ζ) Δy, Δy)`, so one layer shifts by exactly one cell where the
//! shear is full. Each sheared cell, seen in the sagittal plane, is then the parallelogram spanned by
//! `(Δy, s Δy)` and `(0, −Δζ)`, whose diagonal `(Δy, 0)` is perpendicular to the faces; split along
//! it, it gives two right triangles. The parameter `w = −ζ` runs distally (and `u = −ξ`, to keep
//! the orientation) so that the Kuhn split of the mesher takes that diagonal. Each cut is the band of cells `|ζ − ζ_g| < h`, `h = (width/2) · √(T² + run²) / T`, removed
//! from the mesh: its walls are internal zero-flux boundaries.

use super::inputs::Inputs;
use crate::geometry::Profile;
use serde::{Deserialize, Serialize};

/// Face labels of the ex vivo mesh.
pub const PROXIMAL_TENDON: u32 = 1;
pub const DISTAL_TENDON: u32 = 2;
pub const GUIDE_WALL: u32 = 3;
pub const OUTER_SURFACE: u32 = 4;

/// Where the two guides sit: the mid-thickness positions along the muscle and the common run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Guides {
    /// ζ of the first (proximal) guide at mid-thickness.
    pub first_mid_z_mm: f64,
    /// ζ of the second (distal) guide at mid-thickness.
    pub second_mid_z_mm: f64,
    /// Distance along the muscle between a guide's superficial and deep ends.
    pub run_mm: f64,
}

impl Guides {
    /// The guides as §3.3.2 places them (see inputs.toml for the reading of the text).
    pub fn as_described(inputs: &Inputs) -> Guides {
        let c = &inputs.cadaver;
        let f = inputs.model.guide_tendon_fraction;
        let lm = c.muscle_length_mm;
        let proximal_start = lm - c.proximal_tendon_length_mm;
        let first_superficial = lm - f * c.proximal_tendon_length_mm;
        let first_deep = c.distal_tendon_length_mm - f * c.distal_tendon_length_mm;
        let run = first_superficial - first_deep;
        let second_superficial = 0.5 * (proximal_start + first_superficial);
        Guides {
            first_mid_z_mm: 0.5 * (first_superficial + first_deep),
            second_mid_z_mm: second_superficial - 0.5 * run,
            run_mm: run,
        }
    }

    /// The same guides turned to `angle_deg` to the coronal face about their mid-thickness lines.
    pub fn with_angle(&self, thickness_mm: f64, angle_deg: f64) -> Guides {
        Guides {
            run_mm: thickness_mm / angle_deg.to_radians().tan(),
            ..*self
        }
    }

    /// Angle of the guides to the coronal face (radians): the text's pennation (§3.3.3).
    pub fn angle(&self, thickness_mm: f64) -> f64 {
        (thickness_mm / self.run_mm).atan()
    }
}

/// The parameters that define one solid (and, with a resolution, one mesh): the cache key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolidSpec {
    pub muscle_length_mm: f64,
    pub thickness_mm: f64,
    pub proximal_tendon_length_mm: f64,
    pub distal_tendon_length_mm: f64,
    pub tendon_width_fraction: f64,
    pub outline_width_mm: Vec<[f64; 2]>,
    pub guide_width_mm: f64,
    pub guides: Guides,
}

/// Why a solid cannot be built from its parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolidError {
    #[error("guide at mid-thickness z = {mid_z:.2} mm with run {run:.2} mm reaches z = {end:.2} mm, outside the solid (0 to {length:.2} mm along the muscle, with room for the end tapers)")]
    GuideOutside {
        mid_z: f64,
        run: f64,
        end: f64,
        length: f64,
    },
    #[error("the guides overlap (their bands meet)")]
    GuidesOverlap,
    #[error("the sheared map folds over (1 − s·T/2·|b'| = {0:.3} ≤ 0.1): guides too flat for the solid's length")]
    Folds(f64),
    #[error("outline: {0}")]
    Outline(#[from] crate::geometry::ProfileError),
}

/// A solid ready to mesh.
#[derive(Debug, Clone)]
pub struct Solid {
    pub spec: SolidSpec,
    outline: Profile,
    slope: f64,
    half_band: f64,
    taper_lo: f64,
    taper_hi: f64,
}

impl Solid {
    pub fn new(spec: SolidSpec) -> Result<Solid, SolidError> {
        let points: Vec<(f64, f64)> = spec.outline_width_mm.iter().map(|p| (p[0], p[1])).collect();
        let outline = Profile::new(&points)?;
        let t = spec.thickness_mm;
        let g = spec.guides;
        let slope = g.run_mm / t;
        let half_band = 0.5 * spec.guide_width_mm * (t * t + g.run_mm * g.run_mm).sqrt() / t;
        let (lo_guide, hi_guide) = (
            g.second_mid_z_mm.min(g.first_mid_z_mm),
            g.second_mid_z_mm.max(g.first_mid_z_mm),
        );
        if hi_guide - lo_guide <= 2.0 * half_band + 1e-9 {
            return Err(SolidError::GuidesOverlap);
        }
        // Keep the guides and a margin of one band around them fully sheared.
        let taper_lo = lo_guide - 2.0 * half_band;
        let taper_hi = hi_guide + 2.0 * half_band;
        let l = spec.muscle_length_mm;
        for mid in [lo_guide, hi_guide] {
            for end in [mid - 0.5 * g.run_mm, mid + 0.5 * g.run_mm] {
                if end <= 0.0 || end >= l || taper_lo <= 0.0 || taper_hi >= l {
                    return Err(SolidError::GuideOutside {
                        mid_z: mid,
                        run: g.run_mm,
                        end,
                        length: l,
                    });
                }
            }
        }
        let max_db = (1.0 / taper_lo).max(1.0 / (l - taper_hi));
        let margin = 1.0 - slope * 0.5 * t * max_db;
        if margin <= 0.1 {
            return Err(SolidError::Folds(margin));
        }
        Ok(Solid {
            spec,
            outline,
            slope,
            half_band,
            taper_lo,
            taper_hi,
        })
    }

    /// The outline width (mm) at position z (mm) along the muscle.
    pub fn width_at(&self, z: f64) -> f64 {
        self.outline.eval(z / self.spec.muscle_length_mm)
    }

    /// Area of the frontal outline (mm²), exact for the profile: ∫ w(z) dz.
    pub fn outline_area_mm2(&self) -> f64 {
        self.spec.muscle_length_mm * self.outline.integral(0.0, 1.0)
    }

    /// Equation 4: volume = outline area × thickness (mm³), without the cuts.
    pub fn volume_eq4_mm3(&self) -> f64 {
        self.outline_area_mm2() * self.spec.thickness_mm
    }

    fn shear(&self, zeta: f64) -> f64 {
        let l = self.spec.muscle_length_mm;
        if zeta < self.taper_lo {
            zeta / self.taper_lo
        } else if zeta > self.taper_hi {
            (l - zeta) / (l - self.taper_hi)
        } else {
            1.0
        }
    }

    /// The map from grid parameters `(u, v, w) = (−ξ, η, −ζ)` to space (see the module
    /// documentation).
    pub fn map(&self, p: nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64> {
        let t = self.spec.thickness_mm;
        let (xi, zeta) = (-p.x, -p.z);
        let y = p.y * t;
        let z = zeta + self.slope * self.shear(zeta) * (y - 0.5 * t);
        let x = xi * 0.5 * self.width_at(z);
        nalgebra::Vector3::new(x, y, z)
    }

    /// ζ of a grid cell centre given in grid parameters.
    pub fn zeta_of(&self, centre_param: nalgebra::Vector3<f64>) -> f64 {
        -centre_param.z
    }

    /// ζ at which the face `η` (0 deep, 1 superficial) reaches physical `z` (bisection).
    fn zeta_on_face(&self, eta: f64, z: f64) -> f64 {
        let t = self.spec.thickness_mm;
        let f = |zeta: f64| zeta + self.slope * self.shear(zeta) * (eta * t - 0.5 * t) - z;
        let (mut a, mut b) = (0.0, self.spec.muscle_length_mm);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if f(m) > 0.0 {
                b = m;
            } else {
                a = m;
            }
        }
        0.5 * (a + b)
    }

    /// The ζ intervals removed for the cuts.
    pub fn bands(&self) -> [(f64, f64); 2] {
        let g = self.spec.guides;
        [
            (
                g.first_mid_z_mm - self.half_band,
                g.first_mid_z_mm + self.half_band,
            ),
            (
                g.second_mid_z_mm - self.half_band,
                g.second_mid_z_mm + self.half_band,
            ),
        ]
    }

    /// True when the parameter point lies in a cut.
    pub fn in_cut(&self, zeta: f64) -> bool {
        self.bands().iter().any(|&(a, b)| zeta > a && zeta < b)
    }

    /// Grid parameters `(u, v, w)` for `across` cells across the width and `through` layers
    /// through the thickness: uniform in η, uniform in ξ with the tendon edges on grid lines, and in
    /// ζ the right-angle spacing of the module documentation, with the cut walls and the tendon ends
    /// on grid lines.
    pub fn grid(&self, across: usize, through: usize) -> [Vec<f64>; 3] {
        let f = self.spec.tendon_width_fraction;
        let xi = with_breaks(uniform(-1.0, 1.0, across), &[-f, f]);
        let u: Vec<f64> = xi.iter().rev().map(|x| -x).collect();
        let v = uniform(0.0, 1.0, through);
        let c = &self.spec;
        let l = c.muscle_length_mm;
        let mut breaks = vec![0.0, l];
        for (a, b) in self.bands() {
            breaks.push(a);
            breaks.push(b);
        }
        breaks.push(self.zeta_on_face(1.0, l - c.proximal_tendon_length_mm));
        breaks.push(self.zeta_on_face(0.0, c.distal_tendon_length_mm));
        breaks.sort_by(|a, b| a.total_cmp(b));
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let dy = c.thickness_mm / through as f64;
        let spacing = |zeta: f64| (self.slope * self.shear(zeta) * dy).max(dy);
        let mut zeta = vec![0.0];
        for pair in breaks.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if self.in_cut(0.5 * (a + b)) {
                zeta.push(b);
                continue;
            }
            zeta.extend(graded(a, b, &spacing).into_iter().skip(1));
        }
        let w: Vec<f64> = zeta.iter().rev().map(|z| -z).collect();
        [u, v, w]
    }

    /// Which tendon a tract end at `p` reaches: the label of the tendon face it lies on, or, for an
    /// end that left through a wall within `snap_mm` of a tendon face and inside that tendon's
    /// footprint, that tendon. A streamline that follows a cut wall into the edge where the wall
    /// meets a tendon leaves through the wall a hair short of the tendon (the wall's zero-flux
    /// direction and the tendon's Dirichlet value meet at that edge); it has reached the tendon.
    pub fn end_tendon(&self, label: u32, p: nalgebra::Vector3<f64>, snap_mm: f64) -> u32 {
        if label == PROXIMAL_TENDON || label == DISTAL_TENDON {
            return label;
        }
        let c = &self.spec;
        let in_width = p.x.abs() <= c.tendon_width_fraction * 0.5 * self.width_at(p.z) + snap_mm;
        if in_width
            && (p.y - c.thickness_mm).abs() <= snap_mm
            && p.z >= c.muscle_length_mm - c.proximal_tendon_length_mm - snap_mm
        {
            return PROXIMAL_TENDON;
        }
        if in_width && p.y.abs() <= snap_mm && p.z <= c.distal_tendon_length_mm + snap_mm {
            return DISTAL_TENDON;
        }
        label
    }

    /// The label of a boundary face from its centroid and outward normal.
    pub fn face_label(
        &self,
        centroid: nalgebra::Vector3<f64>,
        normal: nalgebra::Vector3<f64>,
    ) -> u32 {
        let c = &self.spec;
        let t = c.thickness_mm;
        let tol = 1e-6 * t;
        let in_tendon_width =
            centroid.x.abs() <= c.tendon_width_fraction * 0.5 * self.width_at(centroid.z);
        if normal.y > 0.99 && (centroid.y - t).abs() < tol {
            if centroid.z >= c.muscle_length_mm - c.proximal_tendon_length_mm && in_tendon_width {
                return PROXIMAL_TENDON;
            }
            return OUTER_SURFACE;
        }
        if normal.y < -0.99 && centroid.y.abs() < tol {
            if centroid.z <= c.distal_tendon_length_mm && in_tendon_width {
                return DISTAL_TENDON;
            }
            return OUTER_SURFACE;
        }
        // A cut wall: its normal lies in the sagittal plane along ±(0, run, −T), perpendicular to
        // the cut's direction (0, T, run) (up to the outline's taper, which tilts it slightly in x).
        let g = nalgebra::Vector3::new(0.0, c.guides.run_mm, -c.thickness_mm).normalize();
        if normal.dot(&g).abs() > 0.95
            && centroid.z > 1e-6
            && centroid.z < c.muscle_length_mm - 1e-6
        {
            return GUIDE_WALL;
        }
        OUTER_SURFACE
    }
}

/// Points from `a` to `b` whose spacing follows `spacing(ζ)`: the cell count is the rounded
/// ∫ dζ / spacing, and the points split that integral evenly.
fn graded(a: f64, b: f64, spacing: &dyn Fn(f64) -> f64) -> Vec<f64> {
    let samples = 400;
    let mut cumulative = vec![0.0];
    for k in 0..samples {
        let z0 = a + (b - a) * k as f64 / samples as f64;
        let z1 = a + (b - a) * (k + 1) as f64 / samples as f64;
        let mid = 0.5 * (z0 + z1);
        cumulative.push(cumulative[k] + (z1 - z0) / spacing(mid));
    }
    let total = cumulative[samples];
    let n = (total.round() as usize).max(1);
    let mut out = vec![a];
    let mut k = 0;
    for j in 1..n {
        let target = total * j as f64 / n as f64;
        while cumulative[k + 1] < target {
            k += 1;
        }
        let t = (target - cumulative[k]) / (cumulative[k + 1] - cumulative[k]);
        out.push(a + (b - a) * (k as f64 + t) / samples as f64);
    }
    out.push(b);
    out
}

fn uniform(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// Inserts `breaks` into the sorted `grid`, dropping uniform lines within 0.3 cells of a break.
fn with_breaks(grid: Vec<f64>, breaks: &[f64]) -> Vec<f64> {
    let h = (grid[grid.len() - 1] - grid[0]) / (grid.len() - 1) as f64;
    let (lo, hi) = (grid[0], grid[grid.len() - 1]);
    let mut out: Vec<f64> = grid
        .into_iter()
        .filter(|&g| g == lo || g == hi || breaks.iter().all(|&b| (g - b).abs() > 0.3 * h))
        .collect();
    out.extend(breaks.iter().copied().filter(|&b| b > lo && b < hi));
    out.sort_by(|a, b| a.total_cmp(b));
    out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    out
}
