//! Failing fast where the first step cannot start (issue 19): FEBio's outcome on a file whose
//! first step inverts elements at every step size the time stepper allows.
//!
//! In FEBio a negative Jacobian anywhere fails the attempt (its line search does not check
//! Jacobians unless `ls_check_jacobians` is set), and the time stepper retries with a smaller
//! step, `max_retries` times, not below `dtmin`; a first step whose every retry inverts elements
//! at its first iteration stops the run at t = 0, after one iteration per attempt. fascicle's
//! line search halves a trial step that inverts an element instead, which rescues a long step
//! but on such a file spends every attempt's `max_iter` iterations crawling (the uncalibrated
//! chapter 4 model, `exports/ch4/mg_model.feb`: 11 attempts of 32 iterations, 100-300 s on a
//! 2-core machine, against FEBio's 4 s).
//!
//! Before the first attempt of the first step, [`Problem::first_step_inverts`] computes the first
//! full Newton update of each attempt the time stepper may make (`dt = step_size·cutbackᵏ`, `k ≤
//! max_retries`, `dt ≥ dtmin`; one attempt without a `<time_stepper>`): the predictor's direction
//! from the undeformed state, with the prescribed dofs at their new values. The attempts are
//! independent of one another (each starts from the undeformed state with no earlier increment to
//! extrapolate), so this is exactly what the attempts' first iterations would compute. If every
//! one inverts elements, the run stops with their count and place; as soon as one does not (the
//! common case: the first), the step is solved as before, so a run that starts is unchanged. The
//! cost is one assembly and factorisation per probed step size. Pseudo-transient continuation
//! (`viscosity > 0`) takes another first direction and is not probed.
use super::{IterationRecord, Predictor, Problem};
use crate::fem::element::min_det_f;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Element ids listed in the message (the count is always given).
const LISTED: usize = 10;

/// Every allowed attempt at the first step inverted elements at its first full update.
pub(in crate::fem) struct FirstStepInversion {
    /// The step sizes tried, largest first, with the number of elements each inverted.
    pub attempts: Vec<(f64, usize)>,
    /// The last attempt's inverted elements (zero-based index, smallest `J`), in element order.
    pub inverted: Vec<(usize, f64)>,
    /// The last attempt's predictor iteration (its norms).
    pub record: IterationRecord,
}

impl Problem<'_> {
    /// The elements inverted at the nodal displacements `u` (zero-based index and the smallest
    /// `J` over the integration points), in element order.
    pub(super) fn inverted_elements(&self, u: &[f64]) -> Vec<(usize, f64)> {
        self.elems
            .par_iter()
            .enumerate()
            .filter_map(|(k, e)| {
                let xref: Vec<Vector3<f64>> =
                    e.nodes.iter().map(|&n| self.model.nodes[n]).collect();
                let j = min_det_f(e.kind, &xref, &self.current_positions(e, u));
                (j.is_nan() || j <= 0.0).then_some((k, j))
            })
            .collect()
    }

    /// The first full Newton update of an attempt at time `t` from the converged state `u`
    /// (the displacements after it, all dofs) and the predictor's norms; `None` where the
    /// predictor cannot be formed or solved (the attempt itself then reports why).
    fn first_update(&mut self, u: &[f64], t: f64) -> Option<(Vec<f64>, IterationRecord)> {
        let Predictor { up_new, a0, r0, .. } = self.predictor(u, t).ok()?;
        let du = self.linear_solve(&a0.values, &r0).ok()?;
        let mut trial = u.to_vec();
        for (g, d) in self.dofs.iter().enumerate() {
            if matches!(d, super::Dof::Prescribed(_)) {
                trial[g] = up_new[g];
            }
        }
        self.add_free(&mut trial, &du, 1.0);
        let record = IterationRecord {
            iteration: 0,
            residual_norm2: super::dot(&r0, &r0),
            increment_norm2: super::dot(&du, &du),
            energy: super::dot(&du, &r0).abs(),
            line_search: 0.0,
            indefinite: self.indefinite(),
        };
        Some((trial, record))
    }

    /// Whether every attempt at the first step, at the step sizes `dts` (largest first, from the
    /// undeformed state `u`), inverts elements at its first full update; `None` as soon as one
    /// does not. Leaves the solver's state as it found it.
    pub(super) fn first_step_inverts(
        &mut self,
        u: &[f64],
        dts: &[f64],
    ) -> Option<FirstStepInversion> {
        let found = self.last_factorisation;
        let mut attempts = Vec::with_capacity(dts.len());
        let mut last = None;
        for &dt in dts {
            let probe = self.first_update(u, dt);
            let Some((trial, record)) = probe else {
                break;
            };
            let inverted = self.inverted_elements(&trial);
            if inverted.is_empty() {
                break;
            }
            attempts.push((dt, inverted.len()));
            last = Some((inverted, record));
        }
        self.last_factorisation = found;
        if attempts.len() < dts.len() {
            return None;
        }
        let (inverted, record) = last?;
        Some(FirstStepInversion {
            attempts,
            inverted,
            record,
        })
    }

    /// The reference centroid of element `k`, mm.
    fn centroid(&self, k: usize) -> Vector3<f64> {
        let e = &self.elems[k];
        e.nodes
            .iter()
            .map(|&n| self.model.nodes[n])
            .sum::<Vector3<f64>>()
            / e.nodes.len() as f64
    }

    /// The failure in words: the attempts, the inverted elements of the last (count, the first
    /// ids, the worst with its `J` and place).
    /// `limits` names what ends the attempts (the robust stepper's `max_retries and dtmin`,
    /// FEBio's `max_retries`).
    pub(super) fn first_step_reason(
        &self,
        f: &FirstStepInversion,
        time_stepper: bool,
        limits: &str,
    ) -> String {
        let counts: Vec<String> = f.attempts.iter().map(|(_, n)| n.to_string()).collect();
        let (first_dt, last_dt) = (f.attempts[0].0, f.attempts[f.attempts.len() - 1].0);
        let attempts = if time_stepper {
            format!(
                "every attempt the time stepper allows ({}, dt = {first_dt} down to {last_dt:.4e}, \
                 {limits})",
                f.attempts.len()
            )
        } else {
            format!("its only attempt (dt = {first_dt}; the file has no <time_stepper>)")
        };
        let ids: Vec<String> = f
            .inverted
            .iter()
            .take(LISTED)
            .map(|(k, _)| (k + 1).to_string())
            .collect();
        let more = if f.inverted.len() > LISTED {
            format!(" (the first {LISTED})")
        } else {
            String::new()
        };
        let (worst, j) = f
            .inverted
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("at least one inverted element");
        let c = self.centroid(worst);
        format!(
            "the first step inverts elements at the first iteration of {attempts}, so the run \
             stops at t = 0 as FEBio's does (a negative Jacobian fails an attempt); inverted \
             elements per attempt: {}; {} inverted elements in the last attempt: elements {}{more}; \
             the worst, element {} (J = {j:.3e}), has its centroid at ({:.3}, {:.3}, {:.3}) mm \
             (reference); the run took {} Newton iterations, one per attempt",
            counts.join(", "),
            f.inverted.len(),
            ids.join(", "),
            worst + 1,
            c.x,
            c.y,
            c.z,
            f.attempts.len()
        )
    }
}
