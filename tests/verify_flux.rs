//! Verification of the fibre-field formulations (`fascicle::flow::formulation`) against closed
//! forms (shared/reference/FIBRE-FIELDS.md, "Checks with closed forms"):
//! - uniform flux in a parallelogram slab: a constant field parallel to the sides, pennation
//!   `atan(T/Δx)` and fibre length `T / sin` (P1 is exact for a linear potential);
//! - the offset-slab endpoint map of an extruded slab (the stream-function argument: the flux
//!   between a streamline and a wall is conserved, so the fibre from fraction `s` of the origin ends
//!   at fraction `s` of the insertion), converging with the mesh at an observed order;
//! - inflow equals outflow to round-off, also across flow guides that split the muscle into parts;
//! - 1 / 0 on full opposite faces gives fibres normal to them, of length T.

use fascicle::flow::{
    solve_field, solve_uniform_flux, FieldSettings, FlowError, Formulation, SolvedField,
};
use fascicle::mesh::grid::linspace;
use fascicle::mesh::{mapped_grid, TetMesh};
use fascicle::tract::{trace_all, Tract, TractSettings};
use nalgebra::Vector3;

const ORIGIN: u32 = 1;
const INSERTION: u32 = 2;
const WALL: u32 = 3;

fn settings(formulation: Formulation) -> FieldSettings {
    FieldSettings {
        formulation,
        tolerance: 1e-13,
        origin_potential: 1.0,
        insertion_potential: 0.0,
        stokes_friction: 1e-6,
    }
}

fn tract_settings() -> TractSettings {
    TractSettings {
        initial_step_mm: 0.2,
        min_step_mm: 1e-4,
        max_step_mm: 1.0,
        tolerance_mm: 1e-9,
        max_length_mm: 1000.0,
    }
}

/// A slab of thickness `t` (y) whose cross-section is a parallelogram: the point `(u, v)` of the
/// unit square maps to `x = width·u + offset·v`, `y = t·v`; depth `depth` along z. The top face
/// (y = t) is the origin, the bottom (y = 0) the insertion, every other face a wall.
fn parallelogram_slab(cells: [usize; 3], width: f64, offset: f64, t: f64, depth: f64) -> TetMesh {
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, cells[0]),
        &linspace(0.0, 1.0, cells[1]),
        &linspace(0.0, 1.0, cells[2]),
        |p| Vector3::new(width * p.x + offset * p.y, t * p.y, depth * p.z),
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|_, n| {
        if n.y > 0.999_999 {
            ORIGIN
        } else if n.y < -0.999_999 {
            INSERTION
        } else {
            WALL
        }
    });
    mesh
}

fn trace_seeds(solved: &SolvedField, seeds: &[Vector3<f64>]) -> Vec<Tract> {
    trace_all(&solved.field, seeds, &tract_settings())
}

#[test]
fn uniform_flux_in_a_parallelogram_slab_is_parallel_to_its_sides() {
    let (width, offset, t, depth) = (20.0, 30.0, 8.0, 6.0);
    let mesh = parallelogram_slab([10, 4, 3], width, offset, t, depth);
    let solved = solve_field(
        &mesh,
        &[ORIGIN],
        &[INSERTION],
        &settings(Formulation::UniformFlux),
    )
    .unwrap();
    let expected = -Vector3::new(offset, t, 0.0).normalize();
    for d in solved.field.element_directions() {
        assert!((d - expected).norm() < 1e-9, "element direction {d:?}");
    }
    for d in solved.field.node_directions() {
        assert!((d - expected).norm() < 1e-9, "node direction {d:?}");
    }
    // Tracts from the origin: pennation atan(T/Δx) to both faces, length T / sin.
    let pennation = (t / offset).atan();
    let seeds: Vec<Vector3<f64>> = (1..6)
        .map(|i| Vector3::new(offset + width * i as f64 / 6.0, t - 1e-6, 0.5 * depth))
        .collect();
    for tract in trace_seeds(&solved, &seeds) {
        assert!(tract.is_complete(ORIGIN, INSERTION), "{tract:?}");
        let chord = tract.points[tract.points.len() - 1] - tract.points[0];
        let angle = (chord.y.abs() / chord.norm()).asin();
        assert!((angle - pennation).abs() < 1e-9, "pennation {angle}");
        let length = tract.length();
        assert!(
            (length - t / pennation.sin()).abs() < 1e-8,
            "length {length} against {}",
            t / pennation.sin()
        );
    }
}

#[test]
fn inflow_equals_outflow_to_round_off() {
    // A distorted slab: a bubble in the interior, origin and insertion of different areas.
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, 12),
        &linspace(0.0, 1.0, 4),
        &linspace(0.0, 1.0, 5),
        |p| {
            let bubble = (std::f64::consts::PI * p.x).sin() * (std::f64::consts::PI * p.y).sin();
            Vector3::new(40.0 * p.x, 7.0 * p.y + 1.5 * bubble, 5.0 * p.z)
        },
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|c, n| {
        if n.y > 0.99 && c.x > 15.0 {
            ORIGIN
        } else if n.y < -0.99 && c.x < 30.0 {
            INSERTION
        } else {
            WALL
        }
    });
    let p = solve_uniform_flux(&mesh, &[ORIGIN], &[INSERTION], 1e-13).unwrap();
    assert!((p.inflow - 1.0).abs() < 1e-14, "inflow {}", p.inflow);
    assert!((p.outflow - 1.0).abs() < 1e-14, "outflow {}", p.outflow);
    assert_eq!(p.parts, 1);
    assert!(p.part_imbalance < 1e-15);
    assert!(p.origin_area > 0.0 && p.insertion_area > p.origin_area);
    // The discrete equations hold at every node but the pinned one, whose residual is the
    // balance: K φ = b everywhere to the solver's tolerance.
    let solved = solve_field(
        &mesh,
        &[ORIGIN],
        &[INSERTION],
        &settings(Formulation::UniformFlux),
    )
    .unwrap();
    assert_eq!(solved.inflow, p.inflow);
    assert_eq!(solved.outflow, p.outflow);
}

#[test]
fn one_over_zero_on_full_opposite_faces_gives_normal_fibres_of_the_thickness() {
    // The parallelogram slab with zero offset is a box: both formulations give normal fibres.
    let t = 8.0;
    let mesh = parallelogram_slab([6, 4, 3], 20.0, 0.0, t, 6.0);
    for formulation in [Formulation::Potential, Formulation::UniformFlux] {
        let solved = solve_field(&mesh, &[ORIGIN], &[INSERTION], &settings(formulation)).unwrap();
        for d in solved.field.element_directions() {
            assert!((d + Vector3::y()).norm() < 1e-9, "{formulation:?}: {d:?}");
        }
        let seeds = [Vector3::new(7.3, t - 1e-6, 2.1)];
        let tract = &trace_seeds(&solved, &seeds)[0];
        assert!(tract.is_complete(ORIGIN, INSERTION));
        assert!((tract.length() - t).abs() < 1e-9);
        assert!((solved.inflow - solved.outflow).abs() < 1e-9 * solved.inflow.abs());
    }
}

/// The unipennate slab of FIBRE-FIELDS.md: length `l`, thickness `t`, origin on the top face over
/// the proximal `l_sup`, insertion on the bottom face over the distal `l_deep`; extruded along x
/// (width) with wall faces at both sides, so the flow is plane.
fn offset_slab(cells_along: usize, l: f64, t: f64, l_sup: f64, l_deep: f64) -> TetMesh {
    let cells_through = (cells_along as f64 * t / l * 3.0).round().max(2.0) as usize;
    // Grid lines on the ends of both surfaces.
    let along: Vec<f64> = linspace(0.0, 1.0, cells_along);
    let mut mesh = mapped_grid(
        &linspace(0.0, 1.0, 1),
        &linspace(0.0, 1.0, cells_through),
        &along,
        |p| Vector3::new(4.0 * p.x, t * p.y, l * p.z),
        |_, _| true,
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|c, n| {
        if n.y > 0.99 && c.z > l - l_sup {
            ORIGIN
        } else if n.y < -0.99 && c.z < l_deep {
            INSERTION
        } else {
            WALL
        }
    });
    mesh
}

/// Largest distance between where tracts from the origin end and the endpoint map
/// `z1 = z_i0 + s (z_i1 − z_i0)` for the tract from fraction `s` of the origin.
fn endpoint_map_error(cells_along: usize) -> f64 {
    let (l, t, l_sup, l_deep) = (100.0, 10.0, 60.0, 70.0);
    let mesh = offset_slab(cells_along, l, t, l_sup, l_deep);
    let solved = solve_field(
        &mesh,
        &[ORIGIN],
        &[INSERTION],
        &settings(Formulation::UniformFlux),
    )
    .unwrap();
    let fractions: Vec<f64> = (1..10).map(|k| k as f64 / 10.0).collect();
    let seeds: Vec<Vector3<f64>> = fractions
        .iter()
        // Fraction s measured from the distal end of the origin (z = l - l_sup).
        .map(|s| Vector3::new(2.0, t - 1e-7, l - l_sup + s * l_sup))
        .collect();
    let tracts = trace_seeds(&solved, &seeds);
    tracts
        .iter()
        .zip(&fractions)
        .map(|(tract, s)| {
            assert!(
                tract.is_complete(ORIGIN, INSERTION),
                "{:?}",
                tract.insertion_end
            );
            let end = tract.points[tract.points.len() - 1];
            (end.z - s * l_deep).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_offset_slab_endpoint_map_holds_and_converges() {
    // Cells along the 100 mm slab: 10 mm cells put the surface ends on grid lines.
    let errors: Vec<f64> = [20, 40, 80]
        .iter()
        .map(|&n| endpoint_map_error(n))
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("endpoint map errors {errors:?} mm, observed orders {orders:?}");
    assert!(errors[2] < 0.05, "finest error {} mm", errors[2]);
    assert!(errors[2] < errors[1] && errors[1] < errors[0]);
    for order in orders {
        assert!(order > 1.5, "observed order {order}");
    }
}

#[test]
fn flow_guides_split_the_flux_by_part() {
    // A box cut by a slit (cells removed) into two parts along the flow; each part gets the
    // origin flux of its share and sends it out of its own share of the insertion.
    let mesh = slit_box(8.0);
    let p = solve_uniform_flux(&mesh, &[ORIGIN], &[INSERTION], 1e-13).unwrap();
    assert_eq!(p.parts, 2);
    // Left part: origin 6 of 9.5, insertion 6 of 7.5; right part: 3.5 of 9.5 and 1.5 of 7.5.
    let share_o: f64 = 3.5 / 9.5;
    let share_i: f64 = 1.5 / 7.5;
    assert!((p.part_imbalance - (share_o - share_i).abs() / share_o).abs() < 1e-12);
    assert!((p.inflow - 1.0).abs() < 1e-14 && (p.outflow - 1.0).abs() < 1e-14);
}

/// A 10 × 4 × 1 box cut by a slit (cells removed, 6 < x < 6.5) into two parts along the flow:
/// the origin is the top face, the insertion the bottom face where `x < insertion_below_x`.
fn slit_box(insertion_below_x: f64) -> TetMesh {
    let in_slit = |c: Vector3<f64>| c.x > 6.0 && c.x < 6.5;
    let mut mesh = mapped_grid(
        &linspace(0.0, 10.0, 20),
        &linspace(0.0, 4.0, 4),
        &linspace(0.0, 1.0, 1),
        |p| p,
        |_, c| !in_slit(c),
        |_, _| 0,
    )
    .to_tets();
    mesh.label_faces(|c, n| {
        if n.y > 0.99 {
            ORIGIN
        } else if n.y < -0.99 && c.x < insertion_below_x {
            INSERTION
        } else {
            WALL
        }
    });
    mesh
}

#[test]
fn a_part_with_no_way_out_is_an_error() {
    let mesh = slit_box(5.0);
    assert!(matches!(
        solve_uniform_flux(&mesh, &[ORIGIN], &[INSERTION], 1e-10),
        Err(FlowError::UnbalancedPart { .. })
    ));
    assert_eq!(
        solve_uniform_flux(&mesh, &[ORIGIN], &[7], 1e-10),
        Err(FlowError::MissingLabel { label: 7 })
    );
    assert_eq!(
        solve_uniform_flux(&mesh, &[ORIGIN], &[ORIGIN], 1e-10),
        Err(FlowError::SharedFluxLabel { label: ORIGIN })
    );
    assert_eq!(
        solve_uniform_flux(&mesh, &[], &[INSERTION], 1e-10),
        Err(FlowError::NoFluxSurface)
    );
}

#[test]
fn the_formulations_parse_from_their_keys() {
    for f in Formulation::ALL {
        assert_eq!(Formulation::from_key(f.key()), Some(f));
    }
    assert_eq!(Formulation::from_key("dirichlet"), None);
}
