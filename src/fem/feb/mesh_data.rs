//! `<MeshData>` `<ElementData>` as FEBio 4 reads it (`FEBioMeshDataSection4::ParseElementData`):
//!
//! - without `type`: a named map, `<ElementData name="N" elem_set="S" data_type="vec3">` with one
//!   `<e lid="k">x,y,z</e>` per element of the set (`lid` is the position in the set, 1-based; FEBio
//!   requires as many `<e>` as the set has elements). Maps of the same name merge, as FEBio's.
//!   `data_type` defaults to `scalar`; only `vec3` maps are read (the fibres of
//!   `<fiber type="map">N</fiber>`), with the one-value-per-element storage (`format` absent or
//!   `ITEM`).
//! - `type="fiber"`: the fibre directions of the part `elem_set` names (FEBio looks up the
//!   domain of the set's name), replacing the `fiber` of the part's material
//!   (`ParseMaterialFibers`; the directions are normalised, elements may be left out). This is
//!   also what feeds `<fiber type="user">`.
//!
//! Any other `type` names a data generator in FEBio 4 (`mat_axis`, `shell thickness`, `const`,
//! ...) and is not supported; in particular `type="vec3"` (fascicle's writer before FEBio 4
//! compatibility) is not FEBio 4 input and is refused with the form to use instead.
use super::orientation::USER_FIBRES;
use super::Ctx;
use crate::fem::model::Model;
use crate::fem::xml::XmlNode;
use crate::fem::FemError;
use nalgebra::Vector3;

/// What the reader needs of the model read so far.
pub(super) struct Parts<'a> {
    /// The model (parts with their materials assigned by MeshDomains, element sets).
    pub model: &'a Model,
    /// The `type` of each material, in order.
    pub material_types: Vec<&'a str>,
}

/// One `<ElementData>`.
pub(super) enum ElementData {
    /// A named `vec3` map: (global element, value) pairs.
    Map(String, Vec<(usize, Vector3<f64>)>),
    /// Fibre directions of a part: its name and (global element, unit direction) pairs.
    PartFibres(String, Vec<(usize, Vector3<f64>)>),
}

const PART_PREFIX: &str = "@part-fibres:";

/// The fibre-map key of the fibres `<ElementData type="fiber">` gives a part (a name no map of
/// the file may take).
pub(super) fn part_key(part: &str) -> String {
    format!("{PART_PREFIX}{part}")
}

/// Whether FEBio 4's material class of type `ty` has a `fiber` property (`ADD_PROPERTY(m_fiber,
/// "fiber")`), which `<ElementData type="fiber">` replaces. Not the mixtures (their
/// constituents carry it) nor "uncoupled prescribed fiber active contraction" (a parameter).
fn has_fiber_property(ty: &str) -> bool {
    matches!(
        ty,
        "muscle material"
            | "fiber-exp-pow"
            | "fiber-exp-pow-uncoupled"
            | "fiber-exp-linear"
            | "uncoupled fiber-exp-linear"
            | "trans iso Mooney-Rivlin"
            | "trans iso Veronda-Westmann"
            | "prescribed fiber active contraction"
    )
}

/// Reads one `<ElementData>`.
pub(super) fn read_element_data(
    cx: &Ctx,
    d: &XmlNode,
    parts: &Parts,
) -> Result<ElementData, FemError> {
    // The attributes FEBio 4 takes (any other is an error there too).
    cx.allow_attrs(d, &["elem_set", "type", "name", "data_type", "format"])?;
    let set = cx.attr(d, "elem_set")?;
    let model = parts.model;
    let elems = super::element_set(cx, d, model, set)?;
    match d.attr("type") {
        None => {
            let name = cx.attr(d, "name")?;
            if name == USER_FIBRES || name.starts_with(PART_PREFIX) {
                return cx.err(d, format!("map name '{name}' is reserved"));
            }
            match d.attr("data_type").unwrap_or("scalar") {
                "vec3" => {}
                t @ ("scalar" | "vec2" | "mat3" | "mat3s") => {
                    return cx.err(
                        d,
                        format!(
                            "unsupported data_type '{t}': only vec3 maps (fibre directions for \
                             <fiber type=\"map\">) are read"
                        ),
                    )
                }
                t => {
                    return cx.err(
                        d,
                        format!(
                            "invalid data_type '{t}', FEBio 4 takes scalar, vec2, vec3, mat3 or \
                             mat3s"
                        ),
                    )
                }
            }
            match d.attr("format") {
                None | Some("ITEM") => {}
                Some("MAT_POINTS") => {
                    return cx.err(
                        d,
                        "unsupported format MAT_POINTS: the model has one fibre per element",
                    )
                }
                Some(o) => {
                    return cx.err(
                        d,
                        format!("invalid format '{o}', FEBio 4 takes MAT_POINTS or ITEM"),
                    )
                }
            }
            let vals = values(cx, d, &elems, set)?;
            if vals.len() != elems.len() {
                return cx.err(
                    d,
                    format!(
                        "map '{name}' gives {} values for the {} elements of '{set}' (FEBio 4 \
                         needs one <e> per element)",
                        vals.len(),
                        elems.len()
                    ),
                );
            }
            Ok(ElementData::Map(name.to_string(), vals))
        }
        Some("fiber") => {
            let Some(block) = model.blocks.iter().find(|b| b.name == set) else {
                return cx.err(
                    d,
                    format!(
                        "type=\"fiber\" gives the fibres of a part: elem_set must name an \
                         Elements part (FEBio 4 finds the domain of that name), '{set}' is not \
                         one"
                    ),
                );
            };
            let Some(ty) = parts.material_types.get(block.material) else {
                return cx.err(
                    d,
                    format!("part '{set}' has no SolidDomain with a material"),
                );
            };
            if !has_fiber_property(ty) {
                return cx.err(
                    d,
                    format!(
                        "the material of part '{set}' ({ty}) has no fiber property for \
                         type=\"fiber\" to set"
                    ),
                );
            }
            let vals = values(cx, d, &elems, set)?
                .into_iter()
                .map(|(e, v)| (e, if v.norm() > 0.0 { v.normalize() } else { v }))
                .collect();
            Ok(ElementData::PartFibres(set.to_string(), vals))
        }
        Some("vec3") => cx.err(
            d,
            "type=\"vec3\" is not FEBio 4 input (there `type` names a data generator): a vec3 \
             map is <ElementData name=\"...\" elem_set=\"...\" data_type=\"vec3\">",
        ),
        Some(t) => cx.err(
            d,
            format!(
                "unsupported ElementData type '{t}' (a data generator in FEBio 4); supported: \
                 type=\"fiber\", or no type with data_type=\"vec3\""
            ),
        ),
    }
}

/// The `<e lid="k">x,y,z</e>` values of a data list over `elems` (the set `set`): (global
/// element, value) pairs in document order, each `lid` once.
fn values(
    cx: &Ctx,
    d: &XmlNode,
    elems: &[usize],
    set: &str,
) -> Result<Vec<(usize, Vector3<f64>)>, FemError> {
    let mut seen = vec![false; elems.len()];
    let mut vals = Vec::with_capacity(d.children.len());
    for e in &d.children {
        if e.tag != "e" {
            return cx.err(e, "expected <e lid=\"n\">");
        }
        cx.allow_attrs(e, &["lid"])?;
        cx.no_children(e)?;
        let lid = cx.int(e, cx.attr(e, "lid")?)?;
        if lid == 0 || lid > elems.len() {
            return cx.err(
                e,
                format!("lid {lid} outside the {} elements of '{set}'", elems.len()),
            );
        }
        if std::mem::replace(&mut seen[lid - 1], true) {
            return cx.err(e, format!("lid {lid} is given twice"));
        }
        vals.push((elems[lid - 1], cx.vec3(e, &e.text)?));
    }
    Ok(vals)
}
