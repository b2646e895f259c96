//! Verification of the mapped hexahedral grids, their tetrahedral split, boundary faces and point
//! location against exact answers.

use fascicle::mesh::grid::linspace;
use fascicle::mesh::{mapped_grid, PointLocator, TetMesh};
use nalgebra::Vector3;
use std::f64::consts::PI;

fn keep_all(_: [usize; 3], _: Vector3<f64>) -> bool {
    true
}
fn region_zero(_: [usize; 3], _: Vector3<f64>) -> u32 {
    0
}

/// A box `[0, 2] × [0, 3] × [0, 5]` on uneven axes.
fn box_mesh() -> TetMesh {
    let u = [0.0, 0.3, 1.1, 2.0];
    let v = [0.0, 1.0, 1.2, 2.9, 3.0];
    let w = [0.0, 2.5, 5.0];
    mapped_grid(&u, &v, &w, |p| p, keep_all, region_zero).to_tets()
}

fn assert_all_positive(mesh: &TetMesh) {
    for t in 0..mesh.tets.len() {
        assert!(
            mesh.tet_volume(t) > 0.0,
            "tet {t} has volume {}",
            mesh.tet_volume(t)
        );
    }
    assert!(mesh.min_quality() > 0.0);
}

#[test]
fn box_volume_is_exact_for_hexes_and_tets() {
    let u = [0.0, 0.3, 1.1, 2.0];
    let v = [0.0, 1.0, 1.2, 2.9, 3.0];
    let w = [0.0, 2.5, 5.0];
    let hex = mapped_grid(&u, &v, &w, |p| p, keep_all, region_zero);
    assert_eq!(hex.hexes.len(), 3 * 4 * 2);
    assert_eq!(hex.nodes.len(), 4 * 5 * 3);
    assert!(
        (hex.volume() - 30.0).abs() < 1e-12,
        "hex volume {}",
        hex.volume()
    );
    let tets = hex.to_tets();
    assert_eq!(tets.tets.len(), 6 * hex.hexes.len());
    assert!((tets.volume() - 30.0).abs() < 1e-12);
    assert_all_positive(&tets);
    let (lo, hi) = tets.bbox();
    assert_eq!(lo, Vector3::zeros());
    assert_eq!(hi, Vector3::new(2.0, 3.0, 5.0));
}

#[test]
fn node_order_is_k_then_j_then_i() {
    let hex = mapped_grid(
        &[0.0, 1.0, 2.0],
        &[0.0, 1.0],
        &[0.0, 1.0],
        |p| p,
        keep_all,
        region_zero,
    );
    let expected: Vec<Vector3<f64>> = (0..2)
        .flat_map(|k| {
            (0..2)
                .flat_map(move |j| (0..3).map(move |i| Vector3::new(i as f64, j as f64, k as f64)))
        })
        .collect();
    assert_eq!(hex.nodes, expected);
    // VTK order of the first cell.
    assert_eq!(hex.hexes[0], [0, 1, 4, 3, 6, 7, 10, 9]);
}

#[test]
fn split_is_conforming_and_faces_cover_the_boundary() {
    let mut mesh = box_mesh();
    // A conforming split has exactly the box's surface as boundary: 2 triangles per grid face.
    let (nx, ny, nz) = (3, 4, 2);
    assert_eq!(mesh.faces.len(), 2 * 2 * (nx * ny + ny * nz + nx * nz));
    mesh.label_faces(|c, n| {
        let axis = (0..3)
            .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
            .unwrap();
        let side = if n[axis] > 0.0 { 2 } else { 1 };
        assert!(c.iter().all(|x| x.is_finite()));
        (axis as u32) * 2 + side
    });
    assert!(mesh.faces.iter().all(|f| f.label != 0));
    let areas = [15.0, 15.0, 10.0, 10.0, 6.0, 6.0];
    for (l, area) in areas.iter().enumerate() {
        let got = mesh.surface_area(l as u32 + 1);
        assert!(
            (got - area).abs() < 1e-12,
            "label {} area {got} expected {area}",
            l + 1
        );
    }
    // Outward orientation: each face normal points away from its tetrahedron's centroid.
    for (f, face) in mesh.faces.iter().enumerate() {
        let centroid: Vector3<f64> = mesh.tets[face.tet]
            .iter()
            .map(|&n| mesh.nodes[n])
            .sum::<Vector3<f64>>()
            / 4.0;
        assert!(mesh.face_normal(f).dot(&(mesh.face_centroid(f) - centroid)) > 0.0);
    }
}

#[test]
fn neighbour_table_is_symmetric_and_matches_boundary() {
    let mesh = box_mesh();
    let table = mesh.neighbours();
    let mut boundary_slots = 0;
    for (t, row) in table.iter().enumerate() {
        for (i, n) in row.iter().enumerate() {
            match n {
                Some(n) => assert!(
                    table[*n].contains(&Some(t)),
                    "{t}->{n} not mutual (face {i})"
                ),
                None => boundary_slots += 1,
            }
        }
    }
    assert_eq!(boundary_slots, mesh.faces.len());
}

/// Elliptical-grid map of the square `[−1, 1]²` onto the disc, scaled to semi-axes `a`, `b`,
/// extruded to thickness `t` along y.
fn ellipse_slab(n: usize, a: f64, b: f64, t: f64) -> TetMesh {
    let s = linspace(-1.0, 1.0, n);
    let w = linspace(0.0, 1.0, 2);
    mapped_grid(
        &s,
        &w,
        &s,
        |p| {
            let (xi, eta, zeta) = (p.x, p.y, p.z);
            Vector3::new(
                a * xi * (1.0 - zeta * zeta / 2.0).sqrt(),
                t * eta,
                b * zeta * (1.0 - xi * xi / 2.0).sqrt(),
            )
        },
        keep_all,
        region_zero,
    )
    .to_tets()
}

#[test]
fn ellipse_extrusion_volume_converges_at_second_order() {
    let (a, b, t) = (30.0, 140.0, 11.43);
    let exact = PI * a * b * t;
    let mut errors = Vec::new();
    for n in [8, 16, 32, 64] {
        let mesh = ellipse_slab(n, a, b, t);
        assert!(
            mesh.tets
                .iter()
                .enumerate()
                .all(|(i, _)| mesh.tet_volume(i) > 0.0),
            "n = {n}: inverted tet"
        );
        errors.push((exact - mesh.volume()) / exact);
    }
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("relative volume errors {errors:?}, observed orders {orders:?}");
    assert!(
        errors.iter().all(|&e| e > 0.0),
        "inscribed polygons must under-estimate"
    );
    for order in &orders[1..] {
        assert!((order - 2.0).abs() < 0.1, "observed order {order}");
    }
    assert!(errors[3] < 1e-3);
}

#[test]
fn a_removed_cell_layer_makes_two_slit_walls_of_the_right_area() {
    // Box 10 × 4 × 1 with a 0.5 mm slit at x ∈ [5, 5.5] from y = 0 to y = 3 (open at y = 0).
    let u = [0.0, 2.5, 5.0, 5.5, 7.5, 10.0];
    let v = [0.0, 1.0, 2.0, 3.0, 4.0];
    let w = [0.0, 0.5, 1.0];
    let mut mesh = mapped_grid(
        &u,
        &v,
        &w,
        |p| p,
        |[i, _, _], c| !(i == 2 && c.y < 3.0),
        region_zero,
    )
    .to_tets();
    assert!((mesh.volume() - (40.0 - 0.5 * 3.0)).abs() < 1e-12);
    assert_all_positive(&mesh);
    mesh.label_faces(|c, n| {
        let inner = c.x > 1e-9
            && c.x < 10.0 - 1e-9
            && c.y > 1e-9
            && c.y < 4.0 - 1e-9
            && c.z > 1e-9
            && c.z < 1.0 - 1e-9;
        match () {
            _ if inner && (c.x - 5.0).abs() < 1e-9 && n.x > 0.99 => 1, // wall facing +x on the −x side
            _ if inner && (c.x - 5.5).abs() < 1e-9 && n.x < -0.99 => 2, // wall facing −x
            _ if inner && (c.y - 3.0).abs() < 1e-9 && n.y < -0.99 => 3, // slit end
            _ if inner => 9,
            _ => 4,
        }
    });
    assert!((mesh.surface_area(1) - 3.0).abs() < 1e-12);
    assert!((mesh.surface_area(2) - 3.0).abs() < 1e-12);
    assert!((mesh.surface_area(3) - 0.5).abs() < 1e-12);
    assert_eq!(mesh.surface_area(9), 0.0);
    let outer = 2.0 * (40.0 + 10.0 + 4.0) - 2.0 * 0.5 * 3.0 - 0.5; // minus the slit's footprint top/bottom and mouth
    assert!(
        (mesh.surface_area(4) - outer).abs() < 1e-12,
        "outer area {}",
        mesh.surface_area(4)
    );
    // No tetrahedron bridges the slit: none has nodes on both sides below its closed end.
    for tet in &mesh.tets {
        let p = tet.map(|n| mesh.nodes[n]);
        let below = p.iter().any(|q| q.x <= 5.0 && q.y < 3.0 - 1e-9)
            && p.iter().any(|q| q.x >= 5.5 && q.y < 3.0 - 1e-9);
        assert!(!below, "tetrahedron {tet:?} crosses the slit");
    }
}

fn sheared_mesh() -> TetMesh {
    let s = linspace(0.0, 1.0, 6);
    mapped_grid(
        &s,
        &s,
        &s,
        |p| {
            Vector3::new(
                3.0 * p.x + 0.8 * p.z + 0.1 * (p.y * 3.0).sin(),
                2.0 * p.y + 0.3 * p.x * p.x,
                1.5 * p.z,
            )
        },
        keep_all,
        region_zero,
    )
    .to_tets()
}

#[test]
fn locator_finds_the_tet_holding_each_point() {
    let mesh = sheared_mesh();
    assert_all_positive(&mesh);
    let locator = PointLocator::new(&mesh);
    // Points inside: tetrahedron centroids and points on faces and at nodes.
    for t in (0..mesh.tets.len()).step_by(7) {
        let weights = [
            [0.25; 4],
            [0.1, 0.2, 0.3, 0.4],
            [0.5, 0.5, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
        ];
        for w in weights {
            let p: Vector3<f64> = (0..4).map(|i| w[i] * mesh.nodes[mesh.tets[t][i]]).sum();
            for loc in [
                locator.locate(p),
                locator.locate_from(0, p),
                locator.locate_from(t, p),
            ] {
                let loc = loc.expect("inside point not found");
                assert!(loc.barycentric.iter().all(|&l| l >= -1e-12));
                let q: Vector3<f64> = (0..4)
                    .map(|i| loc.barycentric[i] * mesh.nodes[mesh.tets[loc.tet][i]])
                    .sum();
                assert!((q - p).norm() < 1e-12);
            }
        }
    }
    // Points outside.
    for p in [
        Vector3::new(-1.0, 0.5, 0.5),
        Vector3::new(2.0, -0.01, 0.75),
        Vector3::new(0.1, 1.0, 1.5),
    ] {
        assert!(locator.locate(p).is_none(), "{p:?} outside but located");
        assert!(locator.locate_from(3, p).is_none());
    }
}

#[test]
fn ray_exit_is_exact() {
    let mesh = box_mesh();
    let locator = PointLocator::new(&mesh);
    let start = Vector3::new(0.7, 1.3, 2.1);
    let loc = locator.locate(start).unwrap();
    let d = Vector3::new(1.0, 0.5, 0.25);
    let exit = locator.ray_exit(loc.tet, start, d).unwrap();
    let s = (2.0 - 0.7) / d.normalize().x;
    assert!(
        (exit.distance - s).abs() < 1e-12,
        "{} vs {s}",
        exit.distance
    );
    assert!((exit.point - (start + s * d.normalize())).norm() < 1e-12);
    assert!((exit.point.x - 2.0).abs() < 1e-12);
    assert!(mesh.faces[exit.face]
        .nodes
        .iter()
        .all(|&n| mesh.nodes[n].x == 2.0));
}
