//! Dimensions of the MG solid measured from its map, not from its parameters (Table 4.2 A: length,
//! maximum width, thickness, volume of the muscle and of each aponeurosis).
//!
//! - **Volume by quadrature**: `V = ∫_box det ∂x/∂(u, v, w) du dv dw`, Gauss-Legendre (8 points)
//!   on every sub-block between the map's kinks, the region ends and the profiles' knots (cut in two
//!   along `u` and `w`), with the Jacobian by central differences.
//! - **Volume by the divergence theorem**: `V = ∮ x · n dA / 3 = Σ_T a · (b × c) / 6` over a fine
//!   triangulation of the region's closed, outward-oriented boundary (the six faces of its
//!   parameter box, mapped). It converges as `h²` and checks the quadrature independently.
//! - **Extents**, in the muscle's own frame (before its pitch): lengths and widths are the `z`- and `x`-extents of the mapped boundary (for an
//!   aponeurosis, of its face on the muscle: the sketched outline of §4.3.2, before thickening);
//!   the muscle's thickness is the `y`-extent at mid-length and mid-width (`u = 0`, `w = ½`); an
//!   aponeurosis's thickness is the distance between its two faces along the parameter line
//!   through the centre of its footprint, and its range over the footprint.

use nalgebra::{Matrix3, Vector3};

use super::solid::{refine, MgSolid, ParamBox, Region, APO_DEPTH};

/// Measured dimensions of one part of the solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartDimensions {
    /// Proximodistal extent, mm.
    pub length_mm: f64,
    /// Largest mediolateral extent, mm.
    pub max_width_mm: f64,
    /// Muscle: anteroposterior extent at mid-length, mid-width. Aponeurosis: layer thickness at
    /// the centre of its footprint, mm.
    pub thickness_mm: f64,
    /// Smallest and largest layer thickness over the footprint (the muscle: its thickness range
    /// over the mid-length section), mm.
    pub thickness_range_mm: (f64, f64),
    /// Volume by quadrature of the map's Jacobian, mm³.
    pub volume_mm3: f64,
    /// Volume by the divergence theorem over the triangulated boundary, mm³.
    pub volume_surface_mm3: f64,
    /// Bounding box of the whole part (corners) in the muscle's own frame, mm.
    pub bbox_min: Vector3<f64>,
    pub bbox_max: Vector3<f64>,
}

/// The dimensions of Table 4.2 A, measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimensions {
    pub muscle: PartDimensions,
    pub superficial: PartDimensions,
    pub deep: PartDimensions,
}

/// Gauss-Legendre nodes and weights on `[−1, 1]` (Newton on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let p = if n == 0 { 1.0 } else { p1 };
            dp = n as f64 * (x * p - p0) / (x * x - 1.0);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

impl MgSolid {
    /// The Jacobian matrix `∂x/∂(u, v, w)` at a parameter point: central differences, one-sided
    /// (second order) within a step of the ends of the parameter domain. Use points off the inner
    /// block edges, where the map has kinks.
    pub fn jacobian(&self, p: Vector3<f64>) -> Matrix3<f64> {
        let h = 1e-6;
        let lo = Vector3::new(-1.0, -APO_DEPTH, 0.0);
        let hi = Vector3::new(1.0, 1.0 + APO_DEPTH, 1.0);
        let mut j = Matrix3::zeros();
        for axis in 0..3 {
            let mut e = Vector3::zeros();
            e[axis] = h;
            let column = if p[axis] - h < lo[axis] {
                (-3.0 * self.map(p) + 4.0 * self.map(p + e) - self.map(p + 2.0 * e)) / (2.0 * h)
            } else if p[axis] + h > hi[axis] {
                (3.0 * self.map(p) - 4.0 * self.map(p - e) + self.map(p - 2.0 * e)) / (2.0 * h)
            } else {
                (self.map(p + e) - self.map(p - e)) / (2.0 * h)
            };
            j.set_column(axis, &column);
        }
        j
    }

    /// Quadrature breakpoints of a region's box per axis: the solid's block edges and the
    /// profiles' knots that fall inside.
    fn quadrature_breaks(&self, bx: &ParamBox) -> [Vec<f64>; 3] {
        let [bu, _, bw] = self.breakpoints();
        let p = self.params();
        let mut w = bw;
        w.extend(p.width_profile.iter().map(|q| q[0]));
        w.extend(p.thickness_profile.iter().map(|q| q[0]));
        for (apo, proximal) in [
            (&p.superficial_aponeurosis, true),
            (&p.deep_aponeurosis, false),
        ] {
            let span = apo.length_mm / p.length_mm;
            let w0 = if proximal { 1.0 - span } else { 0.0 };
            w.extend(apo.width_profile.iter().map(|q| w0 + span * q[0]));
        }
        let mut u = bu;
        u.push(0.0);
        let clip = |mut v: Vec<f64>, lo: f64, hi: f64| {
            v.retain(|&x| x > lo && x < hi);
            v.push(lo);
            v.push(hi);
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
            v
        };
        [
            clip(u, bx.lo.x, bx.hi.x),
            vec![bx.lo.y, bx.hi.y],
            clip(w, bx.lo.z, bx.hi.z),
        ]
    }

    /// Volume of a region by Gauss-Legendre quadrature of the Jacobian determinant, mm³.
    pub fn volume_by_quadrature(&self, region: Region) -> f64 {
        let Some(bx) = self.region_box(region) else {
            return 0.0;
        };
        let gl = gauss_legendre(8);
        let pieces = [2, 1, 2];
        let mut axis = 0;
        let axes = self.quadrature_breaks(&bx).map(|b| {
            let fine = refine(&b, |_, _| pieces[axis]);
            axis += 1;
            let mut nodes = Vec::new();
            for pair in fine.windows(2) {
                let (mid, half) = (0.5 * (pair[0] + pair[1]), 0.5 * (pair[1] - pair[0]));
                nodes.extend(gl.iter().map(|&(x, wt)| (mid + half * x, half * wt)));
            }
            nodes
        });
        let mut total = 0.0;
        for &(w, ww) in &axes[2] {
            let mut slab = 0.0;
            for &(v, wv) in &axes[1] {
                for &(u, wu) in &axes[0] {
                    slab += wu * wv * self.jacobian(Vector3::new(u, v, w)).determinant();
                }
            }
            total += ww * slab;
        }
        total
    }

    /// The closed, outward-oriented boundary of a region as triangles: each face of its parameter
    /// box cut at the block edges and then into `n` equal parts per block per axis.
    pub fn boundary_triangles(&self, region: Region, n: usize) -> Vec<[Vector3<f64>; 3]> {
        self.boundary_triangles_by(region, n, |p| self.map(p))
    }

    fn boundary_triangles_by(
        &self,
        region: Region,
        n: usize,
        map: impl Fn(Vector3<f64>) -> Vector3<f64>,
    ) -> Vec<[Vector3<f64>; 3]> {
        let Some(bx) = self.region_box(region) else {
            return Vec::new();
        };
        let axes = self.quadrature_breaks(&bx).map(|b| refine(&b, |_, _| n));
        let mut out = Vec::new();
        for axis in 0..3 {
            // (a, b) span the face so that e_a × e_b = +e_axis.
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            for (value, outward) in [(bx.lo[axis], false), (bx.hi[axis], true)] {
                let point = |i: usize, j: usize| {
                    let mut p = Vector3::zeros();
                    p[axis] = value;
                    p[a] = axes[a][i];
                    p[b] = axes[b][j];
                    map(p)
                };
                for i in 0..axes[a].len() - 1 {
                    for j in 0..axes[b].len() - 1 {
                        let (p00, p10, p11, p01) = (
                            point(i, j),
                            point(i + 1, j),
                            point(i + 1, j + 1),
                            point(i, j + 1),
                        );
                        if outward {
                            out.push([p00, p10, p11]);
                            out.push([p00, p11, p01]);
                        } else {
                            out.push([p00, p11, p10]);
                            out.push([p00, p01, p11]);
                        }
                    }
                }
            }
        }
        out
    }

    /// Volume of a region by the divergence theorem over [`MgSolid::boundary_triangles`], mm³.
    pub fn volume_by_surface(&self, region: Region, n: usize) -> f64 {
        signed_volume(&self.boundary_triangles(region, n))
    }

    /// The smallest Jacobian determinant of the map at the centres and the corners (pulled
    /// `10⁻³` of the cell inside) of the cells of a grid, and the parameter point where it occurs: positive
    /// means the map is locally injective there.
    pub fn min_jacobian(&self, grid: &[Vec<f64>; 3]) -> (f64, Vector3<f64>) {
        let mut best = (f64::INFINITY, Vector3::zeros());
        let [u, v, w] = grid;
        for k in 0..w.len() - 1 {
            for j in 0..v.len() - 1 {
                for i in 0..u.len() - 1 {
                    let lo = Vector3::new(u[i], v[j], w[k]);
                    let hi = Vector3::new(u[i + 1], v[j + 1], w[k + 1]);
                    let centre = 0.5 * (lo + hi);
                    if !self.keep(centre) {
                        continue;
                    }
                    let inset = 1e-3 * (hi - lo);
                    let mut points = vec![centre];
                    for c in 0..8 {
                        let pick = |bit: usize, axis: usize| {
                            if c & bit == 0 {
                                lo[axis] + inset[axis]
                            } else {
                                hi[axis] - inset[axis]
                            }
                        };
                        points.push(Vector3::new(pick(1, 0), pick(2, 1), pick(4, 2)));
                    }
                    for p in points {
                        let d = self.jacobian(p).determinant();
                        if d < best.0 {
                            best = (d, p);
                        }
                    }
                }
            }
        }
        best
    }

    /// Measures one part (see the module documentation).
    pub fn part_dimensions(&self, region: Region) -> PartDimensions {
        const N: usize = 40;
        let bx = self.region_box(region).expect("a solid region");
        let tris = self.boundary_triangles_by(region, N, |p| self.local_map(p));
        let mut bbox_min = Vector3::repeat(f64::INFINITY);
        let mut bbox_max = Vector3::repeat(f64::NEG_INFINITY);
        for p in tris.iter().flatten() {
            bbox_min = bbox_min.inf(p);
            bbox_max = bbox_max.sup(p);
        }
        let volume_surface_mm3 = signed_volume(&tris);
        let volume_mm3 = self.volume_by_quadrature(region);
        let [bu, _, bw] = self.quadrature_breaks(&bx).map(|b| refine(&b, |_, _| N));
        let line = |u: f64, w: f64| {
            (
                self.local_map(Vector3::new(u, bx.lo.y, w)),
                self.local_map(Vector3::new(u, bx.hi.y, w)),
            )
        };
        let (length_mm, max_width_mm, thickness_mm, thickness_range_mm) = match region {
            Region::Muscle => {
                let (a, b) = line(0.0, 0.5);
                let section: Vec<f64> = bu
                    .iter()
                    .map(|&u| {
                        let (a, b) = line(u, 0.5);
                        b.y - a.y
                    })
                    .collect();
                (
                    bbox_max.z - bbox_min.z,
                    bbox_max.x - bbox_min.x,
                    b.y - a.y,
                    min_max(&section),
                )
            }
            _ => {
                // The face on the muscle: v = 1 (superficial) or v = 0 (deep).
                let v_face = if region == Region::SuperficialApo {
                    bx.lo.y
                } else {
                    bx.hi.y
                };
                let face: Vec<Vector3<f64>> = bw
                    .iter()
                    .flat_map(|&w| bu.iter().map(move |&u| Vector3::new(u, v_face, w)))
                    .map(|p| self.local_map(p))
                    .collect();
                let xs: Vec<f64> = face.iter().map(|p| p.x).collect();
                let zs: Vec<f64> = face.iter().map(|p| p.z).collect();
                let (x0, x1) = min_max(&xs);
                let (z0, z1) = min_max(&zs);
                let layer: Vec<f64> = bw
                    .iter()
                    .flat_map(|&w| bu.iter().map(move |&u| (u, w)))
                    .map(|(u, w)| {
                        let (a, b) = line(u, w);
                        (b - a).norm()
                    })
                    .collect();
                let (a, b) = line(0.0, 0.5 * (bx.lo.z + bx.hi.z));
                (z1 - z0, x1 - x0, (b - a).norm(), min_max(&layer))
            }
        };
        PartDimensions {
            length_mm,
            max_width_mm,
            thickness_mm,
            thickness_range_mm,
            volume_mm3,
            volume_surface_mm3,
            bbox_min,
            bbox_max,
        }
    }

    /// All the dimensions of Table 4.2 A, measured from the solid (the parts side by side).
    pub fn dimensions(&self) -> Dimensions {
        let (muscle, (superficial, deep)) = rayon::join(
            || self.part_dimensions(Region::Muscle),
            || {
                rayon::join(
                    || self.part_dimensions(Region::SuperficialApo),
                    || self.part_dimensions(Region::DeepApo),
                )
            },
        );
        Dimensions {
            muscle,
            superficial,
            deep,
        }
    }
}

/// `Σ a · (b × c) / 6` over triangles: the enclosed volume of a closed, outward-oriented surface.
pub fn signed_volume(triangles: &[[Vector3<f64>; 3]]) -> f64 {
    triangles
        .iter()
        .map(|[a, b, c]| a.dot(&b.cross(c)))
        .sum::<f64>()
        / 6.0
}

fn min_max(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_of_degree_2n_minus_1_exactly() {
        let rule = gauss_legendre(8);
        assert!((rule.iter().map(|r| r.1).sum::<f64>() - 2.0).abs() < 1e-14);
        for degree in 0..16 {
            let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(degree)).sum();
            let exact = if degree % 2 == 1 {
                0.0
            } else {
                2.0 / (degree as f64 + 1.0)
            };
            assert!((got - exact).abs() < 1e-14, "x^{degree}: {got} vs {exact}");
        }
        // Degree 16 is not integrated exactly: the rule has 8 points, not more.
        let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(16)).sum();
        assert!((got - 2.0 / 17.0).abs() > 1e-8);
    }

    #[test]
    fn the_signed_volume_of_a_unit_cube_is_one() {
        // The sample box's six faces, two outward triangles each.
        let tris = crate::mesh::samples::box_surface([0.0; 3], [1.0; 3]);
        assert!((signed_volume(&tris) - 1.0).abs() < 1e-15);
        let b = crate::mesh::samples::box_surface([-1.0, 0.0, 2.0], [1.0, 3.0, 7.0]);
        assert!((signed_volume(&b) - 30.0).abs() < 1e-12);
    }
}
