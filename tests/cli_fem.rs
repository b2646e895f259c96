//! `fascicle fem`: FEBio's verification problem mu03 solved from the command line gives FEBio's
//! gold norm on the last line; a malformed file fails with its line and exit code 2.

use std::process::Command;

#[test]
fn fem_command_prints_febio_gold_norm() {
    let dir = std::env::temp_dir().join(format!("fascicle-fem-cli-{}", std::process::id()));
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference/febio-testsuite/mu03.feb");
    let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .arg("fem")
        .arg(&file)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap();
    let norm: f64 = last
        .strip_prefix("norm: ")
        .expect("norm line")
        .parse()
        .unwrap();
    assert!(
        (norm - 0.244325959214).abs() <= 1e-6 * 0.244325959214,
        "{norm}"
    );
}

#[test]
fn fem_command_rejects_a_malformed_file() {
    let dir = std::env::temp_dir().join(format!("fascicle-fem-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-testsuite/mu03.feb"),
    )
    .unwrap();
    let bad = dir.join("bad.feb");
    std::fs::write(
        &bad,
        src.replacen("<Control>", "<Control>\n\t\t<warp_drive>9</warp_drive>", 1),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .arg("fem")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warp_drive") && stderr.contains("bad.feb:9:"),
        "{stderr}"
    );
    assert!(
        !dir.join("out").exists() || std::fs::read_dir(dir.join("out")).unwrap().next().is_none()
    );
}

/// FEBio's algorithm settings that fascicle reads are refused, exit 2, with the file, line and
/// tag, when they are malformed or name what is not implemented.
#[test]
fn fem_command_rejects_bad_algorithm_settings() {
    let dir = std::env::temp_dir().join(format!("fascicle-fem-bad-qn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/reference/febio-testsuite/mu03.feb"),
    )
    .unwrap();
    for (from, to, line, expect) in [
        (
            "<qn_method type=\"BFGS\">",
            "<qn_method type=\"Broyden\">",
            54,
            "qn_method type 'Broyden' is not implemented",
        ),
        (
            "<diverge_reform>1</diverge_reform>",
            "<diverge_reform>often</diverge_reform>",
            41,
            "malformed flag 'often', expected 0 or 1",
        ),
        (
            "<lsiter>5</lsiter>",
            "<lsiter>-5</lsiter>",
            34,
            "expected a non-negative integer",
        ),
        (
            "<output_level>OUTPUT_MAJOR_ITRS</output_level>",
            "<output_level>OUTPUT_MINOR_ITRS</output_level>",
            15,
            "unsupported output_level 'OUTPUT_MINOR_ITRS'",
        ),
    ] {
        assert!(src.contains(from), "{from}");
        let bad = dir.join("bad.feb");
        std::fs::write(&bad, src.replacen(from, to, 1)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
            .arg("fem")
            .arg(&bad)
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{to}: {stderr}");
        assert!(
            stderr.contains(&format!("bad.feb:{line}:")) && stderr.contains(expect),
            "{to}: {stderr}"
        );
    }
}
