//! The global assembly of the element forces and stiffness (§4.3.3): every element is evaluated
//! in parallel into its own slots (forces, packed stiffness values), and the sums over elements
//! are then formed in element order, the same bytes on any thread count.
//!
//! - Internal forces: each node gathers the forces of its elements in ascending element order
//!   (the order a serial element loop adds them), in parallel over nodes.
//! - Stiffness: each element's entries of free rows and columns are written, in pattern order,
//!   into its own range of the value array (the `SparseSystem` sums them into the matrix); the
//!   diagonal of `K_ff` and the predictor `K_fp Δu_p` are added in element order.
//!
//! Where an element is inverted the first one in element order is reported.
use super::{Assembled, Dof, Elem, Failure, Problem};
use crate::fem::element::{evaluate_into, ElementResult, MAX_NODES};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// Where each element's results go, fixed with the mesh and the dof map.
pub(super) struct Layout {
    /// Element `e`'s forces are `forces[force_start[e]..force_start[e + 1]]` (3 per node).
    force_start: Vec<usize>,
    /// Element `e`'s stiffness entries of free rows × free columns, row by row, are
    /// `values[value_start[e]..value_start[e + 1]]` (the pattern's order).
    value_start: Vec<usize>,
    /// Node `n` is node `local` of element `element` for each `(element, local)` in
    /// `incidence[node_start[n]..node_start[n + 1]]`, in ascending element order.
    node_start: Vec<usize>,
    incidence: Vec<(u32, u8)>,
}

/// The free local dofs of an element's equations `eqs` (first `count` entries) and their count.
fn free_locals(eqs: &[Option<usize>]) -> ([usize; 3 * MAX_NODES], usize) {
    let mut free = [0usize; 3 * MAX_NODES];
    let mut m = 0;
    for (i, eq) in eqs.iter().enumerate() {
        if eq.is_some() {
            free[m] = i;
            m += 1;
        }
    }
    (free, m)
}

/// How an element's evaluation ended: with its predictor terms `(row, K_ij Δu_j)` in the order
/// they are added, or inverted (the Jacobian found).
enum Evaluated {
    Done(Vec<(usize, f64)>),
    Inverted(f64),
}

impl Layout {
    /// The layout of `elems` with the equations `eqs_of` gives each element.
    pub(super) fn new(
        elems: &[Elem],
        nodes: usize,
        eqs_of: impl Fn(&Elem) -> [Option<usize>; 3 * MAX_NODES],
    ) -> Self {
        let mut force_start = Vec::with_capacity(elems.len() + 1);
        let mut value_start = Vec::with_capacity(elems.len() + 1);
        let (mut f, mut v) = (0, 0);
        let mut count = vec![0usize; nodes + 1];
        for e in elems {
            force_start.push(f);
            value_start.push(v);
            f += 3 * e.nodes.len();
            let m = free_locals(&eqs_of(e)[..3 * e.nodes.len()]).1;
            v += m * m;
            for &n in &e.nodes {
                count[n + 1] += 1;
            }
        }
        force_start.push(f);
        value_start.push(v);
        for n in 0..nodes {
            count[n + 1] += count[n];
        }
        let node_start = count.clone();
        let mut incidence = vec![(0u32, 0u8); count[nodes]];
        for (ei, e) in elems.iter().enumerate() {
            for (a, &n) in e.nodes.iter().enumerate() {
                incidence[count[n]] = (ei as u32, a as u8);
                count[n] += 1;
            }
        }
        Layout {
            force_start,
            value_start,
            node_start,
            incidence,
        }
    }

    /// The number of element stiffness values (free × free entries of every element).
    pub(super) fn element_entries(&self) -> usize {
        *self.value_start.last().unwrap_or(&0)
    }
}

/// `data` cut at `starts` (`starts[0] = 0`, ascending, the last one `data.len()` or less) into
/// one slice per range.
fn split_at_starts<'a>(mut data: &'a mut [f64], starts: &[usize]) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(starts.len().saturating_sub(1));
    for w in starts.windows(2) {
        let (head, tail) = std::mem::take(&mut data).split_at_mut(w[1] - w[0]);
        out.push(head);
        data = tail;
    }
    out
}

impl Problem<'_> {
    /// Internal forces, stiffness values (pattern order, the `n_eq` diagonal shifts last, zero),
    /// the diagonal of `K_ff`, the predictor `K_fp Δu_p` (with `du_p`) and the element stresses
    /// at the displacements `u` and time `t`; without the stiffness (no values, zero diagonal,
    /// no predictor, no material tangents) unless `with_stiffness`: a residual evaluation.
    pub(super) fn assemble_with(
        &self,
        u: &[f64],
        du_p: Option<&[f64]>,
        t: f64,
        with_stiffness: bool,
    ) -> Result<Assembled, Failure> {
        let model = self.model;
        let layout = &self.layout;
        let cv = model.curve_values(t);
        let acts: Vec<f64> = self.materials.iter().map(|m| m.activation(&cv)).collect();
        let ne = self.elems.len();
        let mut forces = vec![0.0; layout.force_start[ne]];
        let mut values = if with_stiffness {
            vec![0.0; layout.element_entries() + self.n_eq]
        } else {
            Vec::new()
        };
        let force_slots = split_at_starts(&mut forces, &layout.force_start);
        let value_slots = if with_stiffness {
            split_at_starts(&mut values, &layout.value_start)
        } else {
            (0..ne).map(|_| <&mut [f64]>::default()).collect()
        };
        let mut stress = vec![Matrix3::zeros(); ne];
        let mut deformation = vec![Matrix3::zeros(); ne];
        let mut jacobians = vec![0.0; ne];
        let slots = (
            self.elems.par_iter(),
            force_slots,
            value_slots,
            stress.par_iter_mut(),
            deformation.par_iter_mut(),
            jacobians.par_iter_mut(),
        );
        let evaluated: Vec<Evaluated> = slots
            .into_par_iter()
            .map_init(ElementResult::empty, |r, (e, force, packed, s, f, j)| {
                let n = e.nodes.len();
                let (xref, xcur) = self.element_positions(e, u);
                if let Err(inv) = evaluate_into(
                    e.kind,
                    &self.materials[e.material],
                    &xref[..n],
                    &xcur[..n],
                    &e.fibre,
                    acts[e.material],
                    with_stiffness,
                    self.rounding,
                    r,
                ) {
                    return Evaluated::Inverted(inv.j);
                }
                force.copy_from_slice(r.force.as_slice());
                (*s, *f, *j) = (r.stress, r.f, r.j);
                let mut predictor = Vec::new();
                if with_stiffness {
                    let eqs = self.element_eqs(e);
                    let eqs = &eqs[..3 * n];
                    let (free, m) = free_locals(eqs);
                    for (pi, &i) in free[..m].iter().enumerate() {
                        for (pj, &j) in free[..m].iter().enumerate() {
                            packed[pi * m + pj] = r.stiffness[(i, j)];
                        }
                    }
                    let prescribed = |j: usize| {
                        matches!(self.dofs[3 * e.nodes[j / 3] + j % 3], Dof::Prescribed(_))
                    };
                    if let Some(dp) = du_p.filter(|_| (0..3 * n).any(prescribed)) {
                        for &i in &free[..m] {
                            let row = eqs[i].expect("a free local dof has an equation");
                            for j in (0..3 * n).filter(|&j| prescribed(j)) {
                                let gd = 3 * e.nodes[j / 3] + j % 3;
                                predictor.push((row, r.stiffness[(i, j)] * dp[gd]));
                            }
                        }
                    }
                }
                Evaluated::Done(predictor)
            })
            .collect();
        for (index, ev) in evaluated.iter().enumerate() {
            if let Evaluated::Inverted(j) = ev {
                return Err(Failure::Inverted(*j, Some(index)));
            }
        }

        let mut f_int = vec![0.0; 3 * model.nodes.len()];
        f_int.par_chunks_mut(3).enumerate().for_each(|(n, f)| {
            let around = &layout.incidence[layout.node_start[n]..layout.node_start[n + 1]];
            for &(e, a) in around {
                let start = layout.force_start[e as usize] + 3 * a as usize;
                for d in 0..3 {
                    f[d] += forces[start + d];
                }
            }
        });
        let mut diag = vec![0.0; self.n_eq];
        let mut predictor = vec![0.0; self.n_eq];
        if with_stiffness {
            for (ei, e) in self.elems.iter().enumerate() {
                let eqs = self.element_eqs(e);
                let (free, m) = free_locals(&eqs[..3 * e.nodes.len()]);
                let packed = &values[layout.value_start[ei]..layout.value_start[ei + 1]];
                for (pi, &i) in free[..m].iter().enumerate() {
                    let row = eqs[i].expect("a free local dof has an equation");
                    for (pj, &j) in free[..m].iter().enumerate() {
                        if eqs[j] == Some(row) {
                            diag[row] += packed[pi * m + pj];
                        }
                    }
                }
            }
            for ev in &evaluated {
                if let Evaluated::Done(terms) = ev {
                    for &(row, term) in terms {
                        predictor[row] += term;
                    }
                }
            }
        }
        Ok(Assembled {
            values,
            diag,
            f_int,
            predictor,
            stress,
            deformation,
            j: jacobians,
        })
    }

    /// The current and reference positions of the nodes of `e` at the displacements `u`, on the
    /// stack (the first `nodes` entries): `(reference, current)`.
    pub(super) fn element_positions(
        &self,
        e: &Elem,
        u: &[f64],
    ) -> ([Vector3<f64>; MAX_NODES], [Vector3<f64>; MAX_NODES]) {
        let mut xref = [Vector3::zeros(); MAX_NODES];
        let mut xcur = [Vector3::zeros(); MAX_NODES];
        for (a, &n) in e.nodes.iter().enumerate() {
            xref[a] = self.model.nodes[n];
            xcur[a] = xref[a] + Vector3::new(u[3 * n], u[3 * n + 1], u[3 * n + 2]);
        }
        (xref, xcur)
    }
}
