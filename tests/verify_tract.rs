//! Verification of tractography: straight tracts of uniform fields, a tract deflected by a slit,
//! stopping rules, resampling, and determinism across thread counts.

use fascicle::flow::{solve_laplace, FibreField};
use fascicle::mesh::grid::linspace;
use fascicle::mesh::{mapped_grid, TetMesh};
use fascicle::tract::{resample, trace, trace_all, Tract, TractEnd, TractSettings};
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::PI;

const THICKNESS: f64 = 11.43;

fn settings() -> TractSettings {
    TractSettings {
        initial_step_mm: 0.5,
        min_step_mm: 1e-4,
        max_step_mm: 2.0,
        tolerance_mm: 1e-6,
        max_length_mm: 500.0,
    }
}

/// The slab 0 ≤ y ≤ THICKNESS (80 × 60 mm in x, z), distorted inside by a bubble; faces y =
/// THICKNESS labelled 1 (origin), y = 0 labelled 2 (insertion), the rest 3.
fn slab() -> TetMesh {
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, 8),
        &linspace(0.0, 1.0, 3),
        &linspace(0.0, 1.0, 6),
        |p| {
            let bubble = (PI * p.x).sin() * (PI * p.y).sin() * (PI * p.z).sin();
            Vector3::new(
                80.0 * p.x + 3.0 * bubble,
                THICKNESS * p.y + 1.0 * bubble,
                60.0 * p.z - 2.0 * bubble,
            )
        },
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|_, n| {
        if n.y > 0.99 {
            1
        } else if n.y < -0.99 {
            2
        } else {
            3
        }
    });
    mesh
}

fn end_point(end: &TractEnd) -> Vector3<f64> {
    match end {
        TractEnd::Surface { point, .. } => *point,
        other => panic!("tract did not end on a surface: {other:?}"),
    }
}

#[test]
fn uniform_oblique_field_gives_thickness_over_sine() {
    let mesh = slab();
    for theta_deg in [20.0_f64, 45.0, 70.0, 90.0] {
        let theta = theta_deg.to_radians();
        // Fibres run down through the slab at angle θ to its faces: d = (0, −sin θ, −cos θ).
        let d = Vector3::new(0.0, -theta.sin(), -theta.cos());
        // φ = −d·x, so −∇φ = d; P1 interpolates it exactly.
        let phi: Vec<f64> = mesh.nodes.iter().map(|p| -d.dot(p)).collect();
        let field = FibreField::new(&mesh, &phi);
        for seed in [
            Vector3::new(40.0, THICKNESS / 2.0, 30.0),
            Vector3::new(23.0, 2.0, 12.0),
        ] {
            let tract = trace(&field, seed, &settings());
            assert!(
                tract.is_complete(1, 2),
                "θ = {theta_deg}: ends {:?} {:?}",
                tract.origin_end,
                tract.insertion_end
            );
            let expected = THICKNESS / theta.sin();
            assert!(
                (tract.length() - expected).abs() < 1e-6,
                "θ = {theta_deg}: {} vs {expected}",
                tract.length()
            );
            let (origin, insertion) = (
                end_point(&tract.origin_end),
                end_point(&tract.insertion_end),
            );
            assert!((origin.y - THICKNESS).abs() < 1e-9 && insertion.y.abs() < 1e-9);
            assert_eq!(tract.points.first(), Some(&origin));
            assert_eq!(tract.points.last(), Some(&insertion));
            // The tract is the straight line through the seed.
            for p in &tract.points {
                assert!((p - seed).cross(&d).norm() < 1e-9);
            }
        }
    }
}

#[test]
fn solved_field_on_a_rotated_sheared_prism_gives_straight_complete_tracts() {
    // The prism of verify_flow (sides parallel to its axis, ends its equipotentials), rotated.
    let rotation = Rotation3::from_euler_angles(0.4, -0.7, 1.1);
    let height = 40.0;
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, 5),
        &linspace(0.0, 1.0, 4),
        &linspace(0.0, 1.0, 10),
        |p| {
            let bubble = (PI * p.x).sin() * (PI * p.y).sin() * (PI * p.z).sin();
            rotation
                * Vector3::new(
                    20.0 * p.x + 6.0 * p.y,
                    10.0 * p.y - bubble,
                    height * p.z + 2.0 * bubble,
                )
        },
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    let axis = rotation * Vector3::z();
    mesh.label_faces(|_, n| {
        if n.dot(&axis) > 0.99 {
            1
        } else if n.dot(&axis) < -0.99 {
            2
        } else {
            3
        }
    });
    let potential = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-13).unwrap();
    let field = FibreField::new(&mesh, &potential.phi);
    let seed = rotation * Vector3::new(13.0, 5.0, 17.0);
    let tract = trace(&field, seed, &settings());
    assert!(tract.is_complete(1, 2));
    assert!(
        (tract.length() - height).abs() < 1e-6,
        "length {}",
        tract.length()
    );
    let origin = end_point(&tract.origin_end);
    assert!((origin - seed).dot(&axis) - (height - 17.0) < 1e-9);
}

/// Box 10 × 1 × 10 (x, y, z), flow from z = 10 (label 1) to z = 0 (label 2), with a slit (a removed
/// layer of cells) across the flow at 3 ≤ x ≤ 7, 5 ≤ z ≤ 5.5.
fn slit_field(walls: bool) -> FibreField {
    let u = linspace(0.0, 10.0, 40);
    let w = linspace(0.0, 10.0, 40);
    let in_slit = |c: Vector3<f64>| c.x > 3.0 && c.x < 7.0 && c.z > 5.0 && c.z < 5.5;
    let mut mesh = mapped_grid(
        &u,
        &linspace(0.0, 1.0, 2),
        &w,
        |p| p,
        |_, c| !in_slit(c),
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|c, n| {
        if n.z > 0.99 && c.z > 9.99 {
            1
        } else if n.z < -0.99 && c.z < 0.01 {
            2
        } else {
            3
        }
    });
    let potential = solve_laplace(&mesh, &[(1, 1.0), (2, 0.0)], 1e-12).unwrap();
    if walls {
        FibreField::with_walls(&mesh, &potential.phi, &[1, 2])
    } else {
        FibreField::new(&mesh, &potential.phi)
    }
}

/// Checks that `tract` is complete, never crosses the slit, and passes it on the x < 3 side.
fn assert_deflected(field: &FibreField, tract: &Tract) {
    assert!(
        tract.is_complete(1, 2),
        "ends {:?} {:?}",
        tract.origin_end,
        tract.insertion_end
    );
    // Every point of every segment lies in the mesh: the tract never crosses the slit.
    for w in tract.points.windows(2) {
        for s in 0..=10 {
            let p = w[0] + (w[1] - w[0]) * (s as f64 / 10.0);
            assert!(
                field.locate(p).is_some(),
                "segment point {p:?} outside the mesh"
            );
        }
    }
    let beside: Vec<_> = tract
        .points
        .iter()
        .filter(|p| p.z > 5.0 && p.z < 5.5)
        .collect();
    assert!(
        !beside.is_empty() && beside.iter().all(|p| p.x < 3.0),
        "points at the slit's level: {beside:?}"
    );
    assert!(tract.length() > 10.2, "length {}", tract.length());
}

#[test]
fn a_slit_deflects_the_flow_around_it() {
    let field = slit_field(true);
    // The slit is a wall: the potential jumps across it.
    let above = field.potential_at(Vector3::new(5.0, 0.5, 5.55)).unwrap();
    let below = field.potential_at(Vector3::new(5.0, 0.5, 4.95)).unwrap();
    assert!(
        above - below > 0.05,
        "potential above {above}, below {below}"
    );
    assert!(field.potential_at(Vector3::new(5.0, 0.5, 5.25)).is_none());
    // Seeds above the slit, up to close to its stagnation line at x = 5.
    let mut lengths = Vec::new();
    for x in [3.5, 4.0, 4.5, 4.8, 4.95] {
        let tract = trace(&field, Vector3::new(x, 0.5, 8.0), &settings());
        assert_deflected(&field, &tract);
        lengths.push(tract.length());
    }
    // The nearer the stagnation line, the longer the way around.
    assert!(
        lengths.windows(2).all(|w| w[1] > w[0]),
        "lengths {lengths:?}"
    );
}

#[test]
fn without_wall_tangency_tracts_clear_the_slit_away_from_its_stagnation_line() {
    // The plain recovered field keeps an O(h) normal component at walls: a tract that hugs the
    // slit wall may run into it (that is what `FibreField::with_walls` is for), one that passes
    // at a distance is deflected the same way.
    let plain = slit_field(false);
    let walls = slit_field(true);
    for x in [3.2, 3.5] {
        let seed = Vector3::new(x, 0.5, 8.0);
        let (a, b) = (
            trace(&plain, seed, &settings()),
            trace(&walls, seed, &settings()),
        );
        assert_deflected(&plain, &a);
        assert!(
            (a.length() - b.length()).abs() < 1e-3 * b.length(),
            "{} vs {}",
            a.length(),
            b.length()
        );
    }
}

#[test]
fn stopping_rules() {
    let field = slit_field(true);
    let outside = trace(&field, Vector3::new(20.0, 0.5, 5.0), &settings());
    assert_eq!(outside.origin_end, TractEnd::LeftDomain);
    assert_eq!(outside.insertion_end, TractEnd::LeftDomain);
    assert_eq!(outside.points.len(), 1);
    let short = TractSettings {
        max_length_mm: 1.0,
        ..settings()
    };
    let tract = trace(&field, Vector3::new(1.0, 0.5, 5.0), &short);
    assert_eq!(tract.origin_end, TractEnd::MaxLength);
    assert_eq!(tract.insertion_end, TractEnd::MaxLength);
    assert!(
        (tract.length() - 2.0).abs() < 1e-9,
        "length {}",
        tract.length()
    );
    // Unusable settings are replaced, not trusted.
    let broken = TractSettings {
        initial_step_mm: f64::NAN,
        min_step_mm: -1.0,
        max_step_mm: 0.0,
        tolerance_mm: 0.0,
        max_length_mm: f64::INFINITY,
    };
    assert!(trace(&field, Vector3::new(1.0, 0.5, 5.0), &broken).is_complete(1, 2));
}

#[test]
fn resample_spaces_points_evenly() {
    let polyline = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(3.0, 0.0, 0.0),
        Vector3::new(3.0, 4.0, 0.0),
        Vector3::new(3.0, 4.0, 3.0),
    ];
    let points = resample(&polyline, 6);
    assert_eq!(points.len(), 6);
    assert_eq!(points[0], polyline[0]);
    assert_eq!(points[5], polyline[3]);
    // Total length 10: points every 2 mm along the path.
    let expected = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 1.0, 0.0],
        [3.0, 3.0, 0.0],
        [3.0, 4.0, 1.0],
        [3.0, 4.0, 3.0],
    ];
    for (p, e) in points.iter().zip(expected) {
        assert!((p - Vector3::from(e)).norm() < 1e-12, "{p:?} vs {e:?}");
    }
    assert!(resample(&polyline, 0).is_empty());
    assert_eq!(resample(&polyline, 1), vec![polyline[0]]);
    assert!(resample(&[], 4).is_empty());
    assert_eq!(resample(&[polyline[1]; 3], 2), vec![polyline[1]; 2]);
}

fn bits(tracts: &[Tract]) -> Vec<u64> {
    tracts
        .iter()
        .flat_map(|t| {
            t.points
                .iter()
                .flat_map(|p| p.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        })
        .collect()
}

#[test]
fn trace_all_is_identical_for_any_thread_count() {
    let field = slit_field(true);
    let seeds: Vec<Vector3<f64>> = (0..40)
        .map(|i| Vector3::new(0.2 + 0.24 * i as f64, 0.5, 2.0 + 0.15 * i as f64))
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| trace_all(&field, &seeds, &settings()))
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.len(), seeds.len());
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(one, two);
    for (tract, seed) in one.iter().zip(&seeds) {
        assert_eq!(tract, &trace(&field, *seed, &settings()));
        let on_or_in_slit = (3.0..=7.0).contains(&seed.x) && (5.0..=5.5).contains(&seed.z);
        assert!(on_or_in_slit || tract.is_complete(1, 2), "seed {seed:?}");
    }
}
