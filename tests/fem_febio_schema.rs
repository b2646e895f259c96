//! Every `.feb` the writer produces is FEBio 4 input by the rules of FEBio's own reader
//! (`fem::feb::schema`, written from FEBioXML's sources, since CI has no FEBio): the writer's
//! test models, the pennate slab, every material it writes, the FEBio reference inputs read and
//! written back, and the shared MG model of chapter 4. The check itself passes FEBio's own input
//! files (which FEBio ran) and fails on the forms FEBio refuses: `<ElementData type="vec3">`,
//! references to sets, maps or load curves that are not defined, an empty LoadData, two sets of
//! one name, MeshData before MeshDomains.
use fascicle::fem::block::block_mesh;
use fascicle::fem::feb::schema::{check, Violation};
use fascicle::fem::material::{
    ActiveShape, CoupledMaterial, DevMaterial, FiberExpLinear, FiberExpPow, Material,
    PrescribedActive,
};
use fascicle::fem::ogden::Ogden;
use fascicle::fem::slab::{pennate_slab, SlabParams};
use fascicle::fem::{
    parse_feb, read_feb, write_feb, ElementBlock, ElementKind, FemError, FixedBc, LoadCurve,
    LogRequest, LogTarget, Model, MuscleParams, NodalLoad, Param, PrescribedBc,
};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

fn reference_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference");
    let mut files = Vec::new();
    for dir in ["febio-cases", "febio-testsuite"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "feb") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    files
}

fn describe(v: &[Violation]) -> String {
    v.iter().map(|v| format!("{v}\n")).collect()
}

/// The writer's output for `model`: passes the check and reads back.
fn assert_written_passes(name: &str, model: &Model, logs: &[LogRequest]) -> String {
    let text = write_feb(model, logs);
    let v = check(&text, name);
    assert!(v.is_empty(), "{name}:\n{}", describe(&v));
    parse_feb(&text, name).unwrap_or_else(|e| panic!("{name} does not read back: {e}"));
    text
}

#[test]
fn febio_s_own_input_files_pass_the_check() {
    for path in reference_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let v = check(&text, &path.display().to_string());
        assert!(v.is_empty(), "{}", describe(&v));
    }
}

#[test]
fn reference_inputs_written_back_pass_the_check() {
    for path in reference_files() {
        let feb = read_feb(&path).unwrap();
        assert_written_passes(&path.display().to_string(), &feb.model, &feb.logs);
    }
}

fn logs() -> Vec<LogRequest> {
    vec![
        LogRequest {
            target: LogTarget::Node,
            data: vec!["Rx".into(), "Ry".into(), "Rz".into()],
            delim: ",".into(),
            items: Vec::new(),
            set: Some("proximal".into()),
            file: "rx.txt".into(),
        },
        // A part name where FEBio takes an element set.
        LogRequest {
            target: LogTarget::Element,
            data: vec!["sx".into(), "J".into()],
            delim: ",".into(),
            items: Vec::new(),
            set: Some("muscle".into()),
            file: "s.txt".into(),
        },
        LogRequest {
            target: LogTarget::Node,
            data: vec!["ux".into()],
            delim: " ".into(),
            items: Vec::new(),
            set: None,
            file: "u.txt".into(),
        },
    ]
}

#[test]
fn the_pennate_slab_is_febio_input_for_both_element_types() {
    for kind in [ElementKind::Hex8, ElementKind::Tet4] {
        let model = pennate_slab(&SlabParams {
            kind,
            ..SlabParams::default()
        });
        let text = assert_written_passes(&format!("slab {kind:?}"), &model, &logs());
        // The fibre maps are FEBio 4's form, and each material with fibres has one.
        assert_eq!(text.matches("data_type=\"vec3\"").count(), 2);
        assert!(!text.contains(" type=\"vec3\""));
        assert_eq!(text.matches("<fiber type=\"map\">").count(), 2);
        // The logfile's part name reads back as the part's elements.
        let back = parse_feb(&text, "slab").unwrap();
        // Read back (its generated sets now model sets) and written again: still one set of
        // each name.
        assert_written_passes(&format!("slab {kind:?} again"), &back.model, &back.logs);
        assert_eq!(
            back.logs[1].items,
            (0..model.blocks[0].connectivity.len()).collect::<Vec<_>>()
        );
    }
}

/// A one-block HEX8 model (2 × 1 × 2 cells) of `material`, fibres varying per element, with
/// every kind of condition the writer writes.
fn one_block(material: Material) -> Model {
    let mesh = block_mesh([2, 1, 2], Vector3::new(2.0, 1.0, 2.0), ElementKind::Hex8);
    let n = mesh.elements.len();
    let mut model = Model {
        nodes: mesh.nodes.clone(),
        blocks: vec![ElementBlock {
            name: "muscle".into(),
            kind: ElementKind::Hex8,
            material: 0,
            connectivity: mesh.elements.clone(),
            fibres: (0..n)
                .map(|e| Vector3::new(0.2 * e as f64, 0.1, 1.0).normalize())
                .collect(),
        }],
        materials: vec![material],
        material_names: vec!["m".into()],
        curves: vec![LoadCurve::linear(vec![(0.0, 0.0), (1.0, 1.0)])],
        ..Model::default()
    };
    let bottom = mesh.nodes_on(2, 0.0);
    let top = mesh.nodes_on(2, 2.0);
    model.fixed.push(FixedBc {
        nodes: bottom.clone(),
        dofs: [true, true, true],
    });
    model.prescribed.push(PrescribedBc {
        nodes: top.clone(),
        dof: 2,
        value: Param {
            value: 0.05,
            curve: Some(0),
        },
    });
    model.loads.push(NodalLoad {
        nodes: vec![top[0]],
        force: Vector3::new(1e-4, 0.0, 0.0),
        curve: Some(0),
    });
    model.node_sets.insert("proximal".into(), bottom);
    model.element_sets.insert("half".into(), vec![0, 1]);
    model
}

fn materials() -> Vec<(&'static str, Material)> {
    let active = |shape| PrescribedActive {
        shape,
        t0: Param {
            value: 0.5,
            curve: Some(0),
        },
    };
    let fel = FiberExpLinear {
        c3: 0.5,
        c4: 10.0,
        c5: 20.0,
        lam1: 1.08,
    };
    let fep = FiberExpPow {
        alpha: 0.0,
        beta: 2.5,
        ksi: 5.0,
    };
    let muscle = MuscleParams {
        activation: Param {
            value: 0.5,
            curve: Some(0),
        },
        ..MuscleParams::dissertation()
    };
    vec![
        (
            "muscle material",
            Material::Uncoupled {
                k: 10.0,
                parts: vec![DevMaterial::Muscle(muscle)],
            },
        ),
        (
            "uncoupled mixture (the MG aponeurosis)",
            Material::Uncoupled {
                k: 100.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 10.0, c2: 0.0 },
                    DevMaterial::FiberExpPow(fep),
                ],
            },
        ),
        (
            "Veronda-Westmann, Ogden, fiber-exp-linear, active",
            Material::Uncoupled {
                k: 100.0,
                parts: vec![
                    DevMaterial::VerondaWestmann { c1: 1.0, c2: 0.5 },
                    DevMaterial::Ogden(Ogden {
                        terms: vec![(1.0, 2.0), (0.5, -2.0)],
                    }),
                    DevMaterial::FiberExpLinear(fel),
                    DevMaterial::PrescribedActive(active(ActiveShape::TransIso)),
                ],
            },
        ),
        (
            "uncoupled uniaxial active",
            Material::Uncoupled {
                k: 100.0,
                parts: vec![
                    DevMaterial::MooneyRivlin { c1: 1.0, c2: 0.0 },
                    DevMaterial::PrescribedActive(active(ActiveShape::Uniaxial)),
                ],
            },
        ),
        (
            "coupled mixture (the slab aponeurosis)",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::neo_hookean(100.0, 0.3),
                    CoupledMaterial::FiberExpPow {
                        fiber: fep,
                        lam0: 1.0,
                    },
                ],
            },
        ),
        (
            "St Venant-Kirchhoff, fiber-exp-linear, active",
            Material::Coupled {
                parts: vec![
                    CoupledMaterial::st_venant_kirchhoff(100.0, 0.3),
                    CoupledMaterial::FiberExpLinear(fel),
                    CoupledMaterial::PrescribedActive(active(ActiveShape::TransIso)),
                ],
            },
        ),
        (
            "neo-Hookean alone",
            Material::Coupled {
                parts: vec![CoupledMaterial::neo_hookean(100.0, 0.3)],
            },
        ),
    ]
}

#[test]
fn every_material_the_writer_writes_is_febio_input() {
    for (name, material) in materials() {
        assert_written_passes(name, &one_block(material), &logs());
    }
}

#[test]
fn the_writer_leaves_out_what_febio_cannot_read_and_avoids_name_clashes() {
    // No curves: no (empty) LoadData. A node set called like the node list, an element set that
    // is a part, an empty part and an empty element set: no duplicate names, no empty lists.
    let mut model = one_block(Material::Coupled {
        parts: vec![CoupledMaterial::neo_hookean(100.0, 0.3)],
    });
    model.curves.clear();
    model.prescribed[0].value.curve = None;
    model.loads[0].curve = None;
    let all: Vec<usize> = (0..model.element_count()).collect();
    model.node_sets.insert("nodes".into(), vec![0, 1]);
    // A model set with the name of one the writer makes, but other nodes.
    model.node_sets.insert("@fixed1".into(), vec![2]);
    model.element_sets.insert("muscle".into(), all);
    model.element_sets.insert("none".into(), Vec::new());
    model.blocks.push(ElementBlock {
        name: "empty".into(),
        kind: ElementKind::Tet4,
        material: 0,
        connectivity: Vec::new(),
        fibres: Vec::new(),
    });
    let text = assert_written_passes("clashes", &model, &logs());
    assert!(!text.contains("LoadData"));
    assert!(!text.contains("name=\"empty\""));
    assert!(!text.contains("name=\"none\""));
    assert!(text.contains("node_set=\"@fixed1_2\""));
    let back = parse_feb(&text, "clashes").unwrap().model;
    assert_eq!(back.node_sets["nodes"], vec![0, 1]);
    assert_eq!(back.node_sets["@fixed1"], vec![2]);
    assert_eq!(back.fixed[0].nodes, model.fixed[0].nodes);
    assert_eq!(back.element_sets["half"], vec![0, 1]);
}

#[test]
fn the_shared_mg_model_is_febio_input() {
    // The model chapter 4 exports as exports/ch4/mg_model.feb, built by the library as the
    // export does (fibre field and mesh only: no FE solve).
    let text = std::fs::read_to_string("chapters/mg_model/inputs.toml").unwrap();
    let inputs: fascicle::mg_model::ModelInputs =
        fascicle::inputs::parse(Path::new("inputs.toml"), &text).unwrap();
    let spec = inputs.fe_spec(inputs.fe.aponeurosis.youngs_modulus_mpa);
    let built = fascicle::mg_model::contraction::build(&spec).unwrap();
    let text = assert_written_passes("mg_model.feb", &built.model, &[]);
    assert!(text.contains("<ElementData name=\"fibre_m1\""));
}

// ---- The check fails where FEBio fails. ----

fn written() -> String {
    write_feb(&pennate_slab(&SlabParams::default()), &logs())
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

/// The violations of `text` include one at `line` on `tag` whose message has `words`.
fn assert_flags(text: &str, line: usize, tag: &str, words: &str) {
    let v = check(text, "bad.feb");
    assert!(
        v.iter()
            .any(|v| v.line == line && v.tag == tag && v.message.contains(words)),
        "expected <{tag}> line {line} '{words}', got:\n{}",
        describe(&v)
    );
    // The message names the file, the line and the tag.
    let first = v.iter().find(|v| v.line == line && v.tag == tag).unwrap();
    assert!(first
        .to_string()
        .starts_with(&format!("bad.feb:{line}: <{tag}>:")));
}

#[test]
fn element_data_with_type_vec3_is_refused_as_febio_4_refuses_it() {
    // fascicle's form before FEBio 4 compatibility: FEBio 4 stops with `tag "ElementData" (line
    // N) : invalid value for attribute "type"`.
    let old = written().replacen("data_type=\"vec3\"", "type=\"vec3\"", 1);
    let line = line_of(&old, "type=\"vec3\"");
    assert_flags(
        &old,
        line,
        "ElementData",
        "invalid value for attribute \"type\"",
    );
    // The fascicle reader refuses it too, naming the form to write.
    match parse_feb(&old, "bad.feb") {
        Err(FemError::Input {
            line: l,
            tag,
            message,
            ..
        }) => {
            assert_eq!((l, tag.as_str()), (line, "ElementData"));
            assert!(message.contains("data_type=\"vec3\""), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn undefined_references_and_duplicate_names_are_refused() {
    let good = written();
    assert!(check(&good, "good.feb").is_empty());
    let cases: Vec<(String, &str, &str, &str)> = vec![
        // An element set that is not defined.
        (
            good.replacen("elem_set=\"@fibres_m1\"", "elem_set=\"@nope\"", 1),
            "elem_set=\"@nope\"",
            "ElementData",
            "no element set or part '@nope'",
        ),
        // A load controller that does not exist.
        (
            good.replacen("<value lc=\"1\">", "<value lc=\"7\">", 1),
            "<value lc=\"7\">",
            "value",
            "load controller 7 is not defined",
        ),
        // A fibre map that is not defined.
        (
            good.replacen(
                "<fiber type=\"map\">fibre_m1</fiber>",
                "<fiber type=\"map\">fibre_m9</fiber>",
                1,
            ),
            "fibre_m9",
            "fiber",
            "mapped data 'fibre_m9' is not defined",
        ),
        // A node set that is not defined.
        (
            good.replacen("node_set=\"@fixed1\"", "node_set=\"@fixed9\"", 1),
            "node_set=\"@fixed9\"",
            "bc",
            "no node set '@fixed9'",
        ),
        // A logfile element set that is not defined (a part name is one).
        (
            good.replacen("elem_set=\"muscle\"", "elem_set=\"Muscle\"", 1),
            "elem_set=\"Muscle\"",
            "element_data",
            "no set 'Muscle'",
        ),
        // An element set named like a part (a part is an element set of its name).
        (
            good.replacen(
                "<ElementSet name=\"@fibres_m1\">",
                "<ElementSet name=\"muscle\">",
                1,
            ),
            "<ElementSet name=\"muscle\">",
            "ElementSet",
            "defined twice",
        ),
        // A parameter the class does not have, an attribute FEBio 4 does not take.
        (
            good.replacen("<smax>", "<sigma_max>", 1)
                .replacen("</smax>", "</sigma_max>", 1),
            "<sigma_max>",
            "sigma_max",
            "unrecognized tag",
        ),
        (
            good.replacen(
                "<ElementData name=\"fibre_m1\"",
                "<ElementData var=\"x\" name=\"fibre_m1\"",
                1,
            ),
            "var=\"x\"",
            "ElementData",
            "invalid attribute \"var\"",
        ),
        // A map that misses elements of its set.
        (
            {
                let l = line_of(&good, "<e lid=\"2\">");
                good.lines()
                    .enumerate()
                    .filter(|(k, _)| k + 1 != l)
                    .map(|(_, s)| format!("{s}\n"))
                    .collect()
            },
            "<ElementData name=\"fibre_m1\"",
            "ElementData",
            "MeshDataError",
        ),
    ];
    for (text, needle, tag, words) in cases {
        assert_flags(&text, line_of(&text, needle), tag, words);
    }
    // An empty LoadData, and MeshData before MeshDomains.
    let start = good.find("\t<LoadData>").unwrap();
    let end = good.find("</LoadData>\n").unwrap() + "</LoadData>\n".len();
    let empty = format!(
        "{}\t<LoadData>\n\t</LoadData>\n{}",
        &good[..start],
        &good[end..]
    );
    assert_flags(
        &empty,
        line_of(&empty, "<LoadData>"),
        "LoadData",
        "empty LoadData",
    );
    let start = good.find("\t<MeshDomains>").unwrap();
    let end = good.find("</MeshDomains>\n").unwrap() + "</MeshDomains>\n".len();
    let domains = &good[start..end];
    let swapped = good.replacen(domains, "", 1).replacen(
        "\t<Boundary>",
        &format!("{domains}\t<Boundary>"),
        1,
    );
    assert_flags(
        &swapped,
        line_of(&swapped, "<MeshData>"),
        "MeshData",
        "after the MeshDomains",
    );
}
