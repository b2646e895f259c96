//! Fibre directions of FEBio 4 materials in a `.feb` file (the per-element fibres of §4.3.2 are
//! one case): the `<fiber>` generators `vector`, `angles`, `local` and `map`, and the material axes
//! `<mat_axis>` (`vector`, `angles`, `local`) that rotate them (`user` fibres, and the fibres of
//! any part that `<ElementData type="fiber">` names, come from that data: see `mesh_data`). As
//! FEBio's `FEMaterial::GetLocalCS`, the axes of a mixture and of its constituent compose (`Q_parent ·
//! Q_child`), and an element's reference fibre is `Q a`, `a` the generator's direction
//! ((1, 0, 0) when the material gives no `<fiber>`). Axes and generators that vary within an
//! element (`spherical`, `cylindrical`) are not supported: the model has one fibre per element.
use super::{Ctx, FibreMap};
use crate::fem::model::ElementBlock;
use crate::fem::xml::XmlNode;
use crate::fem::FemError;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// The map name of `<fiber type="user">`: a part with it needs `<ElementData type="fiber">`.
pub(super) const USER_FIBRES: &str = "@user";

/// Where a material's fibre comes from (in its local axes).
#[derive(Clone, Debug)]
pub(super) enum FibreSource {
    /// One direction for every element.
    Vector(Vector3<f64>),
    /// An `ElementData` map (its name and the line that names it).
    Map(String, usize),
    /// From the element's `a`-th node to its `b`-th (1-based), and the line.
    Local(usize, usize, usize),
}

/// A material axis system `<mat_axis>`.
#[derive(Clone, Debug)]
pub(super) enum Axes {
    /// The same rotation everywhere (`vector`, `angles`).
    Constant(Matrix3<f64>),
    /// From element nodes `n1 → n2` (first axis) and `n1 → n3` (in the first two's plane), and
    /// the line.
    Local([usize; 3], usize),
}

/// A material's fibre generator and the axes that rotate it, outermost first.
#[derive(Clone, Debug)]
pub(super) struct Orientation {
    pub fibre: FibreSource,
    pub axes: Vec<Axes>,
    /// Whether the material itself gave a `<fiber>` or `<mat_axis>` (a mixture takes the
    /// orientation of the constituent that does).
    pub explicit: bool,
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation {
            fibre: FibreSource::Vector(Vector3::x()),
            axes: Vec::new(),
            explicit: false,
        }
    }
}

/// `(cos θ sin φ, sin θ sin φ, cos φ)` of angles in degrees (FEBio's defaults θ = 0, φ = 90).
fn angles(cx: &Ctx, node: &XmlNode) -> Result<(f64, f64, Vector3<f64>), FemError> {
    let (mut theta, mut phi) = (0.0f64, 90.0f64);
    for ch in &node.children {
        match ch.tag.as_str() {
            "theta" => theta = cx.value(ch)?,
            "phi" => phi = cx.value(ch)?,
            _ => return cx.err(ch, "unexpected element, expected <theta> or <phi>"),
        }
    }
    let (t, p) = (theta.to_radians(), phi.to_radians());
    Ok((
        t,
        p,
        Vector3::new(t.cos() * p.sin(), t.sin() * p.sin(), p.cos()),
    ))
}

/// The ids inside `<tag>` (or the node's own text).
fn local_ids(cx: &Ctx, node: &XmlNode, tag: &str) -> Result<Vec<usize>, FemError> {
    match node.children.first() {
        Some(l) if l.tag == tag && node.children.len() == 1 => cx.ints(l, &l.text),
        _ => cx.ints(node, &node.text),
    }
}

/// Reads a `<fiber>` generator.
pub(super) fn read_fibre(cx: &Ctx, node: &XmlNode) -> Result<FibreSource, FemError> {
    cx.allow_attrs(node, &["type"])?;
    match cx.attr(node, "type")? {
        "vector" => {
            let v = match node.children.first() {
                Some(v) if v.tag == "vector" && node.children.len() == 1 => cx.vec3(v, &v.text)?,
                _ => cx.vec3(node, &node.text)?,
            };
            if v.norm() == 0.0 {
                return cx.err(node, "fibre vector is zero");
            }
            Ok(FibreSource::Vector(v.normalize()))
        }
        "angles" => Ok(FibreSource::Vector(angles(cx, node)?.2)),
        "map" => {
            cx.no_children(node)?;
            Ok(FibreSource::Map(node.text.trim().to_string(), node.line))
        }
        "user" => {
            cx.no_children(node)?;
            Ok(FibreSource::Map(USER_FIBRES.into(), node.line))
        }
        "local" => match local_ids(cx, node, "local")?[..] {
            // FEBio's default: the first two nodes.
            [0, 0] => Ok(FibreSource::Local(1, 2, node.line)),
            [a, b] if a > 0 && b > 0 && a != b => Ok(FibreSource::Local(a, b, node.line)),
            _ => cx.err(
                node,
                "local fibre needs two different element node numbers (1-based)",
            ),
        },
        o => cx.err(
            node,
            format!("unsupported fiber type '{o}', expected vector, angles, local, map or user"),
        ),
    }
}

/// The orthonormal axes `[e1 e2 e3]` with `e1 ∥ a` and `e2` in the plane of `a` and `d`
/// (FEBio's `e3 = a × d`, `e2 = e3 × e1`).
fn axes_of(a: &Vector3<f64>, d: &Vector3<f64>) -> Matrix3<f64> {
    let c = a.cross(d);
    let b = c.cross(a);
    Matrix3::from_columns(&[a.normalize(), b.normalize(), c.normalize()])
}

/// Reads a `<mat_axis>`.
pub(super) fn read_axes(cx: &Ctx, node: &XmlNode) -> Result<Axes, FemError> {
    cx.allow_attrs(node, &["type"])?;
    match cx.attr(node, "type")? {
        "vector" => {
            let (mut a, mut d) = (Vector3::x(), Vector3::y());
            for ch in &node.children {
                match ch.tag.as_str() {
                    "a" => a = cx.vec3(ch, &ch.text)?,
                    "d" => d = cx.vec3(ch, &ch.text)?,
                    _ => return cx.err(ch, "unexpected element, expected <a> or <d>"),
                }
            }
            if a.norm() == 0.0 || d.norm() == 0.0 {
                return cx.err(node, "material axis vectors a and d must not be zero");
            }
            let (a, mut d) = (a.normalize(), d.normalize());
            // FEBio replaces a d (nearly) along a.
            if a.dot(&d).abs() > 0.999 {
                d = if a.x.abs() > 0.999 {
                    Vector3::y()
                } else {
                    Vector3::x()
                };
            }
            Ok(Axes::Constant(axes_of(&a, &d)))
        }
        "angles" => {
            let (t, p, a) = angles(cx, node)?;
            let b = Vector3::new(-t.sin(), t.cos(), 0.0);
            let c = Vector3::new(-t.cos() * p.cos(), -t.sin() * p.cos(), p.sin());
            Ok(Axes::Constant(Matrix3::from_columns(&[a, b, c])))
        }
        "local" => {
            let mut n = match local_ids(cx, node, "local")?[..] {
                [a, b, c] => [a, b, c],
                [a, b] => [a, b, 0],
                _ => return cx.err(node, "local material axes need three element node numbers"),
            };
            if n == [0, 0, 0] {
                n = [1, 2, 4];
            }
            if n[2] == 0 {
                n[2] = n[1];
            }
            if n[0] == 0 || n[1] == 0 || n[0] == n[1] {
                return cx.err(node, "local material axes need nodes n1 != n2 (1-based)");
            }
            Ok(Axes::Local(n, node.line))
        }
        o => cx.err(
            node,
            format!("unsupported mat_axis type '{o}', expected vector, angles or local"),
        ),
    }
}

/// The reference fibre of every element of `block` (one part, its first element at global index
/// `offset`) from the orientation; `Err((line, message))` where a local axis or a map cannot
/// give one.
pub(super) fn block_fibres(
    o: &Orientation,
    block: &ElementBlock,
    offset: usize,
    nodes: &[Vector3<f64>],
    maps: &BTreeMap<String, FibreMap>,
) -> Result<Vec<Vector3<f64>>, (usize, String)> {
    let nodes_per_element = block.kind.nodes();
    let node_of =
        |conn: &[usize], k: usize, line: usize| -> Result<Vector3<f64>, (usize, String)> {
            if k == 0 || k > nodes_per_element {
                return Err((
                    line,
                    format!(
                        "local node {k}: part '{}' has {nodes_per_element} nodes per element",
                        block.name
                    ),
                ));
            }
            Ok(nodes[conn[k - 1]])
        };
    let mut fibres = Vec::with_capacity(block.connectivity.len());
    let map = match &o.fibre {
        FibreSource::Map(name, line) => match maps.get(name) {
            Some((_, vals)) => Some((name, *line, vals)),
            None if name == USER_FIBRES => {
                return Err((
                    *line,
                    format!(
                        "fiber type user needs <ElementData type=\"fiber\" elem_set=\"{}\"> in \
                         MeshData (the part's fibre directions)",
                        block.name
                    ),
                ))
            }
            None => {
                return Err((
                    *line,
                    format!("fibre map '{name}' is not defined in MeshData"),
                ))
            }
        },
        _ => None,
    };
    let mapped: BTreeMap<usize, Vector3<f64>> = map
        .map(|(_, _, vals)| vals.iter().copied().collect())
        .unwrap_or_default();
    for (e, conn) in block.connectivity.iter().enumerate() {
        let global = offset + e;
        let mut a = match &o.fibre {
            FibreSource::Vector(v) => *v,
            FibreSource::Map(name, line) => match mapped.get(&global) {
                Some(v) if v.norm() > 0.0 => *v,
                _ => {
                    return Err((
                        *line,
                        format!(
                            "fibre map '{name}' gives no (or a zero) direction for element {}",
                            global + 1
                        ),
                    ))
                }
            },
            &FibreSource::Local(from, to, line) => {
                let d = node_of(conn, to, line)? - node_of(conn, from, line)?;
                if d.norm() == 0.0 {
                    return Err((
                        line,
                        format!(
                            "local fibre nodes {from},{to} of element {} coincide",
                            global + 1
                        ),
                    ));
                }
                d.normalize()
            }
        };
        for axes in o.axes.iter().rev() {
            let q = match axes {
                Axes::Constant(q) => *q,
                &Axes::Local([n1, n2, n3], line) => {
                    let r1 = node_of(conn, n1, line)?;
                    let a = node_of(conn, n2, line)? - r1;
                    let d = if n3 != n2 {
                        node_of(conn, n3, line)? - r1
                    } else if (a.normalize().y).abs() > 0.999 {
                        Vector3::x()
                    } else {
                        Vector3::y()
                    };
                    if a.norm() == 0.0 || a.cross(&d).norm() == 0.0 {
                        return Err((
                            line,
                            format!(
                                "local material axes of element {} are degenerate",
                                global + 1
                            ),
                        ));
                    }
                    axes_of(&a, &d)
                }
            };
            a = q * a;
        }
        fibres.push(a);
    }
    Ok(fibres)
}
