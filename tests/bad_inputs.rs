//! A corpus of malformed inputs (issue 18): `.feb` files for `fascicle fem` and chapter folders
//! for `fascicle build --chapters-dir`, each run through the binary. Every one must exit 2, name
//! the file and the line or key, quote no more than a short excerpt of a bad value, and leave no
//! output folder behind; none may panic, hang (each run is bounded at 120 s) or exit 0. A
//! bounded mutation test over the shared `.feb` cases follows: a few hundred mutants from a
//! fixed seed, each parsed in-process, none may panic.
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fascicle-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with `args`, killed after 120 s (a bound on a hang, not a timing assertion).
fn run(args: &[&std::ffi::OsStr]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("fascicle {args:?} did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// What is wrong with a run that should have refused its input: not exit 2, a word of `expect`
/// missing from stderr, or an `out` folder left behind (empty when the refusal is right).
fn refusal_problems(o: &Output, expect: &[&str], out: &Path) -> Vec<String> {
    let stderr = String::from_utf8_lossy(&o.stderr);
    let mut why = Vec::new();
    if o.status.code() != Some(2) {
        why.push(format!("exit {:?}", o.status.code()));
    }
    for e in expect {
        if !stderr.contains(e) {
            why.push(format!("no {e:?}"));
        }
    }
    if out.exists() {
        why.push("left its --out folder".into());
    }
    why
}

fn reference(name: &str) -> String {
    let path = root().join("tests/reference").join(name);
    String::from_utf8_lossy(&std::fs::read(path).unwrap()).into_owned()
}

/// mu03 (one muscle-material HEX8) with a logfile request, the base of most `.feb` cases.
fn base() -> String {
    reference("febio-testsuite/mu03.feb").replace(
        "\t<Output>\n",
        "\t<Output>\n\t\t<logfile>\n\t\t\t<node_data data=\"ux;uy;uz\" file=\"u.txt\"/>\n\t\t</logfile>\n",
    )
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "the base holds {from:?}");
    text.replacen(from, to, 1)
}

/// One malformed `.feb`: its bytes and what the message must contain (the line as `:N:` where
/// it is known, and a word of the expectation).
struct FebCase {
    name: &'static str,
    bytes: Vec<u8>,
    expect: Vec<String>,
}

fn case(name: &'static str, text: String, expect: &[&str]) -> FebCase {
    FebCase {
        name,
        bytes: text.into_bytes(),
        expect: expect.iter().map(|s| s.to_string()).collect(),
    }
}

fn line_of(text: &str, needle: &str) -> String {
    let i = text.find(needle).unwrap_or_else(|| panic!("{needle:?}"));
    format!(":{}:", text[..i].matches('\n').count() + 1)
}

fn feb_cases() -> Vec<FebCase> {
    let b = base();
    let with = |from: &str, to: &str| replace_once(&b, from, to);
    let at = |needle: &str| line_of(&b, needle);
    let coupled = reference("febio-cases/D_apo_coupled.feb");
    let mr = reference("febio-cases/D_apo_uc_MR.feb");
    let nh_line = |needle: &str| line_of(&coupled, needle);
    let mut cases = vec![
        case(
            "unknown control setting",
            with("<analysis>", "<warp_drive>9</warp_drive><analysis>"),
            &[&at("<analysis>"), "warp_drive"],
        ),
        case(
            "second root element",
            b.clone() + "<febio_spec version=\"4.0\"></febio_spec>\n",
            &["second root"],
        ),
        case(
            "nesting 100000 deep",
            "<febio_spec version=\"4.0\">".to_string() + &"<a>".repeat(100_000),
            &[":1:", "deeper than"],
        ),
        case(
            "no mesh at all",
            "<febio_spec version=\"4.0\">\n<Module type=\"solid\"/>\n</febio_spec>\n".into(),
            &["no nodes"],
        ),
        case(
            "nodes but no elements",
            {
                let s = with("\t\t<Elements type=\"hex8\" name=\"Part8\">\n\t\t\t<elem id=\"1\">1,5,7,3,2,6,8,4</elem>\n\t\t</Elements>\n", "");
                let s = replace_once(&s, "\t\t<ElementSet name=\"unnamed_set01\">\n\t\t\t1\n\t\t</ElementSet>\n", "");
                replace_once(&s, "\t\t<SolidDomain name=\"Part8\" mat=\"Material 1\"/>\n", "")
            },
            &["no elements"],
        ),
        case(
            "load curve without points",
            with("\t\t\t\t<pt>0,0</pt>\n\t\t\t\t<pt>1,0.2</pt>\n", ""),
            &[&at("<load_controller"), "no points"],
        ),
        case("negative g1", with("<g1>500</g1>", "<g1>-500</g1>"), &[&at("<g1>"), "g1 > 0"]),
        case("zero g2", with("<g2>500</g2>", "<g2>0</g2>"), &[&at("<g2>"), "g2 > 0"]),
        case("negative p1", with("<p1>0.05</p1>", "<p1>-0.05</p1>"), &[&at("<p1>"), ">= 0"]),
        case("negative smax", with("<smax>300000</smax>", "<smax>-1</smax>"), &[&at("<smax>"), ">= 0"]),
        case("zero Lofl", with("<Lofl>1</Lofl>", "<Lofl>0</Lofl>"), &[&at("<Lofl>"), "Lofl > 0"]),
        case("zero lam_max", with("<lam_max>1.4</lam_max>", "<lam_max>0</lam_max>"), &[&at("<lam_max>"), "lam_max > 0"]),
        case("negative bulk modulus", with("<k>1e+07</k>", "<k>-1e+07</k>"), &[&at("<k>"), "negative"]),
        case("zero bulk modulus", with("<k>1e+07</k>", "<k>0</k>"), &[&at("<k>"), "k > 0"]),
        case("no bulk modulus", with("\t\t\t<k>1e+07</k>\n", ""), &["k > 0"]),
        case(
            "neo-Hookean v = 0.5",
            replace_once(&coupled, "<v>0</v>", "<v>0.5</v>"),
            &[&nh_line("<v>0</v>"), "v < 0.5"],
        ),
        case(
            "neo-Hookean v = 0.7",
            replace_once(&coupled, "<v>0</v>", "<v>0.7</v>"),
            &[&nh_line("<v>0</v>"), "v < 0.5"],
        ),
        case(
            "neo-Hookean negative E",
            replace_once(&coupled, "<E>1000</E>", "<E>-1000</E>"),
            &[&nh_line("<E>1000</E>"), "E > 0"],
        ),
        case(
            "Mooney-Rivlin c1 = c2 = 0",
            replace_once(&mr, "<c1>250</c1>", "<c1>0</c1>"),
            &[&line_of(&mr, "<c1>250</c1>"), "c1 + c2 > 0"],
        ),
        case("zero time steps", with("<time_steps>10</time_steps>", "<time_steps>0</time_steps>"), &[&at("<time_steps>"), "time_steps"]),
        case("10^9 time steps", with("<time_steps>10</time_steps>", "<time_steps>1000000000</time_steps>"), &[&at("<time_steps>"), "100000"]),
        case("time steps beyond usize", with("<time_steps>10</time_steps>", "<time_steps>18446744073709551616</time_steps>"), &[&at("<time_steps>"), "malformed integer"]),
        case("zero step size", with("<step_size>0.1</step_size>", "<step_size>0</step_size>"), &[&at("<step_size>"), "> 0"]),
        case("negative step size", with("<step_size>0.1</step_size>", "<step_size>-0.1</step_size>"), &[&at("<step_size>"), "> 0"]),
        case("10^12 retries", with("<max_retries>5</max_retries>", "<max_retries>1000000000000</max_retries>"), &[&at("<max_retries>"), "max_retries"]),
        case("cutback above one", with("<cutback>0.5</cutback>", "<cutback>1.5</cutback>"), &[&at("<cutback>"), "(0, 1)"]),
        case("negative dtmin", with("<dtmin>0.01</dtmin>", "<dtmin>-1</dtmin>"), &[&at("<dtmin>"), "dtmin"]),
        case(
            "no convergence criterion",
            {
                let s = with("<dtol>0.001</dtol>", "<dtol>0</dtol>");
                replace_once(&s, "<etol>0.01</etol>", "<etol>0</etol>")
            },
            &["no convergence criterion"],
        ),
        case("negative lstol", with("<lstol>0.9</lstol>", "<lstol>-1</lstol>"), &[&at("<lstol>"), ">= 0"]),
        case(
            "zero-volume element",
            with("<node id=\"8\">0.5,0.5,1</node>", "<node id=\"8\">0.5,0.5,0</node>")
                .replacen("<node id=\"2\">-0.5,-0.5,1</node>", "<node id=\"2\">-0.5,-0.5,0</node>", 1)
                .replacen("<node id=\"4\">-0.5,0.5,1</node>", "<node id=\"4\">-0.5,0.5,0</node>", 1)
                .replacen("<node id=\"6\">0.5,-0.5,1</node>", "<node id=\"6\">0.5,-0.5,0</node>", 1),
            &[&at("<elem id=\"1\">"), "zero volume"],
        ),
        case("repeated node", with("1,5,7,3,2,6,8,4", "1,5,7,3,2,6,8,8"), &[&at("<elem id=\"1\">"), "twice"]),
        case("inverted element", with("1,5,7,3,2,6,8,4", "2,6,8,4,1,5,7,3"), &[&at("<elem id=\"1\">"), "inverted"]),
        case("seven nodes on a hex8", with("1,5,7,3,2,6,8,4", "1,5,7,3,2,6,8"), &[&at("<elem id=\"1\">"), "hex8 expects 8"]),
        case("unsupported element type", with("type=\"hex8\"", "type=\"tet10\""), &[&at("<Elements"), "tet10"]),
        case("element with a missing node", with("1,5,7,3,2,6,8,4", "1,5,7,3,2,6,8,99"), &[&at("<elem id=\"1\">"), "node 99"]),
        case("node set with a missing node", with("\t\t\t1, 3, 5, 7\n", "\t\t\t1, 3, 5, 77\n"), &[&at("<NodeSet name=\"FixedDisplacement01\">"), "node 77"]),
        case("NaN coordinate", with("<node id=\"1\">-0.5,-0.5,0</node>", "<node id=\"1\">nan,-0.5,0</node>"), &[&at("<node id=\"1\">"), "finite"]),
        case("infinite coordinate", with("<node id=\"1\">-0.5,-0.5,0</node>", "<node id=\"1\">inf,-0.5,0</node>"), &[&at("<node id=\"1\">"), "finite"]),
        case("two coordinates", with("<node id=\"1\">-0.5,-0.5,0</node>", "<node id=\"1\">-0.5,-0.5</node>"), &[&at("<node id=\"1\">"), "3 comma-separated"]),
        case(
            "a 1 MiB node id",
            with("<node id=\"1\">", &format!("<node id=\"{}\">", "7".repeat(1 << 20))),
            &[&at("<node id=\"1\">"), "characters)"],
        ),
        case("undefined load curve", with("<value lc=\"1\">", "<value lc=\"9\">"), &[&at("<value lc=\"1\">"), "load curve 9"]),
        case("duplicate load curve id", with("\t</LoadData>", "\t\t<load_controller id=\"1\" type=\"loadcurve\"><points><pt>0,0</pt></points></load_controller>\n\t</LoadData>"), &["duplicate load curve id 1"]),
        case("decreasing load curve times", with("<pt>1,0.2</pt>", "<pt>-1,0.2</pt>"), &[&at("<load_controller"), "increase"]),
        case("two Control sections", with("\t<Globals>", "\t<Control><time_steps>3</time_steps></Control>\n\t<Globals>"), &["second <Control>"]),
        case("two Mesh sections", with("\t<MeshDomains>", "\t<Mesh></Mesh>\n\t<MeshDomains>"), &["second <Mesh>"]),
        case("version 3.0", with("version=\"4.0\"", "version=\"3.0\""), &[&at("<febio_spec"), "4.0"]),
        case("another root", with("<febio_spec version=\"4.0\">", "<febio version=\"4.0\">").replace("</febio_spec>", "</febio>"), &["febio_spec"]),
        case("truncated file", b[..b.len() / 2].to_string(), &["never closed"]),
        case("empty file", String::new(), &["no root element"]),
        case("mismatched closing tag", with("</Elements>", "</Element>"), &[&at("</Elements>"), "closes"]),
        case("unknown entity", with("<g3>0</g3>", "<g3>&zero;</g3>"), &[&at("<g3>"), "entity"]),
        case("text outside the root", b.clone() + "trailing words\n", &["outside the root"]),
        case("material without a type", with(" type=\"muscle material\"", ""), &[&at("<material id=\"1\""), "missing attribute 'type'"]),
        case("unknown material", with("type=\"muscle material\"", "type=\"unobtainium\""), &[&at("<material id=\"1\""), "unobtainium"]),
        case("two logfiles of one name", with("file=\"u.txt\"/>", "file=\"u.txt\"/>\n\t\t\t<node_data data=\"ux\" file=\"u.txt\"/>"), &["already requested"]),
        case("empty logfile name", with("file=\"u.txt\"", "file=\"\""), &["file is empty"]),
        case("logfile outside the folder", with("file=\"u.txt\"", "file=\"../u.txt\""), &["plain file name"]),
        case("unknown log variable", with("data=\"ux;uy;uz\"", "data=\"ux;warp\""), &["warp"]),
        case("a dof fixed and prescribed", with("node_set=\"PrescribedBC193\" type=\"prescribed displacement\"", "node_set=\"FixedDisplacement03\" type=\"prescribed displacement\""), &[&at("<bc name=\"PrescribedBC193\""), "already fixed"]),
        case("unsupported encoding", with("encoding=\"ISO-8859-1\"", "encoding=\"UTF-16\""), &[":1:", "UTF-16"]),
    ];
    // A byte that is not UTF-8 in a file without an encoding declaration.
    let undeclared = b.replacen(
        "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>",
        "<?xml version=\"1.0\"?>",
        1,
    );
    let mut bytes = undeclared.clone().into_bytes();
    let i = undeclared.find("<node id=\"3\">").unwrap() + "<node id=\"3\">".len();
    bytes.insert(i, 0xff);
    cases.push(FebCase {
        name: "non-UTF-8 byte in a coordinate",
        bytes,
        expect: vec![line_of(&undeclared, "<node id=\"3\">"), "UTF-8".into()],
    });
    cases
}

#[test]
fn every_malformed_feb_exits_2_with_its_line_and_leaves_nothing() {
    let dir = scratch("feb");
    let cases = feb_cases();
    assert!(cases.len() >= 55, "{} cases", cases.len());
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let file = dir.join(format!("case{k:02}.feb"));
        std::fs::write(&file, &c.bytes).unwrap();
        let out = dir.join(format!("out{k:02}"));
        let o = run(&[
            "fem".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let named = format!("case{k:02}.feb");
        let mut expect: Vec<&str> = c.expect.iter().map(String::as_str).collect();
        expect.push(&named);
        let mut why = refusal_problems(&o, &expect, &out);
        if stderr.len() > 2000 {
            why.push(format!("{} bytes of message", stderr.len()));
        }
        if !why.is_empty() {
            failures.push(format!("{}: {}: {}", c.name, why.join(", "), stderr.trim()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_latin1_feb_as_febio_writes_it_is_read() {
    let dir = scratch("latin1");
    let mut bytes = base().into_bytes();
    let at = bytes.windows(4).position(|w| w == b"<!--").unwrap() + 4;
    bytes.splice(at..at, b" \xb5m, \xe9l\xe9ment ".iter().copied());
    let file = dir.join("latin1.feb");
    std::fs::write(&file, bytes).unwrap();
    let out = dir.join("out");
    let o = run(&[
        "fem".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("u.txt").exists());
}

#[test]
fn bad_out_folders_and_feb_paths_exit_2_at_once() {
    let dir = scratch("out");
    let feb = root().join("tests/reference/febio-testsuite/mu03.feb");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let cases: Vec<(PathBuf, PathBuf, &str)> = vec![
        (feb.clone(), file.clone(), "is an existing file"),
        (feb.clone(), file.join("below"), "is a file"),
        (feb.clone(), PathBuf::from("/proc/fascicle-out"), "/proc"),
        (dir.clone(), dir.join("o1"), "is a folder"),
        (dir.join("missing.feb"), dir.join("o2"), "missing.feb"),
    ];
    for (input, out, expect) in cases {
        let o = run(&[
            "fem".as_ref(),
            input.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{input:?} {out:?}: {stderr}");
        assert!(stderr.contains(expect), "{input:?} {out:?}: {stderr}");
        assert!(!dir.join("o1").exists() && !dir.join("o2").exists());
    }
}

/// A copy of chapter 3's folder (and the MG model's) with `file` of `folder` edited.
fn chapters_with(name: &str, folder: &str, file: &str, edit: &dyn Fn(String) -> String) -> PathBuf {
    let chapters = scratch(name).join("chapters");
    for f in ["ch3_ex_vivo", "ch4_fe_ultrasound", "mg_model"] {
        let src = root().join("chapters").join(f);
        let dst = chapters.join(f);
        std::fs::create_dir_all(&dst).unwrap();
        for n in ["inputs.toml", "published.toml", "chapter.md.tera"] {
            if src.join(n).exists() {
                std::fs::copy(src.join(n), dst.join(n)).unwrap();
            }
        }
    }
    let path = chapters.join(folder).join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    std::fs::write(&path, edit(text)).unwrap();
    chapters
}

#[test]
fn every_malformed_chapter_folder_exits_2_naming_file_and_key() {
    type Edit = Box<dyn Fn(String) -> String>;
    /// (name, chapter to build, folder, file, edit, what stderr must contain)
    type Case = (
        &'static str,
        &'static str,
        &'static str,
        &'static str,
        Edit,
        &'static [&'static str],
    );
    let set = |from: &'static str, to: &'static str| -> Edit {
        Box::new(move |s: String| {
            assert!(s.contains(from), "{from}");
            s.replacen(from, to, 1)
        })
    };
    let cases: Vec<Case> = vec![
        (
            "unknown key",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("cells_across = 24", "cells_across = 24\nextra = 1"),
            &["inputs.toml", "`mesh.extra`", "known keys"],
        ),
        (
            "wrong type",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("cells_across = 24", "cells_across = \"24\""),
            &["`mesh.cells_across`", "integer"],
        ),
        (
            "missing key",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("cells_across = 24\n", ""),
            &["`mesh.cells_across`", "missing"],
        ),
        (
            "array element",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("[0.10, 22.0]", "[0.10, \"wide\"]"),
            &["`model.outline_width_mm[1][1]`"],
        ),
        (
            "an array too long",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("[0.40, 53.0]", "[0.40, 53.0, 7]"),
            &["`model.outline_width_mm[3]`", "2 values, got 3"],
        ),
        (
            "syntax error",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("cells_across = 24", "cells_across = \"24"),
            &["inputs.toml", "line 46"],
        ),
        (
            "76 GB grid",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            Box::new(|s: String| {
                s.replacen("cells_across = 24", "cells_across = 2000", 1)
                    .replacen("cells_through = 12", "cells_through = 2000", 1)
            }),
            &["`mesh.cells_across`", "GB"],
        ),
        (
            "1e-9 mm seeds",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            set("seed_spacing_mm = 2.0", "seed_spacing_mm = 1e-9"),
            &["`tracts.seed_spacing_mm`"],
        ),
        (
            "missing inputs",
            "ch3",
            "ch3_ex_vivo",
            "inputs.toml",
            Box::new(|_| String::new()),
            &["inputs.toml"],
        ),
        (
            "template syntax",
            "ch3",
            "ch3_ex_vivo",
            "chapter.md.tera",
            Box::new(|s: String| s + "\n{% if %}\n"),
            &["chapter.md.tera", "tera template"],
        ),
        (
            "published number",
            "ch3",
            "ch3_ex_vivo",
            "published.toml",
            Box::new(|s: String| s + "\n[[number]]\nid = 3\n"),
            &["published.toml"],
        ),
        (
            "an SD printed first on a number that repeats none",
            "ch3",
            "ch3_ex_vivo",
            "published.toml",
            Box::new(|s: String| {
                s + "\n[[number]]\nid = \"x.sd_first\"\nprinted = \"1.0\"\ndecimals = 1\nsd = 0.5\nunit = \"mm\"\nsource = \"s\"\ndescription = \"d\"\nrole = \"result\"\nquantity = \"q\"\nsd_quantity = \"q_sd\"\nsd_printed_first = true\n"
            }),
            &["published.toml", "sd_printed_first", "same_as"],
        ),
        (
            "MG model key, caught before chapter 4 computes",
            "ch4",
            "mg_model",
            "inputs.toml",
            set("seed_spacing_mm = 3.5", "seed_spacing_mm = -3.5"),
            &["mg_model/inputs.toml", "`tracts.seed_spacing_mm`"],
        ),
    ];
    let mut failures = Vec::new();
    for (name, chapter, folder, file, edit, expect) in cases {
        let chapters = chapters_with(&name.replace(' ', "-"), folder, file, &*edit);
        let out = chapters.parent().unwrap().join("out");
        let o = run(&[
            "build".as_ref(),
            "--chapter".as_ref(),
            chapter.as_ref(),
            "--quiet".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--chapters-dir".as_ref(),
            chapters.as_os_str(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let why = refusal_problems(&o, expect, &out);
        if !why.is_empty() {
            failures.push(format!("{name}: {}: {}", why.join(", "), stderr.trim()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_repository_inputs_pass_every_check() {
    let opts = fascicle::pipeline::BuildOptions {
        out_dir: scratch("own").join("out"),
        chapters: Vec::new(),
        chapters_dir: fascicle::chapter::default_chapters_dir(),
        quiet: true,
        use_cache: false,
    };
    fascicle::pipeline::check_inputs(&opts).unwrap();
}

#[test]
fn a_bad_build_out_folder_exits_2_before_computing() {
    let dir = scratch("build-out");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = run(&[
        "build".as_ref(),
        "--chapter".as_ref(),
        "ch3".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        file.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("a-file") && stderr.contains("existing file"),
        "{stderr}"
    );
}

/// A small deterministic generator (xorshift64*), so the mutants are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// One mutation of `text`: a byte changed, a span deleted or duplicated, a number replaced by an
/// extreme one, or a tag's name changed.
fn mutate(text: &str, rng: &mut Rng) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    let n = b.len();
    match rng.below(5) {
        0 => {
            let i = rng.below(n);
            b[i] = (rng.next() & 0xff) as u8;
        }
        1 => {
            let i = rng.below(n);
            let len = rng.below(200).min(n - i);
            b.drain(i..i + len);
        }
        2 => {
            let i = rng.below(n);
            let len = rng.below(400).min(n - i);
            let span: Vec<u8> = b[i..i + len].to_vec();
            b.splice(i..i, span);
        }
        3 => {
            let numbers: Vec<usize> = (1..n)
                .filter(|&i| b[i].is_ascii_digit() && !b[i - 1].is_ascii_digit())
                .collect();
            let i = numbers[rng.below(numbers.len())];
            let extreme = [
                "-1",
                "0",
                "1e308",
                "-1e308",
                "nan",
                "1e-320",
                "99999999999",
                "-0",
            ];
            let e = extreme[rng.below(extreme.len())];
            let end = (i..n)
                .find(|&j| !b[j].is_ascii_digit() && b[j] != b'.')
                .unwrap_or(n);
            b.splice(i..end, e.bytes());
        }
        _ => {
            let tags: Vec<usize> = (0..n - 1)
                .filter(|&i| b[i] == b'<' && b[i + 1].is_ascii_alphabetic())
                .collect();
            let i = tags[rng.below(tags.len())] + 1;
            b[i] = b'q';
        }
    }
    b
}

#[test]
fn mutated_feb_files_never_panic() {
    let mut files = Vec::new();
    for dir in ["febio-cases", "febio-testsuite"] {
        for e in std::fs::read_dir(root().join("tests/reference").join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "feb") {
                files.push(p);
            }
        }
    }
    files.sort();
    let texts: Vec<String> = files
        .iter()
        .map(|p| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned())
        .collect();
    let mut rng = Rng(0x5eed_f00d_cafe_beef);
    let (mut refused, mut read) = (0, 0);
    for k in 0..400 {
        let text = &texts[k % texts.len()];
        let mut bytes = mutate(text, &mut rng);
        if rng.below(3) == 0 {
            bytes = mutate(&String::from_utf8_lossy(&bytes), &mut rng);
        }
        let outcome =
            std::panic::catch_unwind(|| match fascicle::fem::decode_feb(&bytes, "mutant.feb") {
                Ok(t) => fascicle::fem::parse_feb(&t, "mutant.feb").map(|_| ()),
                Err(e) => Err(e),
            });
        match outcome {
            Ok(Ok(())) => read += 1,
            Ok(Err(e)) => {
                refused += 1;
                let m = e.to_string();
                assert!(m.starts_with("mutant.feb:"), "mutant {k}: {m}");
                assert!(m.len() < 2000, "mutant {k}: {} bytes", m.len());
            }
            Err(_) => panic!("mutant {k} of {:?} panicked", files[k % files.len()]),
        }
    }
    assert!(refused > 100 && read > 10, "{refused} refused, {read} read");
}

#[test]
fn mutants_that_read_solve_or_stop_cleanly() {
    // The mutants of the smallest case that the reader accepts are solved through the binary:
    // each exits 0 (solved), 1 (a genuine non-convergence) or 2, never by a signal.
    let text = reference("febio-testsuite/mu03.feb");
    let dir = scratch("solve");
    let mut rng = Rng(0x0dd_ba11);
    let mut solved = 0;
    for k in 0..60 {
        let bytes = mutate(&text, &mut rng);
        let Ok(t) = fascicle::fem::decode_feb(&bytes, "m.feb") else {
            continue;
        };
        if fascicle::fem::parse_feb(&t, "m.feb").is_err() {
            continue;
        }
        let file = dir.join(format!("m{k}.feb"));
        std::fs::write(&file, &bytes).unwrap();
        let out = dir.join(format!("o{k}"));
        let o = run(&[
            "fem".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "mutant {k}: {code:?} {}",
            String::from_utf8_lossy(&o.stderr)
        );
        solved += 1;
    }
    assert!(solved > 5, "{solved}");
    let _ = Path::new(&dir);
}
