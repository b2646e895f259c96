//! Sparse stiffness assembly on a fixed pattern and its factorisation (§4.3.3).
//!
//! The pattern of the free-dof stiffness `K_ff` is built once from the element connectivity
//! (faer `SymbolicSparseColMat::try_new_from_indices`, which also returns the argsort that sums
//! duplicate entries); each Newton iteration only refills the values in element order
//! (`SparseColMat::new_from_argsort`). The symbolic Cholesky factorisation (AMD ordering,
//! supernodal) is computed once and reused; when `K_ff` is not positive definite (near an
//! instability) the solve falls back to sparse LU with its own reused symbolic factorisation.
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Side};

/// Which factorisation solved the last system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorisation {
    /// Sparse Cholesky (positive definite).
    Llt,
    /// Sparse LU (fallback for an indefinite stiffness).
    Lu,
}

/// A fixed sparsity pattern with its argsort and reusable symbolic factorisations.
pub struct SparseSystem {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    llt: Option<SymbolicLlt<usize>>,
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
            llt: None,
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

    /// Solves `K x = b` (Cholesky first, LU if `K` is not positive definite).
    pub fn solve(
        &mut self,
        values: &[f64],
        rhs: &[f64],
    ) -> Result<(Vec<f64>, Factorisation), String> {
        let k = self.matrix(values)?;
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        if self.llt.is_none() {
            self.llt = Some(
                SymbolicLlt::try_new(k.symbolic(), Side::Lower).map_err(|e| format!("{e:?}"))?,
            );
        }
        let sym = self.llt.clone().expect("symbolic Cholesky present");
        if let Ok(llt) = Llt::try_new_with_symbolic(sym, k.as_ref(), Side::Lower) {
            llt.solve_in_place_with_conj(Conj::No, x.as_mut());
            return Ok(((0..self.n).map(|i| x[(i, 0)]).collect(), Factorisation::Llt));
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
}
