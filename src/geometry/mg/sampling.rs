//! A labelled surface of the MG solid sampled at a world spacing that does not depend on the mesh
//! (§4.3.5, step 3: the aponeurosis lines are fitted through the aponeurosis surface under the
//! probe).
//!
//! Fitting the lines through the mesh's own vertices makes them a property of the mesh: at
//! 6 mm cells a probe sees 5 to 8 vertices per interface, and a finer mesh tilts the line by
//! degrees. Instead every labelled face (a bilinear quadrilateral between four grid nodes, the
//! face of the FE mesh) is cut into `n_s × n_t` sub-rectangles, `n = ⌈edge / spacing⌉` along each
//! pair of opposite edges (the longer of the two), and sampled at their centres. The samples are
//! then about `spacing` apart everywhere and the surface is represented as finely as asked
//! whatever the mesh.
//!
//! Each sample is stored as four node indices and their bilinear weights, so the same samples
//! follow the surface in any configuration of its nodes: [`SurfaceSampling::points`] of the
//! relaxed nodes gives the relaxed surface, of the FE-displaced nodes the deformed one (exact for
//! HEX8, whose faces are these bilinear patches; second-order accurate for TET4, whose faces
//! split them into two triangles).

use nalgebra::Vector3;

use super::solid::MgSolid;
use super::surface::{distinct_face_nodes, SurfaceLabel};

/// Samples of one labelled surface as bilinear combinations of its nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSampling {
    /// The distinct grid nodes of the surface, in the order of [`MgSolid::labelled_points`].
    pub nodes: Vec<Vector3<f64>>,
    /// Per sample, the four corner nodes of its face (indices into `nodes`) and their weights.
    samples: Vec<([usize; 4], [f64; 4])>,
}

impl SurfaceSampling {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether the surface has no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples for the surface's nodes at `nodes` (same order as [`SurfaceSampling::nodes`]),
    /// or `None` when the count differs.
    pub fn points(&self, nodes: &[Vector3<f64>]) -> Option<Vec<Vector3<f64>>> {
        (nodes.len() == self.nodes.len()).then(|| {
            self.samples
                .iter()
                .map(|(corners, weights)| {
                    corners
                        .iter()
                        .zip(weights)
                        .fold(Vector3::zeros(), |sum, (&n, &w)| sum + nodes[n] * w)
                })
                .collect()
        })
    }

    /// The samples on the relaxed surface.
    pub fn relaxed_points(&self) -> Vec<Vector3<f64>> {
        self.points(&self.nodes).expect("own nodes")
    }
}

/// Sub-rectangles along one pair of opposite edges of length `a` and `b`.
fn divisions(a: f64, b: f64, spacing_mm: f64) -> usize {
    ((a.max(b) / spacing_mm).ceil() as usize).max(1)
}

impl MgSolid {
    /// The faces labelled `label` of `grid`, sampled about `spacing_mm` apart (see the module
    /// documentation). `spacing_mm` must be finite and > 0 (checked by the caller's inputs).
    pub fn surface_sampling(
        &self,
        grid: &[Vec<f64>; 3],
        label: SurfaceLabel,
        spacing_mm: f64,
    ) -> SurfaceSampling {
        let faces: Vec<_> = self
            .labelled_faces(grid)
            .into_iter()
            .filter(|f| f.label == label)
            .collect();
        let keys = distinct_face_nodes(&faces);
        let index = |[i, j, k]: [usize; 3]| keys.binary_search(&[k, j, i]).expect("a face node");
        let mut samples = Vec::new();
        for face in &faces {
            let c = &face.corners;
            let corners = face.nodes.map(index);
            let n_s = divisions((c[1] - c[0]).norm(), (c[2] - c[3]).norm(), spacing_mm);
            let n_t = divisions((c[3] - c[0]).norm(), (c[2] - c[1]).norm(), spacing_mm);
            for q in 0..n_t {
                let t = (q as f64 + 0.5) / n_t as f64;
                for p in 0..n_s {
                    let s = (p as f64 + 0.5) / n_s as f64;
                    let weights = [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t];
                    samples.push((corners, weights));
                }
            }
        }
        let nodes = keys
            .into_iter()
            .map(|key| self.grid_point(grid, key))
            .collect();
        SurfaceSampling { nodes, samples }
    }
}
