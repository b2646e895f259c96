//! Stress and tangent of an isochoric strain energy written in the invariants of `C̃` (§4.3.3).
//!
//! For `W̃(Ĩ1, Ĩ2, Ĩ4, Ĩ5)` with `C̃ = J^{-2/3} C`, `Ĩ1 = tr C̃`, `Ĩ2 = ½(Ĩ1² − tr C̃²)`,
//! `Ĩ4 = a0·C̃a0`, `Ĩ5 = a0·C̃²a0`, the fictitious second Piola–Kirchhoff stress and tangent are
//!
//! `S̄ = 2 Σ_i W_i ∂I_i/∂C̃`,
//! `ℂ̄ = 4 Σ_ij W_ij ∂I_i/∂C̃ ⊗ ∂I_j/∂C̃ + 4 W_2 (I⊗I − 𝕀) + 8 W_5 (I ⊙ a0⊗a0)`,
//!
//! with `∂I1 = I`, `∂I2 = Ĩ1 I − C̃`, `∂I4 = a0⊗a0`, `∂I5 = a0⊗C̃a0 + C̃a0⊗a0`. The spatial
//! fictitious quantities are `s̄ = J⁻¹ F̃ S̄ F̃ᵀ`, `c̄ = J⁻¹ F̃F̃F̃F̃ ℂ̄`, and the deviatoric Cauchy
//! stress and tangent follow by the isochoric projection (`tensor::isochoric_projection`). This is
//! FEBio's construction for its uncoupled materials (FEUncoupledMaterial, FEMuscleMaterial).
use super::tensor::{
    dev, dyad, identity4, identity_outer, isochoric_projection, odot, push_forward, to_voigt,
};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The four invariants of `C̃` used by the uncoupled materials, and the deviatoric fibre stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Invariants {
    /// `Ĩ1 = tr C̃`.
    pub i1: f64,
    /// `Ĩ2 = ½(Ĩ1² − tr C̃²)`.
    pub i2: f64,
    /// `Ĩ4 = a0·C̃a0` (squared deviatoric fibre stretch).
    pub i4: f64,
    /// `Ĩ5 = a0·C̃²a0`.
    pub i5: f64,
    /// `λ̃ = √Ĩ4`, or, from a deformation gradient, `|F a0| J^{-1/3}` as FEBio's muscle material
    /// computes it (its rounding decides the side of the passive curve's kink at `λ̃ = Lofl`).
    pub fibre_stretch: f64,
}

impl Invariants {
    /// Invariants of `C̃` with the unit reference fibre `a0`.
    pub fn of(c: &Matrix3<f64>, a0: &Vector3<f64>) -> Self {
        let i1 = c.trace();
        let ca = c * a0;
        let i4 = a0.dot(&ca);
        Invariants {
            i1,
            i2: 0.5 * (i1 * i1 - (c * c).trace()),
            i4,
            i5: ca.dot(&ca),
            fibre_stretch: i4.sqrt(),
        }
    }

    /// [`Invariants::of`] the isochoric part `iso` of `f`, with the fibre stretch from `f`.
    pub fn of_deformation(f: &Matrix3<f64>, iso: &Isochoric, a0: &Vector3<f64>) -> Self {
        Invariants {
            fibre_stretch: (f * a0).norm() * iso.j.powf(-1.0 / 3.0),
            ..Invariants::of(&iso.c, a0)
        }
    }
}

/// First and second derivatives of `W̃` with respect to `(Ĩ1, Ĩ2, Ĩ4, Ĩ5)`, in that order.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InvariantDerivatives {
    /// `∂W/∂I_i`.
    pub d: [f64; 4],
    /// `∂²W/∂I_i∂I_j` (symmetric).
    pub dd: [[f64; 4]; 4],
}

impl InvariantDerivatives {
    /// Adds another set of derivatives (energies of a mixture add).
    pub fn add(&mut self, other: &InvariantDerivatives) {
        for i in 0..4 {
            self.d[i] += other.d[i];
            for j in 0..4 {
                self.dd[i][j] += other.dd[i][j];
            }
        }
    }
}

/// `∂I_i/∂C̃` of `(Ĩ1, Ĩ2, Ĩ4, Ĩ5)` at `C̃ = c`.
fn invariant_gradients(c: &Matrix3<f64>, a0: &Vector3<f64>) -> [Matrix3<f64>; 4] {
    let id = Matrix3::identity();
    let ca = c * a0;
    [
        id,
        id * c.trace() - c,
        dyad(a0, a0),
        dyad(a0, &ca) + dyad(&ca, a0),
    ]
}

/// Fictitious reference stress `S̄ = 2 Σ_i W_i ∂I_i/∂C̃`.
fn reference_stress(grads: &[Matrix3<f64>; 4], w: &InvariantDerivatives) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for (g, d) in grads.iter().zip(&w.d) {
        s += g * (2.0 * d);
    }
    s
}

/// Fictitious reference tangent `ℂ̄` (the module header's formula); the outer products are
/// formed from the gradients' Voigt vectors, computed once.
fn reference_tangent(
    grads: &[Matrix3<f64>; 4],
    a0: &Vector3<f64>,
    w: &InvariantDerivatives,
) -> Matrix6<f64> {
    let voigt = grads.map(|g| to_voigt(&g));
    let mut cc = Matrix6::zeros();
    for i in 0..4 {
        for j in 0..4 {
            if w.dd[i][j] != 0.0 {
                let scale = 4.0 * w.dd[i][j];
                for q in 0..6 {
                    for p in 0..6 {
                        cc[(p, q)] += (voigt[i][p] * voigt[j][q]) * scale;
                    }
                }
            }
        }
    }
    if w.d[1] != 0.0 {
        cc += (identity_outer() - identity4()) * (4.0 * w.d[1]);
    }
    if w.d[3] != 0.0 {
        cc += odot(&Matrix3::identity(), &dyad(a0, a0)) * (8.0 * w.d[3]);
    }
    cc
}

/// Fictitious reference stress `S̄` and tangent `ℂ̄` from invariant derivatives.
pub fn reference_response(
    c: &Matrix3<f64>,
    a0: &Vector3<f64>,
    w: &InvariantDerivatives,
) -> (Matrix3<f64>, Matrix6<f64>) {
    let grads = invariant_gradients(c, a0);
    (
        reference_stress(&grads, w),
        reference_tangent(&grads, a0, w),
    )
}

/// The isochoric part of a deformation gradient `F`: `J`, `F̃ = J^{-1/3} F` and `C̃ = F̃ᵀF̃`.
#[derive(Debug, Clone, Copy)]
pub struct Isochoric {
    /// `J = det F`.
    pub j: f64,
    /// `F̃ = J^{-1/3} F`.
    pub ft: Matrix3<f64>,
    /// `C̃ = F̃ᵀF̃`.
    pub c: Matrix3<f64>,
}

impl Isochoric {
    /// The isochoric part of `f`.
    pub fn of(f: &Matrix3<f64>) -> Self {
        let j = f.determinant();
        let ft = f * j.powf(-1.0 / 3.0);
        Isochoric {
            j,
            ft,
            c: ft.transpose() * ft,
        }
    }
}

/// Deviatoric Cauchy stress and spatial tangent of an invariant-based isochoric energy.
pub fn deviatoric_response(
    iso: &Isochoric,
    a0: &Vector3<f64>,
    w: &InvariantDerivatives,
) -> (Matrix3<f64>, Matrix6<f64>) {
    let Isochoric { j, ft, c } = *iso;
    let (s_ref, c_ref) = reference_response(&c, a0, w);
    let s_bar = ft * s_ref * ft.transpose() / j;
    let c_bar = push_forward(&ft, &c_ref) / j;
    isochoric_projection(&s_bar, &c_bar)
}

/// The stress of [`deviatoric_response`] alone (the same operations, bit for bit), for a
/// residual that needs no tangent.
pub fn deviatoric_stress(
    iso: &Isochoric,
    a0: &Vector3<f64>,
    w: &InvariantDerivatives,
) -> Matrix3<f64> {
    let Isochoric { j, ft, c } = *iso;
    let s_ref = reference_stress(&invariant_gradients(&c, a0), w);
    dev(&(ft * s_ref * ft.transpose() / j))
}
