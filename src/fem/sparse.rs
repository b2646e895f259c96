//! Sparse stiffness assembly on a fixed pattern and its factorisation (§4.3.3).
//!
//! The pattern of the free-dof stiffness `K_ff` is built once from the element connectivity
//! (faer `SymbolicSparseColMat::try_new_from_indices`, which also returns the argsort that sums
//! duplicate entries); each Newton iteration only refills the values in element order
//! (`SparseColMat::new_from_argsort`). The symbolic Cholesky factorisation (AMD ordering,
//! supernodal) is computed once and reused; when `K_ff` is not positive definite (near an
//! instability) the same symbolic structure serves a symmetric indefinite `LBLᵀ` factorisation
//! (Bunch–Kaufman pivoting within supernodes), and sparse LU is the last resort. Cholesky and
//! `LBLᵀ` run sequentially so that results are the same bytes for any thread count (on two cores
//! one thread was as fast as two); the LU fallback uses faer's global parallelism.
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};

/// Which factorisation solved the last system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorisation {
    /// Sparse Cholesky (positive definite).
    Llt,
    /// Symmetric indefinite `LBLᵀ` (fallback for an indefinite stiffness).
    Lblt,
    /// Sparse LU (last resort).
    Lu,
}

/// A fixed sparsity pattern with its argsort and reusable symbolic factorisations.
pub struct SparseSystem {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    cholesky: Option<SymbolicCholesky<usize>>,
    lu: Option<SymbolicLu<usize>>,
}

impl std::fmt::Debug for SparseSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "SparseSystem(n = {}, nnz = {})",
            self.n,
            self.symbolic.compute_nnz()
        )
    }
}

/// `K x` for a matrix stored in full (both triangles).
fn matvec(k: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; k.nrows()];
    let sym = k.symbolic();
    let (cp, ri, val) = (sym.col_ptr(), sym.row_idx(), k.val());
    for j in 0..k.ncols() {
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += val[p] * x[j];
        }
    }
    y
}

impl SparseSystem {
    /// Pattern from the (row, column) list, in the order values will be supplied.
    pub fn new(n: usize, entries: &[(usize, usize)]) -> Result<Self, String> {
        let pairs: Vec<Pair<usize, usize>> = entries
            .iter()
            .map(|&(row, col)| Pair { row, col })
            .collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .map_err(|e| format!("{e:?}"))?;
        Ok(SparseSystem {
            n,
            symbolic,
            argsort,
            cholesky: None,
            lu: None,
        })
    }

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Stored nonzeros of the assembled matrix.
    pub fn nnz(&self) -> usize {
        self.symbolic.compute_nnz()
    }

    /// The matrix for values given in the order of the pattern's entries.
    pub fn matrix(&self, values: &[f64]) -> Result<SparseColMat<usize, f64>, String> {
        SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, values)
            .map_err(|e| format!("{e:?}"))
    }

    /// Solves `K x = b` by Cholesky alone: `None` when `K` is not positive definite.
    pub fn solve_spd(&mut self, values: &[f64], rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        let k = self.matrix(values)?;
        self.solve_llt(&k, rhs)
    }

    /// Solves `K x = b` (Cholesky first, LU if `K` is not positive definite).
    pub fn solve(
        &mut self,
        values: &[f64],
        rhs: &[f64],
    ) -> Result<(Vec<f64>, Factorisation), String> {
        let k = self.matrix(values)?;
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        if let Some(out) = self.solve_llt(&k, rhs)? {
            return Ok((out, Factorisation::Llt));
        }
        if let Some(x) = self.solve_lblt(&k, rhs)? {
            return Ok((x, Factorisation::Lblt));
        }
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(k.symbolic()).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.lu.clone().expect("symbolic LU present");
        let lu = Lu::try_new_with_symbolic(sym, k.as_ref())
            .map_err(|e| format!("singular stiffness: {e:?}"))?;
        lu.solve_in_place_with_conj(Conj::No, x.as_mut());
        let out: Vec<f64> = (0..self.n).map(|i| x[(i, 0)]).collect();
        if out.iter().any(|v| !v.is_finite()) {
            return Err("singular stiffness: LU solution not finite".into());
        }
        Ok((out, Factorisation::Lu))
    }

    /// The symbolic Cholesky structure (AMD ordering), computed on first use.
    fn symbolic_cholesky(
        &mut self,
        k: &SparseColMat<usize, f64>,
    ) -> Result<&SymbolicCholesky<usize>, String> {
        if self.cholesky.is_none() {
            self.cholesky = Some(
                factorize_symbolic_cholesky(
                    k.symbolic(),
                    Side::Lower,
                    Default::default(),
                    Default::default(),
                )
                .map_err(|e| format!("{e:?}"))?,
            );
        }
        Ok(self.cholesky.as_ref().expect("symbolic Cholesky present"))
    }

    /// Cholesky solve, sequential (the same bytes for any thread count); `None` if `K` is not
    /// positive definite.
    fn solve_llt(
        &mut self,
        k: &SparseColMat<usize, f64>,
        rhs: &[f64],
    ) -> Result<Option<Vec<f64>>, String> {
        let n = self.n;
        let sym = self.symbolic_cholesky(k)?;
        let par = Par::Seq;
        let mut l_values = vec![0.0; sym.len_val()];
        let mut mem =
            MemBuffer::try_new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                .map_err(|e| format!("{e:?}"))?;
        let Ok(llt) = sym.factorize_numeric_llt(
            &mut l_values,
            k.as_ref(),
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        ) else {
            return Ok(None);
        };
        let mut x = Mat::from_fn(n, 1, |i, _| rhs[i]);
        let mut smem = MemBuffer::try_new(sym.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| format!("{e:?}"))?;
        llt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut smem));
        Ok(Some((0..n).map(|i| x[(i, 0)]).collect()))
    }

    /// Symmetric indefinite solve; `None` if the factors give a non-finite answer.
    fn solve_lblt(
        &mut self,
        k: &SparseColMat<usize, f64>,
        rhs: &[f64],
    ) -> Result<Option<Vec<f64>>, String> {
        let n = self.n;
        let sym = self.symbolic_cholesky(k)?;
        let par = Par::Seq;
        let mut l_values = vec![0.0; sym.len_val()];
        let mut subdiag = vec![0.0; n];
        let mut perm_fwd = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let mut mem = MemBuffer::try_new(
            sym.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|e| format!("{e:?}"))?;
        let lblt = sym.factorize_numeric_intranode_lblt(
            &mut l_values,
            &mut subdiag,
            &mut perm_fwd,
            &mut perm_inv,
            k.as_ref(),
            Side::Lower,
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        let mut x = Mat::from_fn(n, 1, |i, _| rhs[i]);
        let mut smem = MemBuffer::try_new(sym.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| format!("{e:?}"))?;
        lblt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut smem));
        let out: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        // Pivoting only within supernodes can lose accuracy: accept the answer only if its
        // relative residual is small.
        let kx = matvec(k, &out);
        let err: f64 = kx
            .iter()
            .zip(rhs)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let scale: f64 = rhs.iter().map(|b| b * b).sum::<f64>().sqrt();
        Ok(
            (out.iter().all(|v| v.is_finite()) && err <= 1e-8 * scale.max(f64::MIN_POSITIVE))
                .then_some(out),
        )
    }
}
