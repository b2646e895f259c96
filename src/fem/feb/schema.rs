//! A check of `.feb` text against the rules of FEBio 4's own input reader (FEBioXML), for the
//! subset of FEBio 4.0 that fascicle writes and reads, kept apart from `feb`'s reader so that a
//! writer and reader agreeing with each other but not with FEBio is caught (CI has no FEBio).
//!
//! Written from FEBio's sources (febiosoftware/FEBio, FEBioXML and the classes it fills); each
//! rule names where it comes from:
//!
//! - `FEBioImport::ReadFile` / `BuildFileSectionMap`: root `febio_spec version="4.0"`, `Module`
//!   first, the section names of version 4.0; unknown attributes are errors in 4.0
//!   (`SetStopOnUnknownAttribute(true)`, applied by `FEFileSection::ReadAttributes`).
//! - `FEBioControlSection4` → the parameters of `FEAnalysis`, `FETimeStepController` (`default`),
//!   `FESolver` / `FENewtonSolver` / `FESolidSolver2` (`solid`) and the Newton strategies
//!   (`BFGS`, `Broyden`, `modified Newton`, `full Newton`).
//! - `FEBioMaterialSection3`: `id` equal to the count so far + 1, a unique `name`, a registered
//!   `type`; each class's `ADD_PARAMETER` / `ADD_PROPERTY` list (FEBioMech: `FEMuscleMaterial`,
//!   `FEMooneyRivlin`, `FENeoHookean`, `FEElasticFiberExpPow`, `FEUncoupledElasticMixture`, ...);
//!   required properties (the `fiber` of `FEElasticFiberMaterial` and the muscle material) must
//!   be given (`FEBioImport::MissingProperty`); `FEFileSection::ReadParameter`: a plain `double`
//!   parameter takes no `type` attribute, `lc` only where the parameter is volatile; a property's
//!   `type` picks the class (`<fiber type="map">NAME</fiber>`: `FEMappedValueVec3`, whose map must
//!   exist when the model initialises).
//! - `FEBioMeshSection4`: named `Nodes` lists are node sets and named `Elements` parts element
//!   sets (no second set of a name: `RepeatedNodeSet`, `RepeatedElementSet`, duplicate parts);
//!   increasing node and element ids; a part, like an `ElementSet`, cannot be empty.
//! - `FEBioMeshDomainsSection4`: `SolidDomain name` is a part, `mat` a material; every part
//!   needs a domain (`FEBModel::BuildPart` only builds those).
//! - `FEBioMeshDataSection4::ParseElementData`: MeshData after MeshDomains; attributes `elem_set`
//!   (a defined element set, parts included), `type`, `name`, `data_type`, `format` only; without
//!   `type` a named map of `data_type` (`scalar` by default; `str2datatype`) with one `<e lid>` per
//!   element of the set; `type` otherwise names a generator (`fiber`, `mat_axis`, ...), so
//!   `type="vec3"` is "invalid value for attribute type"; `type="fiber"` needs a part whose
//!   material has a `fiber` property (`ParseMaterialFibers`).
//! - `FEBioBoundarySection3`, `FEBioLoadsSection3`: `type` and a `node_set` found by
//!   `FEModelBuilder::FindNodeSet` (node sets, `@surface:`, `@edge:`, `@elem_set:`); the parameters
//!   of `FEFixedDisplacement`, `FEPrescribedDisplacement`, `FENodalForce`.
//! - `FEBioLoadDataSection3`: ids 1, 2, ... in order, `loadcurve` parameters (`FELoadCurve`), at
//!   least one point, and no empty section (the reader expects a `load_controller`).
//! - `FEBioOutputSection`: logfile `node_data` (`FEMesh::FindNodeSet`) and `element_data`
//!   (`FEMesh::FindElementSet`: parts too), their variables (FEBioMech's registered log data);
//!   plotfile types.
//!
//! Load controller ids (`lc`) and map names are checked once the whole file is read, as FEBio
//! resolves them when the model initialises. Tags FEBio knows but this check does not model (other
//! sections, materials, element types, generators) are reported as outside the checked subset,
//! so the writer cannot emit anything unchecked.
use crate::fem::feb::{EDGE_FACETS, SURFACE_FACETS};
use crate::fem::xml::{parse, XmlNode};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// One rule broken: where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The file (as given to [`check`]).
    pub file: String,
    /// 1-based line of the tag.
    pub line: usize,
    /// The tag.
    pub tag: String,
    /// What FEBio would say, and why.
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: <{}>: {}",
            self.file, self.line, self.tag, self.message
        )
    }
}

/// Checks `.feb` text (`file` names it in the violations) against FEBio 4's reader rules;
/// returns every violation found, in document order (empty: the file passes).
pub fn check(text: &str, file: &str) -> Vec<Violation> {
    let mut c = Checker::new(file);
    match parse(text) {
        Ok(root) => c.root(&root),
        Err(e) => c.out.push(Violation {
            file: file.into(),
            line: e.line,
            tag: "xml".into(),
            message: format!("syntax error: {}", e.message),
        }),
    }
    c.out
}

/// A parameter's kind (`FEParam` type and flags).
#[derive(Clone, Copy)]
enum P {
    /// `double`, volatile (a load curve may scale it: `lc`).
    Real,
    /// `double` that is not volatile (`step_size`): no `lc`.
    FixedReal,
    /// `int` (no enumeration).
    Int,
    /// `bool`, 0 or 1.
    Bool,
    /// `int` with an enumeration of names.
    Enum(&'static [&'static str]),
    /// `n` integers (`plot_range`).
    Ints(usize),
    /// `vec3d`, volatile.
    Vec3,
    /// `std::vector<vec2d>` (load curve points): child tags of 2 numbers each.
    Points,
}

const CONTROL: &[(&str, P)] = &[
    (
        "analysis",
        P::Enum(&["STATIC", "DYNAMIC", "STEADY-STATE", "TRANSIENT"]),
    ),
    ("time_steps", P::Int),
    ("step_size", P::FixedReal),
    ("final_time", P::FixedReal),
    ("plot_zero_state", P::Bool),
    ("plot_range", P::Ints(2)),
    (
        "plot_level",
        P::Enum(&[
            "PLOT_NEVER",
            "PLOT_MAJOR_ITRS",
            "PLOT_MINOR_ITRS",
            "PLOT_MUST_POINTS",
            "PLOT_FINAL",
            "PLOT_AUGMENTATIONS",
            "PLOT_STEP_FINAL",
        ]),
    ),
    (
        "output_level",
        P::Enum(&[
            "OUTPUT_NEVER",
            "OUTPUT_MAJOR_ITRS",
            "OUTPUT_MINOR_ITRS",
            "OUTPUT_MUST_POINTS",
            "OUTPUT_FINAL",
        ]),
    ),
    ("plot_stride", P::Int),
    ("output_stride", P::Int),
    ("adaptor_re_solve", P::Bool),
];

const TIME_STEPPER: &[(&str, P)] = &[
    ("max_retries", P::Int),
    ("opt_iter", P::Int),
    ("dtmin", P::Real),
    ("dtmax", P::Real),
    ("aggressiveness", P::Int),
    ("cutback", P::Real),
    ("dtforce", P::Bool),
];

const SOLID_SOLVER: &[(&str, P)] = &[
    // FESolver
    (
        "symmetric_stiffness",
        P::Enum(&[
            "non-symmetric",
            "symmetric",
            "symmetric structure",
            "preferred",
        ]),
    ),
    ("equation_scheme", P::Enum(&["staggered", "block"])),
    ("equation_order", P::Enum(&["default", "reverse", "febio2"])),
    ("optimize_bw", P::Bool),
    // FENewtonSolver
    ("lstol", P::Real),
    ("lsmin", P::Real),
    ("lsiter", P::Int),
    ("ls_check_jacobians", P::Bool),
    ("max_refs", P::Int),
    ("check_zero_diagonal", P::Bool),
    ("zero_diagonal_tol", P::Real),
    ("force_partition", P::Int),
    ("reform_each_time_step", P::Bool),
    ("reform_augment", P::Bool),
    ("diverge_reform", P::Bool),
    ("min_residual", P::Real),
    ("max_residual", P::Real),
    // FESolidSolver2
    ("dtol", P::Real),
    ("etol", P::Real),
    ("rtol", P::Real),
    ("rhoi", P::Real),
    ("alpha", P::Real),
    ("beta", P::Real),
    ("gamma", P::Real),
    ("logSolve", P::Bool),
    ("arc_length", P::Int),
    ("arc_length_scale", P::Real),
];

const QUASI_NEWTON: &[(&str, P)] = &[
    ("max_ups", P::Int),
    ("max_buffer_size", P::Int),
    ("cycle_buffer", P::Bool),
    ("cmax", P::Real),
];

const LOAD_CURVE: &[(&str, P)] = &[
    (
        "interpolate",
        P::Enum(&[
            "LINEAR",
            "STEP",
            "SMOOTH",
            "CUBIC SPLINE",
            "CONTROL POINTS",
            "APPROXIMATION",
            "SMOOTH STEP",
            "C2-SMOOTH",
        ]),
    ),
    (
        "extend",
        P::Enum(&["CONSTANT", "EXTRAPOLATE", "REPEAT", "REPEAT OFFSET"]),
    ),
    ("points", P::Points),
];

/// How a material class holds its fibre direction.
#[derive(Clone, Copy, PartialEq)]
enum Fiber {
    /// No fibre.
    None,
    /// A required `FEVec3dValuator` property without a default type (`type` needed).
    Required,
    /// A required property with the default type `vector`.
    RequiredVector,
    /// An optional property (`FEElasticFiberMaterialUC`).
    Optional,
    /// A mapped `FEParamVec3` parameter (default `vector`).
    Param,
}

/// A material class: uncoupled (`FEUncoupledMaterial`: `k`, `pressure_model`), its own
/// parameters, its fibre, whether it takes `mat_axis`, and whether it is a mixture (`solid`).
struct MaterialClass {
    uncoupled: bool,
    params: &'static [&'static str],
    fiber: Fiber,
    mat_axis: bool,
    mixture: bool,
}

/// The material classes of the checked subset, by FEBio `type` (FEBioMechModule registrations).
fn material_class(ty: &str) -> Option<MaterialClass> {
    let m = |uncoupled, params, fiber, mat_axis| MaterialClass {
        uncoupled,
        params,
        fiber,
        mat_axis,
        mixture: false,
    };
    Some(match ty {
        "muscle material" => m(
            true,
            &[
                "g1",
                "g2",
                "g3",
                "p1",
                "p2",
                "Lofl",
                "smax",
                "lam_max",
                "activation",
            ],
            Fiber::Required,
            false,
        ),
        "Mooney-Rivlin" | "Veronda-Westmann" => m(true, &["c1", "c2"], Fiber::None, false),
        "Ogden" => m(
            true,
            &[
                "c1", "c2", "c3", "c4", "c5", "c6", "m1", "m2", "m3", "m4", "m5", "m6",
            ],
            Fiber::None,
            false,
        ),
        "fiber-exp-pow-uncoupled" => m(
            true,
            &["alpha", "beta", "ksi", "mu"],
            Fiber::Optional,
            false,
        ),
        "uncoupled fiber-exp-linear" => {
            m(true, &["c3", "c4", "c5", "lambda"], Fiber::Optional, false)
        }
        "trans iso Mooney-Rivlin" => m(
            true,
            &["c1", "c2", "c3", "c4", "c5", "lam_max"],
            Fiber::RequiredVector,
            false,
        ),
        "trans iso Veronda-Westmann" => m(
            true,
            &["c1", "c2", "c3", "c4", "c5", "lam_max"],
            Fiber::Required,
            false,
        ),
        "uncoupled prescribed uniaxial active contraction"
        | "uncoupled prescribed trans iso active contraction" => {
            m(true, &["T0"], Fiber::None, true)
        }
        "uncoupled prescribed isotropic active contraction" => m(true, &["T0"], Fiber::None, false),
        "uncoupled prescribed fiber active contraction" => m(true, &["T0"], Fiber::Param, false),
        "neo-Hookean" | "isotropic elastic" => m(false, &["E", "v"], Fiber::None, false),
        "fiber-exp-pow" => m(
            false,
            &["alpha", "beta", "ksi", "mu", "lam0"],
            Fiber::Required,
            false,
        ),
        "fiber-exp-linear" => m(false, &["c3", "c4", "c5", "lambda"], Fiber::Required, false),
        "prescribed uniaxial active contraction" | "prescribed trans iso active contraction" => {
            m(false, &["T0"], Fiber::None, true)
        }
        "prescribed isotropic active contraction" => m(false, &["T0"], Fiber::None, false),
        "prescribed fiber active contraction" => m(false, &["T0"], Fiber::RequiredVector, false),
        "solid mixture" | "uncoupled solid mixture" => MaterialClass {
            uncoupled: ty.starts_with("uncoupled"),
            params: &[],
            fiber: Fiber::None,
            mat_axis: true,
            mixture: true,
        },
        _ => return None,
    })
}

/// FEBio's logfile variables of the subset (FEBioMechModule: `FENodeXDisp` "ux", ...).
const NODE_VARIABLES: &[&str] = &["x", "y", "z", "ux", "uy", "uz", "Rx", "Ry", "Rz"];
const ELEMENT_VARIABLES: &[&str] = &["x", "y", "z", "J", "sx", "sy", "sz", "sxy", "syz", "sxz"];

/// The sections FEBio 4 knows (`BuildFileSectionMap`), and those this check models.
const KNOWN_SECTIONS: &[&str] = &[
    "Module",
    "Globals",
    "Output",
    "Control",
    "Material",
    "Mesh",
    "MeshDomains",
    "Include",
    "Initial",
    "Boundary",
    "Loads",
    "Contact",
    "Discrete",
    "Constraints",
    "Code",
    "MeshData",
    "LoadData",
    "Rigid",
    "Step",
    "MeshAdaptor",
];

struct Part {
    elements: usize,
    line: usize,
    material: Option<String>,
}

struct Checker<'a> {
    file: &'a str,
    out: Vec<Violation>,
    sections: BTreeSet<String>,
    node_ids: BTreeSet<i64>,
    max_node_id: i64,
    element_ids: BTreeSet<i64>,
    parts: BTreeMap<String, Part>,
    /// Element sets (parts included) and their sizes.
    element_sets: BTreeMap<String, usize>,
    node_sets: BTreeSet<String>,
    surfaces: BTreeSet<String>,
    edges: BTreeSet<String>,
    /// Materials by name: type.
    materials: BTreeMap<String, String>,
    /// Materials with `<fiber type="user">` (their parts need `ElementData type="fiber"`).
    user_fibres: BTreeSet<String>,
    /// Parts given fibres by `ElementData type="fiber"`.
    part_fibres: BTreeSet<String>,
    /// Named maps and their data types.
    maps: BTreeMap<String, String>,
    load_controllers: usize,
    /// Deferred references: (line, tag, value).
    lc_refs: Vec<(usize, String, String)>,
    map_refs: Vec<(usize, String, String)>,
}

impl<'a> Checker<'a> {
    fn new(file: &'a str) -> Self {
        Checker {
            file,
            out: Vec::new(),
            sections: BTreeSet::new(),
            node_ids: BTreeSet::new(),
            max_node_id: 0,
            element_ids: BTreeSet::new(),
            parts: BTreeMap::new(),
            element_sets: BTreeMap::new(),
            node_sets: BTreeSet::new(),
            surfaces: BTreeSet::new(),
            edges: BTreeSet::new(),
            materials: BTreeMap::new(),
            user_fibres: BTreeSet::new(),
            part_fibres: BTreeSet::new(),
            maps: BTreeMap::new(),
            load_controllers: 0,
            lc_refs: Vec::new(),
            map_refs: Vec::new(),
        }
    }

    fn v(&mut self, node: &XmlNode, message: impl Into<String>) {
        self.out.push(Violation {
            file: self.file.into(),
            line: node.line,
            tag: node.tag.clone(),
            message: message.into(),
        });
    }

    fn outside(&mut self, node: &XmlNode, what: &str) {
        self.v(
            node,
            format!("{what} is outside the FEBio 4 subset this check covers"),
        );
    }

    /// Unknown attributes ("invalid attribute") and missing required ones ("missing
    /// attribute"); `true` when all are fine.
    fn attrs(&mut self, node: &XmlNode, allowed: &[&str], required: &[&str]) -> bool {
        let mut ok = true;
        for (k, _) in &node.attrs {
            if !allowed.contains(&k.as_str()) && !required.contains(&k.as_str()) {
                self.v(node, format!("invalid attribute \"{k}\""));
                ok = false;
            }
        }
        for r in required {
            if node.attr(r).is_none() {
                self.v(node, format!("missing attribute \"{r}\""));
                ok = false;
            }
        }
        ok
    }

    fn leaf(&mut self, node: &XmlNode) -> bool {
        match node.children.first() {
            Some(c) => {
                let m = format!(
                    "unrecognized tag: <{}> takes a value, not child tags",
                    node.tag
                );
                self.v(c, m);
                false
            }
            None => true,
        }
    }

    /// The comma- or blank-separated numbers of `text`; a violation if one is not a number or
    /// (with `count`) their number differs.
    fn numbers(&mut self, node: &XmlNode, text: &str, count: Option<usize>) -> Option<Vec<f64>> {
        let mut v = Vec::new();
        for t in text
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
        {
            match t.parse::<f64>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => {
                    self.v(node, format!("invalid value: '{t}' is not a number"));
                    return None;
                }
            }
        }
        if let Some(n) = count {
            if v.len() != n {
                self.v(
                    node,
                    format!("invalid value: {} numbers given, {n} expected", v.len()),
                );
                return None;
            }
        }
        Some(v)
    }

    fn integers(&mut self, node: &XmlNode, text: &str) -> Option<Vec<i64>> {
        let mut v = Vec::new();
        for t in text
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
        {
            match t.parse::<i64>() {
                Ok(x) => v.push(x),
                _ => {
                    self.v(node, format!("invalid value: '{t}' is not an integer"));
                    return None;
                }
            }
        }
        Some(v)
    }

    /// One parameter tag of kind `p` (`FEFileSection::ReadParameter`).
    fn param(&mut self, node: &XmlNode, p: P) {
        match p {
            P::Real | P::Vec3 => {
                // A volatile parameter takes `lc`; a plain double no `type` (ReadParameter:
                // "make sure the type attribute is not defined").
                self.attrs(node, &["lc"], &[]);
                if let Some(lc) = node.attr("lc") {
                    self.lc_refs
                        .push((node.line, node.tag.clone(), lc.to_string()));
                }
            }
            _ => {
                self.attrs(node, &[], &[]);
            }
        }
        if !matches!(p, P::Points) && !self.leaf(node) {
            return;
        }
        let text = node.text.trim();
        match p {
            P::Real | P::FixedReal => {
                self.numbers(node, text, Some(1));
            }
            P::Vec3 => {
                self.numbers(node, text, Some(3));
            }
            P::Int => {
                if self.integers(node, text).map(|v| v.len()) != Some(1) {
                    self.v(node, "invalid value: one integer expected");
                }
            }
            P::Bool => {
                if !matches!(text, "0" | "1" | "true" | "false") {
                    self.v(node, format!("invalid value: '{text}', expected 0 or 1"));
                }
            }
            P::Enum(names) => {
                if !names.contains(&text) && text.parse::<i64>().is_err() {
                    self.v(
                        node,
                        format!(
                            "invalid value: '{text}', expected one of {}",
                            names.join(", ")
                        ),
                    );
                }
            }
            P::Ints(n) => {
                if self.integers(node, text).map(|v| v.len()) != Some(n) {
                    self.v(node, format!("invalid value: {n} integers expected"));
                }
            }
            P::Points => {
                if node.children.is_empty() {
                    self.v(
                        node,
                        "a load curve needs at least one point (FEBio reads the children as a \
                         list)",
                    );
                }
                for pt in &node.children {
                    self.attrs(pt, &[], &[]);
                    if self.leaf(pt) {
                        self.numbers(pt, &pt.text, Some(2));
                    }
                }
            }
        }
    }

    /// The children of a parameter container: parameters from `table`, properties handled by
    /// `props` (returns whether it took the tag), anything else unrecognized.
    fn params(
        &mut self,
        node: &XmlNode,
        table: &[(&str, P)],
        props: &mut dyn FnMut(&mut Self, &XmlNode) -> bool,
        owner: &str,
    ) {
        let mut seen = BTreeSet::new();
        for ch in &node.children {
            if !seen.insert(ch.tag.as_str()) && ch.tag != "solid" {
                self.v(ch, format!("<{}> is given twice in {owner}", ch.tag));
            }
            if let Some(&(_, p)) = table.iter().find(|(n, _)| *n == ch.tag) {
                self.param(ch, p);
            } else if !props(self, ch) {
                self.v(
                    ch,
                    format!("unrecognized tag: {owner} has no parameter <{}>", ch.tag),
                );
            }
        }
    }

    fn root(&mut self, root: &XmlNode) {
        if root.tag != "febio_spec" {
            self.v(root, "febio_spec tag was not found");
            return;
        }
        self.attrs(root, &[], &["version"]);
        match root.attr("version") {
            Some("4.0") | None => {}
            Some(o) => self.v(
                root,
                format!("invalid value for attribute \"version\": '{o}', this check is for 4.0"),
            ),
        }
        match root.children.first() {
            Some(m) if m.tag == "Module" => {}
            Some(m) => self.v(m, "First tag must be the Module section."),
            None => self.v(root, "no sections"),
        }
        for sec in &root.children {
            let t = sec.tag.as_str();
            if !KNOWN_SECTIONS.contains(&t) {
                self.v(sec, "unrecognized tag: not a section of FEBio 4.0 input");
                continue;
            }
            if !self.sections.insert(t.to_string())
                && matches!(
                    t,
                    "Module" | "Control" | "Material" | "Mesh" | "MeshDomains"
                )
            {
                self.v(sec, format!("the {t} section is given twice"));
            }
            // Sections read against the built mesh (FEBModel::BuildPart runs at the end of
            // MeshDomains): their references need MeshDomains before them.
            let needs = |s: &Self, x: &str| s.sections.contains(x);
            match t {
                "MeshDomains" => {
                    for x in ["Material", "Mesh"] {
                        if !needs(self, x) {
                            self.v(sec, format!("MeshDomains must come after {x}"));
                        }
                    }
                }
                "MeshData" | "Boundary" | "Loads" | "Output"
                    if !sec.children.is_empty() && !needs(self, "MeshDomains") =>
                {
                    self.v(
                        sec,
                        format!("{t} must appear after the MeshDomains section"),
                    );
                }
                _ => {}
            }
            match t {
                "Module" => {
                    self.attrs(sec, &[], &["type"]);
                    if let Some(ty) = sec.attr("type") {
                        if ty != "solid" {
                            self.outside(sec, &format!("module '{ty}'"));
                        }
                    }
                    self.leaf(sec);
                }
                "Globals" => self.globals(sec),
                "Control" => self.control(sec),
                "Material" => self.material_section(sec),
                "Mesh" => self.mesh(sec),
                "MeshDomains" => self.domains(sec),
                "MeshData" => self.mesh_data(sec),
                "Boundary" => self.boundary(sec),
                "Loads" => self.loads(sec),
                "LoadData" => self.load_data(sec),
                "Output" => self.output(sec),
                _ => self.outside(sec, &format!("the {t} section")),
            }
        }
        self.finish(root);
    }

    fn globals(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for g in &sec.children {
            if g.tag != "Constants" {
                self.outside(g, &format!("<{}> in Globals", g.tag));
                continue;
            }
            self.attrs(g, &[], &[]);
            for c in &g.children {
                self.attrs(c, &[], &[]);
                if self.leaf(c) {
                    self.numbers(c, &c.text, Some(1));
                }
            }
        }
    }

    fn control(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        self.params(
            sec,
            CONTROL,
            &mut |c, ch| match ch.tag.as_str() {
                "time_stepper" => {
                    c.attrs(ch, &["type"], &[]);
                    match ch.attr("type").unwrap_or("default") {
                        "default" => c.params(ch, TIME_STEPPER, &mut |_, _| false, "time_stepper"),
                        o => c.v(ch, format!("invalid value for attribute \"type\": '{o}'")),
                    }
                    true
                }
                "solver" => {
                    c.attrs(ch, &["type"], &[]);
                    match ch.attr("type").unwrap_or("solid") {
                        "solid" => c.params(
                            ch,
                            SOLID_SOLVER,
                            &mut |c, q| {
                                if q.tag != "qn_method" {
                                    return false;
                                }
                                c.attrs(q, &["type"], &[]);
                                match q.attr("type").unwrap_or("BFGS") {
                                    "BFGS" | "Broyden" => {
                                        c.params(q, QUASI_NEWTON, &mut |_, _| false, "qn_method")
                                    }
                                    "modified Newton" | "full Newton" => {
                                        c.params(q, &[], &mut |_, _| false, "qn_method")
                                    }
                                    o => c.outside(q, &format!("qn_method type '{o}'")),
                                }
                                true
                            },
                            "solver",
                        ),
                        o => c.outside(ch, &format!("solver type '{o}'")),
                    }
                    true
                }
                _ => false,
            },
            "Control",
        );
    }

    fn material_section(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        if sec.children.is_empty() {
            self.v(
                sec,
                "unrecognized tag: the Material section lists at least one material",
            );
        }
        for m in &sec.children {
            if m.tag != "material" {
                self.v(
                    m,
                    "unrecognized tag: the Material section lists <material>s",
                );
                continue;
            }
            self.attrs(m, &[], &["id", "name", "type"]);
            let expected = self.materials.len() + 1;
            match m.attr("id").map(|s| s.trim().parse::<usize>()) {
                Some(Ok(id)) if id == expected => {}
                Some(_) => self.v(
                    m,
                    format!("invalid value for attribute \"id\": materials are numbered 1, 2, ... in order, {expected} expected"),
                ),
                None => {}
            }
            let name = m.attr("name").unwrap_or("").to_string();
            let ty = m.attr("type").unwrap_or("").to_string();
            if self.materials.contains_key(&name) {
                self.v(
                    m,
                    format!(
                        "invalid value for attribute \"name\": material '{name}' is defined twice"
                    ),
                );
            }
            if m.attr("type").is_some() {
                self.material(m, &name, None);
            }
            self.materials.insert(name, ty);
        }
    }

    /// One material (or mixture constituent: `parent_uncoupled`), its parameters and
    /// properties; `name` is the top-level material's.
    fn material(&mut self, m: &XmlNode, name: &str, parent_uncoupled: Option<bool>) {
        let ty = m.attr("type").unwrap_or("");
        let Some(class) = material_class(ty) else {
            self.outside(m, &format!("material type '{ty}'"));
            return;
        };
        if parent_uncoupled == Some(true) && !class.uncoupled {
            self.v(
                m,
                format!(
                    "invalid value for attribute \"type\": an uncoupled solid mixture takes \
                     uncoupled materials, '{ty}' is not one"
                ),
            );
        }
        let mut table: Vec<(&str, P)> = vec![("density", P::Real)];
        if class.uncoupled {
            table.push(("k", P::Real));
            table.push((
                "pressure_model",
                P::Enum(&["default", "NIKE3D", "Abaqus", "Abaqus (GOH)"]),
            ));
        }
        table.extend(class.params.iter().map(|p| (*p, P::Real)));
        let mut fibre = false;
        let mut solids = 0;
        self.params(
            m,
            &table,
            &mut |c, ch| match ch.tag.as_str() {
                "fiber" if class.fiber != Fiber::None => {
                    fibre = true;
                    c.fiber(ch, class.fiber, name);
                    true
                }
                "mat_axis" if class.mat_axis => {
                    c.mat_axis(ch);
                    true
                }
                "solid" if class.mixture => {
                    solids += 1;
                    c.attrs(ch, &["name"], &["type"]);
                    if ch.attr("type").is_some() {
                        c.material(ch, name, Some(class.uncoupled));
                    }
                    true
                }
                _ => false,
            },
            &format!("material type '{ty}'"),
        );
        if matches!(class.fiber, Fiber::Required) && !fibre {
            self.v(
                m,
                format!("missing required property \"fiber\" of '{ty}' (FEBio: MissingProperty)"),
            );
        }
        if class.mixture && solids == 0 {
            self.v(
                m,
                format!("missing required property \"solid\" of '{ty}' (FEBio: MissingProperty)"),
            );
        }
    }

    /// A `fiber` (`FEVec3dValuator` property, or the mapped parameter of `Fiber::Param`).
    fn fiber(&mut self, f: &XmlNode, kind: Fiber, material: &str) {
        self.attrs(f, &["type"], &[]);
        let ty = match (f.attr("type"), kind) {
            (Some(t), _) => t,
            (None, Fiber::RequiredVector | Fiber::Param) => "vector",
            (None, _) => {
                self.v(
                    f,
                    "invalid value for attribute \"type\": the fiber property has no default type, \
                     give type (vector, map, local, angles, ...)",
                );
                return;
            }
        };
        // A leaf's value is the parameter of the same name as the type; or child tags.
        let single = |c: &mut Self, name: &str, count: usize| {
            if f.children.is_empty() {
                c.numbers(f, &f.text, Some(count));
            } else {
                for ch in &f.children {
                    if ch.tag == name {
                        c.attrs(ch, &[], &[]);
                        if c.leaf(ch) {
                            c.numbers(ch, &ch.text, Some(count));
                        }
                    } else {
                        c.v(
                            ch,
                            format!("unrecognized tag: fiber type has no parameter <{}>", ch.tag),
                        );
                    }
                }
            }
        };
        match ty {
            "vector" => single(self, "vector", 3),
            "local" => single(self, "local", 2),
            "angles" => self.params(
                f,
                &[("theta", P::Real), ("phi", P::Real)],
                &mut |_, _| false,
                "fiber type 'angles'",
            ),
            "map" => {
                if self.leaf(f) {
                    let name = f.text.trim();
                    if name.is_empty() {
                        self.v(f, "invalid value: a map fibre names its ElementData map");
                    } else {
                        self.map_refs
                            .push((f.line, f.tag.clone(), name.to_string()));
                    }
                }
            }
            "user" => {
                self.leaf(f);
                if kind != Fiber::Param {
                    self.user_fibres.insert(material.to_string());
                }
            }
            "math" | "spherical" | "cylindrical" => self.outside(f, &format!("fiber type '{ty}'")),
            o => self.v(
                f,
                format!("invalid value for attribute \"type\": '{o}' is not a fiber generator"),
            ),
        }
    }

    /// A `mat_axis` (`FEMat3dValuator`): `vector` (a, d), `angles` (theta, phi), `local`.
    fn mat_axis(&mut self, a: &XmlNode) {
        self.attrs(a, &["type"], &[]);
        match a.attr("type").unwrap_or("") {
            "vector" => self.params(
                a,
                &[("a", P::Vec3), ("d", P::Vec3)],
                &mut |_, _| false,
                "mat_axis type 'vector'",
            ),
            "angles" => self.params(
                a,
                &[("theta", P::Real), ("phi", P::Real)],
                &mut |_, _| false,
                "mat_axis type 'angles'",
            ),
            "local" => {
                if a.children.is_empty() {
                    if self.integers(a, &a.text).map(|v| v.len()) != Some(3) {
                        self.v(a, "invalid value: 3 local node numbers expected");
                    }
                } else {
                    self.params(a, &[("local", P::Ints(3))], &mut |_, _| false, "mat_axis");
                }
            }
            "" => self.v(a, "missing attribute \"type\""),
            o => self.outside(a, &format!("mat_axis type '{o}'")),
        }
    }

    fn mesh(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for ch in &sec.children {
            match ch.tag.as_str() {
                "Nodes" => {
                    self.attrs(ch, &["name"], &[]);
                    if ch.children.is_empty() {
                        self.v(ch, "a Nodes list needs at least one <node>");
                    }
                    for n in &ch.children {
                        if n.tag != "node" {
                            self.v(n, "unrecognized tag: Nodes lists <node>s");
                            continue;
                        }
                        self.attrs(n, &[], &["id"]);
                        if let Some(id) = n.attr("id").and_then(|s| s.trim().parse::<i64>().ok()) {
                            if id <= self.max_node_id {
                                self.v(
                                    n,
                                    "invalid value for attribute \"id\": node ids must increase",
                                );
                            }
                            self.max_node_id = self.max_node_id.max(id);
                            self.node_ids.insert(id);
                        } else if n.attr("id").is_some() {
                            self.v(n, "invalid value for attribute \"id\"");
                        }
                        if self.leaf(n) {
                            self.numbers(n, &n.text, Some(3));
                        }
                    }
                    if let Some(name) = ch.attr("name") {
                        if !self.node_sets.insert(name.to_string()) {
                            self.v(ch, format!("node set '{name}' is defined twice (a named Nodes list is a node set)"));
                        }
                    }
                }
                "Elements" => self.elements(ch),
                "NodeSet" => {
                    self.attrs(ch, &[], &["name"]);
                    let name = ch.attr("name").unwrap_or("").to_string();
                    if !self.node_sets.insert(name.clone()) {
                        self.v(
                            ch,
                            format!("node set '{name}' is defined twice (FEBio: RepeatedNodeSet)"),
                        );
                    }
                    if self.leaf(ch) {
                        for id in self.integers(ch, &ch.text).unwrap_or_default() {
                            if !self.node_ids.contains(&id) {
                                self.v(ch, format!("invalid value: node {id} is not defined"));
                                break;
                            }
                        }
                    }
                }
                "ElementSet" => {
                    self.attrs(ch, &[], &["name"]);
                    let name = ch.attr("name").unwrap_or("").to_string();
                    if self.element_sets.contains_key(&name) {
                        self.v(
                            ch,
                            format!("element set '{name}' is defined twice (FEBio: RepeatedElementSet; a part is an element set of its name)"),
                        );
                    }
                    if self.leaf(ch) {
                        let ids = self.integers(ch, &ch.text).unwrap_or_default();
                        if ids.is_empty() {
                            self.v(ch, "unrecognized tag: an ElementSet cannot be empty");
                        }
                        if let Some(id) = ids.iter().find(|i| !self.element_ids.contains(i)) {
                            let m = format!("invalid value: element {id} is not defined");
                            self.v(ch, m);
                        }
                        self.element_sets.entry(name).or_insert(ids.len());
                    }
                }
                "Surface" | "Edge" => {
                    self.attrs(ch, &[], &["name"]);
                    let name = ch.attr("name").unwrap_or("").to_string();
                    let (facets, fresh): (&[(&str, usize)], bool) = if ch.tag == "Surface" {
                        (SURFACE_FACETS, self.surfaces.insert(name.clone()))
                    } else {
                        (EDGE_FACETS, self.edges.insert(name.clone()))
                    };
                    if !fresh {
                        self.v(ch, format!("{} '{name}' is defined twice", ch.tag));
                    }
                    for f in &ch.children {
                        match facets.iter().find(|(t, _)| *t == f.tag) {
                            Some(&(_, count)) => {
                                self.attrs(f, &[], &["id"]);
                                if self.leaf(f) {
                                    let ids = self.integers(f, &f.text).unwrap_or_default();
                                    if ids.len() != count {
                                        self.v(
                                            f,
                                            format!("invalid value: {count} node numbers expected"),
                                        );
                                    } else if let Some(id) =
                                        ids.iter().find(|i| !self.node_ids.contains(i))
                                    {
                                        let m = format!("invalid value: node {id} is not defined");
                                        self.v(f, m);
                                    }
                                }
                            }
                            None => self.v(f, format!("unrecognized tag in {}", ch.tag)),
                        }
                    }
                }
                "PartList" | "SurfacePair" | "DiscreteSet" => {
                    self.outside(ch, &format!("<{}>", ch.tag))
                }
                _ => self.v(ch, "unrecognized tag in Mesh"),
            }
        }
    }

    fn elements(&mut self, ch: &XmlNode) {
        self.attrs(ch, &[], &["type", "name"]);
        let nodes = match ch.attr("type") {
            Some("tet4") => 4,
            Some("hex8") => 8,
            Some(o) => {
                self.outside(ch, &format!("element type '{o}'"));
                return;
            }
            None => return,
        };
        let name = ch.attr("name").unwrap_or("").to_string();
        if self.parts.contains_key(&name) {
            self.v(ch, format!("Duplicate part name found : {name}"));
        }
        if ch.children.is_empty() {
            self.v(
                ch,
                "a part needs at least one <elem> (FEBio reads the next tag as one)",
            );
        }
        let mut max_id = i64::MIN;
        for e in &ch.children {
            if e.tag != "elem" {
                self.v(e, "unrecognized tag: Elements lists <elem>s");
                continue;
            }
            self.attrs(e, &[], &["id"]);
            if let Some(id) = e.attr("id").and_then(|s| s.trim().parse::<i64>().ok()) {
                if id <= max_id {
                    self.v(
                        e,
                        "invalid value for attribute \"id\": element ids must increase",
                    );
                }
                max_id = id;
                if !self.element_ids.insert(id) {
                    self.v(
                        e,
                        format!(
                            "invalid value for attribute \"id\": element {id} is defined twice"
                        ),
                    );
                }
            }
            if self.leaf(e) {
                let ids = self.integers(e, &e.text).unwrap_or_default();
                if ids.len() != nodes {
                    self.v(
                        e,
                        format!(
                            "invalid value: {nodes} node numbers expected, {} given",
                            ids.len()
                        ),
                    );
                } else if let Some(id) = ids.iter().find(|i| !self.node_ids.contains(i)) {
                    let m = format!("invalid value: node {id} is not defined");
                    self.v(e, m);
                }
            }
        }
        // A named part is an element set of its name (FEBioMeshSection4::ParseElementSection).
        if self.element_sets.contains_key(&name) {
            self.v(
                ch,
                format!(
                    "element set '{name}' is defined twice (a part is an element set of its name)"
                ),
            );
        }
        self.element_sets.insert(name.clone(), ch.children.len());
        self.parts.insert(
            name,
            Part {
                elements: ch.children.len(),
                line: ch.line,
                material: None,
            },
        );
    }

    fn domains(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for d in &sec.children {
            if d.tag != "SolidDomain" {
                if matches!(d.tag.as_str(), "ShellDomain" | "BeamDomain") {
                    self.outside(d, &format!("<{}>", d.tag));
                } else {
                    self.v(d, "unrecognized tag in MeshDomains");
                }
                continue;
            }
            self.attrs(d, &["elem_type", "type"], &["name", "mat"]);
            for a in ["elem_type", "type"] {
                if d.attr(a).is_some() {
                    self.outside(d, &format!("SolidDomain attribute \"{a}\""));
                }
            }
            if !d.children.is_empty() {
                self.outside(d, "a SolidDomain's parameters");
            }
            let (Some(name), Some(mat)) = (d.attr("name"), d.attr("mat")) else {
                continue;
            };
            if !self.materials.contains_key(mat) {
                self.v(
                    d,
                    format!("invalid value for attribute \"mat\": no material '{mat}'"),
                );
            }
            match self.parts.get_mut(name) {
                Some(p) if p.material.is_some() => {
                    let m = format!("part '{name}' is given two domains");
                    self.v(d, m);
                }
                Some(p) => p.material = Some(mat.to_string()),
                None => self.v(
                    d,
                    format!("invalid value for attribute \"name\": no Elements part '{name}'"),
                ),
            }
        }
    }

    fn mesh_data(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for d in &sec.children {
            match d.tag.as_str() {
                "ElementData" => self.element_data(d),
                "NodeData" | "SurfaceData" => self.outside(d, &format!("<{}>", d.tag)),
                _ => self.v(d, "unrecognized tag in MeshData"),
            }
        }
    }

    fn element_data(&mut self, d: &XmlNode) {
        // The only attributes ParseElementData takes.
        self.attrs(d, &["type", "name", "data_type", "format"], &["elem_set"]);
        let Some(set) = d.attr("elem_set") else {
            return;
        };
        let Some(&count) = self.element_sets.get(set) else {
            self.v(
                d,
                format!("invalid value for attribute \"elem_set\": no element set or part '{set}'"),
            );
            return;
        };
        match d.attr("type") {
            None => {
                let Some(name) = d.attr("name") else {
                    self.v(
                        d,
                        "missing attribute \"name\" (a map without a generator type is named)",
                    );
                    return;
                };
                let data_type = d.attr("data_type").unwrap_or("scalar");
                let size = match data_type {
                    "scalar" => 1,
                    "vec2" => 2,
                    "vec3" => 3,
                    "mat3" => 9,
                    "mat3s" => 6,
                    o => {
                        self.v(
                            d,
                            format!("invalid value for attribute \"data_type\": '{o}'"),
                        );
                        return;
                    }
                };
                match d.attr("format") {
                    None | Some("ITEM") | Some("MAT_POINTS") => {}
                    Some(o) => self.v(d, format!("invalid value for attribute \"format\": '{o}'")),
                }
                let given = self.data_values(d, count, size);
                if given != count {
                    self.v(
                        d,
                        format!(
                            "map '{name}' gives {given} values for the {count} elements of '{set}' \
                             (FEBio: MeshDataError)"
                        ),
                    );
                }
                if let Some(old) = self.maps.insert(name.to_string(), data_type.to_string()) {
                    if old != data_type {
                        self.v(d, format!("map '{name}' was defined as {old}"));
                    }
                }
            }
            Some("fiber") => {
                // ParseMaterialFibers: the domain of the set's name, its material's `fiber`.
                let material = match self.parts.get(set) {
                    Some(p) => p.material.clone(),
                    None => {
                        self.v(
                            d,
                            format!(
                                "invalid value for attribute \"elem_set\": type=\"fiber\" needs \
                                 the name of a part (domain), '{set}' is not one"
                            ),
                        );
                        return;
                    }
                };
                let ty = material
                    .as_ref()
                    .and_then(|m| self.materials.get(m))
                    .cloned()
                    .unwrap_or_default();
                let property = material_class(&ty)
                    .map(|c| {
                        matches!(
                            c.fiber,
                            Fiber::Required | Fiber::RequiredVector | Fiber::Optional
                        )
                    })
                    .unwrap_or(false);
                if !property {
                    self.v(
                        d,
                        format!(
                            "invalid value for attribute \"type\": the material of part '{set}' \
                             ('{ty}') has no fiber property"
                        ),
                    );
                }
                self.data_values(d, count, 3);
                self.part_fibres.insert(set.to_string());
            }
            Some(t @ ("mat_axis" | "shell thickness" | "const")) => {
                self.outside(d, &format!("ElementData type '{t}'"))
            }
            Some(t) => self.v(
                d,
                format!(
                    "invalid value for attribute \"type\": '{t}' is not a data generator (FEBio 4 \
                     reads `type` as one; a map's kind is data_type, e.g. data_type=\"{t}\")"
                ),
            ),
        }
    }

    /// The `<e lid>` values of an ElementData over a set of `count` elements, `size` numbers
    /// each; returns how many were given.
    fn data_values(&mut self, d: &XmlNode, count: usize, size: usize) -> usize {
        let mut seen = BTreeSet::new();
        for e in &d.children {
            if e.tag != "e" {
                self.v(e, "unrecognized tag: ElementData lists <e lid=\"n\">");
                continue;
            }
            self.attrs(e, &[], &["lid"]);
            match e.attr("lid").map(|s| s.trim().parse::<usize>()) {
                // (The first guard records the lid.)
                Some(Ok(lid)) if (1..=count).contains(&lid) && !seen.insert(lid) => {
                    self.v(e, format!("lid {lid} is given twice"))
                }
                Some(Ok(lid)) if (1..=count).contains(&lid) => {}
                Some(_) => self.v(
                    e,
                    format!("invalid value for attribute \"lid\": the set has {count} elements"),
                ),
                None => {}
            }
            if self.leaf(e) {
                self.numbers(e, &e.text, Some(size));
            }
        }
        d.children.len()
    }

    /// A `node_set` attribute as `FEModelBuilder::FindNodeSet` resolves it.
    fn node_set_ref(&mut self, node: &XmlNode, attr: &str) {
        let Some(name) = node.attr(attr) else {
            return;
        };
        let found = if let Some(s) = name.strip_prefix("@surface:") {
            self.surfaces.contains(s)
        } else if let Some(s) = name.strip_prefix("@edge:") {
            self.edges.contains(s)
        } else if let Some(s) = name.strip_prefix("@elem_set:") {
            self.element_sets.contains_key(s)
        } else {
            self.node_sets.contains(name)
        };
        if !found {
            self.v(
                node,
                format!("invalid value for attribute \"{attr}\": no node set '{name}'"),
            );
        }
    }

    fn boundary(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for bc in &sec.children {
            if bc.tag != "bc" {
                self.v(bc, "unrecognized tag in Boundary");
                continue;
            }
            self.attrs(bc, &["name"], &["type", "node_set"]);
            self.node_set_ref(bc, "node_set");
            match bc.attr("type").unwrap_or("") {
                "zero displacement" => self.params(
                    bc,
                    &[("x_dof", P::Bool), ("y_dof", P::Bool), ("z_dof", P::Bool)],
                    &mut |_, _| false,
                    "zero displacement",
                ),
                "prescribed displacement" => self.params(
                    bc,
                    &[
                        ("dof", P::Enum(&["x", "y", "z"])),
                        ("value", P::Real),
                        ("relative", P::Bool),
                    ],
                    &mut |_, _| false,
                    "prescribed displacement",
                ),
                "" => {}
                o => self.outside(bc, &format!("boundary condition type '{o}'")),
            }
        }
    }

    fn loads(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for l in &sec.children {
            if l.tag != "nodal_load" {
                if matches!(l.tag.as_str(), "surface_load" | "edge_load" | "body_load") {
                    self.outside(l, &format!("<{}>", l.tag));
                } else {
                    self.v(l, "unrecognized tag in Loads");
                }
                continue;
            }
            self.attrs(l, &["name"], &["type", "node_set"]);
            self.node_set_ref(l, "node_set");
            match l.attr("type").unwrap_or("") {
                "nodal_force" => self.params(
                    l,
                    &[
                        ("value", P::Vec3),
                        ("relative", P::Bool),
                        ("shell_bottom", P::Bool),
                    ],
                    &mut |_, _| false,
                    "nodal_force",
                ),
                "" => {}
                o => self.outside(l, &format!("nodal load type '{o}'")),
            }
        }
    }

    fn load_data(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        if sec.children.is_empty() {
            self.v(
                sec,
                "unrecognized tag: an empty LoadData section (FEBio reads the next tag as a \
                 load_controller); leave the section out",
            );
        }
        for lc in &sec.children {
            if lc.tag != "load_controller" {
                self.v(lc, "unrecognized tag in LoadData");
                continue;
            }
            self.attrs(lc, &["name"], &["id", "type"]);
            let expected = self.load_controllers + 1;
            if let Some(id) = lc.attr("id") {
                if id.trim().parse::<usize>().ok() != Some(expected) {
                    self.v(
                        lc,
                        format!("invalid value for attribute \"id\": load controllers are numbered 1, 2, ... in order, {expected} expected"),
                    );
                }
            }
            self.load_controllers += 1;
            match lc.attr("type").unwrap_or("") {
                "loadcurve" => self.params(lc, LOAD_CURVE, &mut |_, _| false, "loadcurve"),
                "" => {}
                o => self.outside(lc, &format!("load controller type '{o}'")),
            }
            if !lc.children.iter().any(|c| c.tag == "points")
                && lc.attr("type") == Some("loadcurve")
            {
                self.v(lc, "a loadcurve needs <points>");
            }
        }
    }

    fn output(&mut self, sec: &XmlNode) {
        self.attrs(sec, &[], &[]);
        for o in &sec.children {
            match o.tag.as_str() {
                "logfile" => {
                    self.attrs(o, &["file"], &[]);
                    for d in &o.children {
                        let (vars, set_attr, known): (&[&str], &str, bool) = match d.tag.as_str() {
                            "node_data" => (NODE_VARIABLES, "node_set", true),
                            "element_data" => (ELEMENT_VARIABLES, "elem_set", true),
                            _ => (&[], "", false),
                        };
                        if !known {
                            self.outside(d, &format!("logfile <{}>", d.tag));
                            continue;
                        }
                        self.attrs(
                            d,
                            &["name", "file", "delim", "format", "comments", set_attr],
                            &["data"],
                        );
                        if let Some(data) = d.attr("data") {
                            for var in data.split(';').map(str::trim) {
                                if !vars.contains(&var) {
                                    self.outside(d, &format!("logfile variable '{var}'"));
                                }
                            }
                        }
                        if let Some(set) = d.attr(set_attr) {
                            // FEMesh::FindNodeSet / FindElementSet (no @ forms here).
                            let found = if set_attr == "node_set" {
                                self.node_sets.contains(set)
                            } else {
                                self.element_sets.contains_key(set)
                            };
                            if !found {
                                self.v(
                                    d,
                                    format!("invalid value for attribute \"{set_attr}\": no set '{set}'"),
                                );
                            }
                        } else if !d.text.trim().is_empty() {
                            self.outside(d, "an item list in a logfile entry");
                        }
                        if !d.children.is_empty() {
                            self.v(d, "unrecognized tag: a logfile entry has no child tags");
                        }
                    }
                }
                "plotfile" => {
                    self.attrs(o, &["type", "file"], &[]);
                    if let Some(t) = o.attr("type") {
                        if t != "febio" && t != "vtk" {
                            self.v(o, format!("invalid value for attribute \"type\": '{t}'"));
                        }
                    }
                    for v in &o.children {
                        match v.tag.as_str() {
                            "var" => {
                                self.attrs(v, &["surface", "elem_set"], &["type"]);
                                if let Some(s) = v.attr("surface") {
                                    if !self.surfaces.contains(s) {
                                        self.v(v, format!("invalid value for attribute \"surface\": no surface '{s}'"));
                                    }
                                }
                                if let Some(s) = v.attr("elem_set") {
                                    if !self.element_sets.contains_key(s) {
                                        self.v(v, format!("invalid value for attribute \"elem_set\": no element set '{s}'"));
                                    }
                                }
                            }
                            "compression" => self.param(v, P::Int),
                            _ => self.v(v, "unrecognized tag in plotfile"),
                        }
                    }
                }
                _ => self.v(o, "unrecognized tag in Output"),
            }
        }
    }

    /// References FEBio resolves when the model initialises.
    fn finish(&mut self, root: &XmlNode) {
        for (line, tag, lc) in std::mem::take(&mut self.lc_refs) {
            let ok = lc
                .trim()
                .parse::<usize>()
                .is_ok_and(|k| (1..=self.load_controllers).contains(&k));
            if !ok {
                self.out.push(Violation {
                    file: self.file.into(),
                    line,
                    tag,
                    message: format!(
                        "invalid value for attribute \"lc\": load controller {lc} is not defined \
                         ({} in LoadData)",
                        self.load_controllers
                    ),
                });
            }
        }
        for (line, tag, name) in std::mem::take(&mut self.map_refs) {
            let message = match self.maps.get(&name).map(String::as_str) {
                Some("vec3") => continue,
                Some(t) => format!("mapped data '{name}' is {t}, a fibre needs vec3"),
                None => format!("mapped data '{name}' is not defined in MeshData"),
            };
            self.out.push(Violation {
                file: self.file.into(),
                line,
                tag,
                message,
            });
        }
        let parts: Vec<(String, usize, Option<String>)> = self
            .parts
            .iter()
            .map(|(n, p)| (n.clone(), p.line, p.material.clone()))
            .collect();
        for (name, line, material) in parts {
            let message = match &material {
                None => format!("part '{name}' has no SolidDomain (FEBio builds only the domains)"),
                Some(m) if self.user_fibres.contains(m) && !self.part_fibres.contains(&name) => {
                    format!(
                        "part '{name}' has material '{m}' with fiber type user but no \
                         <ElementData type=\"fiber\" elem_set=\"{name}\">"
                    )
                }
                _ => continue,
            };
            self.out.push(Violation {
                file: self.file.into(),
                line,
                tag: "Elements".into(),
                message,
            });
        }
        if !self.sections.contains("Mesh") || self.parts.values().all(|p| p.elements == 0) {
            self.v(root, "the file defines no elements");
        }
    }
}
