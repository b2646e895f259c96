//! The command line on chapter 3: bad inputs fail with the file, the key and the expectation and
//! leave no output behind; two builds (with different thread counts) give the same bytes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fascicle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fascicle"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fascicle-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A copy of the chapters folder with chapter 3's inputs.toml edited by `edit`.
fn chapters_with(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let root = scratch(name).join("chapters");
    let src = fascicle::chapter::default_chapters_dir().join("ch3_ex_vivo");
    let dst = root.join("ch3_ex_vivo");
    std::fs::create_dir_all(&dst).unwrap();
    for f in ["inputs.toml", "published.toml", "chapter.md.tera"] {
        std::fs::copy(src.join(f), dst.join(f)).unwrap();
    }
    let inputs = std::fs::read_to_string(dst.join("inputs.toml")).unwrap();
    std::fs::write(dst.join("inputs.toml"), edit(inputs)).unwrap();
    root
}

fn expect_bad_input(name: &str, edit: impl Fn(String) -> String, key: &str) {
    let chapters = chapters_with(name, edit);
    let out = chapters.parent().unwrap().join("out");
    let run = fascicle()
        .args([
            "build",
            "--chapter",
            "ch3",
            "--quiet",
            "--no-cache",
            "--out",
        ])
        .arg(&out)
        .arg("--chapters-dir")
        .arg(&chapters)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(
        run.status.code(),
        Some(2),
        "{name}: exit code 2, stderr: {stderr}"
    );
    assert!(
        stderr.contains("inputs.toml"),
        "{name}: names the file: {stderr}"
    );
    assert!(
        stderr.contains(key),
        "{name}: names the key `{key}`: {stderr}"
    );
    assert!(
        stderr.contains("expected"),
        "{name}: says what was expected: {stderr}"
    );
    for leftover in ["report", "figures", ".fascicle-staging"] {
        assert!(
            !out.join(leftover).exists(),
            "{name}: left {leftover} behind"
        );
    }
}

#[test]
fn bad_inputs_name_file_key_and_expectation() {
    expect_bad_input(
        "missing",
        |s| s.replace("thickness_mm = 11.43", ""),
        "thickness_mm",
    );
    expect_bad_input(
        "unknown",
        |s| s.replace("thickness_mm = 11.43", "thicknes_mm = 11.43"),
        "thicknes_mm",
    );
    expect_bad_input(
        "type",
        |s| s.replace("thickness_mm = 11.43", "thickness_mm = \"thick\""),
        "thickness_mm",
    );
    expect_bad_input(
        "negative",
        |s| s.replace("thickness_mm = 11.43", "thickness_mm = -11.43"),
        "model.thickness_mm",
    );
    expect_bad_input(
        "tendon",
        |s| {
            s.replace(
                "proximal_tendon_length_mm = 210.80",
                "proximal_tendon_length_mm = 300.0",
            )
        },
        "cadaver.proximal_tendon_length_mm",
    );
    expect_bad_input(
        "guide",
        |s| s.replace("guide_angles_deg = [6.0,", "guide_angles_deg = [2.0, 6.0,"),
        "sweep.guide_angles_deg",
    );
    // The fibre-field keys (issue 16).
    expect_bad_input(
        "formulation",
        |s| {
            s.replace(
                "formulation = \"uniform_flux\"",
                "formulation = \"laplace\"",
            )
        },
        "fibres.formulation",
    );
    expect_bad_input(
        "tolerance",
        |s| s.replacen("tolerance = 1e-10", "tolerance = 0.5", 1),
        "fibres.tolerance",
    );
    expect_bad_input(
        "friction",
        |s| s.replace("stokes_friction = 1e-6", "stokes_friction = -1e-6"),
        "fibres.stokes_friction",
    );
    expect_bad_input(
        "published angle",
        |s| s.replace("guide_angle_deg = 11.96", "guide_angle_deg = 95.0"),
        "published_angle.guide_angle_deg",
    );
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["figures", "report"] {
        let mut names: Vec<_> = std::fs::read_dir(dir.join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        for p in names {
            let name = format!("{sub}/{}", p.file_name().unwrap().to_string_lossy());
            if name != "report/timings.json" {
                out.push((name, std::fs::read(&p).unwrap()));
            }
        }
    }
    out
}

#[test]
fn builds_are_byte_identical_for_any_thread_count() {
    let a = scratch("det-a");
    let b = scratch("det-b");
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let run = fascicle()
            .args([
                "build",
                "--chapter",
                "ch3",
                "--quiet",
                "--no-cache",
                "--out",
            ])
            .arg(dir)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(fa.len(), fb.len());
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(
            ba == bb,
            "{na} differs between a 1-thread and a 2-thread build"
        );
    }
    let html =
        String::from_utf8_lossy(&fa.iter().find(|(n, _)| n == "report/index.html").unwrap().1)
            .to_string();
    let page = |name: &str| {
        String::from_utf8_lossy(&fa.iter().find(|(n, _)| n == name).unwrap().1).to_string()
    };
    let chapter = page("report/ch3.html");
    for (name, text) in [("index.html", &html), ("ch3.html", &chapter)] {
        let offline = !text.contains("<script")
            && !text.contains("<link")
            && !text.contains("src=\"http")
            && !text.contains("href=\"http");
        assert!(offline, "{name} is offline and script-free");
    }
    // Every image the chapter page shows is a file of the build.
    let images: Vec<&str> = chapter
        .split("<img src=\"../")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect();
    assert!(!images.is_empty());
    for image in images {
        assert!(fa.iter().any(|(n, _)| n == image), "{image} is not built");
    }
    // The header's grade counts are the counts of grades.json's numbers (issue 17).
    let grades: serde_json::Value = serde_json::from_slice(
        &fa.iter()
            .find(|(n, _)| n == "report/grades.json")
            .unwrap()
            .1,
    )
    .unwrap();
    let ch3 = &grades["ch3"];
    let mut counted = [0u64; 4];
    let (mut inputs, mut context) = (0u64, 0u64);
    let mut repeats = 0u64;
    for n in ch3["numbers"].as_object().unwrap().values() {
        if !n["repeat_of"].is_null() {
            repeats += 1;
            continue;
        }
        match n["grade"].as_u64() {
            Some(g) => counted[g as usize] += 1,
            None if n["role"] == "context" => context += 1,
            None => inputs += 1,
        }
    }
    let summary = &ch3["summary"];
    for g in 0..4 {
        assert_eq!(
            summary[format!("grade_{g}")].as_u64(),
            Some(counted[g]),
            "grade {g}"
        );
    }
    assert_eq!(summary["inputs"].as_u64(), Some(inputs));
    assert_eq!(summary["context"].as_u64(), Some(context));
    assert_eq!(summary["repeats"].as_u64(), Some(repeats));
    let md = String::from_utf8_lossy(&fa.iter().find(|(n, _)| n == "report/ch3.md").unwrap().1)
        .to_string();
    let line = summary["line"].as_str().unwrap();
    assert!(
        md.contains(line),
        "report/ch3.md prints the counts of grades.json: {line}"
    );
    for (name, text) in [("index.html", &html), ("ch3.html", &chapter)] {
        assert!(
            text.contains(line),
            "{name} prints the counts of grades.json: {line}"
        );
    }
    let check = fascicle().args(["list"]).output().unwrap();
    assert!(String::from_utf8_lossy(&check.stdout).contains("ch3_fig3_2b_tracts"));
}
