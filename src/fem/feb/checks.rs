//! Checks of a `.feb` file's values before anything is solved (issue 18): physical ranges of the
//! material parameters, element geometry in the reference configuration, the Control section's
//! ranges and resource bounds, a model that has nodes and elements, and logfile names. Each
//! failure is an input error with the file, the line and tag of the offending value, and what was
//! expected, so that a bad file exits 2 at once instead of failing in the first step.
//!
//! Ranges: FEBio's where it declares one (neo-Hookean and isotropic elastic `E > 0`,
//! `-1 < v < 0.5`), otherwise the physical meaning of the parameter: shear and bulk moduli are
//! positive (a muscle material with a negative `g1` reports reactions of the wrong sign, and an
//! uncoupled material without a bulk modulus has no volumetric stiffness), Mooney–Rivlin needs a
//! positive shear modulus `2(c1 + c2)`, the muscle's optimal fibre stretch `Lofl` and the passive
//! fibre constants are positive or zero as FEBio's formulas need. The bounds on steps, retries
//! and iterations keep every input's work finite (see [`MAX_TIME_STEPS`], [`MAX_RETRIES`]).
use super::{Ctx, XmlNode};
use crate::fem::element::min_jacobian;
use crate::fem::model::{Control, ElementKind, Model};
use crate::fem::FemError;
use crate::fem::Material;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// Most `time_steps` a file may ask for: each step costs at least one Newton iteration (a
/// factorisation), and FEBio's own problems ask for at most a few thousand.
pub const MAX_TIME_STEPS: usize = 100_000;
/// Most cut-backs of one step (`max_retries`; FEBio's default is 5).
pub const MAX_RETRIES: usize = 100;

/// The child of `parent` with tag `tag`, for the line of an error (the parent when absent).
fn child<'n>(parent: &'n XmlNode, tag: &str) -> &'n XmlNode {
    parent
        .children
        .iter()
        .find(|c| c.tag == tag)
        .unwrap_or(parent)
}

/// The physical ranges of one material's parameters (`g` reads a parameter with its default;
/// `k` is the bulk modulus when given). `m` is the `<material>` or mixture `<solid>` element.
pub(super) fn material_ranges(
    cx: &Ctx,
    m: &XmlNode,
    ty: &str,
    g: &dyn Fn(&str, f64) -> f64,
    k: Option<f64>,
) -> Result<(), FemError> {
    // `value` is the one the check read (the parameter's default when the file omits it).
    let need = |value: f64, ok: bool, key: &str, expected: &str| -> Result<(), FemError> {
        if ok {
            return Ok(());
        }
        cx.err(
            child(m, key),
            format!("{ty}: {key} = {value} is not physical, expected {expected}"),
        )
    };
    // The check of one parameter read with its default.
    let check = |key: &str, default: f64, ok: fn(f64) -> bool, expected: &str| {
        let v = g(key, default);
        need(v, ok(v), key, expected)
    };
    match ty {
        "neo-Hookean" | "isotropic elastic" => {
            check("E", 0.0, |e| e > 0.0, "Young's modulus E > 0")?;
            let v = g("v", 0.0);
            need(
                v,
                v > -1.0 && v < 0.5,
                "v",
                "Poisson's ratio -1 < v < 0.5 (v = 0.5 is incompressible: use an uncoupled \
                 material with a bulk modulus k)",
            )?;
        }
        "Mooney-Rivlin" | "trans iso Mooney-Rivlin" => {
            let (c1, c2) = (g("c1", 0.0), g("c2", 0.0));
            if c1 + c2 <= 0.0 {
                return cx.err(
                    child(m, "c1"),
                    format!(
                        "{ty}: c1 = {c1}, c2 = {c2} give the shear modulus 2(c1 + c2) = {}, \
                         expected c1 + c2 > 0",
                        2.0 * (c1 + c2)
                    ),
                );
            }
        }
        "muscle material" => {
            check(
                "g1",
                0.0,
                |x| x > 0.0,
                "the along-fibre shear modulus g1 > 0",
            )?;
            check(
                "g2",
                0.0,
                |x| x > 0.0,
                "the cross-fibre shear modulus g2 > 0",
            )?;
            for key in ["g3", "p1", "p2", "smax"] {
                check(key, 0.0, |x| x >= 0.0, "a value >= 0")?;
            }
            check(
                "Lofl",
                1.0,
                |x| x > 0.0,
                "the optimal fibre stretch Lofl > 0",
            )?;
            check(
                "lam_max",
                1.0,
                |x| x > 0.0,
                "the stretch lam_max > 0 where the passive fibre turns linear",
            )?;
        }
        t if t.starts_with("fiber-exp-pow") => {
            check("ksi", 0.0, |x| x >= 0.0, "the fibre modulus ksi >= 0")?;
            check("alpha", 0.0, |x| x >= 0.0, "alpha >= 0")?;
            check("lam0", 1.0, |x| x > 0.0, "the fibre stretch lam0 > 0")?;
        }
        _ => {}
    }
    if let Some(k) = k {
        if k < 0.0 {
            return cx.err(
                child(m, "k"),
                format!("{ty}: the bulk modulus k = {k} is negative, expected k > 0"),
            );
        }
    }
    Ok(())
}

/// A top-level uncoupled material (`m` is its `<material>`) has a positive bulk modulus: FEBio
/// accepts `k = 0`, but the element then has no volumetric stiffness and the stiffness matrix is
/// singular. The constituents of an uncoupled mixture take the mixture's `k`.
pub(super) fn bulk_modulus(
    cx: &Ctx,
    m: &XmlNode,
    ty: &str,
    mat: &Material,
) -> Result<(), FemError> {
    if let Material::Uncoupled { k, .. } = mat {
        if m.tag == "material" && *k <= 0.0 {
            return cx.err(
                child(m, "k"),
                format!(
                    "{ty} is an uncoupled material: its bulk modulus k = {k}, expected k > 0 \
                     (without it the element has no volumetric stiffness)"
                ),
            );
        }
    }
    Ok(())
}

/// One element's nodes in the reference configuration: no node twice, and a positive volume at
/// every integration point (FEBio stops on a negative Jacobian in the initial mesh too).
pub(super) fn element_geometry(
    cx: &Ctx,
    e: &XmlNode,
    id: usize,
    kind: ElementKind,
    conn: &[usize],
    nodes: &[Vector3<f64>],
) -> Result<(), FemError> {
    for (a, &n) in conn.iter().enumerate() {
        if conn[..a].contains(&n) {
            return cx.err(
                e,
                format!(
                    "element {id} lists node {} twice, expected {} distinct nodes",
                    n + 1,
                    kind.nodes()
                ),
            );
        }
    }
    let x: Vec<Vector3<f64>> = conn.iter().map(|&n| nodes[n]).collect();
    let size = x
        .iter()
        .flat_map(|a| x.iter().map(move |b| (a - b).norm()))
        .fold(0.0, f64::max);
    let j = min_jacobian(kind, &x);
    let scale = size.powi(3);
    if !(j.is_finite() && j.abs() > 1e-10 * scale) {
        return cx.err(
            e,
            format!(
                "element {id} has zero volume (its nodes are coplanar or collinear; det ∂x/∂ξ = \
                 {j:.3e} for a size of {size:.3e}), expected a {} of positive volume",
                kind.febio_name()
            ),
        );
    }
    if j < 0.0 {
        return cx.err(
            e,
            format!(
                "element {id} is inverted in the reference mesh (det ∂x/∂ξ = {j:.3e} < 0 at an \
                 integration point), expected FEBio's node order for {} (a positive volume)",
                kind.febio_name()
            ),
        );
    }
    Ok(())
}

/// The Control section's ranges and bounds.
pub(super) fn control(cx: &Ctx, sec: &XmlNode, c: &Control) -> Result<(), FemError> {
    let stepper = child(sec, "time_stepper");
    let at = |tag: &str| {
        let n = child(sec, tag);
        if n.tag == tag {
            n
        } else {
            child(stepper, tag)
        }
    };
    if c.time_steps == 0 || c.time_steps > MAX_TIME_STEPS {
        return cx.err(
            at("time_steps"),
            format!(
                "time_steps = {} is outside [1, {MAX_TIME_STEPS}] (every step costs at least one \
                 factorisation; FEBio's own problems take at most a few thousand)",
                c.time_steps
            ),
        );
    }
    if c.step_size <= 0.0 {
        return cx.err(
            at("step_size"),
            format!("step_size = {} must be > 0", c.step_size),
        );
    }
    if !(c.step_size * c.time_steps as f64).is_finite() {
        return cx.err(at("step_size"), "time_steps × step_size is not finite");
    }
    if c.max_retries > MAX_RETRIES {
        return cx.err(
            at("max_retries"),
            format!(
                "max_retries = {} exceeds {MAX_RETRIES} (each retry halves the step again; \
                 {MAX_RETRIES} cut-backs of 0.5 reach 10⁻³⁰ of the step)",
                c.max_retries
            ),
        );
    }
    if c.dtmin < 0.0 || c.dtmax < 0.0 {
        let tag = if c.dtmin < 0.0 { "dtmin" } else { "dtmax" };
        return cx.err(at(tag), format!("{tag} must be >= 0"));
    }
    if !(c.cutback > 0.0 && c.cutback < 1.0) {
        return cx.err(
            at("cutback"),
            format!("cutback = {} must lie in (0, 1)", c.cutback),
        );
    }
    for (tag, v) in [
        ("dtol", c.dtol),
        ("etol", c.etol),
        ("rtol", c.rtol),
        ("lstol", c.lstol),
        ("min_residual", c.min_residual),
    ] {
        if v < 0.0 {
            return cx.err(
                child(child(sec, "solver"), tag),
                format!("{tag} = {v} must be >= 0 (0 turns the criterion off)"),
            );
        }
    }
    if c.dtol <= 0.0 && c.etol <= 0.0 && c.rtol <= 0.0 {
        return cx.err(
            child(sec, "solver"),
            "dtol, etol and rtol are all 0: no convergence criterion is left",
        );
    }
    Ok(())
}

/// A model to solve has nodes and elements.
pub(super) fn has_mesh(cx: &Ctx, root: &XmlNode, model: &Model) -> Result<(), FemError> {
    let mesh = child(root, "Mesh");
    if model.nodes.is_empty() {
        return cx.err(
            mesh,
            "the model has no nodes, expected <Mesh> with a <Nodes> list",
        );
    }
    if model.element_count() == 0 {
        return cx.err(
            mesh,
            "the model has no elements, expected <Mesh> with an <Elements> list",
        );
    }
    Ok(())
}

/// Which `<bc>` holds each node's dof (the line, and whether it prescribes it), so that a dof
/// fixed by one condition and prescribed by another, or prescribed twice, is refused: the file
/// does not say which one holds.
pub(super) type DofOwners = BTreeMap<(usize, usize), (usize, bool)>;

/// Records the dofs `dofs` of `nodes` as held by `bc` (prescribed or fixed), refusing a
/// conflict with an earlier condition.
pub(super) fn boundary_dofs(
    cx: &Ctx,
    bc: &XmlNode,
    nodes: &[usize],
    dofs: &[usize],
    prescribed: bool,
    owners: &mut DofOwners,
) -> Result<(), FemError> {
    for &n in nodes {
        for &d in dofs {
            match owners.get(&(n, d)) {
                // A node listed twice in one set is one condition (FEBio's vc02 does it).
                Some(&(line, was_prescribed))
                    if line != bc.line && (prescribed || was_prescribed) =>
                {
                    return cx.err(
                        bc,
                        format!(
                            "node {} dof {} is already {} by the <bc> on line {line}; a dof can \
                             be held by one condition only",
                            n + 1,
                            ["x", "y", "z"][d],
                            if was_prescribed {
                                "prescribed"
                            } else {
                                "fixed"
                            }
                        ),
                    );
                }
                Some(_) => {}
                None => {
                    owners.insert((n, d), (bc.line, prescribed));
                }
            }
        }
    }
    Ok(())
}

/// A logfile name is given and not requested twice (one request would overwrite the other).
pub(super) fn log_name(
    cx: &Ctx,
    d: &XmlNode,
    file: &str,
    seen: &mut BTreeMap<String, usize>,
) -> Result<(), FemError> {
    if file.trim().is_empty() {
        return cx.err(d, "the attribute file is empty, expected a plain file name");
    }
    if let Some(line) = seen.insert(file.to_string(), d.line) {
        return cx.err(
            d,
            format!(
                "log file '{}' is already requested on line {line} (the second would overwrite \
                 the first)",
                crate::quote::clip(file)
            ),
        );
    }
    Ok(())
}
