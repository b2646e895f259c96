//! The own-muscle commands (`fascicle fibres`, `fascicle tracts`) on closed-form cases through the
//! binary, as a user runs them: the parallelogram slab of FIBRE-FIELDS.md, meshed with HEX8 and
//! with TET4, written as a Gmsh 4.1 file, as an FEBio file and as meshio's `.vtu` (surfaces by
//! their physical tag), gives straight fibres of length
//! √(T² + Δ²) at atan(T / Δ); the 1 / 0 potential on a box's opposite faces gives fibres normal
//! to them, of length T; the `.feb` the command writes runs in `fascicle fem`; outputs are the
//! same bytes for any thread count; bad inputs are refused with exit 2, the file and what was
//! expected, and nothing written.

mod common;
use common::{fascicle, s};
use fascicle::flow::Formulation;
use fascicle::formats::{msh, VolumeMesh};
use fascicle::mesh::samples::{parallelogram_slab, SLAB_INSERTION, SLAB_ORIGIN};
use std::path::{Path, PathBuf};
use std::process::Output;

const SIZE: [f64; 3] = [20.0, 10.0, 60.0];
const OFFSET: f64 = 30.0;

fn scratch(name: &str) -> PathBuf {
    common::scratch("own", name)
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The columns of tracts.csv by header name.
fn column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| h.starts_with(name)).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().to_string())
        .collect()
}

fn fibres_then_tracts(mesh: &Path, dir: &Path, threads: &str) -> (String, Vec<u8>) {
    fibres_then_tracts_between(mesh, dir, threads, SLAB_ORIGIN, SLAB_INSERTION)
}

fn fibres_then_tracts_between(
    mesh: &Path,
    dir: &Path,
    threads: &str,
    origin: &str,
    insertion: &str,
) -> (String, Vec<u8>) {
    let f = dir.join("fibres");
    ok(&fascicle(
        &[
            "fibres",
            s(mesh),
            "--origin",
            origin,
            "--insertion",
            insertion,
            "--out",
            s(&f),
            "--quiet",
        ],
        threads,
    ));
    let t = dir.join("tracts");
    ok(&fascicle(
        &[
            "tracts",
            s(mesh),
            s(&f.join("fibres.vtu")),
            "--origin",
            origin,
            "--insertion",
            insertion,
            "--seeds",
            "origin:4",
            "--out",
            s(&t),
            "--quiet",
        ],
        threads,
    ));
    (
        std::fs::read_to_string(t.join("tracts.csv")).unwrap(),
        std::fs::read(f.join("fibres.vtu")).unwrap(),
    )
}

fn assert_closed_form(csv: &str) {
    let (t, d) = (SIZE[1], OFFSET);
    let length = (t * t + d * d).sqrt();
    let angle = (t / d).atan().to_degrees();
    let complete = column(csv, "complete");
    assert!(
        complete.len() >= 20 && complete.iter().all(|c| c == "true"),
        "{csv}"
    );
    for l in column(csv, "length_mm") {
        let l: f64 = l.parse().unwrap();
        assert!(
            (l - length).abs() < 1e-7 * length,
            "length {l} against {length}"
        );
    }
    for name in [
        "pennation_origin_deg",
        "pennation_insertion_deg",
        "pennation_chord_deg",
    ] {
        for a in column(csv, name) {
            let a: f64 = a.parse().unwrap();
            assert!((a - angle).abs() < 1e-6, "{name} {a} against {angle}");
        }
    }
}

#[test]
fn the_parallelogram_slab_gives_its_closed_form_through_the_commands() {
    for (name, tets) in [("hex8", false), ("tet4", true)] {
        let dir = scratch(&format!("slab-{name}"));
        let mesh = dir.join("slab.msh");
        std::fs::write(
            &mesh,
            msh::write(&parallelogram_slab([4, 3, 12], SIZE, OFFSET, tets)),
        )
        .unwrap();
        let (csv, vtu) = fibres_then_tracts(&mesh, &dir, "2");
        assert_closed_form(&csv);
        // The same bytes on one thread.
        let again = dir.join("again");
        std::fs::create_dir_all(&again).unwrap();
        let (csv1, vtu1) = fibres_then_tracts(&mesh, &again, "1");
        assert_eq!(
            (csv1, vtu1),
            (csv, vtu),
            "{name}: outputs depend on the thread count"
        );
        // The written .feb is an FEBio model the FE core runs (no load: zero displacement).
        let out = fascicle(
            &[
                "fem",
                s(&dir.join("fibres/fibres.feb")),
                "--out",
                s(&dir.join("fem")),
            ],
            "2",
        );
        ok(&out);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let norm: f64 = stdout
            .trim_end()
            .rsplit("norm: ")
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(norm.abs() < 1e-9, "{stdout}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The slab as FEBio input: `<Nodes>`, `<Elements type="hex8">`, two `<Surface>`s of quad4.
fn slab_feb(mesh: &VolumeMesh) -> String {
    let mut x = String::from("<?xml version=\"1.0\"?>\n<febio_spec version=\"4.0\">\n<Module type=\"solid\"/>\n<Material><material id=\"1\" name=\"m\" type=\"neo-Hookean\"><E>1</E><v>0.3</v></material></Material>\n<Mesh>\n<Nodes name=\"all\">\n");
    for (i, p) in mesh.nodes.iter().enumerate() {
        x += &format!(
            "<node id=\"{}\">{:?},{:?},{:?}</node>\n",
            i + 1,
            p.x,
            p.y,
            p.z
        );
    }
    x += "</Nodes>\n<Elements type=\"hex8\" name=\"muscle\">\n";
    for (i, c) in mesh.cells.iter().enumerate() {
        let ids: Vec<String> = c.nodes.iter().map(|n| (n + 1).to_string()).collect();
        x += &format!("<elem id=\"{}\">{}</elem>\n", i + 1, ids.join(","));
    }
    x += "</Elements>\n";
    for (name, facets) in &mesh.surfaces {
        x += &format!("<Surface name=\"{name}\">\n");
        for (i, f) in facets.iter().enumerate() {
            let ids: Vec<String> = f.iter().map(|n| (n + 1).to_string()).collect();
            x += &format!("<quad4 id=\"{}\">{}</quad4>\n", i + 1, ids.join(","));
        }
        x += "</Surface>\n";
    }
    x + "</Mesh>\n<MeshDomains><SolidDomain name=\"muscle\" mat=\"m\"/></MeshDomains>\n</febio_spec>\n"
}

/// The slab written as `text` to `file` in the scratch folder `dir` gives the closed form
/// through `fibres` and `tracts` between the surfaces `origin` and `insertion`.
fn closed_form_from(dir: &str, file: &str, text: &str, origin: &str, insertion: &str) {
    let dir = scratch(dir);
    let mesh = dir.join(file);
    std::fs::write(&mesh, text).unwrap();
    let (csv, _) = fibres_then_tracts_between(&mesh, &dir, "2", origin, insertion);
    assert_closed_form(&csv);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_febio_mesh_with_named_surfaces_gives_the_same_closed_form() {
    let slab = parallelogram_slab([4, 3, 12], SIZE, OFFSET, false);
    closed_form_from(
        "slab-feb",
        "slab.feb",
        &slab_feb(&slab),
        SLAB_ORIGIN,
        SLAB_INSERTION,
    );
}

#[test]
fn the_potential_on_opposite_faces_gives_normal_fibres_of_the_thickness() {
    let mesh = parallelogram_slab([3, 4, 6], [12.0, 8.0, 30.0], 0.0, true);
    let file = Path::new("box.msh");
    let labelled = fascicle::own_muscle::label(mesh, file, SLAB_ORIGIN, SLAB_INSERTION).unwrap();
    let run = fascicle::own_muscle::fibres::solve(labelled, Formulation::Potential, file).unwrap();
    for f in &run.cell_fibres {
        assert!(
            (f - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9,
            "{f}"
        );
    }
    let field =
        fascicle::own_muscle::tracts::field_from_file(&run.labelled, &run.field_file(), file)
            .unwrap();
    let seeds = fascicle::own_muscle::tracts::Seeds::Origin(None).points(&run.labelled, &field);
    let tracts = fascicle::own_muscle::tracts::trace(&field, &seeds, 2.0, 1000.0);
    let rows = fascicle::own_muscle::tracts::measure(&field, &run.labelled, &seeds, &tracts, 3);
    assert_eq!(rows.len(), 2 * 3 * 6);
    for r in rows {
        assert!(r.complete);
        assert!((r.length_mm - 8.0).abs() < 1e-8 + 1e-3, "{}", r.length_mm); // seeds 1 µm inside
        assert!(
            (r.pennation_chord_deg - 90.0).abs() < 1e-6,
            "{}",
            r.pennation_chord_deg
        );
    }
}

/// Exit 2, the words expected in the message, and no output folder.
fn refused(args: &[&str], out: &Path, words: &[&str]) {
    let o = fascicle(args, "2");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: '{w}' not in: {err}");
    }
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn bad_inputs_are_refused_with_the_file_and_nothing_written() {
    let dir = scratch("bad");
    let mesh = dir.join("slab.msh");
    let slab = parallelogram_slab([2, 2, 4], SIZE, OFFSET, false);
    std::fs::write(&mesh, msh::write(&slab)).unwrap();
    let out = dir.join("out");
    let o = s(&out);
    let refuse_fibres = |mesh: &str, origin: &str, insertion: &str, words: &[&str]| {
        let args = [
            "fibres",
            mesh,
            "--origin",
            origin,
            "--insertion",
            insertion,
            "--out",
            o,
        ];
        refused(&args, &out, words)
    };
    refuse_fibres(
        s(&mesh),
        "tendon",
        SLAB_INSERTION,
        &[
            "slab.msh",
            "--origin 'tendon' is not a surface",
            "'superficial_aponeurosis'",
        ],
    );
    refuse_fibres(
        s(&mesh),
        SLAB_ORIGIN,
        SLAB_ORIGIN,
        &["expected two surfaces"],
    );
    let mut metres = slab.clone();
    metres.nodes.iter_mut().for_each(|p| *p *= 1e-3);
    let in_m = dir.join("metres.msh");
    std::fs::write(&in_m, msh::write(&metres)).unwrap();
    refuse_fibres(
        s(&in_m),
        SLAB_ORIGIN,
        SLAB_INSERTION,
        &["metres.msh", "0.0900 mm across", "--units m"],
    );
    let v2 = dir.join("v2.msh");
    std::fs::write(&v2, msh::write(&slab).replacen("4.1 0 8", "2.2 0 8", 1)).unwrap();
    refuse_fibres(
        s(&v2),
        SLAB_ORIGIN,
        SLAB_INSERTION,
        &["v2.msh:2:", "expected 4.1"],
    );
    refuse_fibres(s(&dir.join("none.msh")), "a", "b", &["none.msh"]);
    // With a field written, the tracts' own inputs.
    ok(&fascicle(
        &[
            "fibres",
            s(&in_m),
            "--units",
            "m",
            "--origin",
            SLAB_ORIGIN,
            "--insertion",
            SLAB_INSERTION,
            "--out",
            s(&dir.join("f")),
            "--quiet",
        ],
        "2",
    ));
    let vtu = dir.join("f/fibres.vtu");
    let seeds = dir.join("seeds.csv");
    std::fs::write(&seeds, "x,y,z\n10,5,30\n500,5,30\n").unwrap();
    let tracts = |extra: &[&str]| {
        let mut a = vec![
            "tracts",
            s(&mesh),
            s(&vtu),
            "--origin",
            SLAB_ORIGIN,
            "--insertion",
            SLAB_INSERTION,
            "--out",
            o,
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&str], words: &[&str]| {
        let args = tracts(extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&refs, &out, words);
    };
    run(
        &["--seeds", s(&seeds)],
        &["(500, 5, 30) mm lies outside the muscle"],
    );
    run(&["--seeds", "grid:0"], &["'0' is not a spacing"]);
    run(&["--seeds", "grid:0.001"], &["the limit is 1e6"]);
    run(&["--max-step-mm=0"], &["--max-step-mm 0 is not a step"]);
    // The field of another mesh.
    let other = dir.join("other.msh");
    std::fs::write(
        &other,
        msh::write(&parallelogram_slab([3, 2, 4], SIZE, OFFSET, false)),
    )
    .unwrap();
    let args = vec![
        "tracts",
        s(&other),
        s(&vtu),
        "--origin",
        SLAB_ORIGIN,
        "--insertion",
        SLAB_INSERTION,
        "--out",
        o,
    ];
    refused(&args, &out, &["fibres.vtu", "is not the mesh given"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The slab's cells as VTK lists them, (VTK type, Gmsh physical tag, nodes): the volume (tag 1),
/// then the origin's (2) and the insertion's (3) facets.
fn vtk_cells(mesh: &VolumeMesh) -> Vec<(u8, u32, &Vec<usize>)> {
    let mut cells: Vec<(u8, u32, &Vec<usize>)> = Vec::new();
    for c in &mesh.cells {
        cells.push((if c.nodes.len() == 8 { 12 } else { 10 }, 1, &c.nodes));
    }
    for (name, tag) in [(SLAB_ORIGIN, 2), (SLAB_INSERTION, 3)] {
        for f in &mesh.surfaces[name] {
            cells.push((if f.len() == 4 { 9 } else { 5 }, tag, f));
        }
    }
    cells
}

/// The slab as meshio writes a Gmsh mesh to ASCII `.vtu` (`binary=False`): a comment, the points
/// one `{:.11e}` value per line, volume cells and the two named surfaces' quads as cells, the
/// physical tag (1 the muscle, 2 the origin, 3 the insertion) as `gmsh:physical`.
fn slab_vtu(mesh: &VolumeMesh) -> String {
    let cells = vtk_cells(mesh);
    let join = |v: Vec<String>| v.join(" ");
    let mut offset = 0;
    let offsets: Vec<String> = cells
        .iter()
        .map(|(_, _, n)| {
            offset += n.len();
            offset.to_string()
        })
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<!--This file was created by meshio v5.3.5-->\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n<Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n{}\n</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n{}\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n{}\n</DataArray>\n<DataArray type=\"Int64\" Name=\"types\" format=\"ascii\">\n{}\n</DataArray>\n</Cells>\n<CellData>\n<DataArray type=\"Int64\" Name=\"gmsh:physical\" format=\"ascii\">\n{}\n</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n",
        mesh.nodes.len(),
        cells.len(),
        mesh.nodes
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .map(|v| format!("{v:.11e}"))
            .collect::<Vec<_>>()
            .join("\n"),
        join(cells.iter().flat_map(|(_, _, n)| n.iter().map(|i| i.to_string())).collect()),
        offsets.join(" "),
        join(cells.iter().map(|(t, _, _)| t.to_string()).collect()),
        join(cells.iter().map(|(_, tag, _)| tag.to_string()).collect()),
    )
}

#[test]
fn a_vtu_mesh_from_meshio_gives_the_same_closed_form() {
    for (name, tets) in [("hex8", false), ("tet4", true)] {
        let slab = parallelogram_slab([4, 3, 12], SIZE, OFFSET, tets);
        closed_form_from(
            &format!("slab-vtu-{name}"),
            "slab.vtu",
            &slab_vtu(&slab),
            "2",
            "3",
        );
    }
}

/// The bundled slab converted by meshio with its defaults (zlib-compressed inline binary): the
/// closed form again, surfaces named by their Gmsh physical tags (superficial 2, deep 1).
#[test]
fn the_bundled_slab_as_meshio_writes_it_gives_the_closed_form() {
    let dir = scratch("slab-meshio");
    let mesh =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/meshio/pennate_slab.vtu");
    let (csv, _) = fibres_then_tracts_between(&mesh, &dir, "2", "2", "1");
    assert_closed_form(&csv);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The slab as meshio writes a legacy VTK 4.2 ASCII file: `CELLS` with a count before each cell,
/// the physical tag as a `FIELD` array `gmsh:physical`.
fn slab_vtk(mesh: &VolumeMesh) -> String {
    let cells = vtk_cells(mesh);
    let size: usize = cells.iter().map(|(_, _, n)| n.len() + 1).sum();
    let mut s = format!(
        "# vtk DataFile Version 4.2\nwritten by meshio v5.3.5\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n",
        mesh.nodes.len()
    );
    for p in &mesh.nodes {
        s += &format!("{:?} {:?} {:?}\n", p.x, p.y, p.z);
    }
    s += &format!("CELLS {} {size}\n", cells.len());
    for (_, _, n) in &cells {
        s += &format!("{}\n", n.len());
        for i in n.iter() {
            s += &format!("{i}\n");
        }
    }
    s += &format!("CELL_TYPES {}\n", cells.len());
    for (t, _, _) in &cells {
        s += &format!("{t}\n");
    }
    s += &format!(
        "CELL_DATA {}\nFIELD FieldData 1\ngmsh:physical 1 {} long\n",
        cells.len(),
        cells.len()
    );
    let tags: Vec<String> = cells.iter().map(|(_, t, _)| t.to_string()).collect();
    s + &tags.join(" ") + "\n"
}

#[test]
fn a_legacy_vtk_mesh_gives_the_same_closed_form() {
    let slab = parallelogram_slab([4, 3, 12], SIZE, OFFSET, true);
    closed_form_from("slab-vtk", "slab.vtk", &slab_vtk(&slab), "2", "3");
}
