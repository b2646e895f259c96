//! `fascicle probe` on a closed-form muscle through the binary, as a user runs it: two flat
//! aponeuroses as closed STL slabs (the superficial one's muscle side at y = 20 mm, the deep one's
//! at y = 0), tracts straight from the superficial to the deep aponeurosis with a run of 40 mm
//! along the probe. The probe (60 mm long, along z) sees each whole tract: 3D, linearized and
//! curved 2D length √(20² + 40²) = √2000 mm, pennation atan(20 / 40) against flat lines; a tract
//! half outside the footprint is in the field of view at fraction 0.5 and not present. Shortened
//! to a run of 30 mm (the contracted state) they give √1300 mm and atan(2 / 3). Outputs are the
//! same bytes for any thread count; bad inputs are refused with exit 2, the file and what was
//! expected, and nothing written.

mod common;
use common::{fascicle, s};
use fascicle::formats::csv_points::write_tracts;
use fascicle::formats::stl::write_stl_binary;
use fascicle::mesh::samples::box_surface;
use nalgebra::Vector3;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    common::scratch("probe", name)
}

fn stl(path: &Path, triangles: &[[Vector3<f64>; 3]]) {
    let mut bytes = Vec::new();
    write_stl_binary(&mut bytes, "probe test", triangles).unwrap();
    std::fs::write(path, bytes).unwrap();
}

/// A straight tract of 11 points from the superficial interface at `z0` to the deep one at
/// `z0 + run`.
fn tract(x: f64, z0: f64, run: f64) -> Vec<Vector3<f64>> {
    (0..=10)
        .map(|k| {
            let t = k as f64 / 10.0;
            Vector3::new(x, 20.0 * (1.0 - t), z0 + run * t)
        })
        .collect()
}

/// Three whole tracts under the probe and one that leaves it halfway, with the given run.
fn tracts(run: f64) -> Vec<Vec<Vector3<f64>>> {
    let start = -run / 2.0;
    let mut t: Vec<_> = [-5.0, 0.0, 5.0]
        .iter()
        .map(|&x| tract(x, start, run))
        .collect();
    // From z = 30 - run/2 to 30 + run/2: half of it inside |z| <= 30.
    t.push(tract(0.0, 30.0 - run / 2.0, run));
    t
}

struct Muscle {
    dir: PathBuf,
}

impl Muscle {
    fn new(name: &str) -> Muscle {
        let dir = scratch(name);
        stl(
            &dir.join("superficial.stl"),
            &box_surface([-20.0, 20.0, -50.0], [20.0, 21.0, 50.0]),
        );
        stl(
            &dir.join("deep.stl"),
            &box_surface([-20.0, -1.0, -50.0], [20.0, 0.0, 50.0]),
        );
        std::fs::write(dir.join("relaxed.csv"), write_tracts(&tracts(40.0))).unwrap();
        std::fs::write(dir.join("contracted.csv"), write_tracts(&tracts(30.0))).unwrap();
        std::fs::write(
            dir.join("probe.toml"),
            "[probe]\noffsets_mm = [[0.0, 0.0]]\n",
        )
        .unwrap();
        Muscle { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The command's arguments with `replace` swapped in (flag, value) and `extra` appended.
    fn args(&self, out: &Path, replace: &[(&str, String)], extra: &[&str]) -> Vec<String> {
        let mut a: Vec<(String, String)> = [
            ("--tracts", "relaxed.csv"),
            ("--tracts-contracted", "contracted.csv"),
            ("--superficial", "superficial.stl"),
            ("--deep", "deep.stl"),
            ("--probe", "probe.toml"),
        ]
        .iter()
        .map(|(f, v)| (f.to_string(), s(&self.path(v)).to_string()))
        .collect();
        for (flag, value) in replace {
            match a.iter_mut().find(|(f, _)| f == flag) {
                Some(pair) => pair.1 = value.clone(),
                None => a.push((flag.to_string(), value.clone())),
            }
        }
        let mut out_args = vec!["probe".to_string()];
        for (f, v) in a.into_iter().filter(|(_, v)| !v.is_empty()) {
            out_args.push(f);
            out_args.push(v);
        }
        out_args.extend(["--out".to_string(), s(out).to_string()]);
        out_args.extend(extra.iter().map(|e| e.to_string()));
        out_args
    }

    /// Runs the command into the scratch folder `name` and reads its table.json.
    fn table(&self, name: &str, replace: &[(&str, String)], threads: &str) -> Value {
        let out = self.path(name);
        let o = self.run(&out, replace, threads);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(out.join("table.json")).unwrap()).unwrap()
    }

    fn run(&self, out: &Path, replace: &[(&str, String)], threads: &str) -> Output {
        let args = self.args(out, replace, &["--quiet"]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        fascicle(&refs, threads)
    }
}

/// The corners of the one HEX8 over x in [-20, 20], y in [0, 20], z in [-50, 50], in VTK's and
/// FEBio's node order.
const SHEAR_HEX: [[f64; 3]; 8] = [
    [-20.0, 0.0, -50.0],
    [20.0, 0.0, -50.0],
    [20.0, 20.0, -50.0],
    [-20.0, 20.0, -50.0],
    [-20.0, 0.0, 50.0],
    [20.0, 0.0, 50.0],
    [20.0, 20.0, 50.0],
    [-20.0, 20.0, 50.0],
];

/// The HEX8 of [`SHEAR_HEX`] (moved `shift_z` along z) with
/// the displacement (0, 0, 0.5 y - 5), as an ASCII VTK unstructured grid.
fn shear_vtu(shift_z: f64) -> String {
    let mut points = String::new();
    let mut u = String::new();
    for [x, y, z] in SHEAR_HEX {
        points += &format!("{x} {y} {}\n", z + shift_z);
        u += &format!("0 0 {}\n", 0.5 * y - 5.0);
    }
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"8\" NumberOfCells=\"1\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n{points}</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3 4 5 6 7</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">8</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">12</DataArray>\n</Cells>\n<PointData>\n<DataArray type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n{u}</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n"
    )
}

/// The HEX8 of [`shear_vtu`] as an FEBio input that prescribes the displacement at every node,
/// and a logfile of its solve as FEBio writes `<node_data data="ux;uy;uz">`: a zero step 0 and
/// step 4 at t = 1.
fn shear_feb_and_log() -> (String, String) {
    let mut feb = String::from("<?xml version=\"1.0\"?>\n<febio_spec version=\"4.0\">\n<Module type=\"solid\"/>\n<Control><analysis>STATIC</analysis><time_steps>4</time_steps><step_size>0.25</step_size></Control>\n<Material><material id=\"1\" name=\"m\" type=\"neo-Hookean\"><E>1</E><v>0.3</v></material></Material>\n<Mesh>\n<Nodes name=\"all\">\n");
    let mut log = String::from("*Step  = 0\n*Time  = 0\n*Data  = ux;uy;uz\n");
    for i in 1..=8 {
        log += &format!("{i},0,0,0\n");
    }
    log += "*Step  = 4\n*Time  = 1\n*Data  = ux;uy;uz\n";
    for (i, [x, y, z]) in SHEAR_HEX.iter().enumerate() {
        feb += &format!("<node id=\"{}\">{x},{y},{z}</node>\n", i + 1);
        log += &format!("{},0,0,{}\n", i + 1, 0.5 * y - 5.0);
    }
    // Every node prescribed (x, y held; z ramped to 0.5 y - 5 in four steps): the solve is exact.
    feb += "</Nodes>\n<Elements type=\"hex8\" name=\"muscle\">\n<elem id=\"1\">1,2,3,4,5,6,7,8</elem>\n</Elements>\n<NodeSet name=\"every\">1,2,3,4,5,6,7,8</NodeSet>\n<NodeSet name=\"deep\">1,2,5,6</NodeSet>\n<NodeSet name=\"superficial\">3,4,7,8</NodeSet>\n</Mesh>\n<MeshDomains><SolidDomain name=\"muscle\" mat=\"m\"/></MeshDomains>\n<Boundary>\n<bc name=\"held\" node_set=\"every\" type=\"zero displacement\"><x_dof>1</x_dof><y_dof>1</y_dof><z_dof>0</z_dof></bc>\n<bc name=\"deep\" node_set=\"deep\" type=\"prescribed displacement\"><dof>z</dof><value lc=\"1\">-5</value><relative>0</relative></bc>\n<bc name=\"superficial\" node_set=\"superficial\" type=\"prescribed displacement\"><dof>z</dof><value lc=\"1\">5</value><relative>0</relative></bc>\n</Boundary>\n<LoadData><load_controller id=\"1\" type=\"loadcurve\"><interpolate>LINEAR</interpolate><points><pt>0,0</pt><pt>1,1</pt></points></load_controller></LoadData>\n<Output><logfile><node_data data=\"ux;uy;uz\" delim=\",\" file=\"u.txt\"/></logfile></Output>\n</febio_spec>\n";
    (feb, log)
}

fn close(got: &Value, want: f64, what: &str) {
    let g = got
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: {got} is not a number"));
    assert!(
        (g - want).abs() <= 1e-9 * want.abs().max(1.0),
        "{what}: {g} against {want}"
    );
}

fn summary(s: &Value, n: u64, mean: f64, what: &str) {
    assert_eq!(s["n"].as_u64(), Some(n), "{what}: {s}");
    close(&s["mean"], mean, what);
}

#[test]
fn straight_tracts_between_flat_aponeuroses_give_the_closed_form() {
    let m = Muscle::new("closed");
    let out = m.path("out");
    let o = m.run(&out, &[], "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table.json")).unwrap()).unwrap();
    for (k, want) in [0.0, 10.0, 0.0].iter().enumerate() {
        close(&json["reference_mm"][k], *want, "reference point");
    }
    assert_eq!(json["tracts"].as_u64(), Some(4));
    let placement = &json["placements"][0];
    let (relaxed_fl, relaxed_pa) = (2000f64.sqrt(), 0.5f64.atan());
    let (contracted_fl, contracted_pa) = (1300f64.sqrt(), (2.0f64 / 3.0).atan());
    for method in ["three_d", "linearized"] {
        let t = &placement[method];
        for (state, fl, pa) in [
            ("relaxed", relaxed_fl, relaxed_pa),
            ("contracted", contracted_fl, contracted_pa),
        ] {
            let row = &t[state];
            let what = format!("{method} {state}");
            assert_eq!(row["n_present"].as_u64(), Some(3), "{what}: {row}");
            summary(&row["length_mm"], 3, fl, &format!("{what} FL"));
            summary(&row["pennation_rad"], 3, pa, &format!("{what} PA"));
            // The half-visible tract is in the field of view, of the same length and angle.
            summary(&row["all_length_mm"], 4, fl, &format!("{what} FL in FOV"));
            summary(
                &row["all_pennation_rad"],
                4,
                pa,
                &format!("{what} PA in FOV"),
            );
            close(&row["mean_fraction_in_fov"], 1.0, &what);
        }
        let change = &t["fascicle_change"];
        assert_eq!(change["n"].as_u64(), Some(3), "{method}: {change}");
        close(
            &change["length_mm"],
            contracted_fl - relaxed_fl,
            &format!("{method} change in FL"),
        );
        close(
            &change["pennation_rad"],
            contracted_pa - relaxed_pa,
            &format!("{method} change in PA"),
        );
    }
    let curved = &placement["curved_2d_length_mm"];
    summary(&curved[0], 3, relaxed_fl, "curved 2D relaxed");
    summary(&curved[1], 3, contracted_fl, "curved 2D contracted");
    let lines = &placement["lines"]["relaxed"];
    for side in ["superficial", "deep"] {
        close(&lines[side]["slope"], 0.0, &format!("{side} line slope"));
        close(&lines[side]["r_squared"], 1.0, &format!("{side} line R²"));
    }
    close(
        &lines["superficial"]["intercept"],
        -10.0,
        "superficial depth",
    );
    close(&lines["deep"]["intercept"], 10.0, "deep depth");

    // Per fascicle: the fraction of the fourth tract in the footprint is a half.
    let csv = std::fs::read_to_string(out.join("fascicles_0_0.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name} column in {header:?}"))
    };
    let (c_state, c_fraction) = (col("state"), col("fraction_in_fov"));
    let fractions: Vec<f64> = rows
        .map(|r| r.split(',').collect::<Vec<_>>())
        .filter(|r| r[c_state] == "relaxed")
        .map(|r| r[c_fraction].parse().unwrap())
        .collect();
    assert_eq!(fractions.len(), 4, "{csv}");
    for (i, f) in fractions.iter().enumerate() {
        let want = if i == 3 { 0.5 } else { 1.0 };
        assert!((f - want).abs() < 1e-9, "tract {i}: fraction {f}");
    }
    let table = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(table.starts_with("offset_x_mm,offset_z_mm,method,quantity,state,n,mean,sd\n"));
    for f in [
        "image_0_0_relaxed.svg",
        "image_0_0_relaxed.png",
        "image_0_0_contracted.svg",
        "probe.html",
    ] {
        assert!(out.join(f).is_file(), "{f} not written");
    }

    // Interface points as CSV (the form chapter 4 exports) give the same table; so does one thread.
    let points = |y: f64| {
        let mut s = String::from("x,y,z\n");
        for i in 0..=40 {
            for j in 0..=100 {
                s += &format!("{},{y},{}\n", i as f64 - 20.0, j as f64 - 50.0);
            }
        }
        s
    };
    std::fs::write(m.path("superficial.csv"), points(20.0)).unwrap();
    std::fs::write(m.path("deep.csv"), points(0.0)).unwrap();
    let json_csv = m.table(
        "out_csv",
        &[
            ("--superficial", s(&m.path("superficial.csv")).into()),
            ("--deep", s(&m.path("deep.csv")).into()),
        ],
        "1",
    );
    for method in ["three_d", "linearized"] {
        for state in ["relaxed", "contracted"] {
            let row = &json_csv["placements"][0][method][state];
            summary(
                &row["length_mm"],
                3,
                if state == "relaxed" {
                    relaxed_fl
                } else {
                    contracted_fl
                },
                "CSV surfaces",
            );
        }
    }
    // The contracted state as an FE solution: one HEX8 over the muscle, u_z = 0.5 y - 5 (the
    // superficial side moves 5 mm distally, the deep side 5 mm proximally), interpolated exactly by
    // the trilinear element, carries each run of 40 mm to 30 mm: the same table.
    std::fs::write(m.path("solved.vtu"), shear_vtu(0.0)).unwrap();
    let json_fe = m.table(
        "out_fe",
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("solved.vtu")).into()),
        ],
        "2",
    );
    assert_eq!(
        json_fe["unlocated_points"],
        serde_json::json!({"tracts": 0, "surfaces": 0})
    );
    for method in ["three_d", "linearized"] {
        for state in ["relaxed", "contracted"] {
            for key in ["length_mm", "pennation_rad", "all_length_mm"] {
                let (got, want) = (
                    &json_fe["placements"][0][method][state][key],
                    &json["placements"][0][method][state][key],
                );
                assert_eq!(got["n"], want["n"], "{method} {state} {key}");
                close(
                    &got["mean"],
                    want["mean"].as_f64().unwrap(),
                    &format!("FE {method} {state} {key}"),
                );
            }
        }
    }
    // The same state as an FEBio logfile of the one-HEX8 .feb (its last step is read).
    let (feb, log) = shear_feb_and_log();
    std::fs::write(m.path("solved.feb"), feb).unwrap();
    std::fs::write(m.path("solved.log"), log).unwrap();
    let json_log = m.table(
        "out_log",
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("solved.log")).into()),
            ("--displacement-mesh", s(&m.path("solved.feb")).into()),
        ],
        "2",
    );
    assert_eq!(
        json_log["logged_step"],
        serde_json::json!({"step": 4, "time": 1.0})
    );
    assert_eq!(json_log["placements"], json_fe["placements"]);
    // And the logfile `fascicle fem` writes when it solves that .feb.
    let solve = m.path("solve");
    let o = fascicle(&["fem", s(&m.path("solved.feb")), "--out", s(&solve)], "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json_fem = m.table(
        "out_fem",
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&solve.join("u.txt")).into()),
            ("--displacement-mesh", s(&m.path("solved.feb")).into()),
        ],
        "2",
    );
    assert_eq!(json_fem["logged_step"]["time"], serde_json::json!(1.0));
    assert_eq!(json_fem["placements"], json_fe["placements"]);
    let out_one = m.path("out_one");
    let o = m.run(&out_one, &[], "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["table.csv", "table.json", "fascicles_0_0.csv", "probe.html"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(out_one.join(f)).unwrap(),
            "{f} differs between 2 threads and 1"
        );
    }
}

/// Exit 2, the words expected in the message, and no output folder.
fn refused(m: &Muscle, replace: &[(&str, String)], words: &[&str]) {
    let out = m.path("refused");
    let o = m.run(&out, replace, "2");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{replace:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{replace:?}: '{w}' not in: {err}");
    }
    assert!(!out.exists(), "{replace:?} left {}", out.display());
}

#[test]
fn bad_inputs_are_refused_with_the_file_and_nothing_written() {
    let m = Muscle::new("bad");
    let file = |name: &str, text: &str| {
        std::fs::write(m.path(name), text).unwrap();
        s(&m.path(name)).to_string()
    };
    refused(
        &m,
        &[(
            "--tracts",
            file("nan.csv", "tract,x,y,z\n0,0,20,-20\n0,NaN,0,20\n"),
        )],
        &["nan.csv:3", "finite"],
    );
    refused(
        &m,
        &[(
            "--tracts",
            file("short.csv", "tract,x,y,z\n0,0,20,-20\n0,0,0,20\n1,0,10,0\n"),
        )],
        &[
            "short.csv",
            "tract 1 has 1 points",
            "at least two distinct points",
        ],
    );
    // An open surface: the box without its last face.
    let mut open = box_surface([-20.0, 20.0, -50.0], [20.0, 21.0, 50.0]);
    open.truncate(10);
    stl(&m.path("open.stl"), &open);
    refused(
        &m,
        &[("--superficial", s(&m.path("open.stl")).into())],
        &["open.stl", "open"],
    );
    refused(
        &m,
        &[("--deep", file("empty.stl", ""))],
        &["empty.stl", "the file is empty"],
    );
    refused(
        &m,
        &[(
            "--probe",
            file("far.toml", "[probe]\noffsets_mm = [[500.0, 0.0]]\n"),
        )],
        &[
            "far.toml",
            "is the probe over the muscle?",
            "[0.000, 10.000, 0.000] mm",
        ],
    );
    refused(
        &m,
        &[(
            "--probe",
            file("typo.toml", "[probe]\noffset_mm = [[0.0, 0.0]]\n"),
        )],
        &["typo.toml", "`probe.offset_mm`", "known keys"],
    );
    refused(
        &m,
        &[(
            "--probe",
            file(
                "twice.toml",
                "[probe]\noffsets_mm = [[0.0, 0.0], [0.0, 0.0]]\n",
            ),
        )],
        &["twice.toml", "offsets_mm", "distinct"],
    );
    refused(
        &m,
        &[(
            "--probe",
            file("length.toml", "[probe]\nlength_mm = -60.0\n"),
        )],
        &["length.toml", "length_mm"],
    );
    refused(
        &m,
        &[(
            "--probe",
            file(
                "refit.toml",
                "[probe]\n[analysis]\ncontracted_lines = \"refit\"\n",
            ),
        )],
        &["refit.toml", "--superficial-contracted"],
    );
    let metres: Vec<Vec<Vector3<f64>>> = tracts(40.0)
        .into_iter()
        .map(|t| t.into_iter().map(|p| p * 1e-3).collect())
        .collect();
    std::fs::write(m.path("metres.csv"), write_tracts(&metres)).unwrap();
    refused(
        &m,
        &[("--tracts", s(&m.path("metres.csv")).into())],
        &["metres.csv", "--units m"],
    );
    let mut fewer = tracts(30.0);
    fewer.pop();
    std::fs::write(m.path("fewer.csv"), write_tracts(&fewer)).unwrap();
    refused(
        &m,
        &[("--tracts-contracted", s(&m.path("fewer.csv")).into())],
        &["fewer.csv", "3 tracts", "4"],
    );
    refused(
        &m,
        &[(
            "--pennation",
            file(
                "pennation.csv",
                "tract,relaxed_deg,contracted_deg\n0,20,30\n",
            ),
        )],
        &["pennation.csv", "one per tract"],
    );
    refused(
        &m,
        &[("--tracts", s(&m.path("none.csv")).into())],
        &["none.csv"],
    );
    let (feb, log) = shear_feb_and_log();
    std::fs::write(m.path("short.feb"), feb).unwrap();
    std::fs::write(
        m.path("short.log"),
        log.lines()
            .filter(|l| !l.starts_with("8,"))
            .collect::<Vec<_>>()
            .join("\n"),
    )
    .unwrap();
    refused(
        &m,
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("short.log")).into()),
            ("--displacement-mesh", s(&m.path("short.feb")).into()),
        ],
        &["short.log", "node 8", "no displacement in the last step"],
    );
    refused(
        &m,
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("short.log")).into()),
        ],
        &["short.log", "--displacement-mesh"],
    );
    std::fs::write(m.path("elsewhere.vtu"), shear_vtu(200.0)).unwrap();
    refused(
        &m,
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("elsewhere.vtu")).into()),
        ],
        &["elsewhere.vtu", "tract 0 has no point inside this mesh"],
    );
    std::fs::write(
        m.path("no_u.vtu"),
        shear_vtu(0.0).replace("Name=\"displacement\"", "Name=\"velocity\""),
    )
    .unwrap();
    refused(
        &m,
        &[
            ("--tracts-contracted", String::new()),
            ("--displacement", s(&m.path("no_u.vtu")).into()),
        ],
        &["no_u.vtu", "no point data 'displacement'"],
    );
}
