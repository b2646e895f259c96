//! Bad input is an error naming line and tag, with nothing written; a solve without an
//! equilibrium path stops with the step, time and residual history and complete logfiles.
use fascicle::fem::{parse_feb, run_feb_file, Extend, FemError, Interpolation};
use std::path::{Path, PathBuf};

fn case_text() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference/febio-cases/A_tet4_sym_stretch_act.feb");
    std::fs::read_to_string(p).unwrap()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fascicle-fem-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn expect_input_error(text: &str, tag: &str, line: usize, words: &str) {
    let dir = scratch(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let feb = dir.join("bad.feb");
    std::fs::write(&feb, text).unwrap();
    let out = dir.join("out");
    match run_feb_file(&feb, &out) {
        Err(FemError::Input {
            line: l,
            tag: t,
            message,
            ..
        }) => {
            assert_eq!((l, t.as_str()), (line, tag), "{message}");
            assert!(
                message.contains(words),
                "message '{message}' should mention '{words}'"
            );
        }
        other => panic!("expected an input error at <{tag}> line {line}, got {other:?}"),
    }
    assert!(!out.exists(), "nothing may be written for a bad input");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unsupported_tag_is_named_with_its_line() {
    let text = case_text().replace("<k>10.0</k>", "<k>10.0</k>\n\t\t\t<viscosity>3</viscosity>");
    expect_input_error(
        &text,
        "viscosity",
        line_of(&text, "<viscosity>"),
        "unsupported",
    );
}

#[test]
fn unsupported_attribute_is_named_with_its_line() {
    let text = case_text().replace(
        "<SolidDomain name=\"Part1\" mat=\"muscle\"/>",
        "<SolidDomain name=\"Part1\" mat=\"muscle\" type=\"ut4\"/>",
    );
    expect_input_error(
        &text,
        "SolidDomain",
        line_of(&text, "type=\"ut4\""),
        "'type'",
    );
}

#[test]
fn malformed_number_is_named_with_its_line() {
    let text = case_text().replace("<p2>6.6</p2>", "<p2>6.6.1</p2>");
    expect_input_error(
        &text,
        "p2",
        line_of(&text, "<p2>"),
        "malformed number '6.6.1'",
    );
}

#[test]
fn missing_node_is_named_with_its_line() {
    let text = case_text().replace(
        "<elem id=\"3\">1,4,3,8</elem>",
        "<elem id=\"3\">1,4,3,99</elem>",
    );
    expect_input_error(
        &text,
        "elem",
        line_of(&text, "1,4,3,99"),
        "node 99 does not exist",
    );
}

#[test]
fn undefined_load_curve_and_broken_xml_are_errors() {
    let text = case_text().replace("<value lc=\"1\">0.1</value>", "<value lc=\"7\">0.1</value>");
    expect_input_error(&text, "value", line_of(&text, "lc=\"7\""), "load curve 7");
    let text = case_text().replace("</Material>", "");
    assert!(matches!(parse_feb(&text, "x"), Err(FemError::Input { .. })));
}

#[test]
fn a_solve_without_equilibrium_stops_with_history_and_complete_logfiles() {
    // Compress the cube by 120 %: no equilibrium path exists beyond total collapse.
    let text = case_text().replace(
        "<value lc=\"1\">0.1</value>",
        "<value lc=\"1\">-1.2</value>",
    );
    let dir = scratch("collapse");
    std::fs::create_dir_all(&dir).unwrap();
    let feb = dir.join("collapse.feb");
    std::fs::write(&feb, text).unwrap();
    let out = dir.join("out");
    let err = run_feb_file(&feb, &out).unwrap_err();
    let FemError::NoConvergence {
        step,
        time,
        history,
        ..
    } = &err
    else {
        panic!("expected NoConvergence, got {err}")
    };
    assert!(*time > 0.5 && *time <= 1.0, "failure time {time}");
    assert!(*step > 5);
    let msg = err.to_string();
    assert!(
        msg.contains("no convergence at step") && msg.contains("|R|^2"),
        "{msg}"
    );
    eprintln!("{msg}");
    assert!(!history.is_empty());
    // Every logfile holds complete blocks for the converged steps 0..step-1.
    let log = std::fs::read_to_string(out.join("A_tet4_sym_stretch_act_u1.txt")).unwrap();
    let blocks: Vec<&str> = log.split("*Step").skip(1).collect();
    assert_eq!(blocks.len(), *step, "steps 0..{} logged", step - 1);
    for b in &blocks {
        let rows = b
            .lines()
            .filter(|l| !l.starts_with('*') && !l.contains('='))
            .count();
        assert_eq!(rows, 4, "block incomplete: {b}");
        assert!(b.ends_with('\n'));
    }
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with("~")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn load_curve_interpolation_and_extension_are_read_and_unknown_ones_named() {
    let text = case_text()
        .replacen(
            "<interpolate>LINEAR</interpolate>",
            "<interpolate>smooth</interpolate>",
            1,
        )
        .replacen(
            "<extend>CONSTANT</extend>",
            "<extend>REPEAT OFFSET</extend>",
            1,
        );
    let model = parse_feb(&text, "x").unwrap().model;
    assert_eq!(model.curves[0].interpolation, Interpolation::Smooth);
    assert_eq!(model.curves[0].extend, Extend::RepeatOffset);
    let text = case_text().replacen(
        "<interpolate>LINEAR</interpolate>",
        "<interpolate>CUBIC SPLINE</interpolate>",
        1,
    );
    expect_input_error(
        &text,
        "interpolate",
        line_of(&text, "CUBIC SPLINE"),
        "expected LINEAR, STEP, SMOOTH or SMOOTH STEP",
    );
}
