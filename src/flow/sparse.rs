//! A symmetric sparse matrix in compressed-row form and the Jacobi-preconditioned conjugate
//! gradient method (Hestenes and Stiefel 1952), written out so that every reduction runs in a fixed,
//! sequential order and the result is the same bytes on every run and thread count.
//!
//! For `A x = b` with `A` symmetric positive definite and `M = diag(A)`:
//! `r₀ = b − A x₀`, `z₀ = M⁻¹ r₀`, `p₀ = z₀`; then `α = (r·z)/(p·A p)`, `x += α p`, `r −= α A p`,
//! `z = M⁻¹ r`, `β = (r·z)_new/(r·z)_old`, `p = z + β p`, until `|r| ≤ tol·|b|`.
//! Rows listed in `fixed` are held at their initial values (Dirichlet unknowns): their residual and
//! search-direction entries are kept zero.

/// Compressed sparse rows with sorted column indices.
#[derive(Debug, Clone, PartialEq)]
pub struct CsrMatrix {
    pub row_start: Vec<usize>,
    pub col: Vec<usize>,
    pub val: Vec<f64>,
}

impl CsrMatrix {
    /// The sparsity pattern of the node-coupling graph of `elements` over `n` nodes (each element
    /// couples all its nodes), with zero values.
    pub fn pattern<const K: usize>(n: usize, elements: &[[usize; K]]) -> CsrMatrix {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
        for e in elements {
            for &a in e {
                rows[a].extend_from_slice(e);
            }
        }
        let mut row_start = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        row_start.push(0);
        for row in &mut rows {
            row.sort_unstable();
            row.dedup();
            col.extend_from_slice(row);
            row_start.push(col.len());
        }
        let val = vec![0.0; col.len()];
        CsrMatrix {
            row_start,
            col,
            val,
        }
    }

    /// Number of rows.
    pub fn n(&self) -> usize {
        self.row_start.len() - 1
    }

    /// Adds `v` to entry `(i, j)`, which must be in the pattern (a missing entry is a logic error
    /// of the caller's assembly and is ignored in release builds).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let row = &self.col[self.row_start[i]..self.row_start[i + 1]];
        if let Ok(k) = row.binary_search(&j) {
            self.val[self.row_start[i] + k] += v;
        } else {
            debug_assert!(false, "entry ({i}, {j}) not in the pattern");
        }
    }

    /// Diagonal entries.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n())
            .map(|i| {
                let row = &self.col[self.row_start[i]..self.row_start[i + 1]];
                row.binary_search(&i)
                    .map(|k| self.val[self.row_start[i] + k])
                    .unwrap_or(0.0)
            })
            .collect()
    }

    /// `y = A x`.
    pub fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let range = self.row_start[i]..self.row_start[i + 1];
            *yi = self.col[range.clone()]
                .iter()
                .zip(&self.val[range])
                .map(|(&j, &a)| a * x[j])
                .sum();
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Outcome of a conjugate-gradient solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgReport {
    pub iterations: usize,
    pub relative_residual: f64,
    pub converged: bool,
}

/// Solves `A x = b` for the rows not in `fixed` (see the module documentation), starting from `x`,
/// to `|r| ≤ rel_tol |b|` (on the recursively updated residual) or `max_iterations`; the report
/// gives the true residual `|b − A x|/|b|` of the result. `b` must be zero on fixed rows.
pub fn conjugate_gradient(
    a: &CsrMatrix,
    b: &[f64],
    fixed: &[bool],
    x: &mut [f64],
    rel_tol: f64,
    max_iterations: usize,
) -> CgReport {
    let n = a.n();
    let inv_diag: Vec<f64> = a
        .diagonal()
        .iter()
        .zip(fixed)
        .map(|(&d, &f)| if f || d <= 0.0 { 0.0 } else { 1.0 / d })
        .collect();
    let mask = |v: &mut [f64]| {
        v.iter_mut()
            .zip(fixed)
            .filter(|(_, &f)| f)
            .for_each(|(vi, _)| *vi = 0.0)
    };
    let mut ax = vec![0.0; n];
    // Only the free part of x takes part: A x with the fixed part zeroed.
    let mut x_free: Vec<f64> = x
        .iter()
        .zip(fixed)
        .map(|(&v, &f)| if f { 0.0 } else { v })
        .collect();
    a.mul_into(&x_free, &mut ax);
    let mut r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
    mask(&mut r);
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.iter_mut()
            .zip(fixed)
            .filter(|(_, &f)| !f)
            .for_each(|(xi, _)| *xi = 0.0);
        return CgReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    let mut z: Vec<f64> = r.iter().zip(&inv_diag).map(|(ri, di)| ri * di).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; n];
    let mut residual = dot(&r, &r).sqrt() / b_norm;
    let mut iterations = 0;
    while residual > rel_tol && iterations < max_iterations {
        a.mul_into(&p, &mut ap);
        mask(&mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            break;
        }
        let alpha = rz / pap;
        for i in 0..n {
            x_free[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
            z[i] = r[i] * inv_diag[i];
        }
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
        iterations += 1;
        residual = dot(&r, &r).sqrt() / b_norm;
    }
    let converged = residual <= rel_tol;
    // Report the true residual of the returned iterate, not the recursively updated one.
    a.mul_into(&x_free, &mut ax);
    let mut true_r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
    mask(&mut true_r);
    for i in 0..n {
        if !fixed[i] {
            x[i] = x_free[i];
        }
    }
    CgReport {
        iterations,
        relative_residual: dot(&true_r, &true_r).sqrt() / b_norm,
        converged,
    }
}
