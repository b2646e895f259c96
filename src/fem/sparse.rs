//! Sparse stiffness assembly on a fixed pattern and its factorisation (§4.3.3).
//!
//! The pattern of the free-dof stiffness `K_ff` is built once from the element connectivity
//! (faer `SymbolicSparseColMat::try_new_from_indices`, which also returns the argsort that sums
//! duplicate entries); each Newton iteration only refills the values in element order
//! (`SparseColMat::new_from_argsort`; its summation order is kept because the solves near an
//! instability are sensitive to the last bits of the stiffness). The symbolic Cholesky
//! factorisation (AMD ordering, supernodal) and the numeric workspace (factor values, scratch
//! memory) are allocated once and reused; when `K_ff` is not positive definite (near an
//! instability) the same symbolic structure serves a symmetric indefinite `LBLᵀ` factorisation
//! (Bunch–Kaufman pivoting within supernodes), and sparse LU is the last resort. Cholesky and
//! `LBLᵀ` run sequentially so that results are the same bytes for any thread count (on two cores
//! one thread was as fast as two); the LU fallback uses faer's global parallelism.
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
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

/// Numeric storage of the Cholesky / `LBLᵀ` factors, reused by every factorisation.
struct Workspace {
    l_values: Vec<f64>,
    subdiag: Vec<f64>,
    perm_fwd: Vec<usize>,
    perm_inv: Vec<usize>,
    scratch: MemBuffer,
}

/// A fixed sparsity pattern with its argsort, the matrix refilled on it, and reusable
/// factorisations with their numeric workspace.
pub struct SparseSystem {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    /// Entries of the pattern list (values are supplied in their order).
    entries: usize,
    /// The assembled matrix (both triangles), rebuilt by [`SparseSystem::fill`].
    matrix: SparseColMat<usize, f64>,
    cholesky: Option<SymbolicCholesky<usize>>,
    work: Option<Workspace>,
    lu: Option<SymbolicLu<usize>>,
}

impl std::fmt::Debug for SparseSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SparseSystem(n = {}, nnz = {})", self.n, self.nnz())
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
        let zeros = vec![0.0; entries.len()];
        let matrix = SparseColMat::new_from_argsort(symbolic.clone(), &argsort, &zeros)
            .map_err(|e| format!("{e:?}"))?;
        Ok(SparseSystem {
            n,
            symbolic,
            argsort,
            entries: entries.len(),
            matrix,
            cholesky: None,
            work: None,
            lu: None,
        })
    }

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Stored nonzeros of the assembled matrix.
    pub fn nnz(&self) -> usize {
        self.matrix.symbolic().compute_nnz()
    }

    /// Sums the values, given in the order of the pattern's entries, into the matrix.
    fn fill(&mut self, values: &[f64]) -> Result<(), String> {
        if values.len() != self.entries {
            return Err(format!(
                "{} stiffness values for {} pattern entries",
                values.len(),
                self.entries
            ));
        }
        self.matrix = SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, values)
            .map_err(|e| format!("{e:?}"))?;
        Ok(())
    }

    /// Solves `K x = b` by Cholesky alone: `None` when `K` is not positive definite.
    pub fn solve_spd(&mut self, values: &[f64], rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        self.fill(values)?;
        self.solve_llt(rhs)
    }

    /// Solves `K x = b` (Cholesky first, LU if `K` is not positive definite).
    pub fn solve(
        &mut self,
        values: &[f64],
        rhs: &[f64],
    ) -> Result<(Vec<f64>, Factorisation), String> {
        self.fill(values)?;
        if let Some(out) = self.solve_llt(rhs)? {
            return Ok((out, Factorisation::Llt));
        }
        if let Some(x) = self.solve_lblt(rhs)? {
            return Ok((x, Factorisation::Lblt));
        }
        let k = &self.matrix;
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(k.symbolic()).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.lu.clone().expect("symbolic LU present");
        let lu = Lu::try_new_with_symbolic(sym, k.as_ref())
            .map_err(|e| format!("singular stiffness: {e:?}"))?;
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        lu.solve_in_place_with_conj(Conj::No, x.as_mut());
        let out: Vec<f64> = (0..self.n).map(|i| x[(i, 0)]).collect();
        if out.iter().any(|v| !v.is_finite()) {
            return Err("singular stiffness: LU solution not finite".into());
        }
        Ok((out, Factorisation::Lu))
    }

    /// The symbolic Cholesky structure (AMD ordering) and the numeric workspace, on first use.
    fn prepare(&mut self) -> Result<(), String> {
        if self.cholesky.is_none() {
            let sym = factorize_symbolic_cholesky(
                self.matrix.symbolic(),
                Side::Lower,
                Default::default(),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
            let par = Par::Seq;
            let req = StackReq::any_of(&[
                sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
                sym.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default()),
                sym.solve_in_place_scratch::<f64>(1, par),
            ]);
            self.work = Some(Workspace {
                l_values: vec![0.0; sym.len_val()],
                subdiag: vec![0.0; self.n],
                perm_fwd: vec![0; self.n],
                perm_inv: vec![0; self.n],
                scratch: MemBuffer::try_new(req).map_err(|e| format!("{e:?}"))?,
            });
            self.cholesky = Some(sym);
        }
        Ok(())
    }

    /// Cholesky solve, sequential (the same bytes for any thread count); `None` if `K` is not
    /// positive definite.
    fn solve_llt(&mut self, rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        self.prepare()?;
        let (sym, work) = match (&self.cholesky, &mut self.work) {
            (Some(s), Some(w)) => (s, w),
            _ => unreachable!("prepared above"),
        };
        let par = Par::Seq;
        let Ok(llt) = sym.factorize_numeric_llt(
            &mut work.l_values,
            self.matrix.as_ref(),
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut work.scratch),
            Default::default(),
        ) else {
            return Ok(None);
        };
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        llt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut work.scratch));
        Ok(Some((0..self.n).map(|i| x[(i, 0)]).collect()))
    }

    /// Symmetric indefinite solve; `None` if the factors give a non-finite answer.
    fn solve_lblt(&mut self, rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        self.prepare()?;
        let (sym, work) = match (&self.cholesky, &mut self.work) {
            (Some(s), Some(w)) => (s, w),
            _ => unreachable!("prepared above"),
        };
        let par = Par::Seq;
        let lblt = sym.factorize_numeric_intranode_lblt(
            &mut work.l_values,
            &mut work.subdiag,
            &mut work.perm_fwd,
            &mut work.perm_inv,
            self.matrix.as_ref(),
            Side::Lower,
            par,
            MemStack::new(&mut work.scratch),
            Default::default(),
        );
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        lblt.solve_in_place_with_conj(Conj::No, x.as_mut(), par, MemStack::new(&mut work.scratch));
        let out: Vec<f64> = (0..self.n).map(|i| x[(i, 0)]).collect();
        // Pivoting only within supernodes can lose accuracy: accept the answer only if its
        // relative residual is small.
        let kx = matvec(&self.matrix, &out);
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
