//! Element internal forces and consistent stiffness in the updated-Lagrangian form FEBio uses
//! (§4.3.3).
//!
//! At each integration point, with `F = Σ_a x_a ⊗ ∇_X N_a`, `J = det F`, `∇_x N_a = F⁻ᵀ ∇_X N_a`,
//! `dv = J dV`:
//!
//! `f_a = ∫ σ ∇_x N_a dv`,
//! `K_ab = ∫ [B_aᵀ c B_b + (∇_x N_a · σ ∇_x N_b) I] dv`  (material + geometric stiffness).
//!
//! - **TET4** (FEBio's default TET4G1): one point at (¼,¼,¼), weight ⅙, the material's total
//!   stress and tangent: a pure displacement formulation with the `U(J)` penalty, which locks for
//!   `K/G ≈ 2·10⁴`.
//! - **HEX8, uncoupled material**: FEBio's three-field (mean-dilatation) element.
//!   `J̄ = v/V` (`v = ∫ J dV`), `p̄ = U'(J̄)`; at the points `σ = σ̃(F) + p̄ I` and
//!   `c = c̃ + p̄ (I⊗I − 2𝕀)`; dilatational stiffness `K_ab += (U''(J̄)/V) g_a ⊗ g_b`,
//!   `g_a = ∫ ∇_x N_a dv`. It does not lock.
//! - **HEX8, coupled material**: plain 2×2×2 Gauss displacement element.
//!
//! An element with `J ≤ 0` at a point is reported as inverted (the solver then cuts the step).
use super::material::{pressure_tangent, volumetric, Material, Rounding};
use super::model::ElementKind;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};

/// Reference coordinates (ξ, η, ζ) of the eight HEX8 nodes, in VTK/FEBio order.
pub const HEX8_CORNER_SIGNS: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// What one element contributes at the current configuration.
#[derive(Debug, Clone)]
pub struct ElementResult {
    /// Internal force, 3 per node (x, y, z of node 0, then node 1, ...).
    pub force: DVector<f64>,
    /// Stiffness, `3n × 3n` (empty when not requested).
    pub stiffness: DMatrix<f64>,
    /// Cauchy stress averaged over the integration points.
    pub stress: Matrix3<f64>,
    /// `J` averaged over the integration points.
    pub j: f64,
    /// Deformation gradient averaged over the integration points (exact for TET4).
    pub f: Matrix3<f64>,
}

/// An element turned inside out (`J ≤ 0` at an integration point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inverted {
    /// The Jacobian found.
    pub j: f64,
}

/// Reference-coordinate shape-function gradients `∂N_a/∂ξ` and weights at the points of a rule.
pub fn quadrature(kind: ElementKind) -> Vec<(Vec<Vector3<f64>>, f64)> {
    match kind {
        ElementKind::Tet4 => {
            let g = vec![
                Vector3::new(-1.0, -1.0, -1.0),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(0.0, 1.0, 0.0),
                Vector3::new(0.0, 0.0, 1.0),
            ];
            vec![(g, 1.0 / 6.0)]
        }
        ElementKind::Hex8 => {
            const S: [[f64; 3]; 8] = HEX8_CORNER_SIGNS;
            let q = 1.0 / 3f64.sqrt();
            let mut pts = Vec::with_capacity(8);
            for gk in [-q, q] {
                for gj in [-q, q] {
                    for gi in [-q, q] {
                        let p = [gi, gj, gk];
                        let grads = S
                            .iter()
                            .map(|s| {
                                let f = |d: usize| 1.0 + s[d] * p[d];
                                Vector3::new(
                                    0.125 * s[0] * f(1) * f(2),
                                    0.125 * s[1] * f(0) * f(2),
                                    0.125 * s[2] * f(0) * f(1),
                                )
                            })
                            .collect();
                        pts.push((grads, 1.0));
                    }
                }
            }
            pts
        }
    }
}

/// The rule of [`quadrature`], built once per element kind.
fn rule(kind: ElementKind) -> &'static [(Vec<Vector3<f64>>, f64)] {
    static TET4: std::sync::OnceLock<Vec<(Vec<Vector3<f64>>, f64)>> = std::sync::OnceLock::new();
    static HEX8: std::sync::OnceLock<Vec<(Vec<Vector3<f64>>, f64)>> = std::sync::OnceLock::new();
    match kind {
        ElementKind::Tet4 => TET4.get_or_init(|| quadrature(kind)),
        ElementKind::Hex8 => HEX8.get_or_init(|| quadrature(kind)),
    }
}

/// Shape functions of a point given in natural coordinates (used to carry points with the mesh).
pub fn shape_functions(kind: ElementKind, xi: &Vector3<f64>) -> Vec<f64> {
    match kind {
        ElementKind::Tet4 => vec![1.0 - xi.x - xi.y - xi.z, xi.x, xi.y, xi.z],
        ElementKind::Hex8 => {
            let s = [
                [-1.0, -1.0, -1.0],
                [1.0, -1.0, -1.0],
                [1.0, 1.0, -1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, -1.0, 1.0],
                [1.0, -1.0, 1.0],
                [1.0, 1.0, 1.0],
                [-1.0, 1.0, 1.0],
            ];
            s.iter()
                .map(|s| 0.125 * (1.0 + s[0] * xi.x) * (1.0 + s[1] * xi.y) * (1.0 + s[2] * xi.z))
                .collect()
        }
    }
}

/// The most nodes of an element kind, and the most integration points of its rule (HEX8: 8).
pub const MAX_NODES: usize = 8;

/// The kinematics at one integration point of an element with `N` nodes.
#[derive(Clone, Copy)]
struct Point<const N: usize> {
    f: Matrix3<f64>,
    j: f64,
    grad_x: [Vector3<f64>; N],
    dv: f64,
    dv0: f64,
}

/// `∂x/∂ξ = Σ_a x_a ⊗ ∂N_a/∂ξ` of the nodal positions `x` at a point with gradients `grads`.
fn jacobian(x: &[Vector3<f64>], grads: &[Vector3<f64>]) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    for (xa, g) in x.iter().zip(grads) {
        j += xa * g.transpose();
    }
    j
}

/// `(∂X/∂ξ)⁻¹` by cofactors over the determinant `det`, term by term as FEBio's
/// `FESolidDomain::invjac0` forms it, so that `F` below has FEBio's rounding (the muscle's passive
/// fibre curve has a kink at `λ̃ = Lofl`, which the reference state sits on: which side a point
/// falls is decided by the last bit of `F`).
fn reference_inverse(j: &Matrix3<f64>, det: f64) -> Matrix3<f64> {
    let deti = 1.0 / det;
    let m = |r: usize, c: usize| j[(r, c)];
    let mut ji = Matrix3::zeros();
    ji[(0, 0)] = deti * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1));
    ji[(1, 0)] = deti * (m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2));
    ji[(2, 0)] = deti * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    ji[(0, 1)] = deti * (m(0, 2) * m(2, 1) - m(0, 1) * m(2, 2));
    ji[(1, 1)] = deti * (m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0));
    ji[(2, 1)] = deti * (m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1));
    ji[(0, 2)] = deti * (m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2));
    ji[(1, 2)] = deti * (m(0, 2) * m(1, 0) - m(0, 0) * m(1, 2));
    ji[(2, 2)] = deti * (m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0));
    ji
}

/// `F = Σ_a x_a ⊗ ∇_X N_a` with `∇_X N_a = J0⁻ᵀ ∂N_a/∂ξ`, summed node by node as FEBio's
/// `FESolidDomain::defgrad` does.
fn deformation_gradient(
    j0_inv: &Matrix3<f64>,
    grads: &[Vector3<f64>],
    x: &[Vector3<f64>],
) -> Matrix3<f64> {
    let ji = |r: usize, c: usize| j0_inv[(r, c)];
    let mut f = Matrix3::zeros();
    for (g, xa) in grads.iter().zip(x) {
        let gx = ji(0, 0) * g.x + ji(1, 0) * g.y + ji(2, 0) * g.z;
        let gy = ji(0, 1) * g.x + ji(1, 1) * g.y + ji(2, 1) * g.z;
        let gz = ji(0, 2) * g.x + ji(1, 2) * g.y + ji(2, 2) * g.z;
        for r in 0..3 {
            f[(r, 0)] += gx * xa[r];
            f[(r, 1)] += gy * xa[r];
            f[(r, 2)] += gz * xa[r];
        }
    }
    f
}

/// The kinematics at the `P` points of the rule of an `N`-node element, on the stack.
fn kinematics<const N: usize, const P: usize>(
    kind: ElementKind,
    xref: &[Vector3<f64>],
    xcur: &[Vector3<f64>],
    rounding: Rounding,
) -> Result<[Point<N>; P], Inverted> {
    let mut out = [Point {
        f: Matrix3::zeros(),
        j: 0.0,
        grad_x: [Vector3::zeros(); N],
        dv: 0.0,
        dv0: 0.0,
    }; P];
    let rule = rule(kind);
    debug_assert_eq!(rule.len(), P);
    for ((grads, w), point) in rule.iter().zip(out.iter_mut()) {
        let j0 = jacobian(xref, grads);
        let jc = jacobian(xcur, grads);
        let det0 = j0.determinant();
        let f = match rounding {
            Rounding::Febio if det0 == 0.0 => return Err(Inverted { j: 0.0 }),
            Rounding::Febio => deformation_gradient(&reference_inverse(&j0, det0), grads, xcur),
            Rounding::Plain => jc * j0.try_inverse().ok_or(Inverted { j: 0.0 })?,
        };
        let j = f.determinant();
        if j.is_nan() || j <= 0.0 || det0 <= 0.0 {
            return Err(Inverted { j });
        }
        let jc_inv_t = jc.try_inverse().ok_or(Inverted { j })?.transpose();
        for (gx, g) in point.grad_x.iter_mut().zip(grads) {
            *gx = jc_inv_t * g;
        }
        point.f = f;
        point.j = j;
        point.dv = det0 * j * *w;
        point.dv0 = det0 * *w;
    }
    Ok(out)
}

/// The smallest determinant of `∂x/∂ξ` over the element's integration points (the volume
/// scale of the element; ≤ 0 when it is degenerate or its node order is inverted).
pub fn min_jacobian(kind: ElementKind, x: &[Vector3<f64>]) -> f64 {
    rule(kind)
        .iter()
        .map(|(grads, _)| jacobian(x, grads).determinant())
        .fold(f64::INFINITY, f64::min)
}

/// The smallest `J = det F` over the element's integration points at the current positions
/// `xcur` (≤ 0, or not a number, where the element is inverted; the reference `xref` is valid).
pub fn min_det_f(kind: ElementKind, xref: &[Vector3<f64>], xcur: &[Vector3<f64>]) -> f64 {
    rule(kind)
        .iter()
        .map(|(grads, _)| jacobian(xcur, grads).determinant() / jacobian(xref, grads).determinant())
        .fold(f64::INFINITY, |m, j| {
            if m.is_nan() || j.is_nan() {
                f64::NAN
            } else {
                m.min(j)
            }
        })
}

/// Whether the element is inverted at the current positions `xcur` (`det ∂x/∂ξ ≤ 0`, or not a
/// number, at an integration point), without the rest of [`evaluate`]: a cheap test of a
/// line-search trial. The reference element is checked by `evaluate`.
pub fn is_inverted(kind: ElementKind, xcur: &[Vector3<f64>]) -> bool {
    rule(kind).iter().any(|(grads, _)| {
        let det = jacobian(xcur, grads).determinant();
        det.is_nan() || det <= 0.0
    })
}

/// `Bᵀ (c B_b)` for the node pair (a, b), `K_ab[i][k] = Σ_jl ∇_j N_a c_ijkl ∇_l N_b`, with
/// `cb = c B_b` precomputed per node; `B_aᵀ` has three nonzeros per row.
fn material_block(ga: &Vector3<f64>, cb: &nalgebra::Matrix6x3<f64>) -> Matrix3<f64> {
    let (x, y, z) = (ga.x, ga.y, ga.z);
    Matrix3::from_fn(|i, k| match i {
        0 => x * cb[(0, k)] + y * cb[(3, k)] + z * cb[(5, k)],
        1 => y * cb[(1, k)] + x * cb[(3, k)] + z * cb[(4, k)],
        _ => z * cb[(2, k)] + y * cb[(4, k)] + x * cb[(5, k)],
    })
}

/// `c B_b` for the Voigt tangent `c` (order xx, yy, zz, xy, yz, xz) and the strain-displacement
/// matrix `B_b` of the gradient `g`, whose columns have three nonzeros each.
fn c_times_b(c: &nalgebra::Matrix6<f64>, g: &Vector3<f64>) -> nalgebra::Matrix6x3<f64> {
    nalgebra::Matrix6x3::from_fn(|r, k| match k {
        0 => c[(r, 0)] * g.x + c[(r, 3)] * g.y + c[(r, 5)] * g.z,
        1 => c[(r, 1)] * g.y + c[(r, 3)] * g.x + c[(r, 4)] * g.z,
        _ => c[(r, 2)] * g.z + c[(r, 4)] * g.y + c[(r, 5)] * g.x,
    })
}

impl ElementResult {
    /// An empty result, to be filled by [`evaluate_into`] (which sizes it).
    pub fn empty() -> Self {
        ElementResult {
            force: DVector::zeros(0),
            stiffness: DMatrix::zeros(0, 0),
            stress: Matrix3::zeros(),
            j: 0.0,
            f: Matrix3::zeros(),
        }
    }
}

/// Internal force, stiffness (if `with_stiffness`) and mean stress of one element.
pub fn evaluate(
    kind: ElementKind,
    material: &Material,
    xref: &[Vector3<f64>],
    xcur: &[Vector3<f64>],
    fibre: &Vector3<f64>,
    activation: f64,
    with_stiffness: bool,
) -> Result<ElementResult, Inverted> {
    let mut out = ElementResult::empty();
    evaluate_into(
        kind,
        material,
        xref,
        xcur,
        fibre,
        activation,
        with_stiffness,
        Rounding::Plain,
        &mut out,
    )?;
    Ok(out)
}

/// [`evaluate`] into a reused result, with the kinematics rounded as `rounding` says: its force
/// and stiffness keep their storage from one element to the next (the stiffness is left empty
/// unless `with_stiffness`). Without the stiffness the material's tangent is not computed; the
/// force is the same bit for bit.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_into(
    kind: ElementKind,
    material: &Material,
    xref: &[Vector3<f64>],
    xcur: &[Vector3<f64>],
    fibre: &Vector3<f64>,
    activation: f64,
    with_stiffness: bool,
    rounding: Rounding,
    out: &mut ElementResult,
) -> Result<(), Inverted> {
    let args = (material, fibre, activation, with_stiffness, rounding);
    match kind {
        ElementKind::Tet4 => evaluate_points(
            kinematics::<4, 1>(kind, xref, xcur, rounding)?,
            kind,
            args,
            out,
        ),
        ElementKind::Hex8 => evaluate_points(
            kinematics::<8, 8>(kind, xref, xcur, rounding)?,
            kind,
            args,
            out,
        ),
    }
    Ok(())
}

/// [`evaluate_into`] from the kinematics at the `P` points of an `N`-node element.
fn evaluate_points<const N: usize, const P: usize>(
    pts: [Point<N>; P],
    kind: ElementKind,
    (material, fibre, activation, with_stiffness, rounding): (
        &Material,
        &Vector3<f64>,
        f64,
        bool,
        Rounding,
    ),
    out: &mut ElementResult,
) {
    let n = N;
    let three_field = kind == ElementKind::Hex8 && material.is_uncoupled();
    if out.force.len() != 3 * n {
        out.force = DVector::zeros(3 * n);
    } else {
        out.force.fill(0.0);
    }
    let k_size = if with_stiffness { 3 * n } else { 0 };
    if out.stiffness.nrows() != k_size {
        out.stiffness = DMatrix::zeros(k_size, k_size);
    } else {
        out.stiffness.fill(0.0);
    }
    let force = &mut out.force;
    let stiffness = &mut out.stiffness;
    let mut stress_sum = Matrix3::zeros();
    let mut j_sum = 0.0;
    let mut f_sum = Matrix3::zeros();

    // Mean dilatation quantities.
    let (p_bar, upp_bar, vol0) = if three_field {
        let v: f64 = pts.iter().map(|p| p.dv).sum();
        let v0: f64 = pts.iter().map(|p| p.dv0).sum();
        let k = material.bulk_modulus().unwrap_or(0.0);
        let (p, upp) = volumetric(k, v / v0);
        (p, upp, v0)
    } else {
        (0.0, 0.0, 0.0)
    };

    for p in &pts {
        let (sigma, c) = if three_field {
            let r = material.deviatoric_with(&p.f, fibre, activation, with_stiffness, rounding);
            let c = if with_stiffness {
                r.tangent + pressure_tangent(p_bar, 0.0)
            } else {
                Matrix6::zeros()
            };
            (r.stress + Matrix3::identity() * p_bar, c)
        } else {
            let r = material.response_with(&p.f, fibre, activation, with_stiffness, rounding);
            (r.stress, r.tangent)
        };
        stress_sum += sigma;
        j_sum += p.j;
        f_sum += p.f;
        let grad_x = &p.grad_x;
        for a in 0..n {
            let fa = sigma * grad_x[a] * p.dv;
            for i in 0..3 {
                force[3 * a + i] += fa[i];
            }
        }
        if with_stiffness {
            // The tangent has the major symmetry (hyperelastic), so K_ba = K_abᵀ: the blocks
            // b ≥ a are computed and mirrored.
            let mut cb = [nalgebra::Matrix6x3::zeros(); N];
            for (cb, g) in cb.iter_mut().zip(grad_x) {
                *cb = c_times_b(&c, g);
            }
            for a in 0..n {
                let sga = sigma * grad_x[a];
                for b in a..n {
                    let geo = grad_x[b].dot(&sga);
                    let kab = material_block(&grad_x[a], &cb[b]) + Matrix3::identity() * geo;
                    for i in 0..3 {
                        for k in 0..3 {
                            stiffness[(3 * a + i, 3 * b + k)] += kab[(i, k)] * p.dv;
                        }
                    }
                }
            }
        }
    }
    if with_stiffness {
        for a in 0..n {
            for b in 0..a {
                for i in 0..3 {
                    for k in 0..3 {
                        stiffness[(3 * a + i, 3 * b + k)] = stiffness[(3 * b + k, 3 * a + i)];
                    }
                }
            }
        }
    }
    if three_field && with_stiffness {
        let mut g = [Vector3::zeros(); N];
        for p in &pts {
            for (ga, gx) in g.iter_mut().zip(&p.grad_x) {
                *ga += gx * p.dv;
            }
        }
        let scale = upp_bar / vol0;
        for a in 0..n {
            for b in 0..n {
                for i in 0..3 {
                    for k in 0..3 {
                        stiffness[(3 * a + i, 3 * b + k)] += scale * g[a][i] * g[b][k];
                    }
                }
            }
        }
    }
    let np = pts.len() as f64;
    out.stress = stress_sum / np;
    out.j = j_sum / np;
    out.f = f_sum / np;
}
