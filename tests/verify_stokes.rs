//! Verification of the MINI Stokes solver (`fascicle::flow::stokes`) against closed forms:
//! Poiseuille flow, slip plug flow (the zero-resistance mode), mass balance on a distorted mesh
//! with a slit, the fibre direction in a parallelogram slab, errors and determinism.

use fascicle::flow::stokes::{solve_stokes, StokesError, StokesSettings, StokesSolution};
use fascicle::mesh::grid::linspace;
use fascicle::mesh::{mapped_grid, TetMesh};
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::PI;

const INLET: u32 = 1;
const OUTLET: u32 = 2;
const PLATE: u32 = 3;
const SIDE: u32 = 4;

/// A structured grid of the unit cube with `n` cells per axis, mapped by `map`, cells dropped
/// where `keep` is false, labelled by `label(centroid, normal)`.
fn grid_mesh(
    n: [usize; 3],
    map: impl Fn(Vector3<f64>) -> Vector3<f64>,
    keep: impl Fn([usize; 3], Vector3<f64>) -> bool,
    label: impl Fn(Vector3<f64>, Vector3<f64>) -> u32,
) -> TetMesh {
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, n[0]),
        &linspace(0.0, 1.0, n[1]),
        &linspace(0.0, 1.0, n[2]),
        map,
        keep,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(label);
    mesh
}

fn settings(viscosity: f64, friction: f64) -> StokesSettings {
    StokesSettings {
        viscosity,
        friction,
        ..StokesSettings::default()
    }
}

/// The angle between two vectors (atan2 of |a × b| and a·b: accurate near 0).
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

// ---------------------------------------------------------------------------------------------
// 1. Poiseuille flow

const LENGTH: f64 = 2.0;
const GAP: f64 = 1.0;

/// A channel `LENGTH × GAP` between no-slip plates y = 0, GAP, one cell thick in z (slip sides:
/// plane flow), inlet x = 0, outlet x = LENGTH; `ny` cells across the gap, square cells.
fn channel(ny: usize) -> (TetMesh, f64) {
    let width = GAP / ny as f64;
    let mesh = grid_mesh(
        [2 * ny, ny, 1],
        |p| Vector3::new(LENGTH * p.x, GAP * p.y, width * p.z),
        |_, _| true,
        |_, n| {
            if n.x < -0.99 {
                INLET
            } else if n.x > 0.99 {
                OUTLET
            } else if n.y.abs() > 0.99 {
                PLATE
            } else {
                SIDE
            }
        },
    );
    (mesh, width)
}

#[test]
fn poiseuille_flow_converges_at_second_order() {
    // u = (Δp / (2 μ L)) y (H − y), p linear, flux Δp H³ W / (12 μ L); MINI's P1 velocity is
    // second order at the vertices, its P1 pressure first order at the corners (and about 1.6 in
    // root mean square).
    let (mu, p_in, p_out) = (2.5, 3.0, 1.0);
    let g = (p_in - p_out) / (2.0 * mu * LENGTH);
    let exact = |y: f64| g * y * (GAP - y);
    let peak = exact(0.5 * GAP);
    let (mut errors, mut centre, mut flux, mut pressure) = (vec![], vec![], vec![], vec![]);
    for ny in [4, 8, 16] {
        let (mesh, width) = channel(ny);
        let s = solve_stokes(
            &mesh,
            &[(INLET, p_in), (OUTLET, p_out)],
            &[PLATE],
            &settings(mu, 0.0),
        )
        .unwrap();
        assert!(s.zero_resistance_modes.is_empty(), "no-slip plates resist");
        assert!(s.backward_error < 1e-14, "{}", s.backward_error);
        let mut worst = 0.0f64;
        let mut worst_centre = 0.0f64;
        for (p, u) in mesh.nodes.iter().zip(&s.node_velocity) {
            let e = (u.x - exact(p.y)).abs();
            worst = worst.max(e).max(u.y.abs()).max(u.z.abs());
            if (p.y - 0.5 * GAP).abs() < 1e-12 {
                worst_centre = worst_centre.max(e);
            }
        }
        let p_rms = (mesh
            .nodes
            .iter()
            .zip(&s.pressure)
            .map(|(p, q)| (q - (p_in + (p_out - p_in) * p.x / LENGTH)).powi(2))
            .sum::<f64>()
            / mesh.nodes.len() as f64)
            .sqrt();
        let q_exact = (p_in - p_out) * GAP.powi(3) * width / (12.0 * mu * LENGTH);
        println!(
            "ny {ny}: max nodal velocity error {worst:.3e}, centre line {worst_centre:.3e} (peak {peak:.4}), flux {:.6e} vs {q_exact:.6e}, rms pressure error {p_rms:.2e}",
            s.outflow
        );
        assert!((s.inflow - s.outflow).abs() < 1e-12 * q_exact);
        errors.push(worst / peak);
        centre.push(worst_centre / peak);
        flux.push((s.outflow - q_exact).abs() / q_exact);
        pressure.push(p_rms / (p_in - p_out));
    }
    let orders = |e: &[f64]| -> Vec<f64> { e.windows(2).map(|w| (w[0] / w[1]).log2()).collect() };
    println!(
        "relative max errors {errors:?}, orders {:?}",
        orders(&errors)
    );
    println!("centre line {centre:?}, orders {:?}", orders(&centre));
    println!("flux {flux:?}, orders {:?}", orders(&flux));
    println!("rms pressure {pressure:?}, orders {:?}", orders(&pressure));
    assert!(
        errors[2] < 1e-3 && centre[2] < 1e-3,
        "{errors:?} {centre:?}"
    );
    for order in orders(&errors)
        .iter()
        .chain(&orders(&centre))
        .chain(&orders(&flux))
    {
        assert!(*order > 1.8 && *order < 2.5, "observed order {order}");
    }
    for order in orders(&pressure) {
        assert!(order > 1.3, "rms pressure order {order}");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Plug flow with slip walls: the zero-resistance mode

/// A straight box 3 × 1 × 0.6, rotated off the axes, with slip walls; openings at its ends.
fn slip_box(rotation: Rotation3<f64>) -> TetMesh {
    let axis = rotation * Vector3::x();
    grid_mesh(
        [9, 4, 3],
        |p| rotation * Vector3::new(3.0 * p.x, p.y, 0.6 * p.z) + Vector3::new(0.5, -1.0, 2.0),
        |_, _| true,
        |_, n| {
            if n.dot(&axis) < -0.99 {
                INLET
            } else if n.dot(&axis) > 0.99 {
                OUTLET
            } else {
                SIDE
            }
        },
    )
}

#[test]
fn slip_channel_carries_the_exact_plug_set_by_the_friction() {
    let rotation = Rotation3::from_euler_angles(0.3, -0.5, 0.8);
    let axis = rotation * Vector3::x();
    let mesh = slip_box(rotation);
    let (p_in, p_out, mu) = (1.0, 0.0, 1000.0);
    for friction in [1e-6, 1e-3, 1.0] {
        let s = solve_stokes(
            &mesh,
            &[(INLET, p_in), (OUTLET, p_out)],
            &[],
            &settings(mu, friction),
        )
        .unwrap();
        // The mode is found: the channel axis.
        assert_eq!(s.zero_resistance_modes.len(), 1);
        let mode = s.zero_resistance_modes[0];
        assert!(mode.direction.cross(&axis).norm() < 1e-12, "{mode:?}");
        let kappa = s.friction_coefficient;
        assert!((kappa - friction * mu / s.reference_length.powi(2)).abs() <= 1e-15 * kappa);
        // u = Δp / (κ ℓ) along the axis, everywhere, to round-off.
        let plug = (p_in - p_out) / (kappa * 3.0) * axis;
        let worst = s
            .node_velocity
            .iter()
            .chain(&s.element_velocity)
            .map(|u| (u - plug).norm())
            .fold(0.0, f64::max);
        println!(
            "friction {friction:e}: kappa {kappa:.3e}, plug {:.6e}, max deviation {:.2e}, backward error {:.1e}",
            plug.norm(),
            worst / plug.norm(),
            s.backward_error
        );
        // Round-off amplified by the conditioning, which grows like 1/friction (the viscous rows
        // of a constant field cancel terms 1/friction larger than the load).
        assert!(
            worst < 1e-12 / friction * plug.norm(),
            "plug deviation {worst}"
        );
        // The pressure falls linearly along the axis.
        let origin = Vector3::new(0.5, -1.0, 2.0);
        for (p, q) in mesh.nodes.iter().zip(&s.pressure) {
            let x = (p - origin).dot(&axis) / 3.0;
            let tol = 1e-12 / friction;
            assert!((q - (p_in + (p_out - p_in) * x)).abs() < tol, "{q} at {x}");
        }
        let q = plug.norm() * 0.6;
        let tol = 1e-12 / friction * q;
        assert!((s.inflow - q).abs() < tol && (s.outflow - q).abs() < tol);
        assert!((s.inflow - s.outflow).abs() < 1e-13 * q);
    }
    // Without friction the mode makes the system singular, and the solver says so.
    let err = solve_stokes(
        &mesh,
        &[(INLET, p_in), (OUTLET, p_out)],
        &[],
        &settings(mu, 0.0),
    )
    .unwrap_err();
    match err {
        StokesError::ZeroResistanceMode {
            component: 0,
            direction,
        } => assert!(Vector3::from(direction).cross(&axis).norm() < 1e-12),
        other => panic!("expected a zero-resistance mode, got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Mass balance on a distorted mesh with curved walls and a slit

/// A warped slab 4 × 1 × 2 (curved side walls, a bubble distortion inside), openings on part of
/// the top (y = 1) and of the bottom face, and a slit (a removed row of cells) in the middle.
fn warped_slab_with_slit() -> TetMesh {
    let map = |p: Vector3<f64>| {
        let bubble = (PI * p.x).sin() * (PI * p.y).sin() * (PI * p.z).sin();
        Vector3::new(
            4.0 * p.x + 0.3 * (PI * p.y).sin() + 0.2 * bubble,
            p.y + 0.1 * (PI * p.x).sin() * (0.5 * PI * p.z).cos() - 0.05 * bubble,
            2.0 * p.z + 0.15 * (PI * p.x).sin() + 0.1 * bubble,
        )
    };
    grid_mesh(
        [16, 6, 6],
        map,
        // The slit: cells i = 4..11 of row j = 3, for k = 0..3 (a guide that ends inside).
        |[i, j, k], _| !(j == 3 && (4..12).contains(&i) && k < 4),
        |c, n| {
            if n.y > 0.7 && c.y > 0.9 && c.x < 2.0 {
                INLET
            } else if n.y < -0.7 && c.y < 0.1 && c.x > 2.0 {
                OUTLET
            } else {
                SIDE
            }
        },
    )
}

/// Stokes flow through `mesh` driven by 1 Pa at the inlet and 0 Pa at the outlet, slip elsewhere,
/// with the default settings.
fn solve_open(mesh: &TetMesh) -> StokesSolution {
    solve_stokes(
        mesh,
        &[(INLET, 1.0), (OUTLET, 0.0)],
        &[],
        &StokesSettings::default(),
    )
    .unwrap()
}

#[test]
fn inflow_equals_outflow_on_a_distorted_mesh_with_a_slit() {
    let mesh = warped_slab_with_slit();
    assert!(mesh.min_quality() > 0.0);
    let s = solve_open(&mesh);
    println!(
        "in {:.15e} out {:.15e} wall {:.2e}, modes {:?}, constrained {:?}, dofs {} + {}, refinement {}, backward error {:.1e}",
        s.inflow,
        s.outflow,
        s.wall_flux,
        s.zero_resistance_modes,
        s.constrained_nodes,
        s.velocity_dofs,
        s.pressure_dofs,
        s.refinement_steps,
        s.backward_error
    );
    assert!(s.zero_resistance_modes.is_empty(), "curved walls: no mode");
    assert!(s.constrained_nodes[1] > 0 && s.constrained_nodes[2] > 0);
    assert!(s.inflow > 0.0);
    assert!((s.inflow - s.outflow).abs() < 1e-12 * s.inflow);
    assert!(s.wall_flux.abs() < 1e-12 * s.inflow);
    // The flow enters through the inlet and leaves through the outlet.
    assert!(s.opening_flux[0].1 < 0.0 && s.opening_flux[1].1 > 0.0);
    let (p_min, p_max) = s
        .pressure
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &p| {
            (a.min(p), b.max(p))
        });
    // No bound is asserted on the pressure: it is singular at the slit's edges and where an opening
    // meets a wall in its own plane (here -1.04 to 1.62 between openings at 1 and 0, growing with
    // refinement), as the continuous one is.
    println!("pressure range [{p_min:.4}, {p_max:.4}]");
    assert!(p_min.is_finite() && p_max.is_finite());
    // Without an exact mode the friction hardly matters: 1e-6 against 1e-5 and 0.
    for friction in [1e-5, 0.0] {
        let t = solve_stokes(
            &mesh,
            &[(INLET, 1.0), (OUTLET, 0.0)],
            &[],
            &settings(1000.0, friction),
        )
        .unwrap();
        let scale = s
            .element_velocity
            .iter()
            .map(|u| u.norm())
            .fold(0.0, f64::max);
        let change = s
            .element_velocity
            .iter()
            .zip(&t.element_velocity)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "friction 1e-6 -> {friction:e}: max velocity change {:.2e} of the peak",
            change / scale
        );
        assert!(change < 1e-6 * scale);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. The fibre direction in a parallelogram slab

const THICKNESS: f64 = 1.0;
const OFFSET: f64 = 2.5;

/// A slab sheared in x: the bottom face y = 0 is an inlet, the top y = THICKNESS an outlet (the
/// openings offset by OFFSET), the slanted ends and the z faces are slip walls.
fn parallelogram_slab() -> TetMesh {
    grid_mesh(
        [8, 4, 2],
        |p| Vector3::new(3.0 * p.x + OFFSET * p.y, THICKNESS * p.y, 1.5 * p.z),
        |_, _| true,
        |_, n| {
            if n.y < -0.99 {
                INLET
            } else if n.y > 0.99 {
                OUTLET
            } else {
                SIDE
            }
        },
    )
}

fn max_direction_error(s: &StokesSolution, d: &Vector3<f64>) -> f64 {
    s.element_velocity
        .iter()
        .chain(&s.node_velocity)
        .map(|u| angle(u, d))
        .fold(0.0, f64::max)
}

#[test]
fn fibres_in_a_parallelogram_slab_run_parallel_to_its_slanted_walls() {
    // The only zero-resistance mode is the constant flow d along the slanted walls; the openings'
    // pressures push along it, so as the friction vanishes the flow becomes u ≈ α d with
    // α κ = Δp d_y / T, and the direction deviates from d by O(friction): pennation
    // atan(T / OFFSET), the closed form of the uniform-flux potential.
    let mesh = parallelogram_slab();
    let d = Vector3::new(OFFSET, THICKNESS, 0.0).normalize();
    let mut deviations = Vec::new();
    for friction in [1e-6, 1e-5, 1e-4, 1e-3] {
        let s = solve_stokes(
            &mesh,
            &[(INLET, 1.0), (OUTLET, 0.0)],
            &[],
            &settings(1000.0, friction),
        )
        .unwrap();
        assert_eq!(s.zero_resistance_modes.len(), 1);
        assert!(s.zero_resistance_modes[0].direction.cross(&d).norm() < 1e-12);
        let deviation = max_direction_error(&s, &d);
        let mean =
            s.element_velocity.iter().sum::<Vector3<f64>>() / s.element_velocity.len() as f64;
        let amplitude = mean.norm() * s.friction_coefficient * THICKNESS / d.y;
        println!(
            "friction {friction:e}: max angle to the walls {deviation:.3e} rad, α κ T / (Δp d_y) = {amplitude:.9}, in {:.6e} out {:.6e}",
            s.inflow, s.outflow
        );
        // O(friction), plus round-off amplified by the conditioning ~ 1/friction.
        assert!(
            (amplitude - 1.0).abs() < friction + 1e-11 / friction,
            "{amplitude}"
        );
        assert!((s.inflow - s.outflow).abs() < 1e-12 * s.inflow);
        deviations.push(deviation);
    }
    assert!(deviations[0] < 1e-5, "{deviations:?}");
    // The deviation is linear in the friction.
    for pair in deviations.windows(2) {
        let ratio = pair[1] / pair[0];
        assert!(ratio > 8.0 && ratio < 12.0, "{deviations:?}");
    }
    // The fibre direction gives the pennation angle atan(T / OFFSET).
    let s = solve_open(&mesh);
    for dir in s.element_directions() {
        let pennation = dir.y.atan2(dir.x);
        assert!((pennation - (THICKNESS / OFFSET).atan()).abs() < 1e-5);
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Errors

#[test]
fn bad_inputs_are_errors() {
    let (mesh, _) = channel(2);
    let open = [(INLET, 1.0), (OUTLET, 0.0)];
    let ok = StokesSettings::default();
    assert_eq!(
        solve_stokes(&mesh, &[(INLET, 1.0), (7, 0.0)], &[], &ok),
        Err(StokesError::MissingLabel { label: 7 })
    );
    assert_eq!(
        solve_stokes(&mesh, &open, &[9], &ok),
        Err(StokesError::MissingLabel { label: 9 })
    );
    assert_eq!(
        solve_stokes(&mesh, &open, &[INLET], &ok),
        Err(StokesError::DuplicateLabel { label: INLET })
    );
    assert_eq!(
        solve_stokes(&mesh, &[], &[PLATE], &ok),
        Err(StokesError::NoOpening)
    );
    assert!(matches!(
        solve_stokes(&mesh, &[(INLET, f64::NAN), (OUTLET, 0.0)], &[], &ok),
        Err(StokesError::NotFinitePressure { label: INLET, .. })
    ));
    for mu in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            solve_stokes(&mesh, &open, &[PLATE], &settings(mu, 0.0)),
            Err(StokesError::BadViscosity(_))
        ));
    }
    for friction in [-1e-6, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            solve_stokes(&mesh, &open, &[PLATE], &settings(1.0, friction)),
            Err(StokesError::BadFriction(_))
        ));
    }
    for edge_angle_deg in [0.0, 90.0, f64::NAN] {
        let bad = StokesSettings {
            edge_angle_deg,
            ..ok
        };
        assert!(matches!(
            solve_stokes(&mesh, &open, &[PLATE], &bad),
            Err(StokesError::BadEdgeAngle(_))
        ));
    }
    let mut inverted = mesh.clone();
    inverted.tets[5].swap(0, 1);
    assert!(matches!(
        solve_stokes(&inverted, &open, &[PLATE], &ok),
        Err(StokesError::InvertedElement { tet: 5, .. })
    ));
    let empty = TetMesh::new(Vec::new(), Vec::new(), Vec::new());
    assert_eq!(
        solve_stokes(&empty, &open, &[], &ok),
        Err(StokesError::EmptyMesh)
    );
    // Two separate blocks, one without an opening: its pressure level is undetermined.
    let two = grid_mesh(
        [4, 2, 2],
        |p| Vector3::new(4.0 * p.x, p.y, p.z),
        |[i, _, _], _| i != 2,
        |c, n| {
            if n.x < -0.99 && c.x < 0.5 {
                INLET
            } else {
                SIDE
            }
        },
    );
    assert!(matches!(
        solve_stokes(&two, &[(INLET, 1.0)], &[], &ok),
        Err(StokesError::ClosedPart { component: 1, .. })
    ));
    // A message names what is wrong.
    let message = StokesError::MissingLabel { label: 7 }.to_string();
    assert!(message.contains('7'), "{message}");
}

// ---------------------------------------------------------------------------------------------
// 6. Determinism

#[test]
fn solves_repeat_bit_for_bit_on_any_thread_count() {
    let mesh = warped_slab_with_slit();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                solve_stokes(
                    &mesh,
                    &[(INLET, 1.0), (OUTLET, 0.0)],
                    &[],
                    &StokesSettings::default(),
                )
                .unwrap()
            })
    };
    let first = run(1);
    let second = run(2);
    let bits = |s: &StokesSolution| -> Vec<u64> {
        s.node_velocity
            .iter()
            .chain(&s.element_velocity)
            .flat_map(|u| u.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            .chain(s.pressure.iter().map(|p| p.to_bits()))
            .chain([s.inflow.to_bits(), s.outflow.to_bits()])
            .collect()
    };
    assert_eq!(bits(&first), bits(&second));
    assert_eq!(first, second);
}
