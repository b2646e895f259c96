//! FEBio's time stepping for a `.feb` file ([`crate::fem::Algorithm::Febio`]), as FEBio 4's
//! `FEAnalysis::Solve` and `FETimeStepController` run it; each attempt is FEBio's quasi-Newton
//! (`quasi_newton`).
//!
//! - Without a `<time_stepper>`: steps of exactly `step_size` (the last one ends at
//!   `time_steps · step_size`); the first attempt that fails stops the run.
//! - With one: `dt` starts at `step_size` clamped to `[dtmin, dtmax]`. After a converged step of
//!   `n` iterations, from the last unadjusted step `dtp`, with `σ = √(opt_iter / n)`: if `σ ≥ 1`,
//!   `dt = dtp + (dtmax − dtp) min(0.2, σ − 1)`, at most `5 dtp` and `dtmax`; otherwise
//!   `dt = dtp − (dtp − dtmin)(1 − σ)`, within `[dtmin, dtmax]` (`dtforce`: `dt = dtmax`). With a
//!   must-point curve on `dtmax`, `dtmax = lc(t)` and a step that would pass the next of its
//!   points ends on it. A failed attempt is retried `max_retries` times, each time shorter by
//!   `dt₀ / (max_retries + 1)` (`dt₀` the step that failed first; `aggressiveness` 1: by the factor
//!   `cutback`); FEBio checks no `dtmin` there. When the retries are spent the run stops.
//!
//! Which of the converged steps the logfiles get is FEBio's `output_level` (`logfile`).
use super::{FemError, Problem, StepResult, MAX_RUN_ITERATIONS};
use crate::fem::{Model, QuasiNewton};

/// FEBio's `FETimeStepController` state.
#[derive(Clone)]
struct Stepper {
    /// The next step's size (FEBio's `m_step->m_dt`).
    dt: f64,
    /// The last step size before the must-point adjustment (`m_dtp`).
    dtp: f64,
    /// The linear cut-back of the current retries (`m_ddt`).
    ddt: f64,
    retries: usize,
    /// Must points (the `dtmax` curve's abscissae), the next one's index and whether the step
    /// under way ends on one (`m_next_must`, `m_nmust`).
    must: Vec<f64>,
    next_must: Option<usize>,
    on_must: bool,
}

impl Stepper {
    fn new(model: &Model) -> Self {
        let c = &model.control;
        Stepper {
            dt: c.step_size,
            dtp: c.step_size,
            ddt: 0.0,
            retries: 0,
            must: model.must_points(),
            next_must: None,
            on_must: false,
        }
    }

    /// FEBio's `AutoTimeStep(niter)` at time `t`, the run ending at `t_end`.
    fn auto_time_step(&mut self, model: &Model, q: &QuasiNewton, t: f64, niter: usize) {
        let c = &model.control;
        let mut dtn = self.dtp.max(c.dtmin);
        let dtmax = match c.dtmax_curve {
            Some(k) => model.curves[k].value(t),
            None => c.dtmax,
        };
        if q.dtforce {
            dtn = dtmax;
        } else if niter > 0 {
            let scale = (c.opt_iter as f64 / niter as f64).sqrt();
            if scale >= 1.0 {
                dtn += (dtmax - dtn) * (scale - 1.0).min(0.2);
                dtn = dtn.min(5.0 * self.dtp);
                if dtmax > 0.0 {
                    dtn = dtn.min(dtmax);
                }
            } else {
                dtn -= (dtn - c.dtmin) * (1.0 - scale);
                if c.dtmin > 0.0 {
                    dtn = dtn.max(c.dtmin);
                }
                if dtmax > 0.0 {
                    dtn = dtn.min(dtmax);
                }
            }
        } else {
            if c.dtmin > 0.0 {
                dtn = dtn.max(c.dtmin);
            }
            if dtmax > 0.0 {
                dtn = dtn.min(dtmax);
            }
        }
        self.dtp = dtn;
        let t_end = model.end_time();
        if !self.must.is_empty() {
            dtn = self.check_must_points(t, dtn, t_end);
        }
        if t + dtn > t_end {
            dtn = t_end - t;
        }
        self.dt = dtn;
    }

    /// FEBio's `CheckMustPoints`: `dt` shortened to land on the next must point it would pass.
    fn check_must_points(&mut self, t: f64, dt: f64, t_end: f64) -> f64 {
        let eps = t_end * 1e-12;
        self.on_must = false;
        let next = match self.next_must {
            Some(k) => k,
            None => {
                let k = self.must.iter().take_while(|&&m| m < t + eps).count();
                self.next_must = Some(k);
                k
            }
        };
        let Some(&tmust) = self.must.get(next) else {
            return dt;
        };
        if tmust < t + dt + eps {
            self.on_must = true;
            self.next_must = Some(next + 1);
            return tmust - t;
        }
        dt
    }

    /// FEBio's `Retry`: the next attempt's shorter step.
    fn retry(&mut self, max_retries: usize, q: &QuasiNewton, cutback: f64) {
        if self.retries == 0 {
            self.ddt = self.dt / (max_retries + 1) as f64;
        }
        let dtn = if q.aggressiveness == 0 {
            self.dt - self.ddt
        } else {
            self.dt * cutback
        };
        self.retries += 1;
        if self.on_must {
            self.next_must = self.next_must.map(|k| k - 1);
            self.on_must = false;
        }
        self.dtp = dtn;
        self.dt = dtn;
    }

    /// The step sizes of every attempt the stepper allows at a first step of size `h`, largest
    /// first (for `Problem::first_step_inverts`).
    fn first_step_sizes(&self, h: f64, model: &Model, q: &QuasiNewton) -> Vec<f64> {
        let c = &model.control;
        let mut probe = self.clone();
        probe.dt = h;
        let mut dts = vec![h];
        while c.time_stepper && probe.retries < c.max_retries {
            probe.retry(c.max_retries, q, c.cutback);
            if probe.dt <= 0.0 {
                break;
            }
            dts.push(probe.dt);
        }
        dts
    }
}

/// Steps `model` from the undeformed state `u` to its end time as FEBio does, calling
/// `on_step` with every converged step; the steps and cut-backs taken.
pub(super) fn febio_steps(
    p: &mut Problem,
    u: &mut Vec<f64>,
    q: &QuasiNewton,
    on_step: &mut impl FnMut(&StepResult),
) -> Result<(usize, usize), FemError> {
    let model = p.model;
    let c = &model.control;
    let t_end = model.end_time();
    let eps = t_end * 1e-7;
    let mut stepper = Stepper::new(model);
    let mut t = 0.0;
    if c.time_stepper {
        stepper.auto_time_step(model, q, t, 0);
    }
    let (mut step, mut cutbacks, mut reform) = (0usize, 0usize, true);
    let mut run_iterations = 0usize;
    while t_end - t > eps {
        let t_new = if t + stepper.dt > t_end {
            t_end
        } else {
            t + stepper.dt
        };
        let h = t_new - t;
        if step == 0 && stepper.retries == 0 {
            let dts = stepper.first_step_sizes(h, model, q);
            if let Some(f) = p.first_step_inverts(u, &dts) {
                let last = f.attempts[f.attempts.len() - 1].0;
                return Err(FemError::NoConvergence {
                    step: 1,
                    time: last,
                    dt: last,
                    reason: p.first_step_reason(
                        &f,
                        c.time_stepper,
                        "FEBio's linear cut-back by max_retries",
                    ),
                    history: vec![f.record],
                });
            }
        }
        let saved = u.clone();
        let mut history = Vec::new();
        let attempt = p.quasi_newton(u, t_new, q, reform, &mut history);
        run_iterations += history.len();
        if run_iterations > MAX_RUN_ITERATIONS {
            return Err(FemError::NoConvergence {
                step: step + 1,
                time: t_new,
                dt: h,
                reason: format!(
                    "the run has taken {run_iterations} iterations, more than the \
                     {MAX_RUN_ITERATIONS} one run may take (fem::solver::MAX_RUN_ITERATIONS)"
                ),
                history,
            });
        }
        match attempt {
            Ok((a, niter)) => {
                t = t_new;
                step += 1;
                stepper.retries = 0;
                reform = false;
                on_step(&p.step_result(step, t, u, &a, history));
                if c.time_stepper && t + eps < t_end {
                    stepper.auto_time_step(model, q, t, niter);
                }
            }
            Err(fail) => {
                *u = saved;
                reform = true;
                cutbacks += 1;
                let mut reason = fail.reason();
                if !c.time_stepper {
                    reason.push_str(
                        " (the file has no <time_stepper>: as FEBio, steps are exactly step_size \
                         and the first that fails stops the run)",
                    );
                } else if stepper.retries >= c.max_retries {
                    reason.push_str(&format!(
                        " (after {} retries, FEBio's max_retries)",
                        stepper.retries
                    ));
                }
                if !c.time_stepper || stepper.retries >= c.max_retries {
                    return Err(FemError::NoConvergence {
                        step: step + 1,
                        time: t_new,
                        dt: h,
                        reason,
                        history,
                    });
                }
                stepper.retry(c.max_retries, q, c.cutback);
            }
        }
    }
    Ok((step, cutbacks))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::{Control, Extend, Interpolation, LoadCurve};

    fn model(control: Control) -> Model {
        Model {
            control,
            ..Model::default()
        }
    }

    #[test]
    fn retries_cut_back_linearly_by_the_first_failed_step() {
        let m = model(Control {
            max_retries: 4,
            step_size: 0.1,
            ..Control::default()
        });
        let q = QuasiNewton::default();
        let s = Stepper::new(&m);
        let dts = s.first_step_sizes(0.1, &m, &q);
        let want = [0.1, 0.08, 0.06, 0.04, 0.02];
        assert_eq!(dts.len(), want.len());
        for (a, b) in dts.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{dts:?}");
        }
        let aggressive = QuasiNewton {
            aggressiveness: 1,
            ..q
        };
        let dts = s.first_step_sizes(0.1, &m, &aggressive);
        assert!((dts[2] - 0.025).abs() < 1e-15, "{dts:?}");
    }

    #[test]
    fn the_step_grows_toward_dtmax_and_shrinks_toward_dtmin_by_febios_rule() {
        let m = model(Control {
            time_steps: 100,
            step_size: 0.01,
            dtmin: 0.001,
            dtmax: 0.1,
            opt_iter: 10,
            ..Control::default()
        });
        let q = QuasiNewton::default();
        let mut s = Stepper::new(&m);
        // σ = √(10/5) ≈ 1.414: dt = 0.01 + 0.09 · 0.2.
        s.auto_time_step(&m, &q, 0.0, 5);
        assert!((s.dt - 0.028).abs() < 1e-15, "{}", s.dt);
        // σ = √(10/40) = 0.5: dt = 0.028 − (0.028 − 0.001) · 0.5.
        s.auto_time_step(&m, &q, 0.1, 40);
        assert!((s.dt - 0.0145).abs() < 1e-15, "{}", s.dt);
    }

    #[test]
    fn steps_land_on_must_points_and_a_retry_aims_at_the_same_point_again() {
        let mut m = model(Control {
            time_steps: 10,
            step_size: 0.1,
            dtmax: 0.0,
            dtmax_curve: Some(0),
            ..Control::default()
        });
        m.curves.push(LoadCurve {
            points: vec![(0.0, 0.3), (0.25, 0.3), (1.0, 0.3)],
            interpolation: Interpolation::Linear,
            extend: Extend::Constant,
        });
        let q = QuasiNewton::default();
        let mut s = Stepper::new(&m);
        s.auto_time_step(&m, &q, 0.0, 0);
        assert!((s.dt - 0.1).abs() < 1e-15);
        s.auto_time_step(&m, &q, 0.2, 1);
        // Growth to 0.1 + 0.2 · 0.2 = 0.14 would pass 0.25: the step ends there.
        assert!((s.dt - 0.05).abs() < 1e-12, "{}", s.dt);
        s.retry(5, &q, 0.5);
        assert_eq!(s.next_must, Some(1));
        s.auto_time_step(&m, &q, 0.2 + s.dt, 3);
        assert!(s.on_must);
    }
}
