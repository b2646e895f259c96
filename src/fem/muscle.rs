//! Blemker's transversely isotropic skeletal-muscle material, exactly as FEBio's
//! "muscle material" (FEBioMech/FEMuscleMaterial.cpp), used for the MG muscle belly (§4.3.3,
//! Table 4.2 B).
//!
//! With `λ̃ = √Ĩ4` the deviatoric fibre stretch (computed as FEBio does, `|F a0| J^{-1/3}`, where
//! a deformation gradient is at hand: the reference state sits on the passive curve's kink at
//! `λ̃ = Lofl = 1`, and which branch a point takes there is decided by the last bit of `λ̃`, so
//! the first tangent, and with it FEBio's path, follows FEBio's rounding) and Criscione's invariants
//! `B1² = Ĩ5/Ĩ4² − 1` (along-fibre shear) and `B2 = acosh w`, `w = (Ĩ1Ĩ4 − Ĩ5)/(2√Ĩ4)`
//! (cross-fibre shear), the isochoric energy is
//!
//! `W̃ = G1 B1² + G2 B2² + (9/16) G3 (ln Ĩ4)² + W_f(λ̃)`,
//!
//! where only the fibre part's derivative is defined:
//! `∂W_f/∂λ̃ = smax (f_p(λ̃) + α f_a(λ̃)) / Lofl`, with `x = λ̃/Lofl`,
//! - passive `f_p = 0` (λ̃ ≤ Lofl), `P1 (e^{P2(x−1)} − 1)` (λ̃ < λ*), `P3 x + P4` beyond, where
//!   `P3 = P1 P2 e^{P2(λ*/Lofl − 1)}`, `P4 = P1(e^{P2(λ*/Lofl−1)} − 1) − P3 λ*/Lofl`;
//! - active `f_a = 9(x−0.4)²` on (0.4, 0.6], `1 − 4(1−x)²` on (0.6, 1.4), `9(x−1.6)²` on
//!   [1.4, 1.6), 0 elsewhere;
//! - activation `α = scale·lc(t)`, not clamped.
//!
//! `∂B2²/∂w = 2β`, `β = acosh(w)/√(w²−1)`, `∂²B2²/∂w² = 2ξ`, `ξ = (1 − wβ)/(w²−1)`; as FEBio, for
//! `w ≤ 1.0001` FEBio's limit `β = 1` is used in the stress, and `ξ = 0`, its exact derivative,
//! in the tangent (FEBio uses `ξ = −1/3` there, which only changes its convergence rate).
use super::invariants::{InvariantDerivatives, Invariants};
use super::model::Param;

/// Parameters of the muscle material (FEBio names in brackets).
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleParams {
    /// Along-fibre shear modulus parameter [g1] (small-strain modulus 2·G1), MPa.
    pub g1: f64,
    /// Cross-fibre shear modulus parameter [g2], MPa.
    pub g2: f64,
    /// Fibre-stretch regularisation [g3], MPa.
    pub g3: f64,
    /// Passive exponential scale [p1], dimensionless.
    pub p1: f64,
    /// Passive exponential rate [p2].
    pub p2: f64,
    /// Optimal fibre stretch [Lofl].
    pub lofl: f64,
    /// Maximum isometric stress [smax], MPa.
    pub smax: f64,
    /// Stretch where the passive curve turns linear [lam_max], λ*.
    pub lam_max: f64,
    /// Activation `α(t) = value·lc(t)` [activation].
    pub activation: Param,
}

impl MuscleParams {
    /// The dissertation's muscle (Table 4.2 B): K = 10 is the bulk modulus of the wrapper.
    pub fn dissertation() -> Self {
        MuscleParams {
            g1: 5e-4,
            g2: 5e-4,
            g3: 0.0,
            p1: 0.05,
            p2: 6.6,
            lofl: 1.0,
            smax: 0.3,
            lam_max: 1.4,
            activation: Param::constant(0.0),
        }
    }

    /// Passive fibre curve `f_p(λ̃)` and its derivative with respect to λ̃.
    pub fn passive(&self, lam: f64) -> (f64, f64) {
        let x = lam / self.lofl;
        if lam <= self.lofl {
            (0.0, 0.0)
        } else if lam < self.lam_max {
            let e = (self.p2 * (x - 1.0)).exp();
            (self.p1 * (e - 1.0), self.p1 * self.p2 * e / self.lofl)
        } else {
            let xm = self.lam_max / self.lofl;
            let em = (self.p2 * (xm - 1.0)).exp();
            let p3 = self.p1 * self.p2 * em;
            let p4 = self.p1 * (em - 1.0) - p3 * xm;
            (p3 * x + p4, p3 / self.lofl)
        }
    }

    /// Active force–length curve `f_a(λ̃)` and its derivative with respect to λ̃.
    pub fn active(&self, lam: f64) -> (f64, f64) {
        let x = lam / self.lofl;
        if x <= 0.4 || x >= 1.6 {
            (0.0, 0.0)
        } else if x <= 0.6 {
            (9.0 * (x - 0.4).powi(2), 18.0 * (x - 0.4) / self.lofl)
        } else if x >= 1.4 {
            (9.0 * (x - 1.6).powi(2), 18.0 * (x - 1.6) / self.lofl)
        } else {
            (1.0 - 4.0 * (1.0 - x).powi(2), 8.0 * (1.0 - x) / self.lofl)
        }
    }

    /// Invariant derivatives of `W̃` at activation `alpha`.
    pub fn derivatives(&self, inv: &Invariants, alpha: f64) -> InvariantDerivatives {
        let (i1, i4, i5) = (inv.i1, inv.i4, inv.i5);
        let lam = inv.fibre_stretch;
        let mut w = InvariantDerivatives::default();
        // Along-fibre shear: F1 = G1 (I5/I4² − 1).
        w.d[2] += -2.0 * self.g1 * i5 / i4.powi(3);
        w.d[3] += self.g1 / (i4 * i4);
        w.dd[2][2] += 6.0 * self.g1 * i5 / i4.powi(4);
        w.dd[2][3] += -2.0 * self.g1 / i4.powi(3);
        // Cross-fibre shear: F2 = G2 acosh(w)².
        let ww = (i1 * i4 - i5) / (2.0 * lam);
        let (beta, ksi) = if ww > 1.0001 {
            let beta = ww.acosh() / (ww * ww - 1.0).sqrt();
            (beta, (1.0 - ww * beta) / (ww * ww - 1.0))
        } else {
            // FEBio's stress uses β = 1 here; its exact derivative has ξ = dβ/dw = 0 (FEBio's
            // tangent uses the limit −1/3, which is not the derivative of the stress it computes
            // and spoils Newton's convergence where fibres are nearly uniaxially stretched).
            (1.0, 0.0)
        };
        let dw = [
            0.5 * lam,
            0.25 * i1 / lam + 0.25 * i5 / (i4 * lam),
            -0.5 / lam,
        ];
        let d2w = [
            [0.0, 0.25 / lam, 0.0],
            [
                0.25 / lam,
                -0.125 * i1 / (i4 * lam) - 0.375 * i5 / (i4 * i4 * lam),
                0.25 / (i4 * lam),
            ],
            [0.0, 0.25 / (i4 * lam), 0.0],
        ];
        let slots = [0usize, 2, 3];
        for (a, &sa) in slots.iter().enumerate() {
            w.d[sa] += self.g2 * 2.0 * beta * dw[a];
            for (b, &sb) in slots.iter().enumerate() {
                w.dd[sa][sb] += self.g2 * (2.0 * ksi * dw[a] * dw[b] + 2.0 * beta * d2w[a][b]);
            }
        }
        // Fibre regularisation: F3 = (9/16) G3 (ln I4)².
        if self.g3 != 0.0 {
            w.d[2] += 9.0 / 8.0 * self.g3 * i4.ln() / i4;
            w.dd[2][2] += 9.0 / 8.0 * self.g3 * (1.0 - i4.ln()) / (i4 * i4);
        }
        // Fibre: dW/dλ = smax (f_p + α f_a)/Lofl; W4 = (dW/dλ)/(2λ), W44 = ¼(d²W/dλ² − (dW/dλ)/λ)/I4.
        let (fp, dfp) = self.passive(lam);
        let (fa, dfa) = self.active(lam);
        let t = self.smax * (fp + alpha * fa) / self.lofl;
        let dt = self.smax * (dfp + alpha * dfa) / self.lofl;
        w.d[2] += t / (2.0 * lam);
        w.dd[2][2] += 0.25 * (dt - t / lam) / i4;
        // Symmetrise the mixed second derivatives written on one side above.
        let m = w.dd[2][3];
        w.dd[3][2] = m;
        w
    }
}
