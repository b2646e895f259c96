//! The MG solid as a map of a parameter box (§4.3.2): muscle, superficial and deep aponeurosis.
//!
//! Parameters `(u, v, w)`: `u ∈ [−1, 1]` across the width (+ lateral), `v ∈ [0, 1]` through the
//! muscle from its deep (anterior, `v = 0`) to its superficial (posterior, `v = 1`) face,
//! `w ∈ [0, 1]` along it from distal (0) to proximal (1). The aponeurosis layers are the extra
//! ranges `v ∈ [−δ, 0)` (deep) and `(1, 1 + δ]` (superficial), `δ = APO_DEPTH`.
//!
//! **Cross-section.** At `w` the muscle has width `W(w)` and mid-width thickness `T(w)`. With the
//! lateral fraction `ξ ∈ [−1, 1]` (`x = ξ W / 2`) its faces are
//!
//! ```text
//! posterior (superficial)  Y_s(ξ, w) =  β T(w) g_p(ξ)
//! anterior  (deep)         Y_d(ξ, w) = −(1 − β) T(w) g_a(ξ)
//! g_n(ξ) = e + (1 − e)(1 − |ξ|ⁿ)
//! ```
//!
//! a lens whose posterior face is flat-ish (`n_p` large) and anterior face convex (`n_a = 2`), with
//! thickness `T` at mid-width and `e T` at the edges, where a flat side strip closes it. The section
//! area is `W T Ḡ`, `Ḡ = e + (1 − e)(β n_p/(n_p + 1) + (1 − β) n_a/(n_a + 1))`, so the muscle volume
//! is `L ∫₀¹ W T Ḡ dw`.
//!
//! **Lateral parametrisation.** So that both aponeurosis edges lie on grid lines `u = ±b_s`,
//! `u = ±b_d` (`b` the ratio of the aponeurosis's maximum width to the muscle's), each face maps
//! `|u|` to `|ξ|` piecewise linearly through the knots `(0, 0)`, `(b_s, ξ_s)`, `(b_d, ξ_d)`,
//! `(1, 1)`, with its own aponeurosis edge `f(w) = A(w)/W(w)` at its own knot. The other knot takes
//! the other face's edge too, so that the two faces share their knots and the lines of constant
//! `u` run straight through the thickness, clamped to keep at least a fifth of each neighbouring
//! interval's default length where the other edge lies on the wrong side. Beyond the end of an
//! aponeurosis `f` relaxes smoothly (smoothstep) to `b`, where the map is `ξ = u`. The geometry
//! does not depend on this choice; only the cells do.
//!
//! **Muscle map.** `ξ(u, v, w) = (1 − v) ξ_d(u, w) + v ξ_s(u, w)`, and
//!
//! ```text
//! x = ξ W(w) / 2,   y = (1 − v) Y_d(ξ, w) + v Y_s(ξ, w),   z = (w − ½) L.
//! ```
//!
//! Its Jacobian determinant is `L · (W/2) · ∂ξ/∂u · (Y_s − Y_d)(ξ, w) > 0`: the map is injective.
//! Within each parameter block (between the kinks and the aponeurosis ends) it is smooth; across
//! them it is continuous.
//!
//! **Pitch.** The whole solid is finally rotated about the x axis through the centroid by
//! `pitch_deg` (the muscle's inclination to the probe, §4.5); its own-frame points are
//! [`MgSolid::local_map`], and [`MgSolid::face_point`] and [`MgSolid::face_normal`] are in that
//! frame.
//!
//! **Aponeuroses** are thickened outward along the unit outward normal `n` of the muscle face, as
//! §4.3.2 thickens the sketched outlines: `p = S(u, w) + t (|v − v_face| / δ) n(u, w)`, so each layer
//! is exactly `t` = 1.5 mm thick along the normal, and shares the muscle's face. The superficial
//! one covers `|u| ≤ b_s`, `w ∈ [1 − L_s/L, 1]`; the deep one `|u| ≤ b_d`, `w ∈ [0, L_d/L]`.

use nalgebra::Vector3;

use super::params::{shape_profile, AponeurosisParams, MgParams};
use crate::geometry::Profile;
use crate::inputs::{Check, Validate};

/// The depth of each aponeurosis layer in the parameter `v` (any positive value; only the map's
/// parametrisation depends on it).
pub const APO_DEPTH: f64 = 0.1;

/// Which part of the solid a parameter point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Region {
    Muscle,
    SuperficialApo,
    DeepApo,
    /// Not part of the solid (a parameter point beside an aponeurosis footprint).
    None,
}

impl Region {
    /// The region's label in a mesh: 1 muscle, 2 superficial, 3 deep aponeurosis, 0 none.
    pub fn id(self) -> u32 {
        match self {
            Region::Muscle => 1,
            Region::SuperficialApo => 2,
            Region::DeepApo => 3,
            Region::None => 0,
        }
    }
}

/// One of the muscle's two large faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// `v = 0`, anterior.
    Deep,
    /// `v = 1`, posterior.
    Superficial,
}

/// A solid region as a box in parameter space, `[lo, hi]` per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamBox {
    pub lo: Vector3<f64>,
    pub hi: Vector3<f64>,
}

/// How finely to cut the parameter box into cells (see [`MgSolid::grid`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Target cell edge in mm along the width (at the widest section) and along the length.
    pub cell_mm: f64,
    /// Cells through the muscle thickness.
    pub thickness_cells: usize,
    /// Cells through each aponeurosis layer.
    pub aponeurosis_cells: usize,
}

/// A rejected parameter set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("key `{}`: expected {}", .0.key, .0.expected)]
pub struct MgError(pub Check);

/// One aponeurosis, resolved: footprint in `w`, width fraction and lateral breakpoint.
#[derive(Debug, Clone)]
struct Apo {
    w0: f64,
    w1: f64,
    /// Lateral breakpoint `b` (the grid line of its edge).
    b: f64,
    thickness: f64,
    max_width: f64,
    width: Profile,
    peak: f64,
}

/// The reconstructed MG solid (see the module documentation).
#[derive(Debug, Clone)]
pub struct MgSolid {
    params: MgParams,
    length: f64,
    max_width: f64,
    mid_thickness: f64,
    width: Profile,
    width_peak: f64,
    thickness: Profile,
    thickness_mid: f64,
    superficial: Apo,
    deep: Apo,
}

impl MgSolid {
    /// Validates `params` and builds the solid.
    pub fn new(params: &MgParams) -> Result<MgSolid, MgError> {
        params.validate("").map_err(MgError)?;
        let width = shape_profile("", "width_profile", &params.width_profile).map_err(MgError)?;
        let thickness =
            shape_profile("", "thickness_profile", &params.thickness_profile).map_err(MgError)?;
        let apo = |a: &AponeurosisParams, name: &str, proximal: bool| -> Result<Apo, MgError> {
            let profile =
                shape_profile(name, "width_profile", &a.width_profile).map_err(MgError)?;
            let span = a.length_mm / params.length_mm;
            let (w0, w1) = if proximal {
                (1.0 - span, 1.0)
            } else {
                (0.0, span)
            };
            Ok(Apo {
                w0,
                w1,
                b: a.max_width_mm / params.max_width_mm,
                thickness: a.thickness_mm,
                max_width: a.max_width_mm,
                peak: profile.max().1,
                width: profile,
            })
        };
        let superficial = apo(
            &params.superficial_aponeurosis,
            "superficial_aponeurosis",
            true,
        )?;
        let deep = apo(&params.deep_aponeurosis, "deep_aponeurosis", false)?;
        Ok(MgSolid {
            length: params.length_mm,
            max_width: params.max_width_mm,
            mid_thickness: params.mid_thickness_mm,
            width_peak: width.max().1,
            width,
            thickness_mid: thickness.eval(0.5),
            thickness,
            superficial,
            deep,
            params: params.clone(),
        })
    }

    /// The parameters the solid was built from.
    pub fn params(&self) -> &MgParams {
        &self.params
    }

    /// Muscle width `W(w)` in mm.
    pub fn width_at(&self, w: f64) -> f64 {
        self.max_width * self.width.eval(w) / self.width_peak
    }

    /// Muscle mid-width thickness `T(w)` in mm.
    pub fn thickness_at(&self, w: f64) -> f64 {
        self.mid_thickness * self.thickness.eval(w) / self.thickness_mid
    }

    /// `z(w)`, mm.
    pub fn z_of(&self, w: f64) -> f64 {
        (w - 0.5) * self.length
    }

    fn apo(&self, face: Face) -> &Apo {
        match face {
            Face::Deep => &self.deep,
            Face::Superficial => &self.superficial,
        }
    }

    /// Width of the aponeurosis on `face` at `w` (mm; its end value beyond its footprint).
    pub fn aponeurosis_width_at(&self, face: Face, w: f64) -> f64 {
        let a = self.apo(face);
        let s = ((w - a.w0) / (a.w1 - a.w0)).clamp(0.0, 1.0);
        a.max_width * a.width.eval(s) / a.peak
    }

    /// The aponeurosis edge as a lateral fraction `f(w)`, relaxed to `b` beyond its ends.
    fn edge_fraction(&self, face: Face, w: f64) -> f64 {
        let a = self.apo(face);
        let f_at = |w: f64| self.aponeurosis_width_at(face, w) / self.width_at(w);
        let smoothstep = |t: f64| t * t * (3.0 - 2.0 * t);
        if w < a.w0 && a.w0 > 0.0 {
            let t = (a.w0 - w) / a.w0;
            let f = f_at(a.w0);
            f + (a.b - f) * smoothstep(t)
        } else if w > a.w1 && a.w1 < 1.0 {
            let t = (w - a.w1) / (1.0 - a.w1);
            let f = f_at(a.w1);
            f + (a.b - f) * smoothstep(t)
        } else {
            f_at(w)
        }
    }

    /// The lateral fraction `ξ` on `face` at parameters `(u, w)`.
    pub fn lateral_fraction(&self, face: Face, u: f64, w: f64) -> f64 {
        let (own, other) = match face {
            Face::Deep => (&self.deep, &self.superficial),
            Face::Superficial => (&self.superficial, &self.deep),
        };
        let other_face = match face {
            Face::Deep => Face::Superficial,
            Face::Superficial => Face::Deep,
        };
        let (b, f) = (own.b, self.edge_fraction(face, w));
        let mut knots = [(0.0, 0.0), (b, f), (b, f), (1.0, 1.0)];
        let b_other = other.b;
        if (b_other - b).abs() > 1e-9 {
            // The other edge's knot, between the own knot and an end: its default (linear) value,
            // and the other face's edge clamped to keep a fifth of each interval.
            let target = self.edge_fraction(other_face, w);
            let (lo, hi) = if b_other < b {
                ((0.0, 0.0), (b, f))
            } else {
                ((b, f), (1.0, 1.0))
            };
            let t = (b_other - lo.0) / (hi.0 - lo.0);
            let span = hi.1 - lo.1;
            let value = target.clamp(lo.1 + 0.2 * t * span, hi.1 - 0.2 * (1.0 - t) * span);
            knots = if b_other < b {
                [(0.0, 0.0), (b_other, value), (b, f), (1.0, 1.0)]
            } else {
                [(0.0, 0.0), (b, f), (b_other, value), (1.0, 1.0)]
            };
        }
        let a = u.abs();
        let i = if a <= knots[1].0 {
            0
        } else if a <= knots[2].0 {
            1
        } else {
            2
        };
        let ((a0, x0), (a1, x1)) = (knots[i], knots[i + 1]);
        let xi = if a1 > a0 {
            x0 + (a - a0) * (x1 - x0) / (a1 - a0)
        } else {
            x1
        };
        xi.copysign(u)
    }

    fn section_shape(&self, exponent: f64, xi: f64) -> f64 {
        let e = self.params.edge_thickness_fraction;
        e + (1.0 - e) * (1.0 - xi.abs().powf(exponent))
    }

    /// `y` of a muscle face at lateral fraction `ξ` and position `w`.
    pub fn face_y(&self, face: Face, xi: f64, w: f64) -> f64 {
        let beta = self.params.posterior_fraction;
        let t = self.thickness_at(w);
        match face {
            Face::Superficial => beta * t * self.section_shape(self.params.posterior_exponent, xi),
            Face::Deep => -(1.0 - beta) * t * self.section_shape(self.params.anterior_exponent, xi),
        }
    }

    /// The point of a muscle face at geometric coordinates `(ξ, w)`, in the muscle's own frame.
    pub fn face_point(&self, face: Face, xi: f64, w: f64) -> Vector3<f64> {
        Vector3::new(
            0.5 * xi * self.width_at(w),
            self.face_y(face, xi, w),
            self.z_of(w),
        )
    }

    /// The unit outward normal of a muscle face at `(ξ, w)`, own frame (central differences of
    /// [`MgSolid::face_point`], which is smooth in `(ξ, w)`).
    pub fn face_normal(&self, face: Face, xi: f64, w: f64) -> Vector3<f64> {
        let h = 1e-6;
        // Beyond the ends the normal is the end's (the profiles are held constant there).
        let w = w.clamp(0.0, 1.0);
        let d_xi =
            (self.face_point(face, xi + h, w) - self.face_point(face, xi - h, w)) / (2.0 * h);
        let at = |w: f64| self.face_point(face, xi, w);
        // The profiles are held constant beyond the ends: differentiate one-sided there.
        let d_w = if w < h {
            (-3.0 * at(w) + 4.0 * at(w + h) - at(w + 2.0 * h)) / (2.0 * h)
        } else if w > 1.0 - h {
            (3.0 * at(w) - 4.0 * at(w - h) + at(w - 2.0 * h)) / (2.0 * h)
        } else {
            (at(w + h) - at(w - h)) / (2.0 * h)
        };
        let n = match face {
            Face::Deep => d_xi.cross(&d_w),
            Face::Superficial => d_w.cross(&d_xi),
        };
        n.normalize()
    }

    /// The map from parameter space to space (see the module documentation); defined on
    /// `[−1, 1] × [−δ, 1 + δ] × [0, 1]`: [`MgSolid::local_map`] pitched by [`MgSolid::to_global`].
    pub fn map(&self, p: Vector3<f64>) -> Vector3<f64> {
        self.to_global(self.local_map(p))
    }

    /// A point of the muscle's own frame in the global (probe's) frame: rotated by `pitch_deg`
    /// about the x axis through the centroid, `y' = y cos φ − z sin φ`, `z' = y sin φ + z cos φ`.
    pub fn to_global(&self, x: Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.params.pitch_deg.to_radians().sin_cos();
        Vector3::new(x.x, c * x.y - s * x.z, s * x.y + c * x.z)
    }

    /// The map in the muscle's own frame (before the pitch), where the dimensions are measured.
    pub fn local_map(&self, p: Vector3<f64>) -> Vector3<f64> {
        let (u, v, w) = (p.x, p.y, p.z);
        if !(0.0..=1.0).contains(&v) {
            let (face, depth) = if v < 0.0 {
                (Face::Deep, -v)
            } else {
                (Face::Superficial, v - 1.0)
            };
            let xi = self.lateral_fraction(face, u, w);
            let t = self.apo(face).thickness * depth / APO_DEPTH;
            return self.face_point(face, xi, w) + t * self.face_normal(face, xi, w);
        }
        let xi_d = self.lateral_fraction(Face::Deep, u, w);
        let xi_s = self.lateral_fraction(Face::Superficial, u, w);
        let xi = (1.0 - v) * xi_d + v * xi_s;
        let y =
            (1.0 - v) * self.face_y(Face::Deep, xi, w) + v * self.face_y(Face::Superficial, xi, w);
        Vector3::new(0.5 * xi * self.width_at(w), y, self.z_of(w))
    }

    /// The parameter box of a region (`None` for [`Region::None`]).
    pub fn region_box(&self, region: Region) -> Option<ParamBox> {
        let b = |lo: [f64; 3], hi: [f64; 3]| ParamBox {
            lo: Vector3::from(lo),
            hi: Vector3::from(hi),
        };
        let (s, d) = (&self.superficial, &self.deep);
        match region {
            Region::Muscle => Some(b([-1.0, 0.0, 0.0], [1.0, 1.0, 1.0])),
            Region::SuperficialApo => Some(b([-s.b, 1.0, s.w0], [s.b, 1.0 + APO_DEPTH, s.w1])),
            Region::DeepApo => Some(b([-d.b, -APO_DEPTH, d.w0], [d.b, 0.0, d.w1])),
            Region::None => None,
        }
    }

    /// The region a parameter point (a cell centre) lies in.
    pub fn region_of(&self, centre_param: Vector3<f64>) -> Region {
        for region in [Region::Muscle, Region::SuperficialApo, Region::DeepApo] {
            let bx = self.region_box(region).expect("a solid region has a box");
            if (0..3).all(|i| centre_param[i] >= bx.lo[i] && centre_param[i] <= bx.hi[i]) {
                return region;
            }
        }
        Region::None
    }

    /// Whether a cell with this centre is part of the solid (the `keep` of a mapped grid).
    pub fn keep(&self, centre_param: Vector3<f64>) -> bool {
        self.region_of(centre_param) != Region::None
    }

    /// The parameter values where the map has kinks or a region ends, per axis: the block edges.
    pub fn breakpoints(&self) -> [Vec<f64>; 3] {
        let (s, d) = (&self.superficial, &self.deep);
        let mut u = vec![-1.0, -d.b, -s.b, s.b, d.b, 1.0];
        let v = vec![-APO_DEPTH, 0.0, 1.0, 1.0 + APO_DEPTH];
        let mut w = vec![0.0, s.w0, s.w1, d.w0, d.w1, 1.0];
        for axis in [&mut u, &mut w] {
            axis.sort_by(f64::total_cmp);
            axis.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        }
        [u, v, w]
    }

    /// The parameter values of a structured grid: every block of [`MgSolid::breakpoints`] cut into
    /// equal cells (at least one), so that the aponeurosis boundaries fall on grid lines: along `w`
    /// cells of about `cell_mm`, along `u` as many as the block's mean width over the length holds,
    /// through the thickness the counts `resolution` names. Plug into `mesh::mapped_grid(u, v, w, map, keep, region)`.
    pub fn grid(&self, resolution: Resolution) -> [Vec<f64>; 3] {
        let [bu, bv, bw] = self.breakpoints();
        let cell = resolution.cell_mm.max(1e-3);
        // Along u: the block's mediolateral width at mid-thickness, averaged along the muscle
        // (the aponeurosis edges move in x along w while the grid lines stay put).
        let u = refine(&bu, |a, b| {
            let n = 200;
            let mean = (0..n)
                .map(|k| {
                    let w = (k as f64 + 0.5) / n as f64;
                    self.map(Vector3::new(b, 0.5, w)).x - self.map(Vector3::new(a, 0.5, w)).x
                })
                .sum::<f64>()
                / n as f64;
            (mean / cell).round() as usize
        });
        let v = refine(&bv, |a, _| {
            if !(0.0..1.0).contains(&a) {
                resolution.aponeurosis_cells
            } else {
                resolution.thickness_cells
            }
        });
        let w = refine(&bw, |a, b| ((b - a) * self.length / cell).ceil() as usize);
        [u, v, w]
    }
}

/// Cuts each interval of `breaks` into `cells(a, b)` (at least one) equal parts.
pub(crate) fn refine(breaks: &[f64], cells: impl Fn(f64, f64) -> usize) -> Vec<f64> {
    let mut out = vec![breaks[0]];
    for pair in breaks.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let n = cells(a, b).max(1);
        out.extend((1..=n).map(|k| {
            if k == n {
                b
            } else {
                a + (b - a) * k as f64 / n as f64
            }
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::refine;

    #[test]
    fn refine_keeps_the_breakpoints_and_cuts_each_interval_evenly() {
        let out = refine(&[0.0, 0.5, 2.0], |a, b| ((b - a) / 0.5) as usize);
        assert_eq!(out, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        // At least one cell per interval.
        assert_eq!(refine(&[0.0, 1e-3, 1.0], |_, _| 0), vec![0.0, 1e-3, 1.0]);
    }
}
