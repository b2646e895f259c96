//! A run that cannot start fails fast (issue 19): a first step whose every allowed attempt
//! inverts elements at its first iteration stops at once with the inverted elements' count and
//! place, after one Newton iteration per attempt, as FEBio's run does, instead of crawling through
//! every cut-back with a line search that halves the inverting steps.
use fascicle::fem::{parse_feb, solve, FemError};

mod common;

/// A bar of three unit HEX8 along x (elements 1, 2, 3 from x = 0), its x = 1 face held, its x = 2
/// face pushed to x = 0.5 from the first instant (`ux = -1.5`, a constant load curve): element 2
/// is inside out at every step size (its y and z free, so `J` is about -0.5, not exactly), element
/// 1 stays and element 3 follows the pushed face. With `stepper`, the
/// default time stepper with `max_retries` 5 and `dtmin` 0.001 (six attempts, dt 0.1 to 0.003125).
fn bar(stepper: bool) -> String {
    let id = |i: usize, j: usize, k: usize| 1 + i + 4 * (j + 2 * k);
    let mut nodes = String::new();
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..4 {
                nodes += &format!("\t\t\t<node id=\"{}\">{i},{j},{k}</node>\n", id(i, j, k));
            }
        }
    }
    let mut elems = String::new();
    for e in 0..3 {
        let c = [
            id(e, 0, 0),
            id(e + 1, 0, 0),
            id(e + 1, 1, 0),
            id(e, 1, 0),
            id(e, 0, 1),
            id(e + 1, 0, 1),
            id(e + 1, 1, 1),
            id(e, 1, 1),
        ];
        let list = c.map(|n| n.to_string()).join(",");
        elems += &format!("\t\t\t<elem id=\"{}\">{list}</elem>\n", e + 1);
    }
    let face = |i: usize| {
        [id(i, 0, 0), id(i, 1, 0), id(i, 0, 1), id(i, 1, 1)]
            .map(|n| n.to_string())
            .join(",")
    };
    let stepper = if stepper {
        "\t\t<time_stepper type=\"default\">\n\t\t\t<max_retries>5</max_retries>\n\t\t\t<opt_iter>10</opt_iter>\n\t\t\t<dtmin>0.001</dtmin>\n\t\t\t<dtmax>0.1</dtmax>\n\t\t\t<cutback>0.5</cutback>\n\t\t</time_stepper>\n"
    } else {
        ""
    };
    format!(
        r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<febio_spec version="4.0">
	<Module type="solid"/>
	<Control>
		<analysis>STATIC</analysis>
		<time_steps>10</time_steps>
		<step_size>0.1</step_size>
{stepper}		<solver type="solid">
			<dtol>0.001</dtol>
			<etol>0.01</etol>
			<rtol>0</rtol>
			<lstol>0.9</lstol>
		</solver>
	</Control>
	<Material>
		<material id="1" name="m" type="neo-Hookean"><E>1</E><v>0.3</v></material>
	</Material>
	<Mesh>
		<Nodes name="bar">
{nodes}		</Nodes>
		<Elements type="hex8" name="part">
{elems}		</Elements>
		<NodeSet name="held">{held}</NodeSet>
		<NodeSet name="pushed">{pushed}</NodeSet>
	</Mesh>
	<MeshDomains>
		<SolidDomain name="part" mat="m"/>
	</MeshDomains>
	<Boundary>
		<bc name="held" node_set="held" type="zero displacement">
			<x_dof>1</x_dof>
			<y_dof>1</y_dof>
			<z_dof>1</z_dof>
		</bc>
		<bc name="push" node_set="pushed" type="prescribed displacement">
			<dof>x</dof>
			<value lc="1">-1.5</value>
			<relative>0</relative>
		</bc>
	</Boundary>
	<LoadData>
		<load_controller id="1" type="loadcurve">
			<interpolate>LINEAR</interpolate>
			<extend>CONSTANT</extend>
			<points>
				<pt>0,1</pt>
				<pt>1,1</pt>
			</points>
		</load_controller>
	</LoadData>
</febio_spec>
"#,
        held = face(1),
        pushed = face(2),
    )
}

#[test]
fn a_first_step_that_inverts_at_every_cut_back_stops_at_once_naming_the_elements() {
    let model = parse_feb(&bar(true), "bar.feb").unwrap().model;
    let mut steps = 0;
    match solve(&model, &mut |_| steps += 1) {
        Err(FemError::NoConvergence {
            step,
            dt,
            reason,
            history,
            ..
        }) => {
            assert_eq!((step, steps), (1, 1), "only the initial state is reported");
            // FEBio's retries: each one dt₀ / (max_retries + 1) shorter (0.1, 0.0833, …, 0.0167).
            assert!((dt - 0.1 / 6.0).abs() < 1e-15, "{dt}");
            // One Newton iteration (the predictor) per attempt: six in all, not six attempts of
            // max_iter iterations each.
            assert_eq!(history.len(), 1, "{history:?}");
            for part in [
                "every attempt the time stepper allows (6, dt = 0.1 down to 1.6667e-2",
                "inverted elements per attempt: 1, 1, 1, 1, 1, 1;",
                "1 inverted elements in the last attempt: elements 2;",
                "the worst, element 2 (J = -",
                "has its centroid at (1.500, 0.500, 0.500) mm (reference)",
                "the run took 6 Newton iterations",
            ] {
                assert!(reason.contains(part), "{part:?} not in {reason}");
            }
        }
        other => panic!("{other:?}"),
    }

    // Through the command line: exit 1, the count and the element in the message.
    let dir = common::scratch("fail-fast", "bar");
    let feb = dir.join("bar.feb");
    std::fs::write(&feb, bar(true)).unwrap();
    let out = common::fascicle(
        &["fem", common::s(&feb), "--out", common::s(&dir.join("out"))],
        "2",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("1 inverted elements in the last attempt: elements 2;")
            && stderr.contains("no convergence at step 1"),
        "{stderr}"
    );
}

/// The chapters' robust path halves its retries (`cutback`) and stops at `dtmin`: the same
/// file, given that algorithm, is probed down to 0.1 · 0.5⁵.
#[test]
fn the_robust_path_probes_its_own_halving_cut_backs() {
    let mut model = parse_feb(&bar(true), "bar.feb").unwrap().model;
    model.control.algorithm = fascicle::fem::Algorithm::Robust;
    match solve(&model, &mut |_| {}) {
        Err(FemError::NoConvergence { dt, reason, .. }) => {
            assert!((dt - 0.1 * 0.5f64.powi(5)).abs() < 1e-15, "{dt}");
            assert!(
                reason.contains("(6, dt = 0.1 down to 3.1250e-3, max_retries and dtmin)"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Without a `<time_stepper>` the first step has one attempt, and that is what is probed.
#[test]
fn without_a_time_stepper_the_one_attempt_is_reported() {
    let model = parse_feb(&bar(false), "bar.feb").unwrap().model;
    match solve(&model, &mut |_| {}) {
        Err(FemError::NoConvergence {
            reason, history, ..
        }) => {
            assert_eq!(history.len(), 1, "{history:?}");
            assert!(
                reason.contains("its only attempt (dt = 0.1; the file has no <time_stepper>)")
                    && reason.contains("elements 2;")
                    && reason.contains("the run took 1 Newton iterations"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
}
