//! fascicle against FEBio 4: the reference cases' logfiles (stresses, J, reactions,
//! displacements) step by step to 1e-6 relative, FEBio's verification-suite gold norms, and the
//! stretch-then-activate cases whose FEBio logfiles were made here (`febio-stretch`), all solved
//! by FEBio's algorithm as a `.feb` gets it.
use fascicle::fem::run_feb_file;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn reference(dir: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(dir)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fascicle-fem-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// FEBio logfile: time (as printed) → rows of (id, values).
fn parse_log(text: &str) -> Log {
    let mut out = BTreeMap::new();
    let mut time = String::new();
    for line in text.lines() {
        if let Some(t) = line.strip_prefix("*Time  = ") {
            time = t.trim().to_string();
            out.insert(time.clone(), Vec::new());
        } else if line.starts_with('*') || line.trim().is_empty() {
            continue;
        } else {
            let mut it = line.split(',');
            let id: usize = it.next().unwrap().trim().parse().unwrap();
            let vals = it.map(|v| v.trim().parse::<f64>().unwrap()).collect();
            out.get_mut(&time).unwrap().push((id, vals));
        }
    }
    out
}

/// Compares every step FEBio logged: |ours − FEBio| ≤ 1e-6 |FEBio| + 1e-8 max|FEBio| (the floor
/// covers FEBio's round-off values such as 2.5e-11 where the exact answer is 0).
fn compare_case(name: &str) -> usize {
    let dir = reference("febio-cases");
    let out = scratch(name);
    let run = run_feb_file(&dir.join(format!("{name}.feb")), &out)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut checked = 0;
    let mut worst = 0.0f64;
    for suffix in ["Rx0", "Rx1", "u1", "s"] {
        let file = format!("{name}_{suffix}.txt");
        let theirs = parse_log(&std::fs::read_to_string(dir.join(&file)).unwrap());
        let ours = parse_log(&std::fs::read_to_string(out.join(&file)).unwrap());
        let scale = theirs
            .values()
            .flatten()
            .flat_map(|(_, v)| v.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(
            theirs.len(),
            ours.len(),
            "{file}: FEBio logged {} steps, fascicle {}",
            theirs.len(),
            ours.len()
        );
        for (time, rows) in &theirs {
            let mine = ours
                .get(time)
                .unwrap_or_else(|| panic!("{file}: no step at time {time}"));
            assert_eq!(rows.len(), mine.len());
            for ((id, a), (id2, b)) in rows.iter().zip(mine) {
                assert_eq!(id, id2);
                for (k, (x, y)) in a.iter().zip(b).enumerate() {
                    let tol = 1e-6 * x.abs() + 1e-8 * scale;
                    if x.abs() > 1e-6 * scale {
                        worst = worst.max((x - y).abs() / x.abs());
                    }
                    assert!(
                        (x - y).abs() <= tol,
                        "{file} t={time} item {id} column {k}: FEBio {x:e}, fascicle {y:e}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(run.norm.is_finite());
    eprintln!("{name}: {checked} values, worst relative difference {worst:.2e}");
    let _ = std::fs::remove_dir_all(&out);
    checked
}

#[test]
fn case_a_stretch_then_activation() {
    assert!(compare_case("A_tet4_sym_stretch_act") > 1000);
}

#[test]
fn case_b_isometric_activation() {
    assert!(compare_case("B_tet4_sym_isometric") > 500);
}

#[test]
fn case_d_aponeurosis_uncoupled_mixture() {
    assert!(compare_case("D_apo_uc_MR") > 500);
}

#[test]
fn case_d_aponeurosis_coupled_mixture() {
    assert!(compare_case("D_apo_coupled") > 500);
}

#[test]
fn case_e1_shear_along_fibre() {
    assert!(compare_case("E1_shear_xy_alongfiber") > 500);
}

#[test]
fn case_e2_shear_across_fibre() {
    assert!(compare_case("E2_shear_yz_crossfiber") > 500);
}

#[test]
fn case_e3_shear_rotating_fibre() {
    assert!(compare_case("E3_shear_yx_fiberrot") > 500);
}

fn gold(name: &str, expected: f64) {
    let out = scratch(name);
    let run = run_feb_file(
        &reference("febio-testsuite").join(format!("{name}.feb")),
        &out,
    )
    .unwrap();
    let rel = (run.norm - expected).abs() / expected;
    eprintln!(
        "{name}: norm {:.12} FEBio {expected} rel {rel:.2e}",
        run.norm
    );
    assert!(
        rel < 1e-6,
        "{name}: norm {:.12} vs FEBio {expected} (rel {rel:.2e})",
        run.norm
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn testsuite_mu02_norm() {
    gold("mu02", 0.0132501289648);
}

#[test]
fn testsuite_mu03_norm() {
    gold("mu03", 0.244325959214);
}

#[test]
fn testsuite_te01_norm() {
    gold("te01", 0.44268188785);
}

/// A logfile by time: per time, each (id, values) row.
type Log = BTreeMap<String, Vec<(usize, Vec<f64>)>>;

/// FEBio's logfile `theirs` against fascicle's `ours`: both end at the same time (within
/// `end_tol`), and at every time both logged each value agrees within `tol` of the largest |value|
/// FEBio logged. Returns both logs and the number of shared times.
fn compare_logs(theirs: &Path, ours: &Path, tol: f64, end_tol: f64) -> (Log, Log, usize) {
    let file = theirs.file_name().unwrap().to_string_lossy().into_owned();
    let theirs = parse_log(&std::fs::read_to_string(theirs).unwrap());
    let ours = parse_log(&std::fs::read_to_string(ours).unwrap());
    let scale = theirs
        .values()
        .flatten()
        .flat_map(|(_, v)| v.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let last = |log: &Log| {
        log.keys()
            .map(|t| t.parse::<f64>().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(
        (last(&theirs) - last(&ours)).abs() < end_tol,
        "{file}: FEBio ends at {}, fascicle at {}",
        last(&theirs),
        last(&ours)
    );
    let mut shared = 0;
    for (time, rows) in &theirs {
        let Some(mine) = ours.get(time) else { continue };
        shared += 1;
        for ((id, a), (id2, b)) in rows.iter().zip(mine) {
            assert_eq!(id, id2);
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x - y).abs() <= tol * scale,
                    "{file} t={time} node {id}: FEBio {x:e}, fascicle {y:e}"
                );
            }
        }
    }
    (theirs, ours, shared)
}

/// The stretch-then-activate cases of `tests/reference/febio-stretch` (its `make_cases.py` says
/// what they are; FEBio 4's logfiles beside them), run by FEBio's algorithm: every state both
/// logged agrees to 1e-4 in the reactions (relative to the largest) and 1e-4 in the displacements
/// (relative to the largest), the run ends where FEBio's ends, the summed end reaction agrees to
/// 1e-5, and at least `common` of FEBio's logged times are fascicle's too. Measured on the
/// project's machine: the TET4 cases take FEBio's steps to the end (21 of 21 and 23 of 23 states),
/// the HEX8 cases share the first 16 states and then part by a step (an iteration count at a
/// convergence threshold) to meet again at t = 2 (16 of 22 and 16 of 23); `common` leaves room
/// for another machine's round-off. Where FEBio stops (`stops`: the soft case, 13 states to
/// t = 1.06606), fascicle stops at the same time.
fn stretch_case(name: &str, common: usize, stops: bool) {
    let dir = reference("febio-stretch");
    let out = scratch(name);
    let run = run_feb_file(&dir.join(format!("{name}.feb")), &out);
    assert_eq!(run.is_err(), stops, "{name}: {:?}", run.as_ref().err());
    let mut shared = 0;
    for (suffix, tol) in [("Rx1", 1e-4), ("u1", 1e-4)] {
        let file = format!("{name}_{suffix}.txt");
        let (theirs, ours, matched) = compare_logs(&dir.join(&file), &out.join(&file), tol, 1e-6);
        assert!(
            matched >= common,
            "{file}: {matched} of FEBio's {} logged times are fascicle's (expected {common})",
            theirs.len()
        );
        if suffix == "Rx1" {
            let end = |log: &Log| -> f64 {
                let (_, rows) = log.iter().last().unwrap();
                rows.iter().map(|(_, v)| v[0]).sum()
            };
            let (a, b) = (end(&theirs), end(&ours));
            assert!(
                (a - b).abs() <= 1e-5 * a.abs(),
                "{name}: end reaction FEBio {a}, fascicle {b}"
            );
            eprintln!(
                "{name}: {matched} of {} logged states shared, end reaction FEBio {a:.7e}, fascicle {b:.7e}",
                theirs.len()
            );
            shared = matched;
        }
    }
    assert!(shared > 0);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn stretch_then_activation_tet4_coarse_follows_febio_step_by_step() {
    stretch_case("S_tet4_2x1x1", 16, false);
}

#[test]
fn stretch_then_activation_tet4_fine_follows_febio_step_by_step() {
    stretch_case("S_tet4_6x3x3", 17, false);
}

#[test]
fn stretch_then_activation_hex8_coarse_follows_febio() {
    stretch_case("S_hex8_2x1x1", 12, false);
}

#[test]
fn stretch_then_activation_hex8_fine_follows_febio() {
    stretch_case("S_hex8_6x3x3", 12, false);
}

#[test]
fn stretch_then_activation_soft_tet4_stops_where_febio_stops() {
    stretch_case("S_tet4_6x3x3_soft", 10, true);
}

/// The pennate slab of `fem::slab` (120 × 40 × 20 mm class, 2,592 HEX8 three-field elements,
/// Table 4.2 B's muscle between neo-Hookean aponeuroses, distal end pulled while the activation
/// ramps to 1; `tests/reference/febio-slab`, written by fascicle, FEBio 4's `R_distal.txt` beside
/// it), by FEBio's algorithm. FEBio needs seven retries of its first step (the reference state
/// sits on the muscle's passive kink at λ̃ = Lofl, which side each point falls decided by the
/// last bit of `F`), takes 163 steps and stops at t = 0.904002233 after its eight retries there.
/// fascicle, with FEBio's rounding of `F` and λ̃, takes the same steps and stops at the same time
/// (measured: all 164 logged states shared, the reactions within 7.2e-6 of the largest at the
/// first steps and 1e-12 after); the test asks every shared state within 1e-4 of the largest
/// reaction, the same last time, and 150 of the 164 states (room for another machine's libm).
#[test]
fn activated_hex8_slab_takes_febios_steps_and_stops_where_febio_stops() {
    let dir = reference("febio-slab");
    let out = scratch("slab_hex8_act");
    let run = run_feb_file(&dir.join("slab_hex8_act.feb"), &out);
    assert!(
        run.is_err(),
        "FEBio stops at t = 0.904; fascicle ran on: {run:?}"
    );
    let (theirs, _, shared) = compare_logs(
        &dir.join("R_distal.txt"),
        &out.join("R_distal.txt"),
        1e-4,
        1e-9,
    );
    eprintln!("{shared} of FEBio's {} logged states shared", theirs.len());
    assert!(shared >= 150, "{shared} of {} states shared", theirs.len());
    let _ = std::fs::remove_dir_all(&out);
}
