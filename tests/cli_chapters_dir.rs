//! `fascicle build` without `--chapters-dir` uses the working folder's `chapters/` first and says
//! so: a binary run in another checkout (or moved, or installed) reads that checkout's inputs, not
//! the source tree it was compiled from.

use std::process::Command;

#[test]
fn the_working_folder_s_chapters_are_used_and_named() {
    let dir = std::env::temp_dir().join(format!("fascicle-cwd-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let ch3 = dir.join("chapters/ch3_ex_vivo");
    std::fs::create_dir_all(&ch3).unwrap();
    // A chapters folder whose ch3 inputs are broken: the error must come from this copy.
    std::fs::write(ch3.join("inputs.toml"), "[mesh\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args(["build", "--chapter", "ch3", "--out", "out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let here = dir.join("chapters");
    assert!(
        err.contains(&format!(
            "chapters: {} (the working folder's)",
            here.display()
        )),
        "{err}"
    );
    assert!(
        err.contains(&ch3.join("inputs.toml").display().to_string()),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
