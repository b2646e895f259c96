//! Reader for the subset of FEBio 4.0 `.feb` input that the dissertation's models use (§4.3.3),
//! and the common solid-mechanics input around it.
//!
//! Sections: `Module` (solid), `Control` (time stepping, convergence norms and FEBio's
//! quasi-Newton settings, which select `Algorithm::Febio`; settings of FEBio's linear algebra or
//! output only are accepted and ignored), `Globals` (ignored), `Material` (muscle material, Mooney-Rivlin,
//! neo-Hookean, fiber-exp-pow(-uncoupled), isotropic elastic, (uncoupled) fiber-exp-linear,
//! Veronda-Westmann, Ogden, trans iso Mooney-Rivlin / Veronda-Westmann without active contraction,
//! (uncoupled) prescribed uniaxial / fiber / trans iso / isotropic active contraction,
//! (uncoupled) solid mixture; fibres and material axes as `orientation` reads them), `Mesh` (Nodes, Elements
//! tet4/hex8 in several parts, NodeSet, ElementSet, Surface and Edge facets, which conditions
//! reference as `@surface:NAME`, `@edge:NAME`, like `@elem_set:NAME`), `MeshDomains`
//! (SolidDomain), `MeshData` (after MeshDomains, as FEBio 4 requires: ElementData
//! `data_type="vec3"` maps used by `<fiber type="map">`, and `type="fiber"` part fibres; see
//! `mesh_data`), `Boundary` (zero and prescribed displacement), `Loads` (nodal_load), `LoadData`
//! (load curves: linear, step, smooth, smooth step; constant, extrapolated, repeated or
//! offset-repeated extension) and `Output` (logfile node_data / element_data; plotfile ignored).
//! Anything else, an unknown attribute, a malformed number or a reference to a missing node is an
//! error naming the file, line and tag. Node ids must be 1..n in order, element ids 1..m in order
//! over the parts.
//!
//! Names resolve as in FEBio 4's mesh reader (`FEBioMeshSection4`, `FEBModel::BuildPart`): every
//! named `<Elements>` part is also an element set of its name, so a part name works wherever an
//! element set does (MeshData and logfile `elem_set`, `@elem_set:NAME`); a named `<Nodes>` list is
//! also a node set; a second node set, element set (parts included) or surface of one name is an
//! error. `schema` checks a file against FEBio 4's reader rules independently of this reader.
use super::material::{
    ActiveShape, CoupledMaterial, DevMaterial, FiberExpLinear, FiberExpPow, Material, Ogden,
    PrescribedActive,
};
use super::model::{
    Algorithm, Control, ElementBlock, ElementKind, Extend, FixedBc, Interpolation, LoadCurve,
    Model, NodalLoad, OutputLevel, Param, PrescribedBc, QuasiNewton, Strategy,
};
use super::muscle::MuscleParams;
use super::xml::{decode_bytes, parse, XmlNode};
use super::FemError;
use crate::quote::clip;
use nalgebra::Vector3;
use orientation::{block_fibres, read_axes, read_fibre, FibreSource, Orientation};
use std::collections::BTreeMap;
use std::path::Path;

pub mod checks;
mod mesh_data;
mod orientation;
pub mod schema;

/// The facets of a `<Surface>` FEBio 4 reads, with their node counts.
pub const SURFACE_FACETS: &[(&str, usize)] = &[
    ("tri3", 3),
    ("quad4", 4),
    ("tri6", 6),
    ("tri7", 7),
    ("quad8", 8),
    ("quad9", 9),
];

/// The facets of an `<Edge>`, with their node counts.
pub const EDGE_FACETS: &[(&str, usize)] = &[("line2", 2), ("line3", 3)];

/// What a logfile line records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogTarget {
    /// Nodal data over a node set.
    Node,
    /// Element data over an element set.
    Element,
}

/// One `<node_data>` or `<element_data>` request.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRequest {
    /// Node or element data.
    pub target: LogTarget,
    /// Variables (`ux`, `Rx`, `sx`, `J`, ...).
    pub data: Vec<String>,
    /// Column delimiter.
    pub delim: String,
    /// Zero-based items (nodes or elements), in output order.
    pub items: Vec<usize>,
    /// Name of the set (for writing the file back), or `None` for all.
    pub set: Option<String>,
    /// Output file name, relative to the output directory.
    pub file: String,
}

/// A parsed `.feb` file.
#[derive(Debug, Clone, PartialEq)]
pub struct FebFile {
    /// The model.
    pub model: Model,
    /// Logfile requests.
    pub logs: Vec<LogRequest>,
    /// The `<Surface>` facets by surface name (zero-based nodes, as listed), for the commands
    /// that read a mesh's named surfaces (`crate::formats::feb_mesh`).
    pub surfaces: BTreeMap<String, Vec<Vec<usize>>>,
}

/// Node variables the logfile writer knows.
pub const NODE_VARS: [&str; 9] = ["ux", "uy", "uz", "x", "y", "z", "Rx", "Ry", "Rz"];
/// Element variables the logfile writer knows.
pub const ELEMENT_VARS: [&str; 7] = ["sx", "sy", "sz", "sxy", "syz", "sxz", "J"];

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err<T>(&self, node: &XmlNode, message: impl Into<String>) -> Result<T, FemError> {
        Err(FemError::Input {
            file: self.file.to_string(),
            line: node.line,
            tag: clip(&node.tag),
            message: message.into(),
        })
    }

    fn allow_attrs(&self, node: &XmlNode, allowed: &[&str]) -> Result<(), FemError> {
        for (k, _) in &node.attrs {
            if !allowed.contains(&k.as_str()) {
                return self.err(
                    node,
                    format!(
                        "unsupported attribute '{}' (expected one of: {})",
                        clip(k),
                        allowed.join(", ")
                    ),
                );
            }
        }
        Ok(())
    }

    fn no_children(&self, node: &XmlNode) -> Result<(), FemError> {
        match node.children.first() {
            Some(c) => self.err(c, format!("unexpected element inside <{}>", node.tag)),
            None => Ok(()),
        }
    }

    fn attr<'n>(&self, node: &'n XmlNode, name: &str) -> Result<&'n str, FemError> {
        match node.attr(name) {
            Some(v) => Ok(v),
            None => self.err(node, format!("missing attribute '{name}'")),
        }
    }

    fn real(&self, node: &XmlNode, s: &str) -> Result<f64, FemError> {
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => self.err(
                node,
                format!(
                    "malformed number '{}', expected a finite real number",
                    clip(s.trim())
                ),
            ),
        }
    }

    fn int(&self, node: &XmlNode, s: &str) -> Result<usize, FemError> {
        match s.trim().parse::<usize>() {
            Ok(v) => Ok(v),
            _ => self.err(
                node,
                format!(
                    "malformed integer '{}', expected a non-negative integer",
                    clip(s.trim())
                ),
            ),
        }
    }

    /// A boolean parameter as FEBio writes it: 0, 1, true or false.
    fn flag(&self, node: &XmlNode) -> Result<bool, FemError> {
        self.allow_attrs(node, &[])?;
        self.no_children(node)?;
        match node.text.trim() {
            "1" | "true" => Ok(true),
            "0" | "false" => Ok(false),
            o => self.err(
                node,
                format!("malformed flag '{}', expected 0 or 1", clip(o)),
            ),
        }
    }

    fn value(&self, node: &XmlNode) -> Result<f64, FemError> {
        self.allow_attrs(node, &[])?;
        self.no_children(node)?;
        self.real(node, &node.text)
    }

    fn list(&self, node: &XmlNode, text: &str) -> Result<Vec<f64>, FemError> {
        text.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| self.real(node, t))
            .collect()
    }

    fn ints(&self, node: &XmlNode, text: &str) -> Result<Vec<usize>, FemError> {
        text.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| self.int(node, t))
            .collect()
    }

    /// The zero-based index of the 1-based node id `n` of a mesh with `count` nodes.
    fn node_index(&self, node: &XmlNode, n: usize, count: usize) -> Result<usize, FemError> {
        if n == 0 || n > count {
            return self.err(
                node,
                format!("node {n} does not exist (the mesh has {count} nodes)"),
            );
        }
        Ok(n - 1)
    }

    fn vec3(&self, node: &XmlNode, text: &str) -> Result<Vector3<f64>, FemError> {
        let v = self.list(node, text)?;
        if v.len() != 3 {
            return self.err(
                node,
                format!("expected 3 comma-separated numbers, found {}", v.len()),
            );
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }
}

/// Reads and parses a `.feb` file.
pub fn read_feb(path: &Path) -> Result<FebFile, FemError> {
    let io = |message: String| FemError::Io {
        path: path.display().to_string(),
        message,
    };
    if path.is_dir() {
        return Err(io("is a folder, expected an FEBio 4.0 .feb file".into()));
    }
    let bytes = std::fs::read(path).map_err(|e| io(e.to_string()))?;
    let file = path.display().to_string();
    parse_feb(&decode_feb(&bytes, &file)?, &file)
}

/// The text of a `.feb` file's bytes by its declared encoding (UTF-8 or ISO-8859-1); `file`
/// names it in errors.
pub fn decode_feb(bytes: &[u8], file: &str) -> Result<String, FemError> {
    decode_bytes(bytes).map_err(|e| FemError::Input {
        file: file.to_string(),
        line: e.line,
        tag: "xml".into(),
        message: e.message,
    })
}

/// An ElementData fibre map: its line and (global element, direction) pairs.
type FibreMap = (usize, Vec<(usize, Vector3<f64>)>);

/// Material as read, before the domains assign it.
struct MaterialDef {
    name: String,
    /// The `type` attribute (FEBio's class name).
    ty: String,
    material: Material,
    orientation: Orientation,
}

/// Parses `.feb` text; `file` names it in errors.
pub fn parse_feb(text: &str, file: &str) -> Result<FebFile, FemError> {
    let cx = Ctx { file };
    let root = parse(text).map_err(|e| FemError::Input {
        file: file.to_string(),
        line: e.line,
        tag: "xml".into(),
        message: e.message,
    })?;
    if root.tag != "febio_spec" {
        return cx.err(&root, "expected the root element <febio_spec>");
    }
    cx.allow_attrs(&root, &["version"])?;
    if root.attr("version") != Some("4.0") {
        return cx.err(
            &root,
            format!(
                "unsupported version {:?}, expected \"4.0\"",
                clip(root.attr("version").unwrap_or(""))
            ),
        );
    }
    let mut model = Model::default();
    // No <Control> at all: FEBio's defaults, without a time stepper. A `.feb` is solved as FEBio
    // solves it (its quasi-Newton and time stepper), unless the caller asks for the robust path.
    model.control.time_stepper = false;
    model.control.algorithm = Algorithm::Febio(QuasiNewton::default());
    let mut sets = MeshSets::default();
    let mut domains_read = false;
    // Parts whose material fibre an `<ElementData type="fiber">` replaces, and its line.
    let mut part_fibres: BTreeMap<String, usize> = BTreeMap::new();
    let mut mats: Vec<MaterialDef> = Vec::new();
    let mut curve_ids: BTreeMap<usize, usize> = BTreeMap::new();
    let mut fibre_maps: BTreeMap<String, FibreMap> = BTreeMap::new();
    let mut logs = Vec::new();
    // Load curves first: other sections refer to them by id.
    for sec in root.children.iter().filter(|s| s.tag == "LoadData") {
        cx.allow_attrs(sec, &[])?;
        for lc in &sec.children {
            if lc.tag != "load_controller" {
                return cx.err(
                    lc,
                    "unsupported element in LoadData, expected <load_controller>",
                );
            }
            cx.allow_attrs(lc, &["id", "name", "type"])?;
            if cx.attr(lc, "type")? != "loadcurve" {
                return cx.err(
                    lc,
                    "unsupported load controller type, expected \"loadcurve\"",
                );
            }
            let id = cx.int(lc, cx.attr(lc, "id")?)?;
            let mut curve = LoadCurve::linear(Vec::new());
            for ch in &lc.children {
                cx.allow_attrs(ch, &[])?;
                match ch.tag.as_str() {
                    "interpolate" => {
                        curve.interpolation = match ch.text.trim().to_ascii_uppercase().as_str() {
                            "LINEAR" => Interpolation::Linear,
                            "STEP" => Interpolation::Step,
                            "SMOOTH" => Interpolation::Smooth,
                            "SMOOTH STEP" => Interpolation::SmoothStep,
                            o => {
                                return cx.err(
                                    ch,
                                    format!(
                                        "unsupported interpolation {o}, expected LINEAR, STEP, \
                                         SMOOTH or SMOOTH STEP"
                                    ),
                                )
                            }
                        }
                    }
                    "extend" => {
                        curve.extend = match ch.text.trim().to_ascii_uppercase().as_str() {
                            "CONSTANT" => Extend::Constant,
                            "EXTRAPOLATE" => Extend::Extrapolate,
                            "REPEAT" => Extend::Repeat,
                            "REPEAT OFFSET" => Extend::RepeatOffset,
                            o => {
                                return cx.err(
                                    ch,
                                    format!(
                                        "unsupported extend mode {o}, expected CONSTANT, \
                                         EXTRAPOLATE, REPEAT or REPEAT OFFSET"
                                    ),
                                )
                            }
                        }
                    }
                    "points" => {
                        for pt in &ch.children {
                            if pt.tag != "pt" && pt.tag != "point" {
                                return cx.err(pt, "expected <pt>");
                            }
                            cx.allow_attrs(pt, &[])?;
                            let v = cx.list(pt, &pt.text)?;
                            if v.len() != 2 {
                                return cx.err(pt, "expected 't,value'");
                            }
                            curve.points.push((v[0], v[1]));
                        }
                    }
                    _ => return cx.err(ch, "unsupported element in load_controller"),
                }
            }
            if curve.points.is_empty() {
                return cx.err(
                    lc,
                    format!(
                        "load curve {id} has no points, expected <points> with at least one <pt>"
                    ),
                );
            }
            if curve.points.windows(2).any(|w| w[1].0 <= w[0].0) {
                return cx.err(lc, "load curve times must increase");
            }
            if curve_ids.insert(id, model.curves.len()).is_some() {
                return cx.err(lc, format!("duplicate load curve id {id}"));
            }
            model.curves.push(curve);
        }
    }
    let curve_of = |node: &XmlNode| -> Result<Option<usize>, FemError> {
        match node.attr("lc") {
            None => Ok(None),
            Some(s) => {
                let id = cx.int(node, s)?;
                match curve_ids.get(&id) {
                    Some(&k) => Ok(Some(k)),
                    None => cx.err(node, format!("load curve {id} is not defined in LoadData")),
                }
            }
        }
    };
    let param = |node: &XmlNode| -> Result<Param, FemError> {
        cx.allow_attrs(node, &["lc"])?;
        cx.no_children(node)?;
        Ok(Param {
            value: cx.real(node, &node.text)?,
            curve: curve_of(node)?,
        })
    };

    let mut log_names = BTreeMap::new();
    let mut once: BTreeMap<&str, usize> = BTreeMap::new();
    for sec in &root.children {
        if matches!(sec.tag.as_str(), "Control" | "Mesh" | "Module" | "Globals") {
            if let Some(line) = once.insert(sec.tag.as_str(), sec.line) {
                return cx.err(
                    sec,
                    format!(
                        "a second <{}> section; the first is on line {line}",
                        sec.tag
                    ),
                );
            }
        }
        match sec.tag.as_str() {
            "LoadData" => {}
            "Module" => {
                cx.allow_attrs(sec, &["type"])?;
                if sec.attr("type") != Some("solid") {
                    return cx.err(sec, "unsupported module, expected type=\"solid\"");
                }
            }
            "Globals" => {}
            "Control" => {
                read_control(&cx, sec, &mut model.control, &curve_of)?;
                checks::control(&cx, sec, &model.control)?;
            }
            "Material" => {
                cx.allow_attrs(sec, &[])?;
                for m in &sec.children {
                    if m.tag != "material" {
                        return cx.err(m, "expected <material>");
                    }
                    cx.allow_attrs(m, &["id", "name", "type"])?;
                    let name = cx.attr(m, "name")?.to_string();
                    let (material, orientation) = read_material(&cx, m, &param)?;
                    mats.push(MaterialDef {
                        name,
                        ty: cx.attr(m, "type")?.to_string(),
                        material,
                        orientation,
                    });
                }
            }
            "Mesh" => read_mesh(&cx, sec, &mut model, &mut sets)?,
            "MeshDomains" => {
                cx.allow_attrs(sec, &[])?;
                domains_read = true;
                for d in &sec.children {
                    if d.tag != "SolidDomain" {
                        return cx.err(d, "unsupported domain, expected <SolidDomain>");
                    }
                    cx.allow_attrs(d, &["name", "mat"])?;
                    cx.no_children(d)?;
                    let part = cx.attr(d, "name")?;
                    let mat = cx.attr(d, "mat")?;
                    let mi = match mats.iter().position(|m| m.name == mat) {
                        Some(i) => i,
                        None => return cx.err(d, format!("material '{mat}' is not defined")),
                    };
                    match model.blocks.iter_mut().find(|b| b.name == part) {
                        Some(b) => b.material = mi,
                        None => return cx.err(d, format!("no Elements part named '{part}'")),
                    }
                }
            }
            "MeshData" => {
                cx.allow_attrs(sec, &[])?;
                if !sec.children.is_empty() && !domains_read {
                    return cx.err(
                        sec,
                        "MeshData must come after MeshDomains (FEBio 4 reads it against the \
                         domains)",
                    );
                }
                for d in &sec.children {
                    if d.tag != "ElementData" {
                        return cx.err(d, "unsupported mesh data, expected <ElementData>");
                    }
                    let parts = mesh_data::Parts {
                        model: &model,
                        material_types: mats.iter().map(|m| m.ty.as_str()).collect(),
                    };
                    match mesh_data::read_element_data(&cx, d, &parts)? {
                        mesh_data::ElementData::Map(name, vals) => {
                            let entry = fibre_maps.entry(name).or_insert((d.line, Vec::new()));
                            entry.1.extend(vals);
                        }
                        mesh_data::ElementData::PartFibres(part, vals) => {
                            if part_fibres.insert(part.clone(), d.line).is_some() {
                                return cx.err(
                                    d,
                                    format!("the fibres of part '{part}' are given twice"),
                                );
                            }
                            fibre_maps.insert(mesh_data::part_key(&part), (d.line, vals));
                        }
                    }
                }
            }
            "Boundary" => {
                cx.allow_attrs(sec, &[])?;
                let mut owners = BTreeMap::new();
                for bc in &sec.children {
                    if bc.tag != "bc" {
                        return cx.err(bc, "expected <bc>");
                    }
                    cx.allow_attrs(bc, &["name", "node_set", "type"])?;
                    let nodes = node_set(&cx, bc, &model, &sets, cx.attr(bc, "node_set")?)?;
                    match cx.attr(bc, "type")? {
                        "zero displacement" => {
                            let mut dofs = [false; 3];
                            for ch in &bc.children {
                                let k =
                                    match ch.tag.as_str() {
                                        "x_dof" => 0,
                                        "y_dof" => 1,
                                        "z_dof" => 2,
                                        _ => return cx.err(
                                            ch,
                                            "unsupported element, expected x_dof, y_dof or z_dof",
                                        ),
                                    };
                                dofs[k] = cx.value(ch)? != 0.0;
                            }
                            let fixed: Vec<usize> = (0..3).filter(|&d| dofs[d]).collect();
                            checks::boundary_dofs(&cx, bc, &nodes, &fixed, false, &mut owners)?;
                            model.fixed.push(FixedBc { nodes, dofs });
                        }
                        "prescribed displacement" => {
                            let (mut dof, mut value) = (None, None);
                            for ch in &bc.children {
                                match ch.tag.as_str() {
                                    "dof" => {
                                        cx.allow_attrs(ch, &[])?;
                                        dof = Some(match ch.text.trim() {
                                            "x" => 0,
                                            "y" => 1,
                                            "z" => 2,
                                            o => {
                                                return cx.err(
                                                    ch,
                                                    format!(
                                                        "unsupported dof '{o}', expected x, y or z"
                                                    ),
                                                )
                                            }
                                        });
                                    }
                                    "value" => value = Some(param(ch)?),
                                    "relative" => {
                                        if cx.value(ch)? != 0.0 {
                                            return cx.err(
                                                ch,
                                                "relative prescribed displacement is not supported",
                                            );
                                        }
                                    }
                                    _ => {
                                        return cx.err(
                                            ch,
                                            "unsupported element in prescribed displacement",
                                        )
                                    }
                                }
                            }
                            let (Some(dof), Some(value)) = (dof, value) else {
                                return cx
                                    .err(bc, "prescribed displacement needs <dof> and <value>");
                            };
                            checks::boundary_dofs(&cx, bc, &nodes, &[dof], true, &mut owners)?;
                            model.prescribed.push(PrescribedBc { nodes, dof, value });
                        }
                        o => {
                            return cx.err(bc, format!("unsupported boundary condition type '{o}'"))
                        }
                    }
                }
            }
            "Loads" => {
                cx.allow_attrs(sec, &[])?;
                for l in &sec.children {
                    if l.tag != "nodal_load" {
                        return cx.err(l, "unsupported load, expected <nodal_load>");
                    }
                    cx.allow_attrs(l, &["name", "node_set", "type"])?;
                    if cx.attr(l, "type")? != "nodal_force" {
                        return cx.err(l, "unsupported nodal load type, expected \"nodal_force\"");
                    }
                    let nodes = node_set(&cx, l, &model, &sets, cx.attr(l, "node_set")?)?;
                    let mut load = NodalLoad {
                        nodes,
                        force: Vector3::zeros(),
                        curve: None,
                    };
                    for ch in &l.children {
                        match ch.tag.as_str() {
                            "value" => {
                                cx.allow_attrs(ch, &["lc"])?;
                                load.force = cx.vec3(ch, &ch.text)?;
                                load.curve = curve_of(ch)?;
                            }
                            "relative" => {
                                if cx.value(ch)? != 0.0 {
                                    return cx.err(ch, "relative nodal loads are not supported");
                                }
                            }
                            "shell_bottom" => {
                                cx.value(ch)?;
                            }
                            _ => return cx.err(ch, "unsupported element in nodal_load"),
                        }
                    }
                    model.loads.push(load);
                }
            }
            "Output" => {
                cx.allow_attrs(sec, &[])?;
                for o in &sec.children {
                    match o.tag.as_str() {
                        "plotfile" => {}
                        "logfile" => {
                            cx.allow_attrs(o, &[])?;
                            for d in &o.children {
                                let log = read_log(&cx, d, &model, &sets)?;
                                checks::log_name(&cx, d, &log.file, &mut log_names)?;
                                logs.push(log);
                            }
                        }
                        _ => return cx.err(o, "unsupported output, expected plotfile or logfile"),
                    }
                }
            }
            _ => return cx.err(sec, "unsupported section"),
        }
    }
    // Per-element fibres.
    let mut offset = 0;
    for b in model.blocks.iter_mut() {
        let Some(def) = mats.get(b.material) else {
            return Err(FemError::Input {
                file: file.into(),
                line: 1,
                tag: "MeshDomains".into(),
                message: format!("part '{}' has no SolidDomain with a material", b.name),
            });
        };
        // As FEBio 4's `ParseMaterialFibers`, `<ElementData type="fiber">` on a part replaces its
        // material's fibre generator (the material axes still rotate it).
        let mut orientation = def.orientation.clone();
        let data_line = part_fibres.get(&b.name).copied();
        if let Some(line) = data_line {
            orientation.fibre = FibreSource::Map(mesh_data::part_key(&b.name), line);
        }
        b.fibres = block_fibres(&orientation, b, offset, &model.nodes, &fibre_maps).map_err(
            |(line, message)| FemError::Input {
                file: file.into(),
                line,
                tag: if Some(line) == data_line {
                    "ElementData"
                } else {
                    "fiber"
                }
                .into(),
                message,
            },
        )?;
        offset += b.connectivity.len();
    }
    checks::has_mesh(&cx, &root, &model)?;
    model.material_names = mats.iter().map(|m| m.name.clone()).collect();
    model.materials = mats.into_iter().map(|m| m.material).collect();
    Ok(FebFile {
        model,
        logs,
        surfaces: sets.surfaces,
    })
}

/// The elements an `elem_set` attribute names: an `<ElementSet>`, or a part. FEBio 4's mesh
/// reader (`FEBioMeshSection4::ParseElementSection`) makes every named `<Elements>` part an
/// element set of that name, so a part resolves wherever FEBio looks an element set up with
/// `FEMesh::FindElementSet` (MeshData `elem_set`, logfile `element_data`, `@elem_set:` node sets;
/// FEBio also body loads and plot variables, which this reader does not read).
fn element_set(
    cx: &Ctx,
    node: &XmlNode,
    model: &Model,
    name: &str,
) -> Result<Vec<usize>, FemError> {
    if let Some(e) = model.element_sets.get(name) {
        return Ok(e.clone());
    }
    match model.part_elements(name) {
        Some(e) => Ok(e),
        None => cx.err(
            node,
            format!("element set '{name}' is not defined in Mesh (no ElementSet or Elements part of that name)"),
        ),
    }
}

/// Node lists defined in `<Mesh>` besides the `<NodeSet>`s.
#[derive(Default)]
struct MeshSets {
    /// The nodes of the `<Surface>` and `<Edge>` sets, by FEBio's references `@surface:NAME` and
    /// `@edge:NAME` (sorted, each node once).
    facets: BTreeMap<String, Vec<usize>>,
    /// The nodes of each named `<Nodes>` list: FEBio 4 makes it a node set of that name.
    nodes: BTreeMap<String, Vec<usize>>,
    /// The facets of each `<Surface>`, by its name.
    surfaces: BTreeMap<String, Vec<Vec<usize>>>,
}

/// The nodes a `node_set` attribute names: a `<NodeSet>` or named `<Nodes>` list, or FEBio 4's
/// `@surface:NAME`, `@edge:NAME` and `@elem_set:NAME` (the nodes of those facets or elements;
/// the element set may be a part, as in FEBio's `FEModelBuilder::FindNodeSet`).
fn node_set(
    cx: &Ctx,
    node: &XmlNode,
    model: &Model,
    sets: &MeshSets,
    name: &str,
) -> Result<Vec<usize>, FemError> {
    if let Some(set) = name.strip_prefix("@elem_set:") {
        let elems = element_set(cx, node, model, set)?;
        let connectivity: Vec<&Vec<usize>> =
            model.blocks.iter().flat_map(|b| &b.connectivity).collect();
        let mut nodes: Vec<usize> = elems
            .iter()
            .flat_map(|&e| connectivity[e].iter().copied())
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        return Ok(nodes);
    }
    if name.starts_with("@surface:") || name.starts_with("@edge:") {
        return match sets.facets.get(name) {
            Some(s) => Ok(s.clone()),
            None => cx.err(
                node,
                format!("'{name}' is not a Surface or Edge defined in Mesh"),
            ),
        };
    }
    match model.node_sets.get(name).or_else(|| sets.nodes.get(name)) {
        Some(s) => Ok(s.clone()),
        None => cx.err(node, format!("node set '{name}' is not defined in Mesh")),
    }
}

const IGNORED_CONTROL: &[&str] = &[
    "analysis",
    "plot_zero_state",
    "plot_range",
    "plot_level",
    "plot_stride",
    "adaptor_re_solve",
];
const IGNORED_SOLVER: &[&str] = &[
    "symmetric_stiffness",
    "equation_scheme",
    "equation_order",
    "optimize_bw",
    "check_zero_diagonal",
    "zero_diagonal_tol",
    "force_partition",
    "reform_augment",
    "rhoi",
    "alpha",
    "beta",
    "gamma",
    "logSolve",
    "arc_length",
    "arc_length_scale",
    "ls_check_jacobians",
];

fn read_control(
    cx: &Ctx,
    sec: &XmlNode,
    c: &mut Control,
    curve_of: &dyn Fn(&XmlNode) -> Result<Option<usize>, FemError>,
) -> Result<(), FemError> {
    cx.allow_attrs(sec, &[])?;
    // FEBio steps by exactly step_size when the file has no <time_stepper>.
    c.time_stepper = sec.children.iter().any(|ch| ch.tag == "time_stepper");
    let mut qn = c.algorithm.quasi_newton();
    for ch in &sec.children {
        match ch.tag.as_str() {
            "time_steps" => c.time_steps = cx.int(ch, &ch.text)?,
            "step_size" => c.step_size = cx.value(ch)?,
            "analysis" => {
                if ch.text.trim() != "STATIC" {
                    return cx.err(ch, "unsupported analysis, expected STATIC");
                }
            }
            "output_level" => {
                cx.allow_attrs(ch, &[])?;
                c.output_level = match ch.text.trim() {
                    "OUTPUT_NEVER" | "0" => OutputLevel::Never,
                    "OUTPUT_MAJOR_ITRS" | "1" => OutputLevel::MajorIterations,
                    "OUTPUT_MUST_POINTS" | "3" => OutputLevel::MustPoints,
                    "OUTPUT_FINAL" | "4" => OutputLevel::Final,
                    o => {
                        return cx.err(
                            ch,
                            format!(
                                "unsupported output_level '{}', expected OUTPUT_NEVER, \
                                 OUTPUT_MAJOR_ITRS, OUTPUT_MUST_POINTS or OUTPUT_FINAL \
                                 (fascicle logs converged states, not iterations)",
                                clip(o)
                            ),
                        )
                    }
                };
            }
            t if IGNORED_CONTROL.contains(&t) => {}
            // Logfile data at every step is what the writer does: only stride 1 is that.
            "output_stride" => {
                if cx.int(ch, &ch.text)? != 1 {
                    return cx.err(ch, "unsupported output_stride, expected 1 (every step)");
                }
            }
            "time_stepper" => {
                cx.allow_attrs(ch, &["type"])?;
                for s in &ch.children {
                    match s.tag.as_str() {
                        "max_retries" => c.max_retries = cx.int(s, &s.text)?,
                        "opt_iter" => c.opt_iter = cx.int(s, &s.text)?,
                        "dtmin" => c.dtmin = cx.value(s)?,
                        "dtmax" => {
                            cx.allow_attrs(s, &["lc"])?;
                            c.dtmax = cx.real(s, &s.text)?;
                            c.dtmax_curve = curve_of(s)?;
                        }
                        "cutback" => c.cutback = cx.value(s)?,
                        "aggressiveness" => qn.aggressiveness = cx.int(s, &s.text)?,
                        "dtforce" => qn.dtforce = cx.flag(s)?,
                        _ => return cx.err(s, "unsupported time_stepper setting"),
                    }
                }
            }
            "solver" => {
                cx.allow_attrs(ch, &["type"])?;
                for s in &ch.children {
                    match s.tag.as_str() {
                        "dtol" => c.dtol = cx.value(s)?,
                        "etol" => c.etol = cx.value(s)?,
                        "rtol" => c.rtol = cx.value(s)?,
                        "lstol" => c.lstol = cx.value(s)?,
                        "min_residual" => c.min_residual = cx.value(s)?,
                        "lsmin" => qn.lsmin = cx.value(s)?,
                        "lsiter" => qn.lsiter = cx.int(s, &s.text)?,
                        "max_refs" => qn.max_refs = cx.int(s, &s.text)?,
                        "reform_each_time_step" => qn.reform_each_time_step = cx.flag(s)?,
                        "diverge_reform" => qn.diverge_reform = cx.flag(s)?,
                        "max_residual" => qn.max_residual = cx.value(s)?,
                        "qn_method" => read_qn_method(cx, s, &mut qn)?,
                        t if IGNORED_SOLVER.contains(&t) => {}
                        _ => return cx.err(s, "unsupported solver setting"),
                    }
                }
            }
            _ => return cx.err(ch, "unsupported Control setting"),
        }
    }
    if let Algorithm::Febio(q) = &mut c.algorithm {
        *q = qn;
    }
    Ok(())
}

/// `<qn_method type="...">`: FEBio's BFGS (`max_ups`, `max_buffer_size`, `cycle_buffer`, `cmax`),
/// full Newton or modified Newton; Broyden and JFNK are refused (not implemented).
fn read_qn_method(cx: &Ctx, node: &XmlNode, qn: &mut QuasiNewton) -> Result<(), FemError> {
    cx.allow_attrs(node, &["type"])?;
    let ty = node.attr("type").unwrap_or("BFGS");
    qn.strategy = match ty {
        "BFGS" => Strategy::Bfgs,
        "full Newton" => Strategy::FullNewton,
        "modified Newton" => Strategy::ModifiedNewton,
        o => {
            return cx.err(
                node,
                format!(
                    "qn_method type '{}' is not implemented, expected BFGS, full Newton or \
                     modified Newton (or run it with --robust, fascicle's full Newton)",
                    clip(o)
                ),
            )
        }
    };
    if qn.strategy != Strategy::Bfgs {
        qn.max_ups = 0;
    }
    for q in &node.children {
        match (qn.strategy, q.tag.as_str()) {
            (Strategy::Bfgs, "max_ups") => qn.max_ups = cx.int(q, &q.text)?,
            (Strategy::Bfgs, "max_buffer_size") => qn.max_buffer_size = cx.int(q, &q.text)?,
            (Strategy::Bfgs, "cycle_buffer") => qn.cycle_buffer = cx.flag(q)?,
            (Strategy::Bfgs, "cmax") => qn.cmax = cx.value(q)?,
            _ => return cx.err(q, format!("unsupported {ty} setting")),
        }
    }
    Ok(())
}

/// The stress shape of FEBio's prescribed active contraction materials (coupled, or with the
/// prefix "uncoupled "), `None` for other types.
fn active_shape(ty: &str) -> Option<ActiveShape> {
    match ty.strip_prefix("uncoupled ").unwrap_or(ty) {
        "prescribed uniaxial active contraction" | "prescribed fiber active contraction" => {
            Some(ActiveShape::Uniaxial)
        }
        "prescribed trans iso active contraction" => Some(ActiveShape::TransIso),
        "prescribed isotropic active contraction" => Some(ActiveShape::Isotropic),
        _ => None,
    }
}

type ParamFn<'a> = dyn Fn(&XmlNode) -> Result<Param, FemError> + 'a;

/// Reads one material (or mixture child). Returns the material and its fibre orientation (a
/// mixture's: its axes, then those of the constituent that gives a fibre or axes).
fn read_material(
    cx: &Ctx,
    m: &XmlNode,
    param: &ParamFn,
) -> Result<(Material, Orientation), FemError> {
    let ty = cx.attr(m, "type")?;
    let mut orientation = Orientation::default();
    let mut own_axes = None;
    let mut k = None;
    let mut num = BTreeMap::new();
    let mut solids = Vec::new();
    let mut activation = Param::constant(0.0);
    let mixture = ty.ends_with("solid mixture");
    let allowed: &[&str] = match ty {
        "muscle material" => &["g1", "g2", "g3", "p1", "p2", "Lofl", "smax", "lam_max"],
        "Mooney-Rivlin" => &["c1", "c2"],
        "neo-Hookean" => &["E", "v"],
        "fiber-exp-pow-uncoupled" => &["alpha", "beta", "ksi", "mu"],
        "fiber-exp-pow" => &["alpha", "beta", "ksi", "lam0"],
        "isotropic elastic" => &["E", "v"],
        "fiber-exp-linear" | "uncoupled fiber-exp-linear" => &["c3", "c4", "c5", "lambda"],
        "trans iso Mooney-Rivlin" | "trans iso Veronda-Westmann" => {
            &["c1", "c2", "c3", "c4", "c5", "lam_max"]
        }
        "Veronda-Westmann" => &["c1", "c2"],
        "Ogden" => &[
            "c1", "c2", "c3", "c4", "c5", "c6", "m1", "m2", "m3", "m4", "m5", "m6",
        ],
        "uncoupled solid mixture" | "solid mixture" => &[],
        t if active_shape(t).is_some() => &[],
        o => return cx.err(m, format!("unsupported material type '{}'", clip(o))),
    };
    for ch in &m.children {
        match ch.tag.as_str() {
            "density" => {
                cx.value(ch)?;
            }
            "k" => k = Some(cx.value(ch)?),
            "pressure_model" => {
                cx.allow_attrs(ch, &[])?;
                if !matches!(ch.text.trim(), "default" | "0") {
                    return cx.err(
                        ch,
                        "unsupported pressure_model, expected default (U = K/2 (ln J)^2)",
                    );
                }
            }
            "fiber" => {
                orientation.fibre = read_fibre(cx, ch)?;
                orientation.explicit = true;
            }
            "mat_axis" => own_axes = Some(read_axes(cx, ch)?),
            "activation" if ty == "muscle material" => activation = param(ch)?,
            "T0" if active_shape(ty).is_some() => activation = param(ch)?,
            "solid" if mixture => {
                cx.allow_attrs(ch, &["type"])?;
                let (sub, o) = read_material(cx, ch, param)?;
                if o.explicit {
                    orientation = o;
                }
                solids.push((ch, sub));
            }
            t if allowed.contains(&t) => {
                num.insert(t.to_string(), cx.value(ch)?);
            }
            _ => return cx.err(ch, format!("unsupported parameter of '{ty}'")),
        }
    }
    let g = |n: &str, d: f64| *num.get(n).unwrap_or(&d);
    checks::material_ranges(cx, m, ty, &g, k)?;
    let fep = || FiberExpPow {
        alpha: g("alpha", 0.0),
        beta: g("beta", 2.0),
        ksi: g("ksi", 0.0),
    };
    if ty.contains("fiber-exp-pow") && g("beta", 2.0) < 2.0 {
        return cx.err(m, "fiber-exp-pow needs beta >= 2");
    }
    let trans_iso = ty.starts_with("trans iso");
    let lam1_key = if trans_iso { "lam_max" } else { "lambda" };
    let fel = FiberExpLinear {
        c3: g("c3", 0.0),
        c4: g("c4", 0.0),
        c5: g("c5", 0.0),
        lam1: g(lam1_key, 1.0),
    };
    if ty.contains("Veronda-Westmann") && (g("c1", 0.0) <= 0.0 || g("c2", 0.0) <= 0.0) {
        return cx.err(m, format!("{ty} needs c1 > 0 and c2 > 0"));
    }
    if ty.contains("fiber-exp-linear") || trans_iso {
        if fel.c3 < 0.0 || fel.c4 < 0.0 || fel.c5 < 0.0 || fel.lam1 < 1.0 {
            return cx.err(m, format!("{ty} needs c3, c4, c5 >= 0 and {lam1_key} >= 1"));
        }
        if fel.c3 == 0.0 && fel.c4 == 0.0 {
            return cx.err(m, format!("{ty} with c3 = 0 needs c4 > 0"));
        }
    }
    let mat = match ty {
        "muscle material" => Material::Uncoupled {
            k: k.unwrap_or(0.0),
            parts: vec![DevMaterial::Muscle(MuscleParams {
                g1: g("g1", 0.0),
                g2: g("g2", 0.0),
                g3: g("g3", 0.0),
                p1: g("p1", 0.0),
                p2: g("p2", 0.0),
                lofl: g("Lofl", 1.0),
                smax: g("smax", 0.0),
                lam_max: g("lam_max", 1.0),
                activation,
            })],
        },
        "Mooney-Rivlin" => Material::Uncoupled {
            k: k.unwrap_or(0.0),
            parts: vec![DevMaterial::MooneyRivlin {
                c1: g("c1", 0.0),
                c2: g("c2", 0.0),
            }],
        },
        "fiber-exp-pow-uncoupled" => {
            if g("mu", 0.0) != 0.0 {
                return cx.err(m, "fiber-exp-pow-uncoupled with mu > 0 is not supported");
            }
            Material::Uncoupled {
                k: k.unwrap_or(0.0),
                parts: vec![DevMaterial::FiberExpPow(fep())],
            }
        }
        "neo-Hookean" => Material::Coupled {
            parts: vec![CoupledMaterial::neo_hookean(g("E", 0.0), g("v", 0.0))],
        },
        "fiber-exp-pow" => Material::Coupled {
            parts: vec![CoupledMaterial::FiberExpPow {
                fiber: fep(),
                lam0: g("lam0", 1.0),
            }],
        },
        "isotropic elastic" => Material::Coupled {
            parts: vec![CoupledMaterial::st_venant_kirchhoff(
                g("E", 0.0),
                g("v", 0.0),
            )],
        },
        "fiber-exp-linear" => Material::Coupled {
            parts: vec![CoupledMaterial::FiberExpLinear(fel)],
        },
        "uncoupled fiber-exp-linear" => Material::Uncoupled {
            k: k.unwrap_or(0.0),
            parts: vec![DevMaterial::FiberExpLinear(fel)],
        },
        t if active_shape(t).is_some() => {
            let active = PrescribedActive {
                shape: active_shape(t).expect("checked"),
                t0: activation,
            };
            if t.starts_with("uncoupled") {
                Material::Uncoupled {
                    k: k.unwrap_or(0.0),
                    parts: vec![DevMaterial::PrescribedActive(active)],
                }
            } else {
                Material::Coupled {
                    parts: vec![CoupledMaterial::PrescribedActive(active)],
                }
            }
        }
        "Ogden" => {
            let mut terms = Vec::new();
            for p in 1..=6 {
                let (c, exponent) = (g(&format!("c{p}"), 0.0), g(&format!("m{p}"), 1.0));
                if exponent == 0.0 {
                    return cx.err(m, format!("Ogden needs m{p} != 0"));
                }
                if c != 0.0 {
                    terms.push((c, exponent));
                }
            }
            Material::Uncoupled {
                k: k.unwrap_or(0.0),
                parts: vec![DevMaterial::Ogden(Ogden { terms })],
            }
        }
        "Veronda-Westmann" => Material::Uncoupled {
            k: k.unwrap_or(0.0),
            parts: vec![DevMaterial::VerondaWestmann {
                c1: g("c1", 0.0),
                c2: g("c2", 0.0),
            }],
        },
        "trans iso Mooney-Rivlin" | "trans iso Veronda-Westmann" => {
            let (c1, c2) = (g("c1", 0.0), g("c2", 0.0));
            let matrix = if ty == "trans iso Mooney-Rivlin" {
                DevMaterial::MooneyRivlin { c1, c2 }
            } else {
                DevMaterial::VerondaWestmann { c1, c2 }
            };
            Material::Uncoupled {
                k: k.unwrap_or(0.0),
                parts: vec![matrix, DevMaterial::FiberExpLinear(fel)],
            }
        }
        "uncoupled solid mixture" => {
            let mut parts = Vec::new();
            for (node, s) in solids {
                match s {
                    Material::Uncoupled { parts: p, .. } => parts.extend(p),
                    Material::Coupled { .. } => return cx.err(
                        node,
                        "an uncoupled solid mixture accepts only uncoupled materials (as FEBio 4)",
                    ),
                }
            }
            Material::Uncoupled {
                k: k.unwrap_or(0.0),
                parts,
            }
        }
        _ => {
            let mut parts = Vec::new();
            for (node, s) in solids {
                match s {
                    Material::Coupled { parts: p } => parts.extend(p),
                    Material::Uncoupled { .. } => {
                        return cx.err(
                            node,
                            "a solid mixture of uncoupled materials is not supported",
                        )
                    }
                }
            }
            Material::Coupled { parts }
        }
    };
    if let Err(message) = mat.check_activation() {
        return cx.err(m, message);
    }
    checks::bulk_modulus(cx, m, ty, &mat)?;
    if let Some(axes) = own_axes {
        orientation.axes.insert(0, axes);
        orientation.explicit = true;
    }
    Ok((mat, orientation))
}

fn read_mesh(
    cx: &Ctx,
    sec: &XmlNode,
    model: &mut Model,
    sets: &mut MeshSets,
) -> Result<(), FemError> {
    cx.allow_attrs(sec, &[])?;
    let mut next_elem = 1;
    // FEBio 4 (FEBioMeshSection4) refuses a second node set, element set (a part is one) or
    // surface of the same name.
    let node_set_taken = |model: &Model, sets: &MeshSets, name: &str| {
        model.node_sets.contains_key(name) || sets.nodes.contains_key(name)
    };
    let element_set_taken = |model: &Model, name: &str| {
        model.element_sets.contains_key(name) || model.blocks.iter().any(|b| b.name == name)
    };
    for ch in &sec.children {
        match ch.tag.as_str() {
            "Nodes" => {
                cx.allow_attrs(ch, &["name"])?;
                let first = model.nodes.len();
                for n in &ch.children {
                    if n.tag != "node" {
                        return cx.err(n, "expected <node>");
                    }
                    cx.allow_attrs(n, &["id"])?;
                    let id = cx.int(n, cx.attr(n, "id")?)?;
                    if id != model.nodes.len() + 1 {
                        return cx.err(
                            n,
                            format!(
                                "node id {id} out of sequence, expected {}",
                                model.nodes.len() + 1
                            ),
                        );
                    }
                    model.nodes.push(cx.vec3(n, &n.text)?);
                }
                // A named node list is also a node set (FEBioMeshSection4::ParseNodeSection).
                if let Some(name) = ch.attr("name") {
                    if node_set_taken(model, sets, name) {
                        return cx.err(ch, format!("node set '{name}' is already defined"));
                    }
                    sets.nodes
                        .insert(name.to_string(), (first..model.nodes.len()).collect());
                }
            }
            "Elements" => {
                cx.allow_attrs(ch, &["type", "name"])?;
                let kind = match cx.attr(ch, "type")? {
                    "tet4" => ElementKind::Tet4,
                    "hex8" => ElementKind::Hex8,
                    o => {
                        return cx.err(
                            ch,
                            format!(
                                "unsupported element type '{}', expected tet4 or hex8",
                                clip(o)
                            ),
                        )
                    }
                };
                let name = cx.attr(ch, "name")?.to_string();
                if element_set_taken(model, &name) {
                    return cx.err(
                        ch,
                        format!(
                            "part '{name}' is already defined as a part or element set (FEBio 4 \
                             makes every part an element set of its name)"
                        ),
                    );
                }
                let mut conn = Vec::new();
                for e in &ch.children {
                    if e.tag != "elem" {
                        return cx.err(e, "expected <elem>");
                    }
                    cx.allow_attrs(e, &["id"])?;
                    let id = cx.int(e, cx.attr(e, "id")?)?;
                    if id != next_elem {
                        return cx.err(
                            e,
                            format!("element id {id} out of sequence, expected {next_elem}"),
                        );
                    }
                    next_elem += 1;
                    let nodes = cx.ints(e, &e.text)?;
                    if nodes.len() != kind.nodes() {
                        return cx.err(
                            e,
                            format!(
                                "{} nodes given, {} expects {}",
                                nodes.len(),
                                kind.febio_name(),
                                kind.nodes()
                            ),
                        );
                    }
                    let mut c = Vec::with_capacity(nodes.len());
                    for n in nodes {
                        c.push(cx.node_index(e, n, model.nodes.len())?);
                    }
                    checks::element_geometry(cx, e, id, kind, &c, &model.nodes)?;
                    conn.push(c);
                }
                model.blocks.push(ElementBlock {
                    name,
                    kind,
                    material: usize::MAX,
                    connectivity: conn,
                    fibres: Vec::new(),
                });
            }
            "NodeSet" => {
                cx.allow_attrs(ch, &["name"])?;
                cx.no_children(ch)?;
                let name = cx.attr(ch, "name")?;
                if node_set_taken(model, sets, name) {
                    return cx.err(ch, format!("node set '{name}' is already defined"));
                }
                let mut set = Vec::new();
                for n in cx.ints(ch, &ch.text)? {
                    set.push(cx.node_index(ch, n, model.nodes.len())?);
                }
                model.node_sets.insert(name.to_string(), set);
            }
            "ElementSet" => {
                cx.allow_attrs(ch, &["name"])?;
                cx.no_children(ch)?;
                let name = cx.attr(ch, "name")?;
                if element_set_taken(model, name) {
                    return cx.err(
                        ch,
                        format!(
                            "element set '{name}' is already defined as an element set or part \
                             (FEBio 4 makes every part an element set of its name)"
                        ),
                    );
                }
                let total = next_elem - 1;
                let mut set = Vec::new();
                for n in cx.ints(ch, &ch.text)? {
                    if n == 0 || n > total {
                        return cx.err(
                            ch,
                            format!("element {n} does not exist (the mesh has {total} elements)"),
                        );
                    }
                    set.push(n - 1);
                }
                if set.is_empty() {
                    return cx.err(ch, format!("element set '{name}' is empty"));
                }
                model.element_sets.insert(name.to_string(), set);
            }
            "Surface" | "Edge" => {
                cx.allow_attrs(ch, &["name"])?;
                let (facets, prefix): (&[(&str, usize)], &str) = if ch.tag == "Surface" {
                    (SURFACE_FACETS, "surface")
                } else {
                    (EDGE_FACETS, "edge")
                };
                let mut set = Vec::new();
                let mut facet_list = Vec::new();
                for f in &ch.children {
                    let Some(&(_, count)) = facets.iter().find(|(t, _)| *t == f.tag) else {
                        let names: Vec<&str> = facets.iter().map(|(t, _)| *t).collect();
                        return cx.err(
                            f,
                            format!("unsupported facet, expected one of {}", names.join(", ")),
                        );
                    };
                    cx.allow_attrs(f, &["id"])?;
                    let nodes = cx.ints(f, &f.text)?;
                    if nodes.len() != count {
                        return cx.err(
                            f,
                            format!("{} nodes given, {} expects {count}", nodes.len(), f.tag),
                        );
                    }
                    let mut facet = Vec::with_capacity(count);
                    for n in nodes {
                        facet.push(cx.node_index(f, n, model.nodes.len())?);
                    }
                    set.extend(&facet);
                    facet_list.push(facet);
                }
                set.sort_unstable();
                set.dedup();
                if ch.tag == "Surface" {
                    sets.surfaces
                        .insert(cx.attr(ch, "name")?.to_string(), facet_list);
                }
                let key = format!("@{prefix}:{}", cx.attr(ch, "name")?);
                if sets.facets.insert(key, set).is_some() {
                    return cx.err(
                        ch,
                        format!("{} '{}' is already defined", ch.tag, cx.attr(ch, "name")?),
                    );
                }
            }
            _ => return cx.err(ch, "unsupported Mesh element"),
        }
    }
    Ok(())
}

fn read_log(cx: &Ctx, d: &XmlNode, model: &Model, sets: &MeshSets) -> Result<LogRequest, FemError> {
    let (target, vars, set_attr): (LogTarget, &[&str], &str) = match d.tag.as_str() {
        "node_data" => (LogTarget::Node, &NODE_VARS, "node_set"),
        "element_data" => (LogTarget::Element, &ELEMENT_VARS, "elem_set"),
        _ => {
            return cx.err(
                d,
                "unsupported logfile entry, expected node_data or element_data",
            )
        }
    };
    cx.allow_attrs(d, &["data", "delim", "file", "name", set_attr])?;
    cx.no_children(d)?;
    let data: Vec<String> = cx
        .attr(d, "data")?
        .split(';')
        .map(|s| s.trim().to_string())
        .collect();
    if let Some(v) = data.iter().find(|v| !vars.contains(&v.as_str())) {
        return cx.err(
            d,
            format!(
                "unsupported variable '{v}', expected one of {}",
                vars.join(";")
            ),
        );
    }
    let set = d.attr(set_attr).map(str::to_string);
    let items = match (&set, target) {
        (None, LogTarget::Node) => (0..model.nodes.len()).collect(),
        (None, LogTarget::Element) => (0..model.element_count()).collect(),
        // FEBioOutputSection::ParseLogfile: FEMesh::FindNodeSet, by name only (no `@surface:`
        // forms): a NodeSet or a named node list.
        (Some(s), LogTarget::Node) => match model.node_sets.get(s).or_else(|| sets.nodes.get(s)) {
            Some(n) => n.clone(),
            None => {
                return cx.err(
                    d,
                    format!(
                        "node set '{s}' is not defined in Mesh (FEBio 4 looks a logfile node set \
                         up by name: a NodeSet or a named Nodes list)"
                    ),
                )
            }
        },
        // FEBioOutputSection::ParseLogfile looks the set up with FEMesh::FindElementSet, which
        // holds the parts too.
        (Some(s), LogTarget::Element) => element_set(cx, d, model, s)?,
    };
    let file = cx.attr(d, "file")?.to_string();
    if file.contains('/') || file.contains('\\') || file.starts_with('.') {
        return cx.err(
            d,
            format!("log file name '{file}' must be a plain file name"),
        );
    }
    Ok(LogRequest {
        target,
        data,
        delim: d.attr("delim").unwrap_or(" ").to_string(),
        items,
        set,
        file,
    })
}
