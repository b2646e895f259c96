//! The aponeurosis stiffness sweep of §4.3.7 (Figure 4.11): the contraction rerun with the
//! aponeurosis Young's modulus E of `[stiffness_sweep]` (the Mooney-Rivlin c1 = E/(4(1+ν)) and the
//! bulk modulus scaled with it), and the mean fascicle strain (Equation 6,
//! `ε = (L_contracted − L_relaxed) / L_relaxed`) at the optimal location for the 3D, 2D curved and
//! linearized lengths, over the fascicles in the relaxed FOV followed into the contracted image
//! (fascicle tracking; §4.4.5 notes no fascicle was ≥ 75 % present in both states there).
//! The sweep needs the base contraction: when it did not reach the evaluation activation, the
//! sweep is not run (its FE solves would fail the same way) and says so. When the contracted
//! states come from the labelled calibration (`[fe.calibration]`), so do the sweep's runs.
//!
//! Each modulus's state at the evaluation activation (where the strains are read) is reached by
//! `[stiffness_sweep] path`:
//! - `continuation` (default): the base run's equilibrium at the evaluation activation is
//!   continued in the aponeurosis modulus with the loads and the activation held
//!   (`fem::continuation`; the materials are hyperelastic, so the equilibrium at a given load does
//!   not depend on the path to it), outward along two chains ([`chains`]: 1000 → 100 → 50 and
//!   1000 → 10⁴ → 10⁵ MPa for the text's moduli), each modulus from the converged state of its
//!   neighbour nearer the original;
//! - `ramp`: the contraction solved again from t = 0 to the evaluation activation per modulus, as
//!   the text reran FEBio.
//!
//! A modulus the continuation cannot reach (on the Table 4.2 B model, 50 MPa from 100 MPa) is
//! solved by the ramp instead, and the table says so. A complete run reaches t = 0.5 either way.

use super::inputs::{StiffnessSweep, SweepPath};
use crate::chapter::{ChapterError, Context};
use crate::mg_model::contraction::{ContinuedSpec, FeResult, FeSpec};
use crate::mg_model::imaging::Placement;
use crate::mg_model::relaxed::RunResult;
use crate::mg_model::{cached_continuation, cached_contraction, MgModel};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A mean fascicle strain (Equation 6) and the fascicles behind it in each state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStrain {
    pub strain: f64,
    pub n_relaxed: usize,
    pub n_contracted: usize,
}

/// The 3D, 2D curved and linearized mean strains of one definition.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Strains {
    pub three_d: Option<MeanStrain>,
    pub curved: Option<MeanStrain>,
    pub linearized: Option<MeanStrain>,
}

impl Strains {
    /// The three strains with the names the quantities and the figure's data use.
    pub fn named(&self) -> [(&'static str, Option<MeanStrain>); 3] {
        [
            ("3d", self.three_d),
            ("curved", self.curved),
            ("linearized", self.linearized),
        ]
    }
}

/// How a modulus's state at the evaluation activation was reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Route {
    /// The model's own run (the original modulus).
    Model,
    /// Continued in the modulus from its neighbour's state (`path = "continuation"`).
    Continuation,
    /// The whole ramp to the evaluation activation (`path = "ramp"`, the text's way).
    Ramp,
    /// The whole ramp, because the continuation stopped short of this modulus.
    RampAfterContinuation,
}

impl Route {
    pub fn describe(self) -> &'static str {
        match self {
            Route::Model => "the model's run",
            Route::Continuation => "continuation",
            Route::Ramp => "ramp",
            Route::RampAfterContinuation => "ramp (the continuation stopped short)",
        }
    }
}

/// One modulus of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub youngs_modulus_mpa: f64,
    pub route: Route,
    pub reached_time: f64,
    /// The text's strains (§4.5): each state's mean length over its own FOV set.
    pub window: Strains,
    /// Beyond the text: the mean of the per-fascicle strains of the relaxed FOV set, followed.
    pub tracked: Strains,
}

/// `mean(contracted) / mean(relaxed) − 1` over two sets of lengths (window tracking).
fn window_strain(relaxed: &[f64], contracted: &[f64]) -> Option<MeanStrain> {
    if relaxed.is_empty() || contracted.is_empty() {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Some(MeanStrain {
        strain: mean(contracted) / mean(relaxed) - 1.0,
        n_relaxed: relaxed.len(),
        n_contracted: contracted.len(),
    })
}

/// The mean of `(l_c − l_r) / l_r` over pairs of one fascicle's lengths (fascicle tracking).
fn tracked_strain(pairs: &[(f64, f64)]) -> Option<MeanStrain> {
    if pairs.is_empty() {
        return None;
    }
    let s: f64 = pairs.iter().map(|(r, c)| (c - r) / r).sum();
    Some(MeanStrain {
        strain: s / pairs.len() as f64,
        n_relaxed: pairs.len(),
        n_contracted: pairs.len(),
    })
}

/// The mean strains of one placement, by both definitions, over the fascicles that pass the
/// filters of §4.3.6 (relaxed length ≤ 75 mm; Table 4.3's sets) and are in the FOV (fraction
/// > 0: §4.4.5 finds none present ≥ 75 % in both states at the optimal location).
///
/// - `window` (the text, §4.5: "We calculated the mean strain using the average fascicle lengths
///   in the FOV, which were not the same fascicles at rest or activated"): Equation 6 applied to
///   the mean lengths, `ε = L̄_c / L̄_r − 1`, each mean over that state's own in-FOV set (for the
///   linearized lengths, those of them that could be linearized).
/// - `tracked` (beyond the text; the model can follow a fascicle): the mean of each relaxed
///   in-FOV fascicle's own strain, for the 2D curved lengths over those still in the FOV when
///   contracted, for the linearized over those linearized in both states.
pub fn strains(p: &Placement) -> (Strains, Strains) {
    let (rel, con) = (&p.pair.relaxed.fascicles, &p.pair.contracted.fascicles);
    let passes = p.table.relaxed_records.iter().map(|r| r.passes_filters);
    let in_fov = |f: &crate::ultrasound::measure::FascicleMeasurement| f.fraction_in_fov > 0.0;
    let mut window = [
        [Vec::new(), Vec::new()],
        [Vec::new(), Vec::new()],
        [Vec::new(), Vec::new()],
    ];
    let mut tracked = [Vec::new(), Vec::new(), Vec::new()];
    for ((r, c), ok) in rel.iter().zip(con).zip(passes) {
        if !ok {
            continue;
        }
        for (state, f) in [r, c].into_iter().enumerate() {
            if in_fov(f) {
                window[0][state].push(f.length_3d_mm);
                window[1][state].push(f.curved.length_mm);
                if let Ok(l) = &f.linearized {
                    window[2][state].push(l.length_mm);
                }
            }
        }
        if !in_fov(r) {
            continue;
        }
        tracked[0].push((r.length_3d_mm, c.length_3d_mm));
        if in_fov(c) {
            tracked[1].push((r.curved.length_mm, c.curved.length_mm));
        }
        if let (Ok(a), Ok(b)) = (&r.linearized, &c.linearized) {
            tracked[2].push((a.length_mm, b.length_mm));
        }
    }
    let [w3, wc, wl] = window.map(|[r, c]| window_strain(&r, &c));
    let [t3, tc, tl] = tracked.map(|pairs| tracked_strain(&pairs));
    (
        Strains {
            three_d: w3,
            curved: wc,
            linearized: wl,
        },
        Strains {
            three_d: t3,
            curved: tc,
            linearized: tl,
        },
    )
}

/// The continuation chains of the sweep: outward from the original modulus, the moduli below it
/// in descending order and those above (or equal) in ascending order, so that each is continued
/// from its neighbour nearer the original (at most the gap between neighbours, instead of the
/// whole distance from the original).
pub fn chains(original: f64, moduli: &[f64]) -> Vec<Vec<f64>> {
    let mut below: Vec<f64> = moduli.iter().copied().filter(|&e| e < original).collect();
    let mut above: Vec<f64> = moduli.iter().copied().filter(|&e| e >= original).collect();
    below.sort_by(|a, b| b.total_cmp(a));
    above.sort_by(|a, b| a.total_cmp(b));
    below.dedup();
    above.dedup();
    [below, above]
        .into_iter()
        .filter(|c| !c.is_empty())
        .collect()
}

/// Continues the contraction's evaluation state along one chain of moduli: each from the last
/// modulus of the chain that converged (the contraction itself at first).
pub fn continue_chain(
    ctx: &Context,
    model: &MgModel,
    chain: &[f64],
    settings: &StiffnessSweep,
) -> Result<Vec<(f64, FeResult)>, ChapterError> {
    let original = model.inputs.fe.aponeurosis.youngs_modulus_mpa;
    continue_chain_from(
        ctx,
        &model.contraction_spec(original),
        model.contraction(),
        &model.relaxed,
        chain,
        settings,
    )
}

/// [`continue_chain`] from the run `base` (its result `start`, which needs only its evaluation
/// state) of the relaxed run `relaxed`.
fn continue_chain_from(
    ctx: &Context,
    base: &FeSpec,
    start: &FeResult,
    relaxed: &RunResult,
    chain: &[f64],
    settings: &StiffnessSweep,
) -> Result<Vec<(f64, FeResult)>, ChapterError> {
    let half = base.fe.evaluation_time();
    let mut from = start.clone();
    let mut path = Vec::new();
    let mut out = Vec::new();
    for &e in chain {
        path.push(e);
        let spec = ContinuedSpec {
            base: base.clone(),
            path_e_mpa: path.clone(),
            initial_step: settings.continuation_step,
            min_step: settings.continuation_min_step,
        };
        let fe = cached_continuation(ctx, "ch4/fe_stiffness_continued", &spec, &from, relaxed)?;
        if reached(&fe, half) {
            from = fe.clone();
        } else {
            path.pop();
        }
        out.push((e, fe));
    }
    Ok(out)
}

/// The sweep's continuations started from a contraction's evaluation state while the rest of
/// its ramp is still being solved (`mg_model::EvaluationWork`): the same cached steps that
/// [`sweep`] reads back afterwards (errors are left for it to report). Only for `path =
/// "continuation"`, and only for the run at the original modulus.
pub fn prefetch(
    ctx: &Context,
    settings: &StiffnessSweep,
    base: &FeSpec,
    so_far: &FeResult,
    relaxed: &RunResult,
) {
    if settings.path != SweepPath::Continuation
        || base.aponeurosis_e_mpa != base.fe.aponeurosis.youngs_modulus_mpa
    {
        return;
    }
    chains(base.aponeurosis_e_mpa, &settings.youngs_moduli_mpa)
        .par_iter()
        .for_each(|chain| {
            let Ok(continued) = continue_chain_from(ctx, base, so_far, relaxed, chain, settings)
            else {
                return;
            };
            let half = base.fe.evaluation_time();
            for (e, fe) in continued {
                if !reached(&fe, half) {
                    let spec = ramp_spec(FeSpec {
                        aponeurosis_e_mpa: e,
                        ..base.clone()
                    });
                    let _ = cached_contraction(ctx, RAMP_STEP, &spec, relaxed);
                }
            }
        });
}

/// The cached step of a swept modulus solved over the whole ramp.
const RAMP_STEP: &str = "ch4/fe_stiffness";

/// Whether a swept run reached the evaluation activation `half` without failing.
fn reached(fe: &FeResult, half: f64) -> bool {
    fe.failure.is_none() && (fe.reached_time - half).abs() < 1e-9
}

/// The contraction `spec` stopped at the evaluation activation, where the strains are read.
fn ramp_spec(mut spec: FeSpec) -> FeSpec {
    spec.end_time = spec.fe.evaluation_time();
    spec
}

/// Runs the sweep (the original modulus first) when the base model contracted.
pub fn sweep(
    ctx: &Context,
    model: &MgModel,
    base: &Placement,
    settings: &StiffnessSweep,
) -> Result<Vec<SweepPoint>, ChapterError> {
    let moduli = &settings.youngs_moduli_mpa;
    if model.contracted.is_none() {
        return Ok(Vec::new());
    }
    let original = model.inputs.fe.aponeurosis.youngs_modulus_mpa;
    let point = |e: f64, route: Route, p: &Placement, reached: f64| {
        let (window, tracked) = strains(p);
        SweepPoint {
            youngs_modulus_mpa: e,
            route,
            reached_time: reached,
            window,
            tracked,
        }
    };
    let mut out = vec![point(
        original,
        Route::Model,
        base,
        model.contraction().reached_time,
    )];
    let half = model.inputs.fe.evaluation_time();
    // A modulus solved over the whole ramp (the text's way).
    let ramp = |e: f64| {
        cached_contraction(
            ctx,
            RAMP_STEP,
            &ramp_spec(model.contraction_spec(e)),
            &model.relaxed,
        )
        .map_err(ChapterError::from)
    };
    let runs: Vec<Result<(FeResult, Route), ChapterError>> = match settings.path {
        SweepPath::Continuation => {
            // The two chains (below and above the original modulus) are independent: solved
            // side by side (each is deterministic), the results used in the order of `moduli`.
            let chains = chains(original, moduli);
            let solved: Vec<Result<Vec<(f64, FeResult)>, ChapterError>> = chains
                .par_iter()
                .map(|chain| continue_chain(ctx, model, chain, settings))
                .collect();
            let mut by_modulus = Vec::new();
            for chain in solved {
                by_modulus.extend(chain?);
            }
            // A modulus the continuation cannot reach is solved over the whole ramp (started
            // by `prefetch` when the base contraction was solved in this build).
            moduli
                .iter()
                .map(|&e| {
                    let fe = by_modulus
                        .iter()
                        .find(|(m, _)| *m == e)
                        .map(|(_, fe)| fe.clone())
                        .ok_or_else(|| {
                            ChapterError::compute("ch4/stiffness", "a modulus not swept")
                        })?;
                    if reached(&fe, half) {
                        Ok((fe, Route::Continuation))
                    } else {
                        Ok((ramp(e)?, Route::RampAfterContinuation))
                    }
                })
                .collect()
        }
        // The swept runs are independent: solved two at a time (each is deterministic, and the
        // results are used in the order of `moduli`).
        SweepPath::Ramp => moduli
            .par_iter()
            .map(|&e| Ok((ramp(e)?, Route::Ramp)))
            .collect(),
    };
    for (&e, run) in moduli.iter().zip(runs) {
        let (fe, route) = run?;
        let reached = fe.reached_time;
        let swept = model.with_contraction(fe, model.is_calibrated());
        let placed = swept
            .image(&[base.probe], &swept.imaging_options())
            .map_err(|err| ChapterError::compute("ch4/stiffness", err))?;
        let p = &placed[0];
        out.push(if p.contracted {
            point(e, route, p, reached)
        } else {
            SweepPoint {
                youngs_modulus_mpa: e,
                route,
                reached_time: reached,
                window: Strains::default(),
                tracked: Strains::default(),
            }
        });
    }
    Ok(out)
}

/// `ch4.stiffness.*`: per modulus `e<E>` the reached time and the three mean strains (%).
pub fn add_quantities(
    q: &mut crate::report::Registry,
    sweep: &[SweepPoint],
    settings: &StiffnessSweep,
) {
    use crate::report::Tolerance;
    q.add(
        "ch4.stiffness.by_continuation",
        "1",
        f64::from(u8::from(settings.path == SweepPath::Continuation)),
        "1 when the swept states come from the continuation in the modulus, 0 from full ramps",
        Tolerance::EXACT,
    );
    q.add(
        "ch4.stiffness.moduli_run",
        "moduli",
        sweep.len() as f64,
        "aponeurosis moduli whose contraction was run (0 when the base contraction is missing)",
        Tolerance::EXACT,
    );
    for p in sweep {
        let pre = format!("ch4.stiffness.e{}", p.youngs_modulus_mpa);
        q.add(
            &format!("{pre}.reached_time"),
            "1",
            p.reached_time,
            "FE time reached",
            Tolerance::SOLVER,
        );
        q.add(
            &format!("{pre}.by_ramp"),
            "1",
            f64::from(u8::from(matches!(
                p.route,
                Route::Ramp | Route::RampAfterContinuation
            ))),
            "1 when this modulus's state comes from the whole load ramp (the text's way)",
            Tolerance::EXACT,
        );
        for (prefix, strains, what) in [
            ("strain", &p.window, "the text's mean fascicle strain (Eq. 6 on each state's mean length over its own FOV set) at the optimal location"),
            ("tracked_strain", &p.tracked, "mean of the per-fascicle strains of the relaxed FOV set followed into the contracted image (beyond the text) at the optimal location"),
        ] {
            for (name, v) in strains.named() {
                if let Some(m) = v {
                    q.add(
                        &format!("{pre}.{prefix}_{name}_pct"),
                        "%",
                        100.0 * m.strain,
                        &format!("{name}: {what}"),
                        Tolerance::SOLVER,
                    );
                }
            }
        }
        if let Some(m) = p.window.three_d {
            for (state, n) in [("relaxed", m.n_relaxed), ("contracted", m.n_contracted)] {
                q.add(
                    &format!("{pre}.n_in_fov_{state}"),
                    "fascicles",
                    n as f64,
                    &format!("filtered fascicles in the {state} FOV (the 3D strain's set)"),
                    Tolerance::EXACT,
                );
            }
        }
    }
}

/// Figure 4.11's numbers as a table (one row per modulus): the text's strains, the fascicles
/// behind them, and the tracked strains beside them.
pub fn table(sweep: &[SweepPoint]) -> crate::report::Table {
    use crate::report::{Cell, Table};
    let mut t = Table::new(
        "ch4.stiffness",
        "Aponeurosis stiffness and mean fascicle strain at [15, 5] (§4.3.7, §4.4.5, Figure 4.11)",
        "The text's strain (§4.5): ε = L̄_contracted / L̄_relaxed − 1, each mean over the fascicles of ≤ 75 mm relaxed length (§4.3.6) in that state's FOV, which are not the same fascicles (window tracking; no fascicle is ≥ 75 % present in both states here, §4.4.5); the linearized means over those of them that could be linearized. Beyond the text, \"tracked\": the mean of each relaxed in-FOV fascicle's own strain, followed into the contracted image. 50 % activation, on the muscle the contracted states come from (the labelled calibration when table ch4.fe shows one). The original modulus's row is the model's own run (to t = 1); each swept run stops at the evaluation activation, so 0.5 means complete. Reached by: the continuation in the modulus from its neighbour's state, or, where that stops short, the whole load ramp to 50 % activation, as the text reran FEBio. Not run when the base contraction does not reach 50 % activation.",
        &[
            "Young's modulus (MPa)",
            "reached by",
            "FE time reached",
            "fascicles in FOV, relaxed / contracted",
            "3D (%)",
            "2D curved (%)",
            "linearized (%)",
            "tracked 3D (%)",
            "tracked 2D curved (%)",
            "tracked linearized (%)",
        ],
    );
    if sweep.is_empty() {
        let mut cells = vec![Cell::text(
            "the base contraction did not reach 50 % activation",
        )];
        cells.extend((0..8).map(|_| Cell::text("")));
        t.row("not run", cells);
    }
    for p in sweep {
        let pre = format!("ch4.stiffness.e{}", p.youngs_modulus_mpa);
        let counts = match p.window.three_d {
            Some(m) => Cell::text(format!("{} / {}", m.n_relaxed, m.n_contracted)),
            None => Cell::text("—"),
        };
        let mut cells = vec![
            Cell::text(p.route.describe()),
            Cell::value(format!("{pre}.reached_time"), 3),
            counts,
        ];
        for (prefix, strains) in [("strain", &p.window), ("tracked_strain", &p.tracked)] {
            for (name, v) in strains.named() {
                cells.push(match v {
                    Some(_) => Cell::value(format!("{pre}.{prefix}_{name}_pct"), 2),
                    None => Cell::text("—"),
                });
            }
        }
        t.row(&format!("{}", p.youngs_modulus_mpa), cells);
    }
    t.command = super::COMMAND.into();
    t.inputs = vec![super::INPUTS.into(), super::MODEL_INPUTS.into()];
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_texts_strain_is_a_ratio_of_each_states_own_mean() {
        // Relaxed set of three, contracted set of two other fascicles (window tracking).
        let m = window_strain(&[50.0, 60.0, 70.0], &[45.0, 51.0]).unwrap();
        assert!((m.strain - (48.0 / 60.0 - 1.0)).abs() < 1e-15);
        assert_eq!((m.n_relaxed, m.n_contracted), (3, 2));
        assert!(window_strain(&[], &[45.0]).is_none());
        assert!(window_strain(&[45.0], &[]).is_none());
    }

    #[test]
    fn the_tracked_strain_averages_each_fascicles_own_strain() {
        // One short fascicle that lengthens ninefold dominates the mean of ratios; the text's
        // ratio of means is much less sensitive to it.
        let pairs = [(60.0, 54.0), (10.0, 90.0)];
        let t = tracked_strain(&pairs).unwrap();
        assert!((t.strain - 0.5 * (-0.1 + 8.0)).abs() < 1e-15);
        assert_eq!((t.n_relaxed, t.n_contracted), (2, 2));
        let w = window_strain(&[60.0, 10.0], &[54.0, 90.0]).unwrap();
        assert!((w.strain - (72.0 / 35.0 - 1.0)).abs() < 1e-15);
        assert!(tracked_strain(&[]).is_none());
    }
}
