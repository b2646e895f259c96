//! Writers: FEBio 4.0 `.feb` from a [`Model`] (read back by `feb::parse_feb` to the same answer)
//! and VTK XML unstructured grids (`.vtu`, ASCII) of a solved step with displacement, Cauchy
//! stress, J and fibre direction (§4.3.3).
//!
//! In the `.feb` output every boundary condition and load gets its own node set, and every
//! material that carries fibres gets an element set and a `vec3` ElementData fibre map
//! (`<ElementData name="fibre_mK" elem_set="@fibres_mK" data_type="vec3">`, read by
//! `<fiber type="map">fibre_mK</fiber>`), so per-element fibre directions survive the round trip.
//! Numbers are written in Rust's shortest round-trip form, so reading the file back reproduces
//! every value exactly. `max_iter` and `polish_iter` are fascicle settings with no FEBio
//! equivalent and are not written.
//!
//! The file is FEBio 4 input as FEBio's own reader (FEBioXML) takes it, which
//! `feb::schema::check` verifies: `type` on ElementData names a generator there, so the map's
//! kind is `data_type`; sections FEBio cannot read empty (`LoadData` without curves, an
//! `Elements` part without elements, an empty `ElementSet`) are left out; MeshData follows
//! MeshDomains; and no two node sets or element sets share a name (a part is an element set of
//! its name, a named `Nodes` list a node set).
use super::feb::{LogRequest, LogTarget};
use super::material::{
    ActiveShape, CoupledMaterial, DevMaterial, FiberExpLinear, Material, PrescribedActive,
};
use super::model::{ElementKind, Extend, Interpolation, Model, Param, Strategy};
use super::solver::StepResult;
use std::collections::BTreeMap;
use std::fmt::Write;

fn num(x: f64) -> String {
    format!("{x:?}")
}

fn param_tag(tag: &str, p: &Param) -> String {
    match p.curve {
        Some(c) => format!("<{tag} lc=\"{}\">{}</{tag}>", c + 1, num(p.value)),
        None => format!("<{tag}>{}</{tag}>", num(p.value)),
    }
}

fn has_fibre(m: &Material) -> bool {
    let directed = |a: &PrescribedActive| a.shape != ActiveShape::Isotropic;
    match m {
        Material::Uncoupled { parts, .. } => parts.iter().any(|p| match p {
            DevMaterial::MooneyRivlin { .. }
            | DevMaterial::VerondaWestmann { .. }
            | DevMaterial::Ogden(_) => false,
            DevMaterial::PrescribedActive(a) => directed(a),
            _ => true,
        }),
        Material::Coupled { parts } => parts.iter().any(|p| match p {
            CoupledMaterial::FiberExpPow { .. } | CoupledMaterial::FiberExpLinear(_) => true,
            CoupledMaterial::PrescribedActive(a) => directed(a),
            _ => false,
        }),
    }
}

/// A prescribed active contraction as FEBio input can give it with a fibre map: uniaxial as the
/// fiber variant, trans iso as isotropic `T0` plus fiber `−T0` (`b − N⊗N`).
fn writable_active(a: &PrescribedActive) -> Vec<PrescribedActive> {
    match a.shape {
        ActiveShape::TransIso => vec![
            PrescribedActive {
                shape: ActiveShape::Isotropic,
                t0: a.t0,
            },
            PrescribedActive {
                shape: ActiveShape::Uniaxial,
                t0: Param {
                    value: -a.t0.value,
                    curve: a.t0.curve,
                },
            },
        ],
        _ => vec![a.clone()],
    }
}

/// Writes a prescribed active contraction's parameters; returns its FEBio type name, with the
/// "uncoupled " prefix for the constituent of an uncoupled material.
fn active_part(
    s: &mut String,
    a: &PrescribedActive,
    uncoupled: bool,
    fibre: &str,
    indent: &str,
) -> &'static str {
    let _ = writeln!(s, "{indent}{}", param_tag("T0", &a.t0));
    if a.shape != ActiveShape::Isotropic {
        let _ = writeln!(s, "{indent}{fibre}");
    }
    match (a.shape, uncoupled) {
        (ActiveShape::Isotropic, false) => "prescribed isotropic active contraction",
        (ActiveShape::Isotropic, true) => "uncoupled prescribed isotropic active contraction",
        (_, false) => "prescribed fiber active contraction",
        (_, true) => "uncoupled prescribed fiber active contraction",
    }
}

fn dev_part(s: &mut String, p: &DevMaterial, fibre: &str, indent: &str) -> &'static str {
    match p {
        DevMaterial::Muscle(m) => {
            for (k, v) in [
                ("g1", m.g1),
                ("g2", m.g2),
                ("g3", m.g3),
                ("p1", m.p1),
                ("p2", m.p2),
                ("Lofl", m.lofl),
                ("smax", m.smax),
                ("lam_max", m.lam_max),
            ] {
                let _ = writeln!(s, "{indent}<{k}>{}</{k}>", num(v));
            }
            let _ = writeln!(s, "{indent}{}", param_tag("activation", &m.activation));
            let _ = writeln!(s, "{indent}{fibre}");
            "muscle material"
        }
        DevMaterial::MooneyRivlin { c1, c2 } => {
            let _ = writeln!(
                s,
                "{indent}<c1>{}</c1>\n{indent}<c2>{}</c2>",
                num(*c1),
                num(*c2)
            );
            "Mooney-Rivlin"
        }
        DevMaterial::FiberExpPow(f) => {
            let _ = writeln!(
                s,
                "{indent}<alpha>{}</alpha>\n{indent}<beta>{}</beta>\n{indent}<ksi>{}</ksi>\n{indent}{fibre}",
                num(f.alpha),
                num(f.beta),
                num(f.ksi)
            );
            "fiber-exp-pow-uncoupled"
        }
        DevMaterial::FiberExpLinear(f) => {
            fiber_exp_linear(s, f, fibre, indent);
            "uncoupled fiber-exp-linear"
        }
        DevMaterial::VerondaWestmann { c1, c2 } => {
            let _ = writeln!(
                s,
                "{indent}<c1>{}</c1>\n{indent}<c2>{}</c2>",
                num(*c1),
                num(*c2)
            );
            "Veronda-Westmann"
        }
        DevMaterial::Ogden(o) => {
            for (k, (c, m)) in o.terms.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "{indent}<c{0}>{1}</c{0}>\n{indent}<m{0}>{2}</m{0}>",
                    k + 1,
                    num(*c),
                    num(*m)
                );
            }
            "Ogden"
        }
        DevMaterial::PrescribedActive(a) => active_part(s, a, true, fibre, indent),
    }
}

fn fiber_exp_linear(s: &mut String, f: &FiberExpLinear, fibre: &str, indent: &str) {
    let _ = writeln!(
        s,
        "{indent}<c3>{}</c3>\n{indent}<c4>{}</c4>\n{indent}<c5>{}</c5>\n{indent}<lambda>{}</lambda>\n{indent}{fibre}",
        num(f.c3),
        num(f.c4),
        num(f.c5),
        num(f.lam1)
    );
}

/// Young's modulus and Poisson's ratio of the Lamé constants.
fn young_poisson(mu: f64, lambda: f64) -> (f64, f64) {
    (
        mu * (3.0 * lambda + 2.0 * mu) / (lambda + mu),
        lambda / (2.0 * (lambda + mu)),
    )
}

fn coupled_part(s: &mut String, p: &CoupledMaterial, fibre: &str, indent: &str) -> &'static str {
    match p {
        CoupledMaterial::NeoHookean { mu, lambda } => {
            let (e, v) = young_poisson(*mu, *lambda);
            let _ = writeln!(s, "{indent}<E>{}</E>\n{indent}<v>{}</v>", num(e), num(v));
            "neo-Hookean"
        }
        CoupledMaterial::StVenantKirchhoff { mu, lambda } => {
            let (e, v) = young_poisson(*mu, *lambda);
            let _ = writeln!(s, "{indent}<E>{}</E>\n{indent}<v>{}</v>", num(e), num(v));
            "isotropic elastic"
        }
        CoupledMaterial::FiberExpLinear(f) => {
            fiber_exp_linear(s, f, fibre, indent);
            "fiber-exp-linear"
        }
        CoupledMaterial::PrescribedActive(a) => active_part(s, a, false, fibre, indent),
        CoupledMaterial::FiberExpPow { fiber, lam0 } => {
            let _ = writeln!(
                s,
                "{indent}<alpha>{}</alpha>\n{indent}<beta>{}</beta>\n{indent}<ksi>{}</ksi>\n{indent}<lam0>{}</lam0>\n{indent}{fibre}",
                num(fiber.alpha),
                num(fiber.beta),
                num(fiber.ksi),
                num(*lam0)
            );
            "fiber-exp-pow"
        }
    }
}

fn material_xml(id: usize, name: &str, m: &Material, fibre: &str) -> String {
    let mut body = String::new();
    let m = &match m {
        Material::Uncoupled { k, parts } => Material::Uncoupled {
            k: *k,
            parts: parts
                .iter()
                .flat_map(|p| match p {
                    DevMaterial::PrescribedActive(a) => writable_active(a)
                        .into_iter()
                        .map(DevMaterial::PrescribedActive)
                        .collect(),
                    _ => vec![p.clone()],
                })
                .collect(),
        },
        Material::Coupled { parts } => Material::Coupled {
            parts: parts
                .iter()
                .flat_map(|p| match p {
                    CoupledMaterial::PrescribedActive(a) => writable_active(a)
                        .into_iter()
                        .map(CoupledMaterial::PrescribedActive)
                        .collect(),
                    _ => vec![p.clone()],
                })
                .collect(),
        },
    };
    let ty = match m {
        Material::Uncoupled { k, parts } => {
            let _ = writeln!(body, "\t\t\t<k>{}</k>", num(*k));
            if parts.len() == 1 {
                dev_part(&mut body, &parts[0], fibre, "\t\t\t")
            } else {
                for p in parts {
                    let mut inner = String::new();
                    let t = dev_part(&mut inner, p, fibre, "\t\t\t\t");
                    let _ = write!(body, "\t\t\t<solid type=\"{t}\">\n{inner}\t\t\t</solid>\n");
                }
                "uncoupled solid mixture"
            }
        }
        Material::Coupled { parts } => {
            if parts.len() == 1 {
                coupled_part(&mut body, &parts[0], fibre, "\t\t\t")
            } else {
                for p in parts {
                    let mut inner = String::new();
                    let t = coupled_part(&mut inner, p, fibre, "\t\t\t\t");
                    let _ = write!(body, "\t\t\t<solid type=\"{t}\">\n{inner}\t\t\t</solid>\n");
                }
                "solid mixture"
            }
        }
    };
    format!(
        "\t\t<material id=\"{}\" name=\"{}\" type=\"{ty}\">\n{body}\t\t</material>\n",
        id + 1,
        xml_escape(name)
    )
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn id_list(items: &[usize]) -> String {
    items
        .iter()
        .map(|i| (i + 1).to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// The name for a set the writer makes, `base` with `items`, among the sets `written` so far:
/// `base` itself, unless a set of that name with other items is written (then `base_2`,
/// `base_3`, ...); and whether it is still to be written (not when the very set is, as in a model
/// read back from a written file).
fn set_name(
    base: String,
    items: &[usize],
    written: &mut BTreeMap<String, Vec<usize>>,
) -> (String, bool) {
    let mut name = base.clone();
    let mut k = 1;
    loop {
        match written.get(&name) {
            Some(w) if w[..] == *items => return (name, false),
            Some(_) => {
                k += 1;
                name = format!("{base}_{k}");
            }
            None => {
                written.insert(name.clone(), items.to_vec());
                return (name, true);
            }
        }
    }
}

/// The `<time_stepper>` element of a model that uses FEBio's automatic stepping, nothing for one
/// that steps by exactly `step_size` (FEBio's rule for a file without one).
fn time_stepper_xml(c: &crate::fem::Control) -> String {
    if !c.time_stepper {
        return String::new();
    }
    // FEBio has no robust path: a robust-path model asks FEBio for its defaults.
    let q = c.algorithm.quasi_newton();
    format!(
        "\t\t<time_stepper type=\"default\">\n\t\t\t<max_retries>{}</max_retries>\n\t\t\t<opt_iter>{}</opt_iter>\n\t\t\t<dtmin>{}</dtmin>\n\t\t\t{}\n\t\t\t<aggressiveness>{}</aggressiveness>\n\t\t\t<cutback>{}</cutback>\n\t\t\t<dtforce>{}</dtforce>\n\t\t</time_stepper>\n",
        c.max_retries,
        c.opt_iter,
        num(c.dtmin),
        param_tag("dtmax", &Param { value: c.dtmax, curve: c.dtmax_curve }),
        q.aggressiveness,
        num(c.cutback),
        u8::from(q.dtforce),
    )
}

/// FEBio's nonlinear-solver settings inside `<solver>`: line search, reformations, `qn_method`.
fn quasi_newton_xml(c: &crate::fem::Control) -> String {
    // FEBio has no robust path: a robust-path model asks FEBio for its defaults.
    let q = c.algorithm.quasi_newton();
    let mut s = format!(
        "\t\t\t<lsmin>{}</lsmin>\n\t\t\t<lsiter>{}</lsiter>\n\t\t\t<max_refs>{}</max_refs>\n\t\t\t<diverge_reform>{}</diverge_reform>\n\t\t\t<reform_each_time_step>{}</reform_each_time_step>\n",
        num(q.lsmin),
        q.lsiter,
        q.max_refs,
        u8::from(q.diverge_reform),
        u8::from(q.reform_each_time_step),
    );
    if q.max_residual > 0.0 {
        let _ = writeln!(
            s,
            "\t\t\t<max_residual>{}</max_residual>",
            num(q.max_residual)
        );
    }
    match q.strategy {
        Strategy::Bfgs => {
            let _ = write!(
                s,
                "\t\t\t<qn_method type=\"BFGS\">\n\t\t\t\t<max_ups>{}</max_ups>\n\t\t\t\t<max_buffer_size>{}</max_buffer_size>\n\t\t\t\t<cycle_buffer>{}</cycle_buffer>\n\t\t\t\t<cmax>{}</cmax>\n\t\t\t</qn_method>\n",
                q.max_ups,
                q.max_buffer_size,
                u8::from(q.cycle_buffer),
                num(q.cmax),
            );
        }
        Strategy::FullNewton => s.push_str("\t\t\t<qn_method type=\"full Newton\"/>\n"),
        Strategy::ModifiedNewton => s.push_str("\t\t\t<qn_method type=\"modified Newton\"/>\n"),
    }
    s
}

/// The model (and optional logfile requests) as FEBio 4.0 input.
pub fn write_feb(model: &Model, logs: &[LogRequest]) -> String {
    let c = &model.control;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<!-- written by fascicle -->\n<febio_spec version=\"4.0\">\n\t<Module type=\"solid\"/>\n");
    let _ = write!(
        s,
        "\t<Control>\n\t\t<analysis>STATIC</analysis>\n\t\t<time_steps>{}</time_steps>\n\t\t<step_size>{}</step_size>\n{}\t\t<solver type=\"solid\">\n\t\t\t<dtol>{}</dtol>\n\t\t\t<etol>{}</etol>\n\t\t\t<rtol>{}</rtol>\n\t\t\t<lstol>{}</lstol>\n\t\t\t<min_residual>{}</min_residual>\n{}\t\t</solver>\n\t</Control>\n",
        c.time_steps,
        num(c.step_size),
        time_stepper_xml(c),
        num(c.dtol),
        num(c.etol),
        num(c.rtol),
        num(c.lstol),
        num(c.min_residual),
        quasi_newton_xml(c)
    );
    s.push_str("\t<Material>\n");
    for (k, m) in model.materials.iter().enumerate() {
        let name = model
            .material_names
            .get(k)
            .cloned()
            .unwrap_or_else(|| format!("material{}", k + 1));
        let fibre = format!("<fiber type=\"map\">fibre_m{}</fiber>", k + 1);
        s.push_str(&material_xml(k, &name, m, &fibre));
    }
    // Logfile sets the model does not hold as sets (a named node list, a surface's nodes, an
    // element set made of parts) are written as sets of their own, so that FEBio, which looks
    // logfile sets up by name, finds them.
    let mut log_node_sets: BTreeMap<&str, &[usize]> = BTreeMap::new();
    let mut log_element_sets: BTreeMap<&str, &[usize]> = BTreeMap::new();
    for l in logs {
        let Some(name) = l.set.as_deref() else {
            continue;
        };
        match l.target {
            LogTarget::Node if !model.node_sets.contains_key(name) => {
                log_node_sets.entry(name).or_insert(&l.items);
            }
            LogTarget::Element
                if !model.element_sets.contains_key(name)
                    && model.part_elements(name).is_none_or(|e| e.is_empty()) =>
            {
                log_element_sets.entry(name).or_insert(&l.items);
            }
            _ => {}
        }
    }
    // FEBio makes a named node list a node set: name it only where no node set has the name.
    if model.node_sets.contains_key("nodes") || log_node_sets.contains_key("nodes") {
        s.push_str("\t</Material>\n\t<Mesh>\n\t\t<Nodes>\n");
    } else {
        s.push_str("\t</Material>\n\t<Mesh>\n\t\t<Nodes name=\"nodes\">\n");
    }
    for (i, x) in model.nodes.iter().enumerate() {
        let _ = writeln!(
            s,
            "\t\t\t<node id=\"{}\">{},{},{}</node>",
            i + 1,
            num(x.x),
            num(x.y),
            num(x.z)
        );
    }
    s.push_str("\t\t</Nodes>\n");
    let mut eid = 0;
    let mut mat_elems: Vec<Vec<(usize, nalgebra::Vector3<f64>)>> =
        vec![Vec::new(); model.materials.len()];
    // FEBio cannot read a part without elements (nor give it a domain): it is left out.
    for b in model.blocks.iter().filter(|b| !b.connectivity.is_empty()) {
        let _ = writeln!(
            s,
            "\t\t<Elements type=\"{}\" name=\"{}\">",
            b.kind.febio_name(),
            xml_escape(&b.name)
        );
        for (conn, f) in b.connectivity.iter().zip(&b.fibres) {
            let _ = writeln!(s, "\t\t\t<elem id=\"{}\">{}</elem>", eid + 1, id_list(conn));
            if let Some(v) = mat_elems.get_mut(b.material) {
                v.push((eid, *f));
            }
            eid += 1;
        }
        s.push_str("\t\t</Elements>\n");
    }
    // Every node set and element set once, under a name no other set of its kind has (FEBio
    // refuses a second one; the node list and the parts count).
    let mut node_names: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    if !(model.node_sets.contains_key("nodes") || log_node_sets.contains_key("nodes")) {
        node_names.insert("nodes".into(), (0..model.nodes.len()).collect());
    }
    for (name, set) in model
        .node_sets
        .iter()
        .map(|(n, s)| (n.as_str(), &s[..]))
        .chain(log_node_sets.iter().map(|(n, s)| (*n, *s)))
    {
        if node_names.insert(name.to_string(), set.to_vec()).is_none() {
            let _ = writeln!(
                s,
                "\t\t<NodeSet name=\"{}\">{}</NodeSet>",
                xml_escape(name),
                id_list(set)
            );
        }
    }
    let mut own_node_set = |s: &mut String, base: String, nodes: &[usize]| -> String {
        let (name, fresh) = set_name(base, nodes, &mut node_names);
        if fresh {
            let _ = writeln!(
                s,
                "\t\t<NodeSet name=\"{}\">{}</NodeSet>",
                xml_escape(&name),
                id_list(nodes)
            );
        }
        name
    };
    let fixed_sets: Vec<String> = (model.fixed.iter().enumerate())
        .map(|(k, bc)| own_node_set(&mut s, format!("@fixed{}", k + 1), &bc.nodes))
        .collect();
    let prescribed_sets: Vec<String> = (model.prescribed.iter().enumerate())
        .map(|(k, bc)| own_node_set(&mut s, format!("@prescribed{}", k + 1), &bc.nodes))
        .collect();
    let load_sets: Vec<String> = (model.loads.iter().enumerate())
        .map(|(k, l)| own_node_set(&mut s, format!("@load{}", k + 1), &l.nodes))
        .collect();
    let mut element_names: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for b in model.blocks.iter().filter(|b| !b.connectivity.is_empty()) {
        let elems = model.part_elements(&b.name).unwrap_or_default();
        element_names.entry(b.name.clone()).or_insert(elems);
    }
    for (name, set) in model
        .element_sets
        .iter()
        .map(|(n, s)| (n.as_str(), &s[..]))
        .chain(log_element_sets.iter().map(|(n, s)| (*n, *s)))
    {
        // FEBio refuses an empty element set, and one named like a part (a part is an element
        // set of its name): one that is the part itself is the part.
        if set.is_empty() || element_names.contains_key(name) {
            continue;
        }
        element_names.insert(name.to_string(), set.to_vec());
        let _ = writeln!(
            s,
            "\t\t<ElementSet name=\"{}\">{}</ElementSet>",
            xml_escape(name),
            id_list(set)
        );
    }
    let mut fibre_sets: Vec<Option<String>> = vec![None; mat_elems.len()];
    for (k, elems) in mat_elems.iter().enumerate() {
        if has_fibre(&model.materials[k]) && !elems.is_empty() {
            let ids: Vec<usize> = elems.iter().map(|e| e.0).collect();
            let (name, fresh) = set_name(format!("@fibres_m{}", k + 1), &ids, &mut element_names);
            if fresh {
                let _ = writeln!(
                    s,
                    "\t\t<ElementSet name=\"{}\">{}</ElementSet>",
                    xml_escape(&name),
                    id_list(&ids)
                );
            }
            fibre_sets[k] = Some(name);
        }
    }
    s.push_str("\t</Mesh>\n\t<MeshDomains>\n");
    for b in model.blocks.iter().filter(|b| !b.connectivity.is_empty()) {
        let mat = model
            .material_names
            .get(b.material)
            .cloned()
            .unwrap_or_else(|| format!("material{}", b.material + 1));
        let _ = writeln!(
            s,
            "\t\t<SolidDomain name=\"{}\" mat=\"{}\"/>",
            xml_escape(&b.name),
            xml_escape(&mat)
        );
    }
    s.push_str("\t</MeshDomains>\n\t<MeshData>\n");
    for (k, elems) in mat_elems.iter().enumerate() {
        if let Some(set) = &fibre_sets[k] {
            let _ = writeln!(
                s,
                "\t\t<ElementData name=\"fibre_m{}\" elem_set=\"{}\" data_type=\"vec3\">",
                k + 1,
                xml_escape(set)
            );
            for (lid, (_, f)) in elems.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "\t\t\t<e lid=\"{}\">{},{},{}</e>",
                    lid + 1,
                    num(f.x),
                    num(f.y),
                    num(f.z)
                );
            }
            s.push_str("\t\t</ElementData>\n");
        }
    }
    s.push_str("\t</MeshData>\n\t<Boundary>\n");
    for (k, bc) in model.fixed.iter().enumerate() {
        let d = |b: bool| if b { 1 } else { 0 };
        let _ = write!(
            s,
            "\t\t<bc name=\"fixed{0}\" node_set=\"{4}\" type=\"zero displacement\">\n\t\t\t<x_dof>{1}</x_dof>\n\t\t\t<y_dof>{2}</y_dof>\n\t\t\t<z_dof>{3}</z_dof>\n\t\t</bc>\n",
            k + 1,
            d(bc.dofs[0]),
            d(bc.dofs[1]),
            d(bc.dofs[2]),
            xml_escape(&fixed_sets[k])
        );
    }
    for (k, bc) in model.prescribed.iter().enumerate() {
        let _ = write!(
            s,
            "\t\t<bc name=\"prescribed{0}\" node_set=\"{3}\" type=\"prescribed displacement\">\n\t\t\t<dof>{1}</dof>\n\t\t\t{2}\n\t\t\t<relative>0</relative>\n\t\t</bc>\n",
            k + 1,
            ["x", "y", "z"][bc.dof.min(2)],
            param_tag("value", &bc.value),
            xml_escape(&prescribed_sets[k])
        );
    }
    s.push_str("\t</Boundary>\n\t<Loads>\n");
    for (k, l) in model.loads.iter().enumerate() {
        let lc = l
            .curve
            .map(|c| format!(" lc=\"{}\"", c + 1))
            .unwrap_or_default();
        let _ = write!(
            s,
            "\t\t<nodal_load name=\"load{0}\" node_set=\"{5}\" type=\"nodal_force\">\n\t\t\t<value{1}>{2},{3},{4}</value>\n\t\t</nodal_load>\n",
            k + 1,
            lc,
            num(l.force.x),
            num(l.force.y),
            num(l.force.z),
            xml_escape(&load_sets[k])
        );
    }
    s.push_str("\t</Loads>\n");
    // FEBio reads a LoadData section as a list of at least one load controller.
    if !model.curves.is_empty() {
        s.push_str("\t<LoadData>\n");
    }
    for (k, lc) in model.curves.iter().enumerate() {
        let interp = match lc.interpolation {
            Interpolation::Linear => "LINEAR",
            Interpolation::Step => "STEP",
            Interpolation::Smooth => "SMOOTH",
            Interpolation::SmoothStep => "SMOOTH STEP",
        };
        let extend = match lc.extend {
            Extend::Constant => "CONSTANT",
            Extend::Extrapolate => "EXTRAPOLATE",
            Extend::Repeat => "REPEAT",
            Extend::RepeatOffset => "REPEAT OFFSET",
        };
        let _ = write!(
            s,
            "\t\t<load_controller id=\"{}\" type=\"loadcurve\">\n\t\t\t<interpolate>{interp}</interpolate>\n\t\t\t<extend>{extend}</extend>\n\t\t\t<points>\n",
            k + 1
        );
        for (t, v) in &lc.points {
            let _ = writeln!(s, "\t\t\t\t<pt>{},{}</pt>", num(*t), num(*v));
        }
        s.push_str("\t\t\t</points>\n\t\t</load_controller>\n");
    }
    if !model.curves.is_empty() {
        s.push_str("\t</LoadData>\n");
    }
    s.push_str("\t<Output>\n\t\t<logfile>\n");
    for l in logs {
        let (tag, set_attr) = match l.target {
            LogTarget::Node => ("node_data", "node_set"),
            LogTarget::Element => ("element_data", "elem_set"),
        };
        let set = l
            .set
            .as_ref()
            .map(|n| format!(" {set_attr}=\"{}\"", xml_escape(n)))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "\t\t\t<{tag} data=\"{}\" delim=\"{}\"{set} file=\"{}\"/>",
            l.data.join(";"),
            xml_escape(&l.delim),
            xml_escape(&l.file)
        );
    }
    s.push_str("\t\t</logfile>\n\t</Output>\n</febio_spec>\n");
    s
}

/// A solved step as a VTK XML unstructured grid (ASCII): reference points, point data
/// `displacement`, cell data `stress` (xx, yy, zz, xy, yz, xz), `J` and `fibre` (reference
/// direction).
pub fn write_vtu(model: &Model, step: &StepResult) -> String {
    let ne = model.element_count();
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{ne}\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        model.nodes.len()
    );
    for x in &model.nodes {
        let _ = writeln!(s, "{} {} {}", num(x.x), num(x.y), num(x.z));
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    let mut offsets = Vec::with_capacity(ne);
    let mut types = Vec::with_capacity(ne);
    let mut off = 0;
    for b in &model.blocks {
        for c in &b.connectivity {
            let _ = writeln!(
                s,
                "{}",
                c.iter()
                    .map(|n| n.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            );
            off += c.len();
            offsets.push(off);
            types.push(match b.kind {
                ElementKind::Tet4 => 10,
                ElementKind::Hex8 => 12,
            });
        }
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for o in offsets {
        let _ = writeln!(s, "{o}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for t in types {
        let _ = writeln!(s, "{t}");
    }
    s.push_str("</DataArray>\n</Cells>\n<PointData Vectors=\"displacement\">\n<DataArray type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for u in &step.displacements {
        let _ = writeln!(s, "{} {} {}", num(u.x), num(u.y), num(u.z));
    }
    s.push_str("</DataArray>\n</PointData>\n<CellData>\n<DataArray type=\"Float64\" Name=\"stress\" NumberOfComponents=\"6\" format=\"ascii\">\n");
    for st in &step.element_stress {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {}",
            num(st[(0, 0)]),
            num(st[(1, 1)]),
            num(st[(2, 2)]),
            num(st[(0, 1)]),
            num(st[(1, 2)]),
            num(st[(0, 2)])
        );
    }
    s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"J\" format=\"ascii\">\n");
    for j in &step.element_j {
        let _ = writeln!(s, "{}", num(*j));
    }
    s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"fibre\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for b in &model.blocks {
        for f in &b.fibres {
            let _ = writeln!(s, "{} {} {}", num(f.x), num(f.y), num(f.z));
        }
    }
    s.push_str("</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}
