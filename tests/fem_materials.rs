//! Material checks: consistent tangents and stresses against finite differences, closed forms.
use fascicle::fem::material::{
    ActiveShape, CoupledMaterial, DevMaterial, FiberExpLinear, FiberExpPow, Material, Ogden,
    PrescribedActive,
};
use fascicle::fem::tensor::{contract, dev, VOIGT_PAIRS};
use fascicle::fem::{MuscleParams, Param};
use nalgebra::{Matrix3, Vector3};

/// A small deterministic generator (64-bit LCG) so the "random" deformations are reproducible.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn deformation(&mut self, amp: f64) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } + amp * self.next())
    }
    fn unit(&mut self) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()).normalize()
    }
}

fn muscle(alpha: f64) -> MuscleParams {
    MuscleParams {
        g1: 0.05,
        g2: 0.08,
        g3: 0.01,
        activation: Param::constant(alpha),
        ..MuscleParams::dissertation()
    }
}

fn materials() -> Vec<(&'static str, Material)> {
    let fep = FiberExpPow {
        alpha: 0.3,
        beta: 2.5,
        ksi: 5.0,
    };
    let only = |g1: f64, g2: f64, g3: f64, smax: f64| Material::Uncoupled {
        k: 10.0,
        parts: vec![DevMaterial::Muscle(MuscleParams {
            g1,
            g2,
            g3,
            smax,
            ..muscle(0.7)
        })],
    };
    vec![
        ("muscle G1", only(0.05, 0.0, 0.0, 0.0)),
        ("muscle G2", only(0.0, 0.05, 0.0, 0.0)),
        ("muscle G3", only(0.0, 0.0, 0.05, 0.0)),
        ("muscle fibre", only(0.0, 0.0, 0.0, 0.3)),
        (
            "muscle",
            Material::Uncoupled {
                k: 10.0,
                parts: vec![DevMaterial::Muscle(muscle(0.7))],
            },
        ),
        (
            "mooney-rivlin",
            Material::Uncoupled {
                k: 30.0,
                parts: vec![DevMaterial::MooneyRivlin { c1: 1.5, c2: 0.7 }],
            },
        ),
        (
            "uncoupled mixture",
            Material::Uncoupled {
                k: 333.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 250.0, c2: 0.0 },
                    DevMaterial::FiberExpPow(fep),
                ],
            },
        ),
        (
            "coupled mixture",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(1000.0, 0.3),
                    CoupledMaterial::FiberExpPow {
                        fiber: fep,
                        lam0: 1.0,
                    },
                ],
            },
        ),
        // Exponential-linear fibre: λ1 = 1.6 keeps the trials on the exponential part, 1.05 puts
        // most on the linear part, c3 = 0 is the slope-continuous variant.
        (
            "trans iso Mooney-Rivlin (exponential part)",
            Material::Uncoupled {
                k: 50.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.3 },
                    DevMaterial::FiberExpLinear(exp_linear(0.4, 6.0, 20.0, 1.6)),
                ],
            },
        ),
        (
            "uncoupled fiber-exp-linear (linear part)",
            Material::Uncoupled {
                k: 50.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.0 },
                    DevMaterial::FiberExpLinear(exp_linear(0.0, 12.0, 30.0, 1.05)),
                ],
            },
        ),
        (
            "trans iso Veronda-Westmann",
            Material::Uncoupled {
                k: 50.0,
                parts: vec![
                    DevMaterial::VerondaWestmann { c1: 1.0, c2: 0.8 },
                    DevMaterial::FiberExpLinear(exp_linear(0.4, 6.0, 20.0, 1.3)),
                ],
            },
        ),
        // Prescribed active contractions: a constant S, so the (zero) tangent is exact; the
        // trials' activation 0.7 is the load-curve value scaling T0.
        (
            "active uncoupled trans iso",
            Material::Uncoupled {
                k: 50.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.3 },
                    DevMaterial::PrescribedActive(active(ActiveShape::TransIso)),
                ],
            },
        ),
        (
            "active coupled uniaxial",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(10.0, 0.2),
                    CoupledMaterial::PrescribedActive(active(ActiveShape::Uniaxial)),
                ],
            },
        ),
        (
            "active coupled isotropic",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(10.0, 0.2),
                    CoupledMaterial::PrescribedActive(active(ActiveShape::Isotropic)),
                ],
            },
        ),
        (
            "ogden (two terms)",
            Material::Uncoupled {
                k: 40.0,
                parts: vec![DevMaterial::Ogden(Ogden {
                    terms: vec![(0.66, 6.8), (-0.2, -2.0)],
                })],
            },
        ),
        (
            "st venant-kirchhoff",
            Material::Coupled {
                parts: vec![CoupledMaterial::st_venant_kirchhoff(100.0, 0.3)],
            },
        ),
        (
            "coupled fiber-exp-linear mixture",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(10.0, 0.2),
                    CoupledMaterial::FiberExpLinear(exp_linear(0.5, 8.0, 40.0, 1.15)),
                ],
            },
        ),
    ]
}

fn active(shape: ActiveShape) -> PrescribedActive {
    PrescribedActive {
        shape,
        t0: Param {
            value: 2.0,
            curve: Some(0),
        },
    }
}

fn exp_linear(c3: f64, c4: f64, c5: f64, lam1: f64) -> FiberExpLinear {
    FiberExpLinear { c3, c4, c5, lam1 }
}

/// Kirchhoff stress τ = Jσ.
fn tau(m: &Material, f: &Matrix3<f64>, a0: &Vector3<f64>) -> Matrix3<f64> {
    m.response(f, a0, 0.7).stress * f.determinant()
}

#[test]
fn spatial_tangent_is_the_derivative_of_the_stress() {
    let mut rng = Lcg(7);
    for (name, m) in materials() {
        for trial in 0..20 {
            let a0 = rng.unit();
            let mut f = rng.deformation(0.25);
            // Stretch along the fibre so fibre terms are active in most trials.
            f += f * (a0 * a0.transpose()) * (0.15 + 0.1 * rng.next());
            let r = m.response(&f, &a0, 0.7);
            let j = f.determinant();
            let t0 = r.stress * j;
            for &(k, l) in &VOIGT_PAIRS {
                let mut d = Matrix3::zeros();
                d[(k, l)] = 0.5;
                d[(l, k)] += 0.5;
                let h = 1e-6;
                let tp = tau(&m, &((Matrix3::identity() + d * h) * f), &a0);
                let tm = tau(&m, &((Matrix3::identity() - d * h) * f), &a0);
                let lie = (tp - tm) / (2.0 * h) - d * t0 - t0 * d;
                let analytic = contract(&r.tangent, &d) * j;
                let scale = r.tangent.norm().max(1e-12);
                let err = (lie - analytic).norm() / scale;
                assert!(
                    err < 1e-6,
                    "{name} trial {trial} direction ({k},{l}): tangent error {err:.3e}"
                );
            }
        }
    }
}

#[test]
fn stress_is_the_derivative_of_the_energy() {
    let mut rng = Lcg(11);
    for (name, m) in materials()
        .into_iter()
        .filter(|(n, _)| !n.starts_with("muscle") && !n.starts_with("active"))
    {
        for trial in 0..20 {
            let a0 = rng.unit();
            let mut f = rng.deformation(0.2);
            f += f * (a0 * a0.transpose()) * 0.2;
            let j = f.determinant();
            let mut p = Matrix3::zeros();
            for i in 0..3 {
                for k in 0..3 {
                    let h = 1e-6;
                    let mut fp = f;
                    fp[(i, k)] += h;
                    let mut fm = f;
                    fm[(i, k)] -= h;
                    p[(i, k)] =
                        (m.energy(&fp, &a0).unwrap() - m.energy(&fm, &a0).unwrap()) / (2.0 * h);
                }
            }
            let sigma_fd = p * f.transpose() / j;
            let sigma = m.response(&f, &a0, 0.0).stress;
            let err = (sigma_fd - sigma).norm() / sigma.norm().max(1.0);
            assert!(err < 1e-6, "{name} trial {trial}: stress error {err:.3e}");
        }
    }
}

#[test]
fn rigid_rotation_gives_zero_stress() {
    let (s, c) = (0.6f64.sin(), 0.6f64.cos());
    let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
        * Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.8, -0.6, 0.0, 0.6, 0.8);
    for (name, m) in materials() {
        let a0 = Vector3::new(1.0, 2.0, 0.5).normalize();
        // Muscle without activation: at λ̃ = 1 the passive and active curves are zero only for
        // α = 0; a prescribed active stress is stress in any configuration.
        let alpha = if name.starts_with("muscle") || name.starts_with("active") {
            0.0
        } else {
            0.7
        };
        let sigma = m.response(&rot, &a0, alpha).stress;
        assert!(
            sigma.norm() < 1e-12,
            "{name}: |σ| = {:.3e} under a rigid rotation",
            sigma.norm()
        );
    }
}

#[test]
fn uniaxial_stretch_matches_closed_forms() {
    let a0 = Vector3::x();
    let (l, lt): (f64, f64) = (1.12, 0.97);
    let f = Matrix3::from_diagonal(&Vector3::new(l, lt, lt));
    let j = l * lt * lt;
    let b = f * f.transpose();
    let bt = b * j.powf(-2.0 / 3.0);
    let p = |k: f64| k * j.ln() / j;

    // Coupled neo-Hookean: σ = μ/J (b − I) + λ lnJ/J I.
    let (e, nu) = (1000.0, 0.3);
    let (mu, lam) = (
        e / (2.0 * (1.0 + nu)),
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    );
    let nh = Material::Coupled {
        parts: vec![CoupledMaterial::neo_hookean(e, nu)],
    };
    let expect = (b - Matrix3::identity()) * (mu / j) + Matrix3::identity() * (lam * j.ln() / j);
    assert!((nh.response(&f, &a0, 0.0).stress - expect).norm() < 1e-10 * expect.norm());

    // Uncoupled Mooney–Rivlin: σ = p I + (2/J) dev[(c1 + c2 Ĩ1) B̃ − c2 B̃²].
    let (c1, c2, k) = (1.5, 0.7, 30.0);
    let mr = Material::Uncoupled {
        k,
        parts: vec![DevMaterial::MooneyRivlin { c1, c2 }],
    };
    let expect = Matrix3::identity() * p(k)
        + dev(&((bt * (c1 + c2 * bt.trace()) - bt * bt * c2) * (2.0 / j)));
    assert!((mr.response(&f, &a0, 0.0).stress - expect).norm() < 1e-10 * expect.norm());

    // Muscle fibre alone (G1 = G2 = 0): σ = p I + (1/J) dev[smax (f_p + α f_a) λ̃/Lofl a⊗a].
    let m = MuscleParams {
        g1: 0.0,
        g2: 0.0,
        ..MuscleParams::dissertation()
    };
    let lt_dev = l * j.powf(-1.0 / 3.0);
    let x = lt_dev / m.lofl;
    let fp = m.p1 * ((m.p2 * (x - 1.0)).exp() - 1.0);
    let fa = 1.0 - 4.0 * (1.0 - x).powi(2);
    let alpha = 0.6;
    let mm = Material::Uncoupled {
        k: 10.0,
        parts: vec![DevMaterial::Muscle(m.clone())],
    };
    let expect = Matrix3::identity() * p(10.0)
        + dev(&(a0 * a0.transpose() * (m.smax * (fp + alpha * fa) * x / j)));
    assert!((mm.response(&f, &a0, alpha).stress - expect).norm() < 1e-12);

    // fiber-exp-pow-uncoupled (α = 0): σ = p I + dev[(2/J) ξ (Ĩ4 − 1)^{β−1} ñ⊗ñ].
    let fep = FiberExpPow {
        alpha: 0.0,
        beta: 2.5,
        ksi: 50.0,
    };
    let fm = Material::Uncoupled {
        k: 333.0,
        parts: vec![DevMaterial::FiberExpPow(fep)],
    };
    let i4 = lt_dev * lt_dev;
    let expect = Matrix3::identity() * p(333.0)
        + dev(&(a0 * a0.transpose() * (2.0 / j * 50.0 * (i4 - 1.0).powf(1.5) * i4)));
    assert!((fm.response(&f, &a0, 0.0).stress - expect).norm() < 1e-10 * expect.norm());

    // Coupled fiber-exp-pow (α = 0, λ0 = 1): σ = (2/J) ξ (λ² − 1)^{β−1} N⊗N, N = F a0 = λ e_x.
    let cf = Material::Coupled {
        parts: vec![CoupledMaterial::FiberExpPow {
            fiber: fep,
            lam0: 1.0,
        }],
    };
    let expect = a0 * a0.transpose() * (2.0 / j * 50.0 * (l * l - 1.0).powf(1.5) * l * l);
    assert!((cf.response(&f, &a0, 0.0).stress - expect).norm() < 1e-10 * expect.norm());
    // In compression along the fibre it carries nothing.
    let fc = Matrix3::from_diagonal(&Vector3::new(0.9, 1.05, 1.05));
    assert_eq!(cf.response(&fc, &a0, 0.0).stress, Matrix3::zeros());

    // St Venant–Kirchhoff: S = λ tr E I + 2μ E, σ = F S Fᵀ / J, E = diag(l² − 1, lt² − 1, ..)/2.
    let svk = Material::Coupled {
        parts: vec![CoupledMaterial::st_venant_kirchhoff(e, nu)],
    };
    let green = (f.transpose() * f - Matrix3::identity()) * 0.5;
    let pk2 = Matrix3::identity() * (lam * green.trace()) + green * (2.0 * mu);
    let expect = f * pk2 * f.transpose() / j;
    assert!((svk.response(&f, &a0, 0.0).stress - expect).norm() < 1e-10 * expect.norm());

    // Coupled fiber-exp-linear along x: σ = (λW_λ / J) e_x⊗e_x with λW_λ = c3 (e^{c4(λ−1)} − 1)
    // below λ1 and the continuous line c5 λ + c6 above.
    for (lam1, expect_sn) in [
        (1.5, 0.5 * ((8.0 * (l - 1.0)).exp() - 1.0)),
        (
            1.05,
            40.0 * l + 0.5 * ((8.0f64 * 0.05).exp() - 1.0) - 40.0 * 1.05,
        ),
    ] {
        let fl = Material::Coupled {
            parts: vec![CoupledMaterial::FiberExpLinear(exp_linear(
                0.5, 8.0, 40.0, lam1,
            ))],
        };
        let expect = a0 * a0.transpose() * (expect_sn / j);
        let got = fl.response(&f, &a0, 0.0).stress;
        assert!((got - expect).norm() < 1e-12 * expect.norm(), "λ1 = {lam1}");
    }
}

#[test]
fn exponential_linear_fibre_is_continuous_at_its_breakpoint() {
    for fib in [
        exp_linear(0.5, 8.0, 40.0, 1.1),
        exp_linear(0.0, 8.0, 40.0, 1.1),
    ] {
        let i1 = 1.1f64 * 1.1;
        let (a, b) = (fib.curve(i1 * (1.0 - 1e-10)), fib.curve(i1 * (1.0 + 1e-10)));
        assert!((a.0 - b.0).abs() < 1e-8, "energy");
        assert!((a.1 - b.1).abs() < 1e-7 * a.1.abs(), "stress");
        // The slope is continuous too when c3 = 0 stands for c5/c4 e^{−c4(λ1−1)}.
        if fib.c3 == 0.0 {
            assert!((a.2 - b.2).abs() < 1e-6 * a.2.abs(), "slope");
        }
    }
    // Nothing below λ = 1.
    assert_eq!(exp_linear(0.5, 8.0, 40.0, 1.1).curve(0.99), (0.0, 0.0, 0.0));
}

#[test]
fn muscle_curves_are_continuous_at_their_breakpoints() {
    let m = MuscleParams::dissertation();
    for &x in &[m.lam_max, 0.6, 1.4] {
        let (a, da) = (m.passive(x - 1e-9), m.passive(x + 1e-9));
        assert!(
            (a.0 - da.0).abs() < 1e-7 && (a.1 - da.1).abs() < 1e-6,
            "passive at {x}"
        );
        // The active curve is only C0 at its breakpoints (FEBio's definition).
        let (a, b) = (m.active(x - 1e-9), m.active(x + 1e-9));
        assert!((a.0 - b.0).abs() < 1e-7, "active at {x}");
    }
}

#[test]
fn muscle_tangent_is_consistent_below_the_cross_fibre_cutoff() {
    // Uniaxial stretch along the fibre plus a tiny shear: w − 1 ≈ 1e-12 < 1e-4, where FEBio's
    // stress uses β = 1. A small K makes the cross-fibre (G2) terms dominate the tangent.
    let m = Material::Uncoupled {
        k: 0.01,
        parts: vec![DevMaterial::Muscle(MuscleParams {
            g1: 0.0,
            g2: 0.05,
            smax: 0.0,
            ..muscle(0.0)
        })],
    };
    let a0 = Vector3::x();
    let mut f = Matrix3::from_diagonal(&Vector3::new(1.1, 0.96, 0.95));
    f[(1, 2)] = 1e-6;
    let r = m.response(&f, &a0, 0.0);
    let j = f.determinant();
    let t0 = r.stress * j;
    for &(k, l) in &VOIGT_PAIRS {
        let mut d = Matrix3::zeros();
        d[(k, l)] = 0.5;
        d[(l, k)] += 0.5;
        let h = 1e-7;
        let tp = tau(&m, &((Matrix3::identity() + d * h) * f), &a0);
        let tm = tau(&m, &((Matrix3::identity() - d * h) * f), &a0);
        let lie = (tp - tm) / (2.0 * h) - d * t0 - t0 * d;
        let err = (lie - contract(&r.tangent, &d) * j).norm() / r.tangent.norm();
        assert!(err < 1e-6, "direction ({k},{l}): tangent error {err:.3e}");
    }
}

#[test]
fn ogden_matches_its_closed_form_in_any_frame() {
    // Isochoric uniaxial stretch (l, 1/√l, 1/√l): W̃ = Σ c/m² (l^m + 2 l^{-m/2} − 3) and, for the
    // deviatoric Cauchy stress, σxx − σyy = Σ c/m (l^m − l^{-m/2}); rotated frames give the same.
    let terms = vec![(0.66, 6.8), (-0.2, -2.0)];
    let m = Material::Uncoupled {
        k: 0.0,
        parts: vec![DevMaterial::Ogden(Ogden {
            terms: terms.clone(),
        })],
    };
    let l: f64 = 1.15;
    let lt = 1.0 / l.sqrt();
    let w: f64 = terms
        .iter()
        .map(|&(c, e)| c / (e * e) * (l.powf(e) + 2.0 * lt.powf(e) - 3.0))
        .sum();
    let diff: f64 = terms
        .iter()
        .map(|&(c, e)| c / e * (l.powf(e) - lt.powf(e)))
        .sum();
    let f = Matrix3::from_diagonal(&Vector3::new(l, lt, lt));
    let a0 = Vector3::x();
    let (s, c) = (0.4f64.sin(), 0.4f64.cos());
    let q = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
        * Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.6, -0.8, 0.0, 0.8, 0.6);
    // (frame, F, the rotation back to the principal frame)
    for (frame, f, back) in [
        ("principal", f, Matrix3::identity()),
        ("rotated", q * f * q.transpose(), q),
    ] {
        assert!((m.energy(&f, &a0).unwrap() - w).abs() < 1e-12, "{frame}");
        let sigma = back.transpose() * m.response(&f, &a0, 0.0).stress * back;
        assert!(
            (sigma[(0, 0)] - sigma[(1, 1)] - diff).abs() < 1e-12,
            "{frame}"
        );
        assert!((sigma[(1, 1)] - sigma[(2, 2)]).abs() < 1e-12, "{frame}");
        assert!(sigma.trace().abs() < 1e-12, "{frame}: deviatoric");
    }
}
