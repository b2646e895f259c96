//! Point location in a tetrahedral mesh, and the first boundary face a ray meets (used to follow
//! streamlines of the fibre field, §3.3.3 and §4.3.2, and to find where they leave the muscle).
//!
//! The barycentric coordinates of `p` in tetrahedron `[a, b, c, d]` are
//! `(λ₁, λ₂, λ₃) = J⁻¹ (p − a)` with `J = [b − a, c − a, d − a]`, `λ₀ = 1 − λ₁ − λ₂ − λ₃`;
//! `p` lies in the tetrahedron when every `λᵢ ≥ −`[`BARYCENTRIC_TOLERANCE`]. Candidates come from a
//! uniform grid of buckets over the mesh's bounding box (about one bucket per tetrahedron), each
//! listing, in increasing order, the tetrahedra whose bounding boxes overlap it; the first
//! tetrahedron in that order that holds `p` is returned, so the answer is deterministic. A walk
//! through the neighbour table from a hint tetrahedron (moving across the face of the most negative
//! `λᵢ`) finds nearby points faster and falls back to the buckets.
//!
//! Along a ray `p₀ + s d` the coordinates change linearly, `λ(s) = λ(p₀) + s J⁻¹d`, so the ray
//! leaves a tetrahedron at `s = min{ −λᵢ(p₀)/δᵢ : δᵢ < 0 }` through face `i`; walking through the
//! neighbours until that face is a boundary face gives the exit point exactly (to round-off).

use nalgebra::{Matrix3, Vector3};

use super::tet::TetMesh;

/// Tolerance on barycentric coordinates for "inside".
pub const BARYCENTRIC_TOLERANCE: f64 = 1e-12;

/// A point located in a tetrahedron: its index and barycentric coordinates (summing to 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    pub tet: usize,
    pub barycentric: [f64; 4],
}

/// Where a ray leaves the mesh: the boundary face (index into `TetMesh::faces`), the tetrahedron
/// it leaves, the exit point and the distance along the (unit) ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayExit {
    pub face: usize,
    pub tet: usize,
    pub point: Vector3<f64>,
    pub distance: f64,
}

/// Bucket grid and neighbour walk over a tetrahedral mesh (see the module documentation).
#[derive(Debug, Clone)]
pub struct PointLocator {
    origin: Vec<Vector3<f64>>,
    inverse: Vec<Matrix3<f64>>,
    neighbours: Vec<[Option<usize>; 4]>,
    boundary_faces: Vec<[Option<usize>; 4]>,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    cell: Vector3<f64>,
    dims: [usize; 3],
    bucket_start: Vec<usize>,
    bucket_tets: Vec<usize>,
}

/// Walk steps before falling back to the buckets.
const MAX_WALK_STEPS: usize = 64;

impl PointLocator {
    /// Builds the locator of `mesh`. Degenerate (zero-volume) tetrahedra are never reported.
    pub fn new(mesh: &TetMesh) -> PointLocator {
        let origin: Vec<Vector3<f64>> = mesh.tets.iter().map(|t| mesh.nodes[t[0]]).collect();
        let inverse = mesh
            .tets
            .iter()
            .map(|t| {
                let a = mesh.nodes[t[0]];
                let j = Matrix3::from_columns(&[
                    mesh.nodes[t[1]] - a,
                    mesh.nodes[t[2]] - a,
                    mesh.nodes[t[3]] - a,
                ]);
                // A singular element gets a NaN inverse: every comparison with it fails.
                j.try_inverse()
                    .unwrap_or_else(|| Matrix3::from_element(f64::NAN))
            })
            .collect();
        let (lo, hi) = mesh.bbox();
        let n_tets = mesh.tets.len().max(1);
        let extent = (hi - lo).map(|e| e.max(1e-9 * (hi - lo).norm()).max(1e-300));
        let h = (extent.x * extent.y * extent.z / n_tets as f64).cbrt();
        let dims = [0, 1, 2].map(|a| ((extent[a] / h).ceil() as usize).clamp(1, 1 << 10));
        let cell = Vector3::new(
            extent.x / dims[0] as f64,
            extent.y / dims[1] as f64,
            extent.z / dims[2] as f64,
        );
        let mut locator = PointLocator {
            origin,
            inverse,
            neighbours: mesh.neighbours(),
            boundary_faces: mesh.boundary_face_table(),
            lo,
            hi,
            cell,
            dims,
            bucket_start: Vec::new(),
            bucket_tets: Vec::new(),
        };
        locator.fill_buckets(mesh);
        locator
    }

    fn bucket_range(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> [[usize; 2]; 3] {
        [0, 1, 2].map(|a| {
            let to_index = |x: f64| {
                (((x - self.lo[a]) / self.cell[a]).floor().max(0.0) as usize).min(self.dims[a] - 1)
            };
            [to_index(lo[a]), to_index(hi[a])]
        })
    }

    fn bucket_index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    fn fill_buckets(&mut self, mesh: &TetMesh) {
        let n_buckets = self.dims[0] * self.dims[1] * self.dims[2];
        let ranges: Vec<[[usize; 2]; 3]> = mesh
            .tets
            .iter()
            .map(|t| {
                let p = t.map(|n| mesh.nodes[n]);
                let lo = p.iter().fold(p[0], |m, q| m.inf(q));
                let hi = p.iter().fold(p[0], |m, q| m.sup(q));
                let pad = Vector3::repeat(1e-9 * (hi - lo).norm());
                self.bucket_range(&(lo - pad), &(hi + pad))
            })
            .collect();
        let mut count = vec![0usize; n_buckets + 1];
        for r in &ranges {
            self.for_each_bucket(r, |b| count[b + 1] += 1);
        }
        for b in 0..n_buckets {
            count[b + 1] += count[b];
        }
        let mut next = count.clone();
        let mut tets = vec![0usize; count[n_buckets]];
        for (t, r) in ranges.iter().enumerate() {
            self.for_each_bucket(r, |b| {
                tets[next[b]] = t;
                next[b] += 1;
            });
        }
        self.bucket_start = count;
        self.bucket_tets = tets;
    }

    fn for_each_bucket(&self, r: &[[usize; 2]; 3], mut f: impl FnMut(usize)) {
        for k in r[2][0]..=r[2][1] {
            for j in r[1][0]..=r[1][1] {
                for i in r[0][0]..=r[0][1] {
                    f(self.bucket_index(i, j, k));
                }
            }
        }
    }

    /// Barycentric coordinates of `p` in tetrahedron `t`.
    pub fn barycentric(&self, t: usize, p: &Vector3<f64>) -> [f64; 4] {
        let l = self.inverse[t] * (p - self.origin[t]);
        [1.0 - l.x - l.y - l.z, l.x, l.y, l.z]
    }

    fn is_inside(bary: &[f64; 4]) -> bool {
        bary.iter().all(|&l| l >= -BARYCENTRIC_TOLERANCE)
    }

    /// The tetrahedron holding `p` (the first in index order among the candidates), or `None`.
    pub fn locate(&self, p: Vector3<f64>) -> Option<Location> {
        if self.bucket_tets.is_empty() || !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let pad = 1e-9 * (self.hi - self.lo).norm();
        if (0..3).any(|a| p[a] < self.lo[a] - pad || p[a] > self.hi[a] + pad) {
            return None;
        }
        let r = self.bucket_range(&p, &p);
        let b = self.bucket_index(r[0][0], r[1][0], r[2][0]);
        self.bucket_tets[self.bucket_start[b]..self.bucket_start[b + 1]]
            .iter()
            .find_map(|&t| {
                let barycentric = self.barycentric(t, &p);
                Self::is_inside(&barycentric).then_some(Location {
                    tet: t,
                    barycentric,
                })
            })
    }

    /// Locates `p` by walking from tetrahedron `hint`, falling back to [`PointLocator::locate`].
    pub fn locate_from(&self, hint: usize, p: Vector3<f64>) -> Option<Location> {
        if hint < self.inverse.len() {
            let mut t = hint;
            for _ in 0..MAX_WALK_STEPS {
                let barycentric = self.barycentric(t, &p);
                if Self::is_inside(&barycentric) {
                    return Some(Location {
                        tet: t,
                        barycentric,
                    });
                }
                let worst = (0..4).fold(0, |w, i| {
                    if barycentric[i] < barycentric[w] {
                        i
                    } else {
                        w
                    }
                });
                match self.neighbours[t][worst] {
                    Some(n) => t = n,
                    None => break,
                }
            }
        }
        self.locate(p)
    }

    /// Follows the ray from `start` (held by tetrahedron `tet`) along `direction` (normalised
    /// here, so `distance` is a length) to the first boundary face it crosses; `None` for a zero
    /// direction.
    pub fn ray_exit(
        &self,
        tet: usize,
        start: Vector3<f64>,
        direction: Vector3<f64>,
    ) -> Option<RayExit> {
        let d = direction.try_normalize(0.0)?;
        let mut t = tet;
        let mut came_from: Option<usize> = None;
        for _ in 0..100_000 {
            let lambda = self.barycentric(t, &start);
            let g = self.inverse[t] * d;
            let delta = [-g.x - g.y - g.z, g.x, g.y, g.z];
            let mut best: Option<(f64, usize)> = None;
            for i in 0..4 {
                if delta[i] < 0.0 && came_from.is_none_or(|c| self.neighbours[t][i] != Some(c)) {
                    let s = (-lambda[i] / delta[i]).max(0.0);
                    if best.is_none_or(|(bs, _)| s < bs) {
                        best = Some((s, i));
                    }
                }
            }
            let (s, face) = best?;
            match self.neighbours[t][face] {
                Some(n) => {
                    came_from = Some(t);
                    t = n;
                }
                None => {
                    let f = self.boundary_faces[t][face]?;
                    return Some(RayExit {
                        face: f,
                        tet: t,
                        point: start + s * d,
                        distance: s,
                    });
                }
            }
        }
        None
    }

    /// The neighbour table (across the face opposite each local vertex).
    pub fn neighbours(&self) -> &[[Option<usize>; 4]] {
        &self.neighbours
    }
}
