//! Constitutive models of muscle and aponeurosis with FEBio's formulas (§4.3.3, Table 4.2).
//!
//! Two families:
//! - **uncoupled** (FEUncoupledMaterial): `σ = p I + σ̃`, `p = U'(J)`, `U(J) = (K/2)(ln J)²`,
//!   `U'' = K(1 − ln J)/J²`, tangent `c = c̃ + p(I⊗I − 2𝕀) + J U'' I⊗I`, where `σ̃, c̃` are the
//!   sums of the isochoric parts (`DevMaterial`: Blemker muscle, Mooney–Rivlin,
//!   fiber-exp-pow-uncoupled, uncoupled fiber-exp-linear, Veronda–Westmann, and Ogden in principal
//!   stretches, `fem::ogden`). A mixture of several
//!   parts is FEBio's "uncoupled solid mixture" (FEBio's "trans iso Mooney-Rivlin" and "trans iso
//!   Veronda-Westmann" without active contraction are their matrix plus the exponential-linear
//!   fibre).
//! - **coupled** (`CoupledMaterial`, summed as FEBio's "solid mixture"): neo-Hookean
//!   `σ = (μ/J)(b − I) + (λ ln J/J) I`, `c = (λ/J) I⊗I + 2(μ − λ ln J)/J 𝕀`, and fiber-exp-pow
//!   `σ = (2/J) W'(I_n) N⊗N`, `c = (4/J) W''(I_n) N⊗N⊗N⊗N`, `N = F a0`, `I_n = a0·C a0`, active
//!   in tension (`I_n > λ0²`) only; St Venant–Kirchhoff (FEBio "isotropic elastic")
//!   `σ = (1/J)(λ tr E b + μ(b² − b))`, `c = (λ/J) b⊗b + (2μ/J) b⊙b`; fiber-exp-linear.
//!
//! Exponential-linear fibre (FEBio `FEFiberExpLinear`, the fibre of Weiss's transversely isotropic
//! Mooney–Rivlin), in the fibre stretch `λ` (uncoupled: `λ̃`): the fibre stress `λ W_λ` is
//! `c3 (e^{c4(λ−1)} − 1)` for `1 ≤ λ < λ1` and `c5 λ + c6` beyond (`c6` makes it continuous;
//! `c3 = 0` stands for `c5/c4 e^{−c4(λ1−1)}`, continuous slope), zero for `λ < 1`; as a function
//! of `I = λ²`: `W_I = λW_λ / (2I)`, `W_II = (λ(λW_λ)' − 2λW_λ) / (4I²)`; energy
//! `c3 e^{−c4}(Ei(c4 λ) − Ei(c4)) − c3 ln λ`, continued linearly in `λ W_λ` beyond `λ1`.
//!
//! FEBio's prescribed active contractions (uniaxial / fiber, trans iso, isotropic; coupled and
//! uncoupled) are a constant second Piola–Kirchhoff stress `T0(t) A` (see [`PrescribedActive`]);
//! `T0` is the material's time-dependent scalar, as the muscle's activation is.
//!
//! Fiber-exp-pow energy with `x = I_n − 1` (uncoupled: `Ĩ4 − 1`): `W = ξ/(αβ)(e^{αx^β} − 1)`,
//! or `(ξ/β) x^β` when `α = 0`; `W' = ξ x^{β−1} e^{αx^β}`,
//! `W'' = ξ x^{β−2}((αx^β + 1)β − 1) e^{αx^β}`.
use super::invariants::{
    deviatoric_response, deviatoric_stress, InvariantDerivatives, Invariants, Isochoric,
};
use super::model::Param;
use super::muscle::MuscleParams;
pub use super::ogden::Ogden;
use super::tensor::{dyad, identity4, identity_outer, odot, outer};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// An isochoric (deviatoric) constituent of an uncoupled material.
#[derive(Debug, Clone, PartialEq)]
pub enum DevMaterial {
    /// Blemker muscle ("muscle material").
    Muscle(MuscleParams),
    /// Uncoupled Mooney–Rivlin `W̃ = c1(Ĩ1 − 3) + c2(Ĩ2 − 3)`.
    MooneyRivlin {
        /// c1, MPa.
        c1: f64,
        /// c2, MPa.
        c2: f64,
    },
    /// fiber-exp-pow-uncoupled in `Ĩ4`.
    FiberExpPow(FiberExpPow),
    /// Uncoupled fiber-exp-linear in `λ̃ = √Ĩ4`.
    FiberExpLinear(FiberExpLinear),
    /// Uncoupled Veronda–Westmann `W̃ = c1 (e^{c2(Ĩ1 − 3)} − 1) − (c1 c2 / 2)(Ĩ2 − 3)`.
    VerondaWestmann {
        /// c1, MPa.
        c1: f64,
        /// c2.
        c2: f64,
    },
    /// FEBio's uncoupled prescribed active contraction: its stress is added as it is, not
    /// projected (as FEBio's `DevStress` of these materials), with a zero tangent.
    PrescribedActive(PrescribedActive),
    /// Uncoupled Ogden in the principal deviatoric stretches (`fem::ogden`).
    Ogden(Ogden),
}

/// Which constant second Piola–Kirchhoff stress shape a prescribed active contraction has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActiveShape {
    /// `a0⊗a0`: along the fibre (FEBio's uniaxial and fiber variants).
    Uniaxial,
    /// `I − a0⊗a0`: across the fibre.
    TransIso,
    /// `I`.
    Isotropic,
}

/// FEBio's prescribed active contraction: the second Piola–Kirchhoff stress `T0(t) A`, `A` the
/// shape, so `σ = (T0/J) F A Fᵀ` (`N⊗N`, `b − N⊗N` or `b`, `N = F a0`) and, `S` not depending on
/// the deformation, a zero tangent (exact).
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedActive {
    /// The shape `A`.
    pub shape: ActiveShape,
    /// `T0`, MPa, with its load curve (the material's activation scalar is that curve's value).
    pub t0: Param,
}

impl PrescribedActive {
    /// `σ` at deformation `f`, reference fibre `a0` and the current value `scale` of `T0`'s load
    /// curve (1 without one).
    pub fn stress(&self, f: &Matrix3<f64>, a0: &Vector3<f64>, scale: f64) -> Matrix3<f64> {
        let t0 = self.t0.value * scale;
        let j = f.determinant();
        let b = || f * f.transpose();
        let nn = || {
            let n = f * a0;
            dyad(&n, &n)
        };
        let shape = match self.shape {
            ActiveShape::Uniaxial => nn(),
            ActiveShape::TransIso => b() - nn(),
            ActiveShape::Isotropic => b(),
        };
        shape * (t0 / j)
    }
}

/// Parameters of the exponential-linear fibre (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberExpLinear {
    /// c3 (MPa): scale of the exponential part; 0 for slope continuity at λ1.
    pub c3: f64,
    /// c4: rate of the exponential part.
    pub c4: f64,
    /// c5 (MPa): modulus of the linear part.
    pub c5: f64,
    /// λ1 ≥ 1: stretch where the linear part starts (FEBio's `lambda` / `lam_max`).
    pub lam1: f64,
}

/// The exponential integral `Ei(x)` for `x > 0`: `γ + ln x + Σ xᵏ/(k·k!)` (all terms positive).
fn exponential_integral(x: f64) -> f64 {
    const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
    let (mut term, mut sum) = (1.0, 0.0);
    for k in 1..2000 {
        term *= x / k as f64;
        let add = term / k as f64;
        sum += add;
        if add < 1e-17 * sum {
            break;
        }
    }
    EULER_GAMMA + x.ln() + sum
}

impl FiberExpLinear {
    fn c3(&self) -> f64 {
        if self.c3 == 0.0 {
            self.c5 / self.c4 * (-self.c4 * (self.lam1 - 1.0)).exp()
        } else {
            self.c3
        }
    }

    /// `c6`, the offset of the linear part.
    fn c6(&self) -> f64 {
        self.c3() * ((self.c4 * (self.lam1 - 1.0)).exp() - 1.0) - self.c5 * self.lam1
    }

    /// `(W, W_I, W_II)` at `I = λ²` (zero for `λ < 1`).
    pub fn curve(&self, i: f64) -> (f64, f64, f64) {
        let lam = i.sqrt();
        if lam < 1.0 {
            return (0.0, 0.0, 0.0);
        }
        let c3 = self.c3();
        let exp_part = |l: f64| {
            c3 * (-self.c4).exp()
                * (exponential_integral(self.c4 * l) - exponential_integral(self.c4))
                - c3 * l.ln()
        };
        let (w, sn, cn) = if lam < self.lam1 {
            let e = (self.c4 * (lam - 1.0)).exp();
            (
                exp_part(lam),
                c3 * (e - 1.0),
                c3 * (2.0 + e * (self.c4 * lam - 2.0)),
            )
        } else {
            let c6 = self.c6();
            let w = self.c5 * (lam - self.lam1) + c6 * (lam / self.lam1).ln() + exp_part(self.lam1);
            (w, self.c5 * lam + c6, -self.c5 * lam - 2.0 * c6)
        };
        (w, sn / (2.0 * i), cn / (4.0 * i * i))
    }
}

/// Parameters of the exponential-power-law fibre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberExpPow {
    /// α ≥ 0.
    pub alpha: f64,
    /// β ≥ 2.
    pub beta: f64,
    /// ξ, MPa.
    pub ksi: f64,
}

impl FiberExpPow {
    /// `(W, W', W'')` at `x = I − 1` (zero in compression).
    pub fn curve(&self, x: f64) -> (f64, f64, f64) {
        if x <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let xb = x.powf(self.beta);
        let e = (self.alpha * xb).exp();
        let w = if self.alpha == 0.0 {
            self.ksi / self.beta * xb
        } else {
            self.ksi / (self.alpha * self.beta) * (e - 1.0)
        };
        let w1 = self.ksi * x.powf(self.beta - 1.0) * e;
        let w2 =
            self.ksi * x.powf(self.beta - 2.0) * ((self.alpha * xb + 1.0) * self.beta - 1.0) * e;
        (w, w1, w2)
    }
}

/// A coupled constituent of a (coupled) solid mixture.
#[derive(Debug, Clone, PartialEq)]
pub enum CoupledMaterial {
    /// Compressible neo-Hookean (FEBio "neo-Hookean").
    NeoHookean {
        /// Shear modulus μ = E / (2(1+ν)), MPa.
        mu: f64,
        /// Lamé λ = Eν / ((1+ν)(1−2ν)), MPa.
        lambda: f64,
    },
    /// Coupled fiber-exp-pow with reference stretch λ0 (`I_n − λ0²`).
    FiberExpPow {
        /// Curve parameters.
        fiber: FiberExpPow,
        /// λ0 ≥ 1.
        lam0: f64,
    },
    /// St Venant–Kirchhoff, `W = (λ/2)(tr E)² + μ E:E` (FEBio "isotropic elastic").
    StVenantKirchhoff {
        /// Shear modulus μ, MPa.
        mu: f64,
        /// Lamé λ, MPa.
        lambda: f64,
    },
    /// Coupled fiber-exp-linear in the fibre stretch `λ = |F a0|`.
    FiberExpLinear(FiberExpLinear),
    /// FEBio's prescribed active contraction.
    PrescribedActive(PrescribedActive),
}

/// Lamé constants `(μ, λ)` from Young's modulus and Poisson's ratio.
pub fn lame(e: f64, nu: f64) -> (f64, f64) {
    (
        e / (2.0 * (1.0 + nu)),
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    )
}

impl CoupledMaterial {
    /// Neo-Hookean from Young's modulus and Poisson's ratio.
    pub fn neo_hookean(e: f64, nu: f64) -> Self {
        let (mu, lambda) = lame(e, nu);
        CoupledMaterial::NeoHookean { mu, lambda }
    }

    /// St Venant–Kirchhoff from Young's modulus and Poisson's ratio.
    pub fn st_venant_kirchhoff(e: f64, nu: f64) -> Self {
        let (mu, lambda) = lame(e, nu);
        CoupledMaterial::StVenantKirchhoff { mu, lambda }
    }
}

/// A material as an element sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum Material {
    /// Uncoupled: `U(J) = (K/2)(ln J)²` plus the sum of isochoric parts.
    Uncoupled {
        /// Bulk modulus K, MPa.
        k: f64,
        /// Isochoric parts (one for a plain material, several for an uncoupled mixture).
        parts: Vec<DevMaterial>,
    },
    /// Coupled: the sum of the parts' full stresses.
    Coupled {
        /// Constituents.
        parts: Vec<CoupledMaterial>,
    },
}

/// How the kinematics are rounded: the same quantities, computed in a different order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rounding {
    /// fascicle's own: `F = (∂x/∂ξ)(∂X/∂ξ)⁻¹`, the fibre stretch `λ̃ = √Ĩ4` (the chapters'
    /// robust path).
    Plain,
    /// FEBio's, term by term (`FESolidDomain::invjac0` / `defgrad`, `FEMuscleMaterial`:
    /// `λ̃ = |F a0| J^{-1/3}`), for FEBio's algorithm: the muscle's reference state sits on the
    /// passive curve's kink at `λ̃ = Lofl`, which side each point takes is decided by the last bit,
    /// and FEBio's path with it.
    Febio,
}

/// Cauchy stress and spatial tangent (Voigt) at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Cauchy stress σ, MPa.
    pub stress: Matrix3<f64>,
    /// Spatial tangent c (Voigt tensor components), MPa.
    pub tangent: Matrix6<f64>,
}

/// `(U'(J), U''(J))` of `U = (K/2)(ln J)²`.
pub fn volumetric(k: f64, j: f64) -> (f64, f64) {
    let lj = j.ln();
    (k * lj / j, k * (1.0 - lj) / (j * j))
}

/// Tangent terms of a pressure `p` with volumetric stiffness `J U''`: `p(I⊗I − 2𝕀) + J U'' I⊗I`.
pub fn pressure_tangent(p: f64, j_upp: f64) -> Matrix6<f64> {
    identity_outer() * (p + j_upp) - identity4() * (2.0 * p)
}

impl DevMaterial {
    /// Invariant derivatives of this part at activation `alpha`.
    pub fn derivatives(&self, inv: &Invariants, alpha: f64) -> InvariantDerivatives {
        let mut w = InvariantDerivatives::default();
        match self {
            DevMaterial::Muscle(m) => return m.derivatives(inv, alpha),
            DevMaterial::MooneyRivlin { c1, c2 } => {
                w.d[0] = *c1;
                w.d[1] = *c2;
            }
            DevMaterial::FiberExpPow(fp) => {
                let (_, w1, w2) = fp.curve(inv.i4 - 1.0);
                w.d[2] = w1;
                w.dd[2][2] = w2;
            }
            DevMaterial::FiberExpLinear(fl) => {
                let (_, w1, w2) = fl.curve(inv.i4);
                w.d[2] = w1;
                w.dd[2][2] = w2;
            }
            DevMaterial::VerondaWestmann { c1, c2 } => {
                w.d[0] = c1 * c2 * (c2 * (inv.i1 - 3.0)).exp();
                w.d[1] = -0.5 * c1 * c2;
                w.dd[0][0] = c2 * w.d[0];
            }
            // Not invariant energies: their stresses are added in `Material::deviatoric`.
            DevMaterial::PrescribedActive(_) | DevMaterial::Ogden(_) => {}
        }
        w
    }

    /// Isochoric energy `W̃`, where the material defines one (muscle: `None`).
    pub fn energy(&self, inv: &Invariants) -> Option<f64> {
        match self {
            DevMaterial::Muscle(_) => None,
            DevMaterial::MooneyRivlin { c1, c2 } => Some(c1 * (inv.i1 - 3.0) + c2 * (inv.i2 - 3.0)),
            DevMaterial::FiberExpPow(fp) => Some(fp.curve(inv.i4 - 1.0).0),
            DevMaterial::FiberExpLinear(fl) => Some(fl.curve(inv.i4).0),
            DevMaterial::VerondaWestmann { c1, c2 } => {
                Some(c1 * ((c2 * (inv.i1 - 3.0)).exp() - 1.0) - 0.5 * c1 * c2 * (inv.i2 - 3.0))
            }
            DevMaterial::PrescribedActive(_) => None,
            // In principal stretches: `Material::energy` evaluates it.
            DevMaterial::Ogden(_) => None,
        }
    }
}

impl Material {
    /// The material's time-dependent scalar at the load curves' values: the muscle activation
    /// of its muscle constituent, or the load-curve value (1 without a curve) that scales `T0`
    /// of its prescribed active contractions (which then share one curve); 0 without either.
    pub fn activation(&self, curve_values: &[f64]) -> f64 {
        let scalar = |muscle: Option<&MuscleParams>, active: Option<&PrescribedActive>| match (
            muscle, active,
        ) {
            (Some(m), _) => Some(m.activation.at(curve_values)),
            (None, Some(a)) => Some(a.t0.curve.map_or(1.0, |c| curve_values[c])),
            (None, None) => None,
        };
        let found = match self {
            Material::Uncoupled { parts, .. } => parts.iter().find_map(|p| match p {
                DevMaterial::Muscle(m) => scalar(Some(m), None),
                DevMaterial::PrescribedActive(a) => scalar(None, Some(a)),
                _ => None,
            }),
            Material::Coupled { parts } => parts.iter().find_map(|p| match p {
                CoupledMaterial::PrescribedActive(a) => scalar(None, Some(a)),
                _ => None,
            }),
        };
        found.unwrap_or(0.0)
    }

    /// Whether [`Material::activation`]'s one scalar serves every activated constituent: at most
    /// one muscle material, or prescribed active contractions that share one load curve, not
    /// both. An error names what does not fit.
    pub fn check_activation(&self) -> Result<(), String> {
        let (muscles, curves): (usize, Vec<Option<usize>>) = match self {
            Material::Uncoupled { parts, .. } => (
                parts
                    .iter()
                    .filter(|p| matches!(p, DevMaterial::Muscle(_)))
                    .count(),
                parts
                    .iter()
                    .filter_map(|p| match p {
                        DevMaterial::PrescribedActive(a) => Some(a.t0.curve),
                        _ => None,
                    })
                    .collect(),
            ),
            Material::Coupled { parts } => (
                0,
                parts
                    .iter()
                    .filter_map(|p| match p {
                        CoupledMaterial::PrescribedActive(a) => Some(a.t0.curve),
                        _ => None,
                    })
                    .collect(),
            ),
        };
        if muscles + curves.len().min(1) > 1 || curves.windows(2).any(|w| w[0] != w[1]) {
            return Err(
                "a mixture may have one muscle material, or prescribed active \
                        contractions on one load curve, not both or several"
                    .into(),
            );
        }
        Ok(())
    }

    /// Bulk modulus of an uncoupled material, `None` for a coupled one.
    pub fn bulk_modulus(&self) -> Option<f64> {
        match self {
            Material::Uncoupled { k, .. } => Some(*k),
            Material::Coupled { .. } => None,
        }
    }

    /// Deviatoric stress and tangent of an uncoupled material (zero for a coupled one).
    pub fn deviatoric(&self, f: &Matrix3<f64>, a0: &Vector3<f64>, activation: f64) -> Response {
        self.deviatoric_with(f, a0, activation, true, Rounding::Plain)
    }

    /// [`Material::deviatoric`] with the fibre stretch rounded as `rounding` says, and a zero
    /// tangent unless `tangent` (the stress is then the same bit for bit, without the tangent's
    /// work: a residual evaluation).
    pub fn deviatoric_with(
        &self,
        f: &Matrix3<f64>,
        a0: &Vector3<f64>,
        activation: f64,
        tangent: bool,
        rounding: Rounding,
    ) -> Response {
        let mut r = Response {
            stress: Matrix3::zeros(),
            tangent: Matrix6::zeros(),
        };
        if let Material::Uncoupled { parts, .. } = self {
            let iso = Isochoric::of(f);
            let inv = match rounding {
                Rounding::Febio => Invariants::of_deformation(f, &iso, a0),
                Rounding::Plain => Invariants::of(&iso.c, a0),
            };
            let mut w = InvariantDerivatives::default();
            for part in parts {
                w.add(&part.derivatives(&inv, activation));
            }
            if tangent {
                (r.stress, r.tangent) = deviatoric_response(&iso, a0, &w);
            } else {
                r.stress = deviatoric_stress(&iso, a0, &w);
            }
            for part in parts {
                match part {
                    DevMaterial::PrescribedActive(a) => r.stress += a.stress(f, a0, activation),
                    DevMaterial::Ogden(o) => {
                        let (s, c) = o.response(f);
                        r.stress += s;
                        if tangent {
                            r.tangent += c;
                        }
                    }
                    _ => {}
                }
            }
        }
        r
    }

    /// Total Cauchy stress and spatial tangent at deformation gradient `f`, reference fibre `a0`
    /// (unit) and muscle activation `activation`.
    pub fn response(&self, f: &Matrix3<f64>, a0: &Vector3<f64>, activation: f64) -> Response {
        self.response_with(f, a0, activation, true, Rounding::Plain)
    }

    /// [`Material::response`] with the fibre stretch rounded as `rounding` says, and a zero
    /// tangent unless `tangent` (an uncoupled material's deviatoric tangent is then not computed;
    /// the stress is the same bit for bit).
    pub fn response_with(
        &self,
        f: &Matrix3<f64>,
        a0: &Vector3<f64>,
        activation: f64,
        tangent: bool,
        rounding: Rounding,
    ) -> Response {
        let j = f.determinant();
        match self {
            Material::Uncoupled { k, .. } => {
                let mut r = self.deviatoric_with(f, a0, activation, tangent, rounding);
                let (p, upp) = volumetric(*k, j);
                r.stress += Matrix3::identity() * p;
                if tangent {
                    r.tangent += pressure_tangent(p, j * upp);
                }
                r
            }
            Material::Coupled { parts } => {
                let mut r = Response {
                    stress: Matrix3::zeros(),
                    tangent: Matrix6::zeros(),
                };
                for part in parts {
                    let (s, c) = coupled_response(part, f, a0, activation);
                    r.stress += s;
                    if tangent {
                        r.tangent += c;
                    }
                }
                r
            }
        }
    }

    /// Strain energy per reference volume, where every constituent defines one.
    pub fn energy(&self, f: &Matrix3<f64>, a0: &Vector3<f64>) -> Option<f64> {
        let j = f.determinant();
        match self {
            Material::Uncoupled { k, parts } => {
                let ft = f * j.powf(-1.0 / 3.0);
                let b_dev = ft * ft.transpose();
                let inv = Invariants::of(&(ft.transpose() * ft), a0);
                let mut w = 0.5 * k * j.ln().powi(2);
                for p in parts {
                    w += match p {
                        DevMaterial::Ogden(o) => o.energy(&b_dev),
                        _ => p.energy(&inv)?,
                    };
                }
                Some(w)
            }
            Material::Coupled { parts } => {
                let c = f.transpose() * f;
                let mut w = 0.0;
                for p in parts {
                    w += match p {
                        CoupledMaterial::NeoHookean { mu, lambda } => {
                            let lj = j.ln();
                            0.5 * mu * (c.trace() - 3.0) - mu * lj + 0.5 * lambda * lj * lj
                        }
                        CoupledMaterial::FiberExpPow { fiber, lam0 } => {
                            fiber.curve(a0.dot(&(c * a0)) - lam0 * lam0).0
                        }
                        CoupledMaterial::StVenantKirchhoff { mu, lambda } => {
                            let e = (c - Matrix3::identity()) * 0.5;
                            0.5 * lambda * e.trace().powi(2) + mu * e.norm_squared()
                        }
                        CoupledMaterial::FiberExpLinear(fl) => fl.curve(a0.dot(&(c * a0))).0,
                        CoupledMaterial::PrescribedActive(_) => return None,
                    };
                }
                Some(w)
            }
        }
    }

    /// Whether this is an uncoupled material (HEX8 then uses the three-field formulation).
    pub fn is_uncoupled(&self) -> bool {
        matches!(self, Material::Uncoupled { .. })
    }
}

fn coupled_response(
    part: &CoupledMaterial,
    f: &Matrix3<f64>,
    a0: &Vector3<f64>,
    activation: f64,
) -> (Matrix3<f64>, Matrix6<f64>) {
    let j = f.determinant();
    match part {
        CoupledMaterial::NeoHookean { mu, lambda } => {
            let b = f * f.transpose();
            let lj = j.ln();
            let s = (b - Matrix3::identity()) * (mu / j) + Matrix3::identity() * (lambda * lj / j);
            let c = identity_outer() * (lambda / j) + identity4() * (2.0 * (mu - lambda * lj) / j);
            (s, c)
        }
        CoupledMaterial::FiberExpPow { fiber, lam0 } => {
            let n = f * a0;
            let (_, w1, w2) = fiber.curve(n.norm_squared() - lam0 * lam0);
            let nn = dyad(&n, &n);
            (nn * (2.0 * w1 / j), outer(&nn, &nn) * (4.0 * w2 / j))
        }
        CoupledMaterial::StVenantKirchhoff { mu, lambda } => {
            let b = f * f.transpose();
            let tr_e = 0.5 * (b.trace() - 3.0);
            let s = (b * (lambda * tr_e - mu) + b * b * *mu) / j;
            let c = (outer(&b, &b) * *lambda + odot(&b, &b) * (2.0 * mu)) / j;
            (s, c)
        }
        CoupledMaterial::FiberExpLinear(fl) => {
            let n = f * a0;
            let (_, w1, w2) = fl.curve(n.norm_squared());
            let nn = dyad(&n, &n);
            (nn * (2.0 * w1 / j), outer(&nn, &nn) * (4.0 * w2 / j))
        }
        CoupledMaterial::PrescribedActive(a) => (a.stress(f, a0, activation), Matrix6::zeros()),
    }
}
