//! FEBio's nonlinear solver for one step, followed as FEBio 4 runs it (`FESolidSolver2::Quasin`,
//! `FENewtonSolver::QNUpdate` / `ReformStiffness`, `BFGSSolver`, `FELineSearch`), for a `.feb`
//! file ([`crate::fem::Algorithm::Febio`]); the chapters' robust Newton is `Problem::newton`.
//!
//! An attempt at time `t` from the converged state: the stiffness is reformed (assembled at the
//! converged state and factorised) when `reform_each_time_step` is set, `max_ups = 0`, or the last
//! attempt failed; the first right-hand side is `R0 = f_ext − f_int − K_fp Δu_p` (FEBio's `m_Fd`,
//! only where the stiffness was reformed). Then each iteration
//! 1. solves `Δu = H R0` with the BFGS inverse `H` (the factorised `K` and up to `max_ups` rank-two
//!    updates `(I + w vᵀ)`: FEBio's `SolveEquations`),
//! 2. searches along `Δu` (FEBio's line search of Bonet & Wood: with `r(s) = Δu·R(u + sΔu)`,
//!    quadratic steps while `|r(s)/r(0)| > lstol`, at most `lsiter`, the smallest `|r|` if those run
//!    out, `s = 0.5` below `lsmin`),
//! 3. checks FEBio's criteria with the norms of the step's own increment `U` (residual `|R1|² ≤
//!    rtol |R0|²`, displacement `s²|Δu|² ≤ dtol² |U|²`, energy `s|Δu·R1| ≤ etol |Δu0·R0|`, the
//!    line step not below `lsmin`, and with `diverge_reform` the energy not above its largest so
//!    far), or `|R1|² < min_residual`;
//! 4. if not converged, reforms when the line step fell below `lsmin` or the energy grew
//!    (`diverge_reform`: the initial norms are reset to the current), otherwise adds the BFGS
//!    update (`d = sΔu`, `g = R0 − R1`, `h = s R0`, condition `c = √|d·g / d·h|`; no update and a
//!    reformation instead when `c > cmax` or `max_ups − 1` updates are held), and goes on with
//!    `R0 = R1`.
//!
//! The attempt fails, for the time stepper to retry, when an element inverts (anywhere: FEBio's
//! line search does not check Jacobians), a reformation beyond `max_refs` is needed, the residual
//! reaches `max_residual` or is not finite. FEBio has no iteration limit of its own: `max_refs` and
//! `max_ups` bound an attempt. One guard is fascicle's: an update whose condition number is not
//! finite (`d·h = 0`) is refused like one above `cmax` (FEBio would carry the NaN on).
use super::{dot, Failure, Problem};
use crate::fem::{Control, QuasiNewton, Strategy};

/// The BFGS inverse as FEBio's `BFGSSolver` keeps it: update vectors `v`, `w` in a buffer.
struct Bfgs {
    v: Vec<Vec<f64>>,
    w: Vec<Vec<f64>>,
    /// Updates since the last reformation (FEBio's `m_nups`).
    updates: usize,
    strategy: Strategy,
    max_ups: usize,
    buffer: usize,
    cycle: bool,
    cmax: f64,
}

impl Bfgs {
    fn new(q: &QuasiNewton) -> Self {
        let buffer = if q.max_buffer_size == 0 {
            q.max_ups
        } else {
            q.max_buffer_size
        };
        Bfgs {
            v: vec![Vec::new(); buffer.max(1)],
            w: vec![Vec::new(); buffer.max(1)],
            updates: 0,
            strategy: q.strategy,
            max_ups: q.max_ups,
            buffer,
            cycle: q.cycle_buffer,
            cmax: q.cmax,
        }
    }

    /// FEBio's `BFGSSolver::Update`: false when a reformation is due instead (full Newton:
    /// always; modified Newton: never, and nothing is stored).
    fn update(&mut self, s: f64, du: &[f64], r0: &[f64], r1: &[f64]) -> bool {
        match self.strategy {
            Strategy::FullNewton => return false,
            Strategy::ModifiedNewton => return true,
            Strategy::Bfgs => {}
        }
        if self.max_ups == 0 || self.updates + 1 >= self.max_ups {
            return false;
        }
        let d: Vec<f64> = du.iter().map(|x| s * x).collect();
        let g: Vec<f64> = r0.iter().zip(r1).map(|(a, b)| a - b).collect();
        let h: Vec<f64> = r0.iter().map(|x| x * s).collect();
        let dg = dot(&d, &g);
        let dh = dot(&d, &h);
        let c = (dg / dh).abs().sqrt();
        if !c.is_finite() || c > self.cmax {
            return false;
        }
        let n = self.updates % self.buffer.max(1);
        if self.updates < self.buffer || self.cycle {
            self.v[n] = h.iter().zip(&g).map(|(h, g)| -h * c - g).collect();
            self.w[n] = d.iter().map(|d| d / dg).collect();
        }
        self.updates += 1;
        true
    }

    /// The buffer slots of the held updates, oldest first (FEBio's `SolveEquations` order).
    fn slots(&self) -> Vec<usize> {
        let held = self.updates.min(self.buffer);
        let first = if self.updates > self.buffer && self.cycle {
            self.updates % self.buffer
        } else {
            0
        };
        (0..held).map(|i| (first + i) % self.buffer).collect()
    }
}

impl Problem<'_> {
    /// One attempt at time `t` from the converged state `u` by FEBio's quasi-Newton method;
    /// returns the converged assembly and the iterations taken (FEBio's `m_niter`, what its time
    /// stepper adapts to). `reform` forces the first reformation (first step, or after a failed
    /// attempt).
    pub(super) fn quasi_newton(
        &mut self,
        u: &mut [f64],
        t: f64,
        q: &QuasiNewton,
        reform: bool,
        history: &mut Vec<super::IterationRecord>,
    ) -> Result<(super::Assembled, usize), Failure> {
        let c = &self.model.control;
        let base = u.to_vec();
        let mut bfgs = Bfgs::new(q);
        let mut reformations = 0usize;
        let reform = reform || q.reform_each_time_step || q.max_ups == 0;
        // QNInit: the first reformation at the converged state, then R0 (with K_fp Δu_p where
        // the stiffness was reformed).
        let (f_ext, up_new, mut r0, mut fresh) = if reform {
            let p = self.predictor(u, t)?;
            let du = self.reform(p.a0.values, &p.r0, &mut reformations, q)?;
            (p.f_ext, p.up_new, p.r0, Some(du))
        } else {
            let f_ext = self.external(t);
            let a = self.assemble_with(u, None, t, false)?;
            let r0 = self.residual(&f_ext, &a);
            (f_ext, self.prescribed_values(t), r0, None)
        };
        for (g, d) in self.dofs.iter().enumerate() {
            if matches!(d, super::Dof::Prescribed(_)) {
                u[g] = up_new[g];
            }
        }
        if self.n_eq == 0 {
            return Ok((self.assemble(u, None, t)?, 0));
        }
        let (mut norm_ri, mut norm_ei, mut norm_em) = (0.0, 0.0, 0.0);
        for iteration in 0.. {
            let du = match fresh.take() {
                Some(du) => du,
                None => self.bfgs_solve(&bfgs, &r0)?,
            };
            if iteration == 0 {
                norm_ri = dot(&r0, &r0);
                norm_ei = dot(&du, &r0).abs();
                norm_em = norm_ei;
                history.push(super::IterationRecord {
                    iteration: 0,
                    residual_norm2: norm_ri,
                    increment_norm2: dot(&du, &du),
                    energy: norm_ei,
                    line_search: 0.0,
                    indefinite: self.indefinite(),
                });
            }
            let (s, a1, r1) = self.febio_line_search(u, &du, &r0, &f_ext, t, c, q)?;
            let norm_r1 = dot(&r1, &r1);
            let norm_u = s * s * dot(&du, &du);
            let norm_big_u = self.free_increment_norm2(u, &base);
            let norm_e1 = s * dot(&du, &r1).abs();
            history.push(super::IterationRecord {
                iteration: iteration + 1,
                residual_norm2: norm_r1,
                increment_norm2: norm_u,
                energy: norm_e1,
                line_search: s,
                indefinite: self.indefinite(),
            });
            if !norm_r1.is_finite() || !norm_u.is_finite() {
                return Err(Failure::Diverged(
                    "NaN in the residual or the solution".into(),
                ));
            }
            let lstol_on = c.lstol > 0.0;
            let mut converged = (c.rtol <= 0.0 || norm_r1 <= c.rtol * norm_ri)
                && (c.dtol <= 0.0 || norm_u <= c.dtol * c.dtol * norm_big_u)
                && (c.etol <= 0.0 || norm_e1 <= c.etol * norm_ei)
                && !(lstol_on && s < q.lsmin)
                && !(q.diverge_reform && norm_e1 > norm_em);
            if !converged && norm_r1 < c.min_residual {
                converged = true;
            }
            if converged {
                return Ok((a1, iteration + 1));
            }
            if q.max_residual > 0.0 && norm_r1 >= q.max_residual {
                return Err(Failure::Diverged(format!(
                    "|R|² = {norm_r1:.3e} reached max_residual {:.3e}",
                    q.max_residual
                )));
            }
            let mut reform_now = false;
            if s < q.lsmin {
                reform_now = true;
            } else if norm_e1 > norm_em && q.diverge_reform {
                norm_em = norm_e1;
                norm_ei = norm_e1;
                norm_ri = norm_r1;
                reform_now = true;
            }
            if !reform_now && !bfgs.update(s, &du, &r0, &r1) {
                reform_now = true;
            }
            if reform_now {
                if reformations >= q.max_refs {
                    return Err(Failure::Diverged(format!(
                        "FEBio's max_refs = {} stiffness reformations reached; {}",
                        q.max_refs,
                        self.worst_place(&r1, &a1)
                    )));
                }
                let values = self.with_stiffness(u, a1, t)?.values;
                fresh = Some(self.reform(values, &r1, &mut reformations, q)?);
                bfgs.updates = 0;
            }
            r0 = r1;
        }
        unreachable!("the loop returns")
    }

    /// FEBio's `ReformStiffness`: refused beyond `max_refs` reformations of the attempt, else the
    /// stiffness is factorised and `K⁻¹ rhs` returned (the first solve after a reformation has no
    /// BFGS update). The element values are freed once they are summed into the matrix, before
    /// the factorisation takes its memory (the peak of a run: 17 MB of values beside 24 MB of
    /// factor on the TET4 slab).
    fn reform(
        &mut self,
        values: Vec<f64>,
        rhs: &[f64],
        reformations: &mut usize,
        q: &QuasiNewton,
    ) -> Result<Vec<f64>, Failure> {
        if *reformations >= q.max_refs {
            return Err(Failure::Diverged(format!(
                "max_refs = {} stiffness reformations reached",
                q.max_refs
            )));
        }
        self.fill(&values)?;
        drop(values);
        let du = self.febio_linear_solve_filled(rhs)?;
        *reformations += 1;
        Ok(du)
    }

    /// `K⁻¹ rhs` for the stiffness last filled, as FEBio's skyline solver computes it, by `LDLᵀ`
    /// without pivoting; where that meets a zero pivot or loses accuracy (FEBio would stop) by
    /// the robust path's factorisations ([`Problem::linear_solve`]).
    fn febio_linear_solve_filled(&mut self, rhs: &[f64]) -> Result<Vec<f64>, Failure> {
        if let Some(sys) = self.system.as_mut() {
            if let Some((x, negative)) = sys.solve_ldlt_filled(rhs).map_err(Failure::Diverged)? {
                self.last_factorisation = super::Factorisation::Ldlt;
                self.last_negative_pivots = negative;
                return Ok(x);
            }
        }
        self.linear_solve_filled(rhs)
    }

    /// `Δu = H b` with the held factors and BFGS updates (FEBio's `BFGSSolver::SolveEquations`).
    fn bfgs_solve(&mut self, bfgs: &Bfgs, b: &[f64]) -> Result<Vec<f64>, Failure> {
        let slots = bfgs.slots();
        let mut tmp = b.to_vec();
        for &n in slots.iter().rev() {
            let wr = dot(&bfgs.w[n], &tmp);
            tmp.iter_mut()
                .zip(&bfgs.v[n])
                .for_each(|(t, v)| *t += v * wr);
        }
        let mut x = self
            .system
            .as_mut()
            .and_then(|s| s.back_solve(&tmp))
            .ok_or_else(|| Failure::Diverged("the back-substitution failed".into()))?;
        for &n in &slots {
            let vr = dot(&bfgs.v[n], &x);
            x.iter_mut().zip(&bfgs.w[n]).for_each(|(x, w)| *x += w * vr);
        }
        Ok(x)
    }

    /// `|U|²` of the free dofs' change from `base` (the step's own increment, FEBio's `m_Ui`).
    fn free_increment_norm2(&self, u: &[f64], base: &[f64]) -> f64 {
        self.dofs
            .iter()
            .enumerate()
            .filter(|(_, d)| matches!(d, super::Dof::Free(_)))
            .map(|(g, _)| (u[g] - base[g]) * (u[g] - base[g]))
            .sum()
    }

    /// FEBio's `FELineSearch::DoLineSearch` along `du` from `u` (left at the accepted point):
    /// the factor, the residual-only assembly there and its residual. Without a line search
    /// (`lstol = 0`) the full step.
    #[allow(clippy::too_many_arguments)]
    fn febio_line_search(
        &self,
        u: &mut [f64],
        du: &[f64],
        r0_vec: &[f64],
        f_ext: &[f64],
        t: f64,
        c: &Control,
        q: &QuasiNewton,
    ) -> Result<(f64, super::Assembled, Vec<f64>), Failure> {
        let base = u.to_vec();
        let trial = |u: &mut [f64], s: f64| -> Result<(super::Assembled, Vec<f64>), Failure> {
            u.copy_from_slice(&base);
            self.add_free(u, du, s);
            let a = self.assemble_with(u, None, t, false)?;
            let r = self.residual(f_ext, &a);
            Ok((a, r))
        };
        if c.lstol <= 0.0 {
            let (a, r) = trial(u, 1.0)?;
            return Ok((1.0, a, r));
        }
        let r0 = dot(du, r0_vec);
        let (mut s, mut s_min, mut r_min) = (1.0, 1.0, r0.abs());
        let mut n = 0;
        loop {
            let (a, r1_vec) = trial(u, s)?;
            if s < q.lsmin {
                // NIKE3D's rule, as FEBio: a step of one half, and hope for the best.
                let (a, r) = trial(u, 0.5)?;
                return Ok((0.5, a, r));
            }
            let r1 = dot(du, &r1_vec);
            if n == 0 || r1.abs() < r_min {
                s_min = s;
                r_min = r1.abs();
            }
            let ratio = if r1.abs() < 1e-17 {
                0.0
            } else {
                (r1 / r0).abs()
            };
            if ratio > c.lstol {
                let a_ = r0 / r1;
                let big_a = 1.0 + a_ * (s - 1.0);
                let big_b = a_ * s * s;
                let disc = big_b * big_b - 4.0 * big_a * big_b;
                s = if disc >= 0.0 {
                    let mut x = (big_b + disc.sqrt()) / (2.0 * big_a);
                    if x < 0.0 {
                        x = (big_b - disc.sqrt()) / (2.0 * big_a);
                    }
                    x.max(0.0)
                } else {
                    0.5 * big_b / big_a
                };
                n += 1;
            }
            if !(ratio > c.lstol && n < q.lsiter) {
                if n >= q.lsiter {
                    let (a, r) = trial(u, s_min)?;
                    return Ok((s_min, a, r));
                }
                return Ok((s, a, r1_vec));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bfgs(max_ups: usize) -> Bfgs {
        Bfgs::new(&QuasiNewton {
            max_ups,
            ..QuasiNewton::default()
        })
    }

    #[test]
    fn full_newton_and_a_full_buffer_ask_for_a_reformation() {
        let (du, r0, r1) = ([1.0, 0.0], [1.0, 0.5], [0.2, 0.1]);
        assert!(!bfgs(0).update(1.0, &du, &r0, &r1));
        let mut b = bfgs(3);
        assert!(b.update(1.0, &du, &r0, &r1));
        assert!(b.update(1.0, &du, &r0, &r1));
        // FEBio reforms once max_ups − 1 updates are held.
        assert!(!b.update(1.0, &du, &r0, &r1));
        assert_eq!(b.updates, 2);
    }

    #[test]
    fn an_update_makes_the_inverse_satisfy_the_secant_condition() {
        // K = diag(2, 4) factorised and Δu = K⁻¹ R0, the first direction after a reformation;
        // FEBio's update (Matthies & Strang) must give H (R0 − R1) = sΔu for its own pair, with
        // H = (I + w vᵀ) K⁻¹ (I + v wᵀ) applied as bfgs_solve applies it.
        let k = [2.0, 4.0];
        let (s, du) = (0.8, [0.3, -0.2]);
        let r0: Vec<f64> = du.iter().zip(k).map(|(d, k)| d * k).collect();
        let r1 = [0.1, 0.3];
        let mut b = bfgs(10);
        assert!(b.update(s, &du, &r0, &r1));
        let mut x: Vec<f64> = r0.iter().zip(r1).map(|(a, b)| a - b).collect();
        for &n in b.slots().iter().rev() {
            let wr = dot(&b.w[n], &x);
            x.iter_mut().zip(&b.v[n]).for_each(|(t, v)| *t += v * wr);
        }
        x.iter_mut().zip(k).for_each(|(x, k)| *x /= k);
        for &n in &b.slots() {
            let vr = dot(&b.v[n], &x);
            x.iter_mut().zip(&b.w[n]).for_each(|(x, w)| *x += w * vr);
        }
        for (x, d) in x.iter().zip(du) {
            assert!((x - s * d).abs() < 1e-12, "H g = {x}, s Δu = {}", s * d);
        }
    }

    #[test]
    fn a_cycling_buffer_keeps_the_newest_updates_oldest_first() {
        let mut b = Bfgs::new(&QuasiNewton {
            max_ups: 10,
            max_buffer_size: 2,
            ..QuasiNewton::default()
        });
        for _ in 0..3 {
            assert!(b.update(1.0, &[1.0, 0.0], &[1.0, 0.5], &[0.2, 0.1]));
        }
        assert_eq!(b.slots(), vec![1, 0]);
    }
}
