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
//! A complete run reaches t = 0.5 either way.

use super::inputs::{StiffnessSweep, SweepPath};
use crate::chapter::{ChapterError, Context};
use crate::mg_model::contraction::{ContinuedSpec, FeResult, FeSpec};
use crate::mg_model::imaging::Placement;
use crate::mg_model::relaxed::RunResult;
use crate::mg_model::{cached_continuation, cached_contraction, MgModel};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One modulus of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub youngs_modulus_mpa: f64,
    pub reached_time: f64,
    /// Mean strains (3D, 2D curved, linearized) and the fascicles behind each.
    pub strain_3d: Option<(f64, usize)>,
    pub strain_curved: Option<(f64, usize)>,
    pub strain_linearized: Option<(f64, usize)>,
}

fn mean(pairs: &[(f64, f64)]) -> Option<(f64, usize)> {
    if pairs.is_empty() {
        return None;
    }
    let s: f64 = pairs.iter().map(|(r, c)| (c - r) / r).sum();
    Some((s / pairs.len() as f64, pairs.len()))
}

/// The mean strains of one contracted image (see the module documentation).
pub fn strains(p: &Placement) -> [Option<(f64, usize)>; 3] {
    let rel = &p.pair.relaxed.fascicles;
    let con = &p.pair.contracted.fascicles;
    let mut three_d = Vec::new();
    let mut curved = Vec::new();
    let mut linear = Vec::new();
    for (r, c) in rel.iter().zip(con) {
        if r.fraction_in_fov <= 0.0 {
            continue;
        }
        three_d.push((r.length_3d_mm, c.length_3d_mm));
        if c.fraction_in_fov > 0.0 {
            curved.push((r.curved.length_mm, c.curved.length_mm));
        }
        if let (Ok(a), Ok(b)) = (&r.linearized, &c.linearized) {
            linear.push((a.length_mm, b.length_mm));
        }
    }
    [mean(&three_d), mean(&curved), mean(&linear)]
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
        if fe.failure.is_none() && (fe.reached_time - half).abs() < 1e-9 {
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
            let _ = continue_chain_from(ctx, base, so_far, relaxed, chain, settings);
        });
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
    let point = |e: f64, p: &Placement, reached: f64| {
        let [a, b, c] = strains(p);
        SweepPoint {
            youngs_modulus_mpa: e,
            reached_time: reached,
            strain_3d: a,
            strain_curved: b,
            strain_linearized: c,
        }
    };
    let mut out = vec![point(original, base, model.contraction().reached_time)];
    let runs: Vec<Result<FeResult, ChapterError>> = match settings.path {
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
            moduli
                .iter()
                .map(|&e| {
                    by_modulus
                        .iter()
                        .find(|(m, _)| *m == e)
                        .map(|(_, fe)| fe.clone())
                        .ok_or_else(|| {
                            ChapterError::compute("ch4/stiffness", "a modulus not swept")
                        })
                })
                .collect()
        }
        // The swept runs are independent: solved two at a time (each is deterministic, and the
        // results are used in the order of `moduli`).
        SweepPath::Ramp => moduli
            .par_iter()
            .map(|&e| {
                // The strains are read at the evaluation activation: the ramp stops there.
                let mut spec = model.contraction_spec(e);
                spec.end_time = model.inputs.fe.evaluation_time();
                cached_contraction(ctx, "ch4/fe_stiffness", &spec, &model.relaxed)
                    .map_err(ChapterError::from)
            })
            .collect(),
    };
    for (&e, fe) in moduli.iter().zip(runs) {
        let fe = fe?;
        let reached = fe.reached_time;
        let swept = model.with_contraction(fe, model.is_calibrated());
        let placed = swept
            .image(&[base.probe], &swept.imaging_options())
            .map_err(|err| ChapterError::compute("ch4/stiffness", err))?;
        let p = &placed[0];
        out.push(if p.contracted {
            point(e, p, reached)
        } else {
            SweepPoint {
                youngs_modulus_mpa: e,
                reached_time: reached,
                strain_3d: None,
                strain_curved: None,
                strain_linearized: None,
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
        for (key, v) in [
            ("strain_3d_pct", p.strain_3d),
            ("strain_curved_pct", p.strain_curved),
            ("strain_linearized_pct", p.strain_linearized),
        ] {
            if let Some((m, _)) = v {
                q.add(
                    &format!("{pre}.{key}"),
                    "%",
                    100.0 * m,
                    "mean fascicle strain (Eq. 6) at the optimal location",
                    Tolerance::SOLVER,
                );
            }
        }
    }
}

/// Figure 4.11's numbers as a table (one row per modulus).
pub fn table(sweep: &[SweepPoint]) -> crate::report::Table {
    use crate::report::{Cell, Table};
    let mut t = Table::new(
        "ch4.stiffness",
        "Aponeurosis stiffness and mean fascicle strain at [15, 5] (§4.3.7, §4.4.5, Figure 4.11)",
        "Mean strain ε = (L_contracted − L_relaxed)/L_relaxed over the fascicles in the relaxed FOV, 50 % activation, on the muscle the contracted states come from (the labelled calibration when table ch4.fe shows one). The original modulus's row is the model's own run (to t = 1); each swept run stops at the evaluation activation, so 0.5 means complete. Not run when the base contraction does not reach 50 % activation.",
        &["Young's modulus (MPa)", "FE time reached", "3D (%)", "2D curved (%)", "linearized (%)"],
    );
    if sweep.is_empty() {
        t.row(
            "not run",
            vec![
                Cell::text("the base contraction did not reach 50 % activation"),
                Cell::text(""),
                Cell::text(""),
                Cell::text(""),
            ],
        );
    }
    for p in sweep {
        let pre = format!("ch4.stiffness.e{}", p.youngs_modulus_mpa);
        let cell = |key: &str, v: Option<(f64, usize)>| match v {
            Some(_) => Cell::value(format!("{pre}.{key}"), 2),
            None => Cell::text("—"),
        };
        t.row(
            &format!("{}", p.youngs_modulus_mpa),
            vec![
                Cell::value(format!("{pre}.reached_time"), 3),
                cell("strain_3d_pct", p.strain_3d),
                cell("strain_curved_pct", p.strain_curved),
                cell("strain_linearized_pct", p.strain_linearized),
            ],
        );
    }
    t.command = super::COMMAND.into();
    t.inputs = vec![super::INPUTS.into(), super::MODEL_INPUTS.into()];
    t
}
