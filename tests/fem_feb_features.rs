//! FEBio 4 input features beyond the dissertation's own files, each solved on one HEX8 unit cube
//! against a closed form or against the same model written the plainer way: `@surface:` /
//! `@elem_set:` node sets, isotropic elastic (St Venant–Kirchhoff), trans iso Mooney-Rivlin,
//! `local` fibres, and the output-only settings the reader accepts.
use fascicle::fem::{parse_feb, solve, FemError, StepResult};

/// A unit cube `[0, 1]³` as one HEX8, with facets for the faces x = 0, y = 0, z = 0 and x = 1,
/// the symmetry rollers on the first three and `ux = stretch − 1` on the last; `material` is the
/// `<material>` element, `sets` how the conditions name their nodes.
fn cube(material: &str, sets: Sets, stretch: f64) -> String {
    let nodes = [
        (0, 0, 0),
        (1, 0, 0),
        (1, 1, 0),
        (0, 1, 0),
        (0, 0, 1),
        (1, 0, 1),
        (1, 1, 1),
        (0, 1, 1),
    ];
    let mut node_text = String::new();
    for (k, (x, y, z)) in nodes.iter().enumerate() {
        node_text += &format!("\t\t\t<node id=\"{}\">{x},{y},{z}</node>\n", k + 1);
    }
    // Faces by their nodes (1-based), the x = 1 face last.
    let faces = [
        ("x0", [1, 5, 8, 4]),
        ("y0", [1, 2, 6, 5]),
        ("z0", [1, 4, 3, 2]),
        ("x1", [2, 3, 7, 6]),
    ];
    let mut mesh_sets = String::new();
    for (name, f) in &faces {
        let list = f.map(|n| n.to_string()).join(",");
        mesh_sets += &match sets {
            Sets::NodeSets => format!("\t\t<NodeSet name=\"{name}\">{list}</NodeSet>\n"),
            Sets::Surfaces => format!(
                "\t\t<Surface name=\"{name}\">\n\t\t\t<quad4 id=\"1\">{list}</quad4>\n\t\t</Surface>\n"
            ),
        };
    }
    let reference = |name: &str| match sets {
        Sets::NodeSets => name.to_string(),
        Sets::Surfaces => format!("@surface:{name}"),
    };
    let roller = |name: &str, dof: [u8; 3]| {
        format!(
            "\t\t<bc name=\"{name}\" node_set=\"{}\" type=\"zero displacement\">\n\t\t\t<x_dof>{}</x_dof>\n\t\t\t<y_dof>{}</y_dof>\n\t\t\t<z_dof>{}</z_dof>\n\t\t</bc>\n",
            reference(name),
            dof[0],
            dof[1],
            dof[2]
        )
    };
    format!(
        r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<febio_spec version="4.0">
	<Module type="solid"/>
	<Control>
		<analysis>STATIC</analysis>
		<time_steps>5</time_steps>
		<step_size>0.2</step_size>
		<output_stride>1</output_stride>
		<solver type="solid">
			<dtol>0.001</dtol>
			<etol>0.01</etol>
			<rtol>0</rtol>
			<lstol>0.9</lstol>
			<ls_check_jacobians>0</ls_check_jacobians>
		</solver>
	</Control>
	<Material>
{material}
	</Material>
	<Mesh>
		<Nodes name="cube">
{node_text}		</Nodes>
		<Elements type="hex8" name="part">
			<elem id="1">1,2,3,4,5,6,7,8</elem>
		</Elements>
		<ElementSet name="all">1</ElementSet>
{mesh_sets}	</Mesh>
	<MeshDomains>
		<SolidDomain name="part" mat="m"/>
	</MeshDomains>
	<Boundary>
{x0}{y0}{z0}		<bc name="pull" node_set="{x1}" type="prescribed displacement">
			<dof>x</dof>
			<value lc="1">{ux}</value>
			<relative>0</relative>
		</bc>
	</Boundary>
	<LoadData>
		<load_controller id="1" type="loadcurve">
			<interpolate>SMOOTH</interpolate>
			<extend>EXTRAPOLATE</extend>
			<points>
				<pt>0,0</pt>
				<pt>1,1</pt>
			</points>
		</load_controller>
	</LoadData>
</febio_spec>
"#,
        x0 = roller("x0", [1, 0, 0]),
        y0 = roller("y0", [0, 1, 0]),
        z0 = roller("z0", [0, 0, 1]),
        x1 = reference("x1"),
        ux = stretch - 1.0,
    )
}

#[derive(Clone, Copy)]
enum Sets {
    NodeSets,
    Surfaces,
}

/// The last converged step of the model in `text`.
/// The last step of `text` solved by the robust path: these checks hold elements and materials
/// to closed forms and to equivalent inputs at 1e-9, which needs the equilibrium to round-off
/// (its polishing iteration); FEBio's own criteria, which a `.feb` gets by default, stop about
/// 1e-7 short of it (the FEBio agreement of that path is `tests/fem_febio.rs`).
fn last_step(text: &str) -> Result<StepResult, FemError> {
    let mut model = parse_feb(text, "cube.feb")?.model;
    model.control.algorithm = fascicle::fem::Algorithm::Robust;
    let mut last = None;
    solve(&model, &mut |s: &StepResult| last = Some(s.clone()))?;
    Ok(last.expect("at least the initial state"))
}

const SVK: &str = r#"		<material id="1" name="m" type="isotropic elastic">
			<density>1</density>
			<E>100</E>
			<v>0.3</v>
		</material>"#;

#[test]
fn st_venant_kirchhoff_uniaxial_stress_matches_the_closed_form() {
    // Uniaxial stress: lateral Green strain −ν E_x, S_xx = E E_x, σ_xx = l S_xx / lt².
    let (e, nu, l) = (100.0, 0.3, 1.1f64);
    let ex = 0.5 * (l * l - 1.0);
    let lt = (1.0 - 2.0 * nu * ex).sqrt();
    let sigma = l * e * ex / (lt * lt);
    let step = last_step(&cube(SVK, Sets::Surfaces, l)).unwrap();
    assert!((step.time - 1.0).abs() < 1e-12);
    let s = step.element_stress[0];
    assert!(
        (s[(0, 0)] - sigma).abs() < 1e-9 * sigma,
        "σxx {}",
        s[(0, 0)]
    );
    assert!(s[(1, 1)].abs() < 1e-9 && s[(2, 2)].abs() < 1e-9);
    // Node 7 = (1, 1, 1): displaced by (l − 1, lt − 1, lt − 1).
    let u = step.displacements[6];
    assert!((u.x - (l - 1.0)).abs() < 1e-12);
    assert!((u.y - (lt - 1.0)).abs() < 1e-9 && (u.z - (lt - 1.0)).abs() < 1e-9);
}

#[test]
fn surface_and_element_set_references_name_the_same_nodes_as_node_sets() {
    let by_sets = last_step(&cube(SVK, Sets::NodeSets, 1.1)).unwrap();
    let by_surfaces = last_step(&cube(SVK, Sets::Surfaces, 1.1)).unwrap();
    assert_eq!(by_sets.displacements, by_surfaces.displacements);
    // Every node of the element held: nothing moves but the prescribed face, which cannot
    // (the element set's nodes include it), so an @elem_set hold makes the pull a conflict.
    let text = cube(SVK, Sets::NodeSets, 1.1).replace(
        "node_set=\"x0\" type=\"zero displacement\"",
        "node_set=\"@elem_set:all\" type=\"zero displacement\"",
    );
    match last_step(&text) {
        Err(FemError::Input { line, message, .. }) => {
            assert!(message.contains("already fixed"), "{message}");
            assert_eq!(
                line,
                1 + text[..text.find("<bc name=\"pull\"").unwrap()]
                    .matches('\n')
                    .count()
            );
        }
        other => panic!("expected the conflict to be named, got {other:?}"),
    }
    // A reference to a surface that is not defined is an input error naming it.
    let text = cube(SVK, Sets::Surfaces, 1.1).replace("@surface:y0", "@surface:nope");
    match last_step(&text) {
        Err(FemError::Input { tag, message, .. }) => {
            assert_eq!(tag, "bc");
            assert!(message.contains("@surface:nope"), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

fn trans_iso(fibre: &str) -> String {
    format!(
        r#"		<material id="1" name="m" type="trans iso Mooney-Rivlin">
			<density>1</density>
			<k>100</k>
			<pressure_model>default</pressure_model>
			<c1>1</c1>
			<c2>0.2</c2>
			<c3>0.5</c3>
			<c4>10</c4>
			<c5>20</c5>
			<lam_max>1.08</lam_max>
			{fibre}
		</material>"#
    )
}

#[test]
fn trans_iso_mooney_rivlin_with_local_fibres_is_the_vector_fibre_model() {
    // Element nodes 1 → 2 run along x: the local fibre is the vector (1, 0, 0).
    let local = last_step(&cube(
        &trans_iso("<fiber type=\"local\"><local>1,2</local></fiber>"),
        Sets::Surfaces,
        1.12,
    ))
    .unwrap();
    let vector = last_step(&cube(
        &trans_iso("<fiber type=\"vector\"><vector>1,0,0</vector></fiber>"),
        Sets::Surfaces,
        1.12,
    ))
    .unwrap();
    assert_eq!(local.displacements, vector.displacements);
    // Uniaxial stress along the fibre: the fibre and matrix stresses balance the lateral
    // contraction, so σyy = σzz = 0 and σxx > the matrix alone (the fibre is past λ1, linear).
    let s = vector.element_stress[0];
    assert!(s[(1, 1)].abs() < 1e-8 && s[(2, 2)].abs() < 1e-8, "{s}");
    let matrix_only = last_step(&cube(
        &trans_iso("<fiber type=\"vector\"><vector>0,1,0</vector></fiber>"),
        Sets::Surfaces,
        1.12,
    ))
    .unwrap();
    assert!(s[(0, 0)] > matrix_only.element_stress[0][(0, 0)] + 1.0);
    // FEBio's older form: `<fiber type="user"/>` with the directions in
    // `<ElementData type="fiber">` on the part (FEBio 4 finds the domain of the set's name).
    let user = cube(&trans_iso("<fiber type=\"user\"/>"), Sets::Surfaces, 1.12);
    let fibre_data = |set: &str| {
        user.replace(
            "\t<Boundary>",
            &format!("\t<MeshData>\n\t\t<ElementData type=\"fiber\" elem_set=\"{set}\">\n\t\t\t<e lid=\"1\">2,0,0</e>\n\t\t</ElementData>\n\t</MeshData>\n\t<Boundary>"),
        )
    };
    assert_eq!(
        last_step(&fibre_data("part")).unwrap().displacements,
        vector.displacements
    );
    // An element set that is not a part is refused, as FEBio 4 refuses it.
    assert!(
        matches!(&last_step(&fibre_data("all")), Err(FemError::Input { tag, message, .. }) if tag == "ElementData" && message.contains("part")),
        "{:?}",
        last_step(&fibre_data("all"))
    );
    // It replaces the material's own fibre generator, as FEBio's ParseMaterialFibers does.
    let over_vector = cube(
        &trans_iso("<fiber type=\"vector\"><vector>0,1,0</vector></fiber>"),
        Sets::Surfaces,
        1.12,
    )
    .replace(
        "\t<Boundary>",
        "\t<MeshData>\n\t\t<ElementData type=\"fiber\" elem_set=\"part\">\n\t\t\t<e lid=\"1\">1,0,0</e>\n\t\t</ElementData>\n\t</MeshData>\n\t<Boundary>",
    );
    assert_eq!(
        last_step(&over_vector).unwrap().displacements,
        vector.displacements
    );
    let missing = last_step(&user);
    assert!(
        matches!(&missing, Err(FemError::Input { tag, message, .. }) if tag == "fiber" && message.contains("ElementData")),
        "{missing:?}"
    );
    // A local fibre between coinciding or missing nodes is an input error.
    let text = cube(
        &trans_iso("<fiber type=\"local\"><local>1,9</local></fiber>"),
        Sets::Surfaces,
        1.12,
    );
    assert!(matches!(
        last_step(&text),
        Err(FemError::Input { tag, .. }) if tag == "fiber"
    ));
}

/// A neo-Hookean matrix with a prescribed active contraction (`active`: its type and the
/// orientation elements) as a solid mixture.
fn active_mixture(active: &str, orientation: &str) -> String {
    format!(
        r#"		<material id="1" name="m" type="solid mixture">
			<solid type="neo-Hookean">
				<E>1</E>
				<v>0.3</v>
			</solid>
			<solid type="{active}">
				<T0 lc="1">0.5</T0>
				{orientation}
			</solid>
		</material>"#
    )
}

#[test]
fn prescribed_active_contraction_along_rotated_axes_is_the_isometric_stress() {
    // Held at stretch 1 along x, the cube stays undeformed (the active stress is along x only)
    // and carries σxx = T0 lc(1) = 0.5 whichever way the fibre along x is given: the uniaxial
    // variant along the first material axis (angles θ = 0, φ = 90), or the fiber variant with the
    // local fibre (0, 1, 0) in axes whose second direction is x (a = y, d = x: e2 = (a×d)×a = x).
    for (active, orientation) in [
        (
            "prescribed uniaxial active contraction",
            "<mat_axis type=\"angles\"><theta>0</theta><phi>90</phi></mat_axis>",
        ),
        (
            "prescribed fiber active contraction",
            "<fiber type=\"vector\">0,1,0</fiber><mat_axis type=\"vector\"><a>0,1,0</a><d>1,0,0</d></mat_axis>",
        ),
    ] {
        let step = last_step(&cube(
            &active_mixture(active, orientation),
            Sets::Surfaces,
            1.0,
        ))
        .unwrap();
        let s = step.element_stress[0];
        assert!((s[(0, 0)] - 0.5).abs() < 1e-12, "{active}: σxx {}", s[(0, 0)]);
        assert!(s[(1, 1)].abs() < 1e-12 && s[(2, 2)].abs() < 1e-12, "{active}: {s}");
        assert!(step.displacements.iter().all(|u| u.norm() < 1e-12), "{active}");
    }
    // Across the fibre (trans iso) the active stress pulls the free faces in: σyy = σzz = 0
    // at equilibrium, and the faces y = 1, z = 1 move inward.
    let step = last_step(&cube(
        &active_mixture("prescribed trans iso active contraction", ""),
        Sets::Surfaces,
        1.0,
    ))
    .unwrap();
    let s = step.element_stress[0];
    assert!(s[(1, 1)].abs() < 1e-9 && s[(2, 2)].abs() < 1e-9, "{s}");
    assert!(step.displacements[6].y < -0.05 && step.displacements[6].z < -0.05);
    // Two activated constituents on different curves cannot share the one activation scalar.
    let text = cube(
        &active_mixture("prescribed isotropic active contraction", "").replace(
                "\t\t\t</solid>\n\t\t</material>",
                "\t\t\t</solid>\n\t\t\t<solid type=\"prescribed isotropic active contraction\">\n\t\t\t\t<T0>0.1</T0>\n\t\t\t</solid>\n\t\t</material>",
            ),
        Sets::Surfaces,
        1.0,
    );
    assert!(matches!(
        last_step(&text),
        Err(FemError::Input { tag, .. }) if tag == "material"
    ));
}

#[test]
fn written_active_contractions_read_back_to_the_same_answer() {
    // The writer gives trans iso as isotropic T0 plus fiber −T0 (FEBio input with a fibre map).
    for active in [
        "prescribed trans iso active contraction",
        "prescribed uniaxial active contraction",
        "uncoupled prescribed trans iso active contraction",
    ] {
        let material = if active.starts_with("uncoupled") {
            format!(
                r#"		<material id="1" name="m" type="uncoupled solid mixture">
			<k>20</k>
			<solid type="Mooney-Rivlin"><c1>0.5</c1><c2>0</c2></solid>
			<solid type="{active}"><T0 lc="1">0.5</T0></solid>
		</material>"#
            )
        } else {
            active_mixture(active, "")
        };
        let text = cube(&material, Sets::Surfaces, 1.0);
        let model = parse_feb(&text, "a.feb").unwrap().model;
        let written = fascicle::fem::write_feb(&model, &[]);
        let back = last_step(&written).unwrap();
        let direct = last_step(&text).unwrap();
        for (a, b) in direct.displacements.iter().zip(&back.displacements) {
            assert!((a - b).norm() < 1e-12, "{active}");
        }
        assert!((direct.element_stress[0] - back.element_stress[0]).norm() < 1e-12);
    }
}

/// `text` with a logfile of `entries`.
fn with_log(text: &str, entries: &str) -> String {
    text.replace(
        "</febio_spec>",
        &format!("\t<Output>\n\t\t<logfile>\n{entries}\t\t</logfile>\n\t</Output>\n</febio_spec>"),
    )
}

/// `text` with `data` as its MeshData (after MeshDomains, as FEBio 4 requires).
fn with_mesh_data(text: &str, data: &str) -> String {
    text.replace(
        "\t<Boundary>",
        &format!("\t<MeshData>\n{data}\t</MeshData>\n\t<Boundary>"),
    )
}

#[test]
fn part_names_work_wherever_febio_takes_an_element_set() {
    // The issue's case: a logfile element_data names a part (FEBio 4 makes every named part an
    // element set of its name).
    let text = cube(SVK, Sets::Surfaces, 1.1).replace("name=\"part\"", "name=\"Muscle\"");
    let logged = with_log(
        &text,
        "\t\t\t<element_data data=\"sx;J\" delim=\",\" elem_set=\"Muscle\" file=\"s.txt\"/>\n\t\t\t<node_data data=\"ux\" delim=\",\" node_set=\"cube\" file=\"u.txt\"/>\n",
    );
    let feb = parse_feb(&logged, "cube.feb").unwrap();
    assert_eq!(feb.logs[0].items, vec![0]);
    assert_eq!(feb.logs[0].set.as_deref(), Some("Muscle"));
    // A named node list is a node set of its name.
    assert_eq!(feb.logs[1].items, (0..8).collect::<Vec<_>>());
    // Written back, the part name stays and the file is FEBio input.
    let written = fascicle::fem::write_feb(&feb.model, &feb.logs);
    assert!(written.contains("elem_set=\"Muscle\""));
    let v = fascicle::fem::feb::schema::check(&written, "written.feb");
    assert!(v.is_empty(), "{v:?}");
    assert_eq!(parse_feb(&written, "written.feb").unwrap().logs, feb.logs);
    // `@elem_set:` takes a part as it takes an element set.
    let by_part = text.replace("node_set=\"@surface:x0\"", "node_set=\"@elem_set:Muscle\"");
    let by_set = text.replace("node_set=\"@surface:x0\"", "node_set=\"@elem_set:all\"");
    // (without the pull, which a hold of every node would conflict with)
    let nodes = |t: &str| {
        let a = t.find("<bc name=\"pull\"").unwrap();
        let b = a + t[a..].find("</bc>").unwrap() + "</bc>".len();
        let t = format!("{}{}", &t[..a], &t[b..]);
        parse_feb(&t, "cube.feb").unwrap().model.fixed[0]
            .nodes
            .clone()
    };
    assert_eq!(nodes(&by_part), (0..8).collect::<Vec<_>>());
    assert_eq!(nodes(&by_part), nodes(&by_set));
    // An undefined name is still an error naming it.
    let bad = with_log(
        &text,
        "\t\t\t<element_data data=\"J\" elem_set=\"muscle\" file=\"s.txt\"/>\n",
    );
    match parse_feb(&bad, "cube.feb") {
        Err(FemError::Input { tag, message, .. }) => {
            assert_eq!(tag, "element_data");
            assert!(message.contains("'muscle'"), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
    // FEBio refuses a second element set of a part's name, and so does the reader.
    let twice = text.replace("<ElementSet name=\"all\">", "<ElementSet name=\"Muscle\">");
    assert!(matches!(
        parse_feb(&twice, "cube.feb"),
        Err(FemError::Input { tag, .. }) if tag == "ElementSet"
    ));
}

#[test]
fn febio_4_vec3_maps_give_the_fibres_of_map_fibres() {
    let vector = last_step(&cube(
        &trans_iso("<fiber type=\"vector\"><vector>1,0,0</vector></fiber>"),
        Sets::Surfaces,
        1.12,
    ))
    .unwrap();
    let mapped = cube(
        &trans_iso("<fiber type=\"map\">dirs</fiber>"),
        Sets::Surfaces,
        1.12,
    );
    // FEBio 4's form, over an element set or over the part itself.
    for set in ["all", "part"] {
        let text = with_mesh_data(
            &mapped,
            &format!("\t\t<ElementData name=\"dirs\" elem_set=\"{set}\" data_type=\"vec3\">\n\t\t\t<e lid=\"1\">1,0,0</e>\n\t\t</ElementData>\n"),
        );
        assert_eq!(
            last_step(&text).unwrap().displacements,
            vector.displacements,
            "{set}"
        );
    }
    // The forms FEBio 4 refuses are refused with what to write: `type="vec3"`, a map that
    // leaves elements out, MeshData before MeshDomains; and a missing data_type is a scalar map.
    let refused = |data: &str, text: &str, words: &str| {
        let with = with_mesh_data(text, data);
        match parse_feb(&with, "cube.feb") {
            Err(FemError::Input { message, .. }) => {
                assert!(message.contains(words), "{message}")
            }
            other => panic!("expected an input error for {data}, got {other:?}"),
        }
    };
    refused(
        "\t\t<ElementData type=\"vec3\" name=\"dirs\" elem_set=\"all\">\n\t\t\t<e lid=\"1\">1,0,0</e>\n\t\t</ElementData>\n",
        &mapped,
        "data_type=\"vec3\"",
    );
    refused(
        "\t\t<ElementData name=\"dirs\" elem_set=\"all\">\n\t\t\t<e lid=\"1\">1,0,0</e>\n\t\t</ElementData>\n",
        &mapped,
        "scalar",
    );
    refused(
        "\t\t<ElementData name=\"dirs\" elem_set=\"all\" data_type=\"vec3\">\n\t\t</ElementData>\n",
        &mapped,
        "gives 0 values for the 1 elements",
    );
    let early = mapped.replace(
        "\t<MeshDomains>",
        "\t<MeshData>\n\t</MeshData>\n\t<MeshDomains>",
    );
    let early = early.replacen(
        "\t<MeshData>\n\t</MeshData>",
        "\t<MeshData>\n\t\t<ElementData name=\"dirs\" elem_set=\"all\" data_type=\"vec3\">\n\t\t\t<e lid=\"1\">1,0,0</e>\n\t\t</ElementData>\n\t</MeshData>",
        1,
    );
    match parse_feb(&early, "cube.feb") {
        Err(FemError::Input { tag, message, .. }) => {
            assert_eq!(tag, "MeshData");
            assert!(message.contains("after MeshDomains"), "{message}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// FEBio's rule for a file without `<time_stepper>` (FEBio's TestSuite te01: 4 steps of 0.25):
/// every step is exactly `step_size`, and the first step that fails stops the run, without
/// cut-backs; with a time stepper the same file grows and cuts its steps.
#[test]
fn without_a_time_stepper_steps_are_fixed_and_a_failed_step_stops_the_run() {
    let te01 = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-testsuite/te01.feb"),
    )
    .unwrap();
    assert!(!te01.contains("<time_stepper"));
    let feb = parse_feb(&te01, "te01.feb").unwrap();
    assert!(!feb.model.control.time_stepper);
    let mut times = Vec::new();
    solve(&feb.model, &mut |s: &StepResult| times.push(s.time)).unwrap();
    let expected = [0.0, 0.25, 0.5, 0.75, 1.0];
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (t, e) in times.iter().zip(expected) {
        assert!((t - e).abs() < 1e-12, "{times:?}");
    }

    // A unit cube pushed through itself (ux = -1.5 on x = 1) in one fixed step fails at once.
    let text = cube(
        "<material id=\"1\" name=\"m\" type=\"neo-Hookean\"><E>1</E><v>0.3</v></material>",
        Sets::NodeSets,
        -0.5,
    );
    let fixed = text
        .replacen(
            "<time_steps>5</time_steps>",
            "<time_steps>1</time_steps>",
            1,
        )
        .replacen("<step_size>0.2</step_size>", "<step_size>1</step_size>", 1);
    assert!(!fixed.contains("<time_stepper"));
    let model = parse_feb(&fixed, "cube.feb").unwrap().model;
    assert!(!model.control.time_stepper);
    match solve(&model, &mut |_| {}) {
        Err(FemError::NoConvergence { step, reason, .. }) => {
            assert_eq!(step, 1);
            assert!(reason.contains("no <time_stepper>"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

/// A solve that runs out of iterations without inverting an element says where it is worst: the
/// node with the largest out-of-balance force and the most compressed element around it.
#[test]
fn a_failed_solve_names_the_worst_node_and_element() {
    let text = cube(
        "<material id=\"1\" name=\"m\" type=\"neo-Hookean\"><E>1</E><v>0.3</v></material>",
        Sets::NodeSets,
        -0.5,
    );
    let mut model = parse_feb(&text, "cube.feb").unwrap().model;
    model.control.algorithm = fascicle::fem::Algorithm::Robust;
    model.control.max_iter = 1;
    model.control.polish_iter = 0;
    match solve(&model, &mut |_| {}) {
        Err(FemError::NoConvergence { reason, .. }) => {
            assert!(
                reason.contains("no convergence in 1 iterations; the worst place: node ")
                    && reason.contains("element 1 around it with J = "),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// A node listed twice in one condition's node set is still one condition (FEBio's TestSuite
/// vc02 does this); the same dof held by two conditions is refused.
#[test]
fn a_node_twice_in_one_set_is_one_condition() {
    let mu03 = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-testsuite/mu03.feb"),
    )
    .unwrap();
    let text =
        String::from_utf8_lossy(&mu03).replacen("\t\t\t5, 6, 7, 8\n", "\t\t\t5, 6, 7, 8, 8\n", 1);
    assert!(text.contains("5, 6, 7, 8, 8"));
    assert!(parse_feb(&text, "mu03.feb").is_ok());
    let twice = text.replacen(
        "node_set=\"FixedDisplacement03\" type=\"zero displacement\"",
        "node_set=\"PrescribedBC193\" type=\"zero displacement\"",
        1,
    );
    let e = parse_feb(&twice, "mu03.feb").unwrap_err().to_string();
    assert!(e.contains("already fixed"), "{e}");
}

/// FEBio's algorithm settings are read into `Algorithm::Febio` (FEBio 4's defaults where a file
/// is silent), written back by the writer, and refused where fascicle does not implement them.
#[test]
fn febio_algorithm_settings_are_read_written_and_refused_where_unimplemented() {
    use fascicle::fem::{write_feb, Algorithm, QuasiNewton, Strategy};
    let case_a = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-cases/A_tet4_sym_stretch_act.feb"),
    )
    .unwrap();
    let model = parse_feb(&case_a, "a.feb").unwrap().model;
    assert_eq!(
        model.control.algorithm,
        Algorithm::Febio(QuasiNewton::default())
    );
    let settings = case_a
        .replace(
            "<max_ups>10</max_ups>",
            "<max_ups>4</max_ups><max_buffer_size>2</max_buffer_size><cycle_buffer>0</cycle_buffer><cmax>1000</cmax>",
        )
        .replace("<max_refs>15</max_refs>", "<max_refs>7</max_refs><lsmin>0.05</lsmin><lsiter>3</lsiter><max_residual>1e9</max_residual>")
        .replace("<diverge_reform>1</diverge_reform>", "<diverge_reform>0</diverge_reform>")
        .replace("<aggressiveness>0</aggressiveness>", "<aggressiveness>1</aggressiveness>");
    let want = QuasiNewton {
        max_ups: 4,
        max_buffer_size: 2,
        cycle_buffer: false,
        cmax: 1000.0,
        max_refs: 7,
        lsmin: 0.05,
        lsiter: 3,
        max_residual: 1e9,
        diverge_reform: false,
        aggressiveness: 1,
        ..QuasiNewton::default()
    };
    let model = parse_feb(&settings, "a.feb").unwrap().model;
    assert_eq!(model.control.algorithm, Algorithm::Febio(want));
    let back = parse_feb(&write_feb(&model, &[]), "back.feb")
        .unwrap()
        .model;
    assert_eq!(back.control.algorithm, model.control.algorithm);

    for (ty, strategy) in [
        ("full Newton", Strategy::FullNewton),
        ("modified Newton", Strategy::ModifiedNewton),
    ] {
        let text = case_a.replace(
            "<qn_method type=\"BFGS\">\n\t\t\t\t<max_ups>10</max_ups>\n\t\t\t</qn_method>",
            &format!("<qn_method type=\"{ty}\"/>"),
        );
        let model = parse_feb(&text, "a.feb").unwrap().model;
        let Algorithm::Febio(q) = model.control.algorithm else {
            panic!("{ty}: not FEBio's algorithm");
        };
        assert_eq!((q.strategy, q.max_ups), (strategy, 0), "{ty}");
        // Both reach FEBio's answer to its own tolerances: the final stress within 1e-4.
        let last = |m: &fascicle::fem::Model| {
            let mut s = None;
            solve(m, &mut |r: &StepResult| s = Some(r.element_stress[0])).unwrap();
            s.unwrap()
        };
        let bfgs = last(&parse_feb(&case_a, "a.feb").unwrap().model);
        let other = last(&model);
        assert!(
            (bfgs - other).norm() <= 1e-4 * bfgs.norm(),
            "{ty}: {other} against BFGS {bfgs}"
        );
        let back = parse_feb(&write_feb(&model, &[]), "back.feb")
            .unwrap()
            .model;
        assert_eq!(back.control.algorithm, model.control.algorithm, "{ty}");
    }

    let broyden = case_a.replace("type=\"BFGS\"", "type=\"Broyden\"");
    match parse_feb(&broyden, "a.feb") {
        Err(FemError::Input { tag, message, .. }) => {
            assert_eq!(tag, "qn_method");
            assert!(
                message.contains("'Broyden' is not implemented") && message.contains("--robust"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// The logfiles hold the states FEBio's `output_level` asks for: with a must-point curve on
/// `dtmax`, `OUTPUT_MUST_POINTS` logs the steps that land on its points (not the initial state),
/// `OUTPUT_FINAL` the end state, `OUTPUT_NEVER` nothing; `OUTPUT_MINOR_ITRS` is refused.
#[test]
fn the_logfiles_follow_febios_output_level() {
    let case_a = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-cases/A_tet4_sym_stretch_act.feb"),
    )
    .unwrap();
    let must = case_a
        .replace("<dtmax>0.1</dtmax>", "<dtmax lc=\"3\">0.1</dtmax>")
        .replace(
            "\t</LoadData>",
            "\t\t<load_controller id=\"3\" type=\"loadcurve\">\n\t\t\t<interpolate>STEP</interpolate>\n\t\t\t<extend>CONSTANT</extend>\n\t\t\t<points>\n\t\t\t\t<pt>0,0.1</pt>\n\t\t\t\t<pt>0.55,0.1</pt>\n\t\t\t\t<pt>1.25,0.1</pt>\n\t\t\t\t<pt>2,0.1</pt>\n\t\t\t</points>\n\t\t</load_controller>\n\t</LoadData>",
        );
    let logged = |level: &str| -> Option<Vec<String>> {
        let text = must.replace("OUTPUT_MAJOR_ITRS", level);
        let dir = std::env::temp_dir().join(format!(
            "fascicle-output-level-{}-{level}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let feb = dir.join("a.feb");
        std::fs::write(&feb, text).unwrap();
        fascicle::fem::run_feb_file(&feb, &dir.join("out")).unwrap();
        let log = std::fs::read_to_string(dir.join("out/A_tet4_sym_stretch_act_u1.txt")).ok()?;
        Some(
            log.lines()
                .filter_map(|l| l.strip_prefix("*Time  = "))
                .map(str::to_string)
                .collect(),
        )
    };
    let all = logged("OUTPUT_MAJOR_ITRS").unwrap();
    assert_eq!(all[0], "0");
    for t in ["0.55", "1.25", "2"] {
        assert!(all.iter().any(|x| x == t), "{t} not a step: {all:?}");
    }
    assert_eq!(logged("OUTPUT_MUST_POINTS").unwrap(), ["0.55", "1.25", "2"]);
    assert_eq!(logged("OUTPUT_FINAL").unwrap(), ["2"]);
    assert_eq!(logged("OUTPUT_NEVER"), None);
    let minor = must.replace("OUTPUT_MAJOR_ITRS", "OUTPUT_MINOR_ITRS");
    assert!(matches!(
        parse_feb(&minor, "a.feb"),
        Err(FemError::Input { tag, .. }) if tag == "output_level"
    ));
}
