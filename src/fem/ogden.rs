//! The uncoupled Ogden material (FEBio "Ogden"), in principal stretches: with `λ̃_a` the
//! principal stretches of `F̃ = J^{-1/3} F` (`λ̃_a²` the eigenvalues of `b̃`, eigenvectors `n_a`),
//!
//! `W̃ = Σ_p c_p / m_p² (λ̃1^{m_p} + λ̃2^{m_p} + λ̃3^{m_p} − 3)`.
//!
//! The fictitious Kirchhoff stress is coaxial with `b̃`, principal values `τ_a = Σ_p c_p/m_p λ̃_a^{m_p}`;
//! its spatial tangent (the spectral form, e.g. Bonet & Wood §6.6) is
//!
//! `J c̄ = Σ_a (Σ_p c_p λ̃_a^{m_p} − 2τ_a) N_a⊗N_a + Σ_{a<b} 4 E_ab N_a ⊙ N_b`,
//! `E_ab = (τ_a λ̃_b² − τ_b λ̃_a²)/(λ̃_a² − λ̃_b²)`, with the limit
//! `E_ab = ½ Σ_p c_p/m_p (m_p − 2) λ̃^{m_p}` for equal stretches (`N_a = n_a⊗n_a`), and the
//! deviatoric stress and tangent follow by the isochoric projection, as for the other uncoupled
//! materials.
use super::tensor::{isochoric_projection, odot, outer};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// Relative gap under which two squared stretches count as equal (FEBio snaps eigenvalues
/// closer than 1e-12).
const EQUAL: f64 = 1e-12;

/// Ogden terms `(c_p, m_p)`: `c_p` in MPa, `m_p ≠ 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ogden {
    pub terms: Vec<(f64, f64)>,
}

impl Ogden {
    /// `Σ_p c_p/m_p λ^{m_p}` (principal Kirchhoff stress) and `Σ_p c_p λ^{m_p}` (its derivative
    /// in `ln λ`).
    fn principal(&self, lam: f64) -> (f64, f64) {
        self.terms.iter().fold((0.0, 0.0), |(t, dt), &(c, m)| {
            let p = lam.powf(m);
            (t + c / m * p, dt + c * p)
        })
    }

    /// Isochoric energy at the deviatoric left Cauchy–Green tensor `b̃`.
    pub fn energy(&self, b_dev: &Matrix3<f64>) -> f64 {
        let (lam2, _) = symmetric_eigen(b_dev);
        self.terms
            .iter()
            .map(|&(c, m)| {
                let sum: f64 = lam2.iter().map(|l2| l2.sqrt().powf(m)).sum();
                c / (m * m) * (sum - 3.0)
            })
            .sum()
    }

    /// Deviatoric Cauchy stress and spatial tangent at deformation `f`.
    pub fn response(&self, f: &Matrix3<f64>) -> (Matrix3<f64>, Matrix6<f64>) {
        let j = f.determinant();
        let ft = f * j.powf(-1.0 / 3.0);
        let (lam2, vectors) = symmetric_eigen(&(ft * ft.transpose()));
        let dyads: Vec<Matrix3<f64>> = (0..3)
            .map(|a| {
                let n = vectors.column(a);
                n * n.transpose()
            })
            .collect();
        let mut tau = [0.0; 3];
        let mut s_bar = Matrix3::zeros();
        let mut c_bar = Matrix6::zeros();
        for a in 0..3 {
            let (t, dt) = self.principal(lam2[a].sqrt());
            tau[a] = t;
            s_bar += dyads[a] * (t / j);
            c_bar += outer(&dyads[a], &dyads[a]) * ((dt - 2.0 * t) / j);
        }
        for a in 0..3 {
            for b in a + 1..3 {
                let gap = lam2[a] - lam2[b];
                let e = if gap.abs() > EQUAL * lam2[a].abs().max(lam2[b].abs()) {
                    (tau[a] * lam2[b] - tau[b] * lam2[a]) / gap
                } else {
                    let (t, dt) = self.principal(lam2[a].sqrt());
                    0.5 * dt - t
                };
                c_bar += odot(&dyads[a], &dyads[b]) * (4.0 * e / j);
            }
        }
        isochoric_projection(&s_bar, &c_bar)
    }
}

/// Eigenvalues and unit eigenvectors (columns) of a symmetric 3×3 matrix by cyclic Jacobi
/// rotations, to round-off (deterministic; ten sweeps are far more than a 3×3 needs).
pub fn symmetric_eigen(m: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let mut a = (m + m.transpose()) * 0.5;
    let mut v = Matrix3::identity();
    let scale = a.norm().max(f64::MIN_POSITIVE);
    for _ in 0..10 {
        let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
        if off.sqrt() <= 1e-16 * scale {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[(p, q)] == 0.0 {
                continue;
            }
            // The rotation that zeroes a_pq: t = tan θ, the smaller root of t² + 2τt − 1 = 0.
            let tau = (a[(q, q)] - a[(p, p)]) / (2.0 * a[(p, q)]);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let t = if tau == 0.0 { 1.0 } else { t };
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            let mut r = Matrix3::identity();
            r[(p, p)] = c;
            r[(q, q)] = c;
            r[(p, q)] = s;
            r[(q, p)] = -s;
            a = r.transpose() * a * r;
            a[(p, q)] = 0.0;
            a[(q, p)] = 0.0;
            v *= r;
        }
    }
    (Vector3::new(a[(0, 0)], a[(1, 1)], a[(2, 2)]), v)
}
