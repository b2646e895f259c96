//! Small dense tensor helpers for finite-strain continuum mechanics (§4.3.3).
//!
//! Symmetric second-order tensors are `nalgebra::Matrix3<f64>`; fourth-order tensors with minor
//! symmetries are stored as 6×6 Voigt matrices of *tensor components* in FEBio's order
//! `xx, yy, zz, xy, yz, xz`, so that `D[I][J] = c_ijkl` with `I ~ (ij)`, `J ~ (kl)`.
//! With the engineering-shear strain–displacement matrix `B`, `Bᵀ D B` is then the material
//! stiffness.
//!
//! Operations:
//! - `outer(A, B)`: `(A ⊗ B)_ijkl = A_ij B_kl`;
//! - `odot(A, B)`: `(A ⊙ B)_ijkl = ½ (A_ik B_jl + A_il B_jk)` (symmetrised), `𝕀 = I ⊙ I`;
//! - `push_forward(F, ℂ)`: `c_ijkl = F_iA F_jB F_kC F_lD ℂ_ABCD`, computed as `T ℂ Tᵀ` with the
//!   Voigt transformation `T_{(ij),(AB)} = F_iA F_jB + [A≠B] F_iB F_jA`;
//! - `isochoric_projection(s̄, c̄)`: with `ℙ = 𝕀 − ⅓ I⊗I`,
//!   `σ̃ = dev s̄`, `c̃ = ℙ:c̄:ℙ + ⅔ tr(s̄) ℙ − ⅔ (dev s̄ ⊗ I + I ⊗ dev s̄)` (Holzapfel 2000, §6.6).
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Voigt pairs in FEBio's order.
pub const VOIGT_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];

/// Voigt index of the tensor component `(i, j)`.
pub const fn voigt_index(i: usize, j: usize) -> usize {
    const MAP: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];
    MAP[i][j]
}

/// A symmetric tensor as a Voigt vector of tensor components (no factor 2 on shears).
pub fn to_voigt(m: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::from_fn(|k, _| {
        let (i, j) = VOIGT_PAIRS[k];
        0.5 * (m[(i, j)] + m[(j, i)])
    })
}

/// The deviatoric part `A − ⅓ tr(A) I`.
pub fn dev(m: &Matrix3<f64>) -> Matrix3<f64> {
    m - Matrix3::identity() * (m.trace() / 3.0)
}

/// `(A ⊗ B)_ijkl = A_ij B_kl`.
pub fn outer(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix6<f64> {
    to_voigt(a) * to_voigt(b).transpose()
}

/// `(A ⊙ B)_ijkl = ¼ (A_ik B_jl + A_il B_jk + B_ik A_jl + B_il A_jk)`: symmetric in both pairs.
pub fn odot(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix6<f64> {
    Matrix6::from_fn(|p, q| {
        let (i, j) = VOIGT_PAIRS[p];
        let (k, l) = VOIGT_PAIRS[q];
        0.25 * (a[(i, k)] * b[(j, l)]
            + a[(i, l)] * b[(j, k)]
            + b[(i, k)] * a[(j, l)]
            + b[(i, l)] * a[(j, k)])
    })
}

/// The symmetric fourth-order identity `𝕀`.
pub fn identity4() -> Matrix6<f64> {
    Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 0.5, 0.5, 0.5))
}

/// `I ⊗ I`.
pub fn identity_outer() -> Matrix6<f64> {
    let i = Matrix3::identity();
    outer(&i, &i)
}

/// Push-forward `c_ijkl = F_iA F_jB F_kC F_lD ℂ_ABCD` (no 1/J factor).
pub fn push_forward(f: &Matrix3<f64>, c: &Matrix6<f64>) -> Matrix6<f64> {
    let t = Matrix6::from_fn(|p, q| {
        let (i, j) = VOIGT_PAIRS[p];
        let (a, b) = VOIGT_PAIRS[q];
        if a == b {
            f[(i, a)] * f[(j, b)]
        } else {
            f[(i, a)] * f[(j, b)] + f[(i, b)] * f[(j, a)]
        }
    });
    t * c * t.transpose()
}

/// Deviatoric Cauchy stress and tangent from a fictitious (spatial, unprojected) stress `s̄` and
/// tangent `c̄`: the standard isochoric projection written in the module header.
pub fn isochoric_projection(
    s_bar: &Matrix3<f64>,
    c_bar: &Matrix6<f64>,
) -> (Matrix3<f64>, Matrix6<f64>) {
    let i = Matrix3::identity();
    let proj = identity4() - identity_outer() / 3.0;
    let sd = dev(s_bar);
    let c = project(c_bar) + proj * (2.0 / 3.0 * s_bar.trace())
        - (outer(&sd, &i) + outer(&i, &sd)) * (2.0 / 3.0);
    (sd, c)
}

/// `ℙ:c:ℙ` with `ℙ = 𝕀 − ⅓ I⊗I`, expanded (`𝕀:c = c:𝕀 = c` for a minor-symmetric `c`):
/// `c − ⅓ (I⊗(I:c) + (c:I)⊗I) + ⅑ (I:c:I) I⊗I`, where in Voigt components `(I:c)_q` is the sum
/// of the normal rows of column `q`, `(c:I)_p` that of the normal columns of row `p`, and
/// `I:c:I` the sum of the normal block. The same as `double_contract` twice, without its 6×6
/// products.
pub fn project(c: &Matrix6<f64>) -> Matrix6<f64> {
    let col_sums = Vector6::from_fn(|q, _| c[(0, q)] + c[(1, q)] + c[(2, q)]);
    let row_sums = Vector6::from_fn(|p, _| c[(p, 0)] + c[(p, 1)] + c[(p, 2)]);
    let total = col_sums[0] + col_sums[1] + col_sums[2];
    Matrix6::from_fn(|p, q| {
        let mut v = c[(p, q)];
        if p < 3 {
            v -= col_sums[q] / 3.0;
        }
        if q < 3 {
            v -= row_sums[p] / 3.0;
        }
        if p < 3 && q < 3 {
            v += total / 9.0;
        }
        v
    })
}

/// Double contraction of fourth-order tensors, `(A : B)_ijkl = A_ijmn B_mnkl`: in Voigt tensor
/// components the shear pairs count twice, `A W B` with `W = diag(1, 1, 1, 2, 2, 2)`.
pub fn double_contract(a: &Matrix6<f64>, b: &Matrix6<f64>) -> Matrix6<f64> {
    let w = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 2.0, 2.0, 2.0));
    a * w * b
}

/// Contraction of a Voigt fourth-order tensor with a symmetric second-order tensor:
/// `(ℂ : A)_ij = ℂ_ijkl A_kl`.
pub fn contract(c: &Matrix6<f64>, a: &Matrix3<f64>) -> Matrix3<f64> {
    let mut av = to_voigt(a);
    for k in 3..6 {
        av[k] *= 2.0;
    }
    from_voigt(&(c * av))
}

/// A symmetric tensor from its Voigt vector of tensor components.
pub fn from_voigt(v: &Vector6<f64>) -> Matrix3<f64> {
    Matrix3::new(v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2])
}

/// `a ⊗ b` as a 3×3 matrix.
pub fn dyad(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    a * b.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity4_contracts_to_identity_map() {
        let a = Matrix3::new(1.0, 2.0, 3.0, 2.0, 5.0, 6.0, 3.0, 6.0, 9.0);
        assert!((contract(&identity4(), &a) - a).norm() < 1e-14);
        assert!(
            (contract(&odot(&Matrix3::identity(), &Matrix3::identity()), &a) - a).norm() < 1e-14
        );
    }

    #[test]
    fn the_expanded_projection_is_the_double_contraction() {
        let b = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.4, 0.1, -0.4, 3.0);
        let a = Matrix3::new(0.5, -0.2, 0.7, -0.2, 1.5, 0.1, 0.7, 0.1, -0.8);
        // Minor-symmetric, not major-symmetric.
        let c = odot(&b, &a) * 1.3 + outer(&a, &b) + outer(&b, &Matrix3::identity()) * 0.4;
        let proj = identity4() - identity_outer() / 3.0;
        let expected = double_contract(&double_contract(&proj, &c), &proj);
        assert!((project(&c) - expected).norm() < 1e-13 * expected.norm());
    }

    #[test]
    fn push_forward_matches_index_form() {
        let f = Matrix3::new(1.1, 0.2, -0.1, 0.05, 0.9, 0.3, 0.0, -0.2, 1.2);
        let b = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.4, 0.1, -0.4, 3.0);
        let c = odot(&b, &b) + outer(&b, &Matrix3::identity());
        let pushed = push_forward(&f, &c);
        // Index form: for ℂ = B⊙B, push-forward is (FBFᵀ)⊙(FBFᵀ); for B⊗I it is (FBFᵀ)⊗(FFᵀ).
        let fb = f * b * f.transpose();
        let ff = f * f.transpose();
        let expected = odot(&fb, &fb) + outer(&fb, &ff);
        assert!((pushed - expected).norm() < 1e-12 * expected.norm());
    }
}
