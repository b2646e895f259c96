//! Carrying points with the mesh: locate a reference point in its element and interpolate the
//! displacement there (§4.3.4, deformed fascicles from the FE solution).
//!
//! A point `X` lies in element `e` at natural coordinates `ξ` when `X = Σ_a N_a(ξ) X_a`: for TET4
//! `ξ = J₀⁻¹ (X − X_0)` with `J₀ = [X_1−X_0, X_2−X_0, X_3−X_0]` (inside when `ξ_i ≥ 0`,
//! `Σ ξ_i ≤ 1`); for HEX8 by Newton iterations on the trilinear map from `ξ = 0` (inside when
//! `|ξ_i| ≤ 1`), both with a tolerance of 1e-9. Its displacement is `u(X) = Σ_a N_a(ξ) u_a`. The
//! elements are binned by bounding box on a uniform grid; among elements containing a point
//! (on shared faces) the lowest global index wins, so the result is deterministic.
use super::element::shape_functions;
use super::model::{ElementKind, Model};
use super::solver::StepResult;
use nalgebra::{Matrix3, Vector3};

/// An element and the natural coordinates of a point in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    /// Global element index (blocks in order).
    pub element: usize,
    /// Natural coordinates ξ.
    pub xi: Vector3<f64>,
}

/// Uniform-grid bins of element bounding boxes for point location.
#[derive(Debug, Clone)]
pub struct PointLocator {
    elems: Vec<(ElementKind, Vec<usize>)>,
    lo: Vector3<f64>,
    cell: Vector3<f64>,
    dims: [usize; 3],
    bins: Vec<Vec<usize>>,
}

const TOL: f64 = 1e-9;

impl PointLocator {
    /// Bins the model's elements (reference configuration).
    pub fn new(model: &Model) -> Self {
        let elems: Vec<(ElementKind, Vec<usize>)> = model
            .blocks
            .iter()
            .flat_map(|b| b.connectivity.iter().map(move |c| (b.kind, c.clone())))
            .collect();
        Self::of_cells(&model.nodes, elems)
    }

    /// Bins the cells `(kind, nodes)` over `nodes` (global element index: the cells' order).
    pub fn of_cells(nodes: &[Vector3<f64>], elems: Vec<(ElementKind, Vec<usize>)>) -> Self {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in nodes {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        if nodes.is_empty() {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let per_axis = ((elems.len().max(1) as f64).cbrt().ceil() as usize).max(1);
        let span = (hi - lo).map(|v| v.max(1e-12));
        let dims = [per_axis; 3];
        let cell = span / per_axis as f64;
        let mut loc = PointLocator {
            elems,
            lo,
            cell,
            dims,
            bins: vec![Vec::new(); per_axis.pow(3)],
        };
        for e in 0..loc.elems.len() {
            let (mut a, mut b) = (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            );
            for &n in &loc.elems[e].1 {
                a = a.inf(&nodes[n]);
                b = b.sup(&nodes[n]);
            }
            let (ia, ib) = (loc.bin_of(&a), loc.bin_of(&b));
            for k in ia[2]..=ib[2] {
                for j in ia[1]..=ib[1] {
                    for i in ia[0]..=ib[0] {
                        let idx = loc.index([i, j, k]);
                        loc.bins[idx].push(e);
                    }
                }
            }
        }
        loc
    }

    fn bin_of(&self, x: &Vector3<f64>) -> [usize; 3] {
        let mut b = [0; 3];
        for d in 0..3 {
            let f = ((x[d] - self.lo[d]) / self.cell[d]).floor();
            b[d] = (f.max(0.0) as usize).min(self.dims[d] - 1);
        }
        b
    }

    fn index(&self, b: [usize; 3]) -> usize {
        b[0] + self.dims[0] * (b[1] + self.dims[1] * b[2])
    }

    /// The element containing reference point `x`, or `None` outside the mesh.
    pub fn locate(&self, model: &Model, x: &Vector3<f64>) -> Option<Location> {
        self.locate_in(&model.nodes, x)
    }

    /// The cell containing `x` among those binned over `nodes`, or `None` outside the mesh.
    pub fn locate_in(&self, nodes: &[Vector3<f64>], x: &Vector3<f64>) -> Option<Location> {
        let bin = &self.bins[self.index(self.bin_of(x))];
        bin.iter().find_map(|&e| {
            let (kind, cell) = &self.elems[e];
            let xs: Vec<Vector3<f64>> = cell.iter().map(|&n| nodes[n]).collect();
            natural_coordinates(*kind, &xs, x).map(|xi| Location { element: e, xi })
        })
    }

    /// Displacement of a located point in a solved step.
    pub fn displacement(&self, loc: &Location, step: &StepResult) -> Vector3<f64> {
        self.interpolate(loc, &step.displacements)
    }

    /// The nodal vectors `values` interpolated at a located point, `Σ_a N_a(ξ) v_a`.
    pub fn interpolate(&self, loc: &Location, values: &[Vector3<f64>]) -> Vector3<f64> {
        let (kind, nodes) = &self.elems[loc.element];
        shape_functions(*kind, &loc.xi)
            .iter()
            .zip(nodes)
            .map(|(n, &a)| values[a] * *n)
            .sum()
    }

    /// The points carried by the nodal displacements `u`: each located point moves by `u` at its
    /// location, an unlocated one with its nearest located predecessor (none: it stays), the rule
    /// chapter 4 carries its tracts and aponeurosis samples by.
    pub fn carry(
        &self,
        points: &[Vector3<f64>],
        locations: &[Option<Location>],
        u: &[Vector3<f64>],
    ) -> Vec<Vector3<f64>> {
        let mut last = Vector3::zeros();
        points
            .iter()
            .zip(locations)
            .map(|(p, l)| {
                if let Some(l) = l {
                    last = self.interpolate(l, u);
                }
                p + last
            })
            .collect()
    }

    /// Deformed position of reference point `x` in a solved step, `None` outside the mesh.
    pub fn deformed_position(
        &self,
        model: &Model,
        step: &StepResult,
        x: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        self.locate(model, x)
            .map(|l| x + self.displacement(&l, step))
    }
}

/// Natural coordinates of `x` in the element with nodes `xs`, if inside.
pub fn natural_coordinates(
    kind: ElementKind,
    xs: &[Vector3<f64>],
    x: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    match kind {
        ElementKind::Tet4 => {
            let j = Matrix3::from_columns(&[xs[1] - xs[0], xs[2] - xs[0], xs[3] - xs[0]]);
            let xi = j.try_inverse()? * (x - xs[0]);
            (xi.min() >= -TOL && xi.sum() <= 1.0 + TOL).then_some(xi)
        }
        ElementKind::Hex8 => {
            let mut xi = Vector3::zeros();
            for _ in 0..30 {
                let n = shape_functions(kind, &xi);
                let r: Vector3<f64> =
                    xs.iter().zip(&n).map(|(p, w)| p * *w).sum::<Vector3<f64>>() - x;
                let grads = hex_gradients(&xi);
                let mut j = Matrix3::zeros();
                for a in 0..8 {
                    j += xs[a] * grads[a].transpose();
                }
                let step = j.try_inverse()? * r;
                xi -= step;
                if step.norm() < 1e-13 {
                    break;
                }
                if xi.amax() > 3.0 {
                    return None;
                }
            }
            (xi.amax() <= 1.0 + TOL).then_some(xi)
        }
    }
}

fn hex_gradients(xi: &Vector3<f64>) -> [Vector3<f64>; 8] {
    const S: [[f64; 3]; 8] = super::element::HEX8_CORNER_SIGNS;
    S.map(|s| {
        let f = |d: usize| 1.0 + s[d] * xi[d];
        Vector3::new(
            0.125 * s[0] * f(1) * f(2),
            0.125 * s[1] * f(0) * f(2),
            0.125 * s[2] * f(0) * f(1),
        )
    })
}
