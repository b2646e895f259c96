//! The pennate slab (issue's robustness problem, coarse mesh): full activation with TET4 and
//! three-field HEX8, steps landing on t = 0.5 and 1.
use fascicle::fem::slab::{pennate_slab, SlabParams};
use fascicle::fem::{solve, ElementKind, StepResult};

fn run(kind: ElementKind) -> Vec<StepResult> {
    let model = pennate_slab(&SlabParams {
        kind,
        ..SlabParams::default()
    });
    let mut steps = Vec::new();
    let sol =
        solve(&model, &mut |s| steps.push(s.clone())).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
    assert_eq!(sol.steps + 1, steps.len());
    // The distal end reached its prescribed displacement.
    let last = steps.last().unwrap();
    for &n in &model.node_sets["distal"] {
        assert!((last.displacements[n] - SlabParams::default().distal_displacement).norm() < 1e-12);
    }
    for &n in &model.node_sets["proximal"] {
        assert_eq!(last.displacements[n].norm(), 0.0);
    }
    steps
}

#[test]
fn slab_reaches_full_activation_and_the_must_points() {
    for kind in [ElementKind::Tet4, ElementKind::Hex8] {
        let steps = run(kind);
        let times: Vec<f64> = steps.iter().map(|s| s.time).collect();
        assert!(
            times.iter().any(|&t| (t - 0.5).abs() < 1e-12),
            "{kind:?}: no step at t = 0.5: {times:?}"
        );
        assert!((times.last().unwrap() - 1.0).abs() < 1e-12);
        // Active fibres pull: in the muscle (block 0, the first elements) the deviatoric stress
        // along the reference fibre direction is tensile on average at full activation.
        let model = pennate_slab(&SlabParams {
            kind,
            ..SlabParams::default()
        });
        let nm = model.blocks[0].connectivity.len();
        let last = steps.last().unwrap();
        let a = model.blocks[0].fibres[0];
        let mean: f64 = last.element_stress[..nm]
            .iter()
            .map(|s| a.dot(&(s * a)) - s.trace() / 3.0)
            .sum::<f64>()
            / nm as f64;
        eprintln!(
            "{kind:?}: {} steps, mean deviatoric fibre stress {mean:.4} MPa",
            steps.len() - 1
        );
        assert!(mean > 0.0, "{kind:?}: mean deviatoric fibre stress {mean}");
    }
}

#[test]
fn same_bytes_for_any_thread_count() {
    let model = pennate_slab(&SlabParams {
        cells: [2, 4, 6],
        ..SlabParams::default()
    });
    let run_in = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut last = None;
            solve(&model, &mut |s| last = Some(s.clone())).unwrap();
            last.unwrap()
        })
    };
    let (a, b) = (run_in(1), run_in(3));
    assert_eq!(a.time, b.time);
    for (u, v) in a.displacements.iter().zip(&b.displacements) {
        assert_eq!(u.map(f64::to_bits), v.map(f64::to_bits));
    }
    assert_eq!(a.element_stress, b.element_stress);
}

#[test]
fn must_points_meet_their_tighter_residual_criterion() {
    // A loose residual criterion on the path (rtol 1e-2, displacement and energy criteria off)
    // and a tight one where the must-point curve lands steps (t = 0.5, 1): those steps end at
    // |R|² ≤ 1e-14 |R0|², the steps between at the loose criterion.
    let mut model = pennate_slab(&SlabParams {
        kind: ElementKind::Hex8,
        ..SlabParams::default()
    });
    model.control.dtol = 0.0;
    model.control.etol = 0.0;
    model.control.polish_iter = 0;
    model.control.rtol = 1e-2;
    model.control.must_point_rtol = 1e-14;
    model.control.must_point_max_iter = 50;
    let mut steps = Vec::new();
    solve(&model, &mut |s| steps.push(s.clone())).unwrap();
    let ratio = |s: &StepResult| {
        let (first, last) = (s.history.first().unwrap(), s.history.last().unwrap());
        last.residual_norm2 / first.residual_norm2
    };
    let must: Vec<&StepResult> = steps
        .iter()
        .filter(|s| (s.time - 0.5).abs() < 1e-12 || (s.time - 1.0).abs() < 1e-12)
        .collect();
    assert_eq!(must.len(), 2);
    for s in &must {
        assert!(ratio(s) <= 1e-14, "t = {}: {:e}", s.time, ratio(s));
    }
    assert!(
        steps
            .iter()
            .skip(1)
            .any(|s| !must.iter().any(|m| m.step == s.step) && ratio(s) > 1e-14),
        "the steps between should stop at the loose criterion"
    );
}
