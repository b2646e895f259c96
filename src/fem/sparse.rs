//! Sparse stiffness assembly on a fixed pattern and its factorisation (§4.3.3).
//!
//! The pattern of the free-dof stiffness `K_ff` is built once from the element connectivity
//! (faer `SymbolicSparseColMat::try_new_from_indices`); each Newton iteration only refills the
//! values, given in element order, in place: every stored entry is the sum of its element
//! contributions in the order faer's `SparseColMat::new_from_argsort` sums them (the order of
//! faer's argsort, rebuilt here by the same steps, [`summation_order`], and checked against faer
//! by a unit test), because the solves near an instability are sensitive to the last bits of the
//! stiffness. Summing in place keeps two `u32` index arrays instead of faer's argsort and a fresh
//! matrix (pattern and values) per refill. The symbolic Cholesky
//! factorisation (AMD ordering, supernodal) and the numeric workspace (factor values, scratch
//! memory) are allocated once and reused; when `K_ff` is not positive definite (near an
//! instability) the same symbolic structure serves a symmetric indefinite `LBLᵀ` factorisation
//! (Bunch–Kaufman pivoting within supernodes), and sparse LU is the last resort; a matrix
//! expected to be indefinite is given to `LBLᵀ` first, whose inertia says whether Cholesky
//! could succeed (`SparseSystem::solve_with`). An AMD ordering measured against a level-set
//! nested dissection on chapter 4's stiffness (12,510 dofs): 5.0 M factor entries and 85 ms per
//! Cholesky against 6.3-7.2 M and 106-126 ms, so AMD stays. Cholesky and
//! `LBLᵀ` run sequentially so that results are the same bytes for any thread count (on two cores
//! one thread was as fast as two); the LU fallback uses faer's global parallelism.
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::SolveCore;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, IntranodeLbltRef, LdltRef, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use rayon::prelude::*;

/// Which factorisation solved the last system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorisation {
    /// Sparse Cholesky (positive definite).
    Llt,
    /// Symmetric indefinite `LBLᵀ` (fallback for an indefinite stiffness).
    Lblt,
    /// Sparse LU (last resort).
    Lu,
    /// `LDLᵀ` without pivoting, as FEBio's skyline solver factorises (positive definite or not).
    Ldlt,
}

/// Numeric storage of the Cholesky / `LBLᵀ` factors, reused by every factorisation.
struct Workspace {
    l_values: Vec<f64>,
    subdiag: Vec<f64>,
    perm_fwd: Vec<usize>,
    perm_inv: Vec<usize>,
    scratch: MemBuffer,
}

/// What a factorisation works on: the symbolic structure, the numeric workspace, the matrix.
type FactorParts<'a> = (
    &'a SymbolicCholesky<usize>,
    &'a mut Workspace,
    SparseColMatRef<'a, usize, f64>,
);

/// A fixed sparsity pattern with its argsort, the matrix refilled on it, and reusable
/// factorisations with their numeric workspace.
pub struct SparseSystem {
    n: usize,
    /// Pattern entries (indices into the values) in summation order, stored entry by stored
    /// entry: those of stored entry `s` are `order[starts[s]..starts[s + 1]]`.
    order: Vec<u32>,
    starts: Vec<u32>,
    /// Entries of the pattern list (values are supplied in their order).
    entries: usize,
    /// The assembled matrix (both triangles), rebuilt by [`SparseSystem::fill`].
    matrix: SparseColMat<usize, f64>,
    cholesky: Option<SymbolicCholesky<usize>>,
    work: Option<Workspace>,
    lu: Option<SymbolicLu<usize>>,
    /// The workspace holds the unmodified `LBLᵀ` factors of `matrix`.
    lblt_held: bool,
    /// The factors of the last successful solve, for [`SparseSystem::back_solve`].
    held: Held,
}

/// Which factors of the matrix last filled the system holds.
enum Held {
    None,
    Llt,
    Lblt,
    Ldlt,
    Lu(Box<Lu<usize, f64>>),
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

/// `rhs` as a column, solved in place by `solve`, back as a vector.
fn solve_column(rhs: &[f64], solve: impl FnOnce(faer::MatMut<'_, f64>)) -> Vec<f64> {
    let mut x = Mat::from_fn(rhs.len(), 1, |i, _| rhs[i]);
    solve(x.as_mut());
    (0..rhs.len()).map(|i| x[(i, 0)]).collect()
}

/// The order in which faer's `SparseColMat::new_from_argsort` sums the values of the pattern
/// `entries` (faer 0.24 `try_new_from_indices`: a counting sort by column in entry order, then
/// each column's entries sorted by `(row, column)` with the standard library's unstable sort on
/// `usize` indices, duplicates summed in the resulting order), as the entry indices stored entry
/// by stored entry and where each stored entry's run starts (one more start than stored entries).
fn summation_order(n: usize, entries: &[(usize, usize)]) -> Result<(Vec<u32>, Vec<u32>), String> {
    if entries.len() >= u32::MAX as usize {
        return Err(format!(
            "{} stiffness entries: more than 2³² − 1",
            entries.len()
        ));
    }
    let mut offsets = vec![0usize; n + 1];
    for &(r, c) in entries {
        if r >= n || c >= n {
            return Err(format!("entry ({r}, {c}) outside a {n} × {n} matrix"));
        }
        offsets[c + 1] += 1;
    }
    let mut total = 0;
    for o in offsets.iter_mut() {
        let count = *o;
        *o = total;
        total += count;
    }
    let mut sorted = vec![0usize; entries.len()];
    for (i, &(_, c)) in entries.iter().enumerate() {
        sorted[offsets[c + 1]] = i;
        offsets[c + 1] += 1;
    }
    for w in offsets.windows(2) {
        sorted[w[0]..w[1]].sort_unstable_by_key(|&i| entries[i]);
    }
    let mut starts = Vec::new();
    let mut prev = None;
    for (k, &i) in sorted.iter().enumerate() {
        if prev != Some(entries[i]) {
            starts.push(k as u32);
        }
        prev = Some(entries[i]);
    }
    starts.push(sorted.len() as u32);
    Ok((sorted.into_iter().map(|i| i as u32).collect(), starts))
}

impl SparseSystem {
    /// Pattern from the (row, column) list, in the order values will be supplied. The stored
    /// pattern (one entry per distinct position, columns ascending, rows ascending within a
    /// column: faer's) is built from the summation order itself, so that setting it up holds no
    /// more than the entry list and that order (on the TET4 slab the faer route's pairs, argsort
    /// and zero values were the run's peak memory).
    pub fn new(n: usize, entries: &[(usize, usize)]) -> Result<Self, String> {
        let (order, starts) = summation_order(n, entries)?;
        let stored = starts.len() - 1;
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(stored);
        for &start in &starts[..stored] {
            let (r, c) = entries[order[start as usize] as usize];
            col_ptr[c + 1] += 1;
            row_idx.push(r);
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let matrix = SparseColMat::new(symbolic, vec![0.0; stored]);
        Ok(SparseSystem {
            n,
            order,
            starts,
            entries: entries.len(),
            matrix,
            cholesky: None,
            work: None,
            lu: None,
            lblt_held: false,
            held: Held::None,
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

    /// Sums the values, given in the order of the pattern's entries, into the matrix (for the
    /// `*_filled` solves; it forgets any factors held).
    pub fn fill_values(&mut self, values: &[f64]) -> Result<(), String> {
        self.fill(values)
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
        // Each stored entry is its own sum: in parallel, the same bytes on any thread count.
        let (order, starts) = (&self.order, &self.starts);
        self.matrix
            .val_mut()
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(s, v)| {
                let (a, b) = (starts[s] as usize, starts[s + 1] as usize);
                let mut sum = values[order[a] as usize];
                for &k in &order[a + 1..b] {
                    sum += values[k as usize];
                }
                *v = sum;
            });
        self.lblt_held = false;
        self.held = Held::None;
        Ok(())
    }

    /// Solves `K x = b` by Cholesky alone: `None` when `K` is not positive definite.
    pub fn solve_spd(&mut self, values: &[f64], rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        self.fill(values)?;
        self.solve_llt(rhs)
    }

    /// Solves `K x = b`, for the matrix [`SparseSystem::fill_values`] last filled (so that a
    /// caller can free the element values before the factorisation's own memory is taken), by
    /// `LDLᵀ` without pivoting (FEBio's skyline solver factorises so, with the same cost as
    /// Cholesky whether or not `K` is positive definite): the answer and the number of negative
    /// pivots (by Sylvester's law of inertia, `K`'s negative eigenvalues), or `None` at a zero
    /// pivot, a non-finite answer, or a relative residual above 1e-8 (no pivoting can lose
    /// accuracy on an indefinite matrix).
    pub fn solve_ldlt_filled(&mut self, rhs: &[f64]) -> Result<Option<(Vec<f64>, usize)>, String> {
        let (sym, work, matrix) = self.factor_parts()?;
        let par = Par::Seq;
        // (`fill` forgot the held factors: a failure below leaves none.)
        let Ok(ldlt) = sym.factorize_numeric_ldlt(
            &mut work.l_values,
            matrix,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut work.scratch),
            Default::default(),
        ) else {
            return Ok(None);
        };
        let out = solve_column(rhs, |x| {
            ldlt.solve_in_place_with_conj(Conj::No, x, par, MemStack::new(&mut work.scratch))
        });
        if !(out.iter().all(|v| v.is_finite()) && self.accurate(&out, rhs)) {
            return Ok(None);
        }
        let (Some(sym), Some(work)) = (&self.cholesky, &self.work) else {
            unreachable!("prepared above");
        };
        let negative = diagonal_positions(sym)
            .iter()
            .filter(|&&p| work.l_values[p] < 0.0)
            .count();
        self.held = Held::Ldlt;
        Ok(Some((out, negative)))
    }

    /// Whether `x` solves the filled system to a relative residual of 1e-8.
    fn accurate(&self, x: &[f64], rhs: &[f64]) -> bool {
        let kx = matvec(&self.matrix, x);
        let err: f64 = kx
            .iter()
            .zip(rhs)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let scale: f64 = rhs.iter().map(|b| b * b).sum::<f64>().sqrt();
        err <= 1e-8 * scale.max(f64::MIN_POSITIVE)
    }

    /// Solves `K x = b`: Cholesky first, then `LBLᵀ` if `K` is not positive definite, LU if the
    /// `LBLᵀ` factors are not accurate.
    pub fn solve(
        &mut self,
        values: &[f64],
        rhs: &[f64],
    ) -> Result<(Vec<f64>, Factorisation), String> {
        self.solve_with(values, rhs, false)
    }

    /// [`SparseSystem::solve`], with `LBLᵀ` tried before Cholesky when `indefinite_first` (a
    /// matrix expected to be indefinite, such as the next stiffness of a Newton iteration whose
    /// last one was: the Cholesky attempt would fail after part of its work). Its answer is
    /// taken when `B` has a negative eigenvalue (then, by Sylvester's law of inertia, so has `K`
    /// and Cholesky would fail); otherwise the solve goes on as [`SparseSystem::solve`], so that
    /// either way the answer and the factorisation reported are those of `solve`.
    pub fn solve_with(
        &mut self,
        values: &[f64],
        rhs: &[f64],
        indefinite_first: bool,
    ) -> Result<(Vec<f64>, Factorisation), String> {
        self.fill(values)?;
        self.solve_with_filled(rhs, indefinite_first)
    }

    /// [`SparseSystem::solve_with`] of the matrix [`SparseSystem::fill_values`] last filled.
    pub fn solve_with_filled(
        &mut self,
        rhs: &[f64],
        indefinite_first: bool,
    ) -> Result<(Vec<f64>, Factorisation), String> {
        let mut lblt_accurate = true;
        if indefinite_first {
            match self.solve_lblt(rhs)? {
                Some((x, negative)) if negative > 0 => return Ok((x, Factorisation::Lblt)),
                Some(_) => {}
                None => lblt_accurate = false,
            }
        }
        if let Some(out) = self.solve_llt(rhs)? {
            return Ok((out, Factorisation::Llt));
        }
        // (Factorised again after `indefinite_first`: Cholesky overwrote the factors.)
        if lblt_accurate {
            if let Some((x, _)) = self.solve_lblt(rhs)? {
                return Ok((x, Factorisation::Lblt));
            }
        }
        let k = &self.matrix;
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(k.symbolic()).map_err(|e| format!("{e:?}"))?);
        }
        let sym = self.lu.clone().expect("symbolic LU present");
        let lu = Lu::try_new_with_symbolic(sym, k.as_ref())
            .map_err(|e| format!("singular stiffness: {e:?}"))?;
        let out = solve_column(rhs, |x| lu.solve_in_place_with_conj(Conj::No, x));
        if out.iter().any(|v| !v.is_finite()) {
            self.held = Held::None;
            return Err("singular stiffness: LU solution not finite".into());
        }
        self.held = Held::Lu(Box::new(lu));
        Ok((out, Factorisation::Lu))
    }

    /// `K x = b` with the factors the last solve left (no new factorisation), as FEBio's
    /// quasi-Newton back-substitutes with the last reformed stiffness; `None` when no factors
    /// are held (none succeeded since the last fill, or [`Self::resolve_modified`] changed them)
    /// or the answer is not finite.
    pub fn back_solve(&mut self, rhs: &[f64]) -> Option<Vec<f64>> {
        let mut x = Mat::from_fn(self.n, 1, |i, _| rhs[i]);
        let par = Par::Seq;
        match &self.held {
            Held::None => return None,
            Held::Lu(lu) => lu.solve_in_place_with_conj(Conj::No, x.as_mut()),
            Held::Llt | Held::Lblt | Held::Ldlt => {
                let (Some(sym), Some(work)) = (&self.cholesky, &mut self.work) else {
                    return None;
                };
                let stack = MemStack::new(&mut work.scratch);
                if matches!(self.held, Held::Llt) {
                    LltRef::new(sym, &work.l_values).solve_in_place_with_conj(
                        Conj::No,
                        x.as_mut(),
                        par,
                        stack,
                    );
                } else if matches!(self.held, Held::Ldlt) {
                    LdltRef::new(sym, &work.l_values).solve_in_place_with_conj(
                        Conj::No,
                        x.as_mut(),
                        par,
                        stack,
                    );
                } else {
                    let perm = PermRef::new_checked(&work.perm_fwd, &work.perm_inv, self.n);
                    IntranodeLbltRef::new(sym, &work.l_values, &work.subdiag, perm)
                        .solve_in_place_with_conj(Conj::No, x.as_mut(), par, stack);
                }
            }
        }
        let out: Vec<f64> = (0..self.n).map(|i| x[(i, 0)]).collect();
        out.iter().all(|v| v.is_finite()).then_some(out)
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
                sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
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

    /// The symbolic structure and the numeric workspace ([`Self::prepare`]d on first use), with
    /// the filled matrix, for a factorisation.
    fn factor_parts(&mut self) -> Result<FactorParts<'_>, String> {
        self.prepare()?;
        match (&self.cholesky, &mut self.work) {
            (Some(s), Some(w)) => Ok((s, w, self.matrix.as_ref())),
            _ => unreachable!("prepared above"),
        }
    }

    /// Cholesky solve, sequential (the same bytes for any thread count); `None` if `K` is not
    /// positive definite.
    fn solve_llt(&mut self, rhs: &[f64]) -> Result<Option<Vec<f64>>, String> {
        self.lblt_held = false;
        self.held = Held::None;
        let (sym, work, matrix) = self.factor_parts()?;
        let par = Par::Seq;
        let Ok(llt) = sym.factorize_numeric_llt(
            &mut work.l_values,
            matrix,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut work.scratch),
            Default::default(),
        ) else {
            return Ok(None);
        };
        let out = solve_column(rhs, |x| {
            llt.solve_in_place_with_conj(Conj::No, x, par, MemStack::new(&mut work.scratch))
        });
        self.held = Held::Llt;
        Ok(Some(out))
    }

    /// The `LBLᵀ` factors of the matrix into the workspace (held for [`Self::resolve_modified`]).
    fn factorize_lblt(&mut self) -> Result<(), String> {
        let (sym, work, matrix) = self.factor_parts()?;
        let _ = sym.factorize_numeric_intranode_lblt(
            &mut work.l_values,
            &mut work.subdiag,
            &mut work.perm_fwd,
            &mut work.perm_inv,
            matrix,
            Side::Lower,
            Par::Seq,
            MemStack::new(&mut work.scratch),
            Default::default(),
        );
        self.lblt_held = true;
        self.held = Held::Lblt;
        Ok(())
    }

    /// Symmetric indefinite solve and the number of negative eigenvalues of `B`; `None` if the
    /// factors give a non-finite or inaccurate answer.
    fn solve_lblt(&mut self, rhs: &[f64]) -> Result<Option<(Vec<f64>, usize)>, String> {
        self.factorize_lblt()?;
        let (sym, work) = match (&self.cholesky, &mut self.work) {
            (Some(s), Some(w)) => (s, w),
            _ => unreachable!("factorised above"),
        };
        let par = Par::Seq;
        let perm = PermRef::new_checked(&work.perm_fwd, &work.perm_inv, self.n);
        let lblt = IntranodeLbltRef::new(sym, &work.l_values, &work.subdiag, perm);
        let out = solve_column(rhs, |x| {
            lblt.solve_in_place_with_conj(Conj::No, x, par, MemStack::new(&mut work.scratch))
        });
        // Pivoting only within supernodes can lose accuracy: accept the answer only if its
        // relative residual is small.
        if !(out.iter().all(|v| v.is_finite()) && self.accurate(&out, rhs)) {
            self.held = Held::None;
            return Ok(None);
        }
        let negative = self
            .b_blocks()
            .iter()
            .map(|&(_, l1, l2)| usize::from(l1 < 0.0) + usize::from(l2.is_some_and(|l| l < 0.0)))
            .sum();
        Ok(Some((out, negative)))
    }

    /// The blocks of `B` in the held `LBLᵀ` factors with their eigenvalues: (first column, λ1,
    /// λ2 or `None` for a 1×1 block).
    fn b_blocks(&mut self) -> Vec<(usize, f64, Option<f64>)> {
        let (Some(sym), Some(work)) = (&self.cholesky, &mut self.work) else {
            return Vec::new();
        };
        let pos = diagonal_positions(sym);
        let (lv, sd) = (&work.l_values, &mut work.subdiag);
        if matches!(sym.raw(), SymbolicCholeskyRaw::Simplicial(_)) {
            // An LDLᵀ without pivoting: 1×1 blocks only.
            sd.fill(0.0);
        }
        let mut blocks = Vec::with_capacity(self.n);
        let mut j = 0;
        while j < self.n {
            if sd[j] == 0.0 {
                blocks.push((j, lv[pos[j]], None));
                j += 1;
            } else {
                let (a, b, c) = (lv[pos[j]], sd[j], lv[pos[j + 1]]);
                let mean = 0.5 * (a + c);
                let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
                blocks.push((j, mean + radius, Some(mean - radius)));
                j += 2;
            }
        }
        blocks
    }

    /// A descent direction for an indefinite `K`: `x = M⁻¹ b` with `M = P L |B| Lᵀ Pᵀ`, the
    /// symmetric indefinite factorisation `K = P L B Lᵀ Pᵀ` with each 1×1 and 2×2 block of `B`
    /// replaced by its absolute value (eigenvalues `λ → max(|λ|, δ)`, `δ = floor · max|λ|`),
    /// the eigenvalue-modified factorisation of Cheng & Higham (1998). `M` is positive definite,
    /// so `bᵀx > 0`; where `K` is positive definite (and `δ` below its pivots) `M = K`. Returns
    /// the direction and the number of negative eigenvalues of `B` (the inertia of `K`), `None`
    /// if the answer is not finite.
    pub fn solve_modified(
        &mut self,
        values: &[f64],
        rhs: &[f64],
        floor: f64,
    ) -> Result<Option<(Vec<f64>, usize)>, String> {
        self.fill(values)?;
        self.factorize_lblt()?;
        Ok(self.resolve_modified(rhs, floor))
    }

    /// [`SparseSystem::solve_modified`] with the `LBLᵀ` factors of the matrix last filled that
    /// the last solve left (no new factorisation; `B` is modified in place, so once per
    /// factorisation); `None` when there are none (Cholesky succeeded since, or they were used
    /// already) or the answer is not finite.
    pub fn resolve_modified(&mut self, rhs: &[f64], floor: f64) -> Option<(Vec<f64>, usize)> {
        if !self.lblt_held {
            return None;
        }
        self.lblt_held = false;
        self.held = Held::None;
        let blocks = self.b_blocks();
        let (sym, work) = match (&self.cholesky, &mut self.work) {
            (Some(s), Some(w)) => (s, w),
            _ => return None,
        };
        let pos = diagonal_positions(sym);
        let (lv, sd) = (&mut work.l_values, &mut work.subdiag);
        let big = blocks.iter().fold(0.0f64, |m, &(_, l1, l2)| {
            m.max(l1.abs()).max(l2.map_or(0.0, f64::abs))
        });
        let delta = floor * big.max(f64::MIN_POSITIVE);
        let mut negative = 0;
        for (j, l1, l2) in blocks {
            negative += usize::from(l1 < 0.0) + usize::from(l2.is_some_and(|l| l < 0.0));
            match l2 {
                None => lv[pos[j]] = l1.abs().max(delta),
                Some(l2) => {
                    // [[a, b], [b, c]] = Q diag(λ1, λ2) Qᵀ, rebuilt with max(|λ|, δ).
                    let (a, b, c) = (lv[pos[j]], sd[j], lv[pos[j + 1]]);
                    let theta = 0.5 * (2.0 * b).atan2(a - c);
                    let (cs, sn) = (theta.cos(), theta.sin());
                    let (m1, m2) = (l1.abs().max(delta), l2.abs().max(delta));
                    lv[pos[j]] = m1 * cs * cs + m2 * sn * sn;
                    lv[pos[j + 1]] = m1 * sn * sn + m2 * cs * cs;
                    sd[j] = (m1 - m2) * cs * sn;
                }
            }
        }
        let perm = PermRef::new_checked(&work.perm_fwd, &work.perm_inv, self.n);
        let factor = IntranodeLbltRef::new(sym, &work.l_values, &work.subdiag, perm);
        let out = solve_column(rhs, |x| {
            factor.solve_in_place_with_conj(Conj::No, x, Par::Seq, MemStack::new(&mut work.scratch))
        });
        out.iter().all(|v| v.is_finite()).then_some((out, negative))
    }
}

/// Where the diagonal of `B` lies in the factor values of the structure `sym`, per column.
fn diagonal_positions(sym: &SymbolicCholesky<usize>) -> Vec<usize> {
    match sym.raw() {
        SymbolicCholeskyRaw::Supernodal(sn) => {
            let mut d = Vec::with_capacity(sym.nrows());
            for s in 0..sn.n_supernodes() {
                let (start, end) = (sn.supernode_begin()[s], sn.supernode_end()[s]);
                let ncols = end - start;
                let nrows = ncols + sn.nnz_per_super()[s];
                let base = sn.col_ptr_for_val()[s];
                d.extend((0..ncols).map(|j| base + j * nrows + j));
            }
            d
        }
        SymbolicCholeskyRaw::Simplicial(sp) => (0..sym.nrows())
            .map(|j| {
                (sp.col_ptr()[j]..sp.col_ptr()[j + 1])
                    .find(|&p| sp.row_idx()[p] == j)
                    .expect("the diagonal is in the pattern")
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Pair;

    /// A symmetric tridiagonal-plus-coupling matrix with the given diagonal, as pattern entries
    /// (both triangles) and values.
    fn system(diag: &[f64]) -> (SparseSystem, Vec<f64>, nalgebra::DMatrix<f64>) {
        let n = diag.len();
        let mut entries = Vec::new();
        let mut values = Vec::new();
        let mut dense = nalgebra::DMatrix::zeros(n, n);
        for i in 0..n {
            entries.push((i, i));
            values.push(diag[i]);
            dense[(i, i)] = diag[i];
            if i + 1 < n {
                let off = 0.3 + 0.1 * i as f64;
                entries.extend([(i, i + 1), (i + 1, i)]);
                values.extend([off, off]);
                dense[(i, i + 1)] = off;
                dense[(i + 1, i)] = off;
            }
        }
        (SparseSystem::new(n, &entries).unwrap(), values, dense)
    }

    /// The in-place refill sums every stored entry in faer's order, to the bit: a pattern of
    /// many duplicates in scrambled order, values of mixed signs over 16 decades (where the order
    /// of summation shows in the last bits, as a plain entry-order sum shows).
    #[test]
    fn the_refill_sums_in_faers_order_to_the_bit() {
        let n = 40;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut entries = Vec::new();
        let mut values = Vec::new();
        for _ in 0..20_000 {
            let (r, c) = ((next() % n as u64) as usize, (next() % 7) as usize);
            entries.push((r, (r + c) % n));
            let magnitude = 10f64.powi((next() % 17) as i32 - 8);
            let sign = if next() % 2 == 0 { 1.0 } else { -1.0 };
            values.push(sign * magnitude * (1.0 + (next() % 1000) as f64 / 1000.0));
        }
        let mut sys = SparseSystem::new(n, &entries).unwrap();
        sys.fill(&values).unwrap();
        let pairs: Vec<Pair<usize, usize>> = entries
            .iter()
            .map(|&(row, col)| Pair { row, col })
            .collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs).unwrap();
        let faer = SparseColMat::new_from_argsort(symbolic, &argsort, &values).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(sys.matrix.val()), bits(faer.val()));
        // The test sees the order: summing in entry order differs somewhere.
        let mut plain = vec![0.0; faer.val().len()];
        let (cp, ri) = (faer.symbolic().col_ptr(), faer.symbolic().row_idx());
        for (&(r, c), v) in entries.iter().zip(&values) {
            let k = (cp[c]..cp[c + 1]).find(|&k| ri[k] == r).unwrap();
            plain[k] += v;
        }
        assert_ne!(bits(&plain), bits(faer.val()));
    }

    #[test]
    fn trying_lblt_first_gives_the_answer_and_factorisation_of_the_plain_solve() {
        for diag in [
            vec![4.0, 3.0, 5.0, 2.5, 6.0, 3.5],
            vec![2.0, -3.0, 1.5, -0.5, 4.0, -2.0, 0.1],
        ] {
            let (mut sys, values, _) = system(&diag);
            let b: Vec<f64> = (0..diag.len()).map(|i| 1.0 + i as f64).collect();
            let (plain, kind) = sys.solve(&values, &b).unwrap();
            let (first, kind_first) = sys.solve_with(&values, &b, true).unwrap();
            assert_eq!(kind, kind_first);
            let expected = if diag.iter().all(|d| *d > 0.0) {
                Factorisation::Llt
            } else {
                Factorisation::Lblt
            };
            assert_eq!(kind, expected);
            for (a, c) in plain.iter().zip(&first) {
                assert_eq!(a.to_bits(), c.to_bits());
            }
        }
    }

    #[test]
    fn the_modified_factorisation_is_the_matrix_itself_where_it_is_positive_definite() {
        let (mut sys, values, dense) = system(&[4.0, 3.0, 5.0, 2.5, 6.0, 3.5]);
        let b: Vec<f64> = (0..6).map(|i| 1.0 + i as f64).collect();
        let (x, negative) = sys.solve_modified(&values, &b, 1e-8).unwrap().unwrap();
        assert_eq!(negative, 0);
        let kx = &dense * nalgebra::DVector::from_vec(x);
        for (a, e) in kx.iter().zip(&b) {
            assert!((a - e).abs() < 1e-12, "{a} vs {e}");
        }
    }

    #[test]
    fn the_modified_factorisation_gives_a_descent_direction_and_the_inertia() {
        let diag = [2.0, -3.0, 1.5, -0.5, 4.0, -2.0, 0.1];
        let (mut sys, values, dense) = system(&diag);
        let negatives = dense
            .clone()
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .filter(|l| **l < 0.0)
            .count();
        assert!(negatives >= 2, "the test matrix is indefinite");
        for k in 0..7 {
            let b: Vec<f64> = (0..7).map(|i| ((i + k) as f64).sin() + 0.2).collect();
            let (x, negative) = sys.solve_modified(&values, &b, 1e-8).unwrap().unwrap();
            assert_eq!(negative, negatives, "Sylvester's law of inertia");
            let slope: f64 = x.iter().zip(&b).map(|(a, c)| a * c).sum();
            assert!(slope > 0.0, "bᵀx = {slope} for b #{k}");
        }
    }
}
