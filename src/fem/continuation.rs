//! Equilibrium continuation in material parameters at a fixed time (for the aponeurosis stiffness
//! sweep of §4.3.7; beyond FEBio, which reruns the whole load history for every modulus).
//!
//! For hyperelastic materials whose active stress depends on the current stretch and activation
//! only (every material of `material`), the equilibrium at time `t` does not depend on the load
//! path, so the state of a model with other material parameters at `t` can be reached from a
//! converged state of this one at `t`, with the loads and boundary conditions held at their
//! values there: the materials are blended from the model's (`s = 0`) to the target (`s = 1`),
//!
//! `p(s) = p₀ (p₁/p₀)^s` for two positive values (log-uniform, so a modulus sweeps decades
//! evenly), `p₀ + s (p₁ − p₀)` otherwise,
//!
//! and each increment of `s` is solved by the solver's Newton iteration (the same tangent, line
//! search, indefinite-stiffness handling and convergence criteria as the time stepping, from the
//! model's `Control`). Step control mirrors the time stepping: the increment grows (×1.5 at most)
//! when a step needed at most `opt_iter` iterations, shrinks by `√(opt_iter/n)` otherwise, and is
//! cut by `cutback` when an attempt fails; after `max_retries` cut-backs of one step, or below
//! the smallest increment, the continuation stops with [`FemError::NoConvergence`].
//! Where the equilibrium is not unique (past an instability) the path followed decides which
//! branch is found, as it does for the time stepping.
use super::material::{CoupledMaterial, DevMaterial, FiberExpLinear, FiberExpPow, Material, Ogden};
use super::model::Model;
use super::muscle::MuscleParams;
use super::solver::{Problem, StepResult};
use super::FemError;
use nalgebra::Vector3;

/// Increments of the blending parameter `s ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationControl {
    /// First increment of `s`.
    pub initial_step: f64,
    /// Smallest increment before the continuation is declared failed.
    pub min_step: f64,
}

/// A finished continuation.
#[derive(Debug, Clone, PartialEq)]
pub struct Continued {
    /// The equilibrium with the target materials (its `step` is the number of increments).
    pub state: StepResult,
    /// Increments of `s` that converged.
    pub steps: usize,
    /// Cut-backs taken.
    pub cutbacks: usize,
}

fn mix(a: f64, b: f64, s: f64) -> f64 {
    if a == b {
        a
    } else if s >= 1.0 {
        b
    } else if a > 0.0 && b > 0.0 {
        a * (b / a).powf(s)
    } else {
        a + s * (b - a)
    }
}

fn mix_fibre(a: &FiberExpPow, b: &FiberExpPow, s: f64) -> FiberExpPow {
    FiberExpPow {
        alpha: mix(a.alpha, b.alpha, s),
        beta: mix(a.beta, b.beta, s),
        ksi: mix(a.ksi, b.ksi, s),
    }
}

fn mix_muscle(a: &MuscleParams, b: &MuscleParams, s: f64) -> Result<MuscleParams, String> {
    if a.activation != b.activation {
        return Err("the muscle activations differ (continuation holds the loads)".into());
    }
    Ok(MuscleParams {
        g1: mix(a.g1, b.g1, s),
        g2: mix(a.g2, b.g2, s),
        g3: mix(a.g3, b.g3, s),
        p1: mix(a.p1, b.p1, s),
        p2: mix(a.p2, b.p2, s),
        lofl: mix(a.lofl, b.lofl, s),
        smax: mix(a.smax, b.smax, s),
        lam_max: mix(a.lam_max, b.lam_max, s),
        activation: a.activation,
    })
}

fn mix_exp_linear(a: &FiberExpLinear, b: &FiberExpLinear, s: f64) -> FiberExpLinear {
    FiberExpLinear {
        c3: mix(a.c3, b.c3, s),
        c4: mix(a.c4, b.c4, s),
        c5: mix(a.c5, b.c5, s),
        lam1: mix(a.lam1, b.lam1, s),
    }
}

fn mix_dev(a: &DevMaterial, b: &DevMaterial, s: f64) -> Result<DevMaterial, String> {
    Ok(match (a, b) {
        (DevMaterial::Muscle(x), DevMaterial::Muscle(y)) => {
            DevMaterial::Muscle(mix_muscle(x, y, s)?)
        }
        (DevMaterial::MooneyRivlin { c1, c2 }, DevMaterial::MooneyRivlin { c1: d1, c2: d2 }) => {
            DevMaterial::MooneyRivlin {
                c1: mix(*c1, *d1, s),
                c2: mix(*c2, *d2, s),
            }
        }
        (DevMaterial::FiberExpPow(x), DevMaterial::FiberExpPow(y)) => {
            DevMaterial::FiberExpPow(mix_fibre(x, y, s))
        }
        (DevMaterial::FiberExpLinear(x), DevMaterial::FiberExpLinear(y)) => {
            DevMaterial::FiberExpLinear(mix_exp_linear(x, y, s))
        }
        (DevMaterial::Ogden(x), DevMaterial::Ogden(y)) if x.terms.len() == y.terms.len() => {
            DevMaterial::Ogden(Ogden {
                terms: x
                    .terms
                    .iter()
                    .zip(&y.terms)
                    .map(|(&(c, m), &(d, n))| (mix(c, d, s), mix(m, n, s)))
                    .collect(),
            })
        }
        (
            DevMaterial::VerondaWestmann { c1, c2 },
            DevMaterial::VerondaWestmann { c1: d1, c2: d2 },
        ) => DevMaterial::VerondaWestmann {
            c1: mix(*c1, *d1, s),
            c2: mix(*c2, *d2, s),
        },
        _ => return Err("constituents of different kinds".into()),
    })
}

fn mix_coupled(
    a: &CoupledMaterial,
    b: &CoupledMaterial,
    s: f64,
) -> Result<CoupledMaterial, String> {
    Ok(match (a, b) {
        (
            CoupledMaterial::NeoHookean { mu, lambda },
            CoupledMaterial::NeoHookean { mu: m2, lambda: l2 },
        ) => CoupledMaterial::NeoHookean {
            mu: mix(*mu, *m2, s),
            lambda: mix(*lambda, *l2, s),
        },
        (
            CoupledMaterial::FiberExpPow { fiber, lam0 },
            CoupledMaterial::FiberExpPow {
                fiber: f2,
                lam0: l2,
            },
        ) => CoupledMaterial::FiberExpPow {
            fiber: mix_fibre(fiber, f2, s),
            lam0: mix(*lam0, *l2, s),
        },
        (
            CoupledMaterial::StVenantKirchhoff { mu, lambda },
            CoupledMaterial::StVenantKirchhoff { mu: m2, lambda: l2 },
        ) => CoupledMaterial::StVenantKirchhoff {
            mu: mix(*mu, *m2, s),
            lambda: mix(*lambda, *l2, s),
        },
        (CoupledMaterial::FiberExpLinear(x), CoupledMaterial::FiberExpLinear(y)) => {
            CoupledMaterial::FiberExpLinear(mix_exp_linear(x, y, s))
        }
        _ => return Err("constituents of different kinds".into()),
    })
}

/// The material `s` of the way from `a` to `b` (see the module documentation); an error when the
/// two are not the same kind of material with the same constituents in the same order.
pub fn blend(a: &Material, b: &Material, s: f64) -> Result<Material, String> {
    match (a, b) {
        (Material::Uncoupled { k, parts }, Material::Uncoupled { k: k2, parts: p2 })
            if parts.len() == p2.len() =>
        {
            Ok(Material::Uncoupled {
                k: mix(*k, *k2, s),
                parts: parts
                    .iter()
                    .zip(p2)
                    .map(|(x, y)| mix_dev(x, y, s))
                    .collect::<Result<_, _>>()?,
            })
        }
        (Material::Coupled { parts }, Material::Coupled { parts: p2 })
            if parts.len() == p2.len() =>
        {
            Ok(Material::Coupled {
                parts: parts
                    .iter()
                    .zip(p2)
                    .map(|(x, y)| mix_coupled(x, y, s))
                    .collect::<Result<_, _>>()?,
            })
        }
        _ => Err("materials of different kinds or constituent counts".into()),
    }
}

fn blend_all(from: &[Material], to: &[Material], s: f64) -> Result<Vec<Material>, FemError> {
    from.iter()
        .zip(to)
        .enumerate()
        .map(|(i, (a, b))| {
            blend(a, b, s)
                .map_err(|e| FemError::Model(format!("continuation: material {}: {e}", i + 1)))
        })
        .collect()
}

/// From the equilibrium `start` (nodal displacements) of `model` at `time`, the equilibrium at
/// `time` with the materials `target` (one per model material, same kinds), by continuation in
/// the material parameters (see the module documentation).
pub fn continue_materials(
    model: &Model,
    time: f64,
    start: &[Vector3<f64>],
    target: &[Material],
    control: &ContinuationControl,
) -> Result<Continued, FemError> {
    if start.len() != model.nodes.len() {
        return Err(FemError::Model(format!(
            "continuation: {} start displacements for {} nodes",
            start.len(),
            model.nodes.len()
        )));
    }
    if target.len() != model.materials.len() {
        return Err(FemError::Model(format!(
            "continuation: {} target materials for {} model materials",
            target.len(),
            model.materials.len()
        )));
    }
    let valid = |x: f64| x.is_finite() && x > 0.0 && x <= 1.0;
    if !valid(control.initial_step) || !valid(control.min_step) {
        return Err(FemError::Model(format!(
            "continuation: initial_step {} and min_step {} must lie in (0, 1]",
            control.initial_step, control.min_step
        )));
    }
    // Materials that cannot be blended are an input error: report it before any solve.
    blend_all(&model.materials, target, 0.5)?;
    let c = &model.control;
    let mut p = Problem::new(model)?;
    let mut u: Vec<f64> = start.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let (mut s, mut ds) = (0.0f64, control.initial_step);
    let (mut steps, mut cutbacks, mut retries) = (0usize, 0usize, 0usize);
    let mut state = None;
    while s < 1.0 - 1e-12 {
        let h = ds.min(1.0 - s);
        let next = if s + h >= 1.0 - 1e-12 { 1.0 } else { s + h };
        p.set_materials(blend_all(&model.materials, target, next)?);
        let saved = u.clone();
        let mut history = Vec::new();
        match p.newton(&mut u, time, None, &mut history) {
            Ok(a) => {
                s = next;
                steps += 1;
                retries = 0;
                let res = p.step_result(steps, time, &u, &a, history);
                let n = res.iterations.max(1);
                let scale = (c.opt_iter as f64 / n as f64).sqrt();
                ds = if scale >= 1.0 {
                    h * scale.min(1.5)
                } else {
                    (h * scale).max(control.min_step)
                };
                state = Some(res);
            }
            Err(fail) => {
                u = saved;
                retries += 1;
                cutbacks += 1;
                if retries > c.max_retries || h * c.cutback < control.min_step * (1.0 - 1e-9) {
                    return Err(FemError::NoConvergence {
                        step: steps + 1,
                        time,
                        dt: h,
                        reason: format!(
                            "continuation in material parameters from s = {s:.4} to {next:.4}: {}",
                            fail.reason()
                        ),
                        history,
                    });
                }
                ds = h * c.cutback;
            }
        }
    }
    let state = state.expect("at least one increment converged");
    Ok(Continued {
        state,
        steps,
        cutbacks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_is_log_uniform_between_positive_values_and_exact_at_the_ends() {
        assert_eq!(mix(1000.0, 10.0, 0.0), 1000.0);
        assert_eq!(mix(1000.0, 10.0, 1.0), 10.0);
        assert!((mix(1000.0, 10.0, 0.5) - 100.0).abs() < 1e-9);
        assert_eq!(mix(0.0, 2.0, 0.25), 0.5);
        assert_eq!(mix(3.0, 3.0, 0.7), 3.0);
    }

    #[test]
    fn blend_rejects_materials_of_different_kinds() {
        let a = Material::Coupled {
            parts: vec![CoupledMaterial::neo_hookean(1.0, 0.3)],
        };
        let b = Material::Uncoupled {
            k: 1.0,
            parts: vec![DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.0 }],
        };
        assert!(blend(&a, &b, 0.5).is_err());
        assert!(blend(&b, &b, 0.5).is_ok());
    }
}
